// SPDX-License-Identifier: BSD-3-Clause
// A small 2D pool deck shared by the unit tests that run a few steps of a real scene.
#pragma once

#include <string>

namespace amalgam::unittest {

// a 2D pool, water 0.4 x 0.3 m, walls `t` thick on three sides (h = 2 dx: support 4 dx = 0.08 m);
// `mode` is checks.thin_walls (warn, error, off)
inline std::string pool(const std::string& t, const std::string& mode) {
    return R"(
domain: {dim: 2, lower: [-0.2, -0.2], upper: [0.6, 0.5]}
gravity: [0, -9.81]
materials: {water: {rest_density: 1000, sound_speed: 20}}
bodies:
  - {name: water, kind: fluid, material: water, shape: {box: {lower: [0, 0], upper: [0.4, 0.3]}}, hydrostatic: true, surface: 0.3}
  - name: walls
    kind: boundary
    material: water
    shape: {difference: [{box: {lower: [-)" + t + ", -" + t + "], upper: [0." + std::string(t == "0.02" ? "42" : "48") +
           R"(, 0.4]}}, {box: {lower: [0, 0], upper: [0.4, 0.45]}}]}
sph: {dx: 0.02, h_factor: 2.0, kernel: wendland_c2}
time: {end: 0.01, output_interval: 0}
checks: {thin_walls: )" + mode + R"(}
output: {dir: thin_walls_out}
)";
}

} // namespace amalgam::unittest
