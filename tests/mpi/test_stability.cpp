// A run that goes unstable on one rank stops on every rank, without a hang, with the failing
// rank's message and the state before the failing step. The check after the drift is local
// (its verdict is reduced with the step's at the end of the step), so the failing rank finishes
// the step on its bad values first: the grid clamps NaN and far-away positions.
#include "mpi_test_util.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/solver/simulation.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

using namespace amalgam;
using namespace amalgam::mpitest;

namespace {

// A 36 x 12 block of fluid at rest in a closed box without walls or gravity (nothing moves).
const char* kBlock = R"(
domain: {dim: 2, lower: [0, 0], upper: [3.5, 0.48]}
materials: {water: {rest_density: 1000, sound_speed: 50}}
bodies:
  - {name: block, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [1.44, 0.48]}}}
sph: {dx: 0.04, density: continuity}
gravity: [0, 0]
time: {end: 1}
)";

struct Outcome {
    std::string lastgood; //!< where the last good state was written
    bool threw{false};
    std::string what;
    std::size_t owned{0};
    bool finite{true}, at_rest{true}, kicked_kept{true};
};

// Two steps, then the particle with the largest id gets velocity v (on its owner only) and the
// third step runs.
Outcome kickAndStep(const std::string& name, double v) {
    namespace fs = std::filesystem;
    const Config cfg = loadText(kBlock, name);
    Outcome o;
    o.lastgood = (fs::path(cfg.output.dir) / (cfg.output.prefix + "_lastgood.h5")).string();
    Communicator comm;
    comm.barrier();
    if (comm.isRoot()) fs::remove(o.lastgood);
    comm.barrier();
    Simulation sim(cfg, comm);
    sim.initialize();
    sim.step();
    sim.step();
    Particles& p = const_cast<Particles&>(sim.particles());
    std::int64_t last = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) last = std::max(last, p.id[i]);
    last = comm.max(last);
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.id[i] == last) p.vx[i] = static_cast<real>(v);
    try {
        sim.step();
    } catch (const InstabilityError& e) {
        o.threw = true;
        o.what = e.what();
    }
    const Particles& q = sim.particles();
    o.owned = q.n_owned;
    for (std::size_t i = 0; i < q.n_owned; ++i) {
        o.finite = o.finite && std::isfinite(q.x[i]) && std::isfinite(q.y[i]) && q.x[i] >= 0 && q.x[i] <= 3.5;
        if (q.id[i] == last) o.kicked_kept = (std::isnan(v) ? std::isnan(q.vx[i]) : q.vx[i] == v);
        else o.at_rest = o.at_rest && q.vx[i] == 0 && q.vy[i] == 0;
    }
    return o;
}

} // namespace

TEST_CASE("a drift that fails on one rank stops every rank after that step, with the last good state",
          "[mpi][stability]") {
    Communicator comm;
    // 1e6 m/s leaves the domain in one step; NaN makes the position NaN
    for (const double v : {1e6, std::numeric_limits<double>::quiet_NaN()}) {
        const Outcome o = kickAndStep(std::isnan(v) ? "drift_nan" : "drift_far", v);
        INFO(comm.size() << " ranks, kick " << v << ": " << o.what);
        MPI_REQUIRE(o.threw);
        // the owner of the particle names it and the stage; the others say another rank failed
        const bool named = o.what.find("after the drift") != std::string::npos &&
                           o.what.find(std::isnan(v) ? "non-finite" : "left the domain") != std::string::npos;
        MPI_CHECK(comm.sum(static_cast<std::int64_t>(named ? 1 : 0)) == 1);
        MPI_CHECK(named || o.what.find("another rank") != std::string::npos);
        // the state is the one before the failing step: every particle, inside the domain, at rest
        // but the kicked one, whose kick (given before the step) is kept
        MPI_CHECK(comm.sum(static_cast<std::int64_t>(o.owned)) == 432);
        MPI_CHECK(o.finite);
        MPI_CHECK(o.at_rest);
        MPI_CHECK(o.kicked_kept);
        // and that state is on disk, readable, with every particle
        MPI_REQUIRE(std::filesystem::exists(o.lastgood));
        Particles p;
        RunState st;
        readCheckpoint(o.lastgood, p, st, comm, 2);
        MPI_CHECK(comm.sum(static_cast<std::int64_t>(p.n_owned)) == 432);
        MPI_CHECK(st.step == 2);
    }
}
