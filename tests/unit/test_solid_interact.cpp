// Solid pair functors: velocity gradient, stress divergence, artificial stress, kind filters.
#include <amalgam/solid/interact.hpp>

#include <catch2/catch.hpp>

#include "precision.hpp"

#include <vector>

using namespace amalgam;
using namespace amalgam::solid;
using amalgam::test::tol;

namespace {

// A 2D or 3D lattice around particle 0 at the origin; every particle solid, rho = 1000.
struct Lattice {
    int dim;
    double dx, h;
    Kernel K;
    std::vector<real> x, y, z, vx, vy, vz, rho, p, m, zero;
    std::vector<std::int32_t> kind, material;
    std::vector<real> s[6], R[6];
    Lattice(int d, double dx_, double hfac) : dim(d), dx(dx_), h(hfac * dx_), K(KernelType::WendlandC2, d, h) {
        const int n = 5;
        auto add = [&](double a, double b, double c) {
            x.push_back(a); y.push_back(b); z.push_back(c);
        };
        add(0, 0, 0);
        for (int i = -n; i <= n; ++i)
            for (int j = -n; j <= n; ++j)
                for (int k = (d == 3 ? -n : 0); k <= (d == 3 ? n : 0); ++k)
                    if (i || j || k) add(i * dx, j * dx, k * dx);
        const std::size_t N = x.size();
        vx.assign(N, 0); vy.assign(N, 0); vz.assign(N, 0);
        rho.assign(N, 1000); p.assign(N, 0);
        m.assign(N, 1000 * (d == 2 ? dx * dx : dx * dx * dx));
        zero.assign(N, 0);
        kind.assign(N, kSolid);
        material.assign(N, 0);
        for (auto& c : s) c.assign(N, 0);
        for (auto& c : R) c.assign(N, 0);
    }
    FluidView view() const {
        return FluidView{x.data(), y.data(), z.data(), vx.data(), vy.data(), vz.data(), rho.data(), p.data(),
                         m.data(), kind.data(), material.data(), zero.data(), zero.data(), zero.data()};
    }
    SymField field(std::vector<real>* c) { return SymField{{c[0].data(), c[1].data(), c[2].data(), c[3].data(), c[4].data(), c[5].data()}}; }
    template <class F>
    void neighbours(F f) const {
        for (std::uint32_t j = 1; j < x.size(); ++j) {
            const Vec3 xij{x[0] - x[j], y[0] - y[j], z[0] - z[j]};
            const real r = norm(xij);
            if (r < K.support()) f(j, xij, r, K.gradW(xij, r));
        }
    }
};

} // namespace

TEST_CASE("velocity gradient of a linear field is A times the kernel's first moment", "[solid][interact]") {
    for (int dim : {2, 3}) {
        Lattice L(dim, 0.01, 2.0);
        double A[3][3] = {{0.3, -1.2, 0.5}, {2.0, 0.1, -0.7}, {0.4, 0.9, -0.2}};
        if (dim == 2) { A[0][2] = A[1][2] = A[2][0] = A[2][1] = A[2][2] = 0; }
        for (std::size_t j = 0; j < L.x.size(); ++j) {
            const double X[3] = {L.x[j], L.y[j], L.z[j]};
            L.vx[j] = A[0][0] * X[0] + A[0][1] * X[1] + A[0][2] * X[2] + 0.7; // plus a uniform drift
            L.vy[j] = A[1][0] * X[0] + A[1][1] * X[1] + A[1][2] * X[2] - 0.2;
            L.vz[j] = A[2][0] * X[0] + A[2][1] * X[1] + A[2][2] * X[2];
        }
        Mat3 grad{}, M{};
        const FluidView V = L.view();
        L.neighbours([&](std::uint32_t j, const Vec3& xij, real, const Vec3& gw) {
            velocityGradientPair(V, 0, j, gw, grad);
            const double vol = L.m[j] / L.rho[j];
            for (int c = 0; c < 3; ++c)
                for (int b = 0; b < 3; ++b) M(c, b) += vol * (-xij[c]) * gw[b];
        });
        for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
                double am = 0;
                for (int c = 0; c < 3; ++c) am += A[a][c] * M(c, b);
                INFO("dim " << dim << " L(" << a << "," << b << ")");
                CHECK(grad(a, b) == Approx(am).margin(tol(1e-12, 1e-4)));
                CHECK(grad(a, b) == Approx(A[a][b]).margin(0.01 * 2.0)); // M = I to < 1% at h = 2 dx
            }
    }
}

TEST_CASE("fluid neighbours do not enter a solid's velocity gradient; walls (at rest) do", "[solid][interact]") {
    Lattice L(2, 0.01, 1.3);
    for (std::size_t j = 0; j < L.x.size(); ++j) L.vx[j] = 5 * L.y[j];
    for (std::size_t j = 1; j < L.x.size(); ++j) L.kind[j] = kFluid;
    Mat3 g{};
    const FluidView V = L.view();
    L.neighbours([&](std::uint32_t j, const Vec3&, real, const Vec3& gw) { velocityGradientPair(V, 0, j, gw, g); });
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) CHECK(g(a, b) == 0.0);
    // all neighbours walls at rest, particle 0 moving: L = -v_0 (x) sum V gradW = 0 on a symmetric lattice
    for (std::size_t j = 1; j < L.x.size(); ++j) { L.kind[j] = kBoundary; L.vx[j] = 0; }
    L.vx[0] = 1;
    Mat3 g2{};
    const FluidView V2 = L.view();
    L.neighbours([&](std::uint32_t j, const Vec3&, real, const Vec3& gw) { velocityGradientPair(V2, 0, j, gw, g2); });
    CHECK(std::abs(g2(0, 0)) < tol(1e-9, 1e-3));
    CHECK(std::abs(g2(0, 1)) < tol(1e-9, 1e-3));
}

TEST_CASE("stress divergence: uniform stress gives no force, a linear one gives div(s)/rho", "[solid][interact]") {
    for (int dim : {2, 3}) {
        Lattice L(dim, 0.01, 2.0);
        SolidPairParams P; // artificial stress off
        const double k = 3.0e4; // s_xy = k x, s_yy = 2k y  =>  div s = (0, k + 2k) = (0, 3k)
        for (std::size_t j = 0; j < L.x.size(); ++j) {
            L.s[0][j] = 100; L.s[3][j] = -40; L.s[5][j] = -60; // uniform deviatoric part
            L.s[1][j] = k * L.x[j];
            L.s[3][j] += 2 * k * L.y[j];
            L.s[5][j] -= 2 * k * L.y[j];
        }
        Vec3 acc{};
        const FluidView V = L.view();
        auto S = L.field(L.s), R = L.field(L.R);
        L.neighbours([&](std::uint32_t j, const Vec3&, real r, const Vec3& gw) { stressPair(P, L.K, V, S, R, 0, j, r, gw, acc); });
        INFO("dim " << dim);
        CHECK(acc.x == Approx(0).margin(tol(1e-9, 1e-2)));
        CHECK(acc.y == Approx(3 * k / 1000).epsilon(0.01)); // first moment = I to < 1% at h = 2 dx
        CHECK(acc.z == Approx(0).margin(tol(1e-9, 1e-2)));
    }
}

TEST_CASE("artificial stress acts only between solids, with the f^n weight", "[solid][interact]") {
    Lattice L(2, 0.01, 1.3);
    SolidPairParams P;
    P.as_eps = 0.3;
    P.as_n = 4;
    P.w_dx = L.K.W(L.dx);
    // particle 0 in uniaxial tension along x: R_xx = -eps sigma_xx / rho^2, nothing else
    const SymTensor3 R0 = artificialStressOf(SymTensor3{2e5, 0, 0, 0, 0, 0}, 0, 1000, 0.3, 2);
    CHECK(R0.xx == Approx(-0.3 * 2e5 / 1e6).epsilon(tol(1e-12, 1e-6)));
    CHECK(R0.yy == Approx(0).margin(tol(1e-15, 1e-8)));
    CHECK(R0.xy == Approx(0).margin(tol(1e-15, 1e-8)));
    L.R[0][0] = R0.xx;
    // one neighbour at (dx, 0): acceleration m_j f^4 (R_0 + R_j) . gradW
    Vec3 acc{};
    const FluidView V = L.view();
    auto S = L.field(L.s), R = L.field(L.R);
    std::uint32_t jx = 0;
    // the lattice site at (dx, 0): sites are dx apart, so 1 % of dx finds it in either
    // precision (a float position is not the double dx to 1e-12)
    for (std::uint32_t j = 1; j < L.x.size(); ++j)
        if (std::abs(L.x[j] - L.dx) < 0.01 * L.dx && std::abs(L.y[j]) < 0.01 * L.dx) jx = j;
    REQUIRE(jx > 0);
    const Vec3 xij{real(-L.dx), 0, 0};
    const Vec3 gw = L.K.gradW(xij, L.dx);
    stressPair(P, L.K, V, S, R, 0, jx, L.dx, gw, acc);
    CHECK(acc.x == Approx(L.m[jx] * 1.0 * R0.xx * gw.x).epsilon(tol(1e-12, 1e-5))); // f = W(dx)/W(dx) = 1
    CHECK(acc.x < 0); // pulls particle 0 towards -x, away from its neighbour at +x: repulsion in tension
    // a fluid neighbour: no artificial stress
    L.kind[jx] = kFluid;
    Vec3 acc2{};
    const FluidView V2 = L.view();
    stressPair(P, L.K, V2, S, R, 0, jx, L.dx, gw, acc2);
    CHECK(acc2.x == 0.0);
}
