// SPDX-License-Identifier: BSD-3-Clause
#pragma once
//! @file
//! The work per particle of each kind, fitted from measured compute times per rank, for the
//! load balance (DomainOptions::kind_weight). Each rank r knows its owned particles of each
//! kind n_rk and its compute time per step t_r (the step minus communication and waiting);
//! the fit is the least-squares solution of t_r = sum_k c_k n_rk over the ranks, pulled
//! lightly towards the current weights (a ridge term), so that it stays defined when there are
//! fewer ranks than kinds or every rank has the same mix. No MPI here: the caller sums the
//! normal equations over the ranks (CostSums::add on each rank, one element-wise sum).

#include <array>
#include <cmath>

namespace amalgam {

constexpr int kCostKinds = 4; //!< fluid, boundary, solid, fixed solid (ParticleKind order)

//! The normal equations of the fit, summed over ranks: A = sum n n^T, b = sum n t, and the
//! totals (particles per kind, time, ranks).
struct CostSums {
    static constexpr int kSize = kCostKinds * kCostKinds + 2 * kCostKinds + 2;
    std::array<double, kSize> v{};

    double& A(int i, int j) { return v[static_cast<std::size_t>(i * kCostKinds + j)]; }
    double A(int i, int j) const { return v[static_cast<std::size_t>(i * kCostKinds + j)]; }
    double& b(int i) { return v[static_cast<std::size_t>(kCostKinds * kCostKinds + i)]; }
    double b(int i) const { return v[static_cast<std::size_t>(kCostKinds * kCostKinds + i)]; }
    double& count(int i) { return v[static_cast<std::size_t>(kCostKinds * kCostKinds + kCostKinds + i)]; }
    double count(int i) const { return v[static_cast<std::size_t>(kCostKinds * kCostKinds + kCostKinds + i)]; }
    double& time() { return v[kSize - 2]; }
    double time() const { return v[kSize - 2]; }
    double& ranks() { return v[kSize - 1]; }
    double ranks() const { return v[kSize - 1]; }

    //! One rank's contribution: its owned particles per kind and compute seconds per step.
    void add(const std::array<double, kCostKinds>& n, double t) {
        for (int i = 0; i < kCostKinds; ++i) {
            for (int j = 0; j < kCostKinds; ++j) A(i, j) += n[static_cast<std::size_t>(i)] * n[static_cast<std::size_t>(j)];
            b(i) += n[static_cast<std::size_t>(i)] * t;
            count(i) += n[static_cast<std::size_t>(i)];
        }
        time() += t;
        ranks() += 1;
    }
};

struct CostFit {
    bool ok{false};                        //!< false: keep the weights (no time, no particles, or a bad fit)
    std::array<double, kCostKinds> weight{}; //!< work per particle relative to the reference kind
    std::array<double, kCostKinds> seconds{}; //!< fitted seconds per particle per step
};

//! Fits the work per particle of each kind from the summed normal equations. `prior` (the
//! current relative weights) sets the ridge target; `ridge` its strength relative to the data
//! of a mean rank. The weights are relative to fluid (or to the first kind present) and
//! clipped to [1e-2, 1e2]; a non-positive fitted cost of the reference kind fails the fit.
inline CostFit fitKindCosts(const CostSums& s, const std::array<double, kCostKinds>& prior, double ridge = 0.05) {
    CostFit f;
    if (s.ranks() < 1 || s.time() <= 0) return f;
    // seconds per unit of prior weight: the prior's scale
    double wsum = 0;
    for (int k = 0; k < kCostKinds; ++k) wsum += prior[static_cast<std::size_t>(k)] * s.count(k);
    if (wsum <= 0) return f;
    const double scale = s.time() / wsum;
    // active kinds (present somewhere) and the ridge-augmented system M c = r
    int idx[kCostKinds], m = 0;
    for (int k = 0; k < kCostKinds; ++k)
        if (s.count(k) > 0) idx[m++] = k;
    double M[kCostKinds][kCostKinds + 1];
    for (int a = 0; a < m; ++a) {
        for (int c = 0; c < m; ++c) M[a][c] = s.A(idx[a], idx[c]);
        M[a][m] = s.b(idx[a]);
        const double nk = s.count(idx[a]) / s.ranks(); // particles of this kind on a mean rank
        const double lam = ridge * nk * nk;
        M[a][a] += lam;
        M[a][m] += lam * scale * prior[static_cast<std::size_t>(idx[a])];
    }
    // Gaussian elimination with partial pivoting (m <= 4)
    for (int col = 0; col < m; ++col) {
        int piv = col;
        for (int r = col + 1; r < m; ++r)
            if (std::abs(M[r][col]) > std::abs(M[piv][col])) piv = r;
        if (!(std::abs(M[piv][col]) > 0)) return f;
        if (piv != col)
            for (int c = 0; c <= m; ++c) std::swap(M[col][c], M[piv][c]);
        for (int r = col + 1; r < m; ++r) {
            const double q = M[r][col] / M[col][col];
            for (int c = col; c <= m; ++c) M[r][c] -= q * M[col][c];
        }
    }
    double sol[kCostKinds];
    for (int a = m - 1; a >= 0; --a) {
        double v = M[a][m];
        for (int c = a + 1; c < m; ++c) v -= M[a][c] * sol[c];
        sol[a] = v / M[a][a];
    }
    for (int a = 0; a < m; ++a) f.seconds[static_cast<std::size_t>(idx[a])] = sol[a];
    // reference: fluid if present, else the first kind present
    const int ref = s.count(0) > 0 ? 0 : idx[0];
    const double cref = f.seconds[static_cast<std::size_t>(ref)];
    if (!(cref > 0) || !std::isfinite(cref)) return f;
    for (int k = 0; k < kCostKinds; ++k) {
        const double w = s.count(k) > 0 ? f.seconds[static_cast<std::size_t>(k)] / cref : prior[static_cast<std::size_t>(k)];
        f.weight[static_cast<std::size_t>(k)] = std::isfinite(w) ? std::fmin(1e2, std::fmax(1e-2, w)) : prior[static_cast<std::size_t>(k)];
    }
    f.ok = true;
    return f;
}

} // namespace amalgam
