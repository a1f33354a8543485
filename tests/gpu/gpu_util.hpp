// SPDX-License-Identifier: BSD-3-Clause
//! \file gpu_util.hpp
//! \brief Helpers of the GPU tests and benchmark programs (no Catch2 here; gpu_compare.hpp adds
//! the test-only ones): wall clock, comma lists, the stepper variants by name, the command-line
//! reader, a started stepper, device steps that stop the program on a failed check.
#pragma once

#include <amalgam/deck/config.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace amalgam::gputest {

inline double now() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

inline std::vector<std::string> split(const std::string& s, char sep = ',') {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, sep))
        if (!item.empty()) out.push_back(item);
    return out;
}

//! A stepper configuration by name: plain | tasks | queued (the loop mode; a solid deck runs
//! its neighbour passes over cell tasks in both task modes), "-fast" for the fast-math
//! kernels, "-graph" for CUDA-graph replay.
struct Variant {
    std::string name;
    gpu::StepperOptions opt;
};

inline Variant parseVariant(const std::string& name) {
    Variant v;
    v.name = name;
    if (name.rfind("plain", 0) == 0) v.opt.loop = gpu::LoopMode::PerParticle;
    else if (name.rfind("tasks", 0) == 0) v.opt.loop = gpu::LoopMode::CellTasks;
    else if (name.rfind("packed", 0) == 0) v.opt.loop = gpu::LoopMode::CellTasksPacked;
    else v.opt.loop = gpu::LoopMode::CellTasksQueued;
    v.opt.fast_math = name.find("-fast") != std::string::npos;
    v.opt.use_graph = name.find("-graph") != std::string::npos;
    // "-chunked": small scenes gather eight fields per launch at each rebuild (default: one per field)
    if (name.find("-chunked") != std::string::npos) v.opt.fused_gather_max = gpu::kChunkedReorderMax;
    // "-kindtasks": the passes walk tasks of one kind's slots (default: tasks of all slots)
    if (name.find("-kindtasks") != std::string::npos) v.opt.kind_tasks = true;
    // "-dyn": warps take their cell tasks from a counter (default: static round robin)
    if (name.find("-dyn") != std::string::npos) v.opt.dynamic_tasks = true;
    // "-rN": a device grid of reach N (cells of support / N, strip tasks; StepperOptions::cell_reach)
    for (std::size_t rr = name.find("-r"); rr != std::string::npos; rr = name.find("-r", rr + 2))
        if (rr + 2 < name.size() && std::isdigit(static_cast<unsigned char>(name[rr + 2])))
            v.opt.cell_reach = name[rr + 2] - '0';
    // "-lean": the packed pass's lean pair policy (StepperOptions::lean_pairs)
    if (name.find("-lean") != std::string::npos) v.opt.lean_pairs = true;
    // "-qwalls": the wall pass over the queued neighbour loop
    if (name.find("-qwalls") != std::string::npos) v.opt.queued_walls = true;
    // "-qsolid": a solid deck's fused force pass over the queued neighbour loop
    if (name.find("-qsolid") != std::string::npos) v.opt.queued_solid = true;
    // "-splitN": a solid deck's correction and force passes, each task's loops split over N
    // warps
    const std::size_t sp = name.find("-split");
    if (sp != std::string::npos) v.opt.solid_split = static_cast<std::uint32_t>(std::stoul(name.substr(sp + 6)));
    // "-drainN": the queued loops' drain (StepperOptions::queue_drain), e.g. -drain24 for the
    // full drain of the scheme before the partial drains
    const std::size_t d = name.find("-drain");
    if (d != std::string::npos) v.opt.queue_drain = static_cast<std::uint32_t>(std::stoul(name.substr(d + 6)));
    return v;
}

//! Walks argv: `while (args.next(a))`, and `args.value(a)` for the value of option a (the
//! program exits with 2 when it is missing).
struct Args {
    int argc;
    char** argv;
    int k{0};
    bool next(std::string& a) {
        if (++k >= argc) return false;
        a = argv[k];
        return true;
    }
    std::string value(const std::string& a) {
        if (k + 1 >= argc) {
            std::fprintf(stderr, "bench: %s needs a value\n", a.c_str());
            std::exit(2);
        }
        return argv[++k];
    }
};

//! A stepper with these options, loaded with `p` and evaluated (rebuild + forces), as a run
//! starts.
inline std::unique_ptr<gpu::CudaFluidStepper> startedStepper(const Config& cfg, const FluidParams& fp,
                                                             const Particles& p, gpu::StepperOptions opt = {}) {
    auto g = std::make_unique<gpu::CudaFluidStepper>(cfg, fp, opt);
    g->upload(p);
    g->evaluate();
    return g;
}

//! `count` device steps from dt, each next dt from the step's maxima (one synchronisation per
//! step, as a run has); a failed check ends the program (exit 1). Returns the next dt.
inline double stepOrExit(gpu::CudaFluidStepper& g, const Config& cfg, const FluidParams& fp, int count, double dt,
                         const char* what) {
    std::string lim;
    for (int s = 0; s < count; ++s) {
        const gpu::StepReport rep = g.step(dt);
        if (!rep.ok()) {
            std::fprintf(stderr, "bench: check failed in %s step %d\n", what, s);
            std::exit(1);
        }
        dt = timeStepFromMaxima(cfg, fp, std::sqrt(rep.maxima.vmax2), std::sqrt(rep.maxima.amax2), lim);
    }
    return dt;
}

} // namespace amalgam::gputest
