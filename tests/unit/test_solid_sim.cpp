// The solid module inside whole runs (Simulation): a fluid-only deck pays nothing, fixed solids
// stay put, the acoustic step follows the P-wave speed, checkpoints carry every solid field
// (bitwise restart), the viewing output writes the stress as an XDMF Tensor6.
#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/deck.hpp>
#include <amalgam/io/output_layout.hpp>
#include <amalgam/solver/simulation.hpp>

#include "precision.hpp"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace amalgam;
namespace fs = std::filesystem;

namespace {

std::string tmpDir(const std::string& name) {
    const fs::path d = fs::path(AMALGAM_BINARY_DIR) / "tests" / "solid_tmp" / name;
    fs::remove_all(d);
    return d.string();
}

Config deck(const std::string& rel, const std::string& out, std::vector<std::string> ov = {}) {
    ov.push_back("output.dir=" + tmpDir(out));
    return loadDeckFile(std::string(AMALGAM_SOURCE_DIR) + "/inputs/" + rel, ov);
}

void sortById(Particles& p) {
    std::vector<std::size_t> perm(p.n_owned);
    for (std::size_t k = 0; k < perm.size(); ++k) perm[k] = k;
    std::sort(perm.begin(), perm.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    p.permute(perm);
}

bool hasField(Particles& p, const std::string& name) {
    for (auto& f : p.realFields())
        if (name == f.name) return true;
    for (auto& f : p.intFields())
        if (name == f.name) return true;
    return false;
}

} // namespace

TEST_CASE("a fluid-only deck allocates no solid field and runs no solid stage", "[solid][sim]") {
    Communicator comm;
    Config cfg = deck("01_dambreak_2d/dambreak_2d.yaml", "fluid_only", {"sph.dx=0.05"});
    Simulation sim(cfg, comm);
    sim.initialize();
    sim.advance(0.01);
    Particles& p = sim.particles();
    CHECK_FALSE(p.solid_enabled);
    CHECK_FALSE(sim.solidStages().enabled());
    for (const char* f : {"sxx", "dsxx", "rxx", "bxx", "eps_p", "yielded"}) {
        INFO(f);
        CHECK_FALSE(hasField(p, f));
    }
    CHECK(p.sxx.empty());
    CHECK(p.dszz.empty());
    CHECK(p.rxx.empty());
    CHECK(p.bzz.empty());
    CHECK(p.eps_p.empty());
    CHECK(p.yielded.empty());
    // the fields that travel (checkpoint, migration, halo) are the core ones only
    Particles core;
    CHECK(p.realFields().size() == core.coreRealFields().size());
    CHECK(p.intFields().size() == core.intFields().size());
    // no fluid-only stage names the solid ghost group (also a static_assert in simulation.hpp)
    CHECK((kIndexGhostReads & kGroupStress) == 0);
    CHECK((kDensityGhostReads & kGroupStress) == 0);
    CHECK((kWallGhostReads & kGroupStress) == 0);
    CHECK((kForceGhostReads & kGroupStress) == 0);
    CHECK(sim.timings().solid == 0.0);
    // a solid deck allocates them (and the solid ghost group is in its force reads)
    Config sc = deck("11_rotating_square_2d/rotating_square_2d.yaml", "solid_fields");
    Simulation ss(sc, comm);
    ss.initialize();
    CHECK(ss.particles().solid_enabled);
    CHECK(ss.particles().sxx.size() == ss.particles().size());
    CHECK(hasField(ss.particles(), "bxx"));
    CHECK((kSolidForceGhostReads & kGroupStress) != 0);
}

TEST_CASE("fixed solids never move and carry stress; solids move; dt follows c_P", "[solid][sim]") {
    Communicator comm;
    Config cfg = deck("10_oscillating_plate_2d/oscillating_plate_2d.yaml", "plate_fixed");
    Simulation sim(cfg, comm);
    sim.initialize();
    // first step: acoustic limit with the P-wave speed sqrt((K + 4G/3)/rho0) > c0 = sqrt(K/rho0)
    const double E = 2e6, nu = 0.3975, K = E / (3 * (1 - 2 * nu)), G = E / (2 * (1 + nu));
    const double cP = std::sqrt((K + 4 * G / 3) / 1000);
    const double h = cfg.sph.h_factor * cfg.sph.dx;
    // dt is a few float operations on the deck's constants in a single build (~16 ulps)
    CHECK(sim.state().dt == Approx(cfg.time.cfl_acoustic * h / cP).epsilon(test::tol(1e-12, 1e-6)));
    CHECK(sim.dtLimiter() == "acoustic");
    Particles& p = sim.particles();
    sortById(p);
    std::vector<double> x0(p.x.begin(), p.x.begin() + static_cast<long>(p.n_owned));
    std::vector<double> y0(p.y.begin(), p.y.begin() + static_cast<long>(p.n_owned));
    std::vector<std::int32_t> kind(p.kind.begin(), p.kind.begin() + static_cast<long>(p.n_owned));
    std::size_t n_fixed = 0;
    for (auto k : kind) n_fixed += k == kFixedSolid ? 1 : 0;
    REQUIRE(n_fixed == 6 * 11); // the clamp: 6 columns of the plate's 11 rows
    sim.advance(0.01);
    sortById(p);
    double moved = 0, s_fixed = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (kind[i] == kFixedSolid) {
            REQUIRE(p.x[i] == x0[i]);
            REQUIRE(p.y[i] == y0[i]);
            REQUIRE(p.vx[i] == 0.0);
            REQUIRE(p.vy[i] == 0.0);
            REQUIRE(p.ax[i] == 0.0);
            s_fixed = std::max(s_fixed, std::abs(double(p.sxx[i])) + std::abs(double(p.sxy[i])));
        } else {
            moved = std::max(moved, std::abs(p.y[i] - y0[i]));
        }
    }
    CHECK(moved > 2e-4);   // the plate sags under gravity (free fall: g t^2 / 2 = 4.9e-4 m)
    CHECK(s_fixed > 100);  // and the clamp carries its bending stress
}

TEST_CASE("a solid run restarted from its checkpoint ends bitwise identical", "[solid][sim][restart]") {
    Communicator comm;
    // sand on a floor: plasticity, both return mappings, walls, eps_p and yielded in play; with
    // wall friction too (it reads the step's half-kick velocity, made from the checkpoint's v, a)
    const std::vector<std::string> ov = {"sph.dx=0.02", "time.end=0.1", "materials.soil.solid.wall_friction_angle=25"};
    Config cfg = deck("14_landslide_2d/landslide_2d.yaml", "restart_a", ov);
    const std::string ckpt = tmpDir("restart_ckpt") + ".h5";
    fs::create_directories(fs::path(ckpt).parent_path());
    Simulation a(cfg, comm);
    a.initialize();
    a.advance(0.03);
    a.writeCheckpoint(ckpt);
    a.advance(0.06);
    Simulation b(cfg, comm);
    b.restart(ckpt);
    b.advance(0.06);
    CHECK(a.state().step == b.state().step);
    CHECK(a.state().time == b.state().time);
    Particles &pa = a.particles(), &pb = b.particles();
    REQUIRE(pa.n_owned == pb.n_owned);
    sortById(pa);
    sortById(pb);
    auto fa = pa.realFields(), fb = pb.realFields();
    REQUIRE(fa.size() == fb.size());
    double eps_max = 0;
    std::size_t yielded = 0;
    for (std::size_t i = 0; i < pa.n_owned; ++i) {
        eps_max = std::max(eps_max, double(pa.eps_p[i]));
        yielded += pa.yielded[i] ? 1 : 0;
    }
    CHECK(eps_max > 0); // the bank is failing: the comparison covers plastic states
    CHECK(yielded > 0);
    for (std::size_t k = 0; k < fa.size(); ++k) {
        INFO("field " << fa[k].name);
        CHECK(std::memcmp(fa[k].data->data(), fb[k].data->data(), pa.n_owned * sizeof(real)) == 0);
    }
    CHECK(std::memcmp(pa.yielded.data(), pb.yielded.data(), pa.n_owned * sizeof(std::int32_t)) == 0);
}

TEST_CASE("solid output fields: stress as N x 6 Tensor6, eps_p, yielded; refused without a solid", "[solid][sim][io]") {
    Config cfg = deck("11_rotating_square_2d/rotating_square_2d.yaml", "output_fields",
                      {"output.fields=[stress, eps_p, yielded, p]"});
    const OutputLayout L = makeOutputLayout(cfg);
    REQUIRE(L.datasets.size() == 5);
    CHECK(L.datasets[1].name == "stress");
    CHECK(L.datasets[1].components == 6);
    CHECK(L.datasets[1].xdmf_type == "Tensor6");
    CHECK(L.datasets[1].sources == std::vector<std::string>{"sxx", "sxy", "sxz", "syy", "syz", "szz"});
    CHECK(L.datasets[1].unit == "Pa");
    CHECK(L.datasets[2].name == "eps_p");
    CHECK(L.datasets[2].xdmf_type == "Scalar");
    CHECK(L.datasets[3].name == "yielded");
    CHECK(L.datasets[3].number == NumberType::Int);
    // a run writes them; the XDMF names the tensor with its 6 components
    Communicator comm;
    Simulation sim(cfg, comm);
    sim.initialize();
    sim.writeOutput();
    const fs::path xmf = fs::path(cfg.output.dir) / "particles_000000.xmf";
    REQUIRE(fs::exists(xmf));
    std::ifstream f(xmf);
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string text = ss.str();
    CHECK(text.find("Name=\"stress\" AttributeType=\"Tensor6\"") != std::string::npos);
    CHECK(text.find("Dimensions=\"" + std::to_string(sim.particles().n_owned) + " 6\"") != std::string::npos);
    // a fluid-only deck may not ask for them
    try {
        deck("01_dambreak_2d/dambreak_2d.yaml", "no_solid", {"output.fields=[v, stress]"});
        FAIL("expected a DeckError");
    } catch (const DeckError& e) {
        CHECK(e.message == "output.fields[1]: 'stress' is a field of solids, and no material has a 'solid' section");
    }
}

TEST_CASE("the solid decks load and their materials are solids", "[solid][sim][deck]") {
    for (const char* d : {"10_oscillating_plate_2d/oscillating_plate_2d.yaml", "11_rotating_square_2d/rotating_square_2d.yaml",
                          "12_jelly_drop_3d/jelly_drop_3d.yaml", "13_sand_column_3d/sand_column_a09.yaml",
                          "13_sand_column_3d/sand_column_a09_no_tension_cracking.yaml",
                          "13_sand_column_3d/sand_column_a20.yaml",
                          "13_sand_column_3d/sand_column_a20_no_tension_cracking.yaml", "14_landslide_2d/landslide_2d.yaml",
                          "15_wet_sand_column_3d/wet_sand_column_a20.yaml"}) {
        INFO(d);
        const Config c = deck(d, "decks");
        CHECK(configHasSolids(c));
        bool any_solid_body = false;
        for (const auto& b : c.bodies) any_solid_body = any_solid_body || b.kind == BodyKind::Solid;
        CHECK(any_solid_body);
    }
    // the angle of the sand columns is set with --set (documented in the deck)
    const Config c = deck("13_sand_column_3d/sand_column_a09.yaml", "decks", {"materials.sand.solid.friction_angle=20"});
    CHECK(c.materials[0].solid.friction_angle == Approx(20));
    CHECK(c.materials[0].solid.tension_cracking);
    CHECK_FALSE(deck("13_sand_column_3d/sand_column_a09_no_tension_cracking.yaml", "decks").materials[0].solid.tension_cracking);
}

TEST_CASE("a nearly incompressible spinning square (nu = 0.499) runs stably with the P-wave step", "[solid][sim][stability]") {
    Communicator comm;
    Config cfg = deck("11_rotating_square_2d/rotating_square_2d.yaml", "stiff",
                      {"materials.jelly.solid.poisson_ratio=0.499", "materials.jelly.solid.youngs_modulus=1.0e6"});
    Simulation sim(cfg, comm);
    sim.initialize();
    Particles& p = sim.particles();
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        p.vx[i] = -5 * p.y[i];
        p.vy[i] = 5 * p.x[i];
    }
    sim.refresh();
    // c_P = sqrt((K + 4G/3)/rho0): K = E / (3 (1 - 2 nu)) = 1.67e8 Pa -> c_P = 409 m/s
    const double E = 1e6, nu = 0.499, K = E / (3 * (1 - 2 * nu)), G = E / (2 * (1 + nu));
    const double cP = std::sqrt((K + 4 * G / 3) / 1000), h = cfg.sph.h_factor * cfg.sph.dx;
    CHECK(sim.state().dt <= cfg.time.cfl_acoustic * h / cP * (1 + 1e-12));
    sim.advance(0.05); // a quarter radian, ~2000 steps
    double Lz = 0, I = 0, drho = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        Lz += p.m[i] * (p.x[i] * p.vy[i] - p.y[i] * p.vx[i]);
        I += p.m[i] * (p.x[i] * p.x[i] + p.y[i] * p.y[i]);
        drho = std::max(drho, static_cast<double>(std::abs(p.rho[i] / 1000 - 1)));
    }
    CHECK(Lz / I == Approx(5.0).epsilon(0.01)); // still a rigid spin
    // volumetric strain stays at the acoustic noise of the start (the spin is switched on at
    // once): |rho/rho0 - 1| = |p| / K ~ 2e-4, i.e. pressures of ~ 35 kPa against K = 1.7e8 Pa
    CHECK(drho < 1e-3);
}
