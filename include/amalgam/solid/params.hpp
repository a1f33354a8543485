// SPDX-License-Identifier: BSD-3-Clause
//! \file params.hpp
//! \brief Parameters of the elastoplastic (Drucker-Prager) solid: elastic moduli (eq. 7),
//! cone constants, switches for the two return mappings, material presets and a stiffness
//! / time-step check. See docs/model.md section 2 and docs/architecture/solid.md.
//!
//! Conventions: angles in radians inside SolidParams (presets take degrees), stresses and
//! moduli in Pa. Stress is positive in tension, sigma = -p I + s, p > 0 in compression.
//! Yield function f = sqrt(J2) - 3 alpha p - gamma_dp, plastic potential g = sqrt(J2) - 3 beta p.
//!
//! Workflow: take a preset (or a default SolidParams), change any input field (E, nu, phi,
//! psi, cohesion, cone, switches), then call updateDerived() to recompute K, G, alpha, beta,
//! gamma_dp. The derived fields may also be overwritten by hand after updateDerived().
#pragma once

#include <amalgam/core/hd.hpp>
#include <amalgam/core/types.hpp>

#include <cmath>
#include <string>

namespace amalgam {
namespace solid {

constexpr real kPi = real(3.14159265358979323846);
AMALGAM_HD_INLINE real degToRad(real deg) { return deg * (kPi / real(180)); }
AMALGAM_HD_INLINE real radToDeg(real rad) { return rad * (real(180) / kPi); }

//! Which Drucker-Prager cone is fitted to Mohr-Coulomb (phi, cohesion).
enum class DPCone : int {
    //! 3D, circumscribed cone through the compression meridian (Chen et al. 2012 form of
    //! model.md): alpha = 2 sin(phi) / (sqrt3 (3 - sin phi)), gamma = 6 c cos(phi) / (sqrt3 (3 - sin phi)).
    Compression3D = 0,
    //! 2D plane strain fit of Bui et al. 2008: alpha = tan(phi) / sqrt(9 + 12 tan^2 phi),
    //! gamma = 3 c / sqrt(9 + 12 tan^2 phi). (Identical to the cone inscribed in the MC pyramid.)
    PlaneStrainBui2008 = 1,
    //! 3D cone through the extension meridian (optional extra):
    //! alpha = 2 sin(phi) / (sqrt3 (3 + sin phi)), gamma = 6 c cos(phi) / (sqrt3 (3 + sin phi)).
    Extension3D = 2,
};

//! Default relative yield tolerance: |f| below tol * (sqrt(J2) + 3 alpha |p| + |gamma|) counts
//! as "on the surface" when deciding whether the plastic multiplier is active.
constexpr real kDefaultYieldRelTol = sizeof(real) == 8 ? real(1e-10) : real(1e-5);

struct SolidParams {
    // --- elastic moduli (E, nu inputs; K, G derived by eq. 7)
    real E{real(1e5)};  //!< Young's modulus [Pa]
    real nu{real(0.3)}; //!< Poisson ratio, -1 < nu < 0.5
    real K{0};          //!< bulk modulus [Pa] (derived)
    real G{0};          //!< shear modulus [Pa] (derived)
    // --- Mohr-Coulomb inputs
    real phi{0};      //!< friction angle [rad]
    real psi{0};      //!< dilatancy angle [rad] (0 in the paper; psi = phi is associated flow)
    real cohesion{0}; //!< cohesion k_c [Pa]
    // --- Drucker-Prager cone constants (derived from phi, psi, cohesion and cone)
    real alpha{0};    //!< friction coefficient of f
    real beta{0};     //!< dilatancy coefficient of g
    real gamma_dp{0}; //!< cohesion term of f [Pa]
    // --- switches
    bool tension_cracking{false}; //!< return mapping (9)-(10): shift p to the apex
    bool stress_scaling{false};   //!< return mapping (11)-(13): scale s back to the cone
    bool plasticity{false};       //!< flow rule: lambda_dot term of eq. (5) active
    DPCone cone{DPCone::Compression3D};
    real yield_rel_tol{kDefaultYieldRelTol};
};

//! Eq. (7): K = E / (3 (1 - 2 nu)). Returns +inf for nu >= 0.5 (incompressible limit).
AMALGAM_HD_INLINE real bulkModulus(real E, real nu) {
    const real d = 3 * (1 - 2 * nu);
    return d > 0 ? E / d : real(HUGE_VAL);
}
//! Eq. (7): G = E / (2 (1 + nu)).
AMALGAM_HD_INLINE real shearModulus(real E, real nu) { return E / (2 * (1 + nu)); }

struct ConeConstants {
    real alpha{0}, beta{0}, gamma_dp{0};
};

//! Cone constants for friction angle phi, dilatancy psi (radians) and cohesion c.
AMALGAM_HD_INLINE ConeConstants coneConstants(DPCone cone, real phi, real psi, real c) {
    ConeConstants k;
    const real sqrt3 = std::sqrt(real(3));
    switch (cone) {
    case DPCone::PlaneStrainBui2008: {
        const real tp = std::tan(phi), tq = std::tan(psi);
        const real dp = std::sqrt(9 + 12 * tp * tp);
        k.alpha = tp / dp;
        k.beta = tq / std::sqrt(9 + 12 * tq * tq);
        k.gamma_dp = 3 * c / dp;
        break;
    }
    case DPCone::Extension3D: {
        const real sp = std::sin(phi), sq = std::sin(psi);
        k.alpha = 2 * sp / (sqrt3 * (3 + sp));
        k.beta = 2 * sq / (sqrt3 * (3 + sq));
        k.gamma_dp = 6 * c * std::cos(phi) / (sqrt3 * (3 + sp));
        break;
    }
    case DPCone::Compression3D:
    default: {
        const real sp = std::sin(phi), sq = std::sin(psi);
        k.alpha = 2 * sp / (sqrt3 * (3 - sp));
        k.beta = 2 * sq / (sqrt3 * (3 - sq));
        k.gamma_dp = 6 * c * std::cos(phi) / (sqrt3 * (3 - sp));
        break;
    }
    }
    return k;
}

//! Recompute K, G (eq. 7) and alpha, beta, gamma_dp from the inputs. Returns false when the
//! elastic inputs are invalid (E <= 0, nu <= -1 or nu >= 0.5); the fields are still filled
//! (K = +inf for nu >= 0.5) so that checkStiffness() can name the problem.
AMALGAM_HD_INLINE bool updateDerived(SolidParams& p) {
    p.K = bulkModulus(p.E, p.nu);
    p.G = shearModulus(p.E, p.nu);
    const ConeConstants k = coneConstants(p.cone, p.phi, p.psi, p.cohesion);
    p.alpha = k.alpha;
    p.beta = k.beta;
    p.gamma_dp = k.gamma_dp;
    return p.E > 0 && p.nu > -1 && p.nu < real(0.5);
}

//! P-wave speed c_P = sqrt((K + 4G/3) / rho) (validation.md 6.1, solid CFL).
AMALGAM_HD_INLINE real pWaveSpeed(const SolidParams& p, real rho) {
    return std::sqrt((p.K + real(4) / 3 * p.G) / rho);
}
//! Bulk sound speed sqrt(K / rho).
AMALGAM_HD_INLINE real bulkWaveSpeed(const SolidParams& p, real rho) { return std::sqrt(p.K / rho); }
//! Acoustic time-step limit dt = cfl h / c_P.
AMALGAM_HD_INLINE real solidTimeStep(const SolidParams& p, real rho, real h, real cfl = real(0.25)) {
    return cfl * h / pWaveSpeed(p, rho);
}

enum class StiffnessStatus : int {
    Ok = 0,
    BadYoungModulus,   //!< E <= 0
    PoissonTooLow,     //!< nu <= -1
    PoissonNotBelowHalf, //!< nu >= 0.5: incompressible limit, K infinite
    BadDensity,        //!< rho <= 0
    TimeStepTooSmall,  //!< cfl h / c_P < dt_min
};

//! Device-friendly stiffness check (see checkStiffness for the host message).
AMALGAM_HD_INLINE StiffnessStatus stiffnessStatus(const SolidParams& p, real rho, real h, real dt_min,
                                                   real cfl = real(0.25)) {
    if (!(p.E > 0)) return StiffnessStatus::BadYoungModulus;
    if (!(p.nu > -1)) return StiffnessStatus::PoissonTooLow;
    if (!(p.nu < real(0.5))) return StiffnessStatus::PoissonNotBelowHalf;
    if (!(rho > 0)) return StiffnessStatus::BadDensity;
    if (solidTimeStep(p, rho, h, cfl) < dt_min) return StiffnessStatus::TimeStepTooSmall;
    return StiffnessStatus::Ok;
}

//! Host-only: empty string when fine, else a message naming the limit that is hit.
//! K and G are taken from p (call updateDerived first).
inline std::string checkStiffness(const SolidParams& p, real rho, real h, real dt_min,
                                  real cfl = real(0.25)) {
    switch (stiffnessStatus(p, rho, h, dt_min, cfl)) {
    case StiffnessStatus::Ok: return {};
    case StiffnessStatus::BadYoungModulus:
        return "solid: Young's modulus E = " + std::to_string(p.E) + " must be > 0";
    case StiffnessStatus::PoissonTooLow:
        return "solid: Poisson ratio nu = " + std::to_string(p.nu) + " must be > -1";
    case StiffnessStatus::PoissonNotBelowHalf:
        return "solid: Poisson ratio nu = " + std::to_string(p.nu) +
               " must be < 0.5 (incompressible limit: K = E/(3(1-2nu)) is infinite or negative)";
    case StiffnessStatus::BadDensity:
        return "solid: density rho = " + std::to_string(rho) + " must be > 0";
    case StiffnessStatus::TimeStepTooSmall: {
        const real c = pWaveSpeed(p, rho);
        return "solid: time step limit dt = cfl*h/c_P = " + std::to_string(cfl) + "*" +
               std::to_string(h) + "/" + std::to_string(c) + " = " +
               std::to_string(solidTimeStep(p, rho, h, cfl)) + " s is below dt_min = " +
               std::to_string(dt_min) + " s (P-wave speed c_P = sqrt((K+4G/3)/rho) too high: " +
               "lower E or nu, or raise dt_min)";
    }
    }
    return "solid: unknown stiffness status";
}

// ------------------------------------------------------------------ presets
//! Presets are starting points: every field can be changed afterwards (then call
//! updateDerived). Each takes the cone to use (PlaneStrainBui2008 for 2D runs).
//! Constants are our choices, documented in docs/architecture/solid.md ("Presets").

enum class SolidPreset : int { ElasticJelly, PlasticJelly, DrySand20, DrySand30, DrySand40, WetSand, CohesiveSoil };

//! A preset from its constants: psi = 0; `plastic` switches the flow rule and both return
//! mappings on together.
AMALGAM_HD_INLINE SolidParams makePreset(real E, real nu, real phi_deg, real cohesion, bool plastic, DPCone cone) {
    SolidParams p;
    p.E = E;
    p.nu = nu;
    p.phi = degToRad(phi_deg);
    p.psi = 0;
    p.cohesion = cohesion;
    p.cone = cone;
    p.plasticity = plastic;
    p.tension_cracking = plastic;
    p.stress_scaling = plastic;
    updateDerived(p);
    return p;
}

//! Elastic jelly: E = 1e5 Pa, nu = 0.3, no yield (plasticity and both return mappings off).
AMALGAM_HD_INLINE SolidParams presetElasticJelly(DPCone cone = DPCone::Compression3D) {
    return makePreset(real(1e5), real(0.3), 0, 0, false, cone);
}

//! Plastic jelly: E = 1e5 Pa, nu = 0.3, phi = 10 deg, psi = 0, cohesion 2 kPa; flow rule
//! and both return mappings on. Yields at ~6 % shear strain.
AMALGAM_HD_INLINE SolidParams presetPlasticJelly(DPCone cone = DPCone::Compression3D) {
    return makePreset(real(1e5), real(0.3), 10, real(2e3), true, cone);
}

//! Dry (cohesionless) sand: E = 3.537e5 Pa, nu = 0.3 (Klar et al. 2016 elastic constants),
//! friction angle phi_deg (presets use 20, 30, 40), psi = 0, cohesion 0; flow rule and both
//! return mappings on.
AMALGAM_HD_INLINE SolidParams presetDrySand(real phi_deg = 30, DPCone cone = DPCone::Compression3D) {
    return makePreset(real(3.537e5), real(0.3), phi_deg, 0, true, cone);
}

//! Wet sand: as dry sand with phi = 30 deg and an apparent (capillary) cohesion of 1 kPa.
AMALGAM_HD_INLINE SolidParams presetWetSand(DPCone cone = DPCone::Compression3D) {
    SolidParams p = presetDrySand(30, cone);
    p.cohesion = real(1e3);
    updateDerived(p);
    return p;
}

//! Cohesive soil (clay-like): E = 1.8e6 Pa, nu = 0.3, phi = 20 deg, psi = 0, cohesion 5 kPa;
//! flow rule and both return mappings on.
AMALGAM_HD_INLINE SolidParams presetCohesiveSoil(DPCone cone = DPCone::Compression3D) {
    return makePreset(real(1.8e6), real(0.3), 20, real(5e3), true, cone);
}

AMALGAM_HD_INLINE SolidParams solidPreset(SolidPreset which, DPCone cone = DPCone::Compression3D) {
    switch (which) {
    case SolidPreset::ElasticJelly: return presetElasticJelly(cone);
    case SolidPreset::PlasticJelly: return presetPlasticJelly(cone);
    case SolidPreset::DrySand20: return presetDrySand(20, cone);
    case SolidPreset::DrySand30: return presetDrySand(30, cone);
    case SolidPreset::DrySand40: return presetDrySand(40, cone);
    case SolidPreset::WetSand: return presetWetSand(cone);
    case SolidPreset::CohesiveSoil: return presetCohesiveSoil(cone);
    }
    return presetElasticJelly(cone);
}

//! Suggested rest density [kg/m^3] for a preset (the particle/material density of the run is
//! authoritative; this only documents what the preset was chosen for).
AMALGAM_HD_INLINE real presetReferenceDensity(SolidPreset which) {
    switch (which) {
    case SolidPreset::ElasticJelly:
    case SolidPreset::PlasticJelly: return real(1000);
    case SolidPreset::DrySand20:
    case SolidPreset::DrySand30:
    case SolidPreset::DrySand40:
    case SolidPreset::WetSand: return real(2200);
    case SolidPreset::CohesiveSoil: return real(1800);
    }
    return real(1000);
}

//! Host-only: preset from its deck name ("elastic_jelly", "plastic_jelly", "dry_sand_20",
//! "dry_sand_30", "dry_sand_40", "wet_sand", "cohesive_soil"). Returns false if unknown.
inline bool solidPresetFromName(const std::string& name, SolidPreset& out) {
    struct Entry {
        const char* name;
        SolidPreset preset;
    };
    static const Entry table[] = {
        {"elastic_jelly", SolidPreset::ElasticJelly}, {"plastic_jelly", SolidPreset::PlasticJelly},
        {"dry_sand_20", SolidPreset::DrySand20},      {"dry_sand_30", SolidPreset::DrySand30},
        {"dry_sand_40", SolidPreset::DrySand40},      {"wet_sand", SolidPreset::WetSand},
        {"cohesive_soil", SolidPreset::CohesiveSoil},
    };
    for (const Entry& e : table)
        if (name == e.name) {
            out = e.preset;
            return true;
        }
    return false;
}

} // namespace solid
} // namespace amalgam
