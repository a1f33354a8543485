// Coulomb friction of solids against walls (deck materials.<name>.solid.wall_friction_angle; not
// in the paper: a boundary condition for rough floors). The bound itself (wallFriction) against
// hand values, and a one-layer sheet of dry sand sliding on a floor: with the artificial
// viscosity off, the only tangential force is the friction, so the sheet must stop after the
// sliding-block distance v0^2 / (2 tan(theta) g).
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include "precision.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>

using namespace amalgam;

TEST_CASE("wallFriction: Coulomb bound against the slip, stick below it, the wall stress counts", "[solid][unit]") {
    const Vec3 push{0, 10, 0}; // the walls push up with 10 m/s^2
    const Vec3 none{0, 0, 0};
    const real dt = real(0.01), mu = real(0.5);
    SECTION("sliding: the full bound mu |push| against the tangential velocity") {
        const Vec3 f = wallFriction(mu, push, none, Vec3{0, 1, 0}, Vec3{2, -0.3, 0}, dt);
        CHECK(f.x == Approx(-5.0));
        CHECK(f.y == 0.0); // the normal direction is left to the pressure terms
        CHECK(f.z == 0.0);
    }
    SECTION("the tangential direction is that of the velocity at the next half step, in 3D too") {
        // v_half + dt a = (0.3, 0, 0.4) + 0.01 (0, 0, 10) = (0.3, 0, 0.5)
        const Vec3 f = wallFriction(mu, push, none, Vec3{0, 0, 10}, Vec3{0.3, 0, 0.4}, dt);
        const double t = std::sqrt(0.3 * 0.3 + 0.5 * 0.5);
        CHECK(f.x == Approx(-5.0 * 0.3 / t));
        CHECK(f.z == Approx(-5.0 * 0.5 / t));
    }
    SECTION("stick: a slip the bound can stop within the step is stopped, not reversed") {
        const Vec3 f = wallFriction(mu, push, none, Vec3{1, 0, 0}, Vec3{0.02, 0, 0}, dt);
        // trial = 0.02 + 0.01 * 1 = 0.03 <= 5 * 0.01: the friction cancels it exactly
        CHECK(f.x == Approx(-3.0));
        // in a single build the cancellation leaves a few float ulps of the 0.03 m/s trial
        // velocity (ulp 1.9e-9)
        CHECK(0.02 + dt * (1.0 + f.x) == Approx(0.0).margin(test::tol(1e-15, 1e-8)));
    }
    SECTION("the deviatoric wall traction already there uses up part of the bound") {
        const Vec3 f = wallFriction(mu, push, Vec3{-3, 0, 0}, Vec3{0, 0, 0}, Vec3{2, 0, 0}, dt);
        CHECK(f.x == Approx(-2.0));
        const Vec3 g = wallFriction(mu, push, Vec3{-6, 0, 0}, Vec3{0, 0, 0}, Vec3{2, 0, 0}, dt);
        CHECK(g.x == 0.0);
    }
    SECTION("off: no coefficient, no step, or no wall push") {
        CHECK(wallFriction(real(0), push, none, none, Vec3{1, 0, 0}, dt).x == 0.0);
        CHECK(wallFriction(mu, push, none, none, Vec3{1, 0, 0}, real(0)).x == 0.0);
        CHECK(wallFriction(mu, none, none, none, Vec3{1, 0, 0}, dt).x == 0.0);
    }
    SECTION("a push along a slanted wall: friction acts in the wall plane only") {
        const real s = real(std::sqrt(0.5));
        const Vec3 f = wallFriction(mu, Vec3{s * 10, s * 10, 0}, none, none, Vec3{1, 0, 0}, dt);
        // tangential to the push; in a single build two terms of 3.5 cancel (ulp 2.4e-7)
        CHECK(f.x * s + f.y * s == Approx(0.0).margin(test::tol(1e-12, 1e-6)));
        CHECK(std::sqrt(f.x * f.x + f.y * f.y) == Approx(5.0));
    }
}

namespace {

// one layer of dry sand (dx = 5 mm, 20 particles) sliding at v0 = 0.5 m/s on a floor 3 layers thick
std::string sheetDeck(double angle, const std::string& out) {
    return R"(
domain: {dim: 2, lower: [-0.25, -0.05], upper: [0.65, 0.1]}
gravity: [0, -9.81]
materials:
  sand: {rest_density: 2200, solid: {preset: dry_sand_30, tension_cracking: true, wall_friction_angle: )" +
           std::to_string(angle) + R"(}}
bodies:
  - {name: sheet, kind: solid, material: sand, velocity: [0.5, 0], shape: {box: {lower: [0, 0], upper: [0.1, 0.005]}}}
  - {name: floor, kind: boundary, material: sand, shape: {box: {lower: [-0.2, -0.015], upper: [0.6, 0]}}}
sph: {dx: 0.005, h_factor: 1.3, artificial_viscosity: {alpha: 0.0, beta: 0.0}, density_diffusion: {delta: 0.0}}
time: {end: 0.3, output_interval: 0}
output: {dir: )" + out + R"(}
)";
}

} // namespace

TEST_CASE("a sand sheet sliding on a rough floor stops after v0^2 / (2 tan(theta) g)", "[solid][unit]") {
    Communicator comm;
    const std::string out = (std::filesystem::path(AMALGAM_BINARY_DIR) / "tests" / "wall_friction_out").string();
    for (const double angle : {20.0, 30.0, 40.0}) {
        INFO("wall_friction_angle = " << angle);
        Simulation sim(loadDeckFromString(sheetDeck(angle, out), "sheet.yaml"), comm);
        sim.initialize();
        sim.advance(0.3); // the slowest (20 deg) stops after v0 / (mu g) = 0.14 s
        const Particles& p = sim.particles();
        double sx = 0, vmax = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < p.n_owned; ++i) {
            if (p.kind[i] != kSolid) continue;
            sx += p.x[i];
            vmax = std::max({vmax, std::abs(double(p.vx[i])), std::abs(double(p.vy[i]))});
            ++n;
        }
        REQUIRE(n == 20);
        const double travelled = sx / double(n) - 0.05; // the sheet's centre starts at x = 0.05
        const double expected = 0.5 * 0.5 / (2 * std::tan(angle * M_PI / 180) * 9.81);
        // measured +0.6 %, +0.2 %, -0.5 % (20, 30, 40 deg): the first bounce on the floor
        // changes the push for a few steps
        CHECK(travelled == Approx(expected).epsilon(0.02));
        CHECK(vmax < 2e-3); // at rest (stick), not creeping
    }
}
