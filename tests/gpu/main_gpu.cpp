// SPDX-License-Identifier: BSD-3-Clause
// Catch2 runner of the GPU tests. MPI is initialised (the library needs it); without a usable
// CUDA device the binary prints why and returns 77, which ctest reports as skipped
// (SKIP_RETURN_CODE). Listing the tests (--list-*) works without a device.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <amalgam/comm/communicator.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>

#include <cstdio>
#include <cstring>
#include <string>

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    bool listing = false;
    for (int k = 1; k < argc; ++k)
        if (std::strncmp(argv[k], "--list", 6) == 0) listing = true;
    std::string why;
    if (!listing && !amalgam::gpu::cudaDeviceAvailable(&why)) {
        std::printf("no CUDA device: skipping the GPU tests (%s)\n", why.c_str());
        return 77;
    }
    if (!listing) std::printf("GPU: %s\n", amalgam::gpu::cudaDeviceDescription().c_str());
    const int result = Catch::Session().run(argc, argv);
    return result;
}
