// SPDX-License-Identifier: BSD-3-Clause
// GPU benchmark: the SPHERIC Test 2 dam break (inputs/03_dambreak_3d_spheric, Wendland C2,
// h = 2 dx so the support is 4 dx, walls 4 layers thick) at the lattice spacings given, fluid +
// walls, all stages on the device. Prints, per spacing and variant: particles, ms/step,
// particle-steps/s, bytes of GPU memory per particle (cudaMemGetInfo and own accounting), the
// split of the step over the stages (cudaEvents), neighbour statistics and the floor of the
// force pass (flops against the measured FMA rate).
//
//   amalgam_bench_gpu --dx 0.0105,0.0058 [--steps 40] [--warmup 5] [--layers 4]
//                     [--variants packed-kindtasks-dyn-r3-drain16-lean,queued-kindtasks-dyn-r3-drain16,...]
//                     [--small 1] [--ceilings 1]
//
// Variant names: plain | tasks | queued | packed (loop mode), with "-fast" for the fast-math kernels and
// "-graph" for CUDA-graph replay, "-chunked" for small scenes gathering eight fields per launch
// at each rebuild (StepperOptions::fused_gather_max; default one launch per field), "-kindtasks"
// for the density, wall and force passes over tasks of the fluid, or the wall, slots of each
// cell (StepperOptions::kind_tasks; default tasks of all slots), "-dyn" for warps taking their
// tasks from a counter (StepperOptions::dynamic_tasks; default static round robin), "-rN" for
// the device grid of reach N (cells of support / N, strip tasks; StepperOptions::cell_reach;
// default 1), "-drainN" for the queued loops' drain (StepperOptions::queue_drain; default 8),
// "-qwalls" for the queued wall pass (StepperOptions::queued_walls; default the plain one),
// "-lean" for the packed pass's lean pair policy (StepperOptions::lean_pairs; the queued pass
// ignores it).
#include "gpu_util.hpp"
#include "spheric_deck.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solver/simulation.hpp>

#include <cuda_runtime.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

using namespace amalgam;
using namespace amalgam::gpu;
using namespace amalgam::gputest;

namespace {

// Floating-point operations counted from the source (include/amalgam/fluid/interact.hpp,
// sph/kernel.hpp, neighbor/cell_grid.hpp) for the dam-break configuration (alpha > 0,
// delta > 0, mu = 0): a candidate costs x_ij and r^2 and the compare; a fluid-fluid pair in
// fluidPairOf about 55 (one division, one square root; the particles' own quotients come with
// the points, counted once per particle, not per pair); a fluid neighbour in wallPair about 26.
constexpr double kFlopsCandidate = 9;
constexpr double kFlopsFluidPair = 55;
constexpr double kFlopsWallPair = 26;

struct Result {
    std::string variant;
    std::size_t n{0}, n_fluid{0};
    double dx{0};
    double ms_step{0};
    double rate{0};
    double bytes_meminfo{0}, bytes_own{0};
    StageTimes split;
    NeighborStats stats;
};

Result runCase(const Config& cfg, const FluidParams& fp, const Particles& scene, const Variant& v, int warmup,
               int steps) {
    Result r;
    r.variant = v.name;
    r.n = scene.n_owned;
    r.dx = cfg.sph.dx;
    for (std::size_t i = 0; i < scene.n_owned; ++i) r.n_fluid += scene.kind[i] == kFluid ? 1 : 0;
    cudaDeviceSynchronize();
    std::size_t free0 = 0, total = 0;
    cudaMemGetInfo(&free0, &total);
    {
        CudaFluidStepper g(cfg, fp, v.opt);
        g.upload(scene);
        g.evaluate();
        std::string lim;
        double dt = g.computeTimeStep(lim);
        dt = stepOrExit(g, cfg, fp, warmup, dt, "warm-up");
        std::size_t free1 = 0;
        cudaMemGetInfo(&free1, &total);
        r.bytes_meminfo = double(free0 - free1) / double(r.n);
        r.bytes_own = double(g.deviceBytes()) / double(r.n);
        // timed steps (one synchronisation per step, as a run has)
        const double t0 = now();
        dt = stepOrExit(g, cfg, fp, steps, dt, "timed");
        const double t1 = now();
        r.ms_step = 1e3 * (t1 - t0) / steps;
        r.rate = double(r.n) / ((t1 - t0) / steps);
        // the split, in a second pass with events
        if (!v.opt.use_graph) {
            g.setTimeStages(true);
            g.resetStageTimes();
            const int split_steps = std::max(5, steps / 4);
            for (int s = 0; s < split_steps; ++s) {
                const StepReport rep = g.step(dt);
                dt = timeStepFromMaxima(cfg, fp, std::sqrt(rep.maxima.vmax2), std::sqrt(rep.maxima.amax2), lim);
            }
            r.split = g.stageTimes();
            g.setTimeStages(false);
        }
        r.stats = g.neighborStats();
    }
    return r;
}

void printSplit(const Result& r) {
    const StageTimes& t = r.split;
    if (t.steps == 0) return;
    const double s = double(t.steps);
    const double tot = t.total();
    auto pc = [&](double v) { return 100.0 * v / tot; };
    std::printf("  split [ms/step] %-16s keys %.3f sort %.3f ranges+tasks %.3f reorder %.3f density %.3f eos %.3f "
                "walls %.3f forces %.3f kick %.3f final %.3f checks %.3f copies %.3f | sum %.3f\n",
                r.variant.c_str(), t.keys / s, t.sort / s, t.ranges / s, t.reorder / s, t.density / s, t.eos / s,
                t.walls / s, t.forces / s, t.kick_drift / s, t.final_kick / s, t.checks / s, t.copies / s, tot / s);
    std::printf("  split [%%]       %-16s forces %.1f walls %.1f sort %.1f reorder %.1f ranges %.1f other %.1f\n",
                r.variant.c_str(), pc(t.forces), pc(t.walls), pc(t.sort), pc(t.reorder), pc(t.ranges),
                pc(tot - t.forces - t.walls - t.sort - t.reorder - t.ranges));
}

} // namespace

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    std::vector<double> dxs = {0.0105, 0.0058};
    // the app's defaults first (single: packed + kind tasks + dynamic tasks on the grid of reach
    // 3 with the drain of 16 and the lean pairs; double: the queued pass there, which ignores
    // lean), the same with fast math, without the lean pairs, on the grid of reach 2 and on
    // cells of the support (reach 1), then the StepperOptions reference modes
    std::vector<std::string> variants = {"packed-kindtasks-dyn-r3-drain16-lean", "queued-kindtasks-dyn-r3-drain16",
                                         "packed-fast-kindtasks-dyn-r3-drain16-lean",
                                         "packed-kindtasks-dyn-r3-drain16", "packed-kindtasks-dyn-r2-drain16-lean",
                                         "packed-kindtasks-dyn", "packed", "queued"};
    int steps = 40, warmup = 5, layers = 4;
    bool small = true, ceilings = true;
    Args args{argc, argv};
    std::string a;
    while (args.next(a)) {
        auto next = [&]() { return args.value(a); };
        if (a == "--dx") {
            dxs.clear();
            for (auto& s : split(next())) dxs.push_back(std::atof(s.c_str()));
        } else if (a == "--variants") variants = split(next());
        else if (a == "--steps") steps = std::atoi(next().c_str());
        else if (a == "--warmup") warmup = std::atoi(next().c_str());
        else if (a == "--layers") layers = std::atoi(next().c_str());
        else if (a == "--small") small = std::atoi(next().c_str()) != 0;
        else if (a == "--ceilings") ceilings = std::atoi(next().c_str()) != 0;
        else {
            std::fprintf(stderr, "bench: unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    std::string why;
    if (!cudaDeviceAvailable(&why)) {
        std::printf("no CUDA device: skipping the benchmark (%s)\n", why.c_str());
        return 77;
    }
    Communicator comm;
    std::printf("amalgam GPU benchmark: %s, %s precision\n", cudaDeviceDescription().c_str(),
                AMALGAM_DOUBLE_PRECISION ? "double" : "single");
    DeviceCeilings ceil;
    if (ceilings) {
        ceil = measureDeviceCeilings();
        std::printf("ceilings: copy %.0f GB/s (read+write), FMA fp32 %.1f TFLOP/s, fp64 %.1f TFLOP/s\n",
                    ceil.copy_bytes_per_s * 1e-9, ceil.fp32_flops * 1e-12, ceil.fp64_flops * 1e-12);
    }
    const double fma_rate = AMALGAM_DOUBLE_PRECISION ? ceil.fp64_flops : ceil.fp32_flops;
    const char* src_env = std::getenv("AMALGAM_SOURCE_DIR");
    const std::string src = src_env && *src_env ? src_env : AMALGAM_SOURCE_DIR;
    const std::string deck = src + "/inputs/03_dambreak_3d_spheric/dambreak_3d.yaml";
    std::vector<Result> all;
    for (double dx : dxs) {
        auto ov = gputest::sphericOverrides(dx, layers);
        ov.push_back("output.dir=/tmp/amalgam_bench_output");
        const Config cfg = loadDeckFile(deck, ov);
        Simulation sim(cfg, comm); // for the FluidParams only (no scene is built)
        Particles scene;
        const double tb = now();
        buildScene(cfg, comm, scene);
        std::printf("\ndx = %.5g m: %zu particles (built in %.1f s)\n", dx, scene.n_owned, now() - tb);
        for (const std::string& vn : variants) {
            const Result r = runCase(cfg, sim.fluidParams(), scene, parseVariant(vn), warmup, steps);
            std::printf("  %-16s %9zu particles (%zu fluid)  %8.3f ms/step  %.3e particle-steps/s  %6.1f B/particle "
                        "(meminfo) %6.1f B/particle (own)\n",
                        r.variant.c_str(), r.n, r.n_fluid, r.ms_step, r.rate, r.bytes_meminfo, r.bytes_own);
            printSplit(r);
            all.push_back(r);
        }
        // floor of the neighbour passes from the measured neighbour statistics
        const Result& r0 = all.back();
        const NeighborStats& st = r0.stats;
        const double nf = double(r0.n_fluid), nw = double(r0.n - r0.n_fluid);
        const double flops_forces = nf * (st.candidates_per_particle * kFlopsCandidate +
                                          st.neighbors_per_particle * kFlopsFluidPair);
        const double flops_walls = nw * (st.candidates_per_particle * kFlopsCandidate +
                                         st.neighbors_per_particle * 0.5 * kFlopsWallPair);
        std::printf("  neighbours: %.1f candidates scanned and %.1f within the support per particle (fluid %.0f%%)\n",
                    st.candidates_per_particle, st.neighbors_per_particle, 100 * st.fluid_fraction);
        if (fma_rate > 0) {
            // flop floor: flops / FMA rate (2 flops per FMA); issue floor: one FP instruction per
            // flop, i.e. flops / (FMA rate / 2) (few of these operations are FMAs)
            std::printf("  floor forces: %.3g flop -> %.3f ms at the FMA rate, %.3f ms at one op per lane-cycle\n",
                        flops_forces, 1e3 * flops_forces / fma_rate, 2e3 * flops_forces / fma_rate);
            std::printf("  floor walls:  %.3g flop -> %.3f ms at the FMA rate, %.3f ms at one op per lane-cycle\n",
                        flops_walls, 1e3 * flops_walls / fma_rate, 2e3 * flops_walls / fma_rate);
            const double bytes = double(r0.n) * (11 + 8) * sizeof(real);
            std::printf("  floor memory: %.3g B (every field read once, the updated ones written once) -> %.3f ms\n",
                        bytes, 1e3 * bytes / ceil.copy_bytes_per_s);
        }
    }
    if (small) {
        // small, launch-bound scenes: eager launches against graph replay
        std::printf("\nsmall scenes (launch-bound): eager vs CUDA graph\n");
        struct Small {
            const char* name;
            std::string deck;
            std::vector<std::string> ov;
        };
        std::vector<Small> smalls = {
            {"2d dam break dx=0.025", src + "/inputs/01_dambreak_2d/dambreak_2d.yaml",
             {"output.dir=/tmp/amalgam_bench_output"}},
            {"3d spheric dx=0.04", deck, gputest::sphericOverrides(0.04, 4)},
            {"3d spheric dx=0.02", deck, gputest::sphericOverrides(0.02, 4)},
        };
        smalls[1].ov.push_back("output.dir=/tmp/amalgam_bench_output");
        smalls[2].ov.push_back("output.dir=/tmp/amalgam_bench_output");
        for (const Small& s : smalls) {
            const Config cfg = loadDeckFile(s.deck, s.ov);
            Simulation sim(cfg, comm);
            Particles scene;
            buildScene(cfg, comm, scene);
            for (const char* vn : {"queued-fast", "queued-fast-graph"}) {
                const Result r = runCase(cfg, sim.fluidParams(), scene, parseVariant(vn), warmup, 4 * steps);
                std::printf("  %-24s %-18s %8zu particles  %8.4f ms/step  %.3e particle-steps/s\n", s.name,
                            r.variant.c_str(), r.n, r.ms_step, r.rate);
                if (r.split.steps) printSplit(r);
            }
        }
    }
    // summary table
    std::printf("\n| particles | fluid | dx [m] | variant | ms/step | particle-steps/s | B/particle (meminfo) | B/particle "
                "(own) | forces ms | walls ms | rebuild ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (const Result& r : all) {
        const double s = r.split.steps ? double(r.split.steps) : 1;
        std::printf("| %zu | %zu | %.5g | %s | %.3f | %.3e | %.1f | %.1f | %.3f | %.3f | %.3f |\n", r.n, r.n_fluid,
                    r.dx, r.variant.c_str(), r.ms_step, r.rate, r.bytes_meminfo, r.bytes_own, r.split.forces / s,
                    r.split.walls / s, (r.split.keys + r.split.sort + r.split.ranges + r.split.reorder) / s);
    }
    return 0;
}
