// SPDX-License-Identifier: BSD-3-Clause
//! \file output_layout.hpp
//! \brief What one viewing-output file holds: one `OutputDataset` per HDF5 dataset.
//!
//! The writer creates the HDF5 datasets from this table and the XDMF text is generated from
//! the same table (see xdmf.hpp), so the XML `Dimensions` / `NumberType` / `Precision` can
//! not drift from the heavy data.
#pragma once

#include <amalgam/deck/config.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace amalgam {

enum class NumberType { Float, Int };

struct OutputDataset {
    std::string name;          //!< dataset name in the file's root group ("x", "v", "rho", ...)
    std::string unit;          //!< `unit` attribute ("1" for dimensionless / integer labels)
    std::string description;   //!< `description` attribute
    NumberType number{NumberType::Float};
    int precision{8};          //!< bytes per value: 4 or 8
    int components{1};         //!< 1: shape (N); 3 or 6: shape (N, 3) / (N, 6)
    std::string xdmf_type;     //!< XDMF AttributeType (Scalar, Vector, Tensor6, GlobalId); "" for geometry
    std::vector<std::string> sources; //!< Particles field per component (e.g. vx, vy, vz)
};

struct OutputLayout {
    int dim{3};
    //! datasets[0] is always the geometry `x` (N x 3, interleaved, z = 0 in 2D).
    std::vector<OutputDataset> datasets;
};

//! Names accepted in `output.fields` (position `x` is always written and may be omitted).
std::vector<std::string> outputFieldNames();

//! The layout a deck asks for: `x`, then `output.fields` in deck order (duplicates dropped).
//! Throws std::invalid_argument on a name not in outputFieldNames().
OutputLayout makeOutputLayout(const Config& cfg);

//! XDMF AttributeType for a dataset: Vector for 3 components, Tensor6 for 6 (symmetric tensor,
//! xx xy xz yy yz zz), GlobalId for `id`, else Scalar.
std::string xdmfAttributeType(const std::string& name, int components);

//! `<prefix>_<NNNNNN>` (index zero-padded to 6 digits; more digits past 999999).
std::string outputStem(const std::string& prefix, long index);

} // namespace amalgam
