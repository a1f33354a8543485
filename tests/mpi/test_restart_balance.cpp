// Restart across rank counts, rebalancing of a moving load, and the deck keys of the
// decomposition.
#include "mpi_test_util.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/solver/simulation.hpp>

#include <chrono>
#include <thread>

using namespace amalgam;
using namespace amalgam::mpitest;

namespace {
// A 36 x 12 block of fluid, no gravity, no walls, moving at 5 m/s from the left end of a 3.5 m
// long domain towards the right end: a rigid translation.
const std::string kMovingBlock = R"(
domain: {dim: 2, lower: [0, 0], upper: [3.5, 0.48]}
materials: {water: {rest_density: 1000, sound_speed: 50}}
bodies:
  - {name: block, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [1.44, 0.48]}}, velocity: [5, 0]}
sph: {dx: 0.04, density: continuity}
time: {end: 1}
)";
} // namespace

TEST_CASE("a checkpoint written on all ranks restarts on 1, 2, ... ranks and matches the straight run",
          "[mpi][io]") {
    const Config cfg = loadCase("01_dambreak_2d/dambreak_2d.yaml", "restart_ranks", {"sph.dx=0.05"});
    const double t_mid = 0.06, t_end = 0.12;
    const std::string path = cfg.output.dir + "/mid_checkpoint.h5";
    Snapshot straight;
    {
        Communicator comm;
        Simulation sim(cfg, comm);
        sim.initialize();
        sim.advance(t_mid);
        sim.writeCheckpoint(path);
        sim.advance(t_end);
        straight = gather(sim.particles());
    }
    Communicator world;
    for (int k = 1; k <= world.size(); ++k) {
        // ranks [0, k) restart the checkpoint on a communicator of k ranks; the others wait
        auto sub = world.split(world.rank() < k ? 0 : 1);
        Particles none;
        Snapshot restarted;
        long step = 0;
        if (world.rank() < k) {
            Simulation sim(cfg, *sub);
            sim.restart(path);
            sim.advance(t_end);
            step = sim.state().step;
            sleepingBarrier();
            restarted = gather(sim.particles());
        } else {
            sleepingBarrier();
            restarted = gather(none);
        }
        Diff d;
        if (world.isRoot()) d = compare(straight, restarted);
        INFO("written on " << world.size() << " ranks, restarted on " << k << " (step " << step << "): " << d.text());
        MPI_CHECK(rootSays(d.same_ids || !world.isRoot()));
        // non-periodic: the restart is exact (double checkpoint, same neighbour order)
        MPI_CHECK(rootSays(d.bitwise || !world.isRoot()));
    }
}

TEST_CASE("rebalancing follows a load that moves across the domain", "[mpi][core]") {
    // the moving block is longest in x, so every cut is an x cut and the load moves from one
    // rank's box to the next
    const Config cfg = loadText(kMovingBlock + "parallel: {rebalance_factor: 1.1}\n", "rebalance_block");
    Communicator comm;
    Simulation sim(cfg, comm);
    sim.initialize();
    MPI_REQUIRE(comm.sum(static_cast<std::int64_t>(sim.particles().n_owned)) == 432);
    double worst = sim.domain().imbalance(sim.particles());
    long rebalances_seen = 0;
    bool moved_boxes = false;
    while (sim.state().time < 0.3) {
        const long before = sim.domain().stats().rebalances;
        const Box b = sim.domain().myBox();
        sim.step();
        if (sim.domain().stats().rebalances > before) {
            ++rebalances_seen;
            moved_boxes = moved_boxes || b.lo.x != sim.domain().myBox().lo.x || b.hi.x != sim.domain().myBox().hi.x;
        }
        worst = std::max(worst, sim.domain().imbalance(sim.particles()));
    }
    INFO(comm.size() << " ranks: " << rebalances_seen << " rebalances in " << sim.state().step
                     << " steps, worst max/mean " << worst << " (factor 1.1), block moved 1.5 m");
    MPI_CHECK(comm.sum(static_cast<std::int64_t>(sim.particles().n_owned)) == 432);
    MPI_CHECK(worst <= 1.1);
    if (comm.size() > 1) {
        MPI_CHECK(rebalances_seen >= 2);
        MPI_CHECK(comm.max(static_cast<std::int64_t>(moved_boxes ? 1 : 0)) == 1);
    } else {
        MPI_CHECK(rebalances_seen == 0);
    }
    // the block really translated rigidly: every velocity is still (5, 0)
    bool rigid = true;
    const Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_owned; ++i) rigid = rigid && p.vx[i] == 5 && p.vy[i] == 0;
    MPI_CHECK(rigid);
}

TEST_CASE("deck keys of the decomposition: domain.periodic and parallel.*", "[mpi][deck]") {
    const std::string base = R"(
domain: {dim: 2, lower: [0, 0], upper: [1, 1]}
materials: {water: {sound_speed: 20}}
bodies:
  - {name: f, material: water, shape: {box: {lower: [0, 0], upper: [1, 1]}}}
sph: {dx: 0.025}
time: {end: 1}
)";
    const Config d = loadDeckFromString(base, "base.yaml");
    CHECK(d.parallel.rebalance_factor == Approx(1.1));
    CHECK(d.parallel.wall_cost == Approx(0.15));
    CHECK(d.parallel.measure_cost);
    CHECK((!d.domain.periodic[0] && !d.domain.periodic[1] && !d.domain.periodic[2]));
    const Config c = loadDeckFromString(base, "p.yaml",
                                        {"domain.periodic=[true, false]", "parallel.rebalance_factor=1.25",
                                         "parallel.wall_cost=0.4", "parallel.measure_cost=false"});
    CHECK(c.parallel.wall_cost == Approx(0.4));
    CHECK(!c.parallel.measure_cost);
    CHECK(c.domain.periodic[0]);
    CHECK(!c.domain.periodic[1]);
    CHECK(c.parallel.rebalance_factor == Approx(1.25));
    // the resolved deck carries both and loads back to the same values
    CHECK(c.resolved_yaml.find("periodic: [true, false]") != std::string::npos);
    CHECK(c.resolved_yaml.find("rebalance_factor: 1.25") != std::string::npos);
    const Config back = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    CHECK(back.domain.periodic == c.domain.periodic);
    CHECK(back.parallel.rebalance_factor == c.parallel.rebalance_factor);
    CHECK(back.parallel.wall_cost == c.parallel.wall_cost);
    CHECK(back.parallel.measure_cost == c.parallel.measure_cost);

    auto error = [&](const std::vector<std::string>& o) {
        try {
            loadDeckFromString(base, "e.yaml", o);
        } catch (const DeckError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    CHECK(error({"domain.periodic=[true]"}).find("expected a list of 2 booleans") != std::string::npos);
    CHECK(error({"domain.periodic=[1, 0]"}).find("expected true or false") != std::string::npos);
    CHECK(error({"parallel.rebalance_factor=0.9"}).find("rebalance_factor") != std::string::npos);
    CHECK(error({"parallel.rebalance=1.2"}).find("unknown key 'rebalance'") != std::string::npos);
    CHECK(error({"parallel.wall_cost=0"}).find("wall_cost") != std::string::npos);
    CHECK(error({"parallel.measure_cost=1"}).find("expected true or false") != std::string::npos);
    // a periodic extent the lattice does not tile, and one too short for the halo
    CHECK(error({"domain.periodic=[true, false]", "sph.dx=0.03"}).find("whole multiple of sph.dx") !=
          std::string::npos);
    CHECK(error({"domain.periodic=[true, false]", "domain.upper=[0.1, 1]", "sph.dx=0.025",
                 "bodies[0].shape.box.upper=[0.1, 1]"})
              .find("twice the halo width") != std::string::npos);
}

TEST_CASE("the measured-cost balance fits the same weights on every rank", "[mpi][core]") {
    // the 2D dam break (fluid and walls): after the first fit (step 5) every rank holds the
    // same fitted kind weights, finite and within the clip range, and the run goes on
    const Config cfg = loadCase("01_dambreak_2d/dambreak_2d.yaml", "measured_cost", {"sph.dx=0.02"});
    REQUIRE(cfg.parallel.measure_cost);
    Communicator comm;
    Simulation sim(cfg, comm);
    sim.initialize();
    const std::array<double, 4> before = sim.domain().options().kind_weight;
    for (int s = 0; s < 8; ++s) sim.step();
    const std::array<double, 4> w = sim.domain().options().kind_weight;
    bool same = true, sane = true;
    for (std::size_t k = 0; k < w.size(); ++k) {
        same = same && comm.max(w[k]) == comm.min(w[k]);
        sane = sane && std::isfinite(w[k]) && w[k] >= 1e-2 && w[k] <= 1e2;
    }
    INFO(comm.size() << " ranks: wall weight " << before[1] << " -> " << w[1]);
    MPI_CHECK(same);
    MPI_CHECK(sane);
    MPI_CHECK(w[0] == 1.0);
    if (comm.size() == 1) MPI_CHECK(w == before); // one rank: nothing to balance, no fit
    MPI_CHECK(comm.sum(static_cast<std::int64_t>(sim.particles().n_owned)) > 0);
}

TEST_CASE("the step-to-step spread: each step's slowest rank, the slowest on average, the mean", "[mpi][core]") {
    const Config cfg = loadText(kMovingBlock, "spread_block");
    Communicator comm;
    Simulation sim(cfg, comm);
    sim.initialize();
    for (int k = 0; k < 20; ++k) sim.step();
    const Simulation::RecentSpread r = sim.recentSpread();
    INFO(comm.size() << " ranks: step max " << r.step_max << ", rank max " << r.rank_max << ", mean " << r.mean);
    MPI_CHECK(r.steps == 20);
    // a mean of maxima is at least the maximum of the means, which is at least the mean
    MPI_CHECK(r.step_max >= r.rank_max * (1 - 1e-12));
    MPI_CHECK(r.rank_max >= r.mean * (1 - 1e-12));
    MPI_CHECK(r.mean > 0);
    // one rank: all three are that rank's mean
    if (comm.size() == 1) {
        MPI_CHECK(std::abs(r.step_max - r.mean) <= 1e-12 * r.mean);
        MPI_CHECK(std::abs(r.rank_max - r.mean) <= 1e-12 * r.mean);
    }
    // every rank holds the same figures (collective)
    MPI_CHECK(comm.max(r.step_max) == r.step_max && comm.max(r.rank_max) == r.rank_max);
}
