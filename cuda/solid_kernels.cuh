// SPDX-License-Identifier: BSD-3-Clause
//! \file solid_kernels.cuh
//! \brief The elastoplastic solid's stages as CUDA kernels. Every kernel calls the stage body
//! that the CPU loop calls (solidPredictBody, solidCorrectionBody, solidForceBody,
//! solidCorrectBody in include/amalgam/solver/solid_stages.hpp); only the mapping of threads
//! to particles is the GPU's. The neighbour passes run one thread per sorted slot
//! (LoopMode::PerParticle) or over cell tasks (CellTasks); the fused force pass also over the
//! queued neighbour loop (CellTasksQueued: the stepper passes it with
//! StepperOptions::queued_solid, else CellTasks); the correction and force passes also with
//! each task's loops split over several warps (CellTasks with StepperOptions::solid_split > 1).
//! The direct device view makes the neighbour arguments of the bodies the particle arrays
//! themselves (xs = V.x: slot k is sorted entry k).
//! Included once per variant translation unit, which defines AMALGAM_SOLID_KERNELS_FACTORY and
//! AMALGAM_SOLID_KERNELS_NAME.
#pragma once

#include "cuda_util.cuh"
#include "loop_mappings.cuh"
#include "solid_kernels.hpp"

#include <amalgam/solver/solid_stages.hpp>

#include <type_traits>

#ifndef AMALGAM_SOLID_KERNELS_FACTORY
#error "define AMALGAM_SOLID_KERNELS_FACTORY before including solid_kernels.cuh"
#endif

namespace amalgam::gpu::detail {
namespace {

constexpr int kSolidBlock = 128;
//! Entries of a lane's queue in the queued solid force pass. The fluid passes take 24
//! (kQueue: their L1 gains), the solid pass keeps 32: with 24 the Table 2 scenes ran 3.5 %
//! slower at 10x their particles (H100, session 19). Any length gives the same pairs in the
//! same order.
constexpr int kSolidQueue = 32;
static_assert(kSolidQueue >= static_cast<int>(kQueueDrainMax), "the solid queue holds every allowed drain");

// dt of the step: from the device (graph replay) or the argument
__device__ __forceinline__ double stepDt(const double* dt_dev, double dt) { return dt_dev ? *dt_dev : dt; }

__global__ void __launch_bounds__(kSolidBlock)
    solidPredictKernel(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                       const SolidStageView A, std::uint32_t n, const real* rho_half, const double* dt_dev,
                       double dt) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    // Simulation::step: hdt = real(0.5) * dt
    solidPredictBody(P, F, A, rho_half, static_cast<real>(0.5 * stepDt(dt_dev, dt)), i);
}

__global__ void __launch_bounds__(kSolidBlock)
    solidCorrectKernel(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                       const SolidStageView A, std::uint32_t n, const double* dt_dev, double dt) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const double d = stepDt(dt_dev, dt);
    solidCorrectBody(P, F, A, static_cast<real>(0.5 * d), static_cast<real>(d), i);
}

__global__ void __launch_bounds__(kSolidBlock)
    solidCorrectionPerParticle(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                               const SolidStageView A, const CellGridView g, std::uint32_t n) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) (void)solidCorrectionBody(P, F, A, g, A.V.x, A.V.y, A.V.z, i);
}

__global__ void __launch_bounds__(kSolidBlock)
    solidCorrectionTasks(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                         const SolidStageView A, const CellGridView g, const TaskList T) {
    forEachTask(T, [&](std::uint32_t i, std::uint32_t) { (void)solidCorrectionBody(P, F, A, g, A.V.x, A.V.y, A.V.z, i); });
}

__global__ void __launch_bounds__(kSolidBlock)
    solidForcePerParticle(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                          const SolidStageView A, const CellGridView g, std::uint32_t n, bool continuity,
                          const double* dt_dev, double dt) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    const real d = static_cast<real>(stepDt(dt_dev, dt));
    if (i < n) solidForceBody(P, F, A, g, A.V.x, A.V.y, A.V.z, continuity, d, i);
}

__global__ void __launch_bounds__(kSolidBlock)
    solidForceTasks(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                    const SolidStageView A, const CellGridView g, const TaskList T, bool continuity,
                    const double* dt_dev, double dt) {
    const real d = static_cast<real>(stepDt(dt_dev, dt));
    forEachTask(T, [&](std::uint32_t i, std::uint32_t) {
        solidForceBody(P, F, A, g, A.V.x, A.V.y, A.V.z, continuity, d, i);
    });
}

// The fused force pass over the queued neighbour loop: the same pairs in the same order as
// solidForceTasks, with the solid pair body evaluated by most lanes of a task at once.
__global__ void __launch_bounds__(kSolidBlock)
    solidForceTasksQueued(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                          const SolidStageView A, const CellGridView g, const TaskList T, bool continuity,
                          const double* dt_dev, double dt, std::uint32_t drain) {
    __shared__ std::uint32_t queue[kSolidBlock / 32][kSolidQueue][32];
    std::uint32_t(*mine)[32] = queue[threadIdx.x >> 5];
    const real d = static_cast<real>(stepDt(dt_dev, dt));
    forEachTask(T, [&](std::uint32_t i, std::uint32_t lane) {
        const QueuedNeighbors<kSolidQueue> loop{g, SoaPositions{A.V.x, A.V.y, A.V.z}, F.support2, &mine[0][lane], drain};
        solidForceBodyWith(P, F, A, loop, continuity, d, i);
    });
}

// The split passes (StepperOptions::solid_split): each cell task goes to a block of Parts
// warps; warp w runs part w of every slot's loop (StridedNeighbors: the candidates w, w +
// Parts, ... of each row, so a warp's lanes still read the same candidate) and writes its
// accumulator (Reals numbers, visited by `each`) to shared memory; the first warp adds the
// parts in order and calls finish(i, what, total). Parts times the warps in flight for the
// same tasks, each walking 1 / Parts of the candidates: small scenes, whose few tasks leave
// most of the GPU waiting on memory, get Parts times the parallelism. The sums are added in
// another order than the CPU's (compared with the tolerance of the GPU tests, not bitwise).
// what(i) says what slot i sums (a falsy value: nothing), partial(i, what, loop) sums it.
template <int Parts, int Reals, class Accum, class Each, class What, class Partial, class Finish>
__device__ __forceinline__ void forEachTaskSplit(const TaskList& T, const CellGridView& g, const SoaPositions& pos,
                                                 real support2, Each&& each, What&& what, Partial&& partial,
                                                 Finish&& finish) {
    __shared__ real part_sum[Parts][Reals][32];
    const std::uint32_t lane = threadIdx.x & 31u;
    const std::uint32_t part = threadIdx.x >> 5;
    const std::uint32_t count = *T.count;
    for (std::uint32_t t = (T.first ? *T.first : 0u) + blockIdx.x; t < count; t += gridDim.x) {
        const uint2 task = T.tasks[t];
        const std::uint32_t e = task.x + lane;
        const bool valid = e < task.y;
        const std::uint32_t i = valid ? (T.slots ? T.slots[e] : e) : 0u;
        const auto w = valid ? what(i) : decltype(what(i)){};
        if (static_cast<bool>(w)) {
            Accum acc = partial(
                i, w, StridedNeighbors{g, pos.x, pos.y, pos.z, support2, part, static_cast<std::uint32_t>(Parts)});
            int r = 0;
            each(acc, [&](real& v) { part_sum[part][r++][lane] = v; });
        }
        __syncthreads();
        if (part == 0 && valid) {
            Accum acc;
            if (static_cast<bool>(w)) {
                int r = 0;
                each(acc, [&](real& v) {
                    real sum = part_sum[0][r][lane];
#pragma unroll
                    for (int q = 1; q < Parts; ++q) sum += part_sum[q][r][lane];
                    v = sum;
                    ++r;
                });
            }
            finish(i, w, acc);
        }
        __syncthreads(); // part_sum is the next task's
    }
}

// The fused force pass split (solidForcePartialSum per part; then the gradient's correction
// and solidForceFinish on the total, or solidForceNone for a slot without its own density).
template <int Parts>
__global__ void __launch_bounds__(32 * Parts)
    solidForceTasksSplit(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                         const SolidStageView A, const CellGridView g, const TaskList T, bool continuity,
                         const double* dt_dev, double dt) {
    const real d = static_cast<real>(stepDt(dt_dev, dt));
    forEachTaskSplit<Parts, 19, SolidForceAccum>(
        T, g, SoaPositions{A.V.x, A.V.y, A.V.z}, F.support2,
        [](SolidForceAccum& acc, auto&& op) { forEachAccumReal(acc, op); },
        [&](std::uint32_t i) { return hasOwnDensity(A.V.kind[i]); },
        [&](std::uint32_t i, bool, const StridedNeighbors& loop) {
            return solidForcePartialSum(F, P, A.V, A.S.s, A.S.R, A.S.B, loop, i);
        },
        [&](std::uint32_t i, bool sums, SolidForceAccum& acc) {
            if (!sums) return solidForceNone(A, i);
            solidForceCorrectGradient(A.V, A.S.B, i, acc);
            solidForceFinish(P, F, A, acc, continuity, d, i);
        });
}

// The correction pass split (kernel moments of solids, wall stress of walls with a solid in
// reach; solidCorrectionFinish on the total).
template <int Parts>
__global__ void __launch_bounds__(32 * Parts)
    solidCorrectionTasksSplit(const __grid_constant__ SolidStageParams P, const __grid_constant__ FluidParams F,
                              const SolidStageView A, const CellGridView g, const TaskList T) {
    forEachTaskSplit<Parts, 7, SolidCorrectionAccum>(
        T, g, SoaPositions{A.V.x, A.V.y, A.V.z}, F.support2,
        [](SolidCorrectionAccum& acc, auto&& op) { forEachCorrectionReal(acc, op); },
        [&](std::uint32_t i) { return solidCorrectionWhat(P, A, g, i); },
        [&](std::uint32_t i, CorrectionSum what, const StridedNeighbors& loop) {
            return solidCorrectionPartialSum(F, A, what, loop, i);
        },
        [&](std::uint32_t i, CorrectionSum what, const SolidCorrectionAccum& acc) {
            (void)solidCorrectionFinish(P, A, what, acc, i);
        });
}

// ---------------------------------------------------------------- launchers

// f(std::integral_constant<int, N>{}) for StepperOptions::solid_split = N (2, 4 or 8): the
// split kernels are templates of their part count.
template <class F>
void withSplitParts(std::uint32_t split, F&& f) {
    if (split == 2) f(std::integral_constant<int, 2>{});
    else if (split == 4) f(std::integral_constant<int, 4>{});
    else f(std::integral_constant<int, 8>{});
}

void launchSolidPredict(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, std::uint32_t n,
                        const real* rho_half, const double* dt_dev, double dt, cudaStream_t s) {
    if (n == 0) return;
    solidPredictKernel<<<gridFor(n, kSolidBlock), kSolidBlock, 0, s>>>(P, F, A, n, rho_half, dt_dev, dt);
    AMALGAM_CUDA_LAUNCHED("solid predict");
}

void launchSolidCorrect(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, std::uint32_t n,
                        const double* dt_dev, double dt, cudaStream_t s) {
    if (n == 0) return;
    solidCorrectKernel<<<gridFor(n, kSolidBlock), kSolidBlock, 0, s>>>(P, F, A, n, dt_dev, dt);
    AMALGAM_CUDA_LAUNCHED("solid correct");
}

void launchSolidCorrection(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A,
                           const CellGridView& g, std::uint32_t n, LoopMode mode, std::uint32_t split,
                           const TaskList& T, cudaStream_t s) {
    if (n == 0) return;
    if (mode == LoopMode::CellTasks && split > 1) {
        withSplitParts(split, [&](auto parts) {
            constexpr int N = decltype(parts)::value;
            static const unsigned int blocks = persistentBlocks(solidCorrectionTasksSplit<N>, 32 * N);
            solidCorrectionTasksSplit<N><<<blocks, 32 * N, 0, s>>>(P, F, A, g, T);
        });
    } else if (mode == LoopMode::PerParticle) {
        solidCorrectionPerParticle<<<gridFor(n, kSolidBlock), kSolidBlock, 0, s>>>(P, F, A, g, n);
    } else {
        static const unsigned int blocks = persistentBlocks(solidCorrectionTasks, kSolidBlock);
        solidCorrectionTasks<<<blocks, kSolidBlock, 0, s>>>(P, F, A, g, T);
    }
    AMALGAM_CUDA_LAUNCHED("solid correction");
}

void launchSolidForces(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, const CellGridView& g,
                       std::uint32_t n, bool continuity, const double* dt_dev, double dt, LoopMode mode,
                       std::uint32_t drain, std::uint32_t split, const TaskList& T, cudaStream_t s) {
    if (n == 0) return;
    if (mode == LoopMode::CellTasks && split > 1) {
        withSplitParts(split, [&](auto parts) {
            constexpr int N = decltype(parts)::value;
            static const unsigned int blocks = persistentBlocks(solidForceTasksSplit<N>, 32 * N);
            solidForceTasksSplit<N><<<blocks, 32 * N, 0, s>>>(P, F, A, g, T, continuity, dt_dev, dt);
        });
    } else if (mode == LoopMode::PerParticle) {
        solidForcePerParticle<<<gridFor(n, kSolidBlock), kSolidBlock, 0, s>>>(P, F, A, g, n, continuity, dt_dev, dt);
    } else if (mode == LoopMode::CellTasksQueued) {
        static const unsigned int blocks = persistentBlocks(solidForceTasksQueued, kSolidBlock);
        solidForceTasksQueued<<<blocks, kSolidBlock, 0, s>>>(P, F, A, g, T, continuity, dt_dev, dt, drain);
    } else {
        static const unsigned int blocks = persistentBlocks(solidForceTasks, kSolidBlock);
        solidForceTasks<<<blocks, kSolidBlock, 0, s>>>(P, F, A, g, T, continuity, dt_dev, dt);
    }
    AMALGAM_CUDA_LAUNCHED("solid forces");
}

} // namespace

SolidKernels AMALGAM_SOLID_KERNELS_FACTORY() {
    return SolidKernels{&launchSolidPredict, &launchSolidCorrection, &launchSolidForces, &launchSolidCorrect,
                        AMALGAM_SOLID_KERNELS_NAME};
}

} // namespace amalgam::gpu::detail
