// Tolerances that follow the build's precision: tests assert the tight bound in double and
// a bound scaled to float's 24-bit mantissa in single precision builds.
#pragma once

#include <amalgam/core/types.hpp>

namespace amalgam::test {

//! `dp` in a double build, `sp` in a single-precision build.
constexpr double tol(double dp, double sp) { return sizeof(real) == sizeof(double) ? dp : sp; }

} // namespace amalgam::test
