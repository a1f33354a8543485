// SPDX-License-Identifier: BSD-3-Clause
//! \file communicator.hpp
//! \brief The one owner of MPI. Physics and solver code talk to other ranks only through
//! this class; its header does not include <mpi.h> (the implementation in src/comm/ does).
//! Code under src/io and src/comm that must call MPI directly gets the raw handle from
//! src/comm/mpi_handle.hpp, which is internal.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace amalgam {

//! MPI for the life of a program: the constructor initialises it, the destructor finalises it.
//! The program's main holds one, around everything that makes a Communicator.
class MpiSession {
public:
    MpiSession(int& argc, char**& argv);
    ~MpiSession();
    MpiSession(const MpiSession&) = delete;
    MpiSession& operator=(const MpiSession&) = delete;
};

class Communicator {
public:
    //! Wraps MPI_COMM_WORLD (MPI must already be initialised).
    Communicator();
    ~Communicator();
    //! Collective: the ranks that pass the same `color` form a new communicator (ordered by
    //! their rank here). `split(rank())` gives every rank a communicator of its own (size 1),
    //! e.g. for a serial reference run inside an MPI test.
    std::unique_ptr<Communicator> split(int color) const;
    Communicator(const Communicator&) = delete;
    Communicator& operator=(const Communicator&) = delete;

    int rank() const { return rank_; }
    int size() const { return size_; }
    bool isRoot() const { return rank_ == 0; }

    //! Rank 0's string reaches every rank.
    void broadcastString(std::string& s) const;
    double sum(double v) const;
    double max(double v) const;
    double min(double v) const;
    //! Element-wise max of v[0..n) over the ranks, in place (one reduction for several maxima).
    void maxInPlace(double* v, int n) const;
    //! Element-wise sum of v[0..n) over the ranks, in place.
    void sumInPlace(double* v, int n) const;
    std::int64_t sum(std::int64_t v) const;
    std::int64_t max(std::int64_t v) const;
    //! Exclusive prefix sum (0 on rank 0).
    std::int64_t exclusiveScan(std::int64_t v) const;
    //! True on every rank iff true on every rank (reduce a condition before acting on it).
    bool allTrue(bool v) const;
    void barrier() const;
    //! This rank's index among the ranks of its node (shared-memory host), and their number:
    //! ranks that share a node share its GPUs (device = rank % devices). Collective.
    struct NodePlace {
        int rank{0}, size{1};
    };
    NodePlace nodePlace() const;
    //! True when the MPI library reports at run time that it accepts CUDA device buffers
    //! (Open MPI's MPIX_Query_cuda_support); false when it says no or cannot say.
    static bool cudaAwareMpi();
    double wallTime() const;
    //! Ends every rank of MPI_COMM_WORLD with exit code `code` (for an error one rank met
    //! alone, where a collective shutdown would hang).
    [[noreturn]] static void abortAll(int code);

    struct Impl;
    Impl* impl() const { return impl_.get(); }

private:
    explicit Communicator(std::unique_ptr<Impl> impl);
    int rank_{0}, size_{1};
    std::unique_ptr<Impl> impl_;
};

} // namespace amalgam
