// The fluid pair sums (fluidPairOf) against closed forms, and the lean pair policy against the
// run-time one, bitwise.
#include <amalgam/fluid/interact.hpp>

#include <catch2/catch.hpp>

#include "precision.hpp"

#include <cmath>
#include <cstring>
#include <random>

using namespace amalgam;
using amalgam::test::tol;

namespace {

// Water-like parameters of the SPHERIC deck (dx 0.02, h = 2 dx, Wendland, delta 0.1).
FluidParams spheric(int materials = 1) {
    FluidParams P;
    const real h = real(0.04);
    P.kernel = Kernel(KernelType::WendlandC2, 3, h);
    P.support2 = P.kernel.support() * P.kernel.support();
    P.eta2 = real(0.01) * h * h;
    P.av_alpha = real(0.02);
    P.delta = real(0.1);
    P.g = Vec3{0, real(-9.81), 0};
    P.n_materials = materials;
    for (int m = 0; m < materials; ++m) P.eos[m] = TaitEos(1000, 35, 7);
    return P;
}

FluidPoint point(const FluidParams& P, Vec3 v, real rho, real m, std::int32_t kind, std::int32_t material = 0) {
    FluidPoint a;
    a.v = v;
    a.rho = rho;
    a.p = P.eos[material].pressure(rho);
    a.m = m;
    a.kind = kind;
    a.material = material;
    fluidPointQuotients(P, a);
    return a;
}

bool sameBits(real a, real b) { return std::memcmp(&a, &b, sizeof(real)) == 0; }

} // namespace

TEST_CASE("leanPairsApply: the Wendland kernel, one sound speed, no viscosity", "[fluid]") {
    FluidParams P = spheric();
    CHECK(leanPairsApply(P));
    FluidParams cubic = P;
    cubic.kernel = Kernel(KernelType::CubicSpline, 3, P.kernel.h);
    CHECK_FALSE(leanPairsApply(cubic));
    FluidParams viscous = P;
    setViscosity(viscous, 0, real(1e-3));
    CHECK_FALSE(leanPairsApply(viscous));
    FluidParams two = spheric(2); // two materials of one sound speed (e.g. water and walls)
    CHECK(leanPairsApply(two));
    two.eos[1] = TaitEos(2000, 50, 7);
    CHECK_FALSE(leanPairsApply(two));
}

TEST_CASE("fluidPairOf: continuity and pressure terms of a pair against the closed forms", "[fluid]") {
    FluidParams P = spheric();
    P.av_alpha = 0; // receding or not, no artificial viscosity
    P.delta = 0;
    const real m = real(8e-3);
    const FluidPoint I = point(P, Vec3{real(0.1), 0, 0}, real(1002), m, kFluid);
    const FluidPoint J = point(P, Vec3{real(-0.2), real(0.05), 0}, real(1001), m, kFluid);
    const Vec3 xij{real(0.03), real(-0.02), real(0.01)};
    const real r2 = dot(xij, xij), r = std::sqrt(r2);
    FluidAccum acc;
    fluidPairOf(P, I, J, xij, r2, acc);
    // grad_i W = x_ij / r dW/dr
    const real dw = P.kernel.dWdr(r);
    const Vec3 gw = xij * (dw / r);
    const Vec3 vij{I.v.x - J.v.x, I.v.y - J.v.y, I.v.z - J.v.z};
    CHECK(acc.drho == Approx(m * dot(vij, gw)).epsilon(tol(1e-12, 1e-5)));
    const real coef = I.p / (I.rho * I.rho) + J.p / (J.rho * J.rho);
    CHECK(acc.a.x == Approx(-m * coef * gw.x).epsilon(tol(1e-12, 1e-5)));
    CHECK(acc.a.y == Approx(-m * coef * gw.y).epsilon(tol(1e-12, 1e-5)));
    CHECK(acc.a.z == Approx(-m * coef * gw.z).epsilon(tol(1e-12, 1e-5)));
}

TEST_CASE("fluidPairOf<LeanPairs> gives fluidPairOf<RuntimePairs>'s bits where leanPairsApply holds", "[fluid]") {
    // two materials of one sound speed, fluid and wall neighbours, approaching and receding
    // pairs, every distance up to the support: the artificial viscosity, the density diffusion
    // and the kernel's edge all run
    const FluidParams P = spheric(2);
    REQUIRE(leanPairsApply(P));
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    const real support = P.kernel.support();
    int approaching = 0, compared = 0;
    for (int k = 0; k < 20000; ++k) {
        const Vec3 xij{real(u(rng) * support), real(u(rng) * support), real(u(rng) * support)};
        const real r2 = dot(xij, xij);
        if (r2 >= P.support2 || r2 == 0) continue;
        const FluidPoint I = point(P, Vec3{real(u(rng)), real(u(rng)), real(u(rng))}, real(1000 + 5 * u(rng)),
                                   real(8e-3), kFluid, k % 2);
        const FluidPoint J = point(P, Vec3{real(u(rng)), real(u(rng)), real(u(rng))}, real(1000 + 5 * u(rng)),
                                   real(8e-3), k % 3 == 0 ? kBoundary : kFluid, (k / 2) % 2);
        FluidAccum a, b;
        fluidPairOf<RuntimePairs>(P, I, J, xij, r2, a);
        fluidPairOf<LeanPairs>(P, I, J, xij, r2, b);
        approaching += dot(Vec3{I.v.x - J.v.x, I.v.y - J.v.y, I.v.z - J.v.z}, xij) < 0;
        ++compared;
        INFO("pair " << k);
        REQUIRE(sameBits(a.a.x, b.a.x));
        REQUIRE(sameBits(a.a.y, b.a.y));
        REQUIRE(sameBits(a.a.z, b.a.z));
        REQUIRE(sameBits(a.drho, b.drho));
    }
    CHECK(compared > 5000);
    CHECK(approaching > compared / 4);
}
