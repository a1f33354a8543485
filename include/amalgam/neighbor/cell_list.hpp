// SPDX-License-Identifier: BSD-3-Clause
//! \file cell_list.hpp
//! \brief Host builder of the cell grid: sorts particles by (cell, global id) and fills the
//! per-cell ranges that `forEachNeighbor` reads.
#pragma once

#include <amalgam/neighbor/cell_grid.hpp>
#include <amalgam/particles/particles.hpp>

#include <vector>

namespace amalgam {

class CellList {
public:
    //! Grid covering [lower - margin, upper + margin] with cells of at least `cell_size`.
    void setGeometry(int dim, const Vec3& lower, const Vec3& upper, real cell_size, real margin);

    //! Sorts owned particles [0, n_owned) and ghosts [n_owned, size()) separately by
    //! (cell, id) (so owned stay first), then builds the cell ranges over all of them.
    //! Owned and ghost particles of one cell are then not contiguous, so ghosts live in a
    //! second set of ranges; forEachNeighbor is called once per set.
    void build(Particles& p);

    //! View over the owned particles' ranges.
    CellGridView view() const;
    //! View over the ghost particles' ranges (empty ranges when there are no ghosts).
    CellGridView ghostView() const;

    std::size_t numCells() const { return ncell_; }
    //! The permutation the last build applied: new slot k holds old slot perm[k].
    const std::vector<std::size_t>& lastPermutation() const { return perm_; }
    const std::vector<std::uint32_t>& cellOfSlot() const { return cell_of_; }

private:
    void sortRange(Particles& p, std::size_t begin, std::size_t end, std::vector<std::uint32_t>& start,
                   std::vector<std::uint32_t>& stop, std::vector<std::size_t>& perm);
    CellGridView base_{};
    std::size_t ncell_{0};
    std::vector<std::uint32_t> start_, end_, gstart_, gend_, cell_of_;
    std::vector<std::size_t> perm_;
};

//! Brute-force O(N^2) neighbour pairs (i < j, r < support), for tests.
std::vector<std::pair<std::size_t, std::size_t>> bruteForcePairs(const Particles& p, int dim, real support);

} // namespace amalgam
