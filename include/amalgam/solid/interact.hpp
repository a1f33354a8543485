// SPDX-License-Identifier: BSD-3-Clause
//! \file interact.hpp
//! \brief Elastoplastic solid: pair functors for the velocity gradient and the stress part of
//! the momentum equation (model.md §1 eq. 28, §2), host/device.
//!
//!  - velocity gradient  L_i = sum_j V_j (v_j - v_i) (x) gradW_ij over solid and wall
//!    neighbours (walls are at rest: a solid sticks to them, which gives sand its base friction)
//!  - momentum, deviatoric and artificial-stress part:
//!    a_i += sum_j m_j [ (s_i/rho_i^2 + s_j/rho_j^2) + f_ij^n (R_i + R_j) ] . gradW_ij
//!    with f_ij = W(r)/W(dx) (Monaghan 2000); the pressure part -p I lives in fluidPair.
//!    R (which already carries the 1/rho^2) only between two solid particles.
#pragma once

#include <amalgam/core/types.hpp>
#include <amalgam/fluid/interact.hpp>
#include <amalgam/solid/artificial_stress.hpp>
#include <amalgam/solid/constitutive.hpp>
#include <amalgam/solid/tensor_ops.hpp>

namespace amalgam::solid {

//! Six component arrays of a symmetric tensor field (Tensor6 order xx xy xz yy yz zz).
struct SymField {
    real* c[6];
    AMALGAM_HD_INLINE SymTensor3 get(std::uint32_t i) const {
        return SymTensor3{c[0][i], c[1][i], c[2][i], c[3][i], c[4][i], c[5][i]};
    }
    AMALGAM_HD_INLINE void set(std::uint32_t i, const SymTensor3& t) const {
        c[0][i] = t.xx; c[1][i] = t.xy; c[2][i] = t.xz; c[3][i] = t.yy; c[4][i] = t.yz; c[5][i] = t.zz;
    }
};

struct SolidPairParams {
    real as_eps{0};  //!< artificial stress epsilon (0 = off)
    int as_n{4};     //!< exponent n of f_ij^n
    real w_dx{0};    //!< W(dx), dx the initial particle spacing
};

//! Particle kinds that carry deviatoric stress.
AMALGAM_HD_INLINE bool isSolidKind(std::int32_t k) { return k == kSolid || k == kFixedSolid; }

//! L_i += V_j (v_j - v_i) (x) gradW_ij for a solid particle i.
AMALGAM_HD_INLINE void velocityGradientPair(const FluidView& V, std::uint32_t i, std::uint32_t j, const Vec3& gw,
                                            Mat3& L) {
    const std::int32_t kj = V.kind[j];
    if (!(isSolidKind(kj) || kj == kBoundary)) return;
    const real vol = V.m[j] / V.rho[j];
    const real dv[3] = {V.vx[j] - V.vx[i], V.vy[j] - V.vy[i], V.vz[j] - V.vz[i]};
    for (int a = 0; a < 3; ++a) {
        const real f = vol * dv[a];
        L(a, 0) += f * gw.x;
        L(a, 1) += f * gw.y;
        L(a, 2) += f * gw.z;
    }
}

//! Deviatoric and artificial-stress acceleration of particle i from neighbour j.
AMALGAM_HD_INLINE void stressPair(const SolidPairParams& P, const Kernel& K, const FluidView& V, const SymField& s,
                                  const SymField& R, std::uint32_t i, std::uint32_t j, real r, const Vec3& gw,
                                  Vec3& acc) {
    const real inv2i = real(1) / (V.rho[i] * V.rho[i]);
    const real inv2j = real(1) / (V.rho[j] * V.rho[j]);
    SymTensor3 t = symAxpy(symScale(inv2i, s.get(i)), inv2j, s.get(j));
    if (P.as_eps > 0 && isSolidKind(V.kind[i]) && isSolidKind(V.kind[j])) {
        const real f = artificialStressFactor(K.W(r), P.w_dx, P.as_n);
        t = symAxpy(t, f, symAdd(R.get(i), R.get(j)));
    }
    acc += V.m[j] * (t * gw);
}

//! Artificial stress R_i from the total stress sigma = -p I + s (2D plane strain: closed form).
AMALGAM_HD_INLINE SymTensor3 artificialStressOf(const SymTensor3& s, real p, real rho, real eps, int dim) {
    const SymTensor3 sigma = cauchyStress(s, p);
    return dim == 2 ? artificialStress2D(sigma, rho, eps) : artificialStress(sigma, rho, eps);
}

} // namespace amalgam::solid
