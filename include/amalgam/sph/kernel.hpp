// SPDX-License-Identifier: BSD-3-Clause
//! \file kernel.hpp
//! \brief SPH smoothing kernels (cubic spline, Wendland C2) in 2D and 3D.
//!
//! Convention: `h` is the smoothing length and every kernel has compact support of radius 2h
//! (q = r/h in [0, 2]). With h = 2 dx the Wendland kernel reaches 4 particle spacings.
#pragma once

#include <amalgam/core/types.hpp>
#include <amalgam/deck/config.hpp>

namespace amalgam {

struct Kernel {
    KernelType type{KernelType::WendlandC2};
    int dim{2};
    real h{1};
    real inv_h{1};
    real sigma{0}; //!< normalisation constant, includes 1/h^dim

    Kernel() = default;
    Kernel(KernelType t, int d, real h_) : type(t), dim(d), h(h_), inv_h(real(1) / h_) {
        const real pi = real(3.14159265358979323846);
        const real hd = d == 2 ? h * h : h * h * h;
        if (t == KernelType::CubicSpline)
            sigma = (d == 2 ? real(10) / (7 * pi) : real(1) / pi) / hd;
        else
            sigma = (d == 2 ? real(7) / (4 * pi) : real(21) / (16 * pi)) / hd;
    }

    AMALGAM_HD_INLINE real support() const { return 2 * h; }

    //! W(r).
    AMALGAM_HD_INLINE real W(real r) const {
        const real q = r * inv_h;
        if (q >= 2) return 0;
        if (type == KernelType::CubicSpline) {
            if (q < 1) return sigma * (1 - real(1.5) * q * q + real(0.75) * q * q * q);
            const real t = 2 - q;
            return sigma * real(0.25) * t * t * t;
        }
        const real t = 1 - real(0.5) * q;
        const real t2 = t * t;
        return sigma * t2 * t2 * (2 * q + 1);
    }

    //! dW/dr.
    AMALGAM_HD_INLINE real dWdr(real r) const {
        const real q = r * inv_h;
        if (q >= 2) return 0;
        if (type == KernelType::CubicSpline) {
            if (q < 1) return sigma * inv_h * (-3 * q + real(2.25) * q * q);
            const real t = 2 - q;
            return -sigma * inv_h * real(0.75) * t * t;
        }
        const real t = 1 - real(0.5) * q;
        return -5 * sigma * inv_h * q * t * t * t;
    }

    //! dW/dr / r, so that grad_i W = x_ij * gradWOverR(r). Written out per kernel: the Wendland
    //! kernel's dW/dr carries a factor q, so its quotient needs no division (r > 0; the value at
    //! r -> 0 is the limit).
    AMALGAM_HD_INLINE real gradWOverR(real r) const {
        if (type == KernelType::CubicSpline) {
            const real q = r * inv_h;
            if (q >= 2) return 0;
            if (q < 1) return sigma * inv_h * inv_h * (-3 + real(2.25) * q);
            const real t = 2 - q;
            return -sigma * inv_h * real(0.75) * t * t / r;
        }
        return wendlandGradWOverR(r);
    }

    //! gradWOverR of the Wendland kernel, whatever `type` says (for code that knows the kernel
    //! at compile time: the same operations, so the same value as gradWOverR there).
    AMALGAM_HD_INLINE real wendlandGradWOverR(real r) const {
        const real q = r * inv_h;
        if (q >= 2) return 0;
        const real t = 1 - real(0.5) * q;
        return -5 * sigma * inv_h * inv_h * t * t * t;
    }

    //! grad_i W(x_i - x_j) for x_ij = x_i - x_j with |x_ij| = r > 0.
    AMALGAM_HD_INLINE Vec3 gradW(const Vec3& xij, real r) const {
        if (r <= 0) return {0, 0, 0};
        return xij * gradWOverR(r);
    }
};

} // namespace amalgam
