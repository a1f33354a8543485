// SPDX-License-Identifier: BSD-3-Clause
//! \file hd.hpp
//! \brief The one host/device qualifier macro. Physics headers mark every function with
//! AMALGAM_HD so the CPU loop and the CUDA kernel compile the same code.
#pragma once

#if defined(__CUDACC__)
#define AMALGAM_HD __host__ __device__
#define AMALGAM_HD_INLINE __host__ __device__ __forceinline__
#else
#define AMALGAM_HD
#define AMALGAM_HD_INLINE inline
#endif
