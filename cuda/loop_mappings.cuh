// SPDX-License-Identifier: BSD-3-Clause
//! \file loop_mappings.cuh
//! \brief Internal: the thread-to-particle mappings shared by the neighbour kernels of every
//! module (neighbor_kernels.cuh: fluid; solid_kernels.cuh: solid). A stage writes its
//! per-particle body once and wraps it in
//!  - one thread per sorted slot (`i = blockIdx.x * blockDim.x + threadIdx.x`, LoopMode::PerParticle), or
//!  - `forEachTask` (LoopMode::CellTasks): a persistent grid of warps walks the task list;
//!    a task is <= 32 slots of one cell (or of one kind of one cell: TaskList::slots), so a
//!    warp's lanes scan the same cell rows.
#pragma once

#include "cuda_util.cuh"
#include "neighbor_kernels.hpp"

#include <cstdint>

namespace amalgam::gpu::detail {

//! Persistent warps over the task list (static round robin): f(i, lane) for every slot i.
template <class F>
__device__ __forceinline__ void forEachTask(const TaskList& T, F&& f) {
    const std::uint32_t lane = threadIdx.x & 31u;
    const std::uint32_t warp = (blockIdx.x * blockDim.x + threadIdx.x) >> 5;
    const std::uint32_t nwarps = (gridDim.x * blockDim.x) >> 5;
    const std::uint32_t count = *T.count;
    for (std::uint32_t t = (T.first ? *T.first : 0u) + warp; t < count; t += nwarps) {
        const uint2 task = T.tasks[t];
        const std::uint32_t e = task.x + lane;
        if (e < task.y) f(T.slots ? T.slots[e] : e, lane);
        __syncwarp();
    }
}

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
