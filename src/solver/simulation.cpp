#include <amalgam/fluid/eos.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/io/particle_writer.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solver/simulation.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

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
    std::ostringstream o;
    o.precision(6);
    o << "(" << p.x[i] << ", " << p.y[i];
    if (dim == 3) o << ", " << p.z[i];
    o << ")";
    return o.str();
}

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
        fp_.mu[m] = mc.viscosity;
    }
    cells_.setGeometry(cfg_.domain.dim, cfg_.domain.lower, cfg_.domain.upper, fp_.kernel.support(),
                       fp_.kernel.support());
    writer_ = std::make_unique<ParticleWriter>(cfg_, comm_);
}

Simulation::~Simulation() = default;

FluidView Simulation::view() const {
    return FluidView{p_.x.data(),  p_.y.data(),   p_.z.data(),  p_.vx.data(),       p_.vy.data(),
                     p_.vz.data(), p_.rho.data(), p_.p.data(),  p_.m.data(),        p_.kind.data(),
                     p_.material.data(), wvx_.data(), wvy_.data(), wvz_.data()};
}

void Simulation::initialize() {
    buildScene(cfg_, comm_, p_);
    st_ = RunState{};
    st_.next_output = cfg_.time.output_interval > 0 ? 0 : 0;
    st_.next_checkpoint = cfg_.checkpoint.interval > 0 ? cfg_.checkpoint.interval : 0;
    evaluate();
    check("initial state");
    std::string lim;
    st_.dt = computeTimeStep(lim);
    st_.dt_first = st_.dt;
    limiter_ = lim;
}

void Simulation::restart(const std::string& checkpoint) {
    readCheckpoint(checkpoint, p_, st_, comm_, cfg_.domain.dim);
    writer_->writeMaster(st_);
    rebuildNeighbors();
    wvx_.assign(p_.size(), 0); wvy_.assign(p_.size(), 0); wvz_.assign(p_.size(), 0);
    check("restart state");
    limiter_ = "restart";
}

void Simulation::rebuildNeighbors() {
    const double t0 = now();
    cells_.build(p_);
    t_.grid += now() - t0;
}

void Simulation::computeDensitySummation() {
    const double t0 = now();
    const FluidView V = view();
    const CellGridView g = cells_.view();
    const long n = static_cast<long>(p_.n_owned);
    const real w0 = fp_.kernel.W(0);
#pragma omp parallel for schedule(static)
    for (long ii = 0; ii < n; ++ii) {
        const auto i = static_cast<std::uint32_t>(ii);
        if (p_.kind[i] != kFluid) continue;
        real rho = V.m[i] * w0;
        forEachNeighbor(g, V.x, V.y, V.z, i, fp_.support2,
                        [&](std::uint32_t j, const Vec3&, real r2) { rho += densityPair(fp_, V, j, r2); });
        p_.rho[i] = rho;
    }
    t_.density += now() - t0;
}

void Simulation::computeWalls() {
    const double t0 = now();
    const std::size_t n = p_.size();
    wvx_.resize(n); wvy_.resize(n); wvz_.resize(n);
    // fluid pressure from the EOS first: the walls read it
    const long no = static_cast<long>(p_.n_owned);
#pragma omp parallel for schedule(static)
    for (long i = 0; i < no; ++i)
        if (p_.kind[i] == kFluid) p_.p[i] = fp_.eos[p_.material[i]].pressure(p_.rho[i]);
    const FluidView V = view();
    const CellGridView g = cells_.view();
    const real dx = cfg_.sph.dx;
    const real wall_volume = cfg_.domain.dim == 2 ? dx * dx : dx * dx * dx;
#pragma omp parallel for schedule(static)
    for (long ii = 0; ii < no; ++ii) {
        const auto i = static_cast<std::uint32_t>(ii);
        if (p_.kind[i] != kBoundary) continue;
        WallAccum acc;
        forEachNeighbor(g, V.x, V.y, V.z, i, fp_.support2,
                        [&](std::uint32_t j, const Vec3& xij, real r2) { wallPair(fp_, V, j, xij, r2, acc); });
        const WallState s = wallFinish(fp_, acc, Vec3{p_.vx[i], p_.vy[i], p_.vz[i]}, Vec3{0, 0, 0}, p_.material[i]);
        p_.p[i] = s.p;
        p_.rho[i] = s.rho;
        // wall particles keep their lattice volume dx^dim (Adami et al. 2012): m_w = rho_w V_w
        p_.m[i] = s.rho * wall_volume;
        wvx_[i] = s.v_noslip.x; wvy_[i] = s.v_noslip.y; wvz_[i] = s.v_noslip.z;
    }
    t_.wall += now() - t0;
}

void Simulation::computeForces() {
    const double t0 = now();
    const FluidView V = view();
    const CellGridView g = cells_.view();
    const long n = static_cast<long>(p_.n_owned);
#pragma omp parallel for schedule(static)
    for (long ii = 0; ii < n; ++ii) {
        const auto i = static_cast<std::uint32_t>(ii);
        if (p_.kind[i] != kFluid) {
            p_.ax[i] = p_.ay[i] = p_.az[i] = 0;
            p_.drho[i] = 0;
            continue;
        }
        FluidAccum acc;
        forEachNeighbor(g, V.x, V.y, V.z, i, fp_.support2,
                        [&](std::uint32_t j, const Vec3& xij, real r2) { fluidPair(fp_, V, i, j, xij, r2, acc); });
        p_.ax[i] = acc.a.x + fp_.g.x;
        p_.ay[i] = acc.a.y + fp_.g.y;
        p_.az[i] = cfg_.domain.dim == 3 ? acc.a.z + fp_.g.z : 0;
        p_.drho[i] = cfg_.sph.density == DensityMethod::Continuity ? acc.drho : 0;
    }
    t_.forces += now() - t0;
}

void Simulation::evaluate() {
    rebuildNeighbors();
    if (cfg_.sph.density == DensityMethod::Summation) computeDensitySummation();
    computeWalls();
    computeForces();
}

double Simulation::computeTimeStep(std::string& limiter) const {
    const real h = fp_.kernel.h;
    double vmax2 = 0, amax2 = 0;
    const long n = static_cast<long>(p_.n_owned);
#pragma omp parallel for reduction(max : vmax2, amax2)
    for (long i = 0; i < n; ++i) {
        if (p_.kind[i] != kFluid) continue;
        const double v2 = double(p_.vx[i]) * p_.vx[i] + double(p_.vy[i]) * p_.vy[i] + double(p_.vz[i]) * p_.vz[i];
        const double a2 = double(p_.ax[i]) * p_.ax[i] + double(p_.ay[i]) * p_.ay[i] + double(p_.az[i]) * p_.az[i];
        vmax2 = std::max(vmax2, v2);
        amax2 = std::max(amax2, a2);
    }
    const double vmax = std::sqrt(comm_.max(vmax2));
    const double amax = std::sqrt(comm_.max(amax2));
    double cmax = 0, dt_visc = 1e300;
    for (int m = 0; m < fp_.n_materials; ++m) {
        cmax = std::max(cmax, double(fp_.eos[m].c0));
        if (fp_.mu[m] > 0) dt_visc = std::min(dt_visc, double(cfg_.time.cfl_viscous) * h * h * fp_.eos[m].rho0 / fp_.mu[m]);
    }
    double dt = cfg_.time.cfl_acoustic * h / (cmax + vmax);
    limiter = "acoustic";
    if (amax > 0) {
        const double dt_f = cfg_.time.cfl_force * std::sqrt(h / amax);
        if (dt_f < dt) { dt = dt_f; limiter = "force"; }
    }
    if (dt_visc < dt) { dt = dt_visc; limiter = "viscous"; }
    if (cfg_.time.dt_max < dt) { dt = cfg_.time.dt_max; limiter = "dt_max"; }
    return dt;
}

void Simulation::check(const char* where) {
    const double t0 = now();
    const int dim = cfg_.domain.dim;
    const long n = static_cast<long>(p_.n_owned);
    // find the first offending particle (lowest slot) of each kind of failure
    long bad_nan = n, bad_dom = n, bad_rho = n;
#pragma omp parallel for reduction(min : bad_nan, bad_dom, bad_rho)
    for (long i = 0; i < n; ++i) {
        const bool finite = std::isfinite(p_.x[i]) && std::isfinite(p_.y[i]) && std::isfinite(p_.z[i]) &&
                            std::isfinite(p_.vx[i]) && std::isfinite(p_.vy[i]) && std::isfinite(p_.vz[i]) &&
                            std::isfinite(p_.rho[i]) && std::isfinite(p_.ax[i]) && std::isfinite(p_.ay[i]) &&
                            std::isfinite(p_.az[i]) && std::isfinite(p_.p[i]);
        if (!finite) { bad_nan = std::min(bad_nan, i); continue; }
        for (int d = 0; d < dim; ++d) {
            const real xd = d == 0 ? p_.x[i] : (d == 1 ? p_.y[i] : p_.z[i]);
            if (xd < cfg_.domain.lower[d] || xd > cfg_.domain.upper[d]) bad_dom = std::min(bad_dom, i);
        }
        if (p_.kind[i] == kFluid) {
            const real rho0 = fp_.eos[p_.material[i]].rho0;
            if (std::abs(p_.rho[i] / rho0 - 1) > cfg_.checks.max_density_deviation) bad_rho = std::min(bad_rho, i);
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
    // every rank learns whether any failed; the failing ranks print
    const bool ok = comm_.allTrue(msg.empty());
    if (!ok) {
        if (!msg.empty()) msg = std::string(where) + ": " + msg;
        fail(msg);
    }
}

void Simulation::fail(const std::string& msg) {
    const bool have_backup = backup_.size() > 0 && steps_this_run_ > 0;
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
    const double dt = st_.dt;
    const real hdt = real(0.5) * dt;
    const long n = static_cast<long>(p_.n_owned);
    const bool continuity = cfg_.sph.density == DensityMethod::Continuity;
    backup_ = p_;
    st_backup_ = st_;
    const double t0 = now();
    vhx_.resize(p_.size()); vhy_.resize(p_.size()); vhz_.resize(p_.size()); rhoh_.resize(p_.size());
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) {
        if (p_.kind[i] != kFluid) {
            vhx_[i] = p_.vx[i]; vhy_[i] = p_.vy[i]; vhz_[i] = p_.vz[i]; rhoh_[i] = p_.rho[i];
            continue;
        }
        // kick (half) and drift
        vhx_[i] = p_.vx[i] + hdt * p_.ax[i];
        vhy_[i] = p_.vy[i] + hdt * p_.ay[i];
        vhz_[i] = p_.vz[i] + hdt * p_.az[i];
        rhoh_[i] = continuity ? p_.rho[i] + hdt * p_.drho[i] : p_.rho[i];
        p_.x[i] += dt * vhx_[i];
        p_.y[i] += dt * vhy_[i];
        p_.z[i] += dt * vhz_[i];
        // predicted velocity and density at the new positions, for the force evaluation
        p_.vx[i] = vhx_[i] + hdt * p_.ax[i];
        p_.vy[i] = vhy_[i] + hdt * p_.ay[i];
        p_.vz[i] = vhz_[i] + hdt * p_.az[i];
        if (continuity) p_.rho[i] = rhoh_[i] + hdt * p_.drho[i];
    }
    t_.integrate += now() - t0;
    check("after the drift");

    rebuildNeighbors();
    // the rebuild reordered the particles: reorder the half-step scratch the same way
    {
        const auto& perm = cells_.lastPermutation();
        auto apply = [&](std::vector<real>& a) {
            std::vector<real> tmp(perm.size());
            for (std::size_t k = 0; k < perm.size(); ++k) tmp[k] = a[perm[k]];
            a.swap(tmp);
        };
        apply(vhx_); apply(vhy_); apply(vhz_); apply(rhoh_);
    }
    if (!continuity) computeDensitySummation();
    computeWalls();
    computeForces();

    const double t1 = now();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) {
        if (p_.kind[i] != kFluid) continue;
        p_.vx[i] = vhx_[i] + hdt * p_.ax[i];
        p_.vy[i] = vhy_[i] + hdt * p_.ay[i];
        p_.vz[i] = vhz_[i] + hdt * p_.az[i];
        if (continuity) p_.rho[i] = rhoh_[i] + hdt * p_.drho[i];
        p_.p[i] = fp_.eos[p_.material[i]].pressure(p_.rho[i]);
    }
    t_.integrate += now() - t1;
    st_.time += dt;
    st_.step += 1;
    ++steps_this_run_;
    particle_steps_ += static_cast<double>(comm_.sum(static_cast<std::int64_t>(p_.n_owned)));
    check("after the step");

    std::string lim;
    const double dt_new = computeTimeStep(lim);
    if (st_.dt_first <= 0) st_.dt_first = dt_new;
    if (dt_new < cfg_.checks.min_dt_ratio * st_.dt_first) {
        std::ostringstream o;
        o << "time step collapsed to " << dt_new << " s (limited by " << lim << "), below checks.min_dt_ratio = "
          << cfg_.checks.min_dt_ratio << " times the first step " << st_.dt_first << " s";
        fail(o.str());
    }
    st_.dt = dt_new;
    limiter_ = lim;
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
    const double t0 = now();
    writer_->writeOutput(p_, st_);
    t_.output += now() - t0;
}

void Simulation::writeCheckpoint(const std::string& path) {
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
    if (comm_.isRoot())
        std::printf("step %8ld  t %.5e s  dt %.3e s (%s)  %.3e particle-steps/s  elapsed %s  left %s\n", st_.step,
                    st_.time, st_.dt, limiter_.c_str(), rate, fmtDuration(elapsed).c_str(), fmtDuration(eta).c_str());
    std::fflush(stdout);
}

int Simulation::run() {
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
    if (comm_.isRoot())
        std::printf("amalgam: %lld particles, dim %d, h = %g m, first dt %.3e s (%s)\n",
                    static_cast<long long>(comm_.sum(static_cast<std::int64_t>(p_.n_owned))), cfg_.domain.dim,
                    double(fp_.kernel.h), st_.dt, limiter_.c_str());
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
    if (comm_.isRoot()) {
        const double el = now() - wall_start_;
        std::printf("amalgam: done: %ld steps, t = %.6g s, wall %.2f s, %.3e particle-steps/s\n", st_.step, st_.time,
                    el, el > 0 ? particle_steps_ / el : 0.0);
        std::printf("amalgam: time split [s]: grid %.2f  density %.2f  walls %.2f  forces %.2f  integrate %.2f  "
                    "checks %.2f  output %.2f\n",
                    t_.grid, t_.density, t_.wall, t_.forces, t_.integrate, t_.checks, t_.output);
    }
    return code;
}

} // namespace amalgam
