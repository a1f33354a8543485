// SPDX-License-Identifier: BSD-3-Clause
// checks.thin_walls: a wall next to the initial fluid thinner than the kernel support needs is
// found before the first step (error mode stops the run; warn lets it go on); walls of a full
// support pass. And the deck key of the GPU's host backups, checks.gpu_backup_interval.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/solver/simulation.hpp>

#include "pool_deck.hpp"

#include <catch2/catch.hpp>

#include <string>

using namespace amalgam;
using amalgam::unittest::pool;

namespace {
Config load(const std::string& text) { return loadDeckFromString(text, "thin_walls.yaml"); }
} // namespace

TEST_CASE("walls thinner than the kernel support stop the run before the first step (checks.thin_walls)",
          "[stability]") {
    Communicator comm;
    {
        // one layer (0.02 m): water would leak through
        Simulation sim(load(pool("0.02", "error")), comm);
        CHECK_THROWS_AS(sim.initialize(), InstabilityError);
    }
    {
        // the same in warn mode: the run starts
        Simulation sim(load(pool("0.02", "warn")), comm);
        CHECK_NOTHROW(sim.initialize());
    }
    {
        // four layers (0.08 m, one support): no complaint even in error mode
        Simulation sim(load(pool("0.08", "error")), comm);
        CHECK_NOTHROW(sim.initialize());
        CHECK_NOTHROW(sim.step());
    }
}

TEST_CASE("checks.gpu_backup_interval: a whole number of steps, 200 by default", "[deck]") {
    CHECK(load(pool("0.08", "warn")).checks.gpu_backup_interval == 200);
    const Config c = loadDeckFromString(pool("0.08", "warn"), "b.yaml", {"checks.gpu_backup_interval=25"});
    CHECK(c.checks.gpu_backup_interval == 25);
    CHECK(load(c.resolved_yaml).checks.gpu_backup_interval == 25);
    CHECK_THROWS_AS(loadDeckFromString(pool("0.08", "warn"), "b.yaml", {"checks.gpu_backup_interval=-1"}), DeckError);
    CHECK_THROWS_AS(loadDeckFromString(pool("0.08", "warn"), "b.yaml", {"checks.gpu_backup_interval=2.5"}), DeckError);
}

TEST_CASE("checks.thin_walls accepts warn, error and off and nothing else", "[deck]") {
    CHECK(load(pool("0.08", "off")).checks.thin_walls == ChecksConfig::ThinWalls::Off);
    CHECK(load(pool("0.08", "warn")).checks.thin_walls == ChecksConfig::ThinWalls::Warn);
    const Config c = load(pool("0.08", "error"));
    CHECK(c.checks.thin_walls == ChecksConfig::ThinWalls::Error);
    CHECK(c.resolved_yaml.find("thin_walls: error") != std::string::npos);
    CHECK(load(c.resolved_yaml).checks.thin_walls == ChecksConfig::ThinWalls::Error);
    try {
        load(pool("0.08", "loud"));
        FAIL("a bad value was accepted");
    } catch (const DeckError& e) {
        const std::string m = e.what();
        CHECK(m.find("thin_walls") != std::string::npos);
        CHECK(m.find("warn") != std::string::npos);
    }
}
