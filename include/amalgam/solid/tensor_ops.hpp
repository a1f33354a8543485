// SPDX-License-Identifier: BSD-3-Clause
//! \file tensor_ops.hpp
//! \brief Small host/device tensor helpers on the core value types (SymTensor3, Mat3, Vec3)
//! used by the solid module: component access, arithmetic, symmetric/antisymmetric parts,
//! deviator, contractions, the Jaumann commutator and rotations.
//!
//! SymTensor3 stores xx xy xz yy yz zz (ParaView Tensor6 order). Mat3 is row-major,
//! Mat3(i, j) = A_ij. Everything is AMALGAM_HD_INLINE and free of std:: containers.
#pragma once

#include <amalgam/core/hd.hpp>
#include <amalgam/core/types.hpp>

#include <cmath>

namespace amalgam {
namespace solid {

// ------------------------------------------------------------------ component access

//! Component (i, j) of a symmetric tensor, i, j in 0..2.
AMALGAM_HD_INLINE real symGet(const SymTensor3& t, int i, int j) {
    if (i > j) {
        const int k = i;
        i = j;
        j = k;
    }
    if (i == 0) return j == 0 ? t.xx : (j == 1 ? t.xy : t.xz);
    if (i == 1) return j == 1 ? t.yy : t.yz;
    return t.zz;
}

//! Set component (i, j) (and its mirror) of a symmetric tensor.
AMALGAM_HD_INLINE void symSet(SymTensor3& t, int i, int j, real v) {
    if (i > j) {
        const int k = i;
        i = j;
        j = k;
    }
    if (i == 0) {
        if (j == 0) t.xx = v;
        else if (j == 1) t.xy = v;
        else t.xz = v;
    } else if (i == 1) {
        if (j == 1) t.yy = v;
        else t.yz = v;
    } else {
        t.zz = v;
    }
}

// ------------------------------------------------------------------ SymTensor3 arithmetic

AMALGAM_HD_INLINE SymTensor3 symMake(real xx, real xy, real xz, real yy, real yz, real zz) {
    SymTensor3 t;
    t.xx = xx; t.xy = xy; t.xz = xz; t.yy = yy; t.yz = yz; t.zz = zz;
    return t;
}
//! a * I.
AMALGAM_HD_INLINE SymTensor3 symIdentity(real a = real(1)) { return symMake(a, 0, 0, a, 0, a); }
AMALGAM_HD_INLINE SymTensor3 symAdd(const SymTensor3& a, const SymTensor3& b) {
    return symMake(a.xx + b.xx, a.xy + b.xy, a.xz + b.xz, a.yy + b.yy, a.yz + b.yz, a.zz + b.zz);
}
AMALGAM_HD_INLINE SymTensor3 symSub(const SymTensor3& a, const SymTensor3& b) {
    return symMake(a.xx - b.xx, a.xy - b.xy, a.xz - b.xz, a.yy - b.yy, a.yz - b.yz, a.zz - b.zz);
}
AMALGAM_HD_INLINE SymTensor3 symScale(real c, const SymTensor3& a) {
    return symMake(c * a.xx, c * a.xy, c * a.xz, c * a.yy, c * a.yz, c * a.zz);
}
//! a + c b (axpy).
AMALGAM_HD_INLINE SymTensor3 symAxpy(const SymTensor3& a, real c, const SymTensor3& b) {
    return symMake(a.xx + c * b.xx, a.xy + c * b.xy, a.xz + c * b.xz, a.yy + c * b.yy,
                   a.yz + c * b.yz, a.zz + c * b.zz);
}
//! Double contraction A:B.
AMALGAM_HD_INLINE real ddot(const SymTensor3& a, const SymTensor3& b) {
    return a.xx * b.xx + a.yy * b.yy + a.zz * b.zz + 2 * (a.xy * b.xy + a.xz * b.xz + a.yz * b.yz);
}
//! Frobenius norm sqrt(A:A).
AMALGAM_HD_INLINE real symNorm(const SymTensor3& a) { return std::sqrt(a.ddot_self()); }
//! Deviator A - tr(A) I / 3.
AMALGAM_HD_INLINE SymTensor3 deviator(const SymTensor3& a) {
    const real m = a.trace() / 3;
    return symMake(a.xx - m, a.xy, a.xz, a.yy - m, a.yz, a.zz - m);
}
//! Second invariant of the deviator, J2 = s:s / 2 (s = dev A).
AMALGAM_HD_INLINE real J2(const SymTensor3& a) { return real(0.5) * deviator(a).ddot_self(); }

// ------------------------------------------------------------------ Mat3 arithmetic

AMALGAM_HD_INLINE Mat3 matZero() { return Mat3{}; }
AMALGAM_HD_INLINE Mat3 matIdentity() {
    Mat3 m;
    m(0, 0) = m(1, 1) = m(2, 2) = 1;
    return m;
}
AMALGAM_HD_INLINE Mat3 transpose(const Mat3& a) {
    Mat3 t;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) t(i, j) = a(j, i);
    return t;
}
AMALGAM_HD_INLINE Mat3 matMul(const Mat3& a, const Mat3& b) {
    Mat3 c;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            real v = 0;
            for (int k = 0; k < 3; ++k) v += a(i, k) * b(k, j);
            c(i, j) = v;
        }
    return c;
}
AMALGAM_HD_INLINE Mat3 matAdd(const Mat3& a, const Mat3& b) {
    Mat3 c;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) c(i, j) = a(i, j) + b(i, j);
    return c;
}
AMALGAM_HD_INLINE Mat3 matScale(real s, const Mat3& a) {
    Mat3 c;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) c(i, j) = s * a(i, j);
    return c;
}
AMALGAM_HD_INLINE real matTrace(const Mat3& a) { return a(0, 0) + a(1, 1) + a(2, 2); }
AMALGAM_HD_INLINE Vec3 matVec(const Mat3& a, const Vec3& v) {
    return {a(0, 0) * v.x + a(0, 1) * v.y + a(0, 2) * v.z,
            a(1, 0) * v.x + a(1, 1) * v.y + a(1, 2) * v.z,
            a(2, 0) * v.x + a(2, 1) * v.y + a(2, 2) * v.z};
}
//! Full matrix of a symmetric tensor.
AMALGAM_HD_INLINE Mat3 toMat3(const SymTensor3& t) {
    Mat3 m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m(i, j) = symGet(t, i, j);
    return m;
}
//! Symmetric part (A + A^T)/2 as a SymTensor3.
AMALGAM_HD_INLINE SymTensor3 symPart(const Mat3& a) {
    return symMake(a(0, 0), real(0.5) * (a(0, 1) + a(1, 0)), real(0.5) * (a(0, 2) + a(2, 0)),
                   a(1, 1), real(0.5) * (a(1, 2) + a(2, 1)), a(2, 2));
}
//! Antisymmetric part (A - A^T)/2.
AMALGAM_HD_INLINE Mat3 skewPart(const Mat3& a) {
    Mat3 w;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) w(i, j) = real(0.5) * (a(i, j) - a(j, i));
    return w;
}

// ------------------------------------------------------------------ products

//! Outer product a (x) b (a_i b_j).
AMALGAM_HD_INLINE Mat3 outer(const Vec3& a, const Vec3& b) {
    Mat3 m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m(i, j) = a[i] * b[j];
    return m;
}
//! Symmetrised outer product (a (x) b + b (x) a)/2.
AMALGAM_HD_INLINE SymTensor3 symOuter(const Vec3& a, const Vec3& b) {
    return symMake(a.x * b.x, real(0.5) * (a.x * b.y + a.y * b.x), real(0.5) * (a.x * b.z + a.z * b.x),
                   a.y * b.y, real(0.5) * (a.y * b.z + a.z * b.y), a.z * b.z);
}

//! Jaumann commutator W s - s W for an antisymmetric W and a symmetric s. The result is
//! symmetric ((Ws - sW)^T = s^T W^T - W^T s^T = -sW + Ws), so only six entries are formed.
AMALGAM_HD_INLINE SymTensor3 jaumannTerm(const Mat3& W, const SymTensor3& s) {
    SymTensor3 r;
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            real v = 0;
            for (int k = 0; k < 3; ++k) v += W(i, k) * symGet(s, k, j) - symGet(s, i, k) * W(k, j);
            symSet(r, i, j, v);
        }
    return r;
}

//! Rotation Q A Q^T of a symmetric tensor (also any change of basis).
AMALGAM_HD_INLINE SymTensor3 rotate(const Mat3& Q, const SymTensor3& A) {
    SymTensor3 r;
    for (int i = 0; i < 3; ++i)
        for (int j = i; j < 3; ++j) {
            real v = 0;
            for (int k = 0; k < 3; ++k)
                for (int l = 0; l < 3; ++l) v += Q(i, k) * symGet(A, k, l) * Q(j, l);
            symSet(r, i, j, v);
        }
    return r;
}

//! Rotation matrix for angle theta about a unit axis n (Rodrigues).
AMALGAM_HD_INLINE Mat3 rotationMatrix(const Vec3& n, real theta) {
    const real c = std::cos(theta), s = std::sin(theta), t = 1 - c;
    Mat3 R;
    R(0, 0) = c + t * n.x * n.x;
    R(0, 1) = t * n.x * n.y - s * n.z;
    R(0, 2) = t * n.x * n.z + s * n.y;
    R(1, 0) = t * n.y * n.x + s * n.z;
    R(1, 1) = c + t * n.y * n.y;
    R(1, 2) = t * n.y * n.z - s * n.x;
    R(2, 0) = t * n.z * n.x - s * n.y;
    R(2, 1) = t * n.z * n.y + s * n.x;
    R(2, 2) = c + t * n.z * n.z;
    return R;
}

} // namespace solid
} // namespace amalgam
