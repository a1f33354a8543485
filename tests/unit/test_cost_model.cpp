// SPDX-License-Identifier: BSD-3-Clause
// The per-kind cost fit of the load balance (include/amalgam/comm/cost_model.hpp): known
// per-particle costs come back from exact per-rank times; degenerate data keep the prior.
#include <amalgam/comm/cost_model.hpp>

#include <catch2/catch.hpp>

using namespace amalgam;

namespace {
using Counts = std::array<double, kCostKinds>;
double timeOf(const Counts& n, const Counts& c) {
    double t = 0;
    for (int k = 0; k < kCostKinds; ++k) t += n[static_cast<std::size_t>(k)] * c[static_cast<std::size_t>(k)];
    return t;
}
} // namespace

TEST_CASE("Cost fit recovers per-kind work from per-rank times", "[core]") {
    // fluid 5 us, walls 2.2 us per particle per step: the walls weigh 0.44
    const Counts cost{5e-6, 2.2e-6, 0, 0};
    const Counts ranks[] = {{1000, 30000, 0, 0}, {40000, 8000, 0, 0}, {25000, 15000, 0, 0}, {30000, 12000, 0, 0}};
    CostSums s;
    for (const Counts& n : ranks) s.add(n, timeOf(n, cost));
    const CostFit f = fitKindCosts(s, {1.0, 0.15, 1.0, 1.0}, /*ridge=*/0.0);
    REQUIRE(f.ok);
    CHECK(f.weight[0] == Approx(1.0));
    CHECK(f.weight[1] == Approx(0.44).epsilon(1e-9));
    CHECK(f.seconds[0] == Approx(5e-6).epsilon(1e-9));
    // kinds absent everywhere keep their prior weight
    CHECK(f.weight[2] == 1.0);
    CHECK(f.weight[3] == 1.0);
    // the default ridge moves the answer only slightly towards the prior (0.15)
    const CostFit g = fitKindCosts(s, {1.0, 0.15, 1.0, 1.0});
    REQUIRE(g.ok);
    CHECK(g.weight[1] == Approx(0.44).epsilon(0.05));
    CHECK(g.weight[1] < 0.44);
}

TEST_CASE("Cost fit with two ranks of one mix, or no time, keeps to the prior", "[core]") {
    // every rank has the same mix: only the total cost per mean particle is determined, the
    // ridge makes the split the prior's
    CostSums s;
    const Counts n{20000, 10000, 0, 0};
    const Counts prior{1.0, 0.25, 1.0, 1.0};
    const double t = 0.1;
    s.add(n, t);
    s.add(n, t);
    const CostFit f = fitKindCosts(s, prior);
    REQUIRE(f.ok);
    CHECK(f.weight[1] == Approx(0.25).epsilon(1e-6));
    // the fitted seconds reproduce the measured time
    CHECK(timeOf(n, f.seconds) == Approx(t).epsilon(1e-3));
    CostSums none;
    none.add(n, 0.0);
    CHECK_FALSE(fitKindCosts(none, prior).ok);
    CostSums empty;
    CHECK_FALSE(fitKindCosts(empty, prior).ok);
}

TEST_CASE("Cost fit clips absurd weights and refuses a non-positive fluid cost", "[core]") {
    // walls seem to cost 1000 times a fluid particle: clipped to 100
    const Counts cost{1e-7, 1e-4, 0, 0};
    CostSums s;
    for (const Counts& n : {Counts{1000, 10, 0, 0}, Counts{10, 1000, 0, 0}}) s.add(n, timeOf(n, cost));
    const CostFit f = fitKindCosts(s, {1.0, 0.15, 1.0, 1.0}, 0.0);
    REQUIRE(f.ok);
    CHECK(f.weight[1] == 1e2);
    // times that fall as fluid grows: a negative fluid cost, no fit
    CostSums bad;
    bad.add({1000, 100, 0, 0}, 0.01);
    bad.add({100, 100, 0, 0}, 0.1);
    CHECK_FALSE(fitKindCosts(bad, {1.0, 0.15, 1.0, 1.0}, 0.0).ok);
}
