// SPDX-License-Identifier: BSD-3-Clause
//! \file interact.hpp
//! \brief Weakly compressible SPH fluid: pair functors and per-particle updates.
//!
//! Every function is AMALGAM_HD: the CPU loop (src/solver) and the CUDA kernels (cuda/) call
//! the same code. Sums follow ../shared/docs/model.md section 1:
//!  - continuity  Drho_i/Dt = sum_j m_j v_ij . gradW_ij  (+ density diffusion, below)
//!  - momentum    Dv_i/Dt = -sum_j m_j (p_i/rho_i^2 + p_j/rho_j^2 + Pi_ij) gradW_ij
//!                          + laminar viscosity (Morris et al. 1997) + g
//!  - artificial viscosity (27), Pi_ij = (-alpha c Omega_ij + beta Omega_ij^2) / rhobar_ij
//!    for approaching pairs, Omega_ij = h v_ij.x_ij / (r^2 + 0.01 h^2)
//!  - density diffusion (delta-SPH, Molteni & Colagrossi 2009) with the hydrostatic
//!    correction of Fourtakas et al. 2019, fluid-fluid pairs only
//!  - walls: layers of boundary particles whose pressure, density and velocity are
//!    extrapolated from the fluid (Adami, Hu & Adams 2012, "generalized wall BC").
#pragma once

#include <amalgam/core/types.hpp>
#include <amalgam/fluid/eos.hpp>
#include <amalgam/neighbor/cell_grid.hpp>
#include <amalgam/particles/particles.hpp>
#include <amalgam/sph/kernel.hpp>

#include <cstdint>

namespace amalgam {

constexpr int kMaxMaterials = 8;

//! Raw pointers to the particle fields the fluid sums read/write (host or device memory).
struct FluidView {
    const real *x, *y, *z;
    const real *vx, *vy, *vz;
    const real *rho, *p, *m;
    const std::int32_t *kind, *material;
    //! Wall particles: velocity extrapolated from the fluid for the no-slip viscous term.
    const real *wvx, *wvy, *wvz;
};

struct FluidParams {
    Kernel kernel;
    real support2{0};  //!< (2h)^2
    real eta2{0};      //!< 0.01 h^2
    real av_alpha{0}, av_beta{0};
    real delta{0};     //!< density diffusion coefficient (0 = off)
    Vec3 g{};          //!< gravity
    int n_materials{1};
    TaitEos eos[kMaxMaterials];
    real mu[kMaxMaterials]{}; //!< dynamic viscosity [Pa s]
    bool viscous{false};      //!< some material has mu > 0 (setViscosity keeps it current)
};

//! Sets the materials' viscosities and FluidParams::viscous.
inline void setViscosity(FluidParams& P, int material, real mu) {
    P.mu[material] = mu;
    P.viscous = false;
    for (int m = 0; m < kMaxMaterials; ++m) P.viscous = P.viscous || P.mu[m] > 0;
}

struct FluidAccum {
    Vec3 a{};
    real drho{0};
};

//! What fluidPair reads of one particle (besides its position), with the quotients of its own
//! state that the pair sums use (p / rho^2, m / rho and the hydrostatic density gradient), so a
//! pair pays for none of them. The CPU loop and most GPU kernels build it from a FluidView
//! (fluidPoint); the packed GPU force kernel loads the same values, computed by the same
//! function before the pass, from interleaved copies. Either way fluidPairOf sees the same
//! numbers.
struct FluidPoint {
    Vec3 v{};
    real rho{0}, p{0}, m{0};
    std::int32_t kind{0}, material{0};
    Vec3 wv{};      //!< a wall's no-slip velocity (read only by the laminar viscosity)
    real inv_rho{0}; //!< 1 / rho
    real pr2{0};     //!< p / rho^2
    real vol{0};     //!< m / rho
    real hgrad{0};   //!< rho^2 / (gamma (p + B)) = rho / c^2 of its material's Tait EOS
};

//! The quotients of FluidPoint from rho, p, m and the material's EOS: one division, and a
//! second for hgrad where the density diffusion (its only reader) is on; else hgrad = 0.
AMALGAM_HD_INLINE void fluidPointQuotients(const FluidParams& P, FluidPoint& a) {
    a.inv_rho = real(1) / a.rho;
    a.pr2 = a.p * (a.inv_rho * a.inv_rho);
    a.vol = a.m * a.inv_rho;
    if (P.delta > 0) {
        const TaitEos& e = P.eos[a.material];
        a.hgrad = a.rho * a.rho / (e.gamma * (a.p + e.B));
    }
}

AMALGAM_HD_INLINE FluidPoint fluidPoint(const FluidParams& P, const FluidView& V, std::uint32_t j) {
    FluidPoint a{Vec3{V.vx[j], V.vy[j], V.vz[j]}, V.rho[j], V.p[j], V.m[j], V.kind[j], V.material[j],
                 Vec3{V.wvx[j], V.wvy[j], V.wvz[j]}};
    fluidPointQuotients(P, a);
    return a;
}

//! What fluidPairOf reads of the scene through a policy, so a kernel written for one kind of
//! scene can fix it at compile time. RuntimePairs reads all of it from FluidParams (the CPU
//! loop and every kernel by default).
struct RuntimePairs {
    static AMALGAM_HD_INLINE real gradWOverR(const FluidParams& P, real r) { return P.kernel.gradWOverR(r); }
    static AMALGAM_HD_INLINE real c0(const FluidParams& P, int material) { return P.eos[material].c0; }
    static AMALGAM_HD_INLINE bool viscous(const FluidParams& P) { return P.viscous; }
};

//! The policy of the commonest fluid scene (the SPHERIC benchmark's): the Wendland kernel, one
//! sound speed for every material, no laminar viscosity. Where leanPairsApply(P) holds,
//! fluidPairOf<LeanPairs> computes what fluidPairOf<RuntimePairs> does with the same
//! operations, without the kernel's type test, the viscosity test and the sound speeds indexed
//! by material in the pair body: the same bits on the CPU (tested), and on the GPU where nvcc
//! contracts the two bodies into the same FMAs (tested for the packed force pass, which uses
//! it; the queued pass's two bodies were contracted differently).
struct LeanPairs {
    static AMALGAM_HD_INLINE real gradWOverR(const FluidParams& P, real r) { return P.kernel.wendlandGradWOverR(r); }
    static AMALGAM_HD_INLINE real c0(const FluidParams& P, int) { return P.eos[0].c0; }
    static AMALGAM_HD_INLINE bool viscous(const FluidParams&) { return false; }
};

//! True where LeanPairs gives RuntimePairs' values for every pair of a scene with parameters P.
inline bool leanPairsApply(const FluidParams& P) {
    if (P.kernel.type != KernelType::WendlandC2 || P.viscous) return false;
    for (int m = 1; m < P.n_materials; ++m)
        if (P.eos[m].c0 != P.eos[0].c0) return false;
    return true;
}

//! Contribution of neighbour J to fluid particle I's acceleration and density rate
//! (x_ij = x_i - x_j, r2 = |x_ij|^2 < support^2). One square root and one division per pair:
//! the particles' own quotients come with the points, grad W / r needs no division for the
//! Wendland kernel, and one reciprocal of (r^2 + eta^2)(rho_i + rho_j) serves the artificial
//! viscosity, the laminar viscosity and the density diffusion.
template <class Spec = RuntimePairs>
AMALGAM_HD_INLINE void fluidPairOf(const FluidParams& P, const FluidPoint& I, const FluidPoint& J, const Vec3& xij,
                                   real r2, FluidAccum& acc) {
    const real r = std::sqrt(r2);
    const Vec3 gw = xij * Spec::gradWOverR(P, r);
    const real mj = J.m;
    const real rhoi = I.rho, rhoj = J.rho;
    const int mi = I.material, mjm = J.material;
    const real d = r2 + P.eta2, rsum = rhoi + rhoj;
    const real inv_drs = real(1) / (d * rsum);
    const real inv_d = inv_drs * rsum; // 1 / (r^2 + eta^2)

    // continuity, with the wall's own (prescribed) velocity
    const Vec3 vij{I.v.x - J.v.x, I.v.y - J.v.y, I.v.z - J.v.z};
    acc.drho += mj * dot(vij, gw);

    // pressure
    real coef = I.pr2 + J.pr2;

    // artificial viscosity (27) for approaching pairs
    const real vr = dot(vij, xij);
    if (vr < 0 && (P.av_alpha > 0 || P.av_beta > 0)) {
        const real omega = P.kernel.h * vr * inv_d;
        const real cbar = real(0.5) * (Spec::c0(P, mi) + Spec::c0(P, mjm));
        // / rhobar = 2 / (rho_i + rho_j)
        coef += (-P.av_alpha * cbar * omega + P.av_beta * omega * omega) * (2 * d * inv_drs);
    }
    acc.a -= (mj * coef) * gw;

    // laminar viscosity (Morris et al. 1997); walls use the extrapolated no-slip velocity
    if (Spec::viscous(P)) {
        const real mu_i = P.mu[mi], mu_j = P.mu[mjm];
        if (mu_i + mu_j > 0) {
            const Vec3 vj = J.kind == kBoundary ? J.wv : J.v;
            const Vec3 vv{I.v.x - vj.x, I.v.y - vj.y, I.v.z - vj.z};
            // m_j / (rho_i rho_j (r^2 + eta^2)) = V_j / (rho_i (r^2 + eta^2))
            const real f = (mu_i + mu_j) * J.vol * dot(xij, gw) * inv_d * I.inv_rho;
            acc.a += f * vv;
        }
    }

    // density diffusion with hydrostatic correction, fluid-fluid only (not walls, not solids)
    if (P.delta > 0 && I.kind == kFluid && J.kind == kFluid) {
        // Hydrostatic part of rho_j - rho_i. Depth grows along g: (depth_j - depth_i) |g| =
        // -x_ij . g. Fourtakas et al. 2019 use rho0 ((1 + rho0 g ddepth / B)^(1/gamma) - 1), the
        // density gradient at the free surface. Deep in a column the Tait hydrostatic gradient
        // drho/ddepth = rho g / c(rho)^2 is smaller (by 6% at 1 m for c0 = 10 sqrt(g H)) and the
        // mismatch biases the density next to walls, where the sum is one-sided. We use the
        // local gradient, rho / c^2 = rho^2 / (gamma (p + B)) (Tait: c^2 = gamma (p + B) / rho),
        // averaged over the pair's two particles.
        const real drho_h = -dot(xij, P.g) * (real(0.5) * (I.hgrad + J.hgrad));
        const real psi = 2 * ((rhoj - rhoi) - drho_h);
        // Laplacian-type sum: sum_j V_j psi (x_ji . gradW) / r^2, with x_ji = -x_ij
        acc.drho += P.delta * P.kernel.h * Spec::c0(P, mi) * J.vol * psi * (-dot(xij, gw)) * inv_d;
    }
}

//! Contribution of neighbour j to fluid particle I (the point of slot i) of a FluidView.
AMALGAM_HD_INLINE void fluidPair(const FluidParams& P, const FluidView& V, const FluidPoint& I, std::uint32_t j,
                                 const Vec3& xij, real r2, FluidAccum& acc) {
    fluidPairOf(P, I, fluidPoint(P, V, j), xij, r2, acc);
}

//! Summation density contribution of j to i (add the self term m_i W(0) separately).
AMALGAM_HD_INLINE real densityPair(const FluidParams& P, const FluidView& V, std::uint32_t j, real r2) {
    return V.m[j] * P.kernel.W(std::sqrt(r2));
}

//! Accumulators of the Adami wall extrapolation for one wall particle.
struct WallAccum {
    real sum_w{0};
    real sum_pw{0};
    Vec3 sum_rho_r_w{}; //!< sum_f rho_f (x_w - x_f) W
    Vec3 sum_v_w{};
};

AMALGAM_HD_INLINE void wallPair(const FluidParams& P, const FluidView& V, std::uint32_t j,
                                const Vec3& xwj, real r2, WallAccum& acc) {
    if (V.kind[j] == kBoundary) return;
    const real w = P.kernel.W(std::sqrt(r2));
    acc.sum_w += w;
    acc.sum_pw += V.p[j] * w;
    acc.sum_rho_r_w += (V.rho[j] * w) * xwj;
    acc.sum_v_w += w * Vec3{V.vx[j], V.vy[j], V.vz[j]};
}

//! True if cell c of the grid holds a particle that is not a wall ("wet"). A wall particle
//! with no wet cell around it meets only walls, which wallPair skips: its sum is empty, so the
//! wall stage may skip its loop (CPU and GPU; `kind` is indexed by particle slot).
AMALGAM_HD_INLINE bool cellHoldsNonWall(const CellGridView& g, const std::int32_t* kind, std::uint32_t c) {
    for (std::uint32_t k = g.cell_start[c]; k < g.cell_end[c]; ++k)
        if (kind[g.slot ? g.slot[k] : k] != kBoundary) return true;
    return false;
}

struct WallState {
    real p{0}, rho{0};
    Vec3 v_noslip{};
};

//! Wall pressure p_w = (sum p_f W + (g - a_w).sum rho_f x_wf W) / sum W, density from the
//! wall material's EOS, and the no-slip velocity 2 v_w - v~ (Adami et al. 2012, eqs. 22-27).
AMALGAM_HD_INLINE WallState wallFinish(const FluidParams& P, const WallAccum& acc, const Vec3& v_wall,
                                       const Vec3& a_wall, int material) {
    WallState s;
    const TaitEos& e = P.eos[material];
    if (acc.sum_w <= 0) {
        s.p = 0;
        s.rho = e.rho0;
        s.v_noslip = v_wall;
        return s;
    }
    const Vec3 ga = P.g - a_wall;
    s.p = (acc.sum_pw + dot(ga, acc.sum_rho_r_w)) / acc.sum_w;
    s.rho = s.p > -e.B ? e.density(s.p) : e.rho0 * real(1e-3);
    const Vec3 vt = acc.sum_v_w * (real(1) / acc.sum_w);
    s.v_noslip = real(2) * v_wall - vt;
    return s;
}

} // namespace amalgam
