#include <amalgam/comm/cost_model.hpp>
#include <amalgam/fluid/eos.hpp>
#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/io/particle_writer.hpp>
#include <amalgam/neighbor/neighbor_batch.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solver/simulation.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace amalgam {
namespace {

double now() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::string fmtDuration(double s) {
    if (!std::isfinite(s) || s < 0) return "--:--:--";
    long t = static_cast<long>(s + 0.5);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    return buf;
}

std::string posStr(const Particles& p, std::size_t i, int dim) {
    // 6 digits; lattice rounding of zero (1e-17) printed as 0
    auto c = [](real v) { return std::abs(double(v)) < 1e-12 ? 0.0 : double(v); };
    std::ostringstream o;
    o.precision(6);
    o << "(" << c(p.x[i]) << ", " << c(p.y[i]);
    if (dim == 3) o << ", " << c(p.z[i]);
    o << ")";
    return o.str();
}

// A pass's sum over one particle's pairs (sumNeighborsBatched's accumulator) and how many
// pairs it took (the particle's work for the decomposition).
template <class Acc>
struct CountedSum {
    Acc sum{};
    std::uint32_t pairs{0};
};

} // namespace

Simulation::Simulation(const Config& cfg, const Communicator& comm) : cfg_(cfg), comm_(comm) {
    const real h = cfg_.sph.h_factor * cfg_.sph.dx;
    fp_.kernel = Kernel(cfg_.sph.kernel, cfg_.domain.dim, h);
    fp_.support2 = fp_.kernel.support() * fp_.kernel.support();
    fp_.eta2 = real(0.01) * h * h;
    fp_.av_alpha = cfg_.sph.av_alpha;
    fp_.av_beta = cfg_.sph.av_beta;
    fp_.delta = cfg_.sph.delta;
    fp_.g = cfg_.gravity;
    if (cfg_.materials.size() > static_cast<std::size_t>(kMaxMaterials))
        throw std::runtime_error("at most " + std::to_string(kMaxMaterials) + " materials are supported");
    fp_.n_materials = static_cast<int>(cfg_.materials.size());
    for (int m = 0; m < fp_.n_materials; ++m) {
        const MaterialConfig& mc = cfg_.materials[m];
        fp_.eos[m] = TaitEos(mc.rest_density, mc.sound_speed, mc.gamma);
        setViscosity(fp_, m, mc.viscosity);
    }
    // the solid module exists only for decks with a solid material: a fluid-only deck
    // allocates no solid field, runs no solid stage and refreshes no solid ghost field
    solids_ = configHasSolids(cfg_);
    p_.solid_enabled = solids_;
    if (solids_) solid_ = SolidStages(cfg_, fp_.kernel);
    c_signal_ = maxSignalSpeed(cfg_);
    const real support = fp_.kernel.support();
    skin_ = skin_used_ = real(0.25) * support; // h/2: ghosts reach 2.5 h
    for (int d = 0; d < cfg_.domain.dim; ++d) periodic_ = periodic_ || cfg_.domain.periodic[static_cast<std::size_t>(d)];
    // periodic images of ghosts lie up to support + skin beyond the domain: keep them in cells
    // of their own (the grid is global and the same on every rank)
    grid_margin_ = periodic_ ? 2 * support + skin_ : support;
    cells_.setGeometry(cfg_.domain.dim, cfg_.domain.lower, cfg_.domain.upper, support, grid_margin_);
    DomainOptions dopt;
    dopt.dim = cfg_.domain.dim;
    dopt.lower = cfg_.domain.lower;
    dopt.upper = cfg_.domain.upper;
    dopt.periodic = cfg_.domain.periodic;
    dopt.ghost_width = support + skin_;
    dopt.rebalance_factor = cfg_.parallel.rebalance_factor;
    // balance the work, not the particle count: a wall particle's one neighbour loop costs a
    // small part of a fluid particle's (measured 6-11 % in the 3D dam break, 20 % in 2D)
    kind_weight_ = {1.0, double(cfg_.parallel.wall_cost), 1.0, 1.0};
    dopt.kind_weight = kind_weight_;
    dom_ = std::make_unique<DomainComm>(comm_, dopt);
    if (cfg_.parallel.balance_work) dom_->setParticleWork(&work_);
    overlap_ = cfg_.parallel.overlap && comm_.size() > 1;
    writer_ = std::make_unique<ParticleWriter>(cfg_, comm_);
}

Simulation::~Simulation() = default;

FluidView Simulation::view() const {
    return FluidView{p_.x.data(),  p_.y.data(),   p_.z.data(),  p_.vx.data(),       p_.vy.data(),
                     p_.vz.data(), p_.rho.data(), p_.p.data(),  p_.m.data(),        p_.kind.data(),
                     p_.material.data(), p_.wvx.data(), p_.wvy.data(), p_.wvz.data()};
}

void Simulation::initialize() {
    buildScene(cfg_, comm_, p_);
    // the builder gives each rank a block of ids; cut the domain by the particles and send them
    // to their owners
    dom_->decompose(p_);
    redistribute();
    st_ = RunState{};
    st_.next_output = cfg_.time.output_interval > 0 ? 0 : 0;
    st_.next_checkpoint = cfg_.checkpoint.interval > 0 ? cfg_.checkpoint.interval : 0;
    evaluate();
    check("initial state");
    checkWallThickness();
    std::string lim;
    st_.dt = computeTimeStep(lim);
    st_.dt_first = st_.dt;
    limiter_ = lim;
    if (want_gpu_) startGpu();
}

std::string Simulation::useCuda() {
    std::string why;
    // collective: every rank needs a device, or all run on the CPU
    const bool here = gpu::cudaDeviceAvailable(&why);
    if (!comm_.allTrue(here)) return here ? "no CUDA device on another rank" : "no CUDA device: " + why;
    want_gpu_ = true;
    return "";
}

void Simulation::startGpu() {
    gpu::StepperOptions opt;
    switch (cfg_.gpu.loop) {
    case GpuConfig::Loop::Auto:
        opt.loop = AMALGAM_DOUBLE_PRECISION ? gpu::LoopMode::CellTasksQueued : gpu::LoopMode::CellTasksPacked;
        break;
    case GpuConfig::Loop::Queued: opt.loop = gpu::LoopMode::CellTasksQueued; break;
    case GpuConfig::Loop::Packed: opt.loop = gpu::LoopMode::CellTasksPacked; break;
    case GpuConfig::Loop::Tasks: opt.loop = gpu::LoopMode::CellTasks; break;
    case GpuConfig::Loop::Plain: opt.loop = gpu::LoopMode::PerParticle; break;
    }
    opt.fast_math = cfg_.gpu.fast_math;
    opt.kind_tasks = cfg_.gpu.kind_tasks;
    opt.queued_solid = cfg_.gpu.queued_solid;
    // (fluid decks: the Table 2 solid scenes ran 1.07-1.17x slower with it, H100)
    opt.dynamic_tasks = cfg_.gpu.dynamic_tasks && !solids_;
    opt.cell_reach = solids_ ? 1 : cfg_.gpu.cell_reach;
    // the same pairs in the same order at any drain; 16 measured faster with the row scans of
    // the packed pass (single, 1.045x) and of the queued pass (double, 1.03x; SPHERIC 4.93M, H100)
    if (opt.cell_reach > 1 && (opt.loop == gpu::LoopMode::CellTasksPacked || opt.loop == gpu::LoopMode::CellTasksQueued))
        opt.queue_drain = gpu::kQueueDrainRows;
    // the pair body without the kernel-type, viscosity and per-material tests where the deck
    // allows (Wendland, one sound speed, inviscid): the same bits, 1.03-1.04x (SPHERIC 4.93M, H100)
    opt.lean_pairs = true;
    opt.fused_gather_max = cfg_.gpu.chunked_reorder ? gpu::kChunkedReorderMax : 0;
    // ranks of a node share its GPUs round-robin (several ranks on one GPU work too)
    const Communicator::NodePlace node = comm_.nodePlace();
    opt.device = node.rank;
    opt.device_mpi = comm_.size() > 1 && Communicator::cudaAwareMpi();
    opt.grid_margin = grid_margin_; // periodic images have cells of their own, as on the CPU
    gpu_ = std::make_unique<gpu::CudaFluidStepper>(cfg_, fp_, opt);
    work_.clear(); // the GPU passes count no pairs: the decomposition weighs kinds alone
    uploadToGpu();
    host_fresh_ = true;
    // the checked state the GPU starts from is the first last good state
    p_.copyOwnedTo(backup_);
    st_backup_ = st_;
    if (comm_.isRoot()) {
        std::printf("amalgam: running on %s", gpu::cudaDeviceDescription().c_str());
        if (comm_.size() > 1)
            std::printf(", %d ranks, %d per node; ghost refresh through %s", comm_.size(), node.size,
                        opt.device_mpi ? "device buffers (CUDA-aware MPI)" : "pinned host buffers (MPI not CUDA-aware)");
        std::printf("\n");
    }
}

bool Simulation::gpuHalo() const { return comm_.size() > 1 || periodic_; }

void Simulation::uploadToGpu() {
    if (gpuHalo()) {
        DomainComm* dom = dom_.get();
        gpu_->upload(p_, dom_->ghostPlan(), [dom](const void* send, void* recv, std::size_t bpe) {
            dom->exchangeGhostBuffers(send, recv, bpe);
        });
    } else {
        gpu_->upload(p_);
    }
    gpu_disp_ = 0;
    // the displacement bound of the next step starts from the uploaded state's maxima
    reduceGpuMaxima(gpu_->maxima());
}

void Simulation::reduceGpuMaxima(const gpu::StepMaxima& m) {
    double m2[2] = {m.vmax2, m.amax2};
    comm_.maxInPlace(m2, 2);
    gpu_vmax_ = std::sqrt(m2[0]);
    gpu_amax_ = std::sqrt(m2[1]);
}

void Simulation::redistributeGpu(real skin) {
    gpu_->download(p_);
    redistributeWith(skin);
    uploadToGpu();
    host_fresh_ = true;
}

void Simulation::syncFromGpu() {
    if (!gpu_ || host_fresh_) return;
    gpu_->download(p_);
    host_fresh_ = true;
    // on the GPU path the last state copied to the host is the last good state kept
    p_.copyOwnedTo(backup_);
    st_backup_ = st_;
}

Simulation::StepMarks Simulation::stepMarks() const {
    const DomainStats& d = dom_->stats();
    return StepMarks{now(), d.time + t_.reduce, d.time_refresh, d.bytes_sent, d.bytes_refresh};
}

void Simulation::accumulateStep(const StepMarks& m) {
    const DomainStats& d = dom_->stats();
    const double wall = now() - m.wall, comm = d.time + t_.reduce - m.comm;
    step_time_ += wall;
    step_walls_.add(wall);
    step_comm_ += comm;
    cost_compute_ += wall - comm;
    ++cost_steps_;
    const std::size_t slot = recentSlot(0);
    recent_compute_.resize(kRecentSteps);
    recent_compute_[slot] = wall - comm;
    if (!gpu_) {
        trace_now_[kTraceEnd] = now();
        trace_.resize(kRecentSteps * kTracePoints);
        std::copy(trace_now_.begin(), trace_now_.end(), trace_.begin() + static_cast<long>(slot * kTracePoints));
    }
    step_refresh_ += d.time_refresh - m.refresh;
    step_bytes_ += d.bytes_sent - m.bytes;
    step_rbytes_ += d.bytes_refresh - m.refresh_bytes;
}

void Simulation::stepGpu() {
    const double dt = st_.dt;
    const StepMarks marks = stepMarks();
    if (gpuHalo()) {
        // no particle moves farther than dt |v + dt/2 a| in a step: rebuild the halo before the
        // sum of these bounds since the last rebuild exceeds half the skin
        const double bound = dt * (gpu_vmax_ + 0.5 * dt * gpu_amax_);
        if (gpu_disp_ + bound > 0.5 * double(skin_used_)) {
            const double t0 = now();
            redistributeGpu(skin_);
            // a step longer than half the skin (not seen with CFL-limited steps): widen the
            // halo, as the CPU step does
            if (bound > 0.5 * double(skin_used_)) redistributeGpu(real(2.5 * bound));
            t_.domain += now() - t0;
        }
        gpu_disp_ += bound;
    }
    const double t0 = now();
    const gpu::StepReport r = gpu_->step(dt);
    t_.forces += now() - t0;
    host_fresh_ = false;
    st_.time += dt;
    st_.step += 1;
    ++steps_this_run_;
    {
        const double r0 = now();
        particle_steps_ += static_cast<double>(comm_.sum(static_cast<std::int64_t>(gpu_->ownedSize())));
        t_.reduce += now() - r0;
    }
    const gpu::CheckResult& bad = !r.after_drift.ok() ? r.after_drift : r.after_step;
    // every rank learns whether any failed; the failing ranks say where
    const bool all_ok = comm_.allTrue(bad.ok());
    if (!all_ok && bad.ok()) {
        host_fresh_ = true;
        fail("");
    }
    if (!bad.ok()) {
        // name the particle from the failing device state, then fall back to the last copy
        Particles now_p;
        gpu_->download(now_p);
        std::size_t i = 0;
        while (i < now_p.n_owned && now_p.id[i] != bad.id) ++i;
        const int dim = cfg_.domain.dim;
        std::ostringstream o;
        o << (!r.after_drift.ok() ? "after the drift" : "after the step") << ": ";
        const std::string where = i < now_p.n_owned ? " at " + posStr(now_p, i, dim) : std::string();
        if (bad.failure == gpu::CheckFailure::NonFinite)
            o << "non-finite value (NaN/Inf) in particle id " << bad.id << where
              << "; reduce time.cfl.* or raise the sound speed";
        else if (bad.failure == gpu::CheckFailure::LeftDomain)
            o << "particle id " << bad.id << " left the domain" << where
              << "; the domain (domain.lower/upper) must enclose all walls and the flow";
        else
            o << "density of particle id " << bad.id << where << " is "
              << (i < now_p.n_owned ? now_p.rho[i] : real(0)) << " kg/m^3 (limit checks.max_density_deviation = "
              << cfg_.checks.max_density_deviation << ")";
        o << " [GPU run: the last good state kept is the last copy to the host, made at outputs and checkpoints";
        if (cfg_.checks.gpu_backup_interval > 0)
            o << " and every checks.gpu_backup_interval = " << cfg_.checks.gpu_backup_interval << " steps";
        o << "]";
        host_fresh_ = true; // fail() writes the host copy, not the device state
        fail(o.str());
    }
    std::string lim;
    {
        const double r0 = now();
        reduceGpuMaxima(r.maxima);
        t_.reduce += now() - r0;
    }
    const double dt_new = timeStepFromMaxima(cfg_, fp_, c_signal_, gpu_vmax_, gpu_amax_, lim);
    accumulateStep(marks);
    if (st_.dt_first <= 0) st_.dt_first = dt_new;
    if (dt_new < cfg_.checks.min_dt_ratio * st_.dt_first) {
        std::ostringstream o;
        o << "time step collapsed to " << dt_new << " s (limited by " << lim << "), below checks.min_dt_ratio = "
          << cfg_.checks.min_dt_ratio << " times the first step " << st_.dt_first << " s";
        host_fresh_ = true;
        fail(o.str());
    }
    st_.dt = dt_new;
    limiter_ = lim;
    // the last good state on the host (syncFromGpu keeps the copy as the backup)
    const long every = cfg_.checks.gpu_backup_interval;
    if (every > 0 && st_.step % every == 0) syncFromGpu();
}

void Simulation::restart(const std::string& checkpoint) {
    readCheckpoint(checkpoint, p_, st_, comm_, cfg_.domain.dim);
    backup_valid_ = false;
    writer_->writeMaster(st_);
    // each rank read a slab of the file: cut the domain by the particles, send them home
    dom_->decompose(p_);
    redistribute();
    rebuildNeighbors();
    check("restart state");
    limiter_ = "restart";
    if (want_gpu_) startGpu();
}

void Simulation::redistribute() { redistributeWith(skin_); }

void Simulation::redistributeWith(real skin) {
    const double t0 = now();
    dom_->migrate(p_, /*rebalance=*/true);
    cells_.sortOwned(p_);
    if (work_.size() == p_.n_owned) {
        std::vector<real> tmp;
        permuteEntries(work_, cells_.lastPermutation(), tmp);
    }
    skin_used_ = skin;
    dom_->setGhostWidth(fp_.kernel.support() + skin_used_);
    dom_->rebuildGhosts(p_);
    const std::size_t n = p_.n_owned;
    if (overlap_) {
        exported_.assign(n, 0);
        for (std::uint32_t s : dom_->ghostPlan().send_slot) exported_[s] = 1;
        exported_walls_.clear();
        for (std::size_t i = 0; i < n; ++i)
            if (exported_[i] && p_.kind[i] == kBoundary) exported_walls_.push_back(static_cast<std::uint32_t>(i));
    }
    xref_.assign(p_.x.begin(), p_.x.begin() + static_cast<long>(n));
    yref_.assign(p_.y.begin(), p_.y.begin() + static_cast<long>(n));
    zref_.assign(p_.z.begin(), p_.z.begin() + static_cast<long>(n));
    ++redistributions_;
    balance_ = dom_->imbalance(p_);
    particle_balance_ = dom_->particleImbalance(p_);
    t_.domain += now() - t0;
}

bool Simulation::needsRedistribute(double dt) {
    const real hdt = real(0.5) * dt;
    const long n = static_cast<long>(p_.n_owned);
    double d2max = 0;
#pragma omp parallel for schedule(static) reduction(max : d2max)
    for (long i = 0; i < n; ++i) {
        if (!movesKind(p_.kind[i])) continue;
        // the position the drift of this step will give (same arithmetic as step())
        const real xn = p_.x[i] + dt * (p_.vx[i] + hdt * p_.ax[i]);
        const real yn = p_.y[i] + dt * (p_.vy[i] + hdt * p_.ay[i]);
        const real zn = p_.z[i] + dt * (p_.vz[i] + hdt * p_.az[i]);
        const double dx = xn - xref_[i], dy = yn - yref_[i], dz = zn - zref_[i];
        d2max = std::max(d2max, dx * dx + dy * dy + dz * dz);
    }
    const double t0 = now();
    max_disp_ = std::sqrt(comm_.max(d2max));
    t_.reduce += now() - t0;
    return max_disp_ > 0.5 * double(skin_used_);
}

void Simulation::refreshGhosts(unsigned groups) {
    const double t0 = now();
    dom_->refreshGhosts(p_, groups);
    t_.halo += now() - t0;
}

template <class Body>
void Simulation::sweepOwned(unsigned groups, double& stage, const Body& body) {
    sweepOwnedThen(groups, stage, [] {}, body);
}

template <class Keep, class Body>
long Simulation::sweepWhileRefreshing(long chunks, double& stage, const Keep& keep, const Body& body) {
    const long n = static_cast<long>(p_.n_owned);
    long visits = 0;
    // in chunks, with a progress call between them: MPI moves large messages only inside MPI
    // calls, so without them the transfer would wait for finishRefresh
    const long chunk = (n + chunks - 1) / chunks;
    for (long c0 = 0; c0 < n; c0 += chunk) {
        const long c1 = std::min(n, c0 + chunk);
        double t0 = now();
#pragma omp parallel for schedule(dynamic, 256) reduction(+ : visits)
        for (long ii = c0; ii < c1; ++ii) {
            const auto i = static_cast<std::uint32_t>(ii);
            if (keep(i)) {
                body(i);
                ++visits;
            }
        }
        stage += now() - t0;
        t0 = now();
        dom_->progressRefresh();
        t_.halo += now() - t0;
    }
    return visits;
}

template <class Fresh, class Body>
void Simulation::sweepOwnedThen(unsigned groups, double& stage, const Fresh& ghostsFresh, const Body& body) {
    const long n = static_cast<long>(p_.n_owned);
    // nothing to overlap when no field of `groups` changed since its last refresh and no
    // refresh begun earlier (the early sends) is still in flight
    const bool stale = (groups & dom_->staleGroups()) != 0;
    if (!overlap_ || !(stale || dom_->refreshPending())) {
        refreshGhosts(groups);
        ghostsFresh();
        const double t0 = now();
#pragma omp parallel for schedule(dynamic, 256)
        for (long i = 0; i < n; ++i) body(static_cast<std::uint32_t>(i));
        stage += now() - t0;
        return;
    }
    if (interior_.size() != p_.n_owned)
        throw std::logic_error("sweepOwned: the interior flags are not those of the current index");
    double t0 = now();
    if (stale) dom_->beginRefresh(p_, groups); // (completes one in flight first)
    t_.halo += now() - t0;
    const std::uint8_t* in = interior_.data();
    overlapped_ += sweepWhileRefreshing(16, stage, [in](std::uint32_t i) { return in[i] != 0; }, body);
    t0 = now();
    dom_->finishRefresh(p_);
    t_.halo += now() - t0;
    ghostsFresh();
    t0 = now();
#pragma omp parallel for schedule(dynamic, 256)
    for (long i = 0; i < n; ++i)
        if (!in[i]) body(static_cast<std::uint32_t>(i));
    stage += now() - t0;
}

void Simulation::rebuildNeighbors() {
    refreshGhosts(kIndexGhostReads);
    const double t0 = now();
    cells_.index(p_);
    // the passes of this index count each particle's pairs into work_ (CPU path, when the
    // decomposition weighs them)
    if (!gpu_ && cfg_.parallel.balance_work && work_.size() != p_.n_owned) work_.assign(p_.n_owned, real(0));
    if (overlap_) {
        // once per index, for every pass of it (sweepOwned): no ghost lies within the support of
        // a particle this far from every face with a neighbour behind it, since ghosts sat
        // outside the box at their rebuild and have moved at most skin / 2
        const real reach = fp_.kernel.support() + skin_used_;
        const long n = static_cast<long>(p_.n_owned);
        interior_.resize(p_.n_owned);
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; ++i)
            interior_[static_cast<std::size_t>(i)] = dom_->isInterior(Vec3{p_.x[i], p_.y[i], p_.z[i]}, reach) ? 1 : 0;
    }
    wet_fresh_ = false; // a new grid: computeWalls makes its wet-cell flags
    t_.grid += now() - t0;
}

void Simulation::computeDensitySummation() {
    refreshGhosts(kDensityGhostReads);
    const double t0 = now();
    const FluidView V = view();
    const CellGridView g = cells_.indexView();
    const real *xs = cells_.sortedX(), *ys = cells_.sortedY(), *zs = cells_.sortedZ();
    const long n = static_cast<long>(p_.n_owned);
    const real w0 = fp_.kernel.W(0);
#pragma omp parallel for schedule(static)
    for (long ii = 0; ii < n; ++ii) {
        const auto i = static_cast<std::uint32_t>(ii);
        if (p_.kind[i] != kFluid) continue;
        real rho = V.m[i] * w0;
        forEachNeighborAt(g, xs, ys, zs, V.x[i], V.y[i], V.z[i], i, fp_.support2,
                          [&](std::uint32_t j, const Vec3&, real r2) { rho += densityPair(fp_, V, j, r2); });
        p_.rho[i] = rho;
    }
    dom_->markModified(kGroupDensity);
    t_.density += now() - t0;
}

void Simulation::computeWalls(bool eos_done) {
    double t0 = now();
    // fluid pressure from the EOS first: the walls read it
    if (!eos_done) {
        fluidPressure();
        dom_->markModified(kGroupPressure);
    }
    t_.wall += now() - t0;
    // the wet cells read the ghosts' kinds: fresh first if they changed (the rest of the
    // refresh overlaps the sweep below)
    if (dom_->staleGroups() & kGroupStatic) refreshGhosts(kGroupStatic);
    t0 = now();
    const FluidView V = view();
    const CellGridView g = cells_.indexView();
    const real *xs = cells_.sortedX(), *ys = cells_.sortedY(), *zs = cells_.sortedZ();
    const real dx = cfg_.sph.dx;
    const real wall_volume = cfg_.domain.dim == 2 ? dx * dx : dx * dx * dx;
    // dry walls: a wall particle whose neighbour cells hold walls only sums nothing (wallPair
    // skips walls), so its state is wallFinish of an empty sum; skip its neighbour loop. Cells
    // holding any other particle (owned or ghost) are "wet"; the result is the same either way
    const long ncell = static_cast<long>(g.nx) * g.ny * g.nz;
    wet_cells_.resize(static_cast<std::size_t>(ncell));
#pragma omp parallel for schedule(static)
    for (long c = 0; c < ncell; ++c)
        wet_cells_[static_cast<std::size_t>(c)] = cellHoldsNonWall(g, p_.kind.data(), static_cast<std::uint32_t>(c));
    const std::uint8_t* wet = wet_cells_.data();
    wet_fresh_ = true;
    // per cell: does the block around it hold a wet cell (the dry-wall test of all its walls)
    near_wet_.resize(static_cast<std::size_t>(ncell));
#pragma omp parallel for schedule(static)
    for (long c = 0; c < ncell; ++c)
        near_wet_[static_cast<std::size_t>(c)] = cellBlockFlagged(g, wet, static_cast<std::uint32_t>(c));
    const std::uint8_t* near = near_wet_.data();
    t_.wall += now() - t0;
    real* work = workSlots();
    const auto body = [&](std::uint32_t i) {
        if (p_.kind[i] != kBoundary) return;
        using Sum = CountedSum<WallAccum>;
        Sum c;
        const FluidParams& P = fp_;
        if (near[g.cellOf(V.x[i], V.y[i], V.z[i])])
            c = sumNeighborsBatched(g, xs, ys, zs, V.x[i], V.y[i], V.z[i], i, P.support2, Sum{},
                                    [&P, &V](Sum& s, std::uint32_t j, std::uint32_t, const Vec3& xij, real r2) {
                                        wallPair(P, V, j, xij, r2, s.sum);
                                        ++s.pairs;
                                    });
        const WallAccum& acc = c.sum;
        if (work) work[i] = static_cast<real>(c.pairs);
        const WallState s = wallFinish(fp_, acc, Vec3{p_.vx[i], p_.vy[i], p_.vz[i]}, Vec3{0, 0, 0}, p_.material[i]);
        p_.p[i] = s.p;
        p_.rho[i] = s.rho;
        // wall particles keep their lattice volume dx^dim (Adami et al. 2012): m_w = rho_w V_w
        p_.m[i] = s.rho * wall_volume;
        p_.wvx[i] = s.v_noslip.x; p_.wvy[i] = s.v_noslip.y; p_.wvz[i] = s.v_noslip.z;
    };
    constexpr unsigned kWallOut = kGroupPressure | kGroupDensity | kGroupMass | kGroupWallVelocity;
    if (!eos_done || !earlySends() || (dom_->staleGroups() & kWallGhostReads) || dom_->refreshPending() ||
        exported_.size() != p_.n_owned) {
        sweepOwned(kWallGhostReads, t_.wall, body);
        dom_->markModified(kWallOut);
        return;
    }
    // the early sends: every ghost the walls read is fresh. The exported walls first, then
    // their state (with all else the force pass reads) leaves while the other walls run; the
    // others are nobody's ghosts, so what they write needs no refresh
    t0 = now();
    const long ne = static_cast<long>(exported_walls_.size());
#pragma omp parallel for schedule(dynamic, 256)
    for (long k = 0; k < ne; ++k) body(exported_walls_[static_cast<std::size_t>(k)]);
    t_.wall += now() - t0;
    early_walls_ += ne;
    dom_->markModified(kWallOut);
    t0 = now();
    dom_->beginRefresh(p_, kForceGhostReads);
    t_.halo += now() - t0;
    const std::uint8_t* ex = exported_.data();
    sweepWhileRefreshing(8, t_.wall, [ex](std::uint32_t i) { return ex[i] == 0; }, body);
}

void Simulation::fluidPressure() {
    const long no = static_cast<long>(p_.n_owned);
#pragma omp parallel for schedule(static)
    for (long i = 0; i < no; ++i)
        if (p_.kind[i] == kFluid) p_.p[i] = fp_.eos[p_.material[i]].pressure(p_.rho[i]);
}

void Simulation::computeSolidPredict(const real* rho_half, real hdt) {
    const double t0 = now();
    solid_.predict(p_, fp_, rho_half, hdt);
    dom_->markModified(kGroupStress | kGroupPressure);
    t_.solid += now() - t0;
}

void Simulation::computeForces(double dt) {
    if (solids_) {
        // inside a step: the half-kick velocity of the owned slots (the wall friction reads it)
        const real* vh[3] = {vhx_.data(), vhy_.data(), vhz_.data()};
        const CellGridView g = cells_.indexView();
        // kernel correction B = M^-1 of the solids (positions, masses, densities of this state);
        // the wall stage's wet cells of this grid let dry walls skip their wall-stress sum
        const SolidStages::OwnedSweep correction_sweep = [&](const std::function<void(std::uint32_t)>& body) {
            sweepOwned(kSolidCorrectionGhostReads, t_.solid, body);
        };
        solid_.correction(p_, fp_, g, cells_.sortedX(), cells_.sortedY(), cells_.sortedZ(),
                          wet_fresh_ ? wet_cells_.data() : nullptr, correction_sweep);
        dom_->markModified(kGroupStress);
        // one pass: fluid terms, stress terms, velocity gradient and stress rate of solids
        const SolidStages::OwnedSweep force_sweep = [&](const std::function<void(std::uint32_t)>& body) {
            sweepOwned(kSolidForceGhostReads, t_.forces, body);
        };
        solid_.forces(p_, fp_, g, cells_.sortedX(), cells_.sortedY(), cells_.sortedZ(),
                      cfg_.sph.density == DensityMethod::Continuity, static_cast<real>(dt), dt > 0 ? vh : nullptr,
                      force_sweep);
        return;
    }
    const FluidView V = view();
    const CellGridView g = cells_.indexView();
    const real *xs = cells_.sortedX(), *ys = cells_.sortedY(), *zs = cells_.sortedZ();
    real* work = workSlots();
    // every candidate's FluidPoint (its quotients included) once, in sorted order, instead of
    // once per pair from the fields: the owned ones now, the ghosts' once they are fresh. The
    // pairs read the same values (fluidPair builds the same FluidPoint), so the sums are the same
    const std::vector<std::uint32_t>& slots = cells_.sortedSlots();
    points_.resize(slots.size());
    const auto pack = [&](bool ghosts) {
        const double t0 = now();
        const long nk = static_cast<long>(slots.size());
        const std::uint32_t n_owned = static_cast<std::uint32_t>(p_.n_owned);
#pragma omp parallel for schedule(static)
        for (long k = 0; k < nk; ++k) {
            const std::uint32_t s = slots[static_cast<std::size_t>(k)];
            if ((s >= n_owned) == ghosts) points_[static_cast<std::size_t>(k)] = fluidPoint(fp_, V, s);
        }
        t_.forces += now() - t0;
    };
    pack(false);
    const FluidPoint* pts = points_.data();
    sweepOwnedThen(kForceGhostReads, t_.forces, [&] { pack(true); }, [&](std::uint32_t i) {
        if (p_.kind[i] != kFluid) {
            p_.ax[i] = p_.ay[i] = p_.az[i] = 0;
            p_.drho[i] = 0;
            return;
        }
        const FluidPoint I = fluidPoint(fp_, V, i);
        using Sum = CountedSum<FluidAccum>;
        const FluidParams& P = fp_;
        const Sum c = sumNeighborsBatched(g, xs, ys, zs, V.x[i], V.y[i], V.z[i], i, P.support2, Sum{},
                                          [&P, &I, pts](Sum& s, std::uint32_t, std::uint32_t k, const Vec3& xij,
                                                        real r2) {
                                              fluidPairOf(P, I, pts[k], xij, r2, s.sum);
                                              ++s.pairs;
                                          });
        const FluidAccum& acc = c.sum;
        if (work) work[i] = static_cast<real>(c.pairs);
        p_.ax[i] = acc.a.x + fp_.g.x;
        p_.ay[i] = acc.a.y + fp_.g.y;
        p_.az[i] = cfg_.domain.dim == 3 ? acc.a.z + fp_.g.z : 0;
        p_.drho[i] = cfg_.sph.density == DensityMethod::Continuity ? acc.drho : 0;
    });
}

void Simulation::evaluate() {
    rebuildNeighbors();
    if (cfg_.sph.density == DensityMethod::Summation) computeDensitySummation();
    if (solids_) computeSolidPredict(nullptr, 0);
    computeWalls();
    computeForces();
}

void Simulation::refresh() {
    backup_valid_ = false; // the caller may have changed the state
    if (gpu_) {
        // the host copy (maybe changed by the caller) becomes the state: ghosts from it, then up
        syncFromGpu();
        redistributeWith(skin_);
    }
    evaluate();
    check("refreshed state");
    std::string lim;
    st_.dt = computeTimeStep(lim);
    if (st_.step == 0) st_.dt_first = st_.dt;
    limiter_ = lim;
    if (gpu_) {
        uploadToGpu();
        host_fresh_ = true;
    }
}

double Simulation::computeTimeStep(std::string& limiter) const {
    double vmax2 = 0, amax2 = 0;
    const long n = static_cast<long>(p_.n_owned);
#pragma omp parallel for reduction(max : vmax2, amax2)
    for (long i = 0; i < n; ++i) {
        if (!movesKind(p_.kind[i])) continue;
        const double v2 = double(p_.vx[i]) * p_.vx[i] + double(p_.vy[i]) * p_.vy[i] + double(p_.vz[i]) * p_.vz[i];
        const double a2 = double(p_.ax[i]) * p_.ax[i] + double(p_.ay[i]) * p_.ay[i] + double(p_.az[i]) * p_.az[i];
        vmax2 = std::max(vmax2, v2);
        amax2 = std::max(amax2, a2);
    }
    double m2[2] = {vmax2, amax2};
    comm_.maxInPlace(m2, 2);
    const double vmax = std::sqrt(m2[0]), amax = std::sqrt(m2[1]);
    // the largest signal speed: max(c0, c_P) over the materials (c_P = sqrt((K + 4G/3)/rho0)
    // of solids; for a fluid-only deck the largest c0); the GPU path uses the same formula
    return timeStepFromMaxima(cfg_, fp_, c_signal_, vmax, amax, limiter);
}

void Simulation::check(const char* where) {
    verdict(localFailure(where));
}

void Simulation::verdict(const std::string& msg) {
    const double t1 = now();
    // every rank learns whether any failed; the failing ranks print
    const bool ok = comm_.allTrue(msg.empty());
    t_.reduce += now() - t1;
    if (!ok) fail(msg);
}

std::string Simulation::localFailure(const char* where, bool moved_only) {
    const double t0 = now();
    const int dim = cfg_.domain.dim;
    const long n = static_cast<long>(p_.n_owned);
    // find the first offending particle (lowest slot) of each kind of failure
    long bad_nan = n, bad_dom = n, bad_rho = n;
#pragma omp parallel for reduction(min : bad_nan, bad_dom, bad_rho)
    for (long i = 0; i < n; ++i) {
        if (moved_only && p_.kind[i] == kBoundary) continue;
        const bool finite = std::isfinite(p_.x[i]) && std::isfinite(p_.y[i]) && std::isfinite(p_.z[i]) &&
                            std::isfinite(p_.vx[i]) && std::isfinite(p_.vy[i]) && std::isfinite(p_.vz[i]) &&
                            std::isfinite(p_.rho[i]) && std::isfinite(p_.ax[i]) && std::isfinite(p_.ay[i]) &&
                            std::isfinite(p_.az[i]) && std::isfinite(p_.p[i]) &&
                            (!solids_ || (std::isfinite(p_.sxx[i]) && std::isfinite(p_.sxy[i]) &&
                                          std::isfinite(p_.sxz[i]) && std::isfinite(p_.syy[i]) &&
                                          std::isfinite(p_.syz[i]) && std::isfinite(p_.szz[i])));
        if (!finite) { bad_nan = std::min(bad_nan, i); continue; }
        for (int d = 0; d < dim; ++d) {
            if (cfg_.domain.periodic[static_cast<std::size_t>(d)]) continue; // wrapped at migration
            const real xd = d == 0 ? p_.x[i] : (d == 1 ? p_.y[i] : p_.z[i]);
            if (xd < cfg_.domain.lower[d] || xd > cfg_.domain.upper[d]) bad_dom = std::min(bad_dom, i);
        }
        if (p_.kind[i] == kFluid) {
            const real rho0 = fp_.eos[p_.material[i]].rho0;
            if (std::abs(p_.rho[i] / rho0 - 1) > cfg_.checks.max_density_deviation) bad_rho = std::min(bad_rho, i);
        } else if (hasOwnDensity(p_.kind[i])) {
            // solids with tension cracking: only compression is checked; a granular solid that
            // dilates or breaks up (grains flying off) loses density, and its pressure is floored
            const int m = p_.material[i];
            const real dev = p_.rho[i] / fp_.eos[m].rho0 - 1;
            const bool cracks = solid_.params().mat[m].tension_cracking;
            if ((cracks ? dev : std::abs(dev)) > cfg_.checks.max_density_deviation) bad_rho = std::min(bad_rho, i);
        }
    }
    std::string msg;
    if (bad_nan < n) {
        const auto i = static_cast<std::size_t>(bad_nan);
        std::ostringstream o;
        o << "non-finite value (NaN/Inf) in particle id " << p_.id[i] << " at " << posStr(p_, i, dim)
          << ": rho=" << p_.rho[i] << " p=" << p_.p[i] << " |v|=" << norm(p_.vel(i))
          << "; reduce time.cfl.* or raise the sound speed";
        msg = o.str();
    } else if (bad_dom < n) {
        const auto i = static_cast<std::size_t>(bad_dom);
        std::ostringstream o;
        o << "particle id " << p_.id[i] << " left the domain: at " << posStr(p_, i, dim) << ", velocity ("
          << p_.vx[i] << ", " << p_.vy[i] << (dim == 3 ? ", " + std::to_string(p_.vz[i]) : std::string()) << ")"
          << "; the domain (domain.lower/upper) must enclose all walls and the flow";
        msg = o.str();
    } else if (bad_rho < n) {
        const auto i = static_cast<std::size_t>(bad_rho);
        const real rho0 = fp_.eos[p_.material[i]].rho0;
        std::ostringstream o;
        o << "density of particle id " << p_.id[i] << " at " << posStr(p_, i, dim) << " is " << p_.rho[i]
          << " kg/m^3, " << 100 * std::abs(p_.rho[i] / rho0 - 1) << "% from rest density " << rho0
          << " (limit checks.max_density_deviation = " << cfg_.checks.max_density_deviation
          << "); the sound speed may be too low for this flow (Mach > 0.1) or particles penetrate a wall";
        msg = o.str();
    }
    t_.checks += now() - t0;
    return msg.empty() ? msg : std::string(where) + ": " + msg;
}

void Simulation::fail(const std::string& msg) {
    // collective: a rank that owns no particle has an empty backup but must still take part in
    // the checkpoint the others write
    const bool have_backup = steps_this_run_ > 0 && comm_.sum(static_cast<std::int64_t>(backup_.size())) > 0;
    std::fflush(stdout);
    if (!msg.empty())
        std::fprintf(stderr, "amalgam: run stopped at step %ld, t = %.6g s (rank %d): %s\n", st_.step, st_.time,
                     comm_.rank(), msg.c_str());
    if (!have_backup) {
        // nothing good exists yet: the deck's initial state already fails the checks
        if (comm_.isRoot())
            std::fprintf(stderr, "amalgam: the initial state fails the run-time checks; no step was taken and "
                                 "nothing was written\n");
        throw InstabilityError(msg.empty() ? "run-time check failed on another rank" : msg);
    }
    p_ = backup_;
    st_ = st_backup_;
    // write the state before the failing step, so a user can inspect it and restart from it
    std::filesystem::path lastgood = std::filesystem::path(cfg_.output.dir) / (cfg_.output.prefix + "_lastgood.h5");
    try {
        writeCheckpoint(lastgood.string());
        writeOutput();
    } catch (const std::exception& e) {
        if (comm_.isRoot()) std::fprintf(stderr, "amalgam: could not write the last good state: %s\n", e.what());
    }
    if (comm_.isRoot())
        std::fprintf(stderr, "amalgam: last good state (step %ld, t = %.6g s) written to %s (viewing output %s)\n",
                     st_.step, st_.time, lastgood.string().c_str(),
                     st_.outputs.empty() ? "-" : st_.outputs.back().file.c_str());
    throw InstabilityError(msg.empty() ? "run-time check failed on another rank" : msg);
}

void Simulation::step() {
    if (gpu_) {
        stepGpu();
        return;
    }
    const StepMarks marks = stepMarks();
    trace_now_[kTraceStart] = marks.wall;
    const double dt = st_.dt;
    const real hdt = real(0.5) * dt;
    const bool continuity = cfg_.sph.density == DensityMethod::Continuity;
    // migrate and rebuild the ghosts when a particle may leave the skin during this step
    if (needsRedistribute(dt)) {
        redistribute();
        // a step longer than half the skin (not seen with CFL-limited steps): widen the halo
        if (needsRedistribute(dt)) redistributeWith(real(2.5) * static_cast<real>(max_disp_));
    }
    tracePoint(kTraceMigrate);
    const long n = static_cast<long>(p_.n_owned);
    double t0 = now();
    // the last good state: the owned slots (a failure restores them and writes them out). Each
    // step ends by copying its state for the next (below); the first one takes it here
    if (!backup_valid_) {
        p_.copyOwnedTo(backup_);
        backup_valid_ = true;
    }
    st_backup_ = st_; // (run and advance may have shortened dt since)
    t_.backup += now() - t0;
    t0 = now();
    vhx_.resize(p_.n_owned); vhy_.resize(p_.n_owned); vhz_.resize(p_.n_owned); rhoh_.resize(p_.n_owned);
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) {
        const std::int32_t k = p_.kind[i];
        // fluids and solids move; fixed solids keep x and v = 0 but integrate their density
        if (!movesKind(k)) {
            vhx_[i] = p_.vx[i]; vhy_[i] = p_.vy[i]; vhz_[i] = p_.vz[i]; rhoh_[i] = p_.rho[i];
            if (k == kFixedSolid) {
                rhoh_[i] = p_.rho[i] + hdt * p_.drho[i];
                p_.rho[i] = rhoh_[i] + hdt * p_.drho[i];
            }
            continue;
        }
        // solids always integrate their density (continuity), whatever sph.density says
        const bool cont_i = continuity || k == kSolid;
        // kick (half) and drift
        vhx_[i] = p_.vx[i] + hdt * p_.ax[i];
        vhy_[i] = p_.vy[i] + hdt * p_.ay[i];
        vhz_[i] = p_.vz[i] + hdt * p_.az[i];
        rhoh_[i] = cont_i ? p_.rho[i] + hdt * p_.drho[i] : p_.rho[i];
        p_.x[i] += dt * vhx_[i];
        p_.y[i] += dt * vhy_[i];
        p_.z[i] += dt * vhz_[i];
        // predicted velocity and density at the new positions, for the force evaluation
        p_.vx[i] = vhx_[i] + hdt * p_.ax[i];
        p_.vy[i] = vhy_[i] + hdt * p_.ay[i];
        p_.vz[i] = vhz_[i] + hdt * p_.az[i];
        if (cont_i) p_.rho[i] = rhoh_[i] + hdt * p_.drho[i];
    }
    dom_->markModified(kGroupPosition | kGroupVelocity | (continuity || solids_ ? kGroupDensity : 0u));
    const bool early = earlySends();
    if (early) {
        // the fluid's pressure now, and everything the index and the walls read leaves at once
        fluidPressure();
        dom_->markModified(kGroupPressure);
    }
    t_.integrate += now() - t0;
    if (early) {
        t0 = now();
        dom_->beginRefresh(p_, kIndexGhostReads | kWallGhostReads);
        t_.halo += now() - t0;
    }
    // this rank's check of the drift; its verdict is reduced with the step's (below), so no rank
    // waits here for the slowest rank's drift. A rank whose drift failed finishes the step on
    // those values (the grid clamps any position, NaN included); the step is then discarded
    // (the walls: their state is the last step's, checked after it)
    std::string failure = localFailure("after the drift", /*moved_only=*/true);
    tracePoint(kTraceDrift);

    rebuildNeighbors();
    tracePoint(kTraceIndex);
    if (!continuity) computeDensitySummation();
    // solids: s_half, predicted s* (return-mapped), p*, R* before the walls read p
    if (solids_) computeSolidPredict(rhoh_.data(), hdt);
    computeWalls(early);
    tracePoint(kTraceWalls);
    computeForces(dt);
    tracePoint(kTraceForces);

    const double t1 = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) {
        const std::int32_t k = p_.kind[i];
        if (!hasOwnDensity(k)) continue;
        if (k != kFixedSolid) {
            p_.vx[i] = vhx_[i] + hdt * p_.ax[i];
            p_.vy[i] = vhy_[i] + hdt * p_.ay[i];
            p_.vz[i] = vhz_[i] + hdt * p_.az[i];
        }
        if (continuity || k != kFluid) p_.rho[i] = rhoh_[i] + hdt * p_.drho[i];
        p_.p[i] = fp_.eos[p_.material[i]].pressure(p_.rho[i]); // solids: replaced by correct()
    }
    dom_->markModified(kGroupVelocity | kGroupPressure | (continuity || solids_ ? kGroupDensity : 0u));
    t_.integrate += now() - t1;
    if (solids_) {
        // solids: s = s_half + dt/2 ds_new, p = p(rho) floored at the apex, return mapping,
        // plastic strain and yield flag
        const double t2 = now();
        solid_.correct(p_, fp_, hdt, static_cast<real>(dt));
        dom_->markModified(kGroupStress | kGroupPressure);
        t_.solid += now() - t2;
    }
    st_.time += dt;
    st_.step += 1;
    ++steps_this_run_;
    if (failure.empty()) failure = localFailure("after the step");
    // the next step's last good state, unless this step fails: copied before the collectives,
    // where a rank that is early would wait anyway
    t0 = now();
    p_.copyOwnedTo(backup_next_);
    t_.backup += now() - t0;
    tracePoint(kTraceArrive);
    {
        const double r0 = now();
        particle_steps_ += static_cast<double>(comm_.sum(static_cast<std::int64_t>(p_.n_owned)));
        t_.reduce += now() - r0;
    }
    verdict(failure);

    std::string lim;
    const double r0 = now();
    const double dt_new = computeTimeStep(lim);
    t_.reduce += now() - r0;
    if (st_.dt_first <= 0) st_.dt_first = dt_new;
    if (dt_new < cfg_.checks.min_dt_ratio * st_.dt_first) {
        std::ostringstream o;
        o << "time step collapsed to " << dt_new << " s (limited by " << lim << "), below checks.min_dt_ratio = "
          << cfg_.checks.min_dt_ratio << " times the first step " << st_.dt_first << " s";
        fail(o.str());
    }
    st_.dt = dt_new;
    limiter_ = lim;
    std::swap(backup_, backup_next_);
    accumulateStep(marks);
    balanceByMeasuredCost();
}

void Simulation::checkWallThickness() {
    if (cfg_.checks.thin_walls == ChecksConfig::ThinWalls::Off) return;
    // For each fluid or solid particle i whose nearest wall particle j lies within the kernel
    // support, the wall must go on behind j, along x_j - x_i, for every lattice layer whose
    // distance from i is below the support; a probe point dx further each time must have a
    // wall particle within 0.9 dx (a lattice site is at most 0.87 dx from any point in 3D).
    const CellGridView g = cells_.indexView();
    const real *xs = cells_.sortedX(), *ys = cells_.sortedY(), *zs = cells_.sortedZ();
    const real support = fp_.kernel.support(), dx = cfg_.sph.dx;
    const real near2 = real(0.81) * dx * dx;
    const long n = static_cast<long>(p_.n_owned);
    long thin = 0;
    double worst = HUGE_VAL; // the smallest depth found / the depth needed there
    long worst_i = -1;
    int worst_have = 0, worst_need = 0;
    const std::uint32_t none = std::numeric_limits<std::uint32_t>::max();
#pragma omp parallel
    {
        long my_thin = 0, my_i = -1;
        double my_worst = HUGE_VAL;
        int my_have = 0, my_need = 0;
#pragma omp for schedule(static)
        for (long ii = 0; ii < n; ++ii) {
            const auto i = static_cast<std::uint32_t>(ii);
            if (!movesKind(p_.kind[i])) continue;
            real best = support * support;
            std::uint32_t jw = none;
            forEachNeighborAt(g, xs, ys, zs, p_.x[i], p_.y[i], p_.z[i], i, support * support,
                              [&](std::uint32_t j, const Vec3&, real r2) {
                                  if (p_.kind[j] == kBoundary && (r2 < best || (r2 == best && j < jw))) {
                                      best = r2;
                                      jw = j;
                                  }
                              });
            if (jw == none) continue;
            const real r = std::sqrt(best);
            if (r <= 0) continue;
            // layers behind j closer to i than the support
            const int need = static_cast<int>(std::ceil((support - r) / dx - real(1e-3))) - 1;
            if (need <= 0) continue;
            const Vec3 e{(p_.x[jw] - p_.x[i]) / r, (p_.y[jw] - p_.y[i]) / r, (p_.z[jw] - p_.z[i]) / r};
            int have = 0;
            for (int s = 1; s <= need; ++s) {
                const real px = p_.x[jw] + e.x * (s * dx), py = p_.y[jw] + e.y * (s * dx), pz = p_.z[jw] + e.z * (s * dx);
                bool hit = false;
                forEachNeighborAt(g, xs, ys, zs, px, py, pz, none, near2, [&](std::uint32_t j, const Vec3&, real) {
                    hit = hit || p_.kind[j] == kBoundary;
                });
                if (!hit) break;
                ++have;
            }
            if (have >= need) continue;
            ++my_thin;
            const double q = double(have + 1) / double(need + 1);
            if (q < my_worst) { // ascending ii: the first of equals stays
                my_worst = q;
                my_i = ii;
                my_have = have + 1;
                my_need = need + 1;
            }
        }
#pragma omp critical
        {
            thin += my_thin;
            if (my_i >= 0 && (my_worst < worst || (my_worst == worst && my_i < worst_i))) {
                worst = my_worst;
                worst_i = my_i;
                worst_have = my_have;
                worst_need = my_need;
            }
        }
    }
    const std::int64_t total = comm_.sum(static_cast<std::int64_t>(thin));
    if (total == 0) return;
    // the rank with the thinnest place (lowest rank on a tie) says where
    const double gworst = comm_.min(worst);
    const int who = static_cast<int>(comm_.min(worst == gworst ? double(comm_.rank()) : double(comm_.size())));
    const bool error = cfg_.checks.thin_walls == ChecksConfig::ThinWalls::Error;
    if (comm_.rank() == who) {
        const auto i = static_cast<std::size_t>(worst_i);
        std::fprintf(stderr,
                     "amalgam: %s: %lld fluid/solid particles sit next to walls thinner than the kernel support "
                     "needs; thinnest at %s, where the wall is %d layer(s) (%.4g m) deep and %d are needed (%.4g m at "
                     "sph.dx = %g): fluid can leak through it and stop the run as 'left the domain'. Make the walls "
                     "at least %.4g m thick%s\n",
                     error ? "error" : "warning", static_cast<long long>(total), posStr(p_, i, cfg_.domain.dim).c_str(),
                     worst_have, worst_have * double(dx), worst_need, worst_need * double(dx), double(dx),
                     double(support), error ? " (or set checks.thin_walls: warn)" : " (checks.thin_walls: off silences this)");
        std::fflush(stderr);
    }
    comm_.barrier();
    if (error) throw InstabilityError("walls thinner than the kernel support (checks.thin_walls: error)");
}

void Simulation::balanceByMeasuredCost() {
    if (!cfg_.parallel.measure_cost || comm_.size() == 1) return;
    if (steps_this_run_ == 1) { // the first step warms caches and pages: not a sample
        cost_compute_ = 0;
        cost_steps_ = 0;
        return;
    }
    if (cost_steps_ < (cost_fits_ == 0 ? 3 : 50)) return; // every rank counts the same steps
    // each kind's particles weighed by their work (pairs against the kind's mean; 1 without
    // it): the fitted weights are then per unit of that work
    dom_->refreshWorkMeans(p_);
    std::array<double, kCostKinds> n{};
    for (std::size_t i = 0; i < p_.n_owned; ++i) {
        const int k = p_.kind[i];
        if (k >= 0 && k < kCostKinds) n[static_cast<std::size_t>(k)] += dom_->workFactor(p_, i);
    }
    CostSums s;
    s.add(n, cost_compute_ / static_cast<double>(cost_steps_));
    comm_.sumInPlace(s.v.data(), CostSums::kSize);
    cost_compute_ = 0;
    cost_steps_ = 0;
    ++cost_fits_;
    const CostFit f = fitKindCosts(s, kind_weight_);
    if (!f.ok) return;
    kind_weight_ = f.weight;
    dom_->setKindWeights(kind_weight_);
    // weighed by the fitted work, are the boxes still within the factor? if not, cut anew
    const double imb = dom_->imbalance(p_);
    if (imb <= cfg_.parallel.rebalance_factor) return;
    const long before = dom_->stats().rebalances;
    redistribute();
    if (comm_.isRoot() && dom_->stats().rebalances > before)
        std::printf("amalgam: step %ld: rebalanced by the measured work (max/mean %.2f > %.2f); work per particle "
                    "relative to fluid: wall %.3g, solid %.3g\n",
                    st_.step, imb, double(cfg_.parallel.rebalance_factor), kind_weight_[1], kind_weight_[2]);
}

ParallelSummary Simulation::parallelSummary() const {
    ParallelSummary s;
    s.ranks = comm_.size();
    s.balance = dom_->imbalance(p_);
    s.particle_balance = dom_->particleImbalance(p_);
    const double steps = static_cast<double>(std::max<long>(1, steps_this_run_));
    const double tsum = comm_.sum(step_time_);
    s.comm_share = tsum > 0 ? comm_.sum(step_comm_) / tsum : 0;
    s.refresh_share = tsum > 0 ? comm_.sum(step_refresh_) / tsum : 0;
    s.bytes_per_step = comm_.sum(step_bytes_) / steps / s.ranks;
    s.refresh_bytes_per_step = comm_.sum(step_rbytes_) / steps / s.ranks;
    // on the GPU the ghosts live on the device (the host copy holds the owned particles only)
    const std::size_t ghosts = gpu_ ? gpu_->size() - gpu_->ownedSize() : p_.n_ghost;
    s.ghosts_per_rank = static_cast<double>(comm_.sum(static_cast<std::int64_t>(ghosts))) / s.ranks;
    s.redistributions = redistributions_;
    s.rebalances = dom_->stats().rebalances;
    s.step_seconds = comm_.max(step_time_) / steps;
    // the second half of this run's steps: past the start-up (first cost fit, rebalance)
    const StepTimeLog::Window late = step_walls_.late();
    s.late_step_seconds = late.steps > 0 ? comm_.max(late.seconds) / static_cast<double>(late.steps) : s.step_seconds;
    return s;
}

void Simulation::advance(double t_target) {
    const double eps = 1e-12 * std::max(1.0, t_target);
    while (st_.time < t_target - eps) {
        if (st_.time + st_.dt > t_target - eps) {
            st_.dt = t_target - st_.time;
            limiter_ = "target";
        }
        step();
    }
}

void Simulation::writeOutput() {
    syncFromGpu();
    const double t0 = now();
    writer_->writeOutput(p_, st_);
    t_.output += now() - t0;
}

void Simulation::writeCheckpoint(const std::string& path) {
    syncFromGpu();
    const double t0 = now();
    writer_->writeCheckpoint(p_, st_, path.empty() ? checkpointPath(cfg_) : path);
    t_.output += now() - t0;
}

void Simulation::progress(bool force) {
    const double w = now();
    if (!force && w - last_progress_ < cfg_.run.progress_interval) return;
    last_progress_ = w;
    const double elapsed = w - wall_start_;
    const double rate = elapsed > 0 ? particle_steps_ / elapsed : 0;
    const double sim_rate = elapsed > 0 ? (st_.time - run_start_time_) / elapsed : 0;
    const double eta = sim_rate > 0 ? (cfg_.time.end - st_.time) / sim_rate : -1;
    // load balance from the last redistribution; communication share of this rank's step time
    const double share = step_time_ > 0 ? step_comm_ / step_time_ : 0;
    if (comm_.isRoot())
        std::printf("step %8ld  t %.5e s  dt %.3e s (%s)  %.3e particle-steps/s  balance %.2f (particles %.2f)  "
                    "comm %.0f%%  elapsed %s  left %s\n",
                    st_.step, st_.time, st_.dt, limiter_.c_str(), rate, balance_, particle_balance_, 100 * share,
                    fmtDuration(elapsed).c_str(), fmtDuration(eta).c_str());
    std::fflush(stdout);
}

int Simulation::run() {
    t_run_ = t_; // the rank report's stage times: this run's steps only (not the start-up)
    wall_start_ = now();
    last_progress_ = wall_start_;
    last_checkpoint_wall_ = wall_start_;
    run_start_time_ = st_.time;
    const double end = cfg_.time.end;
    const double interval = cfg_.time.output_interval;
    const double eps = 1e-12 * std::max(1.0, end);
    namespace fs = std::filesystem;
    const fs::path stop_file = fs::path(cfg_.output.dir) / cfg_.run.stop_file;

    if (st_.output_index == 0) {
        writeOutput();
        st_.next_output = interval > 0 ? interval : end;
    }
    const long long n_total = static_cast<long long>(comm_.sum(static_cast<std::int64_t>(p_.n_owned)));
    if (comm_.isRoot())
        std::printf("amalgam: %lld particles on %d rank%s, dim %d, h = %g m, first dt %.3e s (%s)\n", n_total,
                    comm_.size(), comm_.size() > 1 ? "s" : "", cfg_.domain.dim, double(fp_.kernel.h), st_.dt,
                    limiter_.c_str());
    int code = kExitOk;
    try {
        while (st_.time < end - eps) {
            if (cfg_.time.max_steps > 0 && st_.step >= cfg_.time.max_steps) {
                if (comm_.isRoot()) std::printf("amalgam: reached time.max_steps = %ld\n", cfg_.time.max_steps);
                break;
            }
            // land exactly on output times and the end
            const double target = std::min(st_.next_output, end);
            if (st_.time + st_.dt > target - eps) {
                st_.dt = target - st_.time;
                limiter_ = target == end ? "end" : "output";
            }
            step();
            progress(false);
            if (st_.time >= st_.next_output - eps) {
                writeOutput();
                while (st_.next_output <= st_.time + eps) st_.next_output += interval > 0 ? interval : end;
            }
            const double w = now();
            bool ckpt = false;
            if (cfg_.checkpoint.interval > 0 && st_.time >= st_.next_checkpoint - eps) {
                ckpt = true;
                while (st_.next_checkpoint <= st_.time + eps) st_.next_checkpoint += cfg_.checkpoint.interval;
            }
            if (cfg_.checkpoint.wall_interval > 0 && w - last_checkpoint_wall_ >= cfg_.checkpoint.wall_interval) ckpt = true;
            // stop requests are decided on rank 0 and shared, so all ranks stop together
            int stop = 0;
            if (comm_.isRoot()) {
                if (cfg_.run.wall_limit > 0 && w - wall_start_ >= cfg_.run.wall_limit) stop = 1;
                if (!cfg_.run.stop_file.empty() && fs::exists(stop_file)) stop = 2;
            }
            stop = static_cast<int>(comm_.max(static_cast<std::int64_t>(stop)));
            if (ckpt && !stop) {
                writeCheckpoint();
                last_checkpoint_wall_ = now();
            }
            if (stop) {
                writeCheckpoint();
                if (comm_.isRoot())
                    std::printf("amalgam: %s: checkpoint written at step %ld, t = %.6g s; continue with --restart %s\n",
                                stop == 1 ? "wall-clock limit run.wall_limit reached" : "stop file found",
                                st_.step, st_.time, checkpointPath(cfg_).c_str());
                if (stop == 2 && comm_.isRoot()) fs::remove(stop_file);
                progress(true);
                return kExitOk;
            }
        }
    } catch (const InstabilityError&) {
        return kExitUnstable;
    }
    if (st_.outputs.empty() || st_.outputs.back().step != st_.step) writeOutput();
    writeCheckpoint();
    progress(true);
    const ParallelSummary ps = parallelSummary();
    if (comm_.isRoot()) {
        const double el = now() - wall_start_;
        std::printf("amalgam: done: %ld steps, t = %.6g s, wall %.2f s, %.3e particle-steps/s\n", st_.step, st_.time,
                    el, el > 0 ? particle_steps_ / el : 0.0);
        std::printf("amalgam: time split [s]: grid %.2f  density %.2f  walls %.2f  forces %.2f  integrate %.2f  "
                    "solid %.2f  checks %.2f  output %.2f\n",
                    t_.grid, t_.density, t_.wall, t_.forces, t_.integrate, t_.solid, t_.checks, t_.output);
        std::printf("amalgam: parallel: %d ranks  step %.4e s  late %.4e s  balance %.3f  particles %.3f  comm %.1f%%  "
                    "refresh %.1f%%  sent %.4e bytes/step/rank (refresh %.4e)  ghosts %.0f/rank  redistributions %ld  "
                    "rebalances %ld  [s: domain %.2f  halo %.2f  reduce %.2f]\n",
                    ps.ranks, ps.step_seconds, ps.late_step_seconds, ps.balance, ps.particle_balance, 100 * ps.comm_share,
                    100 * ps.refresh_share, ps.bytes_per_step,
                    ps.refresh_bytes_per_step, ps.ghosts_per_rank, ps.redistributions, ps.rebalances, t_.domain,
                    t_.halo, t_.reduce);
    }
    rankReport();
    timelineReport();
    return code;
}

std::vector<RankRow> Simulation::rankRows() {
    // one row per rank, summed into place (each rank fills its own row)
    const int n = comm_.size();
    constexpr int kCols = 17;
    static_assert(sizeof(RankRow) == kCols * sizeof(double), "RankRow is kCols doubles");
    const double steps = static_cast<double>(std::max<long>(1, steps_this_run_));
    const std::size_t ghosts = gpu_ ? gpu_->size() - gpu_->ownedSize() : p_.n_ghost;
    RankRow me;
    for (std::size_t i = 0; i < p_.n_owned; ++i) {
        const int k = p_.kind[i];
        (k == kFluid ? me.fluid : (k == kBoundary ? me.wall : me.solid)) += 1;
    }
    me.compute = (step_time_ - step_comm_) / steps;
    me.comm = step_comm_ / steps;
    me.ghosts = static_cast<double>(ghosts);
    me.grid = (t_.grid - t_run_.grid) / steps;
    me.walls = (t_.wall - t_run_.wall) / steps;
    me.forces = (t_.forces - t_run_.forces) / steps;
    me.solid_stages = (t_.solid - t_run_.solid) / steps;
    me.integrate = (t_.integrate - t_run_.integrate) / steps;
    me.checks = (t_.checks - t_run_.checks) / steps;
    me.backup = (t_.backup - t_run_.backup) / steps;
    me.halo = (t_.halo - t_run_.halo) / steps;
    me.domain = (t_.domain - t_run_.domain) / steps;
    me.reduce = (t_.reduce - t_run_.reduce) / steps;
    // the work of the force pass: fluid pairs within the support, on an index of the current
    // state (the CPU path's; a rebalance after the last step may have moved particles)
    if (!gpu_) {
        rebuildNeighbors();
        const CellGridView g = cells_.indexView();
        const real *xs = cells_.sortedX(), *ys = cells_.sortedY(), *zs = cells_.sortedZ();
        const long no = static_cast<long>(p_.n_owned);
        double pairs = 0;
#pragma omp parallel for schedule(static) reduction(+ : pairs)
        for (long ii = 0; ii < no; ++ii) {
            const auto i = static_cast<std::uint32_t>(ii);
            if (p_.kind[i] != kFluid) continue;
            forEachNeighborAt(g, xs, ys, zs, p_.x[i], p_.y[i], p_.z[i], i, fp_.support2,
                              [&](std::uint32_t, const Vec3&, real) { pairs += 1; });
        }
        me.pairs = pairs;
    }
    std::vector<RankRow> rows(static_cast<std::size_t>(n));
    rows[static_cast<std::size_t>(comm_.rank())] = me;
    comm_.sumInPlace(reinterpret_cast<double*>(rows.data()), n * kCols);
    return rows;
}

Simulation::RecentSpread Simulation::recentSpread() const {
    RecentSpread r;
    const long steps = std::min<long>(steps_this_run_, static_cast<long>(kRecentSteps));
    if (steps <= 0 || recent_compute_.size() != kRecentSteps) return r;
    std::vector<double> mx(recent_compute_), sum(recent_compute_);
    comm_.maxInPlace(mx.data(), static_cast<int>(kRecentSteps));
    comm_.sumInPlace(sum.data(), static_cast<int>(kRecentSteps));
    double mine = 0;
    for (long j = 0; j < steps; ++j) {
        const std::size_t k = recentSlot(j);
        r.step_max += mx[k];
        r.mean += sum[k];
        mine += recent_compute_[k];
    }
    r.steps = steps;
    r.step_max /= static_cast<double>(steps);
    r.mean /= static_cast<double>(steps) * comm_.size();
    r.rank_max = comm_.max(mine / static_cast<double>(steps));
    return r;
}

void Simulation::tracePoint(TracePoint k) { trace_now_[static_cast<std::size_t>(k)] = now(); }

void Simulation::timelineReport() {
    const long steps = std::min<long>(steps_this_run_, static_cast<long>(kRecentSteps));
    // same on every rank: the CPU path's steps were traced
    if (gpu_ || steps <= 0 || trace_.size() != kRecentSteps * kTracePoints || comm_.size() == 1) return;
    const std::size_t np = kTracePoints, ns = static_cast<std::size_t>(steps);
    // per step: the first rank's start; every point relative to it; latest and earliest rank
    std::vector<double> start(ns), late(ns * np), early(ns * np);
    for (std::size_t j = 0; j < ns; ++j) {
        const std::size_t slot = recentSlot(static_cast<long>(j));
        start[j] = -trace_[slot * np + kTraceStart];
    }
    comm_.maxInPlace(start.data(), static_cast<int>(ns)); // -(earliest start)
    std::vector<double> mine(ns * np);
    for (std::size_t j = 0; j < ns; ++j) {
        const std::size_t slot = recentSlot(static_cast<long>(j));
        for (std::size_t k = 0; k < np; ++k) {
            mine[j * np + k] = trace_[slot * np + k] + start[j];
            late[j * np + k] = mine[j * np + k];
            early[j * np + k] = -mine[j * np + k];
        }
    }
    comm_.maxInPlace(late.data(), static_cast<int>(ns * np));
    comm_.maxInPlace(early.data(), static_cast<int>(ns * np));
    // how often this rank arrived last at the step's end reduction
    std::vector<double> last(static_cast<std::size_t>(comm_.size()), 0.0);
    for (std::size_t j = 0; j < ns; ++j)
        if (mine[j * np + kTraceArrive] == late[j * np + kTraceArrive]) last[static_cast<std::size_t>(comm_.rank())] += 1;
    comm_.sumInPlace(last.data(), comm_.size());
    if (!comm_.isRoot()) return;
    static const char* names[kTracePoints] = {"start", "halo checked (migration)", "drift done", "index done", "walls done", "forces done",
                                              "end reduction reached", "step done"};
    std::printf("amalgam: timeline of a step over the last %ld steps (mean, from the first rank's start) [s]: "
                "earliest rank / latest rank\n", steps);
    std::printf("amalgam:  ");
    for (std::size_t k = 0; k < np; ++k) {
        double e = 0, l = 0;
        for (std::size_t j = 0; j < ns; ++j) {
            e += -early[j * np + k];
            l += late[j * np + k];
        }
        std::printf(" %s %.4f / %.4f%s", names[k], e / ns, l / ns, k + 1 < np ? ";" : "\n");
    }
    std::vector<int> order(last.size());
    for (std::size_t r = 0; r < order.size(); ++r) order[r] = static_cast<int>(r);
    std::sort(order.begin(), order.end(), [&](int a, int b) { return last[static_cast<std::size_t>(a)] > last[static_cast<std::size_t>(b)]; });
    std::printf("amalgam:   last at the end reduction:");
    for (std::size_t r = 0; r < std::min<std::size_t>(5, order.size()); ++r)
        if (last[static_cast<std::size_t>(order[r])] > 0)
            std::printf(" rank %d %.0f times;", order[r], last[static_cast<std::size_t>(order[r])]);
    std::printf(" of %ld steps\n", steps);
}

void Simulation::rankReport() {
    // the spread of the compute time over ranks says whether the slowest rank is slow for its
    // particles (the cost model misses something) or for waiting (communication)
    const std::vector<RankRow> rows = rankRows();
    const RecentSpread recent = recentSpread();
    if (!comm_.isRoot()) return;
    const int n = static_cast<int>(rows.size());
    std::vector<int> order(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) order[static_cast<std::size_t>(k)] = k;
    auto row = [&](int k) -> const RankRow& { return rows[static_cast<std::size_t>(k)]; };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return row(a).compute > row(b).compute; });
    double mean = 0, pmax = 0, psum = 0, fsum = 0, cmin = 0, cmax = 0;
    for (const RankRow& q : rows) {
        mean += q.compute;
        pmax = std::max(pmax, q.pairs);
        psum += q.pairs;
        fsum += q.forces;
        if (q.pairs <= 0) continue;
        const double c = q.forces / q.pairs;
        cmin = cmin > 0 ? std::min(cmin, c) : c;
        cmax = std::max(cmax, c);
    }
    mean /= n;
    // fluid pairs per rank and the force pass's seconds per pair (all ranks; min and max over
    // the ranks with pairs)
    std::printf("amalgam: ranks by compute [s/step]: max %.4e  mean %.4e  min %.4e  (max/mean %.3f); fluid pairs "
                "max/mean %.3f; forces per pair %.4e s (ranks %.4e to %.4e)\n",
                row(order.front()).compute, mean, row(order.back()).compute,
                mean > 0 ? row(order.front()).compute / mean : 1.0, psum > 0 ? pmax * n / psum : 1.0,
                psum > 0 ? fsum / psum : 0.0, cmin, cmax);
    // the steps' spread: a step waits for its slowest rank, which need not be the slowest on
    // average (the mean over steps of each step's maximum against the largest per-rank mean)
    if (recent.steps > 0)
        std::printf("amalgam: compute per step over the last %ld steps [s]: each step's slowest rank %.4e on average, "
                    "the slowest rank's average %.4e, the ranks' mean %.4e (step-to-step spread costs %.1f%%)\n",
                    recent.steps, recent.step_max, recent.rank_max, recent.mean,
                    recent.rank_max > 0 ? 100 * (recent.step_max / recent.rank_max - 1) : 0.0);
    // every rank up to 32 of them (slowest first), else the three slowest and the fastest: the
    // stage times say which pass makes a rank slow, the waits (halo, domain, reduce) where the
    // others wait for it
    std::printf("amalgam:   rank  compute     comm | fluid   wall  solid ghosts | per step [s]: grid     walls     "
                "forces    solid     integr    checks    backup    halo      domain    reduce    | fluid "
                "pairs (per fluid, s per pair)\n");
    const int show = n <= 32 ? n : 4;
    for (int j = 0; j < show; ++j) {
        const int k = (n <= 32 || j < show - 1) ? order[static_cast<std::size_t>(j)] : order.back();
        const RankRow& q = row(k);
        std::printf("amalgam:   %4d %.3e %.3e | %.0f %.0f %.0f %.0f | %.3e %.3e %.3e %.3e %.3e %.3e %.3e %.3e %.3e "
                    "%.3e | %.4e (%.1f, %.3e)\n",
                    k, q.compute, q.comm, q.fluid, q.wall, q.solid, q.ghosts, q.grid, q.walls, q.forces, q.solid_stages,
                    q.integrate, q.checks, q.backup, q.halo, q.domain, q.reduce, q.pairs,
                    q.fluid > 0 ? q.pairs / q.fluid : 0.0, q.pairs > 0 ? q.forces / q.pairs : 0.0);
    }
}

} // namespace amalgam
