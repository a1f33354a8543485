// SPDX-License-Identifier: BSD-3-Clause
//! \file solid_kernels_precise.cu
//! \brief Solid stage kernels with IEEE division and square root (nvcc's defaults).
#define AMALGAM_SOLID_KERNELS_FACTORY solidKernelsPrecise
#define AMALGAM_SOLID_KERNELS_NAME "precise"
#include "solid_kernels.cuh"
