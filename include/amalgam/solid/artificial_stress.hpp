// SPDX-License-Identifier: BSD-3-Clause
//! \file artificial_stress.hpp
//! \brief Monaghan (2000) / Gray, Monaghan & Swift (2001) artificial stress against the
//! tensile instability, and the symmetric 3x3 eigen solver (cyclic Jacobi) it needs.
//!
//! Per particle: A = sigma / rho^2 is rotated to its principal axes; each principal value
//! A'_a > 0 (tension) gives R'_a = -eps A'_a, compressive ones give 0; R = Q R' Q^T. In the
//! momentum equation the pair term is (R_i + R_j) f_ij^n with f_ij = W(r_ij) / W(dp).
#pragma once

#include <amalgam/core/hd.hpp>
#include <amalgam/core/types.hpp>
#include <amalgam/solid/tensor_ops.hpp>

#include <cfloat>
#include <cmath>

namespace amalgam {
namespace solid {

//! Eigen-decomposition A = Q diag(values) Q^T; column k of Q is the unit eigenvector of
//! values[k]; values ascending; Q orthogonal (right- or left-handed).
struct SymEigen3 {
    real values[3]{0, 0, 0};
    Mat3 vectors; //!< columns are eigenvectors
    int sweeps{0}; //!< Jacobi sweeps used (diagnostics)
};

//! Cyclic Jacobi eigen solver for a symmetric 3x3 tensor. Each rotation zeroes one
//! off-diagonal entry using t = sign(theta) / (|theta| + sqrt(theta^2 + 1)) (the smaller
//! rotation, stable); sweeps stop when the off-diagonal mass falls below eps^2 of the total,
//! or after max_sweeps (converges quadratically; typically 3-6 sweeps in double).
AMALGAM_HD_INLINE SymEigen3 symEigen(const SymTensor3& A, int max_sweeps = 50) {
    // Work on A / max|A_ij| so that squares neither underflow nor overflow.
    real amax = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            const real v = std::fabs(symGet(A, i, j));
            amax = v > amax ? v : amax;
        }
    const real scale = amax > 0 ? amax : real(1);
    real a[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a[i][j] = symGet(A, i, j) / scale;
    Mat3 V = matIdentity();
    const real eps = sizeof(real) == sizeof(double) ? real(DBL_EPSILON) : real(FLT_EPSILON);
    int sweep = 0;
    for (; sweep < max_sweeps; ++sweep) {
        const real off = a[0][1] * a[0][1] + a[0][2] * a[0][2] + a[1][2] * a[1][2];
        const real dia = a[0][0] * a[0][0] + a[1][1] * a[1][1] + a[2][2] * a[2][2];
        if (!(off > eps * eps * real(1e-4) * (dia + 2 * off))) break; // also stops on NaN
        for (int pq = 0; pq < 3; ++pq) {
            const int p = pq == 2 ? 1 : 0;
            const int q = pq == 0 ? 1 : 2;
            const real apq = a[p][q];
            if (apq == 0) continue;
            const real theta = (a[q][q] - a[p][p]) / (2 * apq);
            real t;
            const real at = std::fabs(theta);
            if (at > real(1) / eps) {
                t = real(0.5) / theta; // theta^2 would lose apq entirely (or overflow)
            } else {
                t = real(1) / (at + std::sqrt(theta * theta + 1));
                if (theta < 0) t = -t;
            }
            const real c = real(1) / std::sqrt(t * t + 1);
            const real s = t * c;
            a[p][p] -= t * apq;
            a[q][q] += t * apq;
            a[p][q] = a[q][p] = 0;
            for (int r = 0; r < 3; ++r) {
                if (r != p && r != q) {
                    const real arp = a[r][p], arq = a[r][q];
                    a[r][p] = a[p][r] = c * arp - s * arq;
                    a[r][q] = a[q][r] = s * arp + c * arq;
                }
                const real vrp = V(r, p), vrq = V(r, q);
                V(r, p) = c * vrp - s * vrq;
                V(r, q) = s * vrp + c * vrq;
            }
        }
    }
    SymEigen3 e;
    e.sweeps = sweep;
    int idx[3] = {0, 1, 2};
    // sort ascending (three compare-swaps)
    const real d[3] = {a[0][0], a[1][1], a[2][2]};
    if (d[idx[0]] > d[idx[1]]) { const int k = idx[0]; idx[0] = idx[1]; idx[1] = k; }
    if (d[idx[1]] > d[idx[2]]) { const int k = idx[1]; idx[1] = idx[2]; idx[2] = k; }
    if (d[idx[0]] > d[idx[1]]) { const int k = idx[0]; idx[0] = idx[1]; idx[1] = k; }
    for (int k = 0; k < 3; ++k) {
        e.values[k] = d[idx[k]] * scale;
        for (int r = 0; r < 3; ++r) e.vectors(r, k) = V(r, idx[k]);
    }
    return e;
}

//! Q diag(values) Q^T.
AMALGAM_HD_INLINE SymTensor3 symFromEigen(const real values[3], const Mat3& Q) {
    SymTensor3 r;
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            real v = 0;
            for (int k = 0; k < 3; ++k) v += Q(i, k) * values[k] * Q(j, k);
            symSet(r, i, j, v);
        }
    return r;
}

//! Artificial stress of one particle (3D, general sigma): R = Q diag(R'_a) Q^T with
//! R'_a = -eps sigma'_a / rho^2 for sigma'_a > 0, 0 otherwise.
AMALGAM_HD_INLINE SymTensor3 artificialStress(const SymTensor3& sigma, real rho, real eps) {
    const real inv_rho2 = real(1) / (rho * rho);
    const SymEigen3 e = symEigen(symScale(inv_rho2, sigma));
    real r[3];
    for (int k = 0; k < 3; ++k) r[k] = e.values[k] > 0 ? -eps * e.values[k] : real(0);
    return symFromEigen(r, e.vectors);
}

//! Artificial stress for 2D plane strain (sigma_xz = sigma_yz = 0, those are ignored):
//! closed-form rotation of the xy block by theta = atan2(2 s_xy, s_xx - s_yy) / 2; sigma_zz is
//! a principal value by itself.
AMALGAM_HD_INLINE SymTensor3 artificialStress2D(const SymTensor3& sigma, real rho, real eps) {
    const real inv_rho2 = real(1) / (rho * rho);
    const real axx = sigma.xx * inv_rho2, ayy = sigma.yy * inv_rho2, axy = sigma.xy * inv_rho2;
    const real azz = sigma.zz * inv_rho2;
    const real half_diff = real(0.5) * (axx - ayy);
    const real mean = real(0.5) * (axx + ayy);
    const real rad = std::sqrt(half_diff * half_diff + axy * axy);
    const real l1 = mean + rad, l2 = mean - rad; // along (c, s) and (-s, c)
    const real th = real(0.5) * std::atan2(2 * axy, axx - ayy);
    const real c = std::cos(th), s = std::sin(th);
    const real r1 = l1 > 0 ? -eps * l1 : real(0);
    const real r2 = l2 > 0 ? -eps * l2 : real(0);
    SymTensor3 R;
    R.xx = r1 * c * c + r2 * s * s;
    R.yy = r1 * s * s + r2 * c * c;
    R.xy = (r1 - r2) * c * s;
    R.zz = azz > 0 ? -eps * azz : real(0);
    return R;
}

//! Pair factor f_ij^n = (W(r_ij) / W(dp))^n, dp the initial particle spacing (n ~ 4).
//! Returns 0 when W(dp) <= 0.
AMALGAM_HD_INLINE real artificialStressFactor(real W_r, real W_dp, int n) {
    if (!(W_dp > 0)) return 0;
    const real f = W_r / W_dp;
    real out = 1;
    for (int k = 0; k < n; ++k) out *= f;
    return out;
}
//! Same with a non-integer exponent.
AMALGAM_HD_INLINE real artificialStressFactor(real W_r, real W_dp, real n) {
    if (!(W_dp > 0)) return 0;
    return std::pow(W_r / W_dp, n);
}

} // namespace solid
} // namespace amalgam
