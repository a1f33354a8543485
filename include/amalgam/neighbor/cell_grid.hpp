// SPDX-License-Identifier: BSD-3-Clause
//! \file cell_grid.hpp
//! \brief Uniform cell grid over a box, with particles sorted by cell.
//!
//! `CellGridView` is a plain struct of sizes and raw pointers, so the same neighbour loop
//! (`forEachNeighbor`) runs on the host and inside CUDA kernels. The grid is anchored at a
//! fixed global origin, so every rank sees the same cells and the same in-cell order
//! (particles in a cell are ordered by global id): a particle's neighbour sum is taken in an
//! order that does not depend on how the domain is split.
#pragma once

#include <amalgam/core/types.hpp>

#include <cstdint>

namespace amalgam {

struct CellGridView {
    Vec3 origin{};       //!< lower corner of cell (0,0,0)
    real inv_cell{1};    //!< 1 / cell size (cell size >= kernel support)
    int dim{2};
    int nx{1}, ny{1}, nz{1};
    const std::uint32_t* cell_start{nullptr}; //!< first sorted slot of each cell
    const std::uint32_t* cell_end{nullptr};   //!< one past the last

    AMALGAM_HD_INLINE int clampi(int v, int lo, int hi) const { return v < lo ? lo : (v > hi ? hi : v); }
    AMALGAM_HD_INLINE void cellCoords(real px, real py, real pz, int& cx, int& cy, int& cz) const {
        cx = clampi(static_cast<int>(std::floor((px - origin.x) * inv_cell)), 0, nx - 1);
        cy = clampi(static_cast<int>(std::floor((py - origin.y) * inv_cell)), 0, ny - 1);
        cz = dim == 3 ? clampi(static_cast<int>(std::floor((pz - origin.z) * inv_cell)), 0, nz - 1) : 0;
    }
    AMALGAM_HD_INLINE std::uint32_t cellIndex(int cx, int cy, int cz) const {
        return static_cast<std::uint32_t>(cx + nx * (cy + ny * cz));
    }
    AMALGAM_HD_INLINE std::uint32_t cellOf(real px, real py, real pz) const {
        int cx, cy, cz;
        cellCoords(px, py, pz, cx, cy, cz);
        return cellIndex(cx, cy, cz);
    }
};

//! Calls f(j, xij, r2) for every particle j != i with |x_i - x_j|^2 < support2, visiting
//! neighbour cells in a fixed order (z, y, x from low to high) and, within a cell, in sorted
//! order. `x, y, z` are the sorted position arrays.
template <class F>
AMALGAM_HD_INLINE void forEachNeighbor(const CellGridView& g, const real* x, const real* y,
                                       const real* z, std::uint32_t i, real support2, F&& f) {
    const real xi = x[i], yi = y[i], zi = z[i];
    int cx, cy, cz;
    g.cellCoords(xi, yi, zi, cx, cy, cz);
    const int z0 = g.dim == 3 ? (cz > 0 ? cz - 1 : 0) : 0;
    const int z1 = g.dim == 3 ? (cz < g.nz - 1 ? cz + 1 : cz) : 0;
    const int y0 = cy > 0 ? cy - 1 : 0, y1 = cy < g.ny - 1 ? cy + 1 : cy;
    const int x0 = cx > 0 ? cx - 1 : 0, x1 = cx < g.nx - 1 ? cx + 1 : cx;
    for (int kz = z0; kz <= z1; ++kz)
        for (int ky = y0; ky <= y1; ++ky) {
            // cells x0..x1 of one row are contiguous in sorted order
            const std::uint32_t begin = g.cell_start[g.cellIndex(x0, ky, kz)];
            const std::uint32_t end = g.cell_end[g.cellIndex(x1, ky, kz)];
            for (std::uint32_t j = begin; j < end; ++j) {
                if (j == i) continue;
                const Vec3 xij{xi - x[j], yi - y[j], zi - z[j]};
                const real r2 = norm2(xij);
                if (r2 < support2) f(j, xij, r2);
            }
        }
}

} // namespace amalgam
