// Internal: raw MPI access for src/comm and src/io only. Physics never includes this.
#pragma once
#include <amalgam/comm/communicator.hpp>
#include <mpi.h>

namespace amalgam {
struct Communicator::Impl {
    MPI_Comm comm{MPI_COMM_WORLD};
};
inline MPI_Comm mpiComm(const Communicator& c) { return c.impl()->comm; }
} // namespace amalgam
