// SPDX-License-Identifier: BSD-3-Clause
//! \file time_step.hpp
//! \brief The adaptive time step from the global maxima of |v| and |a|: the acoustic, force,
//! viscous and dt_max limits, host-only. Simulation::computeTimeStep reduces the maxima on the
//! CPU and calls it; a backend that reduces them elsewhere (the GPU) calls it too, so both get
//! the same dt from the same maxima.
#pragma once

#include <amalgam/deck/config.hpp>
#include <amalgam/fluid/interact.hpp>

#include <string>

namespace amalgam {

//! dt for the maxima vmax = max |v|, amax = max |a| over the moving particles (fluids and
//! solids, all ranks), with cmax the largest signal speed (max(c0, c_P) over the materials).
//! `limiter` gets "acoustic", "force", "viscous" or "dt_max".
double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double cmax, double vmax, double amax,
                          std::string& limiter);

//! The same with cmax = maxSignalSpeed(cfg) (solid_stages.hpp): c0 of fluids, c_P of solids.
double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double vmax, double amax,
                          std::string& limiter);

} // namespace amalgam
