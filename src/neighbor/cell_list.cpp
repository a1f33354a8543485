#include <amalgam/neighbor/cell_list.hpp>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace amalgam {

void CellList::setGeometry(int dim, const Vec3& lower, const Vec3& upper, real cell_size, real margin) {
    base_.dim = dim;
    base_.origin = Vec3{lower.x - margin, lower.y - margin, dim == 3 ? lower.z - margin : real(0)};
    base_.inv_cell = real(1) / cell_size;
    auto count = [&](real lo, real hi) {
        return std::max(1, static_cast<int>(std::ceil((hi - lo + 2 * margin) / cell_size)));
    };
    base_.nx = count(lower.x, upper.x);
    base_.ny = count(lower.y, upper.y);
    base_.nz = dim == 3 ? count(lower.z, upper.z) : 1;
    ncell_ = static_cast<std::size_t>(base_.nx) * base_.ny * base_.nz;
}

void CellList::sortRange(Particles& p, std::size_t begin, std::size_t end, std::vector<std::uint32_t>& start,
                         std::vector<std::uint32_t>& stop, std::vector<std::size_t>& perm) {
    start.assign(ncell_, static_cast<std::uint32_t>(begin));
    stop.assign(ncell_, static_cast<std::uint32_t>(begin));
    const std::size_t n = end - begin;
    if (n == 0) return;
    // counting sort by cell, then order each cell by id (canonical, decomposition-independent)
    std::vector<std::uint32_t> count(ncell_ + 1, 0);
    for (std::size_t i = begin; i < end; ++i) {
        const std::uint32_t c = base_.cellOf(p.x[i], p.y[i], p.z[i]);
        cell_of_[i] = c;
        ++count[c + 1];
    }
    for (std::size_t c = 0; c < ncell_; ++c) count[c + 1] += count[c];
    std::vector<std::uint32_t> fill(count.begin(), count.end() - 1);
    std::vector<std::size_t> local(n);
    for (std::size_t i = begin; i < end; ++i) local[fill[cell_of_[i]]++] = i;
    for (std::size_t c = 0; c < ncell_; ++c) {
        auto b = local.begin() + count[c], e = local.begin() + count[c + 1];
        if (e - b > 1) std::sort(b, e, [&](std::size_t a, std::size_t bb) { return p.id[a] < p.id[bb]; });
        start[c] = static_cast<std::uint32_t>(begin + count[c]);
        stop[c] = static_cast<std::uint32_t>(begin + count[c + 1]);
    }
    for (std::size_t k = 0; k < n; ++k) perm[begin + k] = local[k];
}

void CellList::build(Particles& p) {
    const std::size_t n = p.size();
    cell_of_.resize(n);
    perm_.resize(n);
    sortRange(p, 0, p.n_owned, start_, end_, perm_);
    sortRange(p, p.n_owned, n, gstart_, gend_, perm_);
    p.permute(perm_);
    for (std::size_t i = 0; i < n; ++i) cell_of_[i] = base_.cellOf(p.x[i], p.y[i], p.z[i]);
}

CellGridView CellList::view() const {
    CellGridView v = base_;
    v.cell_start = start_.data();
    v.cell_end = end_.data();
    return v;
}

CellGridView CellList::ghostView() const {
    CellGridView v = base_;
    v.cell_start = gstart_.data();
    v.cell_end = gend_.data();
    return v;
}

std::vector<std::pair<std::size_t, std::size_t>> bruteForcePairs(const Particles& p, int dim, real support) {
    std::vector<std::pair<std::size_t, std::size_t>> out;
    const real s2 = support * support;
    for (std::size_t i = 0; i < p.size(); ++i)
        for (std::size_t j = i + 1; j < p.size(); ++j) {
            real r2 = (p.x[i] - p.x[j]) * (p.x[i] - p.x[j]) + (p.y[i] - p.y[j]) * (p.y[i] - p.y[j]);
            if (dim == 3) r2 += (p.z[i] - p.z[j]) * (p.z[i] - p.z[j]);
            if (r2 < s2) out.emplace_back(i, j);
        }
    return out;
}

} // namespace amalgam
