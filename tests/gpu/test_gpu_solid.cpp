// SPDX-License-Identifier: BSD-3-Clause
// The elastoplastic solid on the GPU against the CPU, on the same particles: the CPU stages
// (SolidStages, Simulation) are the oracle. Stage by stage (predict, walls, correction / wall
// stress, fused forces, correct), each stage getting the same input on both sides, and after 1,
// 10 and 100 whole steps, for the 2D oscillating plate (inputs/10), a coarse 3D sand column
// that yields (inputs/13), the elastic / plastic jelly drop at coarse dx (inputs/12) and a 2D
// mixed scene (an elastic block dropped into water: fluid-solid pairs). Differences are
// max-norm relative over the compared particles, matched by global id; the yield flag must
// agree exactly. Every comparison prints a GPUCMP line.
#include <catch2/catch.hpp>

#include "gpu_compare.hpp"

#include <amalgam/deck/deck.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/solver/simulation.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>

using namespace amalgam;
using namespace amalgam::gputest;
using gpu::CudaFluidStepper;
using gpu::LoopMode;
using gpu::StepperOptions;

namespace {

// ---------------------------------------------------------------- decks

//! inputs/10: the clamped plate, 1177 particles (H/dx = 10), with gravity.
Config plateDeck() { return deck("inputs/10_oscillating_plate_2d/oscillating_plate_2d.yaml", {}, "solid_plate"); }

//! inputs/13, a = 0.9 at r0/dx = 10 (dx = 0.01): 2.8k sand on a floor of radius 0.2 m, 3 layers
//! (3.8k walls); cohesionless with tension cracking, so the column yields from the first steps.
Config columnDeck() {
    return deck("inputs/13_sand_column_3d/sand_column_a09.yaml",
                {"sph.dx=0.01", "domain.lower=[-0.25, -0.04, -0.25]", "domain.upper=[0.25, 0.12, 0.25]",
                 "bodies[1].shape={cylinder: {center: [0, -0.03, 0], radius: 0.2, length: 0.03, axis: y}}"},
                "solid_column");
}

//! inputs/12 at dx = 0.02 (about 3.4k jelly, 4.5k walls): the three cubes (elastic, plastic,
//! soft) lowered to 0.02 m above the floor and thrown at it with 0.5 m/s, so they hit it within
//! the first steps (the elastic one bounces, the plastic ones yield).
Config jellyDeck() {
    std::vector<std::string> o = {"sph.dx=0.02"};
    const char* x[3][2] = {{"-0.5", "-0.29"}, {"-0.1", "0.11"}, {"0.3", "0.51"}};
    for (int b = 0; b < 3; ++b) {
        o.push_back("bodies[" + std::to_string(b) + "].shape={box: {lower: [" + x[b][0] + ", 0.02, -0.1], upper: [" +
                    x[b][1] + ", 0.23, 0.11]}}");
        o.push_back("bodies[" + std::to_string(b) + "].velocity=[0, -0.5, 0]");
    }
    return deck("inputs/12_jelly_drop_3d/jelly_drop_3d.yaml", o, "solid_jelly");
}

//! A 2D pool of water with an elastic jelly block dropping into it at 1.5 m/s (within one
//! kernel support of the surface from the start). `solid` false: the block is water too (the
//! same particles, a fluid-only deck).
Config mixedDeck(bool solid) {
    const std::string jelly = solid ? "  jelly:\n    rest_density: 1000\n    solid: {preset: elastic_jelly}\n"
                                    : "  jelly: {rest_density: 1000, sound_speed: 20}\n";
    const std::string text = std::string("domain:\n  dim: 2\n  lower: [-0.07, -0.07]\n  upper: [1.07, 1.0]\n"
                                         "gravity: [0, -9.81]\n"
                                         "materials:\n  water: {rest_density: 1000, sound_speed: 20, viscosity: 0.0}\n") +
                             jelly +
                             "bodies:\n"
                             "  - {name: pool, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [1.0, "
                             "0.3]}}, hydrostatic: true, surface: 0.3}\n"
                             "  - {name: block, kind: " +
                             (solid ? "solid" : "fluid") +
                             ", material: jelly, shape: {box: {lower: [0.4, 0.34], upper: [0.6, 0.54]}}, velocity: "
                             "[0, -1.5]}\n"
                             "  - name: tank\n    kind: boundary\n    material: water\n    shape:\n      difference:\n"
                             "        - box: {lower: [-0.06, -0.06], upper: [1.06, 0.9]}\n"
                             "        - box: {lower: [0, 0], upper: [1.0, 1.0]}\n"
                             "sph:\n  dx: 0.02\n  h_factor: 1.3\n  kernel: wendland_c2\n  density: continuity\n"
                             "  artificial_viscosity: {alpha: 0.1, beta: 0.0}\n  density_diffusion: {delta: 0.1}\n"
                             "  artificial_stress: {epsilon: 0.3, n: 4}\n"
                             "time: {end: 1.0, output_interval: 0.1}\n"
                             "output: {dir: " +
                             binaryDir() + "/tests/gpu_output/solid_mixed, fields: [v, p, id, kind]}\n";
    return loadDeckFromString(text, "mixed_2d.yaml");
}

struct SolidCase {
    std::string name;
    Config cfg;
    int warm_steps;     //!< CPU steps before the stage comparison (stress and its rate nonzero)
    bool expect_yield;  //!< the case must have yielded particles by the comparisons
};

std::vector<SolidCase> solidCases() {
    return {
        {"2d plate", plateDeck(), 20, false},
        {"3d sand column dx=0.01", columnDeck(), 30, true},
        {"3d jelly drop dx=0.02", jellyDeck(), 30, true},
        {"2d jelly into water", mixedDeck(true), 20, false},
    };
}

//! The plate gets a vertical velocity growing from the clamp, v_y = 0.5 (x / L)^2 m/s, so it
//! bends from the first step (an initial condition, not the validation's mode shape).
void shakePlate(Simulation& sim) {
    Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.kind[i] == kSolid && p.x[i] > 0) p.vy[i] = real(0.5 * std::pow(double(p.x[i]) / 0.2, 2));
    sim.refresh();
}

std::unique_ptr<Simulation> makeSim(const SolidCase& k) {
    auto sim = std::make_unique<Simulation>(k.cfg, comm());
    sim->initialize();
    if (k.name == "2d plate") shakePlate(*sim);
    return sim;
}

// ---------------------------------------------------------------- comparisons

Diff diffStress(const Particles& g, const Particles& c, Only only) {
    return diffFields("s", g, c,
                      {&Particles::sxx, &Particles::sxy, &Particles::sxz, &Particles::syy, &Particles::syz,
                       &Particles::szz},
                      only);
}
Diff diffRate(const Particles& g, const Particles& c) {
    return diffFields("ds", g, c,
                      {&Particles::dsxx, &Particles::dsxy, &Particles::dsxz, &Particles::dsyy, &Particles::dsyz,
                       &Particles::dszz},
                      Only::Solid);
}
Diff diffArtificial(const Particles& g, const Particles& c) {
    return diffFields("R", g, c,
                      {&Particles::rxx, &Particles::rxy, &Particles::rxz, &Particles::ryy, &Particles::ryz,
                       &Particles::rzz},
                      Only::Solid);
}
Diff diffCorrection(const Particles& g, const Particles& c) {
    return diffFields("B", g, c,
                      {&Particles::bxx, &Particles::bxy, &Particles::bxz, &Particles::byy, &Particles::byz,
                       &Particles::bzz},
                      Only::All);
}

//! The yield flag agrees exactly; returns how many solids (CPU) have it set.
std::size_t checkYielded(const std::string& ctx, const Particles& g, const Particles& c, bool assert_it = true) {
    const IntDiff d = diffInt(g, c, &Particles::yielded, Only::Solid);
    std::printf("GPUCMP %-44s yielded    n=%-7zu set(cpu)=%zu mismatches=%zu %s\n", ctx.c_str(), d.count, d.set,
                d.mismatches, d.mismatches == 0 ? "ok" : "DIFFERS");
    INFO(ctx << " yielded: " << d.mismatches << " of " << d.count << " solids differ");
    CHECK(d.count > 0);
    if (assert_it) CHECK(d.mismatches == 0);
    return d.set;
}

// Everything `steps` whole steps produce (stepTol; x in units of dx; in single precision beyond
// one step only x, v and rho are asserted; the rest, the yield flags included, are reported: see
// stateOnly).
void compareState(const std::string& ctx, const Particles& g, const Particles& c, int steps, bool fast, real dx,
                  bool expect_yield) {
    const double tol = stepTol(steps, fast);
    const bool all = !stateOnly(steps, fast);
    checkPositions(ctx, g, c, tol, dx);
    checkDiff(ctx, diffVector("v", g, c, &Particles::vx, &Particles::vy, &Particles::vz), tol);
    checkDiff(ctx, diffScalar("rho", g, c, &Particles::rho), tol);
    checkDiff(ctx, diffScalar("p", g, c, &Particles::p), tol, all);
    checkDiff(ctx, diffVector("a", g, c, &Particles::ax, &Particles::ay, &Particles::az), tol, all);
    checkDiff(ctx, diffScalar("drho", g, c, &Particles::drho), tol, all);
    checkDiff(ctx, diffStress(g, c, Only::All), tol, all);
    checkDiff(ctx, diffRate(g, c), tol, all);
    checkDiff(ctx, diffScalar("eps_p", g, c, &Particles::eps_p, Only::Solid), tol, all);
    const std::size_t set = checkYielded(ctx, g, c, all);
    if (expect_yield) CHECK(set > 0);
}

bool sameBits(const std::vector<real>& a, const std::vector<real>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(real)) == 0;
}

const char* solidModeName(LoopMode m, bool fast) {
    if (m == LoopMode::PerParticle) return fast ? "per-particle fast" : "per-particle";
    return fast ? "cell-tasks fast" : "cell-tasks";
}

} // namespace

TEST_CASE("GPU rebuild moves every solid field with the (cell, id) order", "[solid][gpu]") {
    for (const SolidCase& k : solidCases()) {
        auto sim = makeSim(k);
        for (int s = 0; s < 5; ++s) sim->step();
        REQUIRE(sim->particles().solid_enabled);
        Particles cpu = shuffleAndIndex(*sim, 13);
        const Particles& p = sim->particles();
        for (LoopMode mode : {LoopMode::PerParticle, LoopMode::CellTasks}) {
            StepperOptions opt;
            opt.loop = mode;
            Particles gp = rebuiltOnDevice(k.cfg, sim->fluidParams(), p, opt);
            INFO(k.name << " " << solidModeName(mode, false));
            REQUIRE(gp.solid_enabled);
            REQUIRE(gp.n_owned == cpu.n_owned);
            CHECK(gp.id == cpu.id);
            auto cf = cpu.realFields();
            auto gf = gp.realFields();
            REQUIRE(cf.size() == gf.size());
            bool all = true;
            for (std::size_t q = 0; q < cf.size(); ++q) {
                INFO("field " << cf[q].name);
                const bool same = sameBits(*cf[q].data, *gf[q].data);
                CHECK(same);
                all = all && same;
            }
            CHECK(gp.yielded == cpu.yielded);
            std::printf("GPUCMP %-44s rebuild: %zu particles, every field (solid ones too) moved exactly: %s\n",
                        (k.name + " " + solidModeName(mode, false)).c_str(), cpu.n_owned,
                        all && gp.yielded == cpu.yielded ? "yes" : "NO");
        }
    }
}

TEST_CASE("GPU solid stages (predict, walls, correction, forces, correct) match the CPU stages", "[solid][gpu]") {
    for (const SolidCase& k : solidCases()) {
        auto sim = makeSim(k);
        for (int s = 0; s < k.warm_steps; ++s) sim->step();
        const Particles start = sim->particles();
        const FluidParams& F = sim->fluidParams();
        const double dt = sim->state().dt;
        const real hdt = real(0.5) * dt;
        const bool continuity = k.cfg.sph.density == DensityMethod::Continuity;
        const bool walls = std::count(start.kind.begin(), start.kind.end(), kBoundary) > 0; // the plate has none
        for (LoopMode mode : {LoopMode::PerParticle, LoopMode::CellTasks}) {
            // split: the cell tasks' force pass split over 2, 4, 8 warps (StepperOptions::solid_split)
            for (std::uint32_t split : {1u, 2u, 4u, 8u})
            for (bool fast : {false, true}) {
                if (fast && (AMALGAM_DOUBLE_PRECISION || mode != LoopMode::CellTasks)) continue;
                if (split > 1 && (mode != LoopMode::CellTasks || fast)) continue;
                const std::string ctx =
                    k.name + " " + solidModeName(mode, fast) + (split > 1 ? " split " + std::to_string(split) : "");
                const double tol = stageTol(fast);
                INFO(ctx);
                StepperOptions opt;
                opt.loop = mode;
                opt.fast_math = fast;
                opt.solid_split = split;
                CudaFluidStepper g(k.cfg, F, opt);
                g.upload(start);
                // the drift on the device; the CPU stages then start from the drifted state
                g.kickDrift(dt);
                g.rebuildNeighbors();
                Particles gp;
                g.download(gp);
                std::vector<real> rho_half, vh[3];
                g.downloadHalfStepDensity(rho_half);
                REQUIRE(rho_half.size() == gp.n_owned);
                g.downloadHalfStepVelocity(vh[0], vh[1], vh[2]);
                const real* vhp[3] = {vh[0].data(), vh[1].data(), vh[2].data()};
                sim->particles() = gp;
                sim->rebuildNeighbors();
                Particles& c = sim->particles();
                const CellList& cells = sim->cells();
                SolidStages st(k.cfg, F.kernel);

                st.predict(c, F, rho_half.data(), hdt);
                g.computeSolidPredict(dt);
                g.download(gp);
                checkDiff(ctx + " predict", diffStress(gp, c, Only::Solid), tol);
                checkDiff(ctx + " predict", diffArtificial(gp, c), tol);
                checkDiff(ctx + " predict", diffScalar("p", gp, c, &Particles::p, Only::Solid), tol);
                checkDiff(ctx + " predict", diffScalar("eps_p", gp, c, &Particles::eps_p, Only::Solid), tol);

                sim->computeWalls();
                g.computeWalls();
                g.download(gp);
                checkDiff(ctx + " walls", diffScalar("p", gp, c, &Particles::p), tol);
                if (walls) {
                    checkDiff(ctx + " walls", diffScalar("rho_wall", gp, c, &Particles::rho, Only::Boundary), tol);
                    checkDiff(ctx + " walls", diffScalar("m_wall", gp, c, &Particles::m, Only::Boundary), tol);
                }

                st.correction(c, F, cells.indexView(), cells.sortedX(), cells.sortedY(), cells.sortedZ());
                g.computeSolidCorrection();
                g.download(gp);
                checkDiff(ctx + " correction", diffCorrection(gp, c), tol);
                if (walls) checkDiff(ctx + " correction", diffStress(gp, c, Only::Boundary), tol);

                // inside the step: the wall friction of the sand (dt > 0) acts here too
                st.forces(c, F, cells.indexView(), cells.sortedX(), cells.sortedY(), cells.sortedZ(), continuity,
                          static_cast<real>(dt), vhp);
                g.computeSolidForces(dt);
                g.download(gp);
                checkDiff(ctx + " forces", diffVector("a", gp, c, &Particles::ax, &Particles::ay, &Particles::az),
                          tol);
                checkDiff(ctx + " forces", diffScalar("drho", gp, c, &Particles::drho), tol);
                checkDiff(ctx + " forces", diffRate(gp, c), tol);
                if (k.name == "2d jelly into water")
                    checkDiff(ctx + " forces",
                              diffVector("a_fluid", gp, c, &Particles::ax, &Particles::ay, &Particles::az, Only::Fluid),
                              tol);

                // the device's final kick gives both sides the new density; the CPU's correct
                // uses its own s_half and multiplier from the stages above
                g.finalKick(dt);
                g.download(gp);
                sim->particles() = gp;
                st.correct(sim->particles(), F, hdt, static_cast<real>(dt));
                g.computeSolidCorrect(dt);
                g.download(gp);
                const Particles& cc = sim->particles();
                checkDiff(ctx + " correct", diffStress(gp, cc, Only::Solid), tol);
                checkDiff(ctx + " correct", diffScalar("p", gp, cc, &Particles::p, Only::Solid), tol);
                checkDiff(ctx + " correct", diffScalar("eps_p", gp, cc, &Particles::eps_p, Only::Solid), tol);
                const std::size_t set = checkYielded(ctx + " correct", gp, cc);
                if (k.expect_yield) CHECK(set > 0);
                sim->particles() = start; // the next mode starts from the same state
            }
        }
    }
}

TEST_CASE("A GPU step, 10 and 100 GPU steps of solid decks match the CPU", "[solid][gpu]") {
    for (const SolidCase& k : solidCases()) {
        // split: the force pass split over 4 warps (StepperOptions::solid_split), not bitwise
        for (std::uint32_t split : {1u, 4u})
        for (bool fast : {false, true}) {
            if (fast && (AMALGAM_DOUBLE_PRECISION || split > 1)) continue;
            auto sim = makeSim(k);
            StepperOptions opt;
            opt.fast_math = fast;
            opt.solid_split = split;
            auto gs = startedStepper(k.cfg, sim->fluidParams(), sim->particles(), opt);
            CudaFluidStepper& g = *gs;
            double dt = sim->state().dt;
            double dt_rel = 0;
            const std::string base = k.name + (fast ? " fast" : "") + (split > 1 ? " split 4" : "");
            const int steps = 100;
            for (int s = 1; s <= steps; ++s) {
                const double dt_cpu = sim->state().dt;
                dt_rel = std::max(dt_rel, std::abs(dt - dt_cpu) / dt_cpu);
                const gpu::StepReport r = g.step(dt);
                sim->step();
                INFO(base << " step " << s);
                REQUIRE(r.ok());
                std::string lim;
                dt = timeStepFromMaxima(k.cfg, sim->fluidParams(), std::sqrt(r.maxima.vmax2),
                                        std::sqrt(r.maxima.amax2), lim);
                if (s == 1 || s == 10 || s == steps) {
                    Particles gp;
                    g.download(gp);
                    const std::string ctx = base + " step " + std::to_string(s);
                    compareState(ctx, gp, sim->particles(), s, fast, k.cfg.sph.dx, k.expect_yield && s == steps);
                }
            }
            std::printf("GPUCMP %-44s dt over %d steps: max rel diff %.3e, t = %.6g s (%s)\n", base.c_str(), steps,
                        dt_rel, sim->state().time, sim->dtLimiter().c_str());
            CHECK(dt_rel <= kTol);
        }
    }
}

TEST_CASE("Solid decks: loop modes agree and the CUDA graph replays the eager steps bitwise", "[solid][gpu]") {
    const Config cfg = jellyDeck();
    auto sim = std::make_unique<Simulation>(cfg, comm());
    sim->initialize();
    for (int s = 0; s < 10; ++s) sim->step();
    const Particles start = sim->particles();
    std::vector<Particles> out;
    for (LoopMode mode : {LoopMode::PerParticle, LoopMode::CellTasks, LoopMode::CellTasksQueued, LoopMode::CellTasksPacked}) {
        StepperOptions opt;
        opt.loop = mode;
        Particles gp;
        startedStepper(cfg, sim->fluidParams(), start, opt)->download(gp);
        out.push_back(gp);
    }
    for (std::size_t m = 1; m < out.size(); ++m) {
        const std::string ctx = std::string("3d jelly mode ") + std::to_string(m) + " vs per-particle";
        checkDiff(ctx, diffVector("a", out[m], out[0], &Particles::ax, &Particles::ay, &Particles::az), kTol);
        checkDiff(ctx, diffRate(out[m], out[0]), kTol);
        checkDiff(ctx, diffCorrection(out[m], out[0]), kTol);
        std::printf("GPUCMP %-44s bitwise equal: a %s ds %s\n", ctx.c_str(), sameBits(out[0].ax, out[m].ax) ? "yes" : "no",
                    sameBits(out[0].dsxy, out[m].dsxy) ? "yes" : "no");
    }
    // the split force pass: the tolerance against the plain one, bitwise between its eager
    // launches and graph replay (the parts are added in a fixed order)
    {
        std::vector<Particles> split;
        for (bool graph : {false, true}) {
            StepperOptions opt;
            opt.solid_split = 4;
            opt.use_graph = graph;
            auto g = startedStepper(cfg, sim->fluidParams(), start, opt);
            stepDevice(*g, cfg, sim->fluidParams(), 10);
            Particles gp;
            g->download(gp);
            split.push_back(gp);
        }
        CHECK(split[0].id == split[1].id);
        CHECK(sameBits(split[0].x, split[1].x));
        CHECK(sameBits(split[0].sxy, split[1].sxy));
        StepperOptions bad;
        bad.solid_split = 3;
        CHECK_THROWS_AS(CudaFluidStepper(cfg, sim->fluidParams(), bad), std::invalid_argument);
    }
    // graph replay and eager launches, the chunked reorder and one gather per field: bitwise
    const std::vector<Particles> res = stepLaunchVariants(cfg, sim->fluidParams(), start, 10);
    for (std::size_t k = 1; k < res.size(); ++k) {
        INFO(launchVariantName(k) << " vs " << launchVariantName(0));
        CHECK(res[0].id == res[k].id);
        CHECK(sameBits(res[0].x, res[k].x));
        CHECK(sameBits(res[0].vy, res[k].vy));
        CHECK(sameBits(res[0].sxy, res[k].sxy));
        CHECK(sameBits(res[0].eps_p, res[k].eps_p));
        CHECK(res[0].yielded == res[k].yielded);
    }
}

TEST_CASE("Simulation runs a solid deck on the GPU as on the CPU", "[solid][gpu]") {
    for (const SolidCase& k : {solidCases()[0], solidCases()[1]}) {
        Simulation cpu(k.cfg, comm()), gpu_sim(k.cfg, comm());
        const std::string why = gpu_sim.useCuda();
        INFO(k.name << " useCuda: " << why);
        REQUIRE(why.empty());
        cpu.initialize();
        gpu_sim.initialize();
        if (k.name == "2d plate") {
            shakePlate(cpu);
            shakePlate(gpu_sim);
        }
        for (int s = 0; s < 20; ++s) {
            cpu.step();
            gpu_sim.step();
        }
        CHECK(std::abs(gpu_sim.state().time - cpu.state().time) <= kTol * cpu.state().time);
        CHECK(gpu_sim.dtLimiter() == cpu.dtLimiter());
        compareState(k.name + " Simulation on GPU, 20 steps", gpu_sim.particles(), cpu.particles(), 20, false,
                     k.cfg.sph.dx, false);
    }
}

TEST_CASE("GPU checks of solids: non-finite stress, one-sided density under tension cracking", "[solid][gpu]") {
    const Config cfg = columnDeck();
    REQUIRE(cfg.materials[0].solid.tension_cracking);
    auto sim = std::make_unique<Simulation>(cfg, comm());
    sim->initialize();
    Particles p = sim->particles();
    CudaFluidStepper g(cfg, sim->fluidParams());
    g.upload(p);
    CHECK(g.check().ok());
    // device order = host order until a rebuild
    const std::vector<std::size_t> sand = slotsOfKind(p, kSolid);
    REQUIRE(sand.size() > 100);
    const real rho0 = sim->fluidParams().eos[0].rho0;
    // a dilated (cracked) grain is no failure; a compressed one is
    p.rho[sand[5]] = real(0.5) * rho0;
    g.upload(p);
    CHECK(g.check().ok());
    p.rho[sand[7]] = real(2.0) * rho0;
    g.upload(p);
    gpu::CheckResult r = g.check();
    CHECK(r.failure == gpu::CheckFailure::Density);
    CHECK(r.id == p.id[sand[7]]);
    p.syz[sand[3]] = std::numeric_limits<real>::quiet_NaN();
    g.upload(p);
    r = g.check();
    CHECK(r.failure == gpu::CheckFailure::NonFinite);
    CHECK(r.id == p.id[sand[3]]);
}

TEST_CASE("Solid fields take device memory only on a solid deck", "[solid][gpu]") {
    const Config with = mixedDeck(true), without = mixedDeck(false);
    Simulation a(with, comm()), b(without, comm());
    a.initialize();
    b.initialize();
    REQUIRE(a.particles().n_owned == b.particles().n_owned);
    CudaFluidStepper ga(with, a.fluidParams()), gb(without, b.fluidParams());
    CHECK(ga.hasSolids());
    CHECK_FALSE(gb.hasSolids());
    ga.upload(a.particles());
    gb.upload(b.particles());
    // 25 solid fields + 7 scratch reals, yielded + the half-step yield flag per slot
    const std::size_t n = a.particles().n_owned;
    const std::size_t extra = n * (32 * sizeof(real) + 2 * sizeof(std::int32_t));
    std::printf("GPUCMP %-44s device bytes: fluid-only %zu, with solids %zu (+%zu = %zu B/particle)\n",
                "2d pool, block solid or fluid", gb.deviceBytes(), ga.deviceBytes(), ga.deviceBytes() - gb.deviceBytes(),
                (ga.deviceBytes() - gb.deviceBytes()) / n);
    CHECK(ga.deviceBytes() == gb.deviceBytes() + extra);
    // the packed force pass's copies (x,y,z,m / vx,vy,vz,rho / p/rho^2,m/rho,rho/c^2,kind|material,
    // three Real4 per slot) exist on the fluid-only deck only: a solid deck runs its own force
    // pass and allocates none
    {
        StepperOptions packed;
        packed.loop = LoopMode::CellTasksPacked;
        CudaFluidStepper pa(with, a.fluidParams(), packed), pb(without, b.fluidParams(), packed);
        pa.upload(a.particles());
        pb.upload(b.particles());
        // with kScanPad slots past the last one, as the positions (a row scan reads past a row's end)
        const std::size_t copies = (n + gpu::kScanPad) * 3 * 4 * sizeof(real);
        std::printf("GPUCMP %-44s packed copies: fluid-only +%zu B, with solids +%zu B\n", "2d pool, block solid or fluid",
                    pb.deviceBytes() - gb.deviceBytes(), pa.deviceBytes() - ga.deviceBytes());
        CHECK(pb.deviceBytes() == gb.deviceBytes() + copies);
        CHECK(pa.deviceBytes() == ga.deviceBytes());
    }
    // the fluid-only stepper refuses solid particles, the solid one fluid-only particles
    CHECK_THROWS_AS(gb.upload(a.particles()), std::invalid_argument);
    CHECK_THROWS_AS(ga.upload(b.particles()), std::invalid_argument);
    CHECK_THROWS_AS(gb.computeSolidPredict(0), std::logic_error);
}

// Short run of every mode on solid decks, for compute-sanitizer (tests/gpu.cmake, "[memcheck]").
TEST_CASE("Short GPU run of solid decks in every mode", "[solid][gpu][memcheck]") {
    for (const Config& cfg : {plateDeck(), mixedDeck(true)}) {
        Simulation sim(cfg, comm());
        sim.initialize();
        for (LoopMode mode : {LoopMode::PerParticle, LoopMode::CellTasks, LoopMode::CellTasksQueued, LoopMode::CellTasksPacked})
            for (std::uint32_t split : {1u, 2u, 8u}) // the split passes (their shared memory) in the task modes
            for (bool graph : {false, true}) {
                if (split > 1 && mode != LoopMode::CellTasks) continue;
                StepperOptions opt;
                opt.loop = mode;
                opt.solid_split = split;
                opt.use_graph = graph;
                opt.time_stages = true;
                auto g = startedStepper(cfg, sim.fluidParams(), sim.particles(), opt);
                stepDevice(*g, cfg, sim.fluidParams(), 3);
                if (!graph) {
                    const gpu::StageTimes& t = g->stageTimes();
                    CHECK(t.solid_predict > 0);
                    CHECK(t.solid_correction > 0);
                    CHECK(t.solid_correct > 0);
                }
                Particles out;
                g->download(out);
                CHECK(out.n_owned == sim.particles().n_owned);
                CHECK(out.solid_enabled);
            }
    }
}
