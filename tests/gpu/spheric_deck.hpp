// SPDX-License-Identifier: BSD-3-Clause
//! \file spheric_deck.hpp
//! \brief Overrides of inputs/03_dambreak_3d_spheric/dambreak_3d.yaml for a lattice spacing dx
//! with walls `layers` particles thick (the deck's walls are 0.08 m, 4 layers at its dx = 0.02;
//! at fine dx they would be 10+ layers, most of them beyond the kernel support of 4 dx, and at
//! dx = 0.04 the lattice leaves one layer, through which water leaks).
//! The tank interior, the water column and the obstacle are the deck's.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace amalgam::gputest {

inline std::vector<std::string> sphericOverrides(double dx, int layers) {
    const double t = layers * dx;
    char buf[1024];
    std::vector<std::string> o;
    std::snprintf(buf, sizeof buf, "sph.dx=%.17g", dx);
    o.emplace_back(buf);
    std::snprintf(buf, sizeof buf, "domain.lower=[%.17g, %.17g, %.17g]", -t, -t, -t);
    o.emplace_back(buf);
    std::snprintf(buf, sizeof buf, "domain.upper=[%.17g, %.17g, 1.2]", 3.22 + t, 1.0 + t);
    o.emplace_back(buf);
    std::snprintf(buf, sizeof buf,
                  "bodies[1].shape={union: [{difference: [{box: {lower: [%.17g, %.17g, %.17g], upper: [%.17g, "
                  "%.17g, 1.0]}}, {box: {lower: [0, 0, 0], upper: [3.22, 1, 1.1]}}]}, {box: {lower: [0.6635, "
                  "0.2955, 0], upper: [0.8245, 0.6985, 0.161]}}]}",
                  -t, -t, -t, 3.22 + t, 1.0 + t);
    o.emplace_back(buf);
    return o;
}

} // namespace amalgam::gputest
