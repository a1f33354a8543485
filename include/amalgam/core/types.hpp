// SPDX-License-Identifier: BSD-3-Clause
//! \file types.hpp
//! \brief Scalar type and small host/device value types (Vec3, SymTensor3).
//!
//! 2D runs use the same types with z = 0; the dimension is a run-time value passed to
//! kernels so one binary handles both.
#pragma once

#include <amalgam/core/config.hpp>
#include <amalgam/core/hd.hpp>

#include <cmath>
#include <cstdint>

namespace amalgam {

#if AMALGAM_DOUBLE_PRECISION
using real = double;
#else
using real = float;
#endif

//! Global, stable particle id.
using pid_t64 = std::int64_t;

struct Vec3 {
    real x{0}, y{0}, z{0};
    Vec3() = default; // implicitly host+device (an annotation here is ignored by nvcc, warning 20012)
    AMALGAM_HD_INLINE constexpr Vec3(real a, real b, real c) : x(a), y(b), z(c) {}
    AMALGAM_HD_INLINE real& operator[](int i) { return i == 0 ? x : (i == 1 ? y : z); }
    AMALGAM_HD_INLINE real operator[](int i) const { return i == 0 ? x : (i == 1 ? y : z); }
    AMALGAM_HD_INLINE Vec3& operator+=(const Vec3& o) { x += o.x; y += o.y; z += o.z; return *this; }
    AMALGAM_HD_INLINE Vec3& operator-=(const Vec3& o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
    AMALGAM_HD_INLINE Vec3& operator*=(real s) { x *= s; y *= s; z *= s; return *this; }
};

AMALGAM_HD_INLINE Vec3 operator+(Vec3 a, const Vec3& b) { return a += b; }
AMALGAM_HD_INLINE Vec3 operator-(Vec3 a, const Vec3& b) { return a -= b; }
AMALGAM_HD_INLINE Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
AMALGAM_HD_INLINE Vec3 operator*(real s, Vec3 a) { return a *= s; }
AMALGAM_HD_INLINE Vec3 operator*(Vec3 a, real s) { return a *= s; }
AMALGAM_HD_INLINE real dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
AMALGAM_HD_INLINE real norm2(const Vec3& a) { return dot(a, a); }
AMALGAM_HD_INLINE real norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

//! Symmetric 3x3 tensor, components in ParaView's Tensor6 order: xx xy xz yy yz zz.
struct SymTensor3 {
    real xx{0}, xy{0}, xz{0}, yy{0}, yz{0}, zz{0};
    AMALGAM_HD_INLINE real trace() const { return xx + yy + zz; }
    //! Double contraction A:A.
    AMALGAM_HD_INLINE real ddot_self() const {
        return xx * xx + yy * yy + zz * zz + 2 * (xy * xy + xz * xz + yz * yz);
    }
    AMALGAM_HD_INLINE Vec3 operator*(const Vec3& v) const {
        return {xx * v.x + xy * v.y + xz * v.z, xy * v.x + yy * v.y + yz * v.z,
                xz * v.x + yz * v.y + zz * v.z};
    }
};

//! General 3x3 tensor (velocity gradient L_ab = dv_a/dx_b), row-major.
struct Mat3 {
    real a[3][3]{{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
    AMALGAM_HD_INLINE real& operator()(int i, int j) { return a[i][j]; }
    AMALGAM_HD_INLINE real operator()(int i, int j) const { return a[i][j]; }
};

} // namespace amalgam
