// SPDX-License-Identifier: BSD-3-Clause
//! \file eos.hpp
//! \brief Tait's equation of state (Becker & Teschner 2007): p = B((rho/rho0)^gamma - 1).
#pragma once

#include <amalgam/core/types.hpp>

namespace amalgam {

struct TaitEos {
    real rho0{1000};
    real c0{10};
    real gamma{7};
    real B{0}; //!< rho0 c0^2 / gamma

    TaitEos() = default;
    TaitEos(real rho0_, real c0_, real gamma_) : rho0(rho0_), c0(c0_), gamma(gamma_) {
        B = rho0 * c0 * c0 / gamma;
    }

    AMALGAM_HD_INLINE real pressure(real rho) const {
        return B * (std::pow(rho / rho0, gamma) - 1);
    }
    //! Inverse: the density that gives pressure p.
    AMALGAM_HD_INLINE real density(real p) const {
        return rho0 * std::pow(p / B + 1, real(1) / gamma);
    }
    //! Sound speed c(rho) = sqrt(dp/drho).
    AMALGAM_HD_INLINE real soundSpeed(real rho) const {
        return c0 * std::pow(rho / rho0, (gamma - 1) / 2);
    }
};

} // namespace amalgam
