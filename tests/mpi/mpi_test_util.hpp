// Helpers of the MPI tests: reduced assertions, gathering particles by id to rank 0, and
// comparing two gathered states field by field.
#pragma once

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>
#include <amalgam/particles/particles.hpp>

#include <catch2/catch.hpp>
#include <mpi.h>

#include <thread>
#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

namespace amalgam::mpitest {

//! A barrier that sleeps while it waits, so the ranks that sit out a sub-communicator run
//! leave the cores to it (a plain MPI_Barrier busy-polls).
inline void sleepingBarrier() {
    MPI_Request req;
    MPI_Ibarrier(MPI_COMM_WORLD, &req);
    int done = 0;
    while (!done) {
        MPI_Test(&req, &done, MPI_STATUS_IGNORE);
        if (!done) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
}

inline int worldRank() {
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
}
inline int worldSize() {
    int s = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &s);
    return s;
}

//! True on every rank iff true on every rank of MPI_COMM_WORLD.
inline bool allRanks(bool v) {
    int a = v ? 1 : 0, r = 0;
    MPI_Allreduce(&a, &r, 1, MPI_INT, MPI_LAND, MPI_COMM_WORLD);
    return r != 0;
}
//! Rank 0's verdict, on every rank.
inline bool rootSays(bool v) {
    int a = v ? 1 : 0;
    MPI_Bcast(&a, 1, MPI_INT, 0, MPI_COMM_WORLD);
    return a != 0;
}

} // namespace amalgam::mpitest

//! REQUIRE / CHECK of a condition reduced over all ranks (a failure anywhere fails everywhere,
//! and no rank is left waiting in a collective).
#define MPI_REQUIRE(...) REQUIRE(::amalgam::mpitest::allRanks(static_cast<bool>(__VA_ARGS__)))
#define MPI_CHECK(...) CHECK(::amalgam::mpitest::allRanks(static_cast<bool>(__VA_ARGS__)))

namespace amalgam::mpitest {

//! Every owned particle of every world rank, on world rank 0, sorted by id (empty elsewhere).
struct Snapshot {
    std::vector<std::string> names; //!< real fields, then kind, material
    std::vector<std::int64_t> id;
    std::vector<std::vector<double>> v; //!< v[field][k]
    std::size_t size() const { return id.size(); }
    const std::vector<double>& field(const std::string& n) const {
        return v[static_cast<std::size_t>(std::find(names.begin(), names.end(), n) - names.begin())];
    }
};

//! Collective over MPI_COMM_WORLD: every rank contributes its owned particles (a rank that is
//! not part of the run being gathered passes an empty store).
inline Snapshot gather(Particles& p) {
    Snapshot s;
    auto reals = p.realFields();
    for (const auto& f : reals) s.names.emplace_back(f.name);
    s.names.emplace_back("kind");
    s.names.emplace_back("material");
    const std::size_t nf = s.names.size();
    const int n = static_cast<int>(p.n_owned), P = worldSize(), me = worldRank();
    std::vector<double> mine(static_cast<std::size_t>(n) * nf);
    for (int i = 0; i < n; ++i) {
        std::size_t k = 0;
        for (const auto& f : reals)
            mine[static_cast<std::size_t>(i) * nf + k++] = f.data->empty() ? 0.0 : double((*f.data)[static_cast<std::size_t>(i)]);
        mine[static_cast<std::size_t>(i) * nf + k++] = p.kind.empty() ? 0 : p.kind[static_cast<std::size_t>(i)];
        mine[static_cast<std::size_t>(i) * nf + k++] = p.material.empty() ? 0 : p.material[static_cast<std::size_t>(i)];
    }
    std::vector<int> counts(static_cast<std::size_t>(P)), displ(static_cast<std::size_t>(P));
    MPI_Gather(&n, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    int total = 0;
    if (me == 0)
        for (int r = 0; r < P; ++r) {
            displ[static_cast<std::size_t>(r)] = total;
            total += counts[static_cast<std::size_t>(r)];
        }
    std::vector<std::int64_t> ids(static_cast<std::size_t>(total));
    std::vector<std::int64_t> my_ids(p.id.begin(), p.id.begin() + n);
    MPI_Gatherv(my_ids.data(), n, MPI_INT64_T, ids.data(), counts.data(), displ.data(), MPI_INT64_T, 0,
                MPI_COMM_WORLD);
    std::vector<int> vc(counts), vd(displ);
    for (int r = 0; r < P; ++r) {
        vc[static_cast<std::size_t>(r)] *= static_cast<int>(nf);
        vd[static_cast<std::size_t>(r)] *= static_cast<int>(nf);
    }
    std::vector<double> all(static_cast<std::size_t>(total) * nf);
    MPI_Gatherv(mine.data(), n * static_cast<int>(nf), MPI_DOUBLE, all.data(), vc.data(), vd.data(), MPI_DOUBLE, 0,
                MPI_COMM_WORLD);
    if (me != 0) return s;
    std::vector<std::size_t> order(static_cast<std::size_t>(total));
    std::iota(order.begin(), order.end(), std::size_t(0));
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ids[a] < ids[b]; });
    s.id.resize(order.size());
    s.v.assign(nf, std::vector<double>(order.size()));
    for (std::size_t k = 0; k < order.size(); ++k) {
        s.id[k] = ids[order[k]];
        for (std::size_t f = 0; f < nf; ++f) s.v[f][k] = all[order[k] * nf + f];
    }
    return s;
}

//! Result of comparing two snapshots (rank 0).
struct Diff {
    bool same_ids{false};
    bool bitwise{false};
    double max_abs{0};        //!< over every field
    double max_pos{0};        //!< positions only
    std::string worst_field;
    std::string text() const {
        std::ostringstream o;
        o << "ids " << (same_ids ? "match" : "DIFFER") << ", " << (bitwise ? "bitwise identical" : "not bitwise")
          << ", max |diff| " << max_abs << " (" << worst_field << "), max position diff " << max_pos;
        return o.str();
    }
};

//! The deck run to time t on rank 0 alone (a communicator of size 1), the reference for the
//! invariance tests; the other ranks sleep meanwhile. Every rank gets the gathered snapshot;
//! `steps` (if given) is set on rank 0.
inline Snapshot runOnRootOnly(const Config& cfg, double t, long* steps = nullptr) {
    Communicator world;
    auto solo = world.split(world.rank() == 0 ? 0 : 1);
    Particles none;
    if (world.rank() == 0) {
        Simulation sim(cfg, *solo);
        sim.initialize();
        sim.advance(t);
        if (steps) *steps = sim.state().step;
        sleepingBarrier();
        return gather(sim.particles());
    }
    sleepingBarrier();
    return gather(none);
}

inline Diff compare(const Snapshot& a, const Snapshot& b) {
    Diff d;
    d.same_ids = a.id == b.id && a.names == b.names;
    if (!d.same_ids) return d;
    d.bitwise = true;
    for (std::size_t f = 0; f < a.names.size(); ++f)
        for (std::size_t k = 0; k < a.size(); ++k) {
            const double x = a.v[f][k], y = b.v[f][k];
            if (std::memcmp(&x, &y, sizeof x) != 0 && !(x == 0 && y == 0)) d.bitwise = false;
            const double e = std::abs(x - y);
            if (!(e <= d.max_abs)) {
                d.max_abs = e;
                d.worst_field = a.names[f];
            }
            if ((a.names[f] == "x" || a.names[f] == "y" || a.names[f] == "z") && e > d.max_pos) d.max_pos = e;
        }
    return d;
}

//! A deck of inputs/ with overrides; output under the build tree, per test and rank count.
inline Config loadCase(const std::string& deck_rel, const std::string& name, std::vector<std::string> overrides) {
    const std::string dir = std::string(AMALGAM_BINARY_DIR) + "/tests/mpi_out/" + name + "_np" +
                            std::to_string(worldSize());
    overrides.push_back("output.dir=" + dir);
    return loadDeckFile(std::string(AMALGAM_SOURCE_DIR) + "/inputs/" + deck_rel, overrides);
}

inline Config loadText(const std::string& yaml, const std::string& name, std::vector<std::string> overrides = {}) {
    const std::string dir = std::string(AMALGAM_BINARY_DIR) + "/tests/mpi_out/" + name + "_np" +
                            std::to_string(worldSize());
    overrides.push_back("output.dir=" + dir);
    return loadDeckFromString(yaml, name + ".yaml", overrides);
}

//! A periodic shear box (3D, 16^3 = 4096 particles, periodic on all axes): the halves slide
//! past each other at +-2 m/s and drift in y and z, so particles cross the subdomains and the
//! periodic faces again and again.
inline const char* periodicShearDeck() {
    return R"(
domain: {dim: 3, lower: [0, 0, 0], upper: [0.4, 0.4, 0.4], periodic: [true, true, true]}
materials: {water: {rest_density: 1000, sound_speed: 30, viscosity: 1.0e-3}}
bodies:
  - {name: upper, kind: fluid, material: water, shape: {box: {lower: [0, 0, 0.2], upper: [0.4, 0.4, 0.4]}}, velocity: [2, 1, 0.5]}
  - {name: lower, kind: fluid, material: water, shape: {box: {lower: [0, 0, 0], upper: [0.4, 0.4, 0.2]}}, velocity: [-2, 1, 0.5]}
sph: {dx: 0.025, h_factor: 1.3, density: continuity}
time: {end: 1}
)";
}

} // namespace amalgam::mpitest
