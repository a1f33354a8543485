// SPDX-License-Identifier: BSD-3-Clause
//! \file solid_kernels_fast.cu
//! \brief Solid stage kernels built with -prec-div=false -prec-sqrt=false -ftz=true (set in
//! cuda/cuda.cmake for every cuda/*_fast.cu): approximate single-precision division and square
//! root. Double precision is unaffected by these flags.
#define AMALGAM_SOLID_KERNELS_FACTORY solidKernelsFast
#define AMALGAM_SOLID_KERNELS_NAME "fast"
#include "solid_kernels.cuh"
