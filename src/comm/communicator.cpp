#include "comm/mpi_handle.hpp"

#include <cstdlib>

#if defined(OPEN_MPI) && OPEN_MPI
#include <mpi-ext.h>
#endif

namespace amalgam {

MpiSession::MpiSession(int& argc, char**& argv) { MPI_Init(&argc, &argv); }
MpiSession::~MpiSession() { MPI_Finalize(); }

void Communicator::abortAll(int code) {
    MPI_Abort(MPI_COMM_WORLD, code);
    std::abort(); // MPI_Abort does not return; this keeps [[noreturn]] true if it did
}

Communicator::Communicator() : impl_(std::make_unique<Impl>()) {
    MPI_Comm_rank(impl_->comm, &rank_);
    MPI_Comm_size(impl_->comm, &size_);
}
Communicator::Communicator(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {
    MPI_Comm_rank(impl_->comm, &rank_);
    MPI_Comm_size(impl_->comm, &size_);
}
Communicator::~Communicator() = default;

std::unique_ptr<Communicator> Communicator::split(int color) const {
    auto impl = std::make_unique<Impl>();
    MPI_Comm_split(impl_->comm, color, rank_, &impl->comm);
    impl->owned = true;
    return std::unique_ptr<Communicator>(new Communicator(std::move(impl)));
}

void Communicator::broadcastString(std::string& s) const {
    long long n = static_cast<long long>(s.size());
    MPI_Bcast(&n, 1, MPI_LONG_LONG, 0, impl_->comm);
    s.resize(static_cast<std::size_t>(n));
    if (n > 0) MPI_Bcast(s.data(), static_cast<int>(n), MPI_CHAR, 0, impl_->comm);
}
double Communicator::sum(double v) const {
    double r; MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_SUM, impl_->comm); return r;
}
double Communicator::max(double v) const {
    double r; MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MAX, impl_->comm); return r;
}
void Communicator::maxInPlace(double* v, int n) const {
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_MAX, impl_->comm);
}
void Communicator::sumInPlace(double* v, int n) const {
    MPI_Allreduce(MPI_IN_PLACE, v, n, MPI_DOUBLE, MPI_SUM, impl_->comm);
}
double Communicator::min(double v) const {
    double r; MPI_Allreduce(&v, &r, 1, MPI_DOUBLE, MPI_MIN, impl_->comm); return r;
}
std::int64_t Communicator::sum(std::int64_t v) const {
    std::int64_t r; MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_SUM, impl_->comm); return r;
}
std::int64_t Communicator::max(std::int64_t v) const {
    std::int64_t r; MPI_Allreduce(&v, &r, 1, MPI_INT64_T, MPI_MAX, impl_->comm); return r;
}
std::int64_t Communicator::exclusiveScan(std::int64_t v) const {
    std::int64_t r = 0;
    MPI_Exscan(&v, &r, 1, MPI_INT64_T, MPI_SUM, impl_->comm);
    if (rank_ == 0) r = 0; // MPI leaves rank 0's result undefined
    return r;
}
bool Communicator::allTrue(bool v) const {
    int a = v ? 1 : 0, r = 0;
    MPI_Allreduce(&a, &r, 1, MPI_INT, MPI_LAND, impl_->comm);
    return r != 0;
}
void Communicator::barrier() const { MPI_Barrier(impl_->comm); }
double Communicator::wallTime() const { return MPI_Wtime(); }

Communicator::NodePlace Communicator::nodePlace() const {
    MPI_Comm node;
    MPI_Comm_split_type(impl_->comm, MPI_COMM_TYPE_SHARED, 0, MPI_INFO_NULL, &node);
    NodePlace w;
    MPI_Comm_rank(node, &w.rank);
    MPI_Comm_size(node, &w.size);
    MPI_Comm_free(&node);
    return w;
}
bool Communicator::cudaAwareMpi() {
#if defined(MPIX_CUDA_AWARE_SUPPORT) && MPIX_CUDA_AWARE_SUPPORT
    return MPIX_Query_cuda_support() == 1;
#else
    return false;
#endif
}

} // namespace amalgam
