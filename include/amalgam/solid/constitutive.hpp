// SPDX-License-Identifier: BSD-3-Clause
//! \file constitutive.hpp
//! \brief Elastoplastic (Drucker-Prager) constitutive update per particle: kinematics from
//! the velocity gradient, yield function (eq. 3), plastic potential (eq. 4), plastic
//! multiplier (eq. 6), deviatoric stress rate with the Jaumann terms (eqs. 5, 8), and the two
//! return mappings (tension cracking (9)-(10), stress scaling back (11)-(13)).
//!
//! Conventions (docs/model.md): sigma = -p I + s, p > 0 in compression, s deviatoric;
//! L_ab = dv_a/dx_b; eps_dot = (L + L^T)/2; Omega = (L - L^T)/2; e_dot = dev(eps_dot);
//! S = |s| = sqrt(s:s), sqrt(J2) = S / sqrt(2). In 2D plane strain the caller passes L with
//! zero z row/column; s_zz is carried (e_dot_zz = -tr(eps_dot)/3 != 0) and S, tr use all
//! three components.
//!
//! Pressure: the paper's solids take p from Tait's equation, so only s is integrated here.
//! returnMap() may change p (tension cracking); the solver uses that p for the forces of the
//! step. elastoplasticPressureRate() gives the hypoelastic rate for callers (and tests) that
//! integrate p instead.
//!
//! Plastic strain measure (our choice): von Mises equivalent plastic strain,
//! d eps_p = sqrt(2/3) |d e_p|, with d e_p the plastic deviatoric strain increment. The flow
//! rule contributes lambda_dot dt / sqrt(3) (plasticStrainIncrementFlow), the stress scaling
//! sqrt(2/3) |s_in - s_out| / (2G) (ReturnMapResult::dep). The solver sums both.
#pragma once

#include <amalgam/core/hd.hpp>
#include <amalgam/core/types.hpp>
#include <amalgam/solid/params.hpp>
#include <amalgam/solid/tensor_ops.hpp>

#include <cmath>

namespace amalgam {
namespace solid {

// ------------------------------------------------------------------ kinematics

//! Strain rate eps_dot = (L + L^T)/2.
AMALGAM_HD_INLINE SymTensor3 strainRate(const Mat3& L) { return symPart(L); }
//! Spin Omega = (L - L^T)/2.
AMALGAM_HD_INLINE Mat3 spinTensor(const Mat3& L) { return skewPart(L); }
//! Deviatoric strain rate e_dot = eps_dot - tr(eps_dot) I / 3.
AMALGAM_HD_INLINE SymTensor3 deviatoricStrainRate(const Mat3& L) { return deviator(symPart(L)); }

//! Cauchy stress sigma = -p I + s.
AMALGAM_HD_INLINE SymTensor3 cauchyStress(const SymTensor3& s, real p) {
    return symMake(s.xx - p, s.xy, s.xz, s.yy - p, s.yz, s.zz - p);
}
//! Pressure of a stress, p = -tr(sigma)/3.
AMALGAM_HD_INLINE real pressureOf(const SymTensor3& sigma) { return -sigma.trace() / 3; }

// ------------------------------------------------------------------ yield surface

//! sqrt(J2) = S / sqrt(2) of a deviatoric s.
AMALGAM_HD_INLINE real sqrtJ2(const SymTensor3& s) { return std::sqrt(real(0.5) * s.ddot_self()); }
//! Cone radius in sqrt(J2): 3 alpha p + gamma_dp (negative beyond the apex).
AMALGAM_HD_INLINE real coneRadius(real p, const SolidParams& prm) { return 3 * prm.alpha * p + prm.gamma_dp; }
//! Eq. (3): f = S/sqrt2 - 3 alpha p - gamma_dp.
AMALGAM_HD_INLINE real yieldFunction(const SymTensor3& s, real p, const SolidParams& prm) {
    return sqrtJ2(s) - coneRadius(p, prm);
}
//! Eq. (4): g = S/sqrt2 - 3 beta p.
AMALGAM_HD_INLINE real plasticPotential(const SymTensor3& s, real p, const SolidParams& prm) {
    return sqrtJ2(s) - 3 * prm.beta * p;
}
//! Stress scale used for the relative yield tolerance: sqrt(J2) + 3 alpha |p| + |gamma_dp|.
AMALGAM_HD_INLINE real yieldScale(const SymTensor3& s, real p, const SolidParams& prm) {
    return sqrtJ2(s) + 3 * prm.alpha * std::fabs(p) + std::fabs(prm.gamma_dp);
}
//! True when (s, p) is on or outside the yield surface, f >= -tol * scale.
AMALGAM_HD_INLINE bool onOrOutsideYield(const SymTensor3& s, real p, const SolidParams& prm) {
    return yieldFunction(s, p, prm) >= -prm.yield_rel_tol * yieldScale(s, p, prm);
}

// ------------------------------------------------------------------ flow rule

//! Eq. (6): lambda_dot = ((sqrt2 G / S) s:e_dot + 3 K alpha tr(eps_dot)) / (G + 9 K alpha beta)
//! when plasticity is on, the state is on/outside the surface (onOrOutsideYield) and the
//! numerator is positive (loading); else 0. At S = 0 (apex) the s:e_dot/S term is taken as 0.
AMALGAM_HD_INLINE real plasticMultiplier(const SymTensor3& s, real p, const SymTensor3& eps_dot,
                                         const SolidParams& prm) {
    if (!prm.plasticity) return 0;
    if (!onOrOutsideYield(s, p, prm)) return 0;
    const real S = symNorm(s);
    const SymTensor3 e_dot = deviator(eps_dot);
    const real sde_over_S = S > 0 ? ddot(s, e_dot) / S : real(0);
    const real num = std::sqrt(real(2)) * prm.G * sde_over_S + 3 * prm.K * prm.alpha * eps_dot.trace();
    if (!(num > 0)) return 0;
    return num / (prm.G + 9 * prm.K * prm.alpha * prm.beta);
}

//! Eq. (5): s_dot = 2G (e_dot - lambda_dot s / (sqrt2 S)) + Omega s - s Omega.
//! lambda_dot from plasticMultiplier(); optionally returned through lambda_dot_out.
AMALGAM_HD_INLINE SymTensor3 deviatoricStressRate(const SymTensor3& s, real p, const Mat3& L,
                                                  const SolidParams& prm, real* lambda_dot_out = nullptr) {
    const SymTensor3 eps_dot = strainRate(L);
    const Mat3 W = spinTensor(L);
    const real lam = plasticMultiplier(s, p, eps_dot, prm);
    if (lambda_dot_out) *lambda_dot_out = lam;
    SymTensor3 rate = symScale(2 * prm.G, deviator(eps_dot));
    const real S = symNorm(s);
    if (lam > 0 && S > 0) rate = symAxpy(rate, -2 * prm.G * lam / (std::sqrt(real(2)) * S), s);
    return symAdd(rate, jaumannTerm(W, s));
}

//! Hypoelastic pressure rate consistent with the flow rule: p_dot = -K (tr(eps_dot) - 3 beta lambda_dot).
//! (The paper's solver takes p from Tait instead; with beta = 0 both agree to first order.)
AMALGAM_HD_INLINE real elastoplasticPressureRate(const Mat3& L, real lambda_dot, const SolidParams& prm) {
    return -prm.K * (matTrace(L) - 3 * prm.beta * lambda_dot);
}

//! One explicit (forward Euler) update s + dt s_dot with eq. (5). The return mapping is
//! separate (returnMap), to be applied after the pressure of the new state is known.
AMALGAM_HD_INLINE SymTensor3 integrateDeviatoricStress(const SymTensor3& s, real p, const Mat3& L,
                                                       const SolidParams& prm, real dt,
                                                       real* lambda_dot_out = nullptr) {
    return symAxpy(s, dt, deviatoricStressRate(s, p, L, prm, lambda_dot_out));
}

//! Equivalent plastic strain increment of the flow rule: sqrt(2/3) |e_p_dot| dt = lambda_dot dt / sqrt3.
AMALGAM_HD_INLINE real plasticStrainIncrementFlow(real lambda_dot, real dt) {
    return lambda_dot * dt / std::sqrt(real(3));
}

// ------------------------------------------------------------------ return mapping

//! Tension cracking, eqs. (9)-(10): if 3 alpha p + gamma < 0 (beyond the apex) set p to the
//! apex p~ = -gamma / (3 alpha) (i.e. sigma_aa += p + gamma/(3 alpha)); s is untouched.
//! With alpha <= 0 the cone has no apex (a cylinder) and nothing is done. Returns true if p moved.
AMALGAM_HD_INLINE bool applyTensionCracking(real& p, const SolidParams& prm) {
    if (!(prm.alpha > 0)) return false;
    if (!(coneRadius(p, prm) < 0)) return false;
    p = prm.gamma_dp > 0 ? -prm.gamma_dp / (3 * prm.alpha) : real(0);
    return true;
}

//! Scale s to sqrt(J2) = rad if it lies beyond (rad <= 0 gives s = 0). Returns true if scaled.
AMALGAM_HD_INLINE bool scaleDeviatorToRadius(SymTensor3& s, real rad) {
    const real q = sqrtJ2(s);
    if (!(q > rad)) return false;
    const real r = rad > 0 ? rad / q : real(0);
    s = symScale(r, s);
    return true;
}

//! Stress scaling back, eqs. (11)-(13): if S/sqrt2 > 3 alpha p + gamma, s <- r s with
//! r = sqrt2 (3 alpha p + gamma) / S, clamped to r >= 0 (beyond the apex s becomes 0; the
//! state is only inside the cone then if tension cracking ran first). Returns true if scaled.
AMALGAM_HD_INLINE bool applyStressScaling(SymTensor3& s, real p, const SolidParams& prm) {
    return scaleDeviatorToRadius(s, coneRadius(p, prm));
}

struct ReturnMapResult {
    SymTensor3 s;       //!< corrected deviatoric stress
    real p{0};          //!< corrected pressure
    bool yielded{false}; //!< any correction applied (cracked || scaled)
    bool cracked{false}; //!< tension cracking moved p to the apex
    bool scaled{false};  //!< stress scaling changed s
    real dep{0};        //!< equivalent plastic strain increment of the scaling, sqrt(2/3)|ds|/(2G)
};

//! Both return mappings in the model's order (tension cracking, then stress scaling), each
//! applied only when switched on in prm.
AMALGAM_HD_INLINE ReturnMapResult returnMap(const SymTensor3& s, real p, const SolidParams& prm) {
    ReturnMapResult out;
    out.s = s;
    out.p = p;
    if (prm.tension_cracking) out.cracked = applyTensionCracking(out.p, prm);
    if (prm.stress_scaling) {
        // After cracking p sits at the apex, where the cone radius is 0 by construction (use
        // 0 exactly rather than the round-off of 3 alpha p~ + gamma), so s becomes exactly 0.
        out.scaled = out.cracked ? scaleDeviatorToRadius(out.s, 0) : applyStressScaling(out.s, out.p, prm);
        if (out.scaled && prm.G > 0)
            out.dep = std::sqrt(real(2) / 3) * symNorm(symSub(s, out.s)) / (2 * prm.G);
    }
    out.yielded = out.cracked || out.scaled;
    return out;
}

// ------------------------------------------------------------------ initial state

//! Lateral stress ratio K0 = sigma_h / sigma_v of a linear elastic layer loaded by its own
//! weight with no lateral strain (oedometric): nu / (1 - nu).
AMALGAM_HD_INLINE real geostaticK0(real nu) { return nu / (1 - nu); }

//! The geostatic (at-rest) stress sigma = -p I + s = -q (K0 I + (1 - K0) g g), with q = rho |g|
//! depth the weight above and g the unit gravity direction (compression negative):
//! p = q (1 + 2 K0) / 3, s = -q (1 - K0) (g g - I/3). With 0 <= K0 <= 1 the principal stresses
//! are -q (vertical) and -K0 q (both lateral; in 2D plane strain z is lateral too).
struct GeostaticState {
    real p{0};
    SymTensor3 s{};
};
AMALGAM_HD_INLINE GeostaticState geostaticState(real q, real k0, const Vec3& g_unit) {
    return GeostaticState{q * (1 + 2 * k0) / 3, symScale(-q * (1 - k0), deviator(symOuter(g_unit, g_unit)))};
}

} // namespace solid
} // namespace amalgam
