// SPDX-License-Identifier: BSD-3-Clause
//! \file build.hpp
//! \brief Sampling of the deck's bodies on a lattice of spacing dx.
#pragma once

#include <amalgam/comm/communicator.hpp>
#include <amalgam/deck/config.hpp>
#include <amalgam/particles/particles.hpp>

namespace amalgam {

//! Fills `p` with this rank's share of the scene. Lattice points sit at
//! lower + (i + 1/2) dx in every dimension; each point belongs to the first body (deck order)
//! whose shape contains it. Mass = initial density * dx^dim; a `hydrostatic` fluid body starts
//! with p = rho0 |g| depth and the Tait density for it. Ids follow lattice order and are
//! global: rank r keeps a contiguous block of ids. Solid bodies give kSolid particles
//! (kFixedSolid when `fixed`, at rest) and set p.solid_enabled, which allocates the solid
//! fields (zero stress at the start).
void buildScene(const Config& cfg, const Communicator& comm, Particles& p);

//! Number of particles each body of the deck gets (all ranks), for reports and tests.
std::vector<std::size_t> countBodyParticles(const Config& cfg);

} // namespace amalgam
