// SPDX-License-Identifier: BSD-3-Clause
//! \file cell_grid.hpp
//! \brief Uniform cell grid over a box, with particles sorted by cell.
//!
//! `CellGridView` is a plain struct of sizes and raw pointers, so the same neighbour loop
//! (`forEachNeighbor`) runs on the host and inside CUDA kernels. The grid is anchored at a
//! fixed global origin, so every rank sees the same cells and the same in-cell order
//! (particles in a cell are ordered by global id): a particle's neighbour sum is taken in an
//! order that does not depend on how the domain is split.
//!
//! A view may cover only a window of the global grid (`ox, oy, oz` is the global index of its
//! cell (0,0,0), `gnx, gny, gnz` the global size): a particle's cell is computed in global
//! coordinates (clamped to the global grid) and then shifted, so a windowed view puts every
//! particle in the same global cell as a view of the whole grid would.
//!
//! Two kinds of view:
//!  - direct (`slot == nullptr`): sorted position k is particle slot k (owned and ghost
//!    ranges sorted separately, see CellList::build);
//!  - indexed (`slot != nullptr`): the position arrays passed to the loop are sorted copies,
//!    and sorted entry k is particle slot `slot[k]` (owned and ghost particles sorted together
//!    by (cell, id), see CellList::index). The loop hands the particle slot to the callback.
#pragma once

#include <amalgam/core/types.hpp>

#include <cstdint>

namespace amalgam {

struct CellGridView {
    Vec3 origin{};       //!< lower corner of global cell (0,0,0)
    real inv_cell{1};    //!< 1 / cell size (cell size >= kernel support / reach)
    int dim{2};
    //! Cells a neighbour loop reaches out on each side of a particle's cell: the cell size is
    //! at least support / reach (1: cells of the support, 27 cells in 3D; the CUDA stepper's
    //! finer grids use 2 or 3).
    int reach{1};
    int nx{1}, ny{1}, nz{1};    //!< cells in this view
    int ox{0}, oy{0}, oz{0};    //!< global index of this view's cell (0,0,0)
    int gnx{0}, gny{0}, gnz{0}; //!< global grid size (0: same as nx, ny, nz)
    const std::uint32_t* cell_start{nullptr}; //!< first sorted entry of each cell
    const std::uint32_t* cell_end{nullptr};   //!< one past the last
    const std::uint32_t* slot{nullptr};       //!< indexed view: particle slot of sorted entry k

    AMALGAM_HD_INLINE int clampi(int v, int lo, int hi) const { return v < lo ? lo : (v > hi ? hi : v); }
    //! floor((q - o) / cell) clamped to [0, n - 1] before it becomes an int, so a coordinate far
    //! outside the grid, infinite or NaN (a particle that went unstable; its step fails its
    //! check) still gives a cell of the grid.
    AMALGAM_HD_INLINE int coord(real q, real o, int n) const {
        const real f = std::floor((q - o) * inv_cell);
        return f >= real(0) ? (f < real(n - 1) ? static_cast<int>(f) : n - 1) : 0;
    }
    //! Global cell coordinates (clamped to the global grid).
    AMALGAM_HD_INLINE void globalCoords(real px, real py, real pz, int& cx, int& cy, int& cz) const {
        const int GX = gnx > 0 ? gnx : nx, GY = gny > 0 ? gny : ny, GZ = gnz > 0 ? gnz : nz;
        cx = coord(px, origin.x, GX);
        cy = coord(py, origin.y, GY);
        cz = dim == 3 ? coord(pz, origin.z, GZ) : 0;
    }
    //! Cell coordinates in this view.
    AMALGAM_HD_INLINE void cellCoords(real px, real py, real pz, int& cx, int& cy, int& cz) const {
        globalCoords(px, py, pz, cx, cy, cz);
        cx = clampi(cx - ox, 0, nx - 1);
        cy = clampi(cy - oy, 0, ny - 1);
        cz = dim == 3 ? clampi(cz - oz, 0, nz - 1) : 0;
    }
    AMALGAM_HD_INLINE std::uint32_t cellIndex(int cx, int cy, int cz) const {
        return static_cast<std::uint32_t>(cx + nx * (cy + ny * cz));
    }
    //! The cell coordinates of cell index c (cellIndex's inverse).
    AMALGAM_HD_INLINE void cellCoordsOf(std::uint32_t c, int& cx, int& cy, int& cz) const {
        const std::uint32_t unx = static_cast<std::uint32_t>(nx), uny = static_cast<std::uint32_t>(ny);
        cx = static_cast<int>(c % unx);
        cy = static_cast<int>((c / unx) % uny);
        cz = static_cast<int>(c / (unx * uny));
    }
    AMALGAM_HD_INLINE std::uint32_t cellOf(real px, real py, real pz) const {
        int cx, cy, cz;
        cellCoords(px, py, pz, cx, cy, cz);
        return cellIndex(cx, cy, cz);
    }
};

//! The block of cells around the cell of (xi, yi, zi) that a neighbour loop visits (the cell and
//! its neighbours, clamped to the view): x0..x1, y0..y1, z0..z1.
struct CellBlock {
    int x0, x1, y0, y1, z0, z1;
};
AMALGAM_HD_INLINE CellBlock neighborCellsOf(const CellGridView& g, int cx, int cy, int cz) {
    const int r = g.reach;
    CellBlock b;
    b.z0 = g.dim == 3 ? (cz > r ? cz - r : 0) : 0;
    b.z1 = g.dim == 3 ? (cz < g.nz - 1 - r ? cz + r : g.nz - 1) : 0;
    b.y0 = cy > r ? cy - r : 0;
    b.y1 = cy < g.ny - 1 - r ? cy + r : g.ny - 1;
    b.x0 = cx > r ? cx - r : 0;
    b.x1 = cx < g.nx - 1 - r ? cx + r : g.nx - 1;
    return b;
}
AMALGAM_HD_INLINE CellBlock neighborCells(const CellGridView& g, real xi, real yi, real zi) {
    int cx, cy, cz;
    g.cellCoords(xi, yi, zi, cx, cy, cz);
    return neighborCellsOf(g, cx, cy, cz);
}

//! True if a cell of the block around (xi, yi, zi) has a non-zero flag (one byte per cell of
//! the view): a loop over the neighbours of that point can only meet flagged cells' particles.
AMALGAM_HD_INLINE bool anyCellFlagged(const CellGridView& g, const std::uint8_t* flag, const CellBlock& b) {
    for (int kz = b.z0; kz <= b.z1; ++kz)
        for (int ky = b.y0; ky <= b.y1; ++ky)
            for (int kx = b.x0; kx <= b.x1; ++kx)
                if (flag[g.cellIndex(kx, ky, kz)]) return true;
    return false;
}
AMALGAM_HD_INLINE bool anyNeighborCellFlagged(const CellGridView& g, const std::uint8_t* flag, real xi, real yi,
                                              real zi) {
    return anyCellFlagged(g, flag, neighborCells(g, xi, yi, zi));
}
//! anyNeighborCellFlagged for every point of cell c at once (it depends on the point's cell
//! only): one byte per cell, so a pass over many particles of few cells tests one byte each.
AMALGAM_HD_INLINE bool cellBlockFlagged(const CellGridView& g, const std::uint8_t* flag, std::uint32_t c) {
    int cx, cy, cz;
    g.cellCoordsOf(c, cx, cy, cz);
    return anyCellFlagged(g, flag, neighborCellsOf(g, cx, cy, cz));
}

//! One axis of cellBlockFlagged: 1 where `flag` is non-zero at a cell of cell c's block along
//! `axis` (0 x, 1 y, 2 z; c's other coordinates fixed). The block is a box, so cellBlockFlagged
//! of every cell is this along x of the flags, then along y of that (then along z in 3D):
//! 3 (2 reach + 1) reads a cell instead of (2 reach + 1)^3 (the device's near-wet flags).
AMALGAM_HD_INLINE std::uint8_t cellBlockAxisFlagged(const CellGridView& g, const std::uint8_t* flag, std::uint32_t c,
                                                   int axis) {
    int cx, cy, cz;
    g.cellCoordsOf(c, cx, cy, cz);
    const CellBlock b = neighborCellsOf(g, cx, cy, cz);
    std::uint32_t any = 0;
    if (axis == 0)
        for (int k = b.x0; k <= b.x1; ++k) any |= flag[g.cellIndex(k, cy, cz)];
    else if (axis == 1)
        for (int k = b.y0; k <= b.y1; ++k) any |= flag[g.cellIndex(cx, k, cz)];
    else
        for (int k = b.z0; k <= b.z1; ++k) any |= flag[g.cellIndex(cx, cy, k)];
    return any != 0 ? 1 : 0;
}

//! The cells of a row of a CellBlock that can hold a neighbour of one point: a row (ky, kz)
//! whose y-z distance from the point is at least the support holds none, and in the others
//! only the cells that meet [x_i - w, x_i + w] can, w the half chord of the support sphere at
//! that distance. The distance and the chord are widened (kTrimSlack of the support squared,
//! of a cell in length) so that rounding never drops a pair the cut-off test would keep: the
//! loop meets the pairs of the whole block, in the same order, and skips only candidates
//! that fail the test. The edge cells of the global grid hold every point clamped into them,
//! so they reach without bound outward.
struct RowTrim {
    static constexpr real kTrimSlack = real(1e-3);
    real xi, yi, zi;
    real lim;   //!< support^2 (1 + kTrimSlack)
    real cell;  //!< cell size
    real slack; //!< kTrimSlack of a cell
    AMALGAM_HD_INLINE RowTrim(const CellGridView& g, real x, real y, real z, real support2)
        : xi(x), yi(y), zi(z), lim(support2 * (real(1) + kTrimSlack)), cell(real(1) / g.inv_cell),
          slack(kTrimSlack * cell) {}
    //! Gap from q to global cell k of an axis of G cells from origin o (0 inside; none outward
    //! of an edge cell), less the slack.
    AMALGAM_HD_INLINE real gap(real q, int k, real o, int G) const {
        const real lo = o + static_cast<real>(k) * cell, hi = lo + cell;
        const real d = (k > 0 && q < lo) ? lo - q : ((k < G - 1 && q > hi) ? q - hi : real(0));
        return d > slack ? d - slack : real(0);
    }
    //! Cells x0..x1 of row (ky, kz) of block b (view coordinates); false if none can hold a
    //! neighbour.
    AMALGAM_HD_INLINE bool span(const CellGridView& g, const CellBlock& b, int ky, int kz, int& x0, int& x1) const {
        const int GY = g.gny > 0 ? g.gny : g.ny, GZ = g.gnz > 0 ? g.gnz : g.nz, GX = g.gnx > 0 ? g.gnx : g.nx;
        const real dy = gap(yi, ky + g.oy, g.origin.y, GY);
        const real dz = g.dim == 3 ? gap(zi, kz + g.oz, g.origin.z, GZ) : real(0);
        const real d2 = dy * dy + dz * dz;
        if (d2 >= lim) return false;
        const real w = std::sqrt(lim - d2) + slack;
        const int lo = g.coord(xi - w, g.origin.x, GX) - g.ox, hi = g.coord(xi + w, g.origin.x, GX) - g.ox;
        x0 = lo > b.x0 ? lo : b.x0;
        x1 = hi < b.x1 ? hi : b.x1;
        return x0 <= x1;
    }
};

//! The part `part` of 0..parts-1 of forEachNeighborAt's loop: in every row of cells it visits
//! the candidates begin + part, begin + part + parts, ... (cut-off and self test as there). The
//! parts together visit forEachNeighborAt's pairs, each once; parts = 1 is that loop. A GPU
//! mapping gives the parts of one particle to neighbouring lanes (they read neighbouring
//! candidates) and adds their sums.
//! The sorted entries [begin, end) of row (ky, kz) of block b trimmed to the cells that can
//! hold a neighbour (RowTrim::span; cells x0..x1 of one row are contiguous in sorted order);
//! false if none can. Every neighbour loop walks its rows through it.
AMALGAM_HD_INLINE bool trimmedRow(const CellGridView& g, const CellBlock& b, const RowTrim& trim, int ky, int kz,
                                  std::uint32_t& begin, std::uint32_t& end) {
    int x0, x1;
    if (!trim.span(g, b, ky, kz, x0, x1)) return false;
    begin = g.cell_start[g.cellIndex(x0, ky, kz)];
    end = g.cell_end[g.cellIndex(x1, ky, kz)];
    return true;
}

//! Every row of the block (the neighbour loops' default row filter).
struct EveryRow {
    AMALGAM_HD_INLINE constexpr bool operator()(int, int) const { return true; }
};

//! `row_ok(ky, kz)` false skips row (ky, kz) of the block: for a caller whose pair body does
//! nothing for any candidate of such a row (the wall pass: rows of walls only), the same sums.
template <class F, class RowOk = EveryRow>
AMALGAM_HD_INLINE void forEachNeighborStrided(const CellGridView& g, const real* x, const real* y, const real* z,
                                              real xi, real yi, real zi, std::uint32_t self, real support2,
                                              std::uint32_t part, std::uint32_t parts, F&& f,
                                              const RowOk& row_ok = RowOk{}) {
    const CellBlock b = neighborCells(g, xi, yi, zi);
    const RowTrim trim(g, xi, yi, zi, support2);
    const std::uint32_t* slot = g.slot;
    for (int kz = b.z0; kz <= b.z1; ++kz)
        for (int ky = b.y0; ky <= b.y1; ++ky) {
            std::uint32_t begin, end;
            if (!row_ok(ky, kz) || !trimmedRow(g, b, trim, ky, kz, begin, end)) continue;
            for (std::uint32_t k = begin + part; k < end; k += parts) {
                const Vec3 xij{xi - x[k], yi - y[k], zi - z[k]};
                const real r2 = norm2(xij);
                if (r2 < support2) {
                    const std::uint32_t j = slot ? slot[k] : k;
                    if (j != self) f(j, xij, r2);
                }
            }
        }
}

//! Calls f(j, xij, r2) for every particle slot j != `self` with |xi - x_j|^2 < support2,
//! where xi = (xi, yi, zi). Neighbour cells are visited in a fixed order (z, y, x from low to
//! high) and, within a cell, in sorted order; the rows are trimmed to the cells that can hold
//! a neighbour (RowTrim), which skips no pair. `x, y, z` are the sorted position arrays (the
//! particle arrays for a direct view, the sorted copies for an indexed view).
template <class F>
AMALGAM_HD_INLINE void forEachNeighborAt(const CellGridView& g, const real* x, const real* y, const real* z,
                                         real xi, real yi, real zi, std::uint32_t self, real support2,
                                         F&& f) {
    forEachNeighborStrided(g, x, y, z, xi, yi, zi, self, support2, 0u, 1u, f);
}

//! Direct views only: the neighbours of slot i, whose position is read from x, y, z.
template <class F>
AMALGAM_HD_INLINE void forEachNeighbor(const CellGridView& g, const real* x, const real* y,
                                       const real* z, std::uint32_t i, real support2, F&& f) {
    forEachNeighborAt(g, x, y, z, x[i], y[i], z[i], i, support2, f);
}

} // namespace amalgam
