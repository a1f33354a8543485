// SPDX-License-Identifier: BSD-3-Clause
//! \file neighbor_kernels_fast.cu
//! \brief Neighbour kernels built with -prec-div=false -prec-sqrt=false -ftz=true (set in
//! cuda/cuda.cmake): approximate single-precision division and square root (about 2 ulp).
//! Double precision is unaffected by these flags.
#define AMALGAM_NEIGHBOR_KERNELS_FACTORY neighborKernelsFast
#define AMALGAM_NEIGHBOR_KERNELS_NAME "fast"
#include "neighbor_kernels.cuh"
