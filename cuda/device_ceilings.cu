// SPDX-License-Identifier: BSD-3-Clause
//! \file device_ceilings.cu
//! \brief Measures the two ceilings of the benchmark floor on the card at hand: copy
//! bandwidth (cudaMemcpy device to device, bytes read + written) and FMA throughput (8
//! independent FMA chains per thread, enough warps to fill every multiprocessor).
#include "cuda_util.cuh"

#include <amalgam/gpu/cuda_fluid.hpp>

#include <algorithm>
#include <vector>

namespace amalgam::gpu {
namespace {

constexpr int kChains = 8;
constexpr int kIters = 4096;

template <class T>
__global__ void fmaKernel(T* out, T a, T b) {
    T v[kChains];
    for (int c = 0; c < kChains; ++c) v[c] = T(threadIdx.x + c) * T(1e-3);
    for (int k = 0; k < kIters; ++k)
#pragma unroll
        for (int c = 0; c < kChains; ++c) v[c] = fma(v[c], a, b);
    T s = 0;
    for (int c = 0; c < kChains; ++c) s += v[c];
    if (s == T(-1.2345)) out[0] = s; // never true; keeps the chains alive
}

//! The median of five timed runs of `launch` on `st` (after one untimed run), in ms.
template <class Launch>
double medianMs(cudaStream_t st, const Launch& launch) {
    cudaEvent_t a, b;
    AMALGAM_CUDA_CHECK(cudaEventCreate(&a));
    AMALGAM_CUDA_CHECK(cudaEventCreate(&b));
    launch();
    std::vector<float> ms;
    for (int r = 0; r < 5; ++r) {
        AMALGAM_CUDA_CHECK(cudaEventRecord(a, st));
        launch();
        AMALGAM_CUDA_CHECK(cudaEventRecord(b, st));
        AMALGAM_CUDA_CHECK(cudaEventSynchronize(b));
        float t = 0;
        AMALGAM_CUDA_CHECK(cudaEventElapsedTime(&t, a, b));
        ms.push_back(t);
    }
    AMALGAM_CUDA_CHECK(cudaEventDestroy(a));
    AMALGAM_CUDA_CHECK(cudaEventDestroy(b));
    std::sort(ms.begin(), ms.end());
    return ms[ms.size() / 2];
}

template <class T>
double fmaRate(cudaStream_t st) {
    int dev = 0, sms = 0;
    AMALGAM_CUDA_CHECK(cudaGetDevice(&dev));
    AMALGAM_CUDA_CHECK(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, dev));
    T* out = nullptr;
    AMALGAM_CUDA_CHECK(cudaMalloc(&out, sizeof(T)));
    const int block = 256, blocks = sms * 8;
    const auto launch = [&] {
        fmaKernel<T><<<blocks, block, 0, st>>>(out, T(0.999), T(1e-4));
        AMALGAM_CUDA_CHECK(cudaGetLastError());
    };
    const double ms = medianMs(st, launch);
    const double flops = 2.0 * kChains * kIters * double(block) * blocks;
    AMALGAM_CUDA_CHECK(cudaFree(out));
    return flops / (ms * 1e-3);
}

} // namespace

DeviceCeilings measureDeviceCeilings() {
    DeviceCeilings c;
    cudaStream_t st;
    AMALGAM_CUDA_CHECK(cudaStreamCreate(&st));
    const std::size_t bytes = std::size_t(1) << 30;
    void *src = nullptr, *dst = nullptr;
    AMALGAM_CUDA_CHECK(cudaMalloc(&src, bytes));
    AMALGAM_CUDA_CHECK(cudaMalloc(&dst, bytes));
    AMALGAM_CUDA_CHECK(cudaMemsetAsync(src, 1, bytes, st));
    const double ms = medianMs(
        st, [&] { AMALGAM_CUDA_CHECK(cudaMemcpyAsync(dst, src, bytes, cudaMemcpyDeviceToDevice, st)); });
    c.copy_bytes_per_s = 2.0 * double(bytes) / (ms * 1e-3);
    AMALGAM_CUDA_CHECK(cudaFree(src));
    AMALGAM_CUDA_CHECK(cudaFree(dst));
    c.fp32_flops = fmaRate<float>(st);
    c.fp64_flops = fmaRate<double>(st);
    AMALGAM_CUDA_CHECK(cudaStreamDestroy(st));
    return c;
}

} // namespace amalgam::gpu
