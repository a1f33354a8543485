// SPDX-License-Identifier: BSD-3-Clause
// Benchmark of the elastoplastic solid: the paper's Table 2 scenes, timed per step on the GPU
// (the CUDA stepper, every stage on the device) or on the CPU path (Simulation::step, OpenMP),
// each at about the paper's particle count and at 10x:
//   jelly     inputs/12_jelly_drop_3d            (paper: ~50k particles, 9.6 ms/step on a GTX 1080)
//   column09  inputs/13 sand_column_a09.yaml      (paper: ~48k, 10.2 ms/step)
//   column20  inputs/13 sand_column_a20.yaml      (paper: ~100k, 15.0 ms/step)
// The counts are all particles (solid + walls); dx is chosen to hit them (the table below was
// fitted with --fit on the scene builder; --dx overrides). Walls are kept 3 layers thick at
// every dx (the decks' 3 layers at their own dx). The timed steps start after --warmup steps
// from the deck's initial state.
//
//   amalgam_bench_solid [--scenes jelly,column09,column20] [--scale 1,10] [--device cuda|cpu]
//                       [--variants tasks-chunked-kindtasks-qsolid,tasks,tasks-graph] [--steps 40] [--warmup 5]
//                       (variant names as gpu_util.hpp's parseVariant; queued = tasks for solids)
//                       [--dx jelly=0.01,column09=0.005] [--fit 1] [--count-only 1]
//
// Prints per run the particle counts, ms/step, particle-steps/s, device bytes per particle and
// (GPU) the split over the stages; then a table with the paper's GTX 1080 figure and the
// speed-up, (our particle-steps/s) / (the paper's particle count / the paper's ms/step).
#include "gpu_util.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solver/simulation.hpp>


#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

using namespace amalgam;
using namespace amalgam::gpu;
using namespace amalgam::gputest;

namespace {

std::string num(double v) {
    char b[64];
    std::snprintf(b, sizeof b, "%.10g", v);
    return b;
}

struct Scene {
    std::string name;
    std::string deck;            //!< below inputs/
    std::size_t paper_particles; //!< the paper's count (Table 2)
    double paper_ms;             //!< the paper's GTX 1080 ms/step
    double dx1, dx10;            //!< fitted lattice spacings for 1x and 10x the count
};

// dx fitted (--fit 1) to the counts: see the header; the counts they give are printed per run
const Scene kScenes[] = {
    {"jelly", "12_jelly_drop_3d/jelly_drop_3d.yaml", 50000, 9.6, 0.010545, 0.004239},         // 49866, 500239
    {"column09", "13_sand_column_3d/sand_column_a09.yaml", 48000, 10.2, 0.005371, 0.002114},  // 48096, 480696
    {"column20", "13_sand_column_3d/sand_column_a20.yaml", 100000, 15.0, 0.005258, 0.002118}, // 100324, 996392
};

//! Deck overrides for lattice spacing dx with walls 3 layers thick (and a rim 3 layers high
//! and wide), the decks' geometry otherwise.
std::vector<std::string> sceneOverrides(const Scene& sc, double dx) {
    const double t = 3 * dx;
    std::vector<std::string> o = {"sph.dx=" + num(dx), "output.dir=/tmp/amalgam_bench_solid"};
    if (sc.name == "jelly") {
        o.push_back("domain.lower=[-0.65, " + num(std::min(-0.04, -4 * dx)) + ", -0.35]");
        const std::string lo = "[" + num(-0.6 - t) + ", ", hi = "[" + num(0.6 + t) + ", ";
        o.push_back("bodies[3].shape={union: [{box: {lower: " + lo + num(-t) + ", " + num(-0.3 - t) + "], upper: " + hi +
                    "0, " + num(0.3 + t) + "]}}, {difference: [{box: {lower: " + lo + "0, " + num(-0.3 - t) +
                    "], upper: " + hi + num(t) + ", " + num(0.3 + t) +
                    "]}}, {box: {lower: [-0.6, 0, -0.3], upper: [0.6, " + num(t) + ", 0.3]}}]}]}");
        return o;
    }
    // sand columns: floor disc of radius R, symmetric lattice about x = z = 0
    const bool a20 = sc.name == "column20";
    const double R = a20 ? 0.395 : 0.285, half0 = a20 ? 0.42 : 0.31, top = a20 ? 0.23 : 0.12;
    const double half = dx * std::ceil(half0 / dx);
    o.push_back("domain.lower=[" + num(-half) + ", " + num(-4 * dx) + ", " + num(-half) + "]");
    o.push_back("domain.upper=[" + num(half) + ", " + num(top) + ", " + num(half) + "]");
    o.push_back("bodies[1].shape={union: [{cylinder: {center: [0, " + num(-t) + ", 0], radius: " + num(R) +
                ", length: " + num(t) + ", axis: y}}, {difference: [{cylinder: {center: [0, 0, 0], radius: " +
                num(R) + ", length: " + num(t) + ", axis: y}}, {cylinder: {center: [0, 0, 0], radius: " +
                num(R - t) + ", length: " + num(t) + ", axis: y}}]}]}");
    return o;
}

std::string sourceDir() {
    const char* e = std::getenv("AMALGAM_SOURCE_DIR");
    return e && *e ? e : AMALGAM_SOURCE_DIR;
}

Config sceneConfig(const Scene& sc, double dx) {
    return loadDeckFile(sourceDir() + "/inputs/" + sc.deck, sceneOverrides(sc, dx));
}

struct Counts {
    std::size_t total{0}, solid{0}, walls{0};
};
Counts countScene(const Config& cfg) {
    Counts c;
    const std::vector<std::size_t> n = countBodyParticles(cfg);
    for (std::size_t b = 0; b < n.size(); ++b) {
        c.total += n[b];
        if (cfg.bodies[b].kind == BodyKind::Solid) c.solid += n[b];
        if (cfg.bodies[b].kind == BodyKind::Boundary) c.walls += n[b];
    }
    return c;
}

//! dx whose total count is nearest `target` (n ~ dx^-3 steps from dx0, then the best seen).
double fitDx(const Scene& sc, double dx0, double target) {
    double dx = dx0, best = dx0, best_err = HUGE_VAL;
    for (int it = 0; it < 8; ++it) {
        const Counts c = countScene(sceneConfig(sc, dx));
        const double err = std::abs(double(c.total) - target) / target;
        std::printf("  fit %-9s dx = %.6g: %zu particles (%zu solid, %zu walls), %+.2f%%\n", sc.name.c_str(), dx,
                    c.total, c.solid, c.walls, 100 * (double(c.total) / target - 1));
        if (err < best_err) {
            best_err = err;
            best = dx;
        }
        if (err < 0.005) break;
        dx *= std::cbrt(double(c.total) / target);
        dx = std::round(dx * 1e6) / 1e6;
    }
    return best;
}

struct Result {
    std::string scene, variant;
    int scale{1};
    Counts n;
    double dx{0}, ms_step{0}, rate{0}, bytes{0};
    StageTimes split;
    const Scene* sc{nullptr};
};

void runGpu(Result& r, const Config& cfg, const FluidParams& fp, const Particles& scene, const Variant& v, int warmup,
            int steps) {
    auto gs = startedStepper(cfg, fp, scene, v.opt);
    CudaFluidStepper& g = *gs;
    std::string lim;
    double dt = stepOrExit(g, cfg, fp, warmup, g.computeTimeStep(lim), "warm-up");
    r.bytes = double(g.deviceBytes()) / double(r.n.total);
    const double t0 = now();
    dt = stepOrExit(g, cfg, fp, steps, dt, "timed"); // one synchronisation per step, as a run has
    const double t1 = now();
    r.ms_step = 1e3 * (t1 - t0) / steps;
    r.rate = double(r.n.total) * steps / (t1 - t0);
    if (!v.opt.use_graph) {
        g.setTimeStages(true);
        g.resetStageTimes();
        stepOrExit(g, cfg, fp, std::max(5, steps / 4), dt, "split");
        r.split = g.stageTimes();
    }
}

void runCpu(Result& r, const Config& cfg, const Communicator& comm, int warmup, int steps) {
    Simulation sim(cfg, comm);
    sim.initialize();
    for (int s = 0; s < warmup; ++s) sim.step();
    const double t0 = now();
    for (int s = 0; s < steps; ++s) sim.step();
    const double t1 = now();
    r.ms_step = 1e3 * (t1 - t0) / steps;
    r.rate = double(r.n.total) * steps / (t1 - t0);
}

void printSplit(const Result& r) {
    const StageTimes& t = r.split;
    if (t.steps == 0) return;
    const double s = double(t.steps), tot = t.total();
    auto pc = [&](double v) { return tot > 0 ? 100.0 * v / tot : 0.0; };
    std::printf("  split [ms/step] %-12s rebuild %.3f (sort %.3f) walls %.3f predict %.3f correction %.3f "
                "forces %.3f correct %.3f kick %.3f final %.3f checks %.3f copies %.3f | sum %.3f\n",
                r.variant.c_str(), (t.keys + t.sort + t.ranges + t.reorder) / s, t.sort / s, (t.eos + t.walls) / s,
                t.solid_predict / s, t.solid_correction / s, t.forces / s, t.solid_correct / s, t.kick_drift / s,
                t.final_kick / s, t.checks / s, t.copies / s, tot / s);
    std::printf("  split [%%]       %-12s forces %.1f correction %.1f walls %.1f rebuild %.1f predict+correct %.1f "
                "other %.1f\n",
                r.variant.c_str(), pc(t.forces), pc(t.solid_correction), pc(t.eos + t.walls),
                pc(t.keys + t.sort + t.ranges + t.reorder), pc(t.solid_predict + t.solid_correct),
                pc(t.kick_drift + t.final_kick + t.checks + t.copies + t.density + t.halo));
}

} // namespace

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    std::vector<std::string> scenes = {"jelly", "column09", "column20"};
    // the app's defaults (chunked reorder, kind tasks, queued solid pass) and the reference
    std::vector<std::string> variants = {"tasks-chunked-kindtasks-qsolid", "tasks"};
    std::vector<int> scales = {1, 10};
    std::string device = "cuda";
    std::map<std::string, double> dx_set;
    int steps = 40, warmup = 5;
    bool fit = false, count_only = false;
    Args args{argc, argv};
    std::string a;
    while (args.next(a)) {
        auto next = [&]() { return args.value(a); };
        if (a == "--scenes") scenes = split(next());
        else if (a == "--scale") {
            scales.clear();
            for (const std::string& s : split(next())) scales.push_back(std::atoi(s.c_str()));
        } else if (a == "--device") device = next();
        else if (a == "--variants") variants = split(next());
        else if (a == "--steps") steps = std::max(1, std::atoi(next().c_str()));
        else if (a == "--warmup") warmup = std::max(0, std::atoi(next().c_str()));
        else if (a == "--fit") fit = std::atoi(next().c_str()) != 0;
        else if (a == "--count-only") count_only = std::atoi(next().c_str()) != 0;
        else if (a == "--dx") {
            for (const std::string& kv : split(next())) {
                const auto parts = split(kv, '=');
                if (parts.size() != 2) {
                    std::fprintf(stderr, "bench: --dx takes scene=value[,scene=value]\n");
                    return 2;
                }
                dx_set[parts[0]] = std::atof(parts[1].c_str());
            }
        } else {
            std::fprintf(stderr, "bench: unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    if (device != "cuda" && device != "cpu") {
        std::fprintf(stderr, "bench: --device cuda|cpu\n");
        return 2;
    }
    const bool gpu = device == "cuda" && !count_only;
    std::string why;
    if (gpu && !cudaDeviceAvailable(&why)) {
        std::printf("no CUDA device: skipping the benchmark (%s); --device cpu times the CPU path\n", why.c_str());
        return 77;
    }
    Communicator comm;
    if (gpu)
        std::printf("amalgam solid benchmark: GPU %s, %s precision\n", cudaDeviceDescription().c_str(),
                    AMALGAM_DOUBLE_PRECISION ? "double" : "single");
    else
        std::printf("amalgam solid benchmark: CPU path (Simulation::step, OpenMP threads: OMP_NUM_THREADS), %s "
                    "precision\n",
                    AMALGAM_DOUBLE_PRECISION ? "double" : "single");
    if (!gpu) variants = {"cpu"};
    std::vector<Result> all;
    for (const std::string& name : scenes) {
        const Scene* sc = nullptr;
        for (const Scene& s : kScenes)
            if (s.name == name) sc = &s;
        if (!sc) {
            std::fprintf(stderr, "bench: unknown scene %s (jelly, column09, column20)\n", name.c_str());
            return 2;
        }
        for (int scale : scales) {
            double dx = scale == 10 ? sc->dx10 : sc->dx1;
            if (scale != 1 && scale != 10) dx = sc->dx1 / std::cbrt(double(scale));
            const std::string key = name + (scale == 1 ? "" : "x" + std::to_string(scale));
            if (dx_set.count(key)) dx = dx_set[key];
            else if (scale == 1 && dx_set.count(name)) dx = dx_set[name];
            if (fit) dx = fitDx(*sc, dx, double(sc->paper_particles) * scale);
            const Config cfg = sceneConfig(*sc, dx);
            Result base;
            base.scene = name;
            base.scale = scale;
            base.dx = dx;
            base.sc = sc;
            base.n = countScene(cfg);
            std::printf("\n%s x%d: dx = %.6g m, %zu particles (%zu solid, %zu walls; target %zu)\n", name.c_str(), scale,
                        dx, base.n.total, base.n.solid, base.n.walls, sc->paper_particles * scale);
            if (count_only) continue;
            Simulation sim(cfg, comm); // the FluidParams (and the CPU run)
            Particles scene;
            if (gpu) buildScene(cfg, comm, scene);
            for (const std::string& vn : variants) {
                Result r = base;
                r.variant = vn;
                if (gpu) runGpu(r, cfg, sim.fluidParams(), scene, parseVariant(vn), warmup, steps);
                else runCpu(r, cfg, comm, warmup, steps);
                std::printf("  %-12s %9zu particles  %9.3f ms/step  %.3e particle-steps/s", r.variant.c_str(),
                            r.n.total, r.ms_step, r.rate);
                if (gpu) std::printf("  %6.1f B/particle (own)", r.bytes);
                std::printf("\n");
                printSplit(r);
                all.push_back(r);
            }
        }
    }
    if (!all.empty()) {
        std::printf("\n| scene | particles (solid) | dx [m] | %s | ms/step | particle-steps/s | paper GTX 1080 ms/step "
                    "(particles) | speed-up |\n|---|---|---|---|---|---|---|---|\n",
                    gpu ? "variant" : "device");
        for (const Result& r : all) {
            const double paper_rate = double(r.sc->paper_particles) / (1e-3 * r.sc->paper_ms);
            std::printf("| %s x%d | %zu (%zu) | %.5g | %s | %.3f | %.3e | %.1f (%zuk) | %.2f |\n", r.scene.c_str(),
                        r.scale, r.n.total, r.n.solid, r.dx, r.variant.c_str(), r.ms_step, r.rate, r.sc->paper_ms,
                        r.sc->paper_particles / 1000, r.rate / paper_rate);
        }
        std::printf("speed-up = (particle-steps/s here) / (the paper's particles / its ms per step on a GTX 1080)\n");
    }
    return 0;
}
