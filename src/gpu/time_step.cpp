// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include <algorithm>
#include <cmath>

namespace amalgam {

double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double cmax, double vmax, double amax,
                          std::string& limiter) {
    const real h = fp.kernel.h;
    double dt_visc = 1e300;
    for (int m = 0; m < fp.n_materials; ++m)
        if (fp.mu[m] > 0)
            dt_visc = std::min(dt_visc, double(cfg.time.cfl_viscous) * h * h * fp.eos[m].rho0 / fp.mu[m]);
    double dt = cfg.time.cfl_acoustic * h / (cmax + vmax);
    limiter = "acoustic";
    if (amax > 0) {
        const double dt_f = cfg.time.cfl_force * std::sqrt(h / amax);
        if (dt_f < dt) {
            dt = dt_f;
            limiter = "force";
        }
    }
    if (dt_visc < dt) {
        dt = dt_visc;
        limiter = "viscous";
    }
    if (cfg.time.dt_max < dt) {
        dt = cfg.time.dt_max;
        limiter = "dt_max";
    }
    return dt;
}

double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double vmax, double amax,
                          std::string& limiter) {
    return timeStepFromMaxima(cfg, fp, maxSignalSpeed(cfg), vmax, amax, limiter);
}

} // namespace amalgam
