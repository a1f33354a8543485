// SPDX-License-Identifier: BSD-3-Clause
// The wall stage skips the neighbour loop of wall particles whose neighbour cells hold walls
// only ("dry" walls): their state must be exactly the empty-sum state, and every other wall
// must equal the Adami sum taken over all particles by brute force.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include <catch2/catch.hpp>

#include <cmath>
#include <string>

using namespace amalgam;

TEST_CASE("dry walls skip their neighbour loop and keep the empty-sum state; wet walls are the brute-force sums",
          "[fluid]") {
    // a 2D tank twice as long as its water: most of the wall is dry
    const std::string deck = R"(
domain: {dim: 2, lower: [-0.1, -0.1], upper: [2.1, 0.6]}
gravity: [0, -9.81]
materials: {water: {rest_density: 1000, sound_speed: 20}}
bodies:
  - {name: water, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [0.5, 0.3]}}, hydrostatic: true, surface: 0.3}
  - name: tank
    kind: boundary
    material: water
    shape: {difference: [{box: {lower: [-0.08, -0.08], upper: [2.08, 0.5]}}, {box: {lower: [0, 0], upper: [2.0, 0.55]}}]}
sph: {dx: 0.02, h_factor: 2.0, kernel: wendland_c2}
time: {end: 0.01, output_interval: 0}
output: {dir: dry_walls_out}
)";
    Communicator comm;
    Simulation sim(loadDeckFromString(deck, "dry_walls.yaml"), comm);
    sim.initialize();
    sim.step(); // the fluid moves a little: walls take the state of a step
    Particles& p = sim.particles();
    const FluidParams& F = sim.fluidParams();
    sim.rebuildNeighbors();
    sim.computeWalls();
    const real dx = real(0.02), vol = dx * dx;
    std::size_t dry = 0, wet = 0;
    double worst = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] != kBoundary) continue;
        const FluidView V{p.x.data(),  p.y.data(),   p.z.data(),  p.vx.data(),       p.vy.data(),
                          p.vz.data(), p.rho.data(), p.p.data(),  p.m.data(),        p.kind.data(),
                          p.material.data(), p.wvx.data(), p.wvy.data(), p.wvz.data()};
        WallAccum acc;
        bool any = false;
        for (std::size_t j = 0; j < p.n_owned; ++j) {
            if (j == i) continue;
            const Vec3 xij{p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
            const real r2 = norm2(xij);
            if (r2 >= F.support2) continue;
            any = any || p.kind[j] != kBoundary;
            wallPair(F, V, static_cast<std::uint32_t>(j), xij, r2, acc);
        }
        const WallState s = wallFinish(F, acc, Vec3{p.vx[i], p.vy[i], p.vz[i]}, Vec3{0, 0, 0}, p.material[i]);
        if (!any) {
            ++dry;
            // exactly the empty-sum state
            CHECK(p.p[i] == s.p);
            CHECK(p.rho[i] == s.rho);
            CHECK(p.m[i] == s.rho * vol);
            CHECK(p.wvx[i] == s.v_noslip.x);
            CHECK(p.wvy[i] == s.v_noslip.y);
        } else {
            ++wet;
            const double scale = std::max(1.0, std::abs(double(s.p)));
            worst = std::max(worst, std::abs(double(p.p[i]) - s.p) / scale);
        }
    }
    INFO(dry << " dry and " << wet << " wet wall particles; worst relative pressure difference " << worst);
    CHECK(dry > wet); // the scene exercises the skip
    CHECK(wet > 50);
    CHECK(worst <= (AMALGAM_DOUBLE_PRECISION ? 1e-12 : 1e-5));
}
