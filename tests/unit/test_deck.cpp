// SPDX-License-Identifier: BSD-3-Clause
// Input deck: strict reader, error messages with file:line:col, overrides, resolved-deck round
// trip, and the reference deck (inputs/reference.yaml) against the reader's key list.
#include <amalgam/deck/deck.hpp>

#include <catch2/catch.hpp>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

using namespace amalgam;

namespace {

const std::string kRef = std::string(AMALGAM_SOURCE_DIR) + "/inputs/reference.yaml";

// A minimal valid deck. Line numbers matter for the error tests:
//  1 domain / 2 dim / 3 lower / 4 upper / 5 gravity / 6 materials / 7 water / 8 sound_speed /
//  9 bodies / 10 - name / 11 material / 12 shape / 13 box / 14 sph / 15 dx / 16 time / 17 end
const std::string kBase = R"(domain:
  dim: 2
  lower: [0, 0]
  upper: [1, 1]
gravity: [0, -9.81]
materials:
  water:
    sound_speed: 20
bodies:
  - name: column
    material: water
    shape:
      box: {lower: [0, 0], upper: [0.5, 0.5]}
sph:
  dx: 0.02
time:
  end: 0.5
)";

//! kBase with one piece of text replaced (the piece must be there).
std::string with(const std::string& from, const std::string& to, std::string deck = kBase) {
    const auto pos = deck.find(from);
    REQUIRE(pos != std::string::npos);
    deck.replace(pos, from.size(), to);
    return deck;
}

//! Load and return the DeckError (fails the test when the deck loads).
DeckError errorOf(const std::string& text, const std::vector<std::string>& overrides = {}) {
    try {
        loadDeckFromString(text, "deck.yaml", overrides);
    } catch (const DeckError& e) {
        return e;
    }
    FAIL("the deck loaded, but an error was expected");
    throw std::logic_error("unreachable");
}

std::string readText(const std::string& path) {
    std::ifstream in(path);
    REQUIRE(in.good());
    std::ostringstream os;
    os << in.rdbuf();
    return os.str();
}

void requireSameVec(const Vec3& a, const Vec3& b) {
    REQUIRE(a.x == b.x);
    REQUIRE(a.y == b.y);
    REQUIRE(a.z == b.z);
}

void requireSameShape(const Shape& a, const Shape& b) {
    REQUIRE(a.kind == b.kind);
    requireSameVec(a.lower, b.lower);
    requireSameVec(a.upper, b.upper);
    requireSameVec(a.center, b.center);
    REQUIRE(a.radius == b.radius);
    REQUIRE(a.length == b.length);
    REQUIRE(a.axis == b.axis);
    REQUIRE(a.children.size() == b.children.size());
    for (std::size_t i = 0; i < a.children.size(); ++i) requireSameShape(a.children[i], b.children[i]);
}

//! Every field of Config except deck_path and resolved_yaml.
void requireSameConfig(const Config& a, const Config& b) {
    REQUIRE(a.domain.dim == b.domain.dim);
    requireSameVec(a.domain.lower, b.domain.lower);
    requireSameVec(a.domain.upper, b.domain.upper);
    REQUIRE(a.domain.periodic == b.domain.periodic);
    requireSameVec(a.gravity, b.gravity);
    REQUIRE(a.materials.size() == b.materials.size());
    for (std::size_t i = 0; i < a.materials.size(); ++i) {
        REQUIRE(a.materials[i].name == b.materials[i].name);
        REQUIRE(a.materials[i].rest_density == b.materials[i].rest_density);
        REQUIRE(a.materials[i].sound_speed == b.materials[i].sound_speed);
        REQUIRE(a.materials[i].viscosity == b.materials[i].viscosity);
        REQUIRE(a.materials[i].gamma == b.materials[i].gamma);
        const SolidMaterialConfig &sa = a.materials[i].solid, &sb = b.materials[i].solid;
        REQUIRE(sa.enabled == sb.enabled);
        REQUIRE(sa.preset == sb.preset);
        REQUIRE(sa.youngs_modulus == sb.youngs_modulus);
        REQUIRE(sa.poisson_ratio == sb.poisson_ratio);
        REQUIRE(sa.friction_angle == sb.friction_angle);
        REQUIRE(sa.dilatancy_angle == sb.dilatancy_angle);
        REQUIRE(sa.cohesion == sb.cohesion);
        REQUIRE(sa.cone == sb.cone);
        REQUIRE(sa.plasticity == sb.plasticity);
        REQUIRE(sa.tension_cracking == sb.tension_cracking);
        REQUIRE(sa.stress_scaling == sb.stress_scaling);
        REQUIRE(sa.kernel_correction == sb.kernel_correction);
        REQUIRE(sa.wall_friction_angle == sb.wall_friction_angle);
    }
    REQUIRE(a.bodies.size() == b.bodies.size());
    for (std::size_t i = 0; i < a.bodies.size(); ++i) {
        REQUIRE(a.bodies[i].name == b.bodies[i].name);
        REQUIRE(a.bodies[i].kind == b.bodies[i].kind);
        REQUIRE(a.bodies[i].material == b.bodies[i].material);
        requireSameShape(a.bodies[i].shape, b.bodies[i].shape);
        requireSameVec(a.bodies[i].velocity, b.bodies[i].velocity);
        REQUIRE(a.bodies[i].hydrostatic == b.bodies[i].hydrostatic);
        REQUIRE(a.bodies[i].surface == b.bodies[i].surface);
        REQUIRE(a.bodies[i].fixed == b.bodies[i].fixed);
    }
    REQUIRE(a.sph.dx == b.sph.dx);
    REQUIRE(a.sph.h_factor == b.sph.h_factor);
    REQUIRE(a.sph.kernel == b.sph.kernel);
    REQUIRE(a.sph.density == b.sph.density);
    REQUIRE(a.sph.av_alpha == b.sph.av_alpha);
    REQUIRE(a.sph.av_beta == b.sph.av_beta);
    REQUIRE(a.sph.delta == b.sph.delta);
    REQUIRE(a.sph.boundary == b.sph.boundary);
    REQUIRE(a.sph.as_epsilon == b.sph.as_epsilon);
    REQUIRE(a.sph.as_n == b.sph.as_n);
    REQUIRE(a.time.end == b.time.end);
    REQUIRE(a.time.output_interval == b.time.output_interval);
    REQUIRE(a.time.cfl_acoustic == b.time.cfl_acoustic);
    REQUIRE(a.time.cfl_force == b.time.cfl_force);
    REQUIRE(a.time.cfl_viscous == b.time.cfl_viscous);
    REQUIRE(a.time.dt_max == b.time.dt_max);
    REQUIRE(a.time.max_steps == b.time.max_steps);
    REQUIRE(a.output.dir == b.output.dir);
    REQUIRE(a.output.prefix == b.output.prefix);
    REQUIRE(a.output.fields == b.output.fields);
    REQUIRE(a.output.precision == b.output.precision);
    REQUIRE(a.checkpoint.interval == b.checkpoint.interval);
    REQUIRE(a.checkpoint.wall_interval == b.checkpoint.wall_interval);
    REQUIRE(a.checkpoint.keep_previous == b.checkpoint.keep_previous);
    REQUIRE(a.run.wall_limit == b.run.wall_limit);
    REQUIRE(a.run.stop_file == b.run.stop_file);
    REQUIRE(a.run.progress_interval == b.run.progress_interval);
    REQUIRE(a.checks.max_density_deviation == b.checks.max_density_deviation);
    REQUIRE(a.checks.min_dt_ratio == b.checks.min_dt_ratio);
    REQUIRE(a.checks.min_time_step == b.checks.min_time_step);
    REQUIRE(a.checks.thin_walls == b.checks.thin_walls);
    REQUIRE(a.checks.gpu_backup_interval == b.checks.gpu_backup_interval);
    REQUIRE(a.parallel.rebalance_factor == b.parallel.rebalance_factor);
    REQUIRE(a.parallel.wall_cost == b.parallel.wall_cost);
    REQUIRE(a.parallel.measure_cost == b.parallel.measure_cost);
    REQUIRE(a.parallel.balance_work == b.parallel.balance_work);
    REQUIRE(a.gpu.loop == b.gpu.loop);
    REQUIRE(a.gpu.fast_math == b.gpu.fast_math);
    REQUIRE(a.gpu.kind_tasks == b.gpu.kind_tasks);
    REQUIRE(a.gpu.queued_solid == b.gpu.queued_solid);
    REQUIRE(a.gpu.chunked_reorder == b.gpu.chunked_reorder);
    REQUIRE(a.gpu.dynamic_tasks == b.gpu.dynamic_tasks);
    REQUIRE(a.gpu.cell_reach == b.gpu.cell_reach);
}

//! Key paths of a YAML tree in the pattern form of deckKeyPaths().
void collectKeys(const YAML::Node& n, const std::string& pattern, std::set<std::string>& out) {
    if (n.IsMap()) {
        for (const auto& kv : n) {
            const std::string key = kv.first.Scalar();
            if (pattern == "materials") {
                out.insert("materials.<name>");
                collectKeys(kv.second, "materials.<name>", out);
                continue;
            }
            const std::string p = pattern.empty() ? key : pattern + "." + key;
            out.insert(p);
            collectKeys(kv.second, p, out);
        }
    } else if (n.IsSequence()) {
        auto endsWith = [&](const std::string& tail) {
            return pattern.size() >= tail.size() && pattern.compare(pattern.size() - tail.size(), tail.size(), tail) == 0;
        };
        const bool shapes = endsWith(".union") || endsWith(".difference");
        for (const auto& item : n) {
            if (pattern == "bodies") collectKeys(item, "bodies[]", out);
            else if (shapes) collectKeys(item, "bodies[].shape", out);
        }
    }
}

//! A resolved deck without its "# from: <file>" comment.
std::string withoutFromLine(const std::string& yaml) {
    std::istringstream in(yaml);
    std::string out;
    for (std::string line; std::getline(in, line);)
        if (line.rfind("# from: ", 0) != 0) out += line + "\n";
    return out;
}

//! The `#@` shape examples of the reference deck.
std::vector<std::string> shapeExamples(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);)
        if (line.rfind("#@ ", 0) == 0) out.push_back(line.substr(3));
    return out;
}

} // namespace

TEST_CASE("deck: a minimal deck loads with its values and the Config defaults", "[deck]") {
    const Config c = loadDeckFromString(kBase, "deck.yaml");
    const Config d; // the defaults
    CHECK(c.deck_path == "deck.yaml");
    CHECK(c.domain.dim == 2);
    CHECK(c.domain.upper.x == 1);
    CHECK(c.domain.upper.y == 1);
    CHECK(c.domain.upper.z == 0);
    CHECK(c.gravity.y == real(-9.81));
    CHECK(c.gravity.z == 0);
    REQUIRE(c.materials.size() == 1);
    CHECK(c.materials[0].name == "water");
    CHECK(c.materials[0].sound_speed == 20);
    CHECK(c.materials[0].rest_density == 1000);
    CHECK(c.materials[0].viscosity == 0);
    CHECK(c.materials[0].gamma == 7);
    REQUIRE(c.bodies.size() == 1);
    CHECK(c.bodies[0].name == "column");
    CHECK(c.bodies[0].kind == BodyKind::Fluid);
    CHECK(c.bodies[0].material == 0);
    CHECK(c.bodies[0].shape.kind == Shape::Kind::Box);
    CHECK(c.bodies[0].shape.upper.x == real(0.5));
    CHECK(c.bodies[0].shape.upper.z == 0);
    CHECK_FALSE(c.bodies[0].hydrostatic);
    CHECK(c.sph.dx == real(0.02));
    CHECK(c.time.end == real(0.5));
    // Everything not given is the Config default.
    CHECK(c.sph.h_factor == d.sph.h_factor);
    CHECK(c.sph.kernel == KernelType::WendlandC2);
    CHECK(c.sph.density == DensityMethod::Continuity);
    CHECK(c.sph.av_alpha == d.sph.av_alpha);
    CHECK(c.sph.av_beta == d.sph.av_beta);
    CHECK(c.sph.delta == d.sph.delta);
    CHECK(c.sph.boundary == "adami");
    CHECK(c.time.output_interval == 0);
    CHECK(c.time.cfl_acoustic == d.time.cfl_acoustic);
    CHECK(c.time.cfl_force == d.time.cfl_force);
    CHECK(c.time.cfl_viscous == d.time.cfl_viscous);
    CHECK(c.time.dt_max == d.time.dt_max);
    CHECK(c.time.max_steps == 0);
    CHECK(c.output.dir == "output");
    CHECK(c.output.prefix == "particles");
    CHECK(c.output.fields == d.output.fields);
    CHECK(c.output.precision == OutputPrecision::Float32);
    CHECK(c.checkpoint.interval == 0);
    CHECK(c.checkpoint.wall_interval == 0);
    CHECK(c.checkpoint.keep_previous);
    CHECK(c.run.wall_limit == 0);
    CHECK(c.run.stop_file == "STOP");
    CHECK(c.run.progress_interval == d.run.progress_interval);
    CHECK(c.checks.max_density_deviation == d.checks.max_density_deviation);
    CHECK(c.checks.min_dt_ratio == d.checks.min_dt_ratio);
    CHECK(c.resolved_yaml == resolvedYaml(c));
}

TEST_CASE("deck: a full 3D deck with every shape kind and materials in document order", "[deck]") {
    const std::string deck = R"(
domain: {dim: 3, lower: [0, 0, 0], upper: [2, 2, 2], periodic: [true, false, false]}
gravity: [0, 0, -9.81]
materials:
  oil: {rest_density: 900, sound_speed: 30, viscosity: 0.05, gamma: 1.4}
  steel: {sound_speed: 100}
bodies:
  - kind: boundary
    material: steel
    shape:
      difference:
        - box: {lower: [0, 0, 0], upper: [2, 2, 1]}
        - cylinder: {center: [1, 1, 0.2], radius: 0.5, length: 0.8, axis: z}
  - name: drop
    material: oil
    velocity: [0, 0, -1]
    hydrostatic: true
    surface: 1.8
    shape:
      union:
        - sphere: {center: [1, 1, 1.5], radius: 0.3}
        - cylinder: {center: [0.2, 1, 1.2], radius: 0.1, length: 1.5, axis: x}
sph: {dx: 0.05, h_factor: 2, kernel: cubic_spline, density: summation,
      artificial_viscosity: {alpha: 0.5, beta: 1}, density_diffusion: {delta: 0}, boundary: adami}
time: {end: 2, output_interval: 2, cfl: {acoustic: 0.5, force: 1, viscous: 0.3}, dt_max: 1e-3, max_steps: 1000}
output: {dir: out/run1, prefix: drop, fields: [m, a, drho], precision: float64}
checkpoint: {interval: 0.25, wall_interval: 3600, keep_previous: false}
run: {wall_limit: 86400, stop_file: HALT, progress_interval: 0}
checks: {max_density_deviation: 0.1, min_dt_ratio: 0, thin_walls: off, gpu_backup_interval: 50}
parallel: {rebalance_factor: 1.3, wall_cost: 0.2, measure_cost: false}
gpu: {loop: packed, fast_math: true}
)";
    const Config c = loadDeckFromString(deck, "full.yaml");
    CHECK(c.domain.dim == 3);
    CHECK(c.domain.periodic == std::array<bool, 3>{true, false, false});
    CHECK(c.gravity.z == real(-9.81));
    REQUIRE(c.materials.size() == 2);
    CHECK(c.materials[0].name == "oil");
    CHECK(c.materials[0].gamma == real(1.4));
    CHECK(c.materials[1].name == "steel");
    CHECK(c.materials[1].rest_density == 1000);
    REQUIRE(c.bodies.size() == 2);
    CHECK(c.bodies[0].name == "body0"); // default name
    CHECK(c.bodies[0].kind == BodyKind::Boundary);
    CHECK(c.bodies[0].material == 1); // steel: second in document order
    CHECK(c.bodies[1].material == 0);
    const Shape& walls = c.bodies[0].shape;
    REQUIRE(walls.kind == Shape::Kind::Difference);
    REQUIRE(walls.children.size() == 2);
    CHECK(walls.children[1].kind == Shape::Kind::Cylinder);
    CHECK(walls.children[1].axis == 2);
    CHECK(walls.children[1].length == real(0.8));
    CHECK(walls.contains(Vec3{0.1, 0.1, 0.5}, 3));
    CHECK_FALSE(walls.contains(Vec3{1, 1, 0.5}, 3)); // inside the cut-out cylinder
    const Shape& drop = c.bodies[1].shape;
    REQUIRE(drop.kind == Shape::Kind::Union);
    CHECK(drop.children[0].kind == Shape::Kind::Sphere);
    CHECK(drop.children[0].radius == real(0.3));
    CHECK(drop.children[1].axis == 0);
    CHECK(c.bodies[1].velocity.z == -1);
    CHECK(c.bodies[1].hydrostatic);
    CHECK(c.bodies[1].surface == real(1.8));
    CHECK(c.sph.h_factor == 2);
    CHECK(c.sph.kernel == KernelType::CubicSpline);
    CHECK(c.sph.density == DensityMethod::Summation);
    CHECK(c.sph.av_alpha == real(0.5));
    CHECK(c.sph.av_beta == 1);
    CHECK(c.sph.delta == 0);
    CHECK(c.time.output_interval == 2);
    CHECK(c.time.cfl_force == 1);
    CHECK(c.time.cfl_viscous == real(0.3));
    CHECK(c.time.dt_max == real(1e-3));
    CHECK(c.time.max_steps == 1000);
    CHECK(c.output.dir == "out/run1");
    CHECK(c.output.prefix == "drop");
    CHECK(c.output.fields == std::vector<std::string>{"m", "a", "drho"});
    CHECK(c.output.precision == OutputPrecision::Float64);
    CHECK(c.checkpoint.interval == real(0.25));
    CHECK(c.checkpoint.wall_interval == 3600);
    CHECK_FALSE(c.checkpoint.keep_previous);
    CHECK(c.run.wall_limit == 86400);
    CHECK(c.run.stop_file == "HALT");
    CHECK(c.run.progress_interval == 0);
    CHECK(c.checks.max_density_deviation == real(0.1));
    CHECK(c.checks.min_dt_ratio == 0);
    CHECK(c.checks.thin_walls == ChecksConfig::ThinWalls::Off);
    CHECK(c.checks.gpu_backup_interval == 50);
    CHECK(c.parallel.rebalance_factor == real(1.3));
    CHECK(c.parallel.wall_cost == real(0.2));
    CHECK_FALSE(c.parallel.measure_cost);
    CHECK(c.gpu.loop == GpuConfig::Loop::Packed);
    CHECK(c.gpu.fast_math);

    SECTION("and its resolved deck loads back to the same Config") {
        const Config again = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
        requireSameConfig(c, again);
        CHECK(withoutFromLine(again.resolved_yaml) == withoutFromLine(c.resolved_yaml));
    }
}

TEST_CASE("deck: unknown and misspelt keys name the place and the nearest key", "[deck]") {
    SECTION("misspelt key in a section") {
        const DeckError e = errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  kernal: cubic_spline\n"));
        CHECK(std::string(e.what()) ==
              "deck.yaml:16:3: error: unknown key 'kernal' in section 'sph' (did you mean 'kernel'?)");
        CHECK(e.file == "deck.yaml");
        CHECK(e.line == 16);
        CHECK(e.column == 3);
        CHECK(e.key_path == "sph.kernal");
        CHECK(e.override_text.empty());
    }
    SECTION("misspelt top-level key") {
        const DeckError e = errorOf(with("gravity:", "gravty:"));
        CHECK(std::string(e.what()) ==
              "deck.yaml:5:1: error: unknown top-level key 'gravty' (did you mean 'gravity'?)");
    }
    SECTION("a key in the wrong section points to the right one") {
        const DeckError e = errorOf(kBase + "dx: 0.1\n");
        CHECK(std::string(e.what()) ==
              "deck.yaml:18:1: error: unknown top-level key 'dx' (did you mean 'sph.dx'?)");
    }
    SECTION("far from every key: list the allowed ones") {
        const DeckError e = errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  resolution: 3\n"));
        CHECK(e.message == "unknown key 'resolution' in section 'sph' (allowed: dx, h_factor, kernel, density, "
                           "artificial_viscosity, density_diffusion, boundary, artificial_stress)");
    }
    SECTION("misspelt key in a body") {
        const DeckError e = errorOf(with("    material: water", "    materail: water"));
        CHECK(std::string(e.what()) ==
              "deck.yaml:11:5: error: unknown key 'materail' in section 'bodies[0]' (did you mean 'material'?)");
    }
    SECTION("misspelt key inside a flow-style shape") {
        const DeckError e = errorOf(with("upper: [0.5, 0.5]", "uper: [0.5, 0.5]"));
        CHECK(std::string(e.what()) == "deck.yaml:13:28: error: unknown key 'uper' in section "
                                       "'bodies[0].shape.box' (did you mean 'upper'?)");
    }
    SECTION("misspelt shape kind") {
        const DeckError e = errorOf(with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "sphre: {center: [0.5, 0.5], radius: 0.2}"));
        CHECK(std::string(e.what()) == "deck.yaml:13:7: error: unknown key 'sphre' in section 'bodies[0].shape' "
                                       "(did you mean 'sphere'?)");
    }
    SECTION("misspelt key in a material") {
        const DeckError e = errorOf(with("    sound_speed: 20\n", "    sound_speed: 20\n    viscocity: 1\n"));
        CHECK(std::string(e.what()) == "deck.yaml:9:5: error: unknown key 'viscocity' in section "
                                       "'materials.water' (did you mean 'viscosity'?)");
    }
}

TEST_CASE("deck: wrong types name the key and the expected type", "[deck]") {
    CHECK(std::string(errorOf(with("dx: 0.02", "dx: small")).what()) ==
          "deck.yaml:15:7: error: sph.dx: expected a number, got 'small'");
    CHECK(errorOf(with("dx: 0.02", "dx: \"0.02\"")).message ==
          "sph.dx: expected a number, got the quoted string \"0.02\" (write numbers without quotes)");
    CHECK(errorOf(with("dx: 0.02", "dx:")).message == "sph.dx: expected a number, got an empty value");
    CHECK(errorOf(with("dx: 0.02", "dx: [1, 2]")).message == "sph.dx: expected a number, got a list");
    CHECK(errorOf(with("dx: 0.02", "dx: .inf")).message == "sph.dx: expected a number, got '.inf'");
    CHECK(errorOf(with("  dim: 2", "  dim: 2.5")).message == "domain.dim: expected a whole number, got '2.5'");
    CHECK(errorOf(with("    material: water\n", "    material: water\n    hydrostatic: yes\n")).message ==
          "bodies[0].hydrostatic: expected true or false, got 'yes'");
    CHECK(errorOf(with("  end: 0.5\n", "  end: 0.5\n  max_steps: 1.5\n")).message ==
          "time.max_steps: expected a whole number, got '1.5'");
    CHECK(errorOf(with("sph:\n  dx: 0.02\n", "sph: 0.02\n")).message ==
          "sph: expected a section with keys (dx, h_factor, kernel, density, artificial_viscosity, "
          "density_diffusion, boundary, artificial_stress), got '0.02'");
    CHECK(errorOf(with("- name: column", "- name: [a, b]")).message ==
          "bodies[0].name: expected a string, got a list");
    CHECK(errorOf(kBase + "output: {fields: v}\n").message ==
          "output.fields: expected a list of field names (v, rho, p, a, drho, m, id, kind, material, stress, eps_p, yielded), got 'v'");
}

TEST_CASE("deck: out-of-range values name the key and the range", "[deck]") {
    const DeckError e = errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  h_factor: 7\n"));
    CHECK(std::string(e.what()) == "deck.yaml:16:13: error: sph.h_factor must be in (0.5, 3], got 7");
    CHECK(e.key_path == "sph.h_factor");
    CHECK(errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  h_factor: 0.5\n")).message ==
          "sph.h_factor must be in (0.5, 3], got 0.5");
    CHECK(errorOf(with("dx: 0.02", "dx: -0.02")).message == "sph.dx must be > 0, got -0.02");
    CHECK(errorOf(with("sound_speed: 20", "sound_speed: 0")).message ==
          "materials.water.sound_speed must be > 0, got 0");
    CHECK(errorOf(with("sound_speed: 20", "sound_speed: 20\n    viscosity: -1")).message ==
          "materials.water.viscosity must be >= 0, got -1");
    CHECK(errorOf(with("sound_speed: 20", "sound_speed: 20\n    gamma: 0.5")).message ==
          "materials.water.gamma must be in [1, 20], got 0.5");
    CHECK(errorOf(with("  dim: 2", "  dim: 4")).message == "domain.dim must be 2 or 3, got 4");
    CHECK(errorOf(kBase + "  cfl: {acoustic: 1.5}\n").message == "time.cfl.acoustic must be in (0, 1], got 1.5");
    CHECK(errorOf(kBase + "  cfl: {viscous: 0}\n").message == "time.cfl.viscous must be in (0, 1], got 0");
    CHECK(errorOf(kBase + "checkpoint: {interval: -1}\n").message == "checkpoint.interval must be >= 0, got -1");
    CHECK(errorOf(kBase + "checks: {min_dt_ratio: 1}\n").message == "checks.min_dt_ratio must be in [0, 1), got 1");
    CHECK(errorOf(kBase + "sph2: 1\n").message.find("unknown top-level key 'sph2'") == 0);
}

TEST_CASE("deck: missing required keys", "[deck]") {
    const DeckError dx = errorOf(with("  dx: 0.02\n", "  h_factor: 1.2\n"));
    CHECK(std::string(dx.what()) == "deck.yaml:14:1: error: missing required key 'sph.dx'");
    const DeckError time = errorOf(with("time:\n  end: 0.5\n", ""));
    CHECK(std::string(time.what()) == "deck.yaml: error: missing required section 'time'");
    CHECK(errorOf(with("    sound_speed: 20\n", "    rest_density: 1000\n")).message ==
          "missing required key 'materials.water.sound_speed'");
    CHECK(errorOf(with("    material: water\n", "")).message == "missing required key 'bodies[0].material'");
    CHECK(errorOf(with("upper: [0.5, 0.5]", "lower: [0, 0]")).message ==
          "duplicate key 'lower' in section 'bodies[0].shape.box' (first given at line 13)");
    CHECK(errorOf(with("lower: [0, 0], upper: [0.5, 0.5]", "upper: [0.5, 0.5]")).message ==
          "missing required key 'bodies[0].shape.box.lower'");
    CHECK(errorOf(with("  dim: 2\n", "")).message == "missing required key 'domain.dim'");
    CHECK(errorOf(with("  dx: 0.02\n", "")).message == "missing required key 'sph.dx'"); // `sph:` left empty
    CHECK(errorOf(kBase, {"checks.min_dt_ratio=0.1", "sph={h_factor: 1.2}"}).message == "missing required key 'sph.dx'");
    CHECK(std::string(errorOf("").what()) == "deck.yaml: error: the deck is empty");
}

TEST_CASE("deck: enumerations list the allowed values", "[deck]") {
    const DeckError k = errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  kernel: gauss\n"));
    CHECK(std::string(k.what()) ==
          "deck.yaml:16:11: error: sph.kernel must be one of wendland_c2, cubic_spline; got 'gauss'");
    CHECK(errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  kernel: cubic_splin\n")).message ==
          "sph.kernel must be one of wendland_c2, cubic_spline; got 'cubic_splin' (did you mean 'cubic_spline'?)");
    CHECK(errorOf(with("    material: water\n", "    material: water\n    kind: liquid\n")).message ==
          "bodies[0].kind must be one of fluid, boundary, solid; got 'liquid'");
    CHECK(errorOf(kBase + "output: {fields: [v, rhoo]}\n").message ==
          "output.fields[1] must be one of v, rho, p, a, drho, m, id, kind, material, stress, eps_p, yielded; got 'rhoo' (did you mean 'rho'?)");
    CHECK(errorOf(kBase + "output: {precision: double}\n").message ==
          "output.precision must be one of float32, float64; got 'double'");
    CHECK(errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  boundary: mirror\n")).message ==
          "sph.boundary must be one of adami; got 'mirror'");
    CHECK(errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  density: sum\n")).message ==
          "sph.density must be one of continuity, summation; got 'sum'");
}

TEST_CASE("deck: vectors have dim entries, or 3 with z = 0 in 2D", "[deck]") {
    CHECK(loadDeckFromString(with("gravity: [0, -9.81]", "gravity: [0, -9.81, 0]"), "d").gravity.y == real(-9.81));
    const DeckError z = errorOf(with("gravity: [0, -9.81]", "gravity: [0, -9.81, 1]"));
    CHECK(std::string(z.what()) == "deck.yaml:5:10: error: gravity: z must be 0 in a 2D deck (domain.dim = 2), got 1");
    CHECK(errorOf(with("gravity: [0, -9.81]", "gravity: [0]")).message ==
          "gravity: expected a list of 2 numbers [x, y] (or 3 with z = 0) in a 2D deck, got 1 entry");
    CHECK(errorOf(with("gravity: [0, -9.81]", "gravity: [0, a]")).message == "gravity[1]: expected a number, got 'a'");
    const std::string three = with("  dim: 2\n  lower: [0, 0]\n  upper: [1, 1]", "  dim: 3\n  lower: [0, 0, 0]\n  upper: [1, 1, 1]");
    CHECK(errorOf(three).message == "gravity: expected a list of 3 numbers [x, y, z] in a 3D deck, got 2 entries");
}

TEST_CASE("deck: cross-key conflicts are explained", "[deck]") {
    SECTION("domain.lower < domain.upper") {
        CHECK(std::string(errorOf(with("upper: [1, 1]", "upper: [1, -1]")).what()) ==
              "deck.yaml:4:10: error: domain.lower must be < domain.upper in every dimension; in y: lower = 0, upper = -1");
    }
    SECTION("box lower < upper") {
        CHECK(errorOf(with("upper: [0.5, 0.5]", "upper: [0.5, 0]")).message ==
              "bodies[0].shape.box: lower must be < upper in every dimension; in y: lower = 0, upper = 0");
    }
    SECTION("a body's material must be defined") {
        CHECK(std::string(errorOf(with("material: water", "material: watr")).what()) ==
              "deck.yaml:11:15: error: bodies[0].material: 'watr' is not a defined material (defined: water) "
              "(did you mean 'water'?)");
    }
    SECTION("bodies lie inside the domain") {
        CHECK(std::string(errorOf(with("upper: [0.5, 0.5]", "upper: [1.5, 0.5]")).what()) ==
              "deck.yaml:13:7: error: bodies[0] ('column') lies partly outside the domain: its shape spans x in "
              "[0, 1.5] but the domain spans [0, 1]");
        CHECK(errorOf(with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "sphere: {center: [0.5, 0.5], radius: 0.6}")).message ==
              "bodies[0] ('column') lies partly outside the domain: its shape spans x in [-0.1, 1.1] but the domain "
              "spans [0, 1]");
    }
    SECTION("output_interval <= end") {
        CHECK(errorOf(kBase + "  output_interval: 1\n").message == "time.output_interval (1) must be <= time.end (0.5)");
    }
    SECTION("dx small enough for the domain") {
        CHECK(errorOf(with("dx: 0.02", "dx: 0.3")).message ==
              "sph.dx = 0.3 is too coarse for the domain: its extent in x (1 m) holds fewer than 4 particles; make "
              "sph.dx <= 0.25");
    }
    SECTION("at least one fluid body") {
        CHECK(errorOf(with("    material: water\n", "    material: water\n    kind: boundary\n")).message ==
              "bodies: at least one body must move (kind: fluid or solid)");
    }
    SECTION("duplicate material names") {
        const DeckError e = errorOf(with("    sound_speed: 20\n", "    sound_speed: 20\n  water:\n    sound_speed: 30\n"));
        CHECK(std::string(e.what()) == "deck.yaml:9:3: error: duplicate material 'water' (first defined at line 7)");
    }
    SECTION("duplicate keys") {
        CHECK(std::string(errorOf(with("  dx: 0.02\n", "  dx: 0.02\n  dx: 0.01\n")).what()) ==
              "deck.yaml:16:3: error: duplicate key 'dx' in section 'sph' (first given at line 15)");
    }
    SECTION("duplicate body names") {
        CHECK(errorOf(kBase.substr(0, kBase.find("sph:")) + "  - name: column\n    material: water\n    shape: {box: {lower: [0.5, 0], upper: [1, 0.5]}}\n" +
                      kBase.substr(kBase.find("sph:"))).message == "duplicate body name 'column' (bodies[0] has it too)");
    }
    SECTION("a shape is exactly one kind") {
        CHECK(errorOf(with("upper: [0.5, 0.5]}", "upper: [0.5, 0.5]}\n      sphere: {center: [0.5, 0.5], radius: 0.1}")).message ==
              "bodies[0].shape has both 'box' and 'sphere'; a shape is exactly one of box, sphere, cylinder, union, "
              "difference (combine shapes with union or difference)");
        CHECK(errorOf(with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "difference: [{box: {lower: [0, 0], upper: [0.5, 0.5]}}]")).message ==
              "bodies[0].shape.difference: expected a list of 2 or more shapes (the first minus the rest), got 1 shape(s)");
        CHECK(errorOf(with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "union: [{box: {lower: [0, 0], upper: [0.5, 0.5]}}, {cube: 1}]")).message ==
              "unknown key 'cube' in section 'bodies[0].shape.union[1]' (allowed: box, sphere, cylinder, union, difference)");
        CHECK(errorOf(with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "box: {lower: [0, 0], upper: [0.5, 0.5]}\n      union: []")).message.find("has both 'box' and 'union'") != std::string::npos);
    }
    SECTION("3D cylinders need a length; 2D ones do not") {
        const std::string cyl = with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "cylinder: {center: [0.5, 0.5], radius: 0.2}");
        CHECK(loadDeckFromString(cyl, "d").bodies[0].shape.kind == Shape::Kind::Cylinder);
        const std::string three =
            with("  dim: 2\n  lower: [0, 0]\n  upper: [1, 1]\ngravity: [0, -9.81]", "  dim: 3\n  lower: [0, 0, 0]\n  upper: [1, 1, 1]\ngravity: [0, 0, -9.81]",
                 with("box: {lower: [0, 0], upper: [0.5, 0.5]}", "cylinder: {center: [0.5, 0.5, 0], radius: 0.2}"));
        CHECK(errorOf(three).message == "missing required key 'bodies[0].shape.cylinder.length'");
    }
    SECTION("hydrostatic start") {
        const std::string h = with("    material: water\n", "    material: water\n    hydrostatic: true\n");
        CHECK(errorOf(h).message == "bodies[0].hydrostatic needs bodies[0].surface (the free-surface height along "
                                    "-gravity, in m)");
        CHECK(errorOf(with("gravity: [0, -9.81]", "gravity: [0, 0]", with("hydrostatic: true", "hydrostatic: true\n    surface: 0.5", h))).message ==
              "bodies[0].hydrostatic is true but gravity is zero: a hydrostatic start needs gravity");
        CHECK(errorOf(with("hydrostatic: true", "hydrostatic: true\n    surface: 0.4", h)).message ==
              "bodies[0].surface = 0.4 lies below the top of the body (0.5 along -gravity); put the free surface at or "
              "above the top of the body");
        const Config ok = loadDeckFromString(with("hydrostatic: true", "hydrostatic: true\n    surface: 0.5", h), "d");
        CHECK(ok.bodies[0].hydrostatic);
        CHECK(ok.bodies[0].surface == real(0.5));
        CHECK(errorOf(with("    material: water\n", "    material: water\n    surface: 0.5\n")).message ==
              "bodies[0].surface is set (0.5) but bodies[0].hydrostatic is false; set hydrostatic: true or remove surface");
        CHECK(errorOf(with("    material: water\n", "    material: water\n    hydrostatic: true\n    surface: 1\n    kind: boundary\n")).message ==
              "bodies[0].hydrostatic applies to fluid and solid bodies only (bodies[0] ('column') has kind boundary)");
    }
    SECTION("output names") {
        CHECK(errorOf(kBase + "output: {prefix: a/b}\n").message == "output.prefix: must be a plain file name without '/', got 'a/b'");
        CHECK(errorOf(kBase + "output: {fields: [v, v]}\n").message == "output.fields lists 'v' twice");
    }
}

TEST_CASE("deck: YAML syntax errors and several documents", "[deck]") {
    const DeckError e = errorOf(with("upper: [1, 1]", "upper: [1, 1"));
    CHECK(e.line > 0);
    CHECK(e.message.find("YAML syntax error: ") == 0);
    CHECK(errorOf(kBase + "---\na: 1\n").message.find("the text holds 2 YAML documents") == 0);
    const DeckError list = errorOf("- a\n- b\n");
    CHECK(list.message.find("the deck: expected a section with keys (domain, gravity,") == 0);
}

TEST_CASE("deck: overrides set keys, list entries and whole values", "[deck]") {
    const Config c = loadDeckFromString(kBase, "deck.yaml",
                                        {"sph.dx=0.01", "gravity=[0,-1,0]", "bodies[0].velocity=[1,0,0]",
                                         "materials.water.viscosity = 0.001", "time.cfl.acoustic=0.1",
                                         "output.fields=[rho]", "checks.min_dt_ratio=0.5", "time.end=2",
                                         "time.end=3", "bodies[0].shape.box.upper=[0.25, 0.75]"});
    CHECK(c.sph.dx == real(0.01));
    CHECK(c.gravity.y == -1);
    CHECK(c.bodies[0].velocity.x == 1);
    CHECK(c.materials[0].viscosity == real(0.001));
    CHECK(c.time.cfl_acoustic == real(0.1));
    CHECK(c.output.fields == std::vector<std::string>{"rho"});
    CHECK(c.checks.min_dt_ratio == real(0.5));
    CHECK(c.time.end == 3); // the later override wins
    CHECK(c.bodies[0].shape.upper.x == real(0.25));
    CHECK(c.bodies[0].shape.upper.y == real(0.75));
    // The resolved deck holds the overridden values.
    const Config again = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    requireSameConfig(c, again);

    // An override can give what the file lacks, and add a material.
    const Config d = loadDeckFromString(with("  dx: 0.02\n", ""), "deck.yaml",
                                        {"sph.dx=0.05", "materials.air={sound_speed: 300, rest_density: 1.2}",
                                         "bodies[0].material=air"});
    CHECK(d.sph.dx == real(0.05));
    REQUIRE(d.materials.size() == 2);
    CHECK(d.materials[1].name == "air");
    CHECK(d.bodies[0].material == 1);
}

TEST_CASE("deck: bad overrides say they came from the command line", "[deck]") {
    const DeckError k = errorOf(kBase, {"sph.kernal=cubic_spline"});
    CHECK(std::string(k.what()) ==
          "command line --set 'sph.kernal=cubic_spline': error: unknown key 'kernal' in section 'sph' (did you mean "
          "'kernel'?)");
    CHECK(k.line == 0);
    CHECK(k.column == 0);
    CHECK(k.override_text == "sph.kernal=cubic_spline");
    CHECK(k.key_path == "sph.kernal");
    CHECK(errorOf(kBase, {"materials.watr.viscosity=1"}).message ==
          "unknown material 'watr' (did you mean 'materials.water'?); a new material needs at least sound_speed");
    CHECK(errorOf(kBase, {"gravty=[0,0]"}).message == "unknown top-level key 'gravty' (did you mean 'gravity'?)");
    CHECK(std::string(errorOf(kBase, {"sph.dx=abc"}).what()) ==
          "command line --set 'sph.dx=abc': error: sph.dx: expected a number, got 'abc'");
    CHECK(errorOf(kBase, {"sph.h_factor=9"}).message == "sph.h_factor must be in (0.5, 3], got 9");
    CHECK(errorOf(kBase, {"sph.dx"}).message == "expected key.path=value, e.g. sph.dx=0.01 (no '=' found)");
    CHECK(errorOf(kBase, {"bodies[3].velocity=[1,0]"}).message ==
          "cannot set 'bodies[3].velocity': index 3 is out of range ('bodies' has 1 entries)");
    CHECK(errorOf(kBase, {"sph.dx.x=1"}).message == "cannot set 'sph.dx.x': 'sph.dx' is a value, not a section");
    CHECK(errorOf(kBase, {"sph[0]=1"}).message == "cannot set 'sph[0]': 'sph' is not a list");
    CHECK(errorOf(kBase, {"bodies[x].name=a"}).message == "list index 'x' in 'bodies[x].name' is not a number >= 0");
    CHECK(errorOf(kBase, {"gravity=[0, 1"}).message.find("YAML syntax error: ") == 0);
    CHECK(errorOf(kBase, {"gravity=[0, 1"}).override_text == "gravity=[0, 1");
    // A value error in the file is still reported at its file position when overrides are present.
    CHECK(errorOf(with("dx: 0.02", "dx: small"), {"time.end=1"}).line == 15);
}

TEST_CASE("deck: resolved YAML round-trips awkward numbers and strings", "[deck]") {
    const std::string deck = with("- name: column", "- name: \"true\"",
                                  with("sound_speed: 20", "sound_speed: 20.000000000000004\n    viscosity: 1.0e-7",
                                       with("dx: 0.02", "dx: 0.0123456789012345"))) +
                             "  output_interval: 0.1\noutput: {dir: \"my runs/1\", prefix: \"2024\", fields: []}\n";
    const Config c = loadDeckFromString(deck, "deck.yaml");
    CHECK(c.bodies[0].name == "true");
    CHECK(c.output.dir == "my runs/1");
    CHECK(c.output.fields.empty());
    const Config again = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    requireSameConfig(c, again);
    // The resolved deck holds every key of the schema exactly once per section instance.
    for (const char* key : {"h_factor:", "artificial_viscosity:", "delta:", "cfl:", "acoustic:", "dt_max:",
                            "max_steps:", "keep_previous:", "stop_file:", "min_dt_ratio:", "surface:"})
        CHECK(c.resolved_yaml.find(key) != std::string::npos);
}

TEST_CASE("deck: the reference deck loads strictly and is the documented dam break", "[deck]") {
    const Config c = loadDeckFile(kRef);
    CHECK(c.deck_path == kRef);
    CHECK(c.domain.dim == 2);
    CHECK(c.sph.dx == real(0.05));
    REQUIRE(c.materials.size() == 2);
    REQUIRE(c.bodies.size() == 3);
    const BodyConfig& water = c.bodies[0];
    const BodyConfig& block = c.bodies[1];
    const BodyConfig& walls = c.bodies[2];
    CHECK(block.kind == BodyKind::Solid);
    CHECK(c.materials[1].solid.enabled);
    CHECK(c.materials[1].solid.preset == "elastic_jelly");
    CHECK(c.materials[1].solid.youngs_modulus == real(1e5));
    CHECK_FALSE(c.materials[0].solid.enabled);
    CHECK(water.kind == BodyKind::Fluid);
    CHECK(walls.kind == BodyKind::Boundary);
    REQUIRE(walls.shape.kind == Shape::Kind::Difference);
    REQUIRE(walls.shape.children.size() == 2);
    CHECK(walls.shape.children[0].kind == Shape::Kind::Box);
    CHECK(walls.shape.children[1].kind == Shape::Kind::Box);

    // Sample the lattice the scene builder uses (domain.lower + (i + 1/2) dx) and count.
    const int nx = static_cast<int>(std::floor((c.domain.upper.x - c.domain.lower.x) / c.sph.dx + 1e-9));
    const int ny = static_cast<int>(std::floor((c.domain.upper.y - c.domain.lower.y) / c.sph.dx + 1e-9));
    auto at = [&](int i, int j) {
        return Vec3{c.domain.lower.x + (i + real(0.5)) * c.sph.dx, c.domain.lower.y + (j + real(0.5)) * c.sph.dx, 0};
    };
    int n_water = 0, left = 0, right = 0, bottom = 0;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const Vec3 x = at(i, j);
            if (water.shape.contains(x, 2)) ++n_water;
            if (walls.shape.contains(x, 2)) {
                if (std::fabs(x.y - real(1.025)) < 1e-6 && x.x < 0) ++left;
                if (std::fabs(x.y - real(1.025)) < 1e-6 && x.x > 4) ++right;
                if (std::fabs(x.x - real(2.025)) < 1e-6 && x.y < 0) ++bottom;
            }
        }
    CHECK(n_water == 20 * 40); // 1 m x 2 m at dx = 0.05
    CHECK(left == 3);          // walls three layers thick
    CHECK(right == 3);
    CHECK(bottom == 3);
    // Open at the top: no wall particle above the water level inside the tank.
    CHECK_FALSE(walls.shape.contains(Vec3{2.025, 3.975, 0}, 2));
    CHECK(walls.shape.contains(Vec3{-0.025, 3.975, 0}, 2));
    CHECK_FALSE(walls.shape.contains(Vec3{-0.025, 4.025, 0}, 2));

    // Round trip of the reference deck.
    const Config again = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    requireSameConfig(c, again);
}

TEST_CASE("deck: every key the reader knows is in the reference deck, and its shape examples load", "[deck]") {
    const std::string text = readText(kRef);
    std::set<std::string> in_ref;
    collectKeys(YAML::Load(text), "", in_ref);
    const std::vector<std::string> examples = shapeExamples(text);
    REQUIRE(examples.size() == 4);
    for (const auto& ex : examples) {
        collectKeys(YAML::Load(ex), "bodies[].shape", in_ref);
        INFO(ex);
        const Config c = loadDeckFile(kRef, {"bodies[0].shape=" + ex});
        CHECK(c.bodies[0].shape.kind != Shape::Kind::Box);
    }
    const std::vector<std::string>& known = deckKeyPaths();
    CHECK(std::set<std::string>(known.begin(), known.end()).size() == known.size());
    for (const auto& key : known) {
        INFO("key missing from inputs/reference.yaml: " << key);
        CHECK(in_ref.count(key) == 1);
    }
    for (const auto& key : in_ref) {
        INFO("key in inputs/reference.yaml that the reader does not know: " << key);
        CHECK(std::find(known.begin(), known.end(), key) != known.end());
    }
    // A few spot checks of the pattern form.
    for (const char* key : {"sph.kernel", "materials.<name>.sound_speed", "bodies[].shape.box.lower",
                            "bodies[].shape.cylinder.axis", "time.cfl.viscous", "checks.min_dt_ratio"})
        CHECK(std::find(known.begin(), known.end(), key) != known.end());
}

TEST_CASE("deck: solid materials, presets, fixed bodies and the stiffness limit", "[deck][solid]") {
    const std::string solid_mat = "  jelly:\n    rest_density: 1100\n    solid: {preset: dry_sand_30, cohesion: 50, wall_friction_angle: 25}\n";
    const std::string base = with("materials:\n", "materials:\n" + solid_mat);
    const Config c = loadDeckFromString(base, "deck.yaml", {"bodies[0].kind=solid", "bodies[0].material=jelly"});
    REQUIRE(c.materials.size() == 2);
    const MaterialConfig& m = c.materials[0].solid.enabled ? c.materials[0] : c.materials[1];
    CHECK(m.solid.preset == "dry_sand_30");
    CHECK(m.solid.friction_angle == Approx(30).epsilon(sizeof(real) == 8 ? 1e-12 : 1e-6)); // from the preset
    CHECK(m.solid.cohesion == real(50));                         // explicit key wins
    CHECK(m.solid.wall_friction_angle == real(25));
    CHECK(m.solid.tension_cracking);
    CHECK(m.solid.stress_scaling);
    // sound speed defaults to the bulk wave speed sqrt(K / rho0)
    const double K = m.solid.youngs_modulus / (3 * (1 - 2 * double(m.solid.poisson_ratio)));
    CHECK(m.sound_speed == Approx(std::sqrt(K / 1100)).epsilon(sizeof(real) == 8 ? 1e-12 : 1e-6));
    const Config again = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    requireSameConfig(c, again);

    // a solid body needs a solid material, a solid material needs a solid body
    CHECK(errorOf(base, {"bodies[0].kind=solid"}).message.find("a solid body needs a material with a 'solid' section") !=
          std::string::npos);
    CHECK(errorOf(base, {"bodies[0].material=jelly"}).message.find("is a solid") != std::string::npos);
    // fixed only for solids
    CHECK(errorOf(base, {"bodies[0].fixed=true"}).message.find("only a solid body can be fixed") != std::string::npos);
    // Poisson ratio must stay below 0.5, naming the key and the range
    const DeckError nu = errorOf(base, {"bodies[0].kind=solid", "bodies[0].material=jelly",
                                        "materials.jelly.solid.poisson_ratio=0.5"});
    CHECK(nu.key_path == "materials.jelly.solid.poisson_ratio");
    CHECK(nu.message.find("(-1, 0.5)") != std::string::npos);
    // nu = 0.499 and E = 1e9 Pa: a P-wave speed of ~13 km/s; runs with the default limit ...
    const Config stiff = loadDeckFromString(base, "deck.yaml",
                                            {"bodies[0].kind=solid", "bodies[0].material=jelly",
                                             "materials.jelly.solid.poisson_ratio=0.499",
                                             "materials.jelly.solid.youngs_modulus=1e9"});
    CHECK(stiff.materials.size() == 2);
    // ... and is refused before any particle is made when the step would be below the limit
    const DeckError st = errorOf(base, {"bodies[0].kind=solid", "bodies[0].material=jelly",
                                        "materials.jelly.solid.poisson_ratio=0.499",
                                        "materials.jelly.solid.youngs_modulus=1e9", "checks.min_time_step=1e-6"});
    CHECK(st.message.find("P-wave speed") != std::string::npos);
    CHECK(st.message.find("checks.min_time_step") != std::string::npos);
    CHECK(st.key_path == "materials.jelly.solid");
}

TEST_CASE("deck: the gpu section chooses the CUDA kernels; defaults auto, false, true, true, true, true, 2", "[deck]") {
    const Config d = loadDeckFromString(kBase, "deck.yaml");
    CHECK(d.gpu.loop == GpuConfig::Loop::Auto);
    CHECK_FALSE(d.gpu.fast_math);
    CHECK(d.gpu.kind_tasks);
    CHECK(d.gpu.queued_solid);
    CHECK(d.gpu.chunked_reorder);
    CHECK(d.gpu.dynamic_tasks);
    CHECK(d.gpu.cell_reach == 3);
    CHECK(d.resolved_yaml.find("gpu:\n  loop: auto\n  fast_math: false\n  kind_tasks: true\n  queued_solid: true\n"
                               "  chunked_reorder: true\n  dynamic_tasks: true\n  cell_reach: 3\n") !=
          std::string::npos);
    const Config c = loadDeckFromString(
        kBase + "gpu: {loop: packed, fast_math: true, kind_tasks: false, queued_solid: false, chunked_reorder: false, "
                 "dynamic_tasks: false, cell_reach: 2}\n",
        "deck.yaml");
    // every key away from its default, in the deck and after the resolved deck's round trip
    const auto others = [](const GpuConfig& g) {
        CHECK(g.loop == GpuConfig::Loop::Packed);
        CHECK(g.fast_math);
        CHECK_FALSE(g.kind_tasks);
        CHECK_FALSE(g.queued_solid);
        CHECK_FALSE(g.chunked_reorder);
        CHECK_FALSE(g.dynamic_tasks);
        CHECK(g.cell_reach == 2);
    };
    others(c.gpu);
    CHECK(c.resolved_yaml.find("gpu:\n  loop: packed\n  fast_math: true\n  kind_tasks: false\n  queued_solid: false\n"
                               "  chunked_reorder: false\n  dynamic_tasks: false\n  cell_reach: 2\n") !=
          std::string::npos);
    const Config r = loadDeckFromString(c.resolved_yaml, "resolved.yaml");
    others(r.gpu);
    CHECK(loadDeckFromString(kBase, "deck.yaml", {"gpu.cell_reach=1"}).gpu.cell_reach == 1);
    CHECK(errorOf(kBase + "gpu: {cell_reach: 4}\n").message.find("gpu.cell_reach must be one of 1, 2, 3") !=
          std::string::npos);
    CHECK(loadDeckFromString(kBase, "deck.yaml", {"gpu.loop=plain"}).gpu.loop == GpuConfig::Loop::Plain);
    CHECK(loadDeckFromString(kBase, "deck.yaml", {"gpu.loop=tasks"}).gpu.loop == GpuConfig::Loop::Tasks);
    CHECK(loadDeckFromString(kBase, "deck.yaml", {"gpu.loop=queued"}).gpu.loop == GpuConfig::Loop::Queued);
    CHECK(errorOf(kBase + "gpu: {loop: packd}\n").message ==
          "gpu.loop must be one of auto, queued, packed, tasks, plain; got 'packd' (did you mean 'packed'?)");
    const DeckError e = errorOf(kBase + "gpu: {fastmath: true}\n");
    CHECK(e.message.find("fastmath") != std::string::npos);
    CHECK(e.message.find("fast_math") != std::string::npos);
    CHECK(errorOf(kBase + "gpu: {kind_tasks: 3}\n").message.find("gpu.kind_tasks") != std::string::npos);
}
