// Decomposition invariance of the elastoplastic solid: a failing soil bank on walls (2D) and a
// sand column on a floor (3D) give, particle by particle, bitwise the same state on all ranks
// of the test as on rank 0 alone: stress, its rate, the kernel correction, plastic strain and
// the yield flag included (the snapshot takes every field of the table).
#include "mpi_test_util.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solver/simulation.hpp>

#include <chrono>
#include <thread>

using namespace amalgam;
using namespace amalgam::mpitest;

namespace {


struct SolidRun {
    Snapshot snap;
    long steps{0};
    double migrated{0};
    double overlapped{0}; //!< particle visits run during a ghost refresh (parallel.overlap), all ranks
};

SolidRun runOn(const Config& cfg, double t, bool serial) {
    Communicator world;
    SolidRun r;
    if (!serial) {
        Simulation sim(cfg, world);
        sim.initialize();
        sim.advance(t);
        r.steps = sim.state().step;
        r.migrated = world.sum(sim.domain().stats().particles_migrated);
        r.overlapped = world.sum(double(sim.overlappedVisits()));
        r.snap = gather(sim.particles());
        return r;
    }
    r.snap = runOnRootOnly(cfg, t, &r.steps);
    return r;
}

void checkInvariant(const Config& cfg, double t) {
    std::size_t expect_particles = 0;
    for (std::size_t n : countBodyParticles(cfg)) expect_particles += n;
    const SolidRun par = runOn(cfg, t, false);
    const SolidRun ser = runOn(cfg, t, true);
    Diff d;
    double eps_max = 0;
    if (worldRank() == 0) {
        d = compare(par.snap, ser.snap);
        for (double e : ser.snap.field("eps_p")) eps_max = std::max(eps_max, e);
    }
    INFO(worldSize() << " ranks vs 1: " << par.steps << " steps, " << par.migrated << " particle migrations; "
                     << d.text() << "; max eps_p " << eps_max);
    MPI_REQUIRE(rootSays(par.snap.size() == expect_particles || worldRank() != 0));
    MPI_REQUIRE(rootSays(d.same_ids || worldRank() != 0));
    MPI_CHECK(rootSays(par.steps == ser.steps || worldRank() != 0));
    MPI_CHECK(rootSays(eps_max > 0.01 || worldRank() != 0)); // the comparison covers plastic flow
    MPI_CHECK(rootSays(d.bitwise || worldRank() != 0));
    // the wall, kernel-correction and force passes overlapped their refresh (parallel.overlap):
    // with half the reach the bits above differ (dsyy by 4e5 Pa/s at 2 ranks)
    INFO(par.overlapped << " particle visits during a refresh");
    if (worldSize() > 1) MPI_CHECK(par.overlapped > 0);
}

} // namespace

TEST_CASE("2D soil bank failing on walls: bitwise the same on any number of ranks", "[mpi][solid][invariance]") {
    const Config cfg = loadCase("14_landslide_2d/landslide_2d.yaml", "invariance_landslide_2d", {});
    checkInvariant(cfg, 0.1);
}

TEST_CASE("3D sand column on a floor, from the geostatic start: bitwise the same on any number of ranks",
          "[mpi][solid][invariance]") {
    // the geostatic start (bodies[0].hydrostatic) sets each particle's stress from its depth
    // on whichever rank builds it
    const Config cfg = loadCase("13_sand_column_3d/sand_column_a09.yaml", "invariance_sand_column_3d",
                                {"bodies[0].hydrostatic=true", "bodies[0].surface=0.09", "sph.dx=0.02", "domain.lower=[-0.3, -0.06, -0.3]", "domain.upper=[0.3, 0.12, 0.3]",
                                 "bodies[1].shape={cylinder: {center: [0, -0.06, 0], radius: 0.26, length: 0.06, axis: y}}"});
    checkInvariant(cfg, 0.1);
}
