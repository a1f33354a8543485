// Kernels and the Tait equation of state against analytic values.
#include <amalgam/fluid/eos.hpp>
#include <amalgam/sph/kernel.hpp>

#include <catch2/catch.hpp>

#include "precision.hpp"

#include <cmath>

using namespace amalgam;
using amalgam::test::tol;

namespace {
const double kPi = 3.14159265358979323846;

// Composite Simpson rule of f over [a, b] with n (even) intervals.
template <class F>
double simpson(F f, double a, double b, int n) {
    const double hh = (b - a) / n;
    double s = f(a) + f(b);
    for (int i = 1; i < n; ++i) s += f(a + i * hh) * (i % 2 ? 4 : 2);
    return s * hh / 3;
}
} // namespace

TEST_CASE("kernels are normalised in 2D and 3D", "[fluid][kernel]") {
    for (KernelType t : {KernelType::CubicSpline, KernelType::WendlandC2}) {
        for (int dim : {2, 3}) {
            const double h = 0.037;
            Kernel k(t, dim, h);
            // the cubic spline has a kink at q = 1: integrate the two pieces separately
            auto f = [&](double r) { return k.W(r) * (dim == 2 ? 2 * kPi * r : 4 * kPi * r * r); };
            const double integral = simpson(f, 0, h, 2000) + simpson(f, h, 2 * h, 2000);
            INFO("kernel " << int(t) << " dim " << dim);
            CHECK(integral == Approx(1.0).epsilon(tol(1e-10, 1e-6)));
            CHECK(k.W(2 * h) == 0.0);
            CHECK(k.W(2.5 * h) == 0.0);
        }
    }
}

TEST_CASE("kernel values at the origin match the closed forms", "[fluid][kernel]") {
    const double h = 0.5;
    CHECK(Kernel(KernelType::CubicSpline, 2, h).W(0) == Approx(10.0 / (7 * kPi * h * h)).epsilon(tol(1e-14, 1e-6)));
    CHECK(Kernel(KernelType::CubicSpline, 3, h).W(0) == Approx(1.0 / (kPi * h * h * h)).epsilon(tol(1e-14, 1e-6)));
    CHECK(Kernel(KernelType::WendlandC2, 2, h).W(0) == Approx(7.0 / (4 * kPi * h * h)).epsilon(tol(1e-14, 1e-6)));
    CHECK(Kernel(KernelType::WendlandC2, 3, h).W(0) == Approx(21.0 / (16 * kPi * h * h * h)).epsilon(tol(1e-14, 1e-6)));
}

TEST_CASE("dW/dr is the derivative of W and the gradient is antisymmetric", "[fluid][kernel]") {
    for (KernelType t : {KernelType::CubicSpline, KernelType::WendlandC2}) {
        for (int dim : {2, 3}) {
            const double h = 0.1;
            Kernel k(t, dim, h);
            for (double q = 0.05; q < 2.0; q += 0.0731) {
                const double r = q * h, e = tol(1e-6, 1e-3) * h;
                const double fd = (k.W(r + e) - k.W(r - e)) / (2 * e);
                INFO("q = " << q);
                CHECK(k.dWdr(r) == Approx(fd).epsilon(tol(1e-6, 1e-3)).margin(tol(1e-9, 1e-4) * k.W(0) / h));
                CHECK(k.dWdr(r) <= 0);
            }
            const Vec3 xij{real(0.031), real(-0.047), real(dim == 3 ? 0.022 : 0.0)};
            const double r = norm(xij);
            const Vec3 gi = k.gradW(xij, r), gj = k.gradW(-xij, r);
            CHECK(gi.x == -gj.x);
            CHECK(gi.y == -gj.y);
            CHECK(gi.z == -gj.z);
            // the gradient points along x_ij with magnitude |dW/dr|
            CHECK(norm(gi) == Approx(std::abs(k.dWdr(r))).epsilon(tol(1e-13, 1e-6)));
            CHECK(dot(gi, xij) < 0);
        }
    }
}

TEST_CASE("lattice sums: partition of unity, zero gradient sum, identity first moment", "[fluid][kernel]") {
    for (KernelType t : {KernelType::CubicSpline, KernelType::WendlandC2}) {
        for (int dim : {2, 3}) {
            // h = 2 dx: lattice sums approach the continuum identities to well under 1%
            const double dx = 0.01, h = 2.0 * dx;
            Kernel k(t, dim, h);
            const double vol = dim == 2 ? dx * dx : dx * dx * dx;
            double sum = k.W(0) * vol;
            Vec3 gsum{};
            double m[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
            const int R = 4;
            for (int a = -R; a <= R; ++a)
                for (int b = -R; b <= R; ++b)
                    for (int c = (dim == 3 ? -R : 0); c <= (dim == 3 ? R : 0); ++c) {
                        if (a == 0 && b == 0 && c == 0) continue;
                        const Vec3 xj{real(a * dx), real(b * dx), real(c * dx)};
                        const Vec3 xij = -xj; // particle i at the origin
                        const double r = norm(xij);
                        sum += k.W(r) * vol;
                        const Vec3 g = k.gradW(xij, r);
                        gsum += vol * g;
                        for (int p = 0; p < 3; ++p)
                            for (int q = 0; q < 3; ++q) m[p][q] += vol * xj[p] * g[q];
                    }
            INFO("kernel " << int(t) << " dim " << dim);
            CHECK(sum == Approx(1.0).epsilon(0.01));
            CHECK(norm(gsum) < tol(1e-12, 1e-4) / h);
            // first moment: sum_j V_j (x_j - x_i) (x) grad_i W_ij = I
            for (int p = 0; p < dim; ++p)
                for (int q = 0; q < dim; ++q) CHECK(m[p][q] == Approx(p == q ? 1.0 : 0.0).margin(0.01));
        }
    }
}

TEST_CASE("Tait equation of state", "[fluid][eos]") {
    const double rho0 = 1000, c0 = 20, gamma = 7;
    TaitEos e(rho0, c0, gamma);
    CHECK(e.B == Approx(rho0 * c0 * c0 / gamma));
    CHECK(e.pressure(rho0) == 0.0);
    CHECK(e.pressure(1.01 * rho0) == Approx(e.B * (std::pow(1.01, 7) - 1)).epsilon(tol(1e-14, 1e-6)));
    CHECK(e.pressure(0.99 * rho0) < 0);
    for (double r : {950.0, 999.0, 1000.0, 1003.0, 1050.0})
        CHECK(e.density(e.pressure(r)) == Approx(r).epsilon(tol(1e-13, 1e-5)));
    CHECK(e.soundSpeed(rho0) == Approx(c0).epsilon(tol(1e-15, 1e-6)));
    // c^2 = dp/drho, by a central difference whose step the build's real resolves (float's
    // spacing at 1020 is 6e-5: a step of 0.1 leaves a rounding error of about 1e-5 relative
    // and a truncation error of (d/r)^2 gamma^2 ~ 5e-7)
    const double r = 1020, d = tol(1e-4, 1e-1);
    const double dpdr = (e.pressure(r + d) - e.pressure(r - d)) / (2 * d);
    CHECK(e.soundSpeed(r) * e.soundSpeed(r) == Approx(dpdr).epsilon(tol(1e-7, 1e-2)));
    // hydrostatic pressure at depth 1 m in water gives the density the scene builder uses
    const double p = rho0 * 9.81 * 1.0;
    CHECK(e.density(p) == Approx(rho0 * std::pow(1 + gamma * p / (rho0 * c0 * c0), 1 / gamma)).epsilon(tol(1e-14, 1e-6)));
}
