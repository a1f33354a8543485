// SPDX-License-Identifier: BSD-3-Clause
// Unit tests of the elastoplastic-solid constitutive headers (docs/model.md section 2,
// docs/validation.md 3.1): moduli, cone constants, flow rule, Jaumann objectivity, return
// mappings, analytic loading paths, artificial stress and the Jacobi eigen solver.
#include <catch2/catch.hpp>

#include <amalgam/solid/artificial_stress.hpp>
#include <amalgam/solid/constitutive.hpp>
#include <amalgam/solid/params.hpp>
#include <amalgam/solid/tensor_ops.hpp>

#include <cmath>
#include <random>
#include <string>

using namespace amalgam;
using namespace amalgam::solid;

namespace {

constexpr bool kDouble = sizeof(real) == sizeof(double);
// Tolerances: the tight values hold in double; float builds get eps-scaled ones.
const double kTight = kDouble ? 1e-12 : 2e-5;
const double kYieldTol = kDouble ? 1e-10 : 1e-4;
const double kEigTol = kDouble ? 1e-12 : 1e-5; // eigen reconstruction / orthogonality

double relErr(double a, double b) { return std::fabs(a - b) / std::fmax(std::fabs(b), 1e-300); }

double symDiffNorm(const SymTensor3& a, const SymTensor3& b) { return symNorm(symSub(a, b)); }

SymTensor3 randomSym(std::mt19937_64& g, double scale) {
    std::uniform_real_distribution<double> u(-1, 1);
    return symMake(scale * u(g), scale * u(g), scale * u(g), scale * u(g), scale * u(g), scale * u(g));
}
SymTensor3 randomDeviator(std::mt19937_64& g, double scale) { return deviator(randomSym(g, scale)); }

Vec3 randomUnit(std::mt19937_64& g) {
    std::normal_distribution<double> n(0, 1);
    Vec3 v(n(g), n(g), n(g));
    return (1 / norm(v)) * v;
}
Mat3 randomRotation(std::mt19937_64& g) {
    std::uniform_real_distribution<double> u(0, 2 * kPi);
    return rotationMatrix(randomUnit(g), u(g));
}
Mat3 randomMat(std::mt19937_64& g, double scale) {
    std::uniform_real_distribution<double> u(-1, 1);
    Mat3 m;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) m(i, j) = scale * u(g);
    return m;
}
//! Spin matrix omega [n]_x (rotation rate omega about unit axis n).
Mat3 spinMatrix(const Vec3& n, double omega) {
    Mat3 W;
    W(0, 1) = -omega * n.z; W(0, 2) = omega * n.y;
    W(1, 0) = omega * n.z;  W(1, 2) = -omega * n.x;
    W(2, 0) = -omega * n.y; W(2, 1) = omega * n.x;
    return W;
}

SolidParams makeParams(DPCone cone, double phi_deg, double psi_deg, double c, double E = 1e6, double nu = 0.3) {
    SolidParams p;
    p.E = E;
    p.nu = nu;
    p.phi = degToRad(phi_deg);
    p.psi = degToRad(psi_deg);
    p.cohesion = c;
    p.cone = cone;
    p.plasticity = true;
    p.tension_cracking = true;
    p.stress_scaling = true;
    REQUIRE(updateDerived(p));
    return p;
}

} // namespace

// ------------------------------------------------------------------ moduli

TEST_CASE("solid: K and G from E and nu (eq. 7)", "[solid]") {
    CHECK(relErr(bulkModulus(1e6, 0.3), 1e6 / 1.2) < kTight);
    CHECK(relErr(shearModulus(1e6, 0.3), 1e6 / 2.6) < kTight);
    CHECK(relErr(bulkModulus(3e5, 0.0), 1e5) < kTight);
    CHECK(relErr(shearModulus(3e5, 0.0), 1.5e5) < kTight);
    // nu = 1/4: Lame lambda = G, so K = 5G/3.
    CHECK(relErr(bulkModulus(1.0, 0.25), 5.0 / 3.0 * shearModulus(1.0, 0.25)) < kTight);
    // Inverse relations E = 9KG/(3K+G), nu = (3K-2G)/(2(3K+G)).
    for (double nu : {-0.5, 0.0, 0.2, 0.3975, 0.49, 0.499}) {
        const double E = 2.5e6, K = bulkModulus(E, nu), G = shearModulus(E, nu);
        CHECK(relErr(9 * K * G / (3 * K + G), E) < kTight);
        CHECK(std::fabs((3 * K - 2 * G) / (2 * (3 * K + G)) - nu) < kTight);
    }
    SolidParams p;
    p.E = 1e6;
    p.nu = 0.5;
    CHECK_FALSE(updateDerived(p));
    CHECK(std::isinf(p.K));
    p.nu = 0.3;
    CHECK(updateDerived(p));
    CHECK(relErr(p.K, 1e6 / 1.2) < kTight);
    CHECK(relErr(p.G, 1e6 / 2.6) < kTight);
}

// ------------------------------------------------------------------ cone constants

TEST_CASE("solid: Drucker-Prager cone constants", "[solid]") {
    SECTION("2D plane strain fit (Bui et al. 2008), numbers of validation.md 3.1") {
        struct Row { double phi, alpha; };
        for (Row r : {Row{19.8, 0.1108}, Row{21.9, 0.1215}, Row{30.0, 0.1601}, Row{35.0, 0.1815}}) {
            const ConeConstants k = coneConstants(DPCone::PlaneStrainBui2008, degToRad(r.phi), 0, 1.0);
            CHECK(std::fabs(k.alpha - r.alpha) < 5e-5); // 4 printed digits
            CHECK(k.beta == 0);
        }
        const ConeConstants k198 = coneConstants(DPCone::PlaneStrainBui2008, degToRad(19.8), 0, 1.0);
        CHECK(std::fabs(k198.gamma_dp - 0.923) < 5e-4);
        // Closed form at 30 deg: tan^2 = 1/3, sqrt(9 + 4) = sqrt(13).
        const ConeConstants k30 = coneConstants(DPCone::PlaneStrainBui2008, degToRad(30), degToRad(30), 2.0);
        CHECK(relErr(k30.alpha, 1 / std::sqrt(39.0)) < kTight);
        CHECK(relErr(k30.beta, 1 / std::sqrt(39.0)) < kTight);
        CHECK(relErr(k30.gamma_dp, 6 / std::sqrt(13.0)) < kTight);
    }
    SECTION("3D compression cone (Chen et al. 2012) closed form at 30 deg") {
        const ConeConstants k = coneConstants(DPCone::Compression3D, degToRad(30), 0, 1.0);
        CHECK(relErr(k.alpha, 0.4 / std::sqrt(3.0)) < kTight); // 2 (1/2) / (sqrt3 * 5/2)
        CHECK(relErr(k.gamma_dp, 1.2) < kTight);                // 6 (sqrt3/2) / (sqrt3 * 5/2)
        CHECK(k.beta == 0);
        const ConeConstants ke = coneConstants(DPCone::Extension3D, degToRad(30), 0, 1.0);
        CHECK(relErr(ke.alpha, 1 / (3.5 * std::sqrt(3.0))) < kTight);
        CHECK(relErr(ke.gamma_dp, 6 * 0.5 / 3.5) < kTight);
    }
    SECTION("3D cones touch Mohr-Coulomb on their meridians") {
        // MC, tension positive, s1 >= s2 >= s3: (s1 - s3)/2 = c cos(phi) - (s1 + s3)/2 sin(phi).
        for (double phi_deg : {10.0, 20.0, 30.0, 40.0})
            for (double c : {0.0, 1e3}) {
                const double phi = degToRad(phi_deg);
                const SolidParams pc = makeParams(DPCone::Compression3D, phi_deg, 0, c);
                const SolidParams pe = makeParams(DPCone::Extension3D, phi_deg, 0, c);
                for (double sm : {-5e3, -2e4}) {
                    const double tau = c * std::cos(phi) - sm * std::sin(phi);
                    const double s1 = sm + tau, s3 = sm - tau;
                    // compression meridian: s1 = s2 > s3; extension meridian: s1 > s2 = s3.
                    const SymTensor3 sc = symMake(s1, 0, 0, s1, 0, s3);
                    const SymTensor3 se = symMake(s1, 0, 0, s3, 0, s3);
                    const double fc = yieldFunction(deviator(sc), pressureOf(sc), pc);
                    const double fe = yieldFunction(deviator(se), pressureOf(se), pe);
                    CHECK(std::fabs(fc) < kTight * symNorm(sc));
                    CHECK(std::fabs(fe) < kTight * symNorm(se));
                }
            }
    }
    SECTION("2D fit reproduces Mohr-Coulomb in plane strain with associated flow") {
        // Plane strain, psi = phi: the plastic zz strain rate dg/dsigma_zz = s_zz/(2 sqrtJ2) + beta
        // vanishes when sigma_zz = sm + d, d = -3 alpha tau / sqrt(1 - 3 alpha^2). Such a state on
        // the in-plane MC circle must lie on the DP cone.
        std::mt19937_64 g(7);
        for (double phi_deg : {19.8, 30.0, 40.0})
            for (double c : {0.0, 2e3}) {
                const SolidParams p = makeParams(DPCone::PlaneStrainBui2008, phi_deg, phi_deg, c);
                const double phi = degToRad(phi_deg);
                const double sm = -1e4;
                const double tau = c * std::cos(phi) - sm * std::sin(phi);
                const double d = -3 * p.alpha * tau / std::sqrt(1 - 3 * p.alpha * p.alpha);
                const SymTensor3 sig0 = symMake(sm + tau, 0, 0, sm - tau, 0, sm + d);
                const Mat3 Q = rotationMatrix(Vec3(0, 0, 1), 0.37); // in-plane rotation
                const SymTensor3 sig = rotate(Q, sig0);
                const SymTensor3 s = deviator(sig);
                const double pr = pressureOf(sig);
                CHECK(std::fabs(yieldFunction(s, pr, p)) < kTight * symNorm(sig));
                CHECK(std::fabs(s.zz / (2 * sqrtJ2(s)) + p.beta) < kTight);
            }
    }
    SECTION("apex sits at p = -c cot(phi) for every cone") {
        for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008, DPCone::Extension3D})
            for (double phi_deg : {15.0, 30.0, 45.0}) {
                const SolidParams p = makeParams(cone, phi_deg, 0, 1e3);
                CHECK(relErr(p.gamma_dp / (3 * p.alpha), 1e3 / std::tan(degToRad(phi_deg))) < kTight);
            }
    }
}

// ------------------------------------------------------------------ presets and stiffness

TEST_CASE("solid: presets and stiffness check", "[solid]") {
    SECTION("presets carry the documented constants") {
        const SolidParams ej = presetElasticJelly();
        CHECK(ej.E == Approx(1e5));
        CHECK(ej.nu == Approx(0.3));
        CHECK_FALSE(ej.plasticity);
        CHECK_FALSE(ej.tension_cracking);
        CHECK_FALSE(ej.stress_scaling);

        const SolidParams pj = presetPlasticJelly();
        CHECK(pj.plasticity);
        CHECK(relErr(pj.phi, degToRad(10)) < kTight);
        CHECK(pj.cohesion == Approx(2e3));

        for (double phi : {20.0, 30.0, 40.0}) {
            const SolidParams ds = presetDrySand(phi);
            CHECK(ds.E == Approx(3.537e5));
            CHECK(ds.cohesion == 0);
            CHECK(ds.gamma_dp == 0);
            CHECK(ds.psi == 0);
            CHECK(ds.beta == 0);
            CHECK(ds.tension_cracking);
            CHECK(ds.stress_scaling);
            CHECK(relErr(ds.alpha, coneConstants(DPCone::Compression3D, degToRad(phi), 0, 0).alpha) < kTight);
        }
        const SolidParams ds30 = presetDrySand(30);
        CHECK(relErr(ds30.alpha, 0.4 / std::sqrt(3.0)) < kTight);
        const SolidParams ds30_2d = presetDrySand(30, DPCone::PlaneStrainBui2008);
        CHECK(relErr(ds30_2d.alpha, 1 / std::sqrt(39.0)) < kTight);

        const SolidParams ws = presetWetSand();
        CHECK(ws.cohesion == Approx(1e3));
        CHECK(relErr(ws.gamma_dp, 1.2e3) < kTight); // 3D compression cone at 30 deg: gamma = 1.2 c

        const SolidParams cs = presetCohesiveSoil();
        CHECK(cs.E == Approx(1.8e6));
        CHECK(cs.cohesion == Approx(5e3));
        CHECK(relErr(cs.phi, degToRad(20)) < kTight);

        // Overriding a constant and recomputing.
        SolidParams o = presetDrySand(30);
        o.cohesion = 500;
        o.E = 1e7;
        REQUIRE(updateDerived(o));
        CHECK(relErr(o.gamma_dp, 600) < kTight);
        CHECK(relErr(o.G, 1e7 / 2.6) < kTight);

        SolidPreset which{};
        REQUIRE(solidPresetFromName("dry_sand_40", which));
        CHECK(which == SolidPreset::DrySand40);
        CHECK(relErr(solidPreset(which).phi, degToRad(40)) < kTight);
        CHECK_FALSE(solidPresetFromName("quicksand", which));
        const SolidPreset all[] = {SolidPreset::ElasticJelly, SolidPreset::PlasticJelly, SolidPreset::DrySand20,
                                   SolidPreset::DrySand30,    SolidPreset::DrySand40,    SolidPreset::WetSand,
                                   SolidPreset::CohesiveSoil};
        for (SolidPreset s : all) {
            SolidParams q = solidPreset(s);
            CHECK(updateDerived(q));
            CHECK(checkStiffness(q, presetReferenceDensity(s), 0.01, 1e-6).empty());
        }
    }
    SECTION("P-wave speed and time step: table of validation.md 2.4") {
        struct Row { double nu, cP, dt; };
        for (Row r : {Row{0.30, 36.7, 6.8e-5}, Row{0.45, 61.6, 4.1e-5}, Row{0.49, 130.8, 1.9e-5},
                      Row{0.499, 408.8, 6.1e-6}, Row{0.4999, 1291.0, 1.9e-6}}) {
            SolidParams p;
            p.E = 1e6;
            p.nu = real(r.nu);
            REQUIRE(updateDerived(p));
            const double nu = p.nu; // the value actually stored (matters in float builds)
            const double c = pWaveSpeed(p, 1000);
            CHECK(std::fabs(c - r.cP) < 0.05 + 1e-3 * r.cP);
            CHECK(relErr(solidTimeStep(p, 1000, 0.01), r.dt) < 0.03); // table has 2 digits
            // exact: c_P^2 = E (1 - nu) / (rho (1 + nu)(1 - 2 nu))
            CHECK(relErr(c * c, 1e6 * (1 - nu) / (1000 * (1 + nu) * (1 - 2 * nu))) < kTight);
            CHECK(relErr(bulkWaveSpeed(p, 1000), std::sqrt(p.K / 1000)) < kTight);
        }
    }
    SECTION("stiffness messages name the limit") {
        SolidParams p;
        p.E = 1e6;
        p.nu = 0.3;
        updateDerived(p);
        CHECK(checkStiffness(p, 1000, 0.01, 1e-5).empty());
        CHECK(stiffnessStatus(p, 1000, 0.01, 1e-5) == StiffnessStatus::Ok);
        const std::string m = checkStiffness(p, 1000, 0.01, 1e-4); // dt = 6.8e-5 < 1e-4
        CHECK(stiffnessStatus(p, 1000, 0.01, 1e-4) == StiffnessStatus::TimeStepTooSmall);
        CHECK(m.find("dt_min") != std::string::npos);
        CHECK(m.find("c_P") != std::string::npos);
        p.nu = 0.5;
        updateDerived(p);
        CHECK(stiffnessStatus(p, 1000, 0.01, 1e-9) == StiffnessStatus::PoissonNotBelowHalf);
        const std::string m2 = checkStiffness(p, 1000, 0.01, 1e-9);
        CHECK(m2.find("nu") != std::string::npos);
        CHECK(m2.find("0.5") != std::string::npos);
        p.nu = 0.7;
        updateDerived(p);
        CHECK(stiffnessStatus(p, 1000, 0.01, 1e-9) == StiffnessStatus::PoissonNotBelowHalf);
        p.nu = 0.3;
        p.E = -1;
        updateDerived(p);
        CHECK(stiffnessStatus(p, 1000, 0.01, 1e-9) == StiffnessStatus::BadYoungModulus);
        CHECK_FALSE(checkStiffness(p, 1000, 0.01, 1e-9).empty());
    }
}

// ------------------------------------------------------------------ kinematics and the elastic step

TEST_CASE("solid: kinematics and one elastic step", "[solid]") {
    std::mt19937_64 g(11);
    const Mat3 L = randomMat(g, 3.0);
    const SymTensor3 d = strainRate(L);
    const Mat3 W = spinTensor(L);
    const SymTensor3 e = deviatoricStrainRate(L);
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            CHECK(std::fabs(symGet(d, i, j) + W(i, j) - L(i, j)) < kTight); // L = D + W
            CHECK(std::fabs(W(i, j) + W(j, i)) < kTight);
        }
    CHECK(std::fabs(e.trace()) < kTight);
    CHECK(std::fabs(d.trace() - matTrace(L)) < kTight);
    // Jaumann term is traceless and orthogonal to s.
    const SymTensor3 s = randomDeviator(g, 1e3);
    const SymTensor3 j = jaumannTerm(W, s);
    const Mat3 ref = matAdd(matMul(W, toMat3(s)), matScale(-1, matMul(toMat3(s), W)));
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) CHECK(std::fabs(symGet(j, a, b) - ref(a, b)) < kTight * 1e3);
    CHECK(std::fabs(ddot(s, j)) < kTight * 1e6);
    // Elastic step: s + dt (2G e_dot + W s - s W).
    const SolidParams ej = presetElasticJelly();
    const double dt = 1e-4;
    real lam = -1;
    const SymTensor3 s1 = integrateDeviatoricStress(s, 0, L, ej, dt, &lam);
    CHECK(lam == 0);
    const SymTensor3 expect = symAdd(s, symScale(dt, symAdd(symScale(2 * ej.G, e), j)));
    CHECK(symDiffNorm(s1, expect) < kTight * symNorm(expect));
}

// ------------------------------------------------------------------ objectivity

TEST_CASE("solid: pure rotation keeps |s| (Jaumann objectivity)", "[solid]") {
    // Forward Euler with s_dot = W s - s W and s:(W s - s W) = 0 gives exactly
    //   |s_{n+1}|^2 = |s_n|^2 + dt^2 |W s_n - s_n W|^2 <= |s_n|^2 (1 + 4 (omega dt)^2),
    // so after N steps 0 <= |s_N|/|s_0| - 1 <= exp(2 N (omega dt)^2) - 1 (growth order dt^2 per
    // step, order dt over a fixed time). We test the per-step identity, the bound, and that
    // halving dt at fixed T halves the drift.
    std::mt19937_64 g(3);
    const double omega = 2.0;
    const double T = 2 * kPi / omega; // one full turn
    for (int which = 0; which < 2; ++which) {
        // 0: elastic jelly; 1: cohesive soil with s on the yield surface (lambda_dot must stay 0)
        SolidParams prm = which == 0 ? presetElasticJelly() : presetCohesiveSoil();
        const Vec3 n = randomUnit(g);
        const Mat3 L = spinMatrix(n, omega);
        const double p = 2e4;
        SymTensor3 s0 = randomDeviator(g, 1.0);
        const double S0 = which == 0 ? 1e4 : std::sqrt(2.0) * coneRadius(p, prm); // soil: on the surface
        s0 = symScale(S0 / symNorm(s0), s0);
        double drift[2];
        for (int level = 0; level < 2; ++level) {
            const int N = 4000 << level;
            const double dt = T / N;
            SymTensor3 s = s0;
            bool ok_step = true, ok_lam = true;
            for (int k = 0; k < N; ++k) {
                real lam = -1;
                const SymTensor3 next = integrateDeviatoricStress(s, p, L, prm, dt, &lam);
                if (lam != 0) ok_lam = false;
                const double lhs = next.ddot_self();
                const double rhs = s.ddot_self() + dt * dt * jaumannTerm(L, s).ddot_self();
                if (std::fabs(lhs - rhs) > 4 * kTight * 1e-1 * lhs) ok_step = false;
                s = next;
            }
            CHECK(ok_step);
            CHECK(ok_lam);
            const double ratio = symNorm(s) / symNorm(s0) - 1;
            const double bound = std::expm1(2 * N * (omega * dt) * (omega * dt));
            CHECK(ratio >= -kTight);
            CHECK(ratio <= bound + kTight);
            CHECK(std::fabs(s.trace()) < kTight * symNorm(s0));
            drift[level] = ratio;
        }
        CHECK(drift[0] > 0);
        CHECK(drift[1] / drift[0] == Approx(0.5).epsilon(0.02));
    }
    SECTION("2D rotation leaves s_zz untouched") {
        const Mat3 L = spinMatrix(Vec3(0, 0, 1), omega);
        const SolidParams prm = presetElasticJelly(DPCone::PlaneStrainBui2008);
        SymTensor3 s = symMake(3, 1.5, 0, -1, 0, -2);
        for (int k = 0; k < 1000; ++k) s = integrateDeviatoricStress(s, 0, L, prm, 1e-3);
        CHECK(s.zz == -2);
        CHECK(s.xz == 0);
        CHECK(s.yz == 0);
        CHECK(std::fabs(s.trace()) < kTight);
    }
}

TEST_CASE("solid: elastic simple shear follows the Jaumann hypoelastic solution", "[solid]") {
    // L = [[0, g_dot, 0], 0, 0]: with Jaumann rate s_xy = G sin(gamma), s_xx = -s_yy = G (1 - cos gamma).
    const SolidParams prm = presetElasticJelly();
    const double gdot = 1.0, gamma_end = 1.0;
    Mat3 L;
    L(0, 1) = gdot;
    double err[2];
    for (int level = 0; level < 2; ++level) {
        const int N = 2000 << level;
        const double dt = gamma_end / gdot / N;
        SymTensor3 s;
        for (int k = 0; k < N; ++k) s = integrateDeviatoricStress(s, 0, L, prm, dt);
        const SymTensor3 ex = symMake(prm.G * (1 - std::cos(gamma_end)), prm.G * std::sin(gamma_end), 0,
                                      -prm.G * (1 - std::cos(gamma_end)), 0, 0);
        err[level] = symDiffNorm(s, ex) / prm.G;
        CHECK(s.zz == 0);
    }
    CHECK(err[0] < 1e-3);
    CHECK(err[0] / err[1] == Approx(2.0).epsilon(0.02)); // first order in time
}

// ------------------------------------------------------------------ flow rule

TEST_CASE("solid: plastic multiplier satisfies the consistency condition", "[solid]") {
    // On the surface, with lambda_dot of eq. (6), s_dot of eq. (5) and p_dot = -K (tr eps_dot -
    // 3 beta lambda_dot): f_dot = s:s_dot/(sqrt2 S) - 3 alpha p_dot = 0.
    std::mt19937_64 g(5);
    int loading = 0, unloading = 0;
    for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008})
        for (double psi : {0.0, 10.0, 30.0})
            for (double c : {0.0, 3e3}) {
                const SolidParams prm = makeParams(cone, 30, psi, c);
                std::uniform_real_distribution<double> up(1e3, 5e4);
                for (int k = 0; k < 200; ++k) {
                    const double p = up(g);
                    SymTensor3 s = randomDeviator(g, 1);
                    s = symScale(std::sqrt(2.0) * coneRadius(p, prm) / symNorm(s), s);
                    REQUIRE(std::fabs(yieldFunction(s, p, prm)) < kTight * coneRadius(p, prm));
                    const Mat3 L = randomMat(g, 1.0);
                    real lam = 0;
                    const SymTensor3 sdot = deviatoricStressRate(s, p, L, prm, &lam);
                    const SymTensor3 e = deviatoricStrainRate(L);
                    const double S = symNorm(s);
                    const double num = std::sqrt(2.0) * prm.G / S * ddot(s, e) + 3 * prm.K * prm.alpha * matTrace(L);
                    const double pdot = elastoplasticPressureRate(L, lam, prm);
                    const double fdot = ddot(s, sdot) / (std::sqrt(2.0) * S) - 3 * prm.alpha * pdot;
                    // scale of the individual terms: the elastic trial rate of f
                    const double scale = std::fabs(std::sqrt(2.0) * prm.G / S * ddot(s, e)) +
                                         3 * prm.K * prm.alpha * std::fabs(matTrace(L));
                    if (num > 0) {
                        ++loading;
                        CHECK(lam > 0);
                        const double den = prm.G + 9 * prm.K * prm.alpha * prm.beta;
                        CHECK(std::fabs(lam - num / den) < kTight * scale / den); // num may cancel
                        CHECK(std::fabs(fdot) < kTight * scale);
                        // and a finite step drifts off the surface only at second order
                        const double h1 = 1e-6, h2 = 5e-7;
                        const double f1 = yieldFunction(symAxpy(s, h1, sdot), p + h1 * pdot, prm);
                        const double f2 = yieldFunction(symAxpy(s, h2, sdot), p + h2 * pdot, prm);
                        CHECK(std::fabs(f1) < 1e-6 * coneRadius(p, prm));
                        if (std::fabs(f1) > 1e3 * kTight * coneRadius(p, prm))
                            CHECK(f1 / f2 == Approx(4.0).epsilon(0.05));
                    } else {
                        ++unloading;
                        CHECK(lam == 0);
                        CHECK(std::fabs(fdot - num) <= kTight * scale); // elastic unloading: f_dot = num <= 0
                    }
                }
            }
    CHECK(loading > 100);
    CHECK(unloading > 100);
    SECTION("no plastic flow inside the cone or with plasticity off") {
        SolidParams prm = makeParams(DPCone::Compression3D, 30, 0, 1e3);
        const double p = 1e4;
        SymTensor3 s = symMake(0, 0.9 * coneRadius(p, prm), 0, 0, 0, 0); // sqrtJ2 = 0.9 radius
        Mat3 L;
        L(0, 1) = L(1, 0) = 1.0;
        CHECK(plasticMultiplier(s, p, strainRate(L), prm) == 0);
        s = symMake(0, coneRadius(p, prm), 0, 0, 0, 0);
        CHECK(plasticMultiplier(s, p, strainRate(L), prm) > 0);
        prm.plasticity = false;
        CHECK(plasticMultiplier(s, p, strainRate(L), prm) == 0);
    }
}

// ------------------------------------------------------------------ return mapping

TEST_CASE("solid: return mapping puts random states on or inside the cone", "[solid]") {
    std::mt19937_64 g(17);
    std::uniform_real_distribution<double> up(-3e4, 3e4), us(0, 4e4);
    int n_inside = 0, n_scaled = 0, n_cracked = 0;
    for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008, DPCone::Extension3D})
        for (double phi : {0.0, 10.0, 20.0, 30.0, 40.0, 50.0})
            for (double c : {0.0, 1e3, 1e4}) {
                const SolidParams prm = makeParams(cone, phi, 0, c);
                for (int k = 0; k < 300; ++k) {
                    SymTensor3 s = randomDeviator(g, 1);
                    s = symScale(us(g) / symNorm(s), s);
                    const real p = real(up(g));
                    const double f0 = yieldFunction(s, p, prm);
                    const ReturnMapResult r = returnMap(s, p, prm);
                    const double sig = symNorm(cauchyStress(r.s, r.p));
                    CHECK(yieldFunction(r.s, r.p, prm) <= kYieldTol * sig);
                    CHECK(r.yielded == (r.cracked || r.scaled));
                    if (f0 <= 0 && coneRadius(p, prm) >= 0) {
                        ++n_inside;
                        CHECK_FALSE(r.yielded);
                        CHECK(r.p == p);
                        CHECK(symDiffNorm(r.s, s) == 0);
                        CHECK(r.dep == 0);
                    } else if (coneRadius(p, prm) >= 0 || prm.alpha == 0) {
                        ++n_scaled;
                        CHECK(r.scaled);
                        CHECK_FALSE(r.cracked);
                        CHECK(r.p == p);
                        // on the surface, same direction
                        CHECK(std::fabs(yieldFunction(r.s, r.p, prm)) <= kYieldTol * std::fmax(sig, 1.0));
                        const double ratio = symNorm(r.s) / symNorm(s);
                        CHECK(symDiffNorm(r.s, symScale(ratio, s)) <= kTight * symNorm(s));
                        CHECK(relErr(r.dep, std::sqrt(2.0 / 3.0) * (1 - ratio) * symNorm(s) / (2 * prm.G)) < kYieldTol);
                    } else {
                        ++n_cracked;
                        CHECK(r.cracked);
                        CHECK(relErr(r.p, -prm.gamma_dp / (3 * prm.alpha)) < kTight);
                        CHECK(symNorm(r.s) == 0);
                    }
                }
            }
    CHECK(n_inside > 500);
    CHECK(n_scaled > 500);
    CHECK(n_cracked > 500);
}

TEST_CASE("solid: tension cracking puts p at the apex", "[solid]") {
    const SymTensor3 s = symMake(100, 50, 0, -30, 20, -70);
    for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008, DPCone::Extension3D}) {
        SolidParams prm = makeParams(cone, 30, 0, 1e3);
        const double apex = -1e3 * std::sqrt(3.0); // -c cot(30 deg)
        {   // cohesive: p -> -c cot(phi), sigma_aa shifted by p - p~, s untouched
            SolidParams only_crack = prm;
            only_crack.stress_scaling = false;
            const double p = -5e3;
            const ReturnMapResult r = returnMap(s, p, only_crack);
            CHECK(r.cracked);
            CHECK_FALSE(r.scaled);
            CHECK(relErr(r.p, apex) < kTight);
            CHECK(symDiffNorm(r.s, s) == 0);
            const SymTensor3 shift = symSub(cauchyStress(r.s, r.p), cauchyStress(s, p));
            CHECK(relErr(shift.xx, p + prm.gamma_dp / (3 * prm.alpha)) < kTight);
            CHECK(relErr(shift.yy, shift.xx) < kTight);
            CHECK(relErr(shift.zz, shift.xx) < kTight);
            CHECK(std::fabs(shift.xy) + std::fabs(shift.xz) + std::fabs(shift.yz) < kTight * 1e3);
        }
        {   // with scaling the state ends exactly at the apex
            const ReturnMapResult r = returnMap(s, -5e3, prm);
            CHECK(r.cracked);
            CHECK(r.scaled);
            CHECK(relErr(r.p, apex) < kTight);
            CHECK(symNorm(r.s) == 0);
            CHECK(std::fabs(yieldFunction(r.s, r.p, prm)) < kTight * 1e3);
        }
        {   // states in front of the apex are not cracked
            const real p = real(0.9 * apex);
            const ReturnMapResult r = returnMap(SymTensor3{}, p, prm);
            CHECK_FALSE(r.cracked);
            CHECK(r.p == p);
        }
    }
    SECTION("cohesionless: no tension, p -> 0") {
        const SolidParams prm = makeParams(DPCone::Compression3D, 30, 0, 0);
        const ReturnMapResult r = returnMap(s, -100, prm);
        CHECK(r.cracked);
        CHECK(r.p == 0);
        CHECK(symNorm(r.s) == 0);
    }
    SECTION("alpha = 0 (cylinder, no apex): p untouched, no NaN") {
        const SolidParams prm = makeParams(DPCone::Compression3D, 0, 0, 1e3);
        REQUIRE(prm.alpha == 0);
        const ReturnMapResult r = returnMap(symScale(100, s), -1e5, prm);
        CHECK_FALSE(r.cracked);
        CHECK(r.scaled);
        CHECK(r.p == -1e5);
        CHECK(std::isfinite(symNorm(r.s)));
        CHECK(relErr(sqrtJ2(r.s), prm.gamma_dp) < kTight); // scaled to the cylinder
        const SolidParams none = makeParams(DPCone::Compression3D, 0, 0, 0); // no strength at all
        const ReturnMapResult r0 = returnMap(s, -1e5, none);
        CHECK(r0.p == -1e5);
        CHECK(symNorm(r0.s) == 0);
    }
    SECTION("switches") {
        SolidParams prm = makeParams(DPCone::Compression3D, 30, 0, 1e3);
        prm.tension_cracking = false;
        const ReturnMapResult a = returnMap(s, -5e3, prm);
        CHECK(a.p == -5e3);
        CHECK_FALSE(a.cracked);
        CHECK(a.scaled);
        CHECK(symNorm(a.s) == 0); // r clamped at 0 beyond the apex
        prm.stress_scaling = false;
        const ReturnMapResult b = returnMap(s, -5e3, prm);
        CHECK_FALSE(b.yielded);
        CHECK(symDiffNorm(b.s, s) == 0);
        const SolidParams ej = presetElasticJelly();
        const ReturnMapResult c = returnMap(symScale(1e9, s), -1e9, ej);
        CHECK_FALSE(c.yielded);
    }
}

// ------------------------------------------------------------------ analytic loading paths

TEST_CASE("solid: pure shear past yield is elastic-perfectly-plastic", "[solid]") {
    // L symmetric (no spin), tr = 0: s_xy = G gamma until sqrt(J2) = |s_xy| reaches
    // tau_y = 3 alpha p + gamma_dp, then flat. Equivalent plastic strain = (gamma - gamma_y)/sqrt3.
    for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008}) {
        const SolidParams prm = makeParams(cone, 20, 0, 5e3, 1.8e6, 0.3);
        const double p = 1e4;
        const double tau_y = coneRadius(p, prm);
        const double gamma_y = tau_y / prm.G;
        const double gdot = 1.0;
        const double dt = gamma_y / gdot / 37.3; // yield falls inside a step
        Mat3 L;
        L(0, 1) = L(1, 0) = 0.5 * gdot;
        SymTensor3 s;
        double ep = 0;
        bool ok_curve = true, ok_ep = true, ok_other = true;
        int plastic_steps = 0;
        for (int k = 1; k <= 120; ++k) {
            real lam = 0;
            s = integrateDeviatoricStress(s, p, L, prm, dt, &lam);
            ep += plasticStrainIncrementFlow(lam, dt);
            const ReturnMapResult r = returnMap(s, p, prm);
            s = r.s;
            ep += r.dep;
            if (lam > 0) ++plastic_steps;
            const double gam = k * dt * gdot;
            const double tau = std::fmin(prm.G * gam, tau_y);
            if (std::fabs(s.xy - tau) > kYieldTol * tau_y) ok_curve = false;
            if (std::fabs(ep - std::fmax(0.0, gam - gamma_y) / std::sqrt(3.0)) > kYieldTol * gamma_y) ok_ep = false;
            if (std::fabs(s.xx) + std::fabs(s.yy) + std::fabs(s.zz) + std::fabs(s.xz) + std::fabs(s.yz) != 0)
                ok_other = false;
        }
        CHECK(ok_curve);
        CHECK(ok_ep);
        CHECK(ok_other);
        CHECK(plastic_steps >= 80); // the flow rule (not only the scaling) carries the plastic part
        CHECK(relErr(s.xy, tau_y) < kYieldTol);
    }
}

TEST_CASE("solid: uniaxial strain past yield follows the analytic path", "[solid]") {
    // L = diag(-edot, 0, 0) (compression), psi = 0: p = K eps, s = 2G eps diag(-2/3, 1/3, 1/3)
    // while elastic (sqrtJ2 = 2G eps/sqrt3), then sqrtJ2 = 3 alpha K eps + gamma_dp on the cone,
    // with s keeping its direction. eps_y = gamma_dp / (2G/sqrt3 - 3 alpha K).
    const SolidParams prm = makeParams(DPCone::Compression3D, 20, 0, 5e3, 1.8e6, 0.3);
    const double slope_el = 2 * prm.G / std::sqrt(3.0), slope_pl = 3 * prm.alpha * prm.K;
    REQUIRE(slope_el > slope_pl);
    const double eps_y = prm.gamma_dp / (slope_el - slope_pl);
    const double edot = 1.0, dt = eps_y / edot / 23.7;
    Mat3 L;
    L(0, 0) = -edot;
    SymTensor3 s;
    double p = 0;
    bool ok_q = true, ok_p = true, ok_dir = true;
    int plastic = 0;
    for (int k = 1; k <= 80; ++k) {
        real lam = 0;
        const SymTensor3 s1 = integrateDeviatoricStress(s, p, L, prm, dt, &lam);
        p += dt * elastoplasticPressureRate(L, lam, prm);
        const ReturnMapResult r = returnMap(s1, p, prm);
        s = r.s;
        p = r.p;
        if (lam > 0) ++plastic;
        const double eps = k * dt * edot;
        const double q = std::fmin(slope_el * eps, slope_pl * eps + prm.gamma_dp);
        if (relErr(sqrtJ2(s), q) > kYieldTol) ok_q = false;
        if (relErr(p, prm.K * eps) > kTight) ok_p = false;
        if (std::fabs(s.yy - s.zz) + std::fabs(s.xx + 2 * s.yy) + std::fabs(s.xy) + std::fabs(s.xz) +
                std::fabs(s.yz) > kTight * symNorm(s))
            ok_dir = false;
        if (s.xx > 0) ok_dir = false;
    }
    CHECK(ok_q);
    CHECK(ok_p);
    CHECK(ok_dir);
    CHECK(plastic >= 50);
}

TEST_CASE("solid: a strain path stays on or inside the cone", "[solid]") {
    // Random smooth velocity gradients (compression, shear, rotation, tension phases),
    // hypoelastic pressure, both return mappings each step: f <= 1e-10 |sigma| after every step.
    std::mt19937_64 g(23);
    for (DPCone cone : {DPCone::Compression3D, DPCone::PlaneStrainBui2008})
        for (int preset = 0; preset < 3; ++preset) {
            SolidParams prm = preset == 0 ? presetDrySand(30, cone)
                            : preset == 1 ? presetWetSand(cone)
                                          : presetCohesiveSoil(cone);
            const Mat3 A = randomMat(g, 1.0), B = randomMat(g, 1.0);
            Mat3 Lbias;
            Lbias(0, 0) = Lbias(1, 1) = -0.3; // net compression so that the path has strength
            if (cone == DPCone::PlaneStrainBui2008) Lbias(1, 1) = -0.6;
            SymTensor3 s;
            double p = 1e3, ep = 0, ep_prev = 0;
            const double dt = 2e-5;
            bool ok = true, ok_mono = true;
            int n_yield = 0;
            for (int k = 0; k < 20000; ++k) {
                const double t = k * dt;
                Mat3 L = matAdd(Lbias, matAdd(matScale(std::sin(7 * t), A), matScale(std::cos(3 * t), B)));
                if (cone == DPCone::PlaneStrainBui2008)
                    for (int i = 0; i < 3; ++i) L(2, i) = L(i, 2) = 0;
                real lam = 0;
                s = integrateDeviatoricStress(s, p, L, prm, dt, &lam);
                p += dt * elastoplasticPressureRate(L, lam, prm);
                ep += plasticStrainIncrementFlow(lam, dt);
                const ReturnMapResult r = returnMap(s, p, prm);
                s = r.s;
                p = r.p;
                ep += r.dep;
                n_yield += r.yielded || lam > 0;
                if (yieldFunction(s, p, prm) > kYieldTol * symNorm(cauchyStress(s, p))) ok = false;
                if (ep < ep_prev) ok_mono = false;
                ep_prev = ep;
                if (cone == DPCone::PlaneStrainBui2008 && (s.xz != 0 || s.yz != 0)) ok = false;
            }
            CHECK(ok);
            CHECK(ok_mono);
            CHECK(n_yield > 100);
            CHECK(ep > 0);
        }
}

// ------------------------------------------------------------------ eigen solver

TEST_CASE("solid: Jacobi eigen solver reconstructs symmetric matrices", "[solid]") {
    std::mt19937_64 g(29);
    auto check = [](const SymTensor3& A, double tol) {
        const SymEigen3 e = symEigen(A);
        const SymTensor3 B = symFromEigen(e.values, e.vectors);
        const double an = std::fmax(symNorm(A), 1e-300);
        bool ok = symDiffNorm(A, B) <= tol * an;
        const Mat3 QtQ = matMul(transpose(e.vectors), e.vectors);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) ok = ok && std::fabs(QtQ(i, j) - (i == j ? 1 : 0)) <= tol;
        ok = ok && e.values[0] <= e.values[1] && e.values[1] <= e.values[2];
        ok = ok && e.sweeps < 50;
        return ok;
    };
    int bad = 0;
    for (int k = 0; k < 2000; ++k) bad += !check(randomSym(g, 1.0), kEigTol);
    // repeated eigenvalues, rank-deficient, large dynamic range, diagonal, zero
    for (int k = 0; k < 200; ++k) {
        const Mat3 Q = randomRotation(g);
        const real v1[3] = {1, 1, 2}, v2[3] = {-3, 0, 0}, v3[3] = {1e-9, 1, 1e9}, v4[3] = {5, 5, 5};
        bad += !check(symFromEigen(v1, Q), kEigTol);
        bad += !check(symFromEigen(v2, Q), kEigTol);
        bad += !check(symFromEigen(v3, Q), kEigTol);
        bad += !check(symFromEigen(v4, Q), kEigTol);
        bad += !check(randomSym(g, kDouble ? 1e-150 : 1e-15), kEigTol);
        bad += !check(randomSym(g, kDouble ? 1e150 : 1e15), kEigTol);
    }
    bad += !check(symMake(3, 0, 0, -1, 0, 2), 0);
    bad += !check(SymTensor3{}, 0);
    CHECK(bad == 0);
    // known spectrum: tridiag(1, 2, 1) has 2 - sqrt2, 2, 2 + sqrt2
    const SymEigen3 e = symEigen(symMake(2, 1, 0, 2, 1, 2));
    CHECK(std::fabs(e.values[0] - (2 - std::sqrt(2.0))) < kTight);
    CHECK(std::fabs(e.values[1] - 2) < kTight);
    CHECK(std::fabs(e.values[2] - (2 + std::sqrt(2.0))) < kTight);
    // eigenvector of 2 + sqrt2 is (1, sqrt2, 1)/2 up to sign
    const double sgn = e.vectors(0, 2) > 0 ? 1 : -1;
    CHECK(std::fabs(sgn * e.vectors(0, 2) - 0.5) < kTight);
    CHECK(std::fabs(sgn * e.vectors(1, 2) - std::sqrt(0.5)) < kTight);
    CHECK(std::fabs(sgn * e.vectors(2, 2) - 0.5) < kTight);
}

// ------------------------------------------------------------------ artificial stress

TEST_CASE("solid: Monaghan artificial stress", "[solid]") {
    std::mt19937_64 g(31);
    const double rho = 1000, eps = 0.3;
    SECTION("one tensile principal stress") {
        for (int k = 0; k < 100; ++k) {
            const Mat3 Q = randomRotation(g);
            const real sp[3] = {3e3, -2e3, -5e3};
            const SymTensor3 sigma = symFromEigen(sp, Q);
            const SymTensor3 R = artificialStress(sigma, rho, eps);
            const real rp[3] = {real(-eps * 3e3 / (rho * rho)), 0, 0};
            const SymTensor3 expect = symFromEigen(rp, Q);
            CHECK(symDiffNorm(R, expect) < kTight * symNorm(expect));
            // in principal axes: -eps sigma/rho^2 along the tensile one, 0 along compressive ones
            const SymTensor3 Rp = rotate(transpose(Q), R);
            CHECK(relErr(Rp.xx, -eps * 3e3 / (rho * rho)) < kTight);
            CHECK(std::fabs(Rp.yy) < kTight * std::fabs(Rp.xx));
            CHECK(std::fabs(Rp.zz) < kTight * std::fabs(Rp.xx));
            CHECK(std::fabs(Rp.xy) + std::fabs(Rp.xz) + std::fabs(Rp.yz) < kTight * std::fabs(Rp.xx));
        }
    }
    SECTION("all compressive gives 0, all tensile gives -eps sigma/rho^2") {
        const Mat3 Q = randomRotation(g);
        const real c[3] = {-1e3, -2e3, -3e3}, t[3] = {1e3, 2e3, 3e3};
        CHECK(symNorm(artificialStress(symFromEigen(c, Q), rho, eps)) < kTight * 3e-3);
        const SymTensor3 st = symFromEigen(t, Q);
        CHECK(symDiffNorm(artificialStress(st, rho, eps), symScale(-eps / (rho * rho), st)) <
              kTight * symNorm(st) / (rho * rho));
        const SymTensor3 iso = symIdentity(500);
        CHECK(symDiffNorm(artificialStress(iso, rho, eps), symIdentity(-eps * 500 / (rho * rho))) <
              kTight * 1e-3);
    }
    SECTION("rotating the stress rotates R") {
        for (int k = 0; k < 200; ++k) {
            const SymTensor3 sigma = randomSym(g, 1e4);
            const Mat3 Q = randomRotation(g);
            const SymTensor3 a = artificialStress(rotate(Q, sigma), rho, eps);
            const SymTensor3 b = rotate(Q, artificialStress(sigma, rho, eps));
            CHECK(symDiffNorm(a, b) < kTight * (symNorm(sigma) / (rho * rho)));
        }
    }
    SECTION("2D closed form agrees with the 3D solver for plane states") {
        for (int k = 0; k < 500; ++k) {
            SymTensor3 sigma = randomSym(g, 1e4);
            sigma.xz = sigma.yz = 0;
            if (k % 5 == 0) sigma.xy = 0;
            if (k % 7 == 0) sigma.yy = sigma.xx;
            const SymTensor3 a = artificialStress2D(sigma, rho, eps);
            const SymTensor3 b = artificialStress(sigma, rho, eps);
            CHECK(symDiffNorm(a, b) < kTight * (symNorm(sigma) / (rho * rho)));
            CHECK(a.xz == 0);
            CHECK(a.yz == 0);
        }
    }
    SECTION("pair factor (W(r)/W(dp))^n") {
        CHECK(artificialStressFactor(0.5, 1.0, 4) == Approx(0.0625).epsilon(kTight));
        CHECK(artificialStressFactor(2.0, 2.0, 4) == 1);
        CHECK(artificialStressFactor(0.3, 1.2, real(4)) == Approx(std::pow(0.25, 4)).epsilon(kTight));
        CHECK(artificialStressFactor(0.3, 1.2, 4) == Approx(std::pow(0.25, 4)).epsilon(kTight));
        CHECK(artificialStressFactor(0.3, 0.0, 4) == 0);
        CHECK(artificialStressFactor(0.0, 1.0, 4) == 0);
    }
}

TEST_CASE("solid: geostatic at-rest state", "[solid]") {
    // K0 = nu / (1 - nu): no lateral strain under a vertical load, sigma_h = nu / (1 - nu) sigma_v
    CHECK(relErr(geostaticK0(real(0.3)), 0.3 / 0.7) < kTight);
    CHECK(relErr(geostaticK0(real(0.25)), 1.0 / 3.0) < kTight);
    const real q = 1000, k0 = geostaticK0(real(0.3));
    // vertical gravity: s = diag(q (1 - K0) / 3, -2 q (1 - K0) / 3, q (1 - K0) / 3)
    const GeostaticState vert = geostaticState(q, k0, Vec3{0, -1, 0});
    const SymTensor3& s = vert.s;
    const real p = vert.p;
    CHECK(relErr(p, q * (1 + 2 * k0) / 3) < kTight);
    const double a = q * (1 - k0) / 3;
    CHECK(std::fabs(s.trace()) < kTight * q);
    CHECK(relErr(s.xx, a) < kTight);
    CHECK(relErr(s.zz, a) < kTight);
    CHECK(relErr(s.yy, -2 * a) < kTight);
    CHECK(std::fabs(s.xy) + std::fabs(s.xz) + std::fabs(s.yz) < kTight * q);
    // any gravity direction: the Cauchy stress -p I + s has the traction -q g along g and
    // -K0 q on every direction normal to g
    const Vec3 g = (1 / std::sqrt(real(14))) * Vec3{1, -3, 2}, t1 = (1 / std::sqrt(real(5))) * Vec3{2, 0, -1};
    const GeostaticState obl = geostaticState(q, k0, g);
    const SymTensor3 sig = cauchyStress(obl.s, obl.p);
    auto dir = [&](const Vec3& n) {
        Vec3 r{};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) r[i] += symGet(sig, i, j) * n[j];
        return r;
    };
    const Vec3 tg = dir(g), tn = dir(t1);
    for (int i = 0; i < 3; ++i) {
        CHECK(std::fabs(tg[i] + q * g[i]) < 10 * kTight * q);
        CHECK(std::fabs(tn[i] + k0 * q * t1[i]) < 10 * kTight * q);
    }
    CHECK(std::fabs(pressureOf(sig) - p) < 10 * kTight * q);
    // dry sand, phi = 30: inside the 3D compression cone, sqrt(J2) / (3 alpha p) =
    // ((1 - K0) / sqrt 3) / (alpha (1 + 2 K0)) = 0.7692; outside the plane-strain cone
    // (alpha = tan phi / sqrt(9 + 12 tan^2 phi)): 1.1094
    const SolidParams c3 = makePreset(3.537e5, 0.3, 30, 0, true, DPCone::Compression3D);
    const SolidParams ps = makePreset(3.537e5, 0.3, 30, 0, true, DPCone::PlaneStrainBui2008);
    CHECK(std::fabs(sqrtJ2(s) / coneRadius(p, c3) - 0.7692) < 1e-3);
    CHECK(yieldFunction(s, p, c3) < 0);
    CHECK(std::fabs(sqrtJ2(s) / coneRadius(p, ps) - 1.1094) < 1e-3);
}
