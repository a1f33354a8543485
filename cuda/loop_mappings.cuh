// SPDX-License-Identifier: BSD-3-Clause
//! \file loop_mappings.cuh
//! \brief Internal: the thread-to-particle mappings shared by the neighbour kernels of every
//! module (neighbor_kernels.cuh: fluid; solid_kernels.cuh: solid). A stage writes its
//! per-particle body once and wraps it in
//!  - one thread per sorted slot (`i = blockIdx.x * blockDim.x + threadIdx.x`, LoopMode::PerParticle), or
//!  - `forEachTask` (LoopMode::CellTasks): a persistent grid of warps walks the task list;
//!    a task is <= 32 slots of one cell (or of one kind of one cell: TaskList::slots), so a
//!    warp's lanes scan the same cell rows; on a grid of reach > 1 it is a strip of <= 32
//!    consecutive slots (of one kind) over several cells, and each lane scans its own rows.
#pragma once

#include "cuda_util.cuh"
#include "neighbor_kernels.hpp"

#include <amalgam/gpu/cuda_fluid.hpp>

#include <amalgam/neighbor/cell_grid.hpp>

#include <cstdint>

namespace amalgam::gpu::detail {

//! Persistent warps over the task list: f(i, lane) for every slot i. A warp takes every
//! nwarps-th task (static round robin), or, where the list has a cursor, its next task from the
//! cursor (dynamic: a warp that drew cheap tasks takes more, so the pass does not wait for the
//! warps whose tasks were dear).
template <class F>
__device__ __forceinline__ void forEachTask(const TaskList& T, F&& f) {
    const std::uint32_t lane = threadIdx.x & 31u;
    const std::uint32_t count = *T.count;
    const std::uint32_t first = T.first ? *T.first : 0u;
    // the next task: from the cursor (dynamic), or every nwarps-th (static); one call site of
    // f, so the stage body is inlined once
    auto claim = [&]() {
        std::uint32_t t = 0;
        if (lane == 0) t = atomicAdd(T.cursor, 1u);
        return first + __shfl_sync(0xffffffffu, t, 0);
    };
    const std::uint32_t nwarps = (gridDim.x * blockDim.x) >> 5;
    std::uint32_t t = T.cursor ? claim() : first + ((blockIdx.x * blockDim.x + threadIdx.x) >> 5);
    while (t < count) {
        const uint2 task = T.tasks[t];
        const std::uint32_t e = task.x + lane;
        if (e < task.y) f(T.slots ? T.slots[e] : e, lane);
        __syncwarp();
        t = T.cursor ? claim() : t + nwarps;
    }
}

// ---------------------------------------------------------------- queued neighbour loop

constexpr int kQueue = static_cast<int>(kQueueDrainMax); //!< queued pairs per lane
//! Candidates tested between two votes (the compile definition AMALGAM_SCAN_UNROLL overrides
//! it, for studies; kScanPad must cover it).
#ifdef AMALGAM_SCAN_UNROLL
constexpr int kScanUnroll = AMALGAM_SCAN_UNROLL;
#else
constexpr int kScanUnroll = 4;
#endif
static_assert(kQueueDrainMin >= static_cast<std::uint32_t>(kScanUnroll), "a drain must make room for a group");

//! A lane's queue drain: evaluates the oldest min(limit, queued) queued pairs
//! (evalOldest(take)), then moves the rest to the front (cheaper than a ring, whose index
//! arithmetic every candidate's write would pay).
template <class EvalOldest>
__device__ __forceinline__ void drainOldest(std::uint32_t* mine, std::uint32_t& queued, std::uint32_t limit,
                                            const EvalOldest& evalOldest) {
    const std::uint32_t take = queued < limit ? queued : limit;
    evalOldest(take);
    for (std::uint32_t e = take; e < queued; ++e) mine[32 * (e - take)] = mine[32 * e];
    queued -= take;
}

//! forEachNeighborAt for the lanes of a converged group (a cell task; direct views only: the
//! neighbour index is the sorted entry): every lane tests every candidate of its cell rows
//! (the whole rows of the block, untrimmed: a superset of forEachNeighborAt's trimmed
//! candidates, with its order, cut-off and self test, so the same pairs) and queues the hits, up to Q (kQueue
//! unless the pass says), in shared memory (`mine`: the lane's column of a [Q][32] array). When a lane's queue
//! might not hold the next group's hits, every lane evaluates up to `drain`
//! (kQueueDrainMin..kQueueDrainMax, StepperOptions::queue_drain) of its queued pairs, oldest first,
//! and keeps the rest for later; the rest at the end. `evalOldest(take)` evaluates the lane's
//! oldest `take` queued pairs, mine[0], mine[32], ..., mine[32 (take - 1)], in that order
//! (forEachNeighborQueued's SequentialDrain, for the force and wall passes: one after the
//! other). So the pairs are those of forEachNeighborAt, in its order, while the expensive
//! pair body runs with most lanes busy instead of the 15 % that pass the cut-off per
//! candidate. `pos(k)` is candidate k's position (k of either index type: signed while scanning).
template <int Q = kQueue, class Pos, class EvalOldest>
__device__ __forceinline__ void scanQueued(const CellGridView& g, const Pos& pos, const Vec3& xi, std::uint32_t self,
                                           real support2, std::uint32_t* mine, std::uint32_t drain_limit,
                                           const EvalOldest& evalOldest) {
    // the lane's queue: entries mine[0], mine[32], ..., mine[32 (queued - 1)] in the order
    // they were queued. A count, not a moving pointer: indexed from the shared array's base,
    // the writes stay 32-bit shared stores (a pointer carried around the loop became a 64-bit
    // generic address, two more instructions and a spill per candidate; sm_90 SASS).
    std::uint32_t queued = 0;
    auto drain = [&](std::uint32_t limit) { drainOldest(mine, queued, limit, evalOldest); };
    // k is signed so that k + u cannot wrap: the compiler then folds the unrolled candidates'
    // addresses into one base and immediate offsets
    auto test = [&](std::int32_t k) {
        const Vec3 xk = pos(k);
        const Vec3 xij{xi.x - xk.x, xi.y - xk.y, xi.z - xk.z};
        // written unconditionally, kept only by a hit: at most Q - 1 entries are queued
        // here (see the votes below), so the slot is in the queue
        mine[32 * queued] = static_cast<std::uint32_t>(k);
        queued += norm2(xij) < support2 && static_cast<std::uint32_t>(k) != self ? 1u : 0u;
    };
    auto full = [&]() { return queued > static_cast<std::uint32_t>(Q - kScanUnroll); }; // a vote drains past it
    const CellBlock b = neighborCells(g, xi.x, xi.y, xi.z);
    for (int kz = b.z0; kz <= b.z1; ++kz)
        for (int ky = b.y0; ky <= b.y1; ++ky) {
            const std::int32_t begin = static_cast<std::int32_t>(g.cell_start[g.cellIndex(b.x0, ky, kz)]);
            const std::int32_t end = static_cast<std::int32_t>(g.cell_end[g.cellIndex(b.x1, ky, kz)]);
            // kScanUnroll candidates between two votes; after every vote at most Q -
            // kScanUnroll entries are queued, so the queue has room for the next group's hits
            std::int32_t k = begin;
            for (; k + kScanUnroll <= end; k += kScanUnroll) {
#pragma unroll
                for (int u = 0; u < kScanUnroll; ++u) test(k + u);
                if (__any_sync(__activemask(), full())) drain(drain_limit);
            }
            for (; k < end; ++k) {
                test(k);
                if (__any_sync(__activemask(), full())) drain(drain_limit);
            }
        }
    drain(Q);
}

static_assert(kScanPad >= static_cast<std::uint32_t>(kScanUnroll), "a row scan group reads past the last slot");

//! The largest v over the lanes of `group` (every lane of it calls this).
__device__ __forceinline__ std::int32_t groupMax(unsigned int group, std::int32_t v) {
#if __CUDA_ARCH__ >= 800
    return __reduce_max_sync(group, v);
#else
    // no warp reduction before sm_80: read every member's value (for builds that ask for an
    // older architecture through CMAKE_CUDA_ARCHITECTURES or $CUDAARCHS; the default is 80;90)
    std::int32_t m = v;
    for (unsigned int rest = group; rest != 0; rest &= rest - 1)
        m = max(m, __shfl_sync(group, v, __ffs(static_cast<int>(rest)) - 1));
    return m;
#endif
}

//! scanQueued for lanes that do not share a cell (strips of consecutive slots on a grid of
//! reach > 1, CellGridView::reach): each lane walks the rows of its own block, trimmed to the
//! cells that can hold a neighbour (RowTrim), so it tests about 2.5 times fewer candidates
//! than the 27 cells of the support (684 against 1728 in the bulk, reach 2). The lanes step
//! through the block's row offsets together and through each row for as many candidates as
//! the group's longest row; a lane past its own row's end tests its own slot and the ones
//! after it (the arrays hold kScanPad entries past the last slot), never as hits. The pairs,
//! their order and the drains are those of scanQueued over the same grid.
template <int Q = kQueue, class Pos, class EvalOldest>
__device__ __forceinline__ void scanQueuedRows(const CellGridView& g, const Pos& pos, const Vec3& xi,
                                               std::uint32_t self, real support2, std::uint32_t* mine,
                                               std::uint32_t drain_limit, const EvalOldest& evalOldest) {
    const unsigned int group = __activemask();
    std::uint32_t queued = 0;
    auto drain = [&](std::uint32_t limit) { drainOldest(mine, queued, limit, evalOldest); };
    const std::int32_t me = static_cast<std::int32_t>(self);
    // candidates base + u of a row, u < kScanUnroll; the ones at or past `left` are no hits
    auto test = [&](std::int32_t k, std::int32_t left) {
        const Vec3 xk = pos(k);
        const Vec3 xij{xi.x - xk.x, xi.y - xk.y, xi.z - xk.z};
        mine[32 * queued] = static_cast<std::uint32_t>(k);
        queued += norm2(xij) < support2 && k != me && left > 0 ? 1u : 0u;
    };
    auto full = [&]() { return queued > static_cast<std::uint32_t>(Q - kScanUnroll); };
    int cx, cy, cz;
    g.cellCoords(xi.x, xi.y, xi.z, cx, cy, cz);
    const CellBlock b = neighborCellsOf(g, cx, cy, cz);
    const RowTrim trim(g, xi.x, xi.y, xi.z, support2);
    const int r = g.reach, rz = g.dim == 3 ? g.reach : 0;
    for (int dz = -rz; dz <= rz; ++dz)
        for (int dy = -r; dy <= r; ++dy) {
            const int ky = cy + dy, kz = cz + dz;
            std::int32_t begin = me, end = me;
            int x0, x1;
            if (ky >= b.y0 && ky <= b.y1 && kz >= b.z0 && kz <= b.z1 && trim.span(g, b, ky, kz, x0, x1)) {
                begin = static_cast<std::int32_t>(g.cell_start[g.cellIndex(x0, ky, kz)]);
                end = static_cast<std::int32_t>(g.cell_end[g.cellIndex(x1, ky, kz)]);
            }
            const std::int32_t most = groupMax(group, end - begin);
            // one base per group of candidates: the row's next ones, or (past the row's end)
            // the lane's own slot and those after it
            for (std::int32_t t = 0; t < most; t += kScanUnroll) {
                const std::int32_t left = end - begin - t;
                const std::int32_t base = left > 0 ? begin + t : me;
#pragma unroll
                for (int u = 0; u < kScanUnroll; ++u) test(base + u, left - u);
                if (__any_sync(group, full())) drain(drain_limit);
            }
        }
    drain(Q);
}

//! scanQueued's drain that evaluates the pairs one after the other: f(j, x_ij, r^2) with
//! forEachNeighborAt's x_ij and r^2.
template <class Pos, class F>
struct SequentialDrain {
    const Pos& pos;
    const Vec3& xi;
    const std::uint32_t* mine;
    F& f;
    __device__ __forceinline__ void operator()(std::uint32_t take) const {
        for (std::uint32_t e = 0; e < take; ++e) {
            const std::uint32_t j = mine[32 * e];
            const Vec3 xj = pos(j); // unsigned, as f's reads of j: one address for both
            const Vec3 xij{xi.x - xj.x, xi.y - xj.y, xi.z - xj.z}; // forEachNeighborAt's expressions
            f(j, xij, norm2(xij));
        }
    }
};

//! scanQueued (Rows: scanQueuedRows) with the pairs evaluated one after the other (SequentialDrain),
//! over queues of Q entries a lane.
template <bool Rows = false, int Q = kQueue, class Pos, class F>
__device__ __forceinline__ void forEachNeighborQueued(const CellGridView& g, const Pos& pos, const Vec3& xi,
                                                      std::uint32_t self, real support2, std::uint32_t* mine,
                                                      std::uint32_t drain_limit, F&& f) {
    if constexpr (Rows)
        scanQueuedRows<Q>(g, pos, xi, self, support2, mine, drain_limit, SequentialDrain<Pos, F>{pos, xi, mine, f});
    else
        scanQueued<Q>(g, pos, xi, self, support2, mine, drain_limit, SequentialDrain<Pos, F>{pos, xi, mine, f});
}

//! The positions of a SoA view as a candidate-position functor.
struct SoaPositions {
    const real *x, *y, *z;
    //! Any index type: forEachNeighborQueued scans with signed ones, drains with unsigned.
    template <class Index>
    __device__ __forceinline__ Vec3 operator()(Index k) const { return Vec3{x[k], y[k], z[k]}; }
};

//! A neighbour loop for the HD stage bodies that take one (solidForceBodyWith): the queued
//! loop over the lane's queue of Q entries. Callable from host-device code; it runs on the
//! device only.
template <int Q = kQueue>
struct QueuedNeighbors {
    CellGridView g;
    SoaPositions pos;
    real support2;
    std::uint32_t* mine;
    std::uint32_t drain;
    template <class F>
    AMALGAM_HD_INLINE void operator()(std::uint32_t self, const Vec3& xi, F&& f) const {
#ifdef __CUDA_ARCH__
        forEachNeighborQueued<false, Q>(g, pos, xi, self, support2, mine, drain, f);
#else
        (void)self, (void)xi, (void)f; // never instantiated for the host side of a call
#endif
    }
};

//! Multiprocessors of the current device (asked once).
inline int multiprocessors() {
    static const int count = [] {
        int dev = 0, sms = 0;
        AMALGAM_CUDA_CHECK(cudaGetDevice(&dev));
        AMALGAM_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, dev));
        return sms;
    }();
    return count;
}

//! Blocks of a persistent grid of `kernel` (block size `block`) that fill every multiprocessor once.
template <class K>
unsigned int persistentBlocks(K kernel, int block) {
    int per_sm = 0;
    AMALGAM_CUDA_CHECK(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, block, 0));
    return static_cast<unsigned int>((per_sm > 0 ? per_sm : 1) * multiprocessors());
}

} // namespace amalgam::gpu::detail
