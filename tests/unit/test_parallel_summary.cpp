// SPDX-License-Identifier: BSD-3-Clause
// The run summary's step times: the all-steps mean and the "late" mean over the second half
// of the steps (past the start-up) are consistent with each other on a short run.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include <catch2/catch.hpp>

#include <string>

using namespace amalgam;

TEST_CASE("the late step time covers the second half of the steps", "[core]") {
    const std::string deck = R"(
domain: {dim: 2, lower: [-0.1, -0.1], upper: [1.1, 0.6]}
gravity: [0, -9.81]
materials: {water: {rest_density: 1000, sound_speed: 20}}
bodies:
  - {name: water, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [0.3, 0.3]}}, hydrostatic: true, surface: 0.3}
  - name: tank
    kind: boundary
    material: water
    shape: {difference: [{box: {lower: [-0.08, -0.08], upper: [1.08, 0.5]}}, {box: {lower: [0, 0], upper: [1.0, 0.55]}}]}
sph: {dx: 0.02, h_factor: 2.0, kernel: wendland_c2}
time: {end: 1.0, output_interval: 0}
output: {dir: parallel_summary_out}
)";
    Communicator comm;
    Simulation sim(loadDeckFromString(deck, "parallel_summary.yaml"), comm);
    sim.initialize();
    const ParallelSummary none = sim.parallelSummary();
    CHECK(none.step_seconds == 0);
    CHECK(none.late_step_seconds == 0);
    const int steps = 9; // odd: the late half is steps 5..9 (five steps)
    for (int k = 0; k < steps; ++k) sim.step();
    const ParallelSummary ps = sim.parallelSummary();
    REQUIRE(ps.step_seconds > 0);
    REQUIRE(ps.late_step_seconds > 0);
    // one rank: the late total is a part of the whole total
    const double total = ps.step_seconds * steps, late_total = ps.late_step_seconds * (steps - steps / 2);
    CHECK(late_total <= total * (1 + 1e-12));
    CHECK(late_total > 0);
}
