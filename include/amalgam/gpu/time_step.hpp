// SPDX-License-Identifier: BSD-3-Clause
//! \file time_step.hpp
//! \brief The adaptive time step from the global maxima of |v| and |a|: the formula of
//! Simulation::computeTimeStep (acoustic, force, viscous and dt_max limits), host-only, so a
//! backend that reduces the maxima elsewhere (the GPU) computes the same dt.
#pragma once

#include <amalgam/deck/config.hpp>
#include <amalgam/fluid/interact.hpp>

#include <string>

namespace amalgam {

//! dt for the maxima vmax = max |v|, amax = max |a| over fluid particles (all ranks).
//! `limiter` gets "acoustic", "force", "viscous" or "dt_max".
double timeStepFromMaxima(const Config& cfg, const FluidParams& fp, double vmax, double amax,
                          std::string& limiter);

} // namespace amalgam
