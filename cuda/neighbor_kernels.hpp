// SPDX-License-Identifier: BSD-3-Clause
//! \file neighbor_kernels.hpp
//! \brief Internal: launchers of the neighbour-sum kernels (density, walls, forces). The same
//! kernel source (neighbor_kernels.cuh) is compiled twice: neighbor_kernels_precise.cu with the
//! default IEEE division and square root, neighbor_kernels_fast.cu with -prec-div=false
//! -prec-sqrt=false -ftz=true (cuda/cuda.cmake). The stepper picks one table at run time.
#pragma once

#include <amalgam/fluid/interact.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/neighbor/cell_grid.hpp>

#include <cuda_runtime.h>

#include <cstdint>

namespace amalgam::gpu::detail {

//! Work items of the cell-task loops: each task is at most 32 consecutive sorted slots of ONE
//! cell ([x, y)), so the 32 lanes of a warp scan the same 3^dim cells in lock step (reach 1). With `slots`,
//! a task is [x, y) of that list instead: the wall slots, or the other slots, of one cell, in
//! slot order, so that no lane of a pass idles on a particle the pass skips. On a grid of
//! reach > 1 (StepperOptions::cell_reach) a task is a strip of at most 32 consecutive slots
//! (of the list) over any number of cells.
struct TaskList {
    const uint2* tasks;
    const std::uint32_t* count;          //!< device pointer to the end of the list's tasks
    const std::uint32_t* slots{nullptr}; //!< null: a task's entries are slots themselves
    const std::uint32_t* first{nullptr}; //!< device pointer to the first task; null: 0
    //! Device counter, zero at the launch (the launcher clears it): each warp takes its next
    //! task from it (dynamic) instead of every nwarps-th (static round robin). The tasks and
    //! each task's sums are the same either way: only which warp runs a task changes.
    std::uint32_t* cursor{nullptr};
};

//! Outputs of the wall stage (boundary particles only).
struct WallOut {
    real *p, *rho, *m;
    real *wvx, *wvy, *wvz; //!< no-slip velocities (read by fluidPair for viscous fluids)
    real wall_volume;      //!< dx^dim, as Simulation::computeWalls
    //! One flag per cell: a cell of its block holds a particle that is not a wall
    //! (NeighborKernels::wetCells; cellBlockFlagged of the wet cells). A wall particle whose
    //! cell is not flagged sums nothing (wallPair skips walls): its loop is skipped, as on the
    //! CPU, and its state is wallFinish of the empty sum.
    const std::uint8_t* near_wet;
    //! One flag per cell: a cell of its block's row along x is wet (the first axis of the
    //! near-wet flags). The wall loop skips row (ky, kz) of a wall in cell (cx, cy, cz) where
    //! row_wet[(cx, ky, kz)] is 0: its candidates are all walls. Null (grids of reach 1): no
    //! row is skipped.
    const std::uint8_t* row_wet;
    //! The cell-task modes: 0, the loop under the cut-off test; else the queued loop with this
    //! drain (StepperOptions::queued_walls).
    std::uint32_t queue_drain{0};
};

//! Outputs of the force stage (every owned particle: walls get zeros).
struct ForceOut {
    real *ax, *ay, *az, *drho;
    int dim;
    bool continuity;
    std::uint32_t queue_drain; //!< the queued modes' drain (StepperOptions::queue_drain)
    //! The packed pass on a finer grid evaluates its pairs with LeanPairs (the stepper sets it
    //! where StepperOptions::lean_pairs asks and leanPairsApply holds).
    bool lean{false};
};

//! Interleaved copies of what the packed force pass (LoopMode::CellTasksPacked) reads of a
//! neighbour: three 16-byte loads (32 in double) per pair instead of eleven scalar loads and
//! the two divisions of fluidPointQuotients.
struct alignas(4 * sizeof(real)) Real4 {
    real x, y, z, w;
};
//! A neighbour's quotients (FluidPoint: p / rho^2, m / rho, rho / c^2) and its kind and
//! material (kind in the low 16 bits, material in the high 16).
struct alignas(4 * sizeof(real)) PackedAux {
    real pr2, vol, hgrad;
    std::int32_t kind_material;
};
struct PackedFluid {
    Real4* xm;      //!< x, y, z, m
    Real4* vr;      //!< vx, vy, vz, rho
    PackedAux* aux; //!< p / rho^2, m / rho, rho / c^2, kind | material << 16
};

struct NeighborKernels {
    void (*density)(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n, real w0,
                    real* rho, LoopMode mode, const TaskList& tasks, cudaStream_t s);
    void (*walls)(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n, const WallOut& out,
                  LoopMode mode, const TaskList& tasks, cudaStream_t s);
    void (*forces)(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n,
                   const ForceOut& out, LoopMode mode, const TaskList& tasks, const PackedFluid& packed,
                   cudaStream_t s);
    //! Sets wet[c] for every cell c of the view (1: a particle other than a wall is in it), then
    //! near[c] (1: a cell of c's block is wet; cellBlockFlagged), on a grid of reach > 1 one axis
    //! at a time: row[c] the x axis's (WallOut::row_wet), then y (and z through `scratch`).
    //! Each array ncell bytes (row and scratch untouched at reach 1).
    void (*wetCells)(const CellGridView& g, const std::int32_t* kind, std::uint32_t ncell, std::uint8_t* wet,
                     std::uint8_t* near, std::uint8_t* row, std::uint8_t* scratch, cudaStream_t s);
    //! Fills `packed` from the particle fields (slots [0, n)), before a packed force pass.
    void (*pack)(const FluidParams& P, const FluidView& V, std::uint32_t n, const PackedFluid& packed, cudaStream_t s);
    const char* name;
};

NeighborKernels neighborKernelsPrecise();
NeighborKernels neighborKernelsFast();

} // namespace amalgam::gpu::detail
