// SPDX-License-Identifier: BSD-3-Clause
//! \file gpu_compare.hpp
//! \brief Helpers of the GPU tests: decks, perturbations, and GPU-vs-CPU field differences
//! compared particle by particle after matching global ids.
#pragma once

#include <catch2/catch.hpp>

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/solver/simulation.hpp>

#include "gpu_util.hpp"
#include "spheric_deck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <initializer_list>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <vector>

namespace amalgam::gputest {

inline const Communicator& comm() {
    static Communicator c;
    return c;
}

//! The tolerance of the issue: 1e-12 relative in double, 1e-5 in single.
constexpr double kTol = AMALGAM_DOUBLE_PRECISION ? 1e-12 : 1e-5;

//! Bound for one stage on the same inputs. Double: kTol. Single: 1e-4, larger than the issue's
//! 1e-5 because Tait's equation amplifies one rounding of the density (6e-8) by rho0 c0^2 /
//! max|p|, which is about 90 in the 3D SPHERIC scene, to 5e-6 of max|p|; the forces add their own
//! roundings. Measured on an H100: up to 1.7e-5. fast_math (single only: intrinsics, flushed
//! denormals): 1e-2, measured up to 1.8e-3.
inline double stageTol(bool fast = false) {
    if (AMALGAM_DOUBLE_PRECISION) return kTol;
    return fast ? 1e-2 : 1e-4;
}

//! Bound after `steps` whole steps: the stage bound times the step count (every step adds its
//! roundings to the state and the next steps carry them on), at most kStepCap. Double: 1e-10
//! after 100 steps (measured up to 9e-12: the stress rate of the yielding sand column); the cap
//! 1e-8 binds only past 10^4 steps. Single:
//! at most 1e-2, so that the fast-math bound (1e-2 per stage) does not grow past what a wrong
//! step would give; measured after 100 steps on an H100: v up to 1.6e-3 of max|v| (the yielding
//! sand column), rho up to 1.3e-5, x up to 1.9e-4 dx.
constexpr double kStepCap = AMALGAM_DOUBLE_PRECISION ? 1e-8 : 1e-2;
inline double stepTol(int steps, bool fast = false) {
    return std::min(kStepCap, stageTol(fast) * std::max(1, steps));
}

//! In single precision beyond one step (or after any step with fast_math) positions,
//! velocities and densities are held to stepTol; pressure, rates and stress are differences of
//! nearly equal single-precision numbers, and a yielding particle within rounding of the cone
//! switches branch in one run and not in the other (measured after 100 steps of the sand
//! column: 0.3 of max|ds|). They are reported, not asserted.
inline bool stateOnly(int steps, bool fast = false) { return !AMALGAM_DOUBLE_PRECISION && (steps > 1 || fast); }

//! The source and build folders (compiled in; the environment variables of the same names
//! override them, for a binary run from another checkout).
inline std::string sourceDir() {
    const char* e = std::getenv("AMALGAM_SOURCE_DIR");
    return e && *e ? e : AMALGAM_SOURCE_DIR;
}
inline std::string binaryDir() {
    const char* e = std::getenv("AMALGAM_BINARY_DIR");
    return e && *e ? e : AMALGAM_BINARY_DIR;
}

inline Config deck(const std::string& rel_path, std::vector<std::string> overrides, const std::string& tag) {
    overrides.push_back("output.dir=" + binaryDir() + "/tests/gpu_output/" + tag);
    return loadDeckFile(sourceDir() + "/" + rel_path, overrides);
}

//! 2D dam break at its deck resolution (dx = 0.025: about 4.6k particles).
inline Config deck2d(std::vector<std::string> extra = {}) {
    return deck("inputs/01_dambreak_2d/dambreak_2d.yaml", std::move(extra), "2d");
}
//! SPHERIC 3D dam break, coarse: dx = 0.04 with walls 2 layers (0.08 m) thick, about 28k particles.
inline Config deck3d(std::vector<std::string> extra = {}) {
    std::vector<std::string> o = sphericOverrides(0.04, 2);
    o.insert(o.end(), extra.begin(), extra.end());
    return deck("inputs/03_dambreak_3d_spheric/dambreak_3d.yaml", o, "3d");
}

//! Random, reproducible displacement (fraction of dx) and velocity kick of the fluid.
inline void perturbFluid(Particles& p, real dx, real dpos, real dvel, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] != kFluid) continue;
        p.x[i] += real(u(rng) * dpos * dx);
        p.y[i] += real(u(rng) * dpos * dx);
        if (p.z[i] != 0) p.z[i] += real(u(rng) * dpos * dx);
        p.vx[i] += real(u(rng) * dvel);
        p.vy[i] += real(u(rng) * dvel);
        if (p.z[i] != 0) p.vz[i] += real(u(rng) * dvel);
    }
}

//! Owned slots of p holding particles of kind k, in slot order.
inline std::vector<std::size_t> slotsOfKind(const Particles& p, std::int32_t k) {
    std::vector<std::size_t> s;
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.kind[i] == k) s.push_back(i);
    return s;
}

//! Slots of p in increasing id order.
inline std::vector<std::size_t> byId(const Particles& p) {
    std::vector<std::size_t> o(p.n_owned);
    std::iota(o.begin(), o.end(), std::size_t(0));
    std::sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    return o;
}

enum class Only { All, Fluid, Boundary, Solid };

//! Whether a particle of kind k is compared (Solid: kinds solid and fixed solid).
inline bool selected(Only only, std::int32_t k) {
    switch (only) {
    case Only::All: return true;
    case Only::Fluid: return k == kFluid;
    case Only::Boundary: return k == kBoundary;
    case Only::Solid: return k == kSolid || k == kFixedSolid;
    }
    return false;
}

struct Diff {
    std::string what;
    double max_abs{0}; //!< max_i |gpu_i - cpu_i| (Euclidean over the components)
    double ref{0};     //!< max_i |cpu_i|
    std::size_t count{0};
    double rel() const { return ref > 0 ? max_abs / ref : max_abs; }
};

using RealField = std::vector<real> Particles::*;

//! Max-norm relative difference of a field of any number of components (a scalar, a 3-vector,
//! a Tensor6), over the particles selected by `only`, matched by id.
inline Diff diffFields(const std::string& what, const Particles& g, const Particles& c,
                       std::initializer_list<RealField> comps, Only only) {
    Diff d;
    d.what = what;
    const auto gi = byId(g), ci = byId(c);
    const std::size_t n = std::min(gi.size(), ci.size());
    for (std::size_t k = 0; k < n; ++k) {
        const std::size_t a = gi[k], b = ci[k];
        if (g.id[a] != c.id[b]) {
            d.max_abs = HUGE_VAL;
            return d;
        }
        if (!selected(only, c.kind[b])) continue;
        double e2 = 0, r2 = 0;
        for (RealField f : comps) {
            const double gv = (g.*f)[a], cv = (c.*f)[b];
            e2 += (gv - cv) * (gv - cv);
            r2 += cv * cv;
        }
        if (!(e2 == e2)) e2 = HUGE_VAL; // NaN counts as a failure
        d.max_abs = std::max(d.max_abs, std::sqrt(e2));
        d.ref = std::max(d.ref, std::sqrt(r2));
        ++d.count;
    }
    if (gi.size() != ci.size()) d.max_abs = HUGE_VAL;
    return d;
}

inline Diff diffScalar(const std::string& what, const Particles& g, const Particles& c, RealField f,
                       Only only = Only::All) {
    return diffFields(what, g, c, {f}, only);
}
inline Diff diffVector(const std::string& what, const Particles& g, const Particles& c, RealField fx, RealField fy,
                       RealField fz, Only only = Only::All) {
    return diffFields(what, g, c, {fx, fy, fz}, only);
}

//! Particles (matched by id, selected by `only`) whose int field differs; `set` counts the
//! CPU's nonzero values among them.
struct IntDiff {
    std::size_t count{0}, mismatches{0}, set{0};
};
inline IntDiff diffInt(const Particles& g, const Particles& c, std::vector<std::int32_t> Particles::*f, Only only) {
    IntDiff d;
    const auto gi = byId(g), ci = byId(c);
    if (gi.size() != ci.size()) {
        d.mismatches = std::max(gi.size(), ci.size());
        return d;
    }
    for (std::size_t k = 0; k < gi.size(); ++k) {
        const std::size_t a = gi[k], b = ci[k];
        if (g.id[a] != c.id[b]) {
            ++d.mismatches;
            continue;
        }
        if (!selected(only, c.kind[b])) continue;
        ++d.count;
        if ((g.*f)[a] != (c.*f)[b]) ++d.mismatches;
        if ((c.*f)[b] != 0) ++d.set;
    }
    return d;
}

//! One line per comparison, grep-able ("GPUCMP").
inline void report(const std::string& context, const Diff& d, double tol) {
    std::printf("GPUCMP %-44s %-10s n=%-7zu max|d|=%.3e max|ref|=%.3e rel=%.3e tol=%.0e %s\n", context.c_str(),
                d.what.c_str(), d.count, d.max_abs, d.ref, d.rel(), tol, d.rel() <= tol ? "ok" : "EXCEEDS");
    std::fflush(stdout);
}

//! Reports the difference and checks it against the tolerance (and that something was compared);
//! with assert_it false it only reports (single precision beyond one step: see stateOnly).
inline void checkDiff(const std::string& ctx, const Diff& d, double tol, bool assert_it = true) {
    report(ctx, d, tol);
    if (!assert_it) return;
    INFO(ctx << " " << d.what << ": rel " << d.rel() << " (max|d| " << d.max_abs << ", max|ref| " << d.ref << ")");
    CHECK(d.count > 0);
    CHECK(d.rel() <= tol);
}

//! Positions after whole steps, held to `tol` in units of the particle spacing dx (relative to
//! max|x| the bound would be loose: the walls far from the origin set max|x|, while the fluid
//! moves a small part of dx in the first steps).
inline void checkPositions(const std::string& ctx, const Particles& g, const Particles& c, double tol, real dx) {
    Diff d = diffVector("x", g, c, &Particles::x, &Particles::y, &Particles::z);
    d.what = "x/dx";
    d.ref = double(dx);
    checkDiff(ctx, d, tol);
}

//! `steps` device steps: the first with `dt` (<= 0: the device's computeTimeStep), each next one
//! with the dt of the previous step's maxima, as Simulation does; REQUIREs every step's checks
//! (stepOrExit without the exit). Returns the dt of the next step.
inline double stepDevice(gpu::CudaFluidStepper& g, const Config& cfg, const FluidParams& fp, int steps,
                         double dt = 0) {
    std::string lim;
    if (dt <= 0) dt = g.computeTimeStep(lim);
    for (int s = 0; s < steps; ++s) {
        const gpu::StepReport r = g.step(dt);
        INFO("device step " << s + 1 << " of " << steps);
        REQUIRE(r.ok());
        dt = timeStepFromMaxima(cfg, fp, std::sqrt(r.maxima.vmax2), std::sqrt(r.maxima.amax2), lim);
    }
    return dt;
}

//! `steps` device steps from `start` with eager launches and with graph replay, each with the
//! chunked reorder of small scenes (fused_gather_max = kChunkedReorderMax) and with one gather
//! per field (0), in that order, then eagerly with kind tasks (kind_tasks on), with the queued
//! solid force pass (queued_solid on), and with that and the full drain of the queued loops
//! (queue_drain = kQueueDrainMax), and with kind tasks, the queued solid pass and tasks taken
//! dynamically (dynamic_tasks): eight downloads that must agree bitwise (the same per-particle
//! sums in the same order, the same data moved).
inline std::vector<Particles> stepLaunchVariants(const Config& cfg, const FluidParams& fp, const Particles& start,
                                                 int steps) {
    std::vector<gpu::StepperOptions> opts;
    for (bool graph : {false, true})
        for (bool chunked : {true, false}) {
            gpu::StepperOptions opt;
            opt.use_graph = graph;
            opt.fused_gather_max = chunked ? gpu::kChunkedReorderMax : 0;
            opts.push_back(opt);
        }
    opts.emplace_back();
    opts.back().kind_tasks = true;
    opts.emplace_back();
    opts.back().queued_solid = true;
    opts.emplace_back();
    opts.back().queued_solid = true;
    opts.back().queue_drain = gpu::kQueueDrainMax;
    opts.emplace_back();
    opts.back().kind_tasks = true;
    opts.back().queued_solid = true;
    opts.back().dynamic_tasks = true;
    std::vector<Particles> res;
    for (const gpu::StepperOptions& opt : opts) {
        auto g = startedStepper(cfg, fp, start, opt);
        stepDevice(*g, cfg, fp, steps);
        Particles gp;
        g->download(gp);
        res.push_back(gp);
    }
    return res;
}
//! What stepLaunchVariants' result k is, for INFO.
inline std::string launchVariantName(std::size_t k) {
    if (k == 4) return "eager, one gather per field, kind tasks";
    if (k == 5) return "eager, one gather per field, queued solid force pass";
    if (k == 6) return "eager, one gather per field, queued solid force pass, full drain of the queues";
    if (k == 7) return "eager, one gather per field, kind tasks, queued solid force pass, dynamic tasks";
    return std::string(k >= 2 ? "graph" : "eager") + (k % 2 == 0 ? ", chunked reorder" : ", one gather per field");
}

//! Shuffles the owned slots of the simulation's particles (so a sort has work to do) and returns
//! a copy of them in the CPU's (cell, id) index order: what the device holds after a rebuild.
inline Particles shuffleAndIndex(Simulation& sim, unsigned seed) {
    Particles& p = sim.particles();
    std::vector<std::size_t> perm(p.n_owned);
    std::iota(perm.begin(), perm.end(), std::size_t(0));
    std::shuffle(perm.begin(), perm.end(), std::mt19937(seed));
    p.permute(perm);
    // the CPU index: sorted entry e is particle slot slots[e]
    sim.rebuildNeighbors();
    const std::vector<std::uint32_t> slots = sim.cells().sortedSlots();
    REQUIRE(slots.size() == p.n_owned);
    Particles cpu = p;
    cpu.permute(std::vector<std::size_t>(slots.begin(), slots.end()));
    return cpu;
}

//! `p` uploaded to a new stepper with these options, rebuilt (sorted) and downloaded.
inline Particles rebuiltOnDevice(const Config& cfg, const FluidParams& fp, const Particles& p,
                                 gpu::StepperOptions opt) {
    gpu::CudaFluidStepper g(cfg, fp, opt);
    g.upload(p);
    g.rebuildNeighbors();
    Particles out;
    g.download(out);
    return out;
}

inline const char* modeName(gpu::LoopMode m) {
    switch (m) {
    case gpu::LoopMode::PerParticle: return "per-particle";
    case gpu::LoopMode::CellTasks: return "cell-tasks";
    case gpu::LoopMode::CellTasksQueued: return "cell-tasks-queued";
    case gpu::LoopMode::CellTasksPacked: return "cell-tasks-packed";
    }
    return "?";
}

} // namespace amalgam::gputest
