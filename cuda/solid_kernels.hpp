// SPDX-License-Identifier: BSD-3-Clause
//! \file solid_kernels.hpp
//! \brief Internal: launchers of the elastoplastic solid's stages on the device (kernels in
//! solid_kernels.cuh). As for the neighbour kernels, the source is compiled twice:
//! solid_kernels_precise.cu (IEEE division and square root) and solid_kernels_fast.cu
//! (-prec-div=false -prec-sqrt=false -ftz=true, cuda/cuda.cmake); StepperOptions::fast_math
//! picks the table.
#pragma once

#include "neighbor_kernels.hpp"

#include <amalgam/solver/solid_stages.hpp>

#include <cuda_runtime.h>

#include <cstdint>

namespace amalgam::gpu::detail {

struct SolidKernels {
    //! Stage 1 over slots [0, n): dt from *dt_dev when given (graph replay), else `dt`; hdt =
    //! real(dt / 2), 0 for an evaluation. rho_half null: the density itself.
    void (*predict)(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, std::uint32_t n,
                    const real* rho_half, const double* dt_dev, double dt, cudaStream_t s);
    //! Stage 2a (neighbour pass): B of solids, s of walls. `split` as for forces.
    void (*correction)(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A,
                       const CellGridView& g, std::uint32_t n, LoopMode mode, std::uint32_t split,
                       const TaskList& tasks, cudaStream_t s);
    //! Stage 2b (neighbour pass): a, drho of every particle; ds and the multiplier of solids.
    //! dt from *dt_dev when given, else `dt` (0: an evaluation, no wall friction). `split` > 1
    //! (CellTasks only): each task's neighbour loops split over that many warps
    //! (StepperOptions::solid_split).
    void (*forces)(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, const CellGridView& g,
                   std::uint32_t n, bool continuity, const double* dt_dev, double dt, LoopMode mode,
                   std::uint32_t queue_drain, std::uint32_t split, const TaskList& tasks, cudaStream_t s);
    //! Stage 3 over slots [0, n), after the final kick.
    void (*correct)(const SolidStageParams& P, const FluidParams& F, const SolidStageView& A, std::uint32_t n,
                    const double* dt_dev, double dt, cudaStream_t s);
    const char* name;
};

SolidKernels solidKernelsPrecise();
SolidKernels solidKernelsFast();

} // namespace amalgam::gpu::detail
