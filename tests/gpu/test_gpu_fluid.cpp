// SPDX-License-Identifier: BSD-3-Clause
// GPU against CPU, stage by stage and step by step, on the same particles: the CPU Simulation
// is the oracle. Differences are max-norm relative over the compared particles (matched by
// global id): max_i |gpu_i - cpu_i| / max_i |cpu_i|, Euclidean for vectors. Every comparison
// prints a GPUCMP line with the measured numbers.
#include <catch2/catch.hpp>

#include "gpu_compare.hpp"

#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/solver/simulation.hpp>

#include <cstring>
#include <initializer_list>
#include <iterator>
#include <limits>
#include <memory>

using namespace amalgam;
using namespace amalgam::gputest;
using gpu::CudaFluidStepper;
using gpu::LoopMode;
using gpu::StepperOptions;

namespace {

const LoopMode kModes[] = {LoopMode::PerParticle, LoopMode::CellTasks, LoopMode::CellTasksQueued,
                           LoopMode::CellTasksPacked};

struct Case {
    std::string name;
    Config cfg;
};

std::vector<Case> stageCases() {
    return {
        {"2d dam break", deck2d()},
        {"3d spheric dx=0.04", deck3d()},
        {"2d summation+viscous", deck2d({"sph.density=summation", "materials.water.viscosity=0.05"})},
    };
}

std::unique_ptr<Simulation> makeSim(const Config& cfg) {
    auto sim = std::make_unique<Simulation>(cfg, comm());
    sim->initialize();
    return sim;
}

bool sameBits(const void* a, const void* b, std::size_t bytes) { return std::memcmp(a, b, bytes) == 0; }

// Two runs of the same particles left the same owned state, bit for bit: ids, x, v, rho, p, and
// the fields `more` names (e.g. &Particles::ax).
void checkSameBits(const Particles& a, const Particles& b, std::initializer_list<std::vector<real> Particles::*> more) {
    REQUIRE(a.n_owned == b.n_owned);
    CHECK(a.id == b.id);
    const std::size_t bytes = a.n_owned * sizeof(real);
    for (auto f : {&Particles::x, &Particles::vx, &Particles::rho, &Particles::p}) {
        INFO("field " << (f == &Particles::x ? "x" : f == &Particles::vx ? "vx" : f == &Particles::rho ? "rho" : "p"));
        CHECK(sameBits((a.*f).data(), (b.*f).data(), bytes));
    }
    for (auto f : more) CHECK(sameBits((a.*f).data(), (b.*f).data(), bytes));
}

// Compare everything `steps` whole steps produce (stepTol; x in units of dx; in single precision
// beyond one step only x, v and rho are asserted, the rest reported: see stateOnly).
void compareState(const std::string& ctx, const Particles& g, const Particles& c, int steps, bool fast, real dx) {
    const double tol = stepTol(steps, fast);
    const bool all = !stateOnly(steps, fast);
    checkPositions(ctx, g, c, tol, dx);
    checkDiff(ctx, diffVector("v", g, c, &Particles::vx, &Particles::vy, &Particles::vz, Only::Fluid), tol);
    checkDiff(ctx, diffScalar("rho", g, c, &Particles::rho), tol);
    checkDiff(ctx, diffScalar("p", g, c, &Particles::p), tol, all);
    checkDiff(ctx, diffVector("a", g, c, &Particles::ax, &Particles::ay, &Particles::az, Only::Fluid), tol, all);
    checkDiff(ctx, diffScalar("drho", g, c, &Particles::drho, Only::Fluid), tol, all);
}

} // namespace

TEST_CASE("GPU neighbour rebuild gives the CPU (cell, id) order and moves every field exactly", "[fluid][gpu]") {
    for (Case& k : stageCases()) {
        auto sim = makeSim(k.cfg);
        Particles& p = sim->particles();
        REQUIRE(p.n_ghost == 0);
        perturbFluid(p, k.cfg.sph.dx, real(0.4), real(0.1), 7);
        Particles cpu = shuffleAndIndex(*sim, 11);
        for (LoopMode mode : kModes) {
            StepperOptions opt;
            opt.loop = mode;
            Particles gp = rebuiltOnDevice(k.cfg, sim->fluidParams(), p, opt);
            INFO(k.name << " " << modeName(mode));
            REQUIRE(gp.n_owned == cpu.n_owned);
            CHECK(gp.id == cpu.id);
            auto cf = cpu.coreRealFields();
            auto gf = gp.coreRealFields();
            for (std::size_t q = 0; q < cf.size(); ++q) {
                INFO("field " << cf[q].name);
                CHECK(sameBits(cf[q].data->data(), gf[q].data->data(), cpu.n_owned * sizeof(real)));
            }
            CHECK(gp.kind == cpu.kind);
            CHECK(gp.material == cpu.material);
            std::printf("GPUCMP %-44s rebuild: %zu particles, (cell, id) order and fields identical: %s\n",
                        (k.name + " " + modeName(mode)).c_str(), cpu.n_owned, gp.id == cpu.id ? "yes" : "NO");
        }
    }
}

TEST_CASE("GPU stages (density, walls, forces) match the CPU stages", "[fluid][gpu]") {
    for (Case& k : stageCases()) {
        // grids of reach 2 and 3 (cells of support / reach, strip tasks: of all slots in the
        // plain cell-task mode, of each kind's slots in the queued ones, taken dynamically at 3)
        for (int reach : {1, 2, 3})
        for (LoopMode mode : kModes) {
            for (bool fast : {false, true}) {
                if (fast && (AMALGAM_DOUBLE_PRECISION || mode < LoopMode::CellTasksQueued)) continue;
                auto sim = makeSim(k.cfg);
                perturbFluid(sim->particles(), k.cfg.sph.dx, real(0.2), real(0.2), 3);
                StepperOptions opt;
                opt.loop = mode;
                opt.fast_math = fast;
                opt.cell_reach = reach;
                opt.kind_tasks = reach > 1 && mode >= LoopMode::CellTasksQueued;
                opt.dynamic_tasks = reach == 3;
                CudaFluidStepper g(k.cfg, sim->fluidParams(), opt);
                g.upload(sim->particles());
                const std::string ctx = k.name + " " + modeName(mode) + (fast ? " fast" : "") +
                                        (reach > 1 ? " reach " + std::to_string(reach) : std::string());
                const double tol = stageTol(fast);
                INFO(ctx);
                sim->rebuildNeighbors();
                g.rebuildNeighbors();
                Particles gp;
                if (k.cfg.sph.density == DensityMethod::Summation) {
                    sim->computeDensitySummation();
                    g.computeDensitySummation();
                    g.download(gp);
                    checkDiff(ctx + " density", diffScalar("rho", gp, sim->particles(), &Particles::rho, Only::Fluid),
                              tol);
                }
                sim->computeWalls();
                g.computeWalls();
                g.download(gp);
                const Particles& c = sim->particles();
                checkDiff(ctx + " walls", diffScalar("p", gp, c, &Particles::p), tol);
                checkDiff(ctx + " walls", diffScalar("rho_wall", gp, c, &Particles::rho, Only::Boundary), tol);
                checkDiff(ctx + " walls", diffScalar("m_wall", gp, c, &Particles::m, Only::Boundary), tol);
                sim->computeForces();
                g.computeForces();
                g.download(gp);
                checkDiff(ctx + " forces",
                          diffVector("a", gp, c, &Particles::ax, &Particles::ay, &Particles::az, Only::Fluid), tol);
                checkDiff(ctx + " forces", diffScalar("drho", gp, c, &Particles::drho, Only::Fluid), tol);
                // the time step from the device maxima
                std::string lc, lg;
                const double dc = sim->computeTimeStep(lc), dg = g.computeTimeStep(lg);
                std::printf("GPUCMP %-44s dt cpu %.17g gpu %.17g (%s/%s) rel %.3e\n", ctx.c_str(), dc, dg, lc.c_str(),
                            lg.c_str(), std::abs(dg - dc) / dc);
                CHECK(lc == lg);
                CHECK(std::abs(dg - dc) <= tol * dc);
            }
        }
    }
}

TEST_CASE("Loop modes and the CUDA graph give the same sums", "[fluid][gpu]") {
    const Config cfg = deck3d();
    auto sim = makeSim(cfg);
    perturbFluid(sim->particles(), cfg.sph.dx, real(0.2), real(0.2), 5);
    std::vector<Particles> out;
    for (LoopMode mode : kModes) {
        StepperOptions opt;
        opt.loop = mode;
        CudaFluidStepper g(cfg, sim->fluidParams(), opt);
        g.upload(sim->particles());
        g.evaluate();
        Particles gp;
        g.download(gp);
        out.push_back(gp);
    }
    // the mappings run the same per-particle body (the queued one recomputes x_ij and r^2 with
    // the same expressions); the compiler may contract differently per kernel, so compare to
    // the tolerance and report whether the bits agree
    for (int m = 1; m < int(std::size(kModes)); ++m) {
        const std::string ctx = std::string("3d ") + modeName(kModes[m]) + " vs per-particle";
        const Diff da = diffVector("a", out[m], out[0], &Particles::ax, &Particles::ay, &Particles::az, Only::Fluid);
        const Diff dd = diffScalar("drho", out[m], out[0], &Particles::drho, Only::Fluid);
        const Diff dp = diffScalar("p", out[m], out[0], &Particles::p);
        for (const Diff& d : {da, dd, dp}) checkDiff(ctx, d, kTol);
        std::printf("GPUCMP %-44s bitwise equal: a %s drho %s p %s\n", ctx.c_str(),
                    sameBits(out[0].ax.data(), out[m].ax.data(), out[0].n_owned * sizeof(real)) ? "yes" : "no",
                    sameBits(out[0].drho.data(), out[m].drho.data(), out[0].n_owned * sizeof(real)) ? "yes" : "no",
                    sameBits(out[0].p.data(), out[m].p.data(), out[0].n_owned * sizeof(real)) ? "yes" : "no");
    }

    // graph replay and eager launches, the chunked reorder and one gather per field: bitwise
    const std::vector<Particles> res = stepLaunchVariants(cfg, sim->fluidParams(), sim->particles(), 10);
    for (std::size_t k = 1; k < res.size(); ++k) {
        INFO(launchVariantName(k) << " vs " << launchVariantName(0));
        CHECK(res[0].id == res[k].id);
        CHECK(sameBits(res[0].x.data(), res[k].x.data(), res[0].n_owned * sizeof(real)));
        CHECK(sameBits(res[0].vx.data(), res[k].vx.data(), res[0].n_owned * sizeof(real)));
        CHECK(sameBits(res[0].rho.data(), res[k].rho.data(), res[0].n_owned * sizeof(real)));
    }
}

TEST_CASE("Tasks of one kind's slots and tasks taken dynamically give the sums of all-slot tasks, bitwise",
          "[fluid][gpu]") {
    // the density, wall and force passes over the fluid (wall) slots of each cell only
    // (StepperOptions::kind_tasks) run the same per-particle sums in the same order; so do
    // warps that take their tasks from a counter (dynamic_tasks) instead of round robin, also
    // in a stepper whose particle storage grew once (a smaller upload first, as after a
    // migration on several ranks): the counter and the grid-sized buffers survive the growth
    // On a grid of reach 2 the same holds for strip tasks.
    for (const Config& cfg : {deck3d(), deck2d({"sph.density=summation", "materials.water.viscosity=0.05"})}) {
        auto sim = makeSim(cfg);
        for (int reach : {1, 2})
        for (LoopMode mode : {LoopMode::CellTasks, LoopMode::CellTasksQueued, LoopMode::CellTasksPacked}) {
            Particles r[4];
            for (int k = 0; k < 4; ++k) {
                StepperOptions opt;
                opt.loop = mode;
                opt.cell_reach = reach;
                opt.kind_tasks = k != 1;
                opt.dynamic_tasks = k >= 2;
                // on the finer grid, also the app's drain of the row scans (the same pairs in
                // the same order at any drain)
                if (reach > 1 && k == 2) opt.queue_drain = gpu::kQueueDrainRows;
                std::unique_ptr<gpu::CudaFluidStepper> g;
                if (k == 3) {
                    Particles half = sim->particles();
                    half.setOwned(half.n_owned / 2);
                    g = std::make_unique<gpu::CudaFluidStepper>(cfg, sim->fluidParams(), opt);
                    g->upload(half);
                    g->evaluate();
                    g->upload(sim->particles());
                    g->evaluate();
                } else {
                    g = startedStepper(cfg, sim->fluidParams(), sim->particles(), opt);
                }
                stepDevice(*g, cfg, sim->fluidParams(), 10);
                g->download(r[k]);
            }
            for (int k : {1, 2, 3}) {
                static const char* const what[] = {"", "all-slot tasks",
                                                   "kind tasks taken dynamically (on the finer grid: drain 16)",
                                                   "kind tasks taken dynamically, storage grown once"};
                INFO(cfg.domain.dim << "d, reach " << reach << ", " << modeName(mode) << ": kind tasks vs " << what[k]);
                checkSameBits(r[0], r[k], {&Particles::ax});
            }
        }
    }
}

TEST_CASE("The lean pairs give the packed force pass's default sums, bitwise", "[fluid][gpu]") {
    // StepperOptions::lean_pairs: LeanPairs where leanPairsApply holds (the 3D deck: Wendland,
    // one material), in the packed pass on the finer grids (the queued pass ignores the option:
    // a check that it does); the cubic spline and the viscous 2D deck do not qualify and must
    // keep the default's bits too
    const std::vector<std::pair<const char*, Config>> decks = {
        {"3d spheric", deck3d()},
        {"3d spheric, cubic spline", deck3d({"sph.kernel=cubic_spline"})},
        {"2d summation+viscous", deck2d({"sph.density=summation", "materials.water.viscosity=0.05"})}};
    for (const auto& [name, cfg] : decks) {
        auto sim = makeSim(cfg);
        if (std::string(name) == "3d spheric") CHECK(leanPairsApply(sim->fluidParams()));
        else CHECK_FALSE(leanPairsApply(sim->fluidParams()));
        for (LoopMode mode : {LoopMode::CellTasksPacked, LoopMode::CellTasksQueued})
            for (int reach : {2, 3}) {
                Particles r[2];
                for (int k = 0; k < 2; ++k) {
                    StepperOptions opt;
                    opt.loop = mode;
                    opt.cell_reach = reach;
                    opt.kind_tasks = opt.dynamic_tasks = true;
                    opt.queue_drain = gpu::kQueueDrainRows;
                    opt.lean_pairs = k == 1;
                    auto g = startedStepper(cfg, sim->fluidParams(), sim->particles(), opt);
                    // the lean body runs exactly where it applies: the packed pass on the 3D deck
                    const bool expect = k == 1 && mode == LoopMode::CellTasksPacked && std::string(name) == "3d spheric";
                    CHECK(g->leanPairs() == expect);
                    stepDevice(*g, cfg, sim->fluidParams(), 10);
                    g->download(r[k]);
                }
                INFO(name << ", reach " << reach << ", " << modeName(mode) << ": default vs lean pairs");
                checkSameBits(r[0], r[1], {&Particles::ax, &Particles::ay, &Particles::drho});
            }
    }
}

TEST_CASE("The queued wall pass gives the plain wall pass's sums, bitwise", "[fluid][gpu]") {
    // StepperOptions::queued_walls: each wall's neighbours queued and evaluated with most lanes
    // busy (scanQueued on cells of the support, scanQueuedRows on the finer grid), the same
    // pairs in the same order as the loop under the cut-off test
    for (const Config& cfg : {deck3d(), deck2d({"sph.density=summation", "materials.water.viscosity=0.05"})}) {
        auto sim = makeSim(cfg);
        // (reach, kind and dynamic tasks, drain): on the finer grid also strips that mix wall
        // and fluid lanes (kind tasks off: the near-wet flag splits a strip's lanes) and the
        // drain of 16 the app gives the packed pass there
        struct Setup {
            int reach;
            bool kinds;
            std::uint32_t drain;
        };
        for (const Setup su : {Setup{1, false, 8u}, Setup{2, true, 8u}, Setup{2, false, 16u}, Setup{3, true, 16u}})
            for (LoopMode mode : {LoopMode::CellTasks, LoopMode::CellTasksPacked}) {
                Particles r[2];
                for (int k = 0; k < 2; ++k) {
                    StepperOptions opt;
                    opt.loop = mode;
                    opt.cell_reach = su.reach;
                    opt.kind_tasks = opt.dynamic_tasks = su.kinds;
                    opt.queue_drain = su.drain;
                    opt.queued_walls = k == 1;
                    auto g = startedStepper(cfg, sim->fluidParams(), sim->particles(), opt);
                    stepDevice(*g, cfg, sim->fluidParams(), 10);
                    g->download(r[k]);
                }
                INFO(cfg.domain.dim << "d, reach " << su.reach << (su.kinds ? ", kind tasks" : ", all-slot tasks")
                                    << ", drain " << su.drain << ", " << modeName(mode) << ": queued walls");
                checkSameBits(r[0], r[1], {&Particles::m});
                // the walls' no-slip velocity (written on viscous decks)
                const std::size_t bytes = r[0].n_owned * sizeof(real);
                if (r[0].wvx.size() >= r[0].n_owned && r[1].wvx.size() >= r[0].n_owned) {
                    CHECK(sameBits(r[0].wvx.data(), r[1].wvx.data(), bytes));
                    CHECK(sameBits(r[0].wvy.data(), r[1].wvy.data(), bytes));
                }
            }
    }
}

TEST_CASE("A GPU step and 100 GPU steps match the CPU", "[fluid][gpu]") {
    struct StepCase {
        std::string name;
        Config cfg;
        int steps;
    };
    std::vector<StepCase> cases = {
        {"2d dam break", deck2d(), 100},
        {"3d spheric dx=0.04", deck3d(), 100},
        {"2d summation+viscous", deck2d({"sph.density=summation", "materials.water.viscosity=0.05"}), 100},
    };
    // the default mapping, its fast_math kernels (single only) and the packed force pass
    // and the packed and queued passes on grids of reach 2 and 3 (strip tasks of each kind)
    const struct {
        bool fast;
        LoopMode mode;
        int reach;
    } variants[] = {{false, StepperOptions{}.loop, 1},
                    {true, StepperOptions{}.loop, 1},
                    {false, LoopMode::CellTasksPacked, 1},
                    {false, LoopMode::CellTasksPacked, 2},
                    {false, LoopMode::CellTasksQueued, 3}};
    for (StepCase& k : cases) {
        for (const auto& var : variants) {
            const bool fast = var.fast;
            if (fast && AMALGAM_DOUBLE_PRECISION) continue;
            auto sim = makeSim(k.cfg);
            StepperOptions opt;
            opt.fast_math = fast;
            opt.loop = var.mode;
            opt.cell_reach = var.reach;
            opt.kind_tasks = opt.dynamic_tasks = var.reach > 1;
            CudaFluidStepper g(k.cfg, sim->fluidParams(), opt);
            // the CPU's evaluated state, a and drho included: no g.evaluate(), which would be a
            // second evaluation (with summation density, the wall masses of the first walls
            // stage change the sum, so a second evaluation is not the first)
            g.upload(sim->particles());
            double dt = sim->state().dt;
            double dt_rel = 0;
            const std::string base = k.name + (fast ? " fast" : "") + " " + modeName(var.mode) +
                                     (var.reach > 1 ? " reach " + std::to_string(var.reach) : std::string());
            for (int s = 1; s <= k.steps; ++s) {
                const double dt_cpu = sim->state().dt;
                dt_rel = std::max(dt_rel, std::abs(dt - dt_cpu) / dt_cpu);
                const gpu::StepReport r = g.step(dt);
                sim->step();
                REQUIRE(r.ok());
                std::string lim;
                dt = timeStepFromMaxima(k.cfg, sim->fluidParams(), std::sqrt(r.maxima.vmax2),
                                        std::sqrt(r.maxima.amax2), lim);
                if (s == 1 || s == 10 || s == k.steps) {
                    Particles gp;
                    g.download(gp);
                    const std::string ctx = base + " step " + std::to_string(s);
                    INFO(ctx);
                    compareState(ctx, gp, sim->particles(), s, fast, k.cfg.sph.dx);
                }
            }
            std::printf("GPUCMP %-44s dt over %d steps: max rel diff %.3e, t = %.6g s\n", base.c_str(), k.steps, dt_rel,
                        sim->state().time);
            CHECK(dt_rel <= kTol);
        }
    }
}

TEST_CASE("GPU run-time checks name the first offending particle", "[fluid][gpu]") {
    const Config cfg = deck2d();
    auto sim = makeSim(cfg);
    Particles p = sim->particles();
    CudaFluidStepper g(cfg, sim->fluidParams());
    g.upload(p);
    CHECK(g.check().ok());
    // find fluid slots to spoil (device order = host order until a rebuild)
    const std::vector<std::size_t> fluid = slotsOfKind(p, kFluid);
    REQUIRE(fluid.size() > 200);
    const std::size_t s_rho = fluid[10], s_dom = fluid[30], s_nan1 = fluid[50], s_nan2 = fluid[100];
    p.rho[s_rho] = real(2.0) * p.rho[s_rho];
    p.x[s_dom] = cfg.domain.upper.x + real(1);
    p.vy[s_nan1] = std::numeric_limits<real>::quiet_NaN();
    p.ax[s_nan2] = std::numeric_limits<real>::infinity();
    g.upload(p);
    gpu::CheckResult r = g.check();
    CHECK(r.failure == gpu::CheckFailure::NonFinite);
    CHECK(r.id == p.id[s_nan1]);
    CHECK(r.slot == s_nan1);
    CHECK(r.first_id[0] == p.id[s_nan1]);
    CHECK(r.first_id[1] == p.id[s_dom]);
    CHECK(r.first_id[2] == p.id[s_rho]);
    p.vy[s_nan1] = 0;
    p.ax[s_nan2] = 0;
    g.upload(p);
    r = g.check();
    CHECK(r.failure == gpu::CheckFailure::LeftDomain);
    CHECK(r.id == p.id[s_dom]);
    p.x[s_dom] = sim->particles().x[s_dom];
    g.upload(p);
    r = g.check();
    CHECK(r.failure == gpu::CheckFailure::Density);
    CHECK(r.id == p.id[s_rho]);
}

TEST_CASE("A fluid step's checks, fused into its kick kernels, give the check kernel's results", "[fluid][gpu]") {
    // a fluid deck's step checks the state in the kick-drift and final-kick kernels; the check
    // of the state a step leaves (check(), maxima(): the separate kernel) must give the same
    // maxima, bit for bit, and a spoiled particle must be named after the drift, as the
    // separate check names it
    for (const Config& cfg : {deck2d(), deck3d()}) {
        auto sim = makeSim(cfg);
        Particles p = sim->particles();
        perturbFluid(p, cfg.sph.dx, real(0.2), real(0.2), 7);
        auto g = startedStepper(cfg, sim->fluidParams(), p);
        for (int s = 0; s < 3; ++s) {
            const gpu::StepReport r = g->step(sim->state().dt);
            REQUIRE(r.ok());
            const gpu::StepMaxima m = g->maxima();
            INFO(cfg.domain.dim << "d, step " << s + 1);
            REQUIRE(m.vmax2 > 0);
            CHECK(r.maxima.vmax2 == m.vmax2);
            CHECK(r.maxima.amax2 == m.amax2);
        }
        const std::vector<std::size_t> fluid = slotsOfKind(p, kFluid);
        REQUIRE(fluid.size() > 100);
        const std::size_t bad = fluid[fluid.size() / 2];
        p.vy[bad] = std::numeric_limits<real>::quiet_NaN();
        g->upload(p);
        const gpu::StepReport r = g->step(sim->state().dt);
        CHECK(r.after_drift.failure == gpu::CheckFailure::NonFinite);
        CHECK(r.after_drift.id == p.id[bad]);
        CHECK(r.after_drift.slot == bad);
        CHECK_FALSE(r.after_step.ok());
    }
}

// Short run of every mode, for compute-sanitizer (tests/gpu.cmake runs it under memcheck).
TEST_CASE("Short GPU run of every mode", "[fluid][gpu][memcheck]") {
    for (const Config& cfg : {deck2d(), deck2d({"sph.density=summation", "materials.water.viscosity=0.05"})}) {
        Simulation sim(cfg, comm());
        sim.initialize();
        // on cells of the support and on a grid of reach 2 (strip tasks, row scans: reads past
        // the last slot, into the padding)
        for (int reach : {1, 2})
        for (LoopMode mode : kModes)
            for (bool graph : {false, true}) {
                StepperOptions opt;
                opt.loop = mode;
                opt.use_graph = graph;
                opt.time_stages = true;
                opt.cell_reach = reach;
                opt.kind_tasks = opt.dynamic_tasks = reach > 1;
                auto g = startedStepper(cfg, sim.fluidParams(), sim.particles(), opt);
                stepDevice(*g, cfg, sim.fluidParams(), 3);
                const gpu::NeighborStats st = g->neighborStats();
                CHECK(st.neighbors_per_particle > 10);
                CHECK(st.candidates_per_particle > st.neighbors_per_particle);
                Particles out;
                g->download(out);
                CHECK(out.n_owned == sim.particles().n_owned);
            }
    }
}

TEST_CASE("Fluid in the last slots: the row scans stay in their buffers' padding", "[fluid][gpu][memcheck]") {
    // a row scan reads up to kScanUnroll - 1 slots past a lane's own slot once its row has
    // ended; with fluid in the grid's last cell those reads pass the last slot, so every buffer
    // that can hold positions must carry kScanPad entries. The reorder's buffers rotate (each
    // gather swaps a field with its scratch, and a paired gather hands the integer fields'
    // scratch to a real field): many steps at capacity == n, both passes, reach 2 and 3, no
    // graph (its gathers copy back instead of swapping), no chunked gather. Under
    // compute-sanitizer memcheck a read past an allocation fails the run.
    const Config cfg = deck2d();
    Simulation sim(cfg, comm());
    sim.initialize();
    Particles p = sim.particles();
    // the fluid particle nearest the domain's upper corner, moved next to it: the last slot
    // after the sort (and still inside the domain, so the checks pass)
    const std::vector<std::size_t> fluid = slotsOfKind(p, kFluid);
    REQUIRE_FALSE(fluid.empty());
    std::size_t top = fluid[0];
    for (std::size_t i : fluid)
        if (p.y[i] + p.x[i] > p.y[top] + p.x[top]) top = i;
    p.x[top] = cfg.domain.upper.x - real(0.5) * cfg.sph.dx;
    p.y[top] = cfg.domain.upper.y - real(0.5) * cfg.sph.dx;
    p.vx[top] = p.vy[top] = 0;
    for (LoopMode mode : {LoopMode::CellTasksPacked, LoopMode::CellTasksQueued})
        for (int reach : {2, 3}) {
            StepperOptions opt;
            opt.loop = mode;
            opt.cell_reach = reach;
            opt.kind_tasks = opt.dynamic_tasks = true;
            opt.queue_drain = gpu::kQueueDrainRows;
            auto g = startedStepper(cfg, sim.fluidParams(), p, opt);
            stepDevice(*g, cfg, sim.fluidParams(), 24);
            Particles out;
            g->download(out);
            INFO(modeName(mode) << ", reach " << reach);
            REQUIRE(out.n_owned == p.n_owned);
            CHECK(out.id.back() == p.id[top]); // the moved particle holds the last slot
        }
}

TEST_CASE("A failing GPU run keeps a last good state at most checks.gpu_backup_interval steps old", "[fluid][gpu]") {
    // the time step of the 2D dam break falls below 0.99 of the first one after ~160 steps:
    // a deterministic failure; the CPU says at which step, the GPU fails at the same one
    const std::vector<std::string> base = {"checks.min_dt_ratio=0.99", "time.end=0.2", "time.output_interval=0.2"};
    long fail_step = 0;
    {
        std::vector<std::string> o = base;
        o.push_back("checks.gpu_backup_interval=0");
        Simulation cpu(deck2d(o), comm());
        cpu.initialize();
        CHECK_THROWS_AS(cpu.advance(0.2), InstabilityError);
        fail_step = cpu.state().step + 1; // the CPU keeps the state before the failing step
    }
    REQUIRE(fail_step > 60);
    for (long every : {50L, 0L}) {
        std::vector<std::string> o = base;
        o.push_back("checks.gpu_backup_interval=" + std::to_string(every));
        Simulation sim(deck2d(o), comm());
        REQUIRE(sim.useCuda().empty());
        sim.initialize();
        CHECK_THROWS_AS(sim.advance(0.2), InstabilityError);
        // the copy made after step k * every < fail_step (none with 0: the state the GPU started from)
        const long expect = every > 0 ? (fail_step - 1) / every * every : 0;
        std::printf("GPUCMP %-44s the CPU fails at step %ld; GPU last good state at step %ld (expected %ld)\n",
                    ("backup every " + std::to_string(every)).c_str(), fail_step, sim.state().step, expect);
        CHECK(sim.state().step == expect);
    }
}
