// Internal: raw MPI access for src/comm and src/io only. Physics never includes this.
#pragma once
#include <amalgam/comm/communicator.hpp>
#include <mpi.h>

namespace amalgam {
struct Communicator::Impl {
    MPI_Comm comm{MPI_COMM_WORLD};
    bool owned{false}; //!< freed on destruction (communicators made by split())
    ~Impl() {
        int finalized = 0;
        MPI_Finalized(&finalized);
        if (owned && !finalized) MPI_Comm_free(&comm);
    }
};
inline MPI_Comm mpiComm(const Communicator& c) { return c.impl()->comm; }
} // namespace amalgam
