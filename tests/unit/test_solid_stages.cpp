// Solid stages of the leapfrog step (src/solver/solid_stages.cpp) on small particle sets:
// analytic stress rates, return mapping after a step, the elastic-perfectly-plastic path and
// plastic strain, pressure floor of tension cracking, deck -> parameter mapping.
#include <amalgam/deck/deck.hpp>
#include <amalgam/neighbor/cell_list.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include "precision.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>
#include <string>
#include <vector>

using namespace amalgam;

namespace {

std::string solidDeck(int dim, const std::string& solid_keys, double as_eps = 0.0) {
    const std::string v2 = "[0.0, 0.0]", lo2 = "[-0.1, -0.1]", hi2 = "[0.2, 0.2]";
    const std::string lo3 = "[-0.1, -0.1, -0.1]", hi3 = "[0.2, 0.2, 0.2]";
    const bool d3 = dim == 3;
    return "domain: {dim: " + std::to_string(dim) + ", lower: " + (d3 ? lo3 : lo2) + ", upper: " + (d3 ? hi3 : hi2) +
           "}\n"
           "materials:\n"
           "  mat: {rest_density: 1000, solid: {" + solid_keys + "}}\n"
           "bodies:\n"
           "  - {name: b, kind: solid, material: mat, shape: {box: {lower: " + (d3 ? "[0.0, 0.0, 0.0]" : v2) +
           ", upper: " + (d3 ? "[0.1, 0.1, 0.1]" : "[0.1, 0.1]") + "}}}\n"
           "sph: {dx: 0.01, h_factor: 1.3, artificial_viscosity: {alpha: 0.0}, density_diffusion: {delta: 0.0},"
           " artificial_stress: {epsilon: " + std::to_string(as_eps) + "}}\n"
           "time: {end: 1.0}\n";
}

// A lattice block of solid particles [0, n dx)^dim at rest density, plus the fluid constants
// and an index over it (no ghosts).
struct Block {
    Config cfg;
    FluidParams F;
    Particles p;
    CellList cells;
    SolidStages stages;
    int dim, n;
    double dx;
    Block(int d, int n_, const std::string& solid_keys, double as_eps = 0.0)
        : cfg(loadDeckFromString(solidDeck(d, solid_keys, as_eps), "block.yaml")), dim(d), n(n_), dx(0.01) {
        const real h = cfg.sph.h_factor * cfg.sph.dx;
        F.kernel = Kernel(cfg.sph.kernel, d, h);
        F.support2 = F.kernel.support() * F.kernel.support();
        F.eta2 = real(0.01) * h * h;
        F.n_materials = 1;
        F.eos[0] = TaitEos(cfg.materials[0].rest_density, cfg.materials[0].sound_speed, cfg.materials[0].gamma);
        stages = SolidStages(cfg, F.kernel);
        p.solid_enabled = true;
        const int nz = d == 3 ? n : 1;
        p.setOwned(static_cast<std::size_t>(n) * n * nz);
        std::size_t k = 0;
        const double vol = d == 3 ? dx * dx * dx : dx * dx;
        for (int c = 0; c < nz; ++c)
            for (int b = 0; b < n; ++b)
                for (int a = 0; a < n; ++a, ++k) {
                    p.x[k] = (a + 0.5) * dx;
                    p.y[k] = (b + 0.5) * dx;
                    p.z[k] = d == 3 ? (c + 0.5) * dx : 0.0;
                    p.rho[k] = 1000;
                    p.m[k] = 1000 * vol;
                    p.id[k] = static_cast<std::int64_t>(k);
                    p.kind[k] = kSolid;
                    p.material[k] = 0;
                }
        cells.setGeometry(d, cfg.domain.lower, cfg.domain.upper, F.kernel.support(), F.kernel.support());
        cells.index(p);
    }
    std::size_t center() const {
        const int c = n / 2;
        return static_cast<std::size_t>(c + n * (c + (dim == 3 ? n * c : 0)));
    }
    bool interior(std::size_t i) const {
        const double s = F.kernel.support(), L = n * dx;
        for (int a = 0; a < dim; ++a) {
            const double xa = a == 0 ? p.x[i] : (a == 1 ? p.y[i] : p.z[i]);
            if (xa < s || xa > L - s) return false;
        }
        return true;
    }
    std::size_t uncorrected{0};
    void forces() {
        const CellGridView g = cells.indexView();
        uncorrected = stages.correction(p, F, g, cells.sortedX(), cells.sortedY(), cells.sortedZ());
        stages.forces(p, F, g, cells.sortedX(), cells.sortedY(), cells.sortedZ(), true);
    }
    bool corrected(std::size_t i) const { return !(p.bxx[i] == 1 && p.byy[i] == 1 && p.bxy[i] == 0); }
    SymTensor3 s(std::size_t i) const { return SymTensor3{p.sxx[i], p.sxy[i], p.sxz[i], p.syy[i], p.syz[i], p.szz[i]}; }
    SymTensor3 ds(std::size_t i) const {
        return SymTensor3{p.dsxx[i], p.dsxy[i], p.dsxz[i], p.dsyy[i], p.dsyz[i], p.dszz[i]};
    }
    void setS(std::size_t i, const SymTensor3& t) {
        p.sxx[i] = t.xx; p.sxy[i] = t.xy; p.sxz[i] = t.xz; p.syy[i] = t.yy; p.syz[i] = t.yz; p.szz[i] = t.zz;
    }
    //! First moment M_i = sum_j V_j (x_j - x_i) (x) gradW_ij (brute force), so L_i = A M_i for v = A x.
    Mat3 moment(std::size_t i) const {
        Mat3 M{};
        for (std::size_t j = 0; j < p.n_owned; ++j) {
            if (j == i) continue;
            const Vec3 xij{p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
            const real r = norm(xij);
            if (!(r < F.kernel.support())) continue;
            const Vec3 gw = F.kernel.gradW(xij, r);
            const double vol = p.m[j] / p.rho[j];
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) M(a, b) += vol * (-xij[a]) * gw[b];
        }
        return M;
    }
};

Mat3 mul(const double A[3][3], const Mat3& M) {
    Mat3 r{};
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            for (int c = 0; c < 3; ++c) r(a, b) += A[a][c] * M(c, b);
    return r;
}

} // namespace

TEST_CASE("solid stages: deck material -> SolidParams (cone auto, degrees, switches)", "[solid][stages]") {
    Config c2 = loadDeckFromString(solidDeck(2, "preset: dry_sand_30"), "d.yaml");
    const solid::SolidParams p2 = solidParamsOf(c2.materials[0].solid, 2);
    CHECK(p2.cone == solid::DPCone::PlaneStrainBui2008);
    CHECK(p2.phi == Approx(solid::kPi / 6).epsilon(1e-12));
    const double t = std::tan(solid::kPi / 6);
    // the derived constants are a few float operations in a single build: 1e-6 is ~16 ulps
    CHECK(p2.alpha == Approx(t / std::sqrt(9 + 12 * t * t)).epsilon(test::tol(1e-12, 1e-6)));
    CHECK(p2.plasticity);
    CHECK(p2.tension_cracking);
    CHECK(p2.stress_scaling);
    Config c3 = loadDeckFromString(solidDeck(3, "preset: dry_sand_30, tension_cracking: false"), "d.yaml");
    const solid::SolidParams p3 = solidParamsOf(c3.materials[0].solid, 3);
    CHECK(p3.cone == solid::DPCone::Compression3D);
    CHECK(p3.alpha == Approx(2 * 0.5 / (std::sqrt(3.0) * 2.5)).epsilon(test::tol(1e-12, 1e-6)));
    CHECK_FALSE(p3.tension_cracking);
    CHECK(configHasSolids(c3));
    // the acoustic time step uses the P-wave speed: sqrt((K + 4G/3)/rho0) > c0 = sqrt(K/rho0)
    const double E = 3.537e5, nu = 0.3, K = E / (3 * (1 - 2 * nu)), G = E / (2 * (1 + nu));
    CHECK(maxSignalSpeed(c3) == Approx(std::sqrt((K + 4 * G / 3) / 1000)).epsilon(test::tol(1e-12, 1e-6)));
    CHECK(c3.materials[0].sound_speed == Approx(std::sqrt(K / 1000)).epsilon(1e-6));
}

TEST_CASE("solid stages: pressure is Tait, floored at the cone apex with tension cracking", "[solid][stages]") {
    Config c = loadDeckFromString(solidDeck(3, "preset: wet_sand"), "d.yaml");
    solid::SolidParams prm = solidParamsOf(c.materials[0].solid, 3);
    const TaitEos eos(1000, c.materials[0].sound_speed, 7);
    const double apex = -prm.gamma_dp / (3 * prm.alpha);
    CHECK(apex < 0);
    // compression: plain Tait
    CHECK(solidPressure(prm, eos, 1001) == Approx(eos.pressure(1001)).epsilon(1e-14));
    // mild tension within the cohesion: Tait; strong tension: the apex
    const double rho_apex = eos.density(apex);
    CHECK(solidPressure(prm, eos, 0.5 * (rho_apex + 1000)) == Approx(eos.pressure(0.5 * (rho_apex + 1000))));
    CHECK(solidPressure(prm, eos, rho_apex - 1) == Approx(apex).epsilon(1e-12));
    // dry sand: no tension at all
    solid::SolidParams dry = solidParamsOf(loadDeckFromString(solidDeck(3, "preset: dry_sand_20"), "d.yaml").materials[0].solid, 3);
    CHECK(solidPressure(dry, eos, 999) == 0.0);
    dry.tension_cracking = false;
    CHECK(solidPressure(dry, eos, 999) == Approx(eos.pressure(999)));
}

TEST_CASE("solid stages: uniform straining of a block gives the Hooke stress rate 2G dev(eps_dot)", "[solid][stages]") {
    for (int dim : {2, 3}) {
        for (bool corr : {true, false}) {
            Block B(dim, dim == 3 ? 11 : 21, std::string("preset: elastic_jelly, kernel_correction: ") + (corr ? "true" : "false"));
            // uniaxial compression along x, plus shear and a rotation: v = A x
            double A[3][3] = {{-2.0, 0.6, 0.0}, {-0.2, 0.0, 0.0}, {0.0, 0.0, 0.0}};
            if (dim == 3) { A[0][2] = 0.3; A[2][1] = -0.5; A[2][2] = 0.4; }
            for (std::size_t k = 0; k < B.p.n_owned; ++k) {
                B.p.vx[k] = A[0][0] * B.p.x[k] + A[0][1] * B.p.y[k] + A[0][2] * B.p.z[k];
                B.p.vy[k] = A[1][0] * B.p.x[k] + A[1][1] * B.p.y[k] + A[1][2] * B.p.z[k];
                B.p.vz[k] = A[2][0] * B.p.x[k] + A[2][1] * B.p.y[k] + A[2][2] * B.p.z[k];
            }
            B.stages.predict(B.p, B.F, nullptr, 0);
            B.forces();
            const solid::SolidParams& prm = B.stages.params().mat[0];
            Mat3 Aid{};
            for (int a = 0; a < 3; ++a)
                for (int b = 0; b < 3; ++b) Aid(a, b) = A[a][b];
            const SymTensor3 ideal = solid::symScale(2 * prm.G, solid::deviator(solid::symPart(Aid)));
            const double scale = solid::symNorm(ideal);
            // the rates are sums over 30-80 neighbours and (corrected) a 3x3 inverse: in float
            // about 10 ulps of the rate were measured (1.1e-6 relative), so 1e-5 in single
            const double rel = test::tol(1e-10, 1e-5);
            std::size_t checked = 0, surface = 0;
            if (corr) CHECK(B.uncorrected == 0); // a block's corners still have det(M) > min_det
            for (std::size_t i = 0; i < B.p.n_owned; ++i) {
                INFO("dim " << dim << (corr ? " corrected" : " plain") << " particle " << i);
                const SymTensor3 got = B.ds(i);
                if (corr) {
                    // first-order consistent: L = A exactly, at every particle (surfaces too)
                    REQUIRE(B.corrected(i));
                    CHECK(solid::symNorm(solid::symSub(got, ideal)) < rel * scale);
                    surface += B.interior(i) ? 0 : 1;
                    continue;
                }
                if (!B.interior(i)) continue;
                ++checked;
                // plain sums: L_i = A M_i on the lattice; with s = 0 the rate is 2G dev(sym(L))
                const Mat3 L = mul(A, B.moment(i));
                const SymTensor3 expect = solid::symScale(2 * prm.G, solid::deviator(solid::symPart(L)));
                CHECK(solid::symNorm(solid::symSub(got, expect)) < rel * scale);
                // and M = I to within the lattice's kernel error (Wendland C2 at h = 1.3 dx:
                // M = 0.974 I in 2D, 0.979 I in 3D)
                CHECK(solid::symNorm(solid::symSub(got, ideal)) < 0.03 * scale);
                // a uniform (zero) stress state gives no stress force; pressure 0 at rest
                // density: the acceleration is zero in the interior
                CHECK(std::abs(B.p.ax[i]) < 1e-9);
                CHECK(std::abs(B.p.ay[i]) < 1e-9);
                // continuity: drho = sum m_j v_ij . gradW_ij = -rho tr(A M)
                double divL = 0;
                for (int a = 0; a < 3; ++a) divL += L(a, a);
                CHECK(B.p.drho[i] == Approx(-1000 * divL).epsilon(test::tol(1e-9, 1e-5)));
            }
            CHECK((corr ? surface : checked) > 0);
        }
    }
}

TEST_CASE("solid stages: a rigid rotation only rotates the stress (Jaumann), also at the surface", "[solid][stages]") {
    const double w = 3.0; // v = w e_z x r
    const SymTensor3 s0{400, 150, -60, -100, 80, -300};
    // a block spinning rigidly with the stress s0 everywhere, its rates evaluated
    auto spin = [&](Block& b) {
        for (std::size_t k = 0; k < b.p.n_owned; ++k) {
            b.p.vx[k] = -w * b.p.y[k];
            b.p.vy[k] = w * b.p.x[k];
            b.setS(k, s0);
        }
        b.stages.predict(b.p, b.F, nullptr, 0);
        b.forces();
    };
    Block B(3, 9, "preset: elastic_jelly");
    spin(B);
    Mat3 W{};
    W(0, 1) = -w; W(1, 0) = w;
    const SymTensor3 jaumann = solid::jaumannTerm(W, s0);
    // the corrected velocity gradient of a rigid rotation is the spin exactly: no strain rate.
    // In float the gradient's round-off (a few ulps of w) reaches the rate times 2G, which is
    // 90x |jaumann| here: the bound is then 1e-5 of 2 G w (measured: 5e-7 of it)
    const double G = B.stages.params().mat[0].G;
    const double spin_bound = test::tol(1e-10 * solid::symNorm(jaumann), 1e-5 * 2 * G * w);
    for (std::size_t i = 0; i < B.p.n_owned; ++i) {
        INFO("particle " << i);
        CHECK(solid::symNorm(solid::symSub(B.ds(i), jaumann)) < spin_bound);
    }
    // |s| is unchanged by the rate: s : (Omega s - s Omega) = 0
    CHECK(std::abs(solid::ddot(s0, jaumann)) < 1e-12 * solid::symNorm(s0) * solid::symNorm(jaumann));
    // the plain sums see a spurious strain rate at the surface (what spins a cube apart)
    Block P(3, 9, "preset: elastic_jelly, kernel_correction: false");
    spin(P);
    const solid::SolidParams& prm = P.stages.params().mat[0];
    double worst = 0;
    for (std::size_t i = 0; i < P.p.n_owned; ++i)
        worst = std::max(worst, static_cast<double>(solid::symNorm(solid::symSub(P.ds(i), jaumann))));
    CHECK(worst > 0.05 * 2 * prm.G * w); // a strain rate of > 5 % of the spin somewhere
}

TEST_CASE("solid stages: after a step every sand particle lies on or inside the cone", "[solid][stages]") {
    for (int dim : {2, 3}) {
        for (const char* preset : {"dry_sand_30", "wet_sand"}) {
            Block B(dim, dim == 3 ? 8 : 16, std::string("preset: ") + preset);
            std::mt19937 rng(42);
            std::uniform_real_distribution<double> u(-1, 1);
            const std::size_t n = B.p.n_owned;
            for (std::size_t k = 0; k < n; ++k) {
                B.p.vx[k] = 0.5 * u(rng);
                B.p.vy[k] = 0.5 * u(rng);
                B.p.vz[k] = dim == 3 ? 0.5 * u(rng) : 0.0;
                B.p.rho[k] = 1000 * (1 + 0.003 * u(rng)); // some in tension, some compressed
                auto r = [&](double a) { return static_cast<real>(a * u(rng)); }; // braces: in order
                SymTensor3 s{r(2e3), r(2e3), dim == 3 ? r(2e3) : real(0), r(2e3), dim == 3 ? r(2e3) : real(0), 0};
                s.zz = -(s.xx + s.yy);
                B.setS(k, s);
            }
            std::vector<real> rho_half(B.p.rho.begin(), B.p.rho.end());
            const double dt = 1e-4;
            B.stages.predict(B.p, B.F, rho_half.data(), dt / 2); // states start outside: mapped
            B.forces();
            B.stages.correct(B.p, B.F, dt / 2, dt);
            const solid::SolidParams& prm = B.stages.params().mat[0];
            std::size_t yielded = 0;
            for (std::size_t k = 0; k < n; ++k) {
                const SymTensor3 s = B.s(k);
                const double pk = B.p.p[k];
                const double f = solid::yieldFunction(s, pk, prm);
                // float: the mapped state is a few ulps off the cone (measured 3e-8 of the scale)
                const double tol = test::tol(1e-10, 1e-6) * (solid::symNorm(s) + std::abs(pk) + prm.gamma_dp);
                INFO(preset << " dim " << dim << " particle " << k << " f = " << f);
                CHECK(f <= tol);
                // p never below the apex
                CHECK(pk >= -prm.gamma_dp / (3 * prm.alpha) * (1 + 1e-12) - 1e-12);
                // float: the three diagonal entries of ~1 kPa carry 6e-5 Pa ulps each
                CHECK(std::abs(s.trace()) <= test::tol(1e-9, 1e-6) * (1 + solid::symNorm(s)));
                yielded += B.p.yielded[k] ? 1 : 0;
                CHECK(B.p.eps_p[k] >= 0);
            }
            CHECK(yielded > n / 2); // random states of 2 kPa are mostly outside these cones
        }
    }
}

TEST_CASE("solid stages: pure shear past yield follows the elastic-perfectly-plastic path", "[solid][stages]") {
    // phi = 0: a von Mises cylinder of radius gamma_dp = 2 c / sqrt3 (compression cone, phi = 0);
    // pure shear v = (a y, a x): e_dot_xy = a (measured on the lattice), Omega = 0.
    Block B(2, 13, "preset: plastic_jelly, friction_angle: 0, cohesion: 1000");
    const double a = 2.0;
    for (std::size_t k = 0; k < B.p.n_owned; ++k) {
        B.p.vx[k] = a * B.p.y[k];
        B.p.vy[k] = a * B.p.x[k];
    }
    const solid::SolidParams& prm = B.stages.params().mat[0];
    REQUIRE(prm.alpha == 0.0);
    const std::size_t i = B.center();
    const double dt = 2e-5;
    // the strain rate (exact with the kernel correction)
    const SymTensor3 edot = solid::deviator(solid::symMake(0, a, 0, 0, 0, 0));
    const double ry = prm.gamma_dp; // yield: sqrt(J2) = gamma_dp
    const double rate_q = 2 * prm.G * std::sqrt(0.5 * edot.ddot_self()); // d sqrt(J2)/dt while elastic
    const double t_y = ry / rate_q;
    const int steps = static_cast<int>(std::ceil(3 * t_y / dt));
    std::vector<real> rho(B.p.rho.begin(), B.p.rho.end());
    for (int n = 0; n < steps; ++n) {
        B.stages.predict(B.p, B.F, rho.data(), dt / 2);
        B.forces();
        B.stages.correct(B.p, B.F, dt / 2, dt);
        const double t = (n + 1) * dt;
        const double q = solid::sqrtJ2(B.s(i));
        const double q_exact = std::min(rate_q * t, ry);
        INFO("step " << n);
        // the predictor-corrector reaches the surface within a step of the exact path
        REQUIRE(q <= ry * (1 + 1e-12));
        REQUIRE(std::abs(q - q_exact) <= 1.0001 * rate_q * dt);
    }
    // on the surface at the end (float: the scaling back and the step's sums, measured 4e-6)
    CHECK(solid::sqrtJ2(B.s(i)) == Approx(ry).epsilon(test::tol(1e-12, 1e-5)));
    // plastic strain: sqrt(2/3) |e_p|, e_p = e_dot (t - t_y) once yielding
    const double T = steps * dt;
    const double ep_exact = std::sqrt(2.0 / 3.0) * std::sqrt(edot.ddot_self()) * (T - t_y);
    CHECK(B.p.eps_p[i] == Approx(ep_exact).epsilon(3 * dt / (T - t_y)));
    CHECK(B.p.yielded[i] == 1);
}

namespace {
//! sum += acc, number by number in `each`'s order (what the GPU's split passes do in shared memory).
template <class Accum, class Each>
void addAccum(Accum& sum, Accum acc, Each each) {
    std::vector<real> v;
    each(acc, [&](real& x) { v.push_back(x); });
    std::size_t r = 0;
    each(sum, [&](real& x) { x += v[r++]; });
}
} // namespace

TEST_CASE("solid stages: the force sums split over strided parts add up to the whole loop", "[solid][stages]") {
    // what the GPU's split force pass (StepperOptions::solid_split) adds: the parts' partial
    // sums, then the kernel correction of the velocity gradient, against the whole loop
    for (int dim : {2, 3}) {
        Block b(dim, dim == 3 ? 8 : 16, "preset: dry_sand_30", 0.3);
        std::mt19937 rng(7u + dim);
        std::uniform_real_distribution<double> u(-1, 1);
        for (std::size_t k = 0; k < b.p.n_owned; ++k) {
            b.p.vx[k] = 0.1 * u(rng);
            b.p.vy[k] = 0.1 * u(rng);
            b.p.vz[k] = dim == 3 ? 0.1 * u(rng) : 0.0;
            b.p.x[k] += 0.1 * b.dx * u(rng); // off the lattice: unequal candidate rows
            b.p.y[k] += 0.1 * b.dx * u(rng);
            if (dim == 3) b.p.z[k] += 0.1 * b.dx * u(rng);
            b.p.rho[k] = 1000 * (1 + 0.01 * u(rng));
            auto r = [&](double a) { return static_cast<real>(a * u(rng)); }; // braces: in order
            b.setS(k, SymTensor3{r(300), r(100), dim == 3 ? r(50) : real(0), r(200), dim == 3 ? r(80) : real(0), r(100)});
        }
        b.cells.index(b.p);
        b.stages.predict(b.p, b.F, nullptr, 0); // pressure and artificial stress of the state
        b.forces();                             // B of the correction pass
        const CellGridView g = b.cells.indexView();
        const real *xs = b.cells.sortedX(), *ys = b.cells.sortedY(), *zs = b.cells.sortedZ();
        const FluidView V = fluidView(b.p);
        const SolidView S = solidView(b.p);
        const SolidStageParams& P = b.stages.params();
        const DirectNeighbors whole{g, xs, ys, zs, b.F.support2};
        std::vector<std::vector<double>> ref(b.p.n_owned);
        std::vector<double> scale(19, 0.0);
        for (std::uint32_t i = 0; i < b.p.n_owned; ++i) {
            SolidForceAccum acc = solidForceSumWith(b.F, P, V, S.s, S.R, S.B, whole, i);
            forEachAccumReal(acc, [&](real& v) { ref[i].push_back(v); });
            REQUIRE(ref[i].size() == 19);
            for (int r = 0; r < 19; ++r) scale[r] = std::max(scale[r], std::abs(ref[i][r]));
        }
        // every number of the accumulator is visited: the force, the gradient and drho move
        CHECK(scale[0] > 0);
        CHECK(scale[3] > 0);
        CHECK(scale[4] > 0);
        for (std::uint32_t parts : {1u, 2u, 3u, 4u, 8u}) {
            double worst = 0;
            std::size_t pairs = 0, pairs_whole = 0;
            for (std::uint32_t i = 0; i < b.p.n_owned; ++i) {
                SolidForceAccum sum;
                for (std::uint32_t part = 0; part < parts; ++part) {
                    SolidForceAccum acc = solidForcePartialSum(
                        b.F, P, V, S.s, S.R, S.B, StridedNeighbors{g, xs, ys, zs, b.F.support2, part, parts}, i);
                    addAccum(sum, acc, [](auto& a, auto&& op) { forEachAccumReal(a, op); });
                    StridedNeighbors{g, xs, ys, zs, b.F.support2, part, parts}(
                        i, Vec3{V.x[i], V.y[i], V.z[i]}, [&](std::uint32_t, const Vec3&, real) { ++pairs; });
                }
                whole(i, Vec3{V.x[i], V.y[i], V.z[i]}, [&](std::uint32_t, const Vec3&, real) { ++pairs_whole; });
                solidForceCorrectGradient(V, S.B, i, sum);
                int r = 0;
                forEachAccumReal(sum, [&](real& x) {
                    if (scale[r] > 0) worst = std::max(worst, std::abs(x - ref[i][r]) / scale[r]);
                    ++r;
                });
            }
            INFO("dim " << dim << ", " << parts << " parts: worst difference " << worst << " of the largest value");
            CHECK(pairs == pairs_whole); // the parts visit the whole loop's pairs, each once
            if (parts == 1) CHECK(worst == 0.0); // one part is the whole loop, in its order
            CHECK(worst <= test::tol(1e-13, 2e-6));
        }
        // the correction pass's kernel moments, split the same way
        SolidStageView A{V, S, SolidScratchView{}, b.p.p.data(), nullptr, nullptr, nullptr, nullptr};
        for (std::uint32_t parts : {2u, 4u, 8u}) {
            double worst = 0, largest = 0;
            for (std::uint32_t i = 0; i < b.p.n_owned; ++i) {
                const CorrectionSum what = solidCorrectionWhat(P, A, g, i);
                REQUIRE(what == CorrectionSum::Moment);
                const SolidCorrectionAccum ref_m = solidCorrectionPartialSum(b.F, A, what, whole, i);
                SolidCorrectionAccum sum;
                for (std::uint32_t part = 0; part < parts; ++part) {
                    SolidCorrectionAccum acc = solidCorrectionPartialSum(
                        b.F, A, what, StridedNeighbors{g, xs, ys, zs, b.F.support2, part, parts}, i);
                    addAccum(sum, acc, [](auto& a, auto&& op) { forEachCorrectionReal(a, op); });
                }
                const double d = solid::symNorm(solid::symSub(sum.m, ref_m.m));
                worst = std::max(worst, d);
                largest = std::max(largest, static_cast<double>(solid::symNorm(ref_m.m)));
            }
            INFO("dim " << dim << ", " << parts << " parts: kernel moments differ by " << worst << " of " << largest);
            CHECK(largest > 0.5); // M is about the identity inside
            CHECK(worst <= test::tol(1e-13, 2e-6) * largest);
        }
    }
}
