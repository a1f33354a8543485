// SPDX-License-Identifier: BSD-3-Clause
// The run summary's step times: the log behind the "late" mean (the second half of the steps,
// past the start-up) against sums worked by hand, before and after its blocks merge; and the
// all-steps and late means of a short run consistent with each other; the rank report's rows
// (particles by kind, fluid pairs) against a brute-force count.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>
#include <amalgam/solver/step_time_log.hpp>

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

TEST_CASE("the step time log's late window is the second half of the steps", "[core]") {
    // step k takes k seconds, so a window's sum names the steps in it
    StepTimeLog none;
    CHECK(none.late().steps == 0);
    CHECK(none.late().seconds == 0);
    StepTimeLog log;
    for (int k = 1; k <= 9; ++k) log.add(k);
    // no merging: steps 5 ... 9 (nine blocks, the late half from block 4 on)
    CHECK(log.late().steps == 5);
    CHECK(log.late().seconds == 35);
    log.add(10);
    CHECK(log.late().steps == 5); // steps 6 ... 10
    CHECK(log.late().seconds == 40);
    // at most 4 blocks: after step 4 the blocks [1][2][3][4] merge to [3][7] (stride 2); after
    // step 8, [3][7][11][15] to [10][26] (stride 4); step 9 opens a block: [10][26][9]
    StepTimeLog small(4);
    for (int k = 1; k <= 9; ++k) {
        small.add(k);
        if (k == 4) CHECK(small.stride() == 2);
    }
    CHECK(small.stride() == 4);
    CHECK(small.blocks() == 3);
    CHECK(small.late().steps == 5); // steps 5 ... 9, still exact here
    CHECK(small.late().seconds == 35);
    for (int k = 10; k <= 12; ++k) small.add(k); // [10][26][42]: the late window is steps 5 ... 12
    CHECK(small.late().steps == 8);
    CHECK(small.late().seconds == 5 + 6 + 7 + 8 + 9 + 10 + 11 + 12);
    // bounded: a long run keeps at most 4 blocks
    for (int k = 13; k <= 1000; ++k) small.add(k);
    CHECK(small.blocks() <= 4);
    const StepTimeLog::Window w = small.late();
    CHECK(w.steps >= 1000 / 2 - small.stride()); // within a block of the second half
    CHECK(w.steps <= 1000 / 2 + small.stride());
    // the window is a contiguous tail: its sum is that of steps 1001 - w.steps ... 1000
    const long first = 1001 - w.steps;
    CHECK(w.seconds == Approx(0.5 * double(first + 1000) * double(w.steps)).epsilon(1e-15));
}

TEST_CASE("the rank report counts the fluid pairs within the support as a brute-force count does", "[core]") {
    Communicator comm;
    Simulation sim(loadDeckFromString(unittest::pool("0.08", "off"), "rank_rows.yaml"), comm);
    sim.initialize();
    for (int k = 0; k < 5; ++k) sim.step();
    const std::vector<RankRow> rows = sim.rankRows();
    REQUIRE(rows.size() == 1);
    const RankRow& r = rows[0];
    // every pair of a fluid particle with any other particle closer than the support (one
    // rank, no periodic axes: no ghosts), by brute force
    const Particles& p = sim.particles();
    const double support2 = double(sim.fluidParams().support2);
    double pairs = 0, fluid = 0, wall = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] == kBoundary) wall += 1;
        if (p.kind[i] != kFluid) continue;
        fluid += 1;
        for (std::size_t j = 0; j < p.n_owned; ++j) {
            if (j == i) continue;
            const double dx = double(p.x[i] - p.x[j]), dy = double(p.y[i] - p.y[j]), dz = double(p.z[i] - p.z[j]);
            if (real(dx * dx + dy * dy + dz * dz) < real(support2)) pairs += 1;
        }
    }
    CHECK(r.fluid == fluid);
    CHECK(r.wall == wall);
    CHECK(r.solid == 0);
    CHECK(r.ghosts == 0);
    REQUIRE(pairs > 0);
    CHECK(r.pairs == pairs);
    // a fluid particle of a 2D pool at h = 2 dx has about pi (4 dx)^2 / dx^2 - 1 = 49 neighbours
    CHECK(pairs / fluid > 25);
    CHECK(pairs / fluid < 50);
    CHECK(r.compute > 0);
    CHECK(r.forces > 0);
    CHECK(r.forces <= r.compute);
}
