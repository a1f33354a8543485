// SPDX-License-Identifier: BSD-3-Clause
//! \file neighbor_kernels_precise.cu
//! \brief Neighbour kernels with IEEE division and square root (nvcc's defaults).
#define AMALGAM_NEIGHBOR_KERNELS_FACTORY neighborKernelsPrecise
#define AMALGAM_NEIGHBOR_KERNELS_NAME "precise"
#include "neighbor_kernels.cuh"
