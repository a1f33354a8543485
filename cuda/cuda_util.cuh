// SPDX-License-Identifier: BSD-3-Clause
//! \file cuda_util.cuh
//! \brief Internal helpers of the CUDA backend: error checks and arithmetic that the compiler
//! may not contract into FMAs (so the integrator matches the CPU loop bit for bit).
#pragma once

#include <amalgam/core/types.hpp>

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

namespace amalgam::gpu::detail {

[[noreturn]] inline void cudaFail(cudaError_t e, const char* what, const char* file, int line) {
    throw std::runtime_error(std::string("CUDA error in ") + what + " (" + file + ":" + std::to_string(line) +
                             "): " + cudaGetErrorName(e) + ": " + cudaGetErrorString(e));
}

#define AMALGAM_CUDA_CHECK(call)                                                                   \
    do {                                                                                           \
        const cudaError_t amalgam_cuda_err_ = (call);                                              \
        if (amalgam_cuda_err_ != cudaSuccess)                                                      \
            ::amalgam::gpu::detail::cudaFail(amalgam_cuda_err_, #call, __FILE__, __LINE__);        \
    } while (0)

//! After a kernel launch: launch-configuration errors (asynchronous faults show at the next sync).
#define AMALGAM_CUDA_LAUNCHED(name) AMALGAM_CUDA_CHECK(cudaGetLastError())

inline unsigned int gridFor(std::size_t n, int block) {
    return static_cast<unsigned int>((n + static_cast<std::size_t>(block) - 1) / static_cast<std::size_t>(block));
}

// Round-to-nearest products and sums that nvcc never fuses into an FMA: the host compiler
// (x86-64 without -mfma) rounds each operation, and the integrator must do the same.
__device__ __forceinline__ float mulRn(float a, float b) { return __fmul_rn(a, b); }
__device__ __forceinline__ double mulRn(double a, double b) { return __dmul_rn(a, b); }
__device__ __forceinline__ float addRn(float a, float b) { return __fadd_rn(a, b); }
__device__ __forceinline__ double addRn(double a, double b) { return __dadd_rn(a, b); }

//! v unchanged, but as the result of an (empty) asm: the compiler can no longer recompute it
//! from where it came from (e.g. load it again from read-only memory instead of keeping it).
__device__ __forceinline__ void opaque(float& v) { asm("" : "+f"(v)); }
__device__ __forceinline__ void opaque(double& v) { asm("" : "+d"(v)); }

} // namespace amalgam::gpu::detail
