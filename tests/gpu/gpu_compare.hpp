// SPDX-License-Identifier: BSD-3-Clause
//! \file gpu_compare.hpp
//! \brief Helpers of the GPU tests: decks, perturbations, and GPU-vs-CPU field differences
//! compared particle by particle after matching global ids.
#pragma once

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/particles/particles.hpp>

#include "spheric_deck.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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

//! Slots of p in increasing id order.
inline std::vector<std::size_t> byId(const Particles& p) {
    std::vector<std::size_t> o(p.n_owned);
    std::iota(o.begin(), o.end(), std::size_t(0));
    std::sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    return o;
}

enum class Only { All, Fluid, Boundary };

struct Diff {
    std::string what;
    double max_abs{0}; //!< max_i |gpu_i - cpu_i| (Euclidean for vectors)
    double ref{0};     //!< max_i |cpu_i|
    std::size_t count{0};
    double rel() const { return ref > 0 ? max_abs / ref : max_abs; }
};

//! Max-norm relative difference of a scalar or 3-vector field (components c0..c2; c1, c2 may be
//! null), over the particles selected by `only`, matched by id.
inline Diff diffField(const std::string& what, const Particles& g, const Particles& c,
                      std::vector<real> Particles::*c0, std::vector<real> Particles::*c1,
                      std::vector<real> Particles::*c2, Only only) {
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
        if (only == Only::Fluid && c.kind[b] != kFluid) continue;
        if (only == Only::Boundary && c.kind[b] != kBoundary) continue;
        double e2 = 0, r2 = 0;
        for (auto f : {c0, c1, c2}) {
            if (!f) continue;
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

inline Diff diffScalar(const std::string& what, const Particles& g, const Particles& c, std::vector<real> Particles::*f,
                       Only only = Only::All) {
    return diffField(what, g, c, f, nullptr, nullptr, only);
}
inline Diff diffVector(const std::string& what, const Particles& g, const Particles& c, std::vector<real> Particles::*fx,
                       std::vector<real> Particles::*fy, std::vector<real> Particles::*fz, Only only = Only::All) {
    return diffField(what, g, c, fx, fy, fz, only);
}

//! One line per comparison, grep-able ("GPUCMP").
inline void report(const std::string& context, const Diff& d, double tol) {
    std::printf("GPUCMP %-44s %-10s n=%-7zu max|d|=%.3e max|ref|=%.3e rel=%.3e tol=%.0e %s\n", context.c_str(),
                d.what.c_str(), d.count, d.max_abs, d.ref, d.rel(), tol, d.rel() <= tol ? "ok" : "EXCEEDS");
    std::fflush(stdout);
}

inline const char* modeName(gpu::LoopMode m) {
    switch (m) {
    case gpu::LoopMode::PerParticle: return "per-particle";
    case gpu::LoopMode::CellTasks: return "cell-tasks";
    case gpu::LoopMode::CellTasksQueued: return "cell-tasks-queued";
    }
    return "?";
}

} // namespace amalgam::gputest
