// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/gpu/time_step.hpp>

#include <algorithm>
#include <cmath>

namespace amalgam {

double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double vmax, double amax,
                          std::string& limiter) {
    // Same arithmetic, in the same order, as Simulation::computeTimeStep.
    const real h = fp.kernel.h;
    double cmax = 0, dt_visc = 1e300;
    for (int m = 0; m < fp.n_materials; ++m) {
        cmax = std::max(cmax, double(fp.eos[m].c0));
        if (fp.mu[m] > 0)
            dt_visc = std::min(dt_visc, double(cfg.time.cfl_viscous) * h * h * fp.eos[m].rho0 / fp.mu[m]);
    }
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

} // namespace amalgam
