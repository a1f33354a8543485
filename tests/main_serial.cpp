// Catch2 runner for the serial unit tests: MPI is initialised (the library needs it for I/O),
// with one rank.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>
#include <amalgam/comm/communicator.hpp>

int main(int argc, char** argv) {
    const amalgam::MpiSession mpi(argc, argv);
    int result = Catch::Session().run(argc, argv);
    return result;
}
