// SPDX-License-Identifier: BSD-3-Clause
//! \file fluid_metrics.hpp
//! \brief What the fluid validations measure on a particle store: surge fronts, the water
//! height at a gauge, the pressure at a wall sensor. Shared by the CPU validation
//! (tests/validation) and the GPU one (tests/gpu/test_gpu_validation.cpp), so both measure alike.
#pragma once

#include <amalgam/particles/particles.hpp>

#include <algorithm>
#include <cmath>

namespace amalgam::validation {

//! Largest x of the fluid (the surge front of the 2D dam break runs to +x).
inline double frontMaxX(const Particles& p) {
    double f = -HUGE_VAL;
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.kind[i] == kFluid) f = std::max(f, double(p.x[i]));
    return f;
}

//! Smallest x of the fluid (the SPHERIC surge runs to -x, toward the obstacle).
inline double frontMinX(const Particles& p) {
    double f = HUGE_VAL;
    for (std::size_t i = 0; i < p.n_owned; ++i)
        if (p.kind[i] == kFluid) f = std::min(f, double(p.x[i]));
    return f;
}

//! Water height at a gauge (x0, y0): top of the highest fluid particle within 1.5 dx of the
//! vertical line through it, plus half a spacing (the particle's own extent); 0 when dry.
inline double gaugeHeight(const Particles& p, double x0, double y0, double dx) {
    double top = 0;
    const double r2 = 2.25 * dx * dx;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] != kFluid) continue;
        const double ex = p.x[i] - x0, ey = p.y[i] - y0;
        if (ex * ex + ey * ey <= r2) top = std::max(top, double(p.z[i]) + 0.5 * dx);
    }
    return top;
}

//! Pressure at a wall sensor: the mean pressure of the fluid particles within `radius` of the
//! sensor point (x0, y0, z0); 0 while none is there (the face is dry).
inline double sensorPressure(const Particles& p, double x0, double y0, double z0, double radius) {
    double sum = 0;
    int n = 0;
    const double r2 = radius * radius;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] != kFluid) continue;
        const double ex = p.x[i] - x0, ey = p.y[i] - y0, ez = p.z[i] - z0;
        if (ex * ex + ey * ey + ez * ez <= r2) {
            sum += p.p[i];
            ++n;
        }
    }
    return n ? sum / n : 0.0;
}

} // namespace amalgam::validation
