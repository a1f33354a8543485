// Catch2 runner for the MPI tests (MFEM's punit_test_main pattern), also of the GPU MPI tests
// (built with AMALGAM_MPI_TESTS_NEED_GPU): MPI is initialised before
// the session, and only rank 0 writes Catch's report; the other ranks' Catch::cout/cerr/clog
// go to a null stream. Every test reduces its conditions over the ranks before asserting
// (MPI_REQUIRE in mpi_test_util.hpp), so a failure on one rank never leaves the others
// waiting in a collective.
#define CATCH_CONFIG_RUNNER
#define CATCH_CONFIG_NOSTDOUT
#include <catch2/catch.hpp>

#include <amalgam/comm/communicator.hpp>

#include <iostream>
#include <streambuf>

#if defined(AMALGAM_MPI_TESTS_NEED_GPU)
#include "mpi_test_util.hpp"

#include <amalgam/gpu/cuda_fluid.hpp>

#include <cstdio>
#include <cstring>
#include <string>
#endif

namespace {
struct NullBuffer : std::streambuf {
    int overflow(int c) override { return c; }
};
NullBuffer null_buffer;
std::ostream null_stream(&null_buffer);
int world_rank = 0;
} // namespace

namespace Catch {
std::ostream& cout() { return world_rank == 0 ? std::cout : null_stream; }
std::ostream& cerr() { return world_rank == 0 ? std::cerr : null_stream; }
std::ostream& clog() { return world_rank == 0 ? std::clog : null_stream; }
} // namespace Catch

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    const amalgam::Communicator world;
    world_rank = world.rank();
#if defined(AMALGAM_MPI_TESTS_NEED_GPU)
    // the GPU MPI tests (tests/gpu_mpi): without a usable CUDA device on every rank, all ranks
    // say why and return 77, which ctest reports as skipped
    bool listing = false;
    for (int k = 1; k < argc; ++k)
        if (std::strncmp(argv[k], "--list", 6) == 0) listing = true;
    std::string why;
    if (!listing && !amalgam::mpitest::allRanks(amalgam::gpu::cudaDeviceAvailable(&why))) {
        if (world_rank == 0) std::printf("no CUDA device on every rank: skipping the GPU MPI tests (%s)\n", why.c_str());
        return 77;
    }
#endif
    const int result = Catch::Session().run(argc, argv);
    // every rank must agree on the exit code: a test that failed anywhere failed everywhere
    return static_cast<int>(world.max(static_cast<std::int64_t>(result)));
}
