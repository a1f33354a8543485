// SPDX-License-Identifier: BSD-3-Clause
// The run summary's step times: the all-steps mean and the "late" mean over the second half
// of the steps (past the start-up) are consistent with each other on a short run.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include "pool_deck.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace amalgam;

TEST_CASE("the late step time covers the second half of the steps", "[core]") {
    Communicator comm;
    Simulation sim(loadDeckFromString(unittest::pool("0.08", "off"), "parallel_summary.yaml"), comm);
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
