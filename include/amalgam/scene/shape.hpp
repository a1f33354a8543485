// SPDX-License-Identifier: BSD-3-Clause
//! \file shape.hpp
//! \brief Constructive solid geometry for bodies: boxes, spheres, cylinders, their unions and
//! differences. Host-only (used at set-up time to sample particles on a lattice).
#pragma once

#include <amalgam/core/types.hpp>

#include <vector>

namespace amalgam {

struct Shape {
    enum class Kind { Box, Sphere, Cylinder, Union, Difference };
    Kind kind{Kind::Box};
    Vec3 lower{}, upper{};   //!< Box: corners [m]
    Vec3 center{};           //!< Sphere: centre; Cylinder: centre of the base disc [m]
    real radius{0};          //!< Sphere, Cylinder [m]
    real length{0};          //!< Cylinder: length along its axis [m]
    int axis{2};             //!< Cylinder: axis 0=x, 1=y, 2=z (in 2D a cylinder is a disc, axis ignored)
    std::vector<Shape> children; //!< Union: any inside; Difference: inside first, outside the rest

    //! Point membership. `dim` is 2 or 3; in 2D the z coordinate is ignored.
    bool contains(const Vec3& p, int dim) const {
        switch (kind) {
        case Kind::Box:
            for (int d = 0; d < dim; ++d)
                if (p[d] < lower[d] || p[d] > upper[d]) return false;
            return true;
        case Kind::Sphere: {
            real r2 = 0;
            for (int d = 0; d < dim; ++d) r2 += (p[d] - center[d]) * (p[d] - center[d]);
            return r2 <= radius * radius;
        }
        case Kind::Cylinder: {
            if (dim == 2) { // a disc in the xy-plane
                real r2 = (p.x - center.x) * (p.x - center.x) + (p.y - center.y) * (p.y - center.y);
                return r2 <= radius * radius;
            }
            real along = p[axis] - center[axis];
            if (along < 0 || along > length) return false;
            real r2 = 0;
            for (int d = 0; d < 3; ++d)
                if (d != axis) r2 += (p[d] - center[d]) * (p[d] - center[d]);
            return r2 <= radius * radius;
        }
        case Kind::Union:
            for (const auto& c : children)
                if (c.contains(p, dim)) return true;
            return false;
        case Kind::Difference:
            if (children.empty() || !children[0].contains(p, dim)) return false;
            for (std::size_t i = 1; i < children.size(); ++i)
                if (children[i].contains(p, dim)) return false;
            return true;
        }
        return false;
    }
};

} // namespace amalgam
