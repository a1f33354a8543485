// Shared helpers for validation runs: load a deck from inputs/, run it in-process, and
// append the result to the error-against-run-time record (validation_record.csv).
#pragma once

#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace amalgam::validation {

inline Config loadCase(const std::string& deck_rel, const std::string& name, std::vector<std::string> overrides) {
    const std::string path = std::string(AMALGAM_SOURCE_DIR) + "/inputs/" + deck_rel;
    overrides.push_back("output.dir=" + std::string(AMALGAM_BINARY_DIR) + "/tests/validation_out/" + name);
    return loadDeckFile(path, overrides);
}

inline double wallSeconds() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

//! Appends one line to the record and prints it: case, metric name and value, limit,
//! particles, steps, wall seconds, precision. `limit` is the gate the test asserts on this very
//! value; 0 for a figure that is only reported (written as an empty limit, printed
//! "reported").
inline void record(const std::string& name, const std::string& metric, double value, double limit,
                   std::size_t particles, long steps, double seconds) {
    const std::string file = std::string(AMALGAM_BINARY_DIR) + "/tests/validation_record.csv";
    const bool fresh = !std::filesystem::exists(file);
    std::ofstream f(file, std::ios::app);
    if (fresh) f << "case,metric,value,limit,particles,steps,wall_s,precision,device\n";
    const char* prec = sizeof(real) == 8 ? "fp64" : "fp32";
    f << name << "," << metric << "," << value << ",";
    if (limit != 0) f << limit;
    f << "," << particles << "," << steps << "," << seconds << "," << prec << ",cpu\n";
    char gate[48] = "reported";
    if (limit != 0) std::snprintf(gate, sizeof gate, "limit %.4g", limit);
    std::printf("VALIDATION %s: %s = %.4g (%s), %zu particles, %ld steps, %.1f s wall, %s\n", name.c_str(),
                metric.c_str(), value, gate, particles, steps, seconds, prec);
}

} // namespace amalgam::validation
