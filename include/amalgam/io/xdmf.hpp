// SPDX-License-Identifier: BSD-3-Clause
//! \file xdmf.hpp
//! \brief XDMF 2 text for particle clouds (Polyvertex grids), generated from OutputLayout.
//!
//! Shape (see style.md section 3): `Xdmf Version="2.0"` -> `Domain` -> one `Uniform` grid
//! per output with `Time`, `Topology Polyvertex`, `Geometry XYZ` (N x 3) and one
//! `Attribute Center="Node"` per further dataset. HDF5 paths are `<file basename>:/<name>`,
//! relative to the .xmf. The master wraps the grids in a Temporal collection.
#pragma once

#include <amalgam/io/output_layout.hpp>
#include <amalgam/solver/run_state.hpp>

#include <string>
#include <vector>

namespace amalgam {

struct XdmfStep {
    OutputRecord record; //!< file (basename), time, step, n_particles
    OutputLayout layout; //!< the datasets that file holds
};

//! The `<Grid GridType="Uniform">` element of one output, each line indented by `indent` spaces.
std::string xdmfGrid(const XdmfStep& s, int indent);

//! A stand-alone .xmf for one output (one Uniform grid).
std::string xdmfStepDocument(const XdmfStep& s);

//! The master .xmf: a Temporal collection of every step's Uniform grid, in the given order.
std::string xdmfMasterDocument(const std::vector<XdmfStep>& steps, const std::string& name = "particles");

//! Shortest decimal text that reads back as exactly `v` (%.15g, else %.17g).
std::string formatExactDouble(double v);

} // namespace amalgam
