// Validation of the WCSPH fluid against reference data (../shared/docs/validation.md §1).
// Each case prints its error metric beside its run time and particle count and appends it
// to validation_record.csv, the error-against-run-time record.
#include "fluid_metrics.hpp"
#include "validation_util.hpp"
#include "../gpu/spheric_deck.hpp"

#include <amalgam/comm/communicator.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

using namespace amalgam;
using namespace amalgam::validation;

TEST_CASE("hydrostatic tank at rest: p = rho g (H - y) in the bulk", "[fluid][hydrostatic]") {
    Communicator comm;
    Config cfg = loadCase("02_hydrostatic_2d/hydrostatic_2d.yaml", "hydrostatic_2d", {});
    Simulation sim(cfg, comm);
    const double t0 = wallSeconds();
    sim.initialize();
    const double g = 9.81, rho0 = 1000, H = 1.0;
    const double h = cfg.sph.h_factor * cfg.sph.dx, margin = 2 * h; // bulk: one support away
    // settle (t = 3 s is about 9.4 sqrt(H/g)), then measure
    sim.advance(cfg.time.end);
    const double secs = wallSeconds() - t0;
    Particles& p = sim.particles();
    double err_max = 0, err2 = 0, ek = 0;
    std::size_t nb = 0, outside = 0, nfluid = 0;
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        if (p.kind[i] != kFluid) continue;
        ++nfluid;
        ek += 0.5 * p.m[i] * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i]);
        if (p.x[i] < 0 || p.x[i] > 1 || p.y[i] < 0) ++outside;
        if (p.x[i] < margin || p.x[i] > 1 - margin || p.y[i] < margin || p.y[i] > H - margin) continue;
        const double exact = rho0 * g * (H - p.y[i]);
        const double e = std::abs(p.p[i] - exact) / (rho0 * g * H);
        err_max = std::max(err_max, e);
        err2 += e * e;
        ++nb;
    }
    const double err_l2 = std::sqrt(err2 / std::max<std::size_t>(nb, 1));
    const double ek_norm = ek / (rho0 * g * H * H * H);
    record("hydrostatic_2d", "Linf(p-rho g(H-y))/(rho g H) bulk", err_max, 0.02, p.n_owned, sim.state().step, secs);
    record("hydrostatic_2d", "L2(p-rho g(H-y))/(rho g H) bulk", err_l2, 0, p.n_owned, sim.state().step, secs);
    record("hydrostatic_2d", "kinetic energy/(rho g H^3)", ek_norm, 1e-4, p.n_owned, sim.state().step, secs);
    CHECK(nb > nfluid / 2);
    CHECK(outside == 0);      // no wall penetration
    CHECK(err_max <= 0.02);   // the gate
    CHECK(ek_norm < 1e-4);    // at rest: spurious currents stay small
}

TEST_CASE("2D dam break surge front against Martin & Moyce (1952)", "[fluid][dambreak]") {
    Communicator comm;
    Config cfg = loadCase("01_dambreak_2d/dambreak_2d.yaml", "dambreak_2d", {"sph.dx=0.02"});
    Simulation sim(cfg, comm);
    const double t0 = wallSeconds();
    sim.initialize();
    const double a = 1.0, g = 9.81;
    const double tscale = std::sqrt(2 * g / a); // T = t sqrt(2 g / a)
    // validation.md §1.2 (PySPH db_exp_data.py), both n^2 = 2 series, points with T <= 3
    struct Pt { double T, Z; };
    std::vector<Pt> ref = {{0.849, 1.245}, {1.212, 1.443}, {1.602, 1.884}, {2.283, 2.689}, {2.950, 3.728},
                           {0.832, 1.217}, {1.219, 1.474}, {1.997, 2.292}, {2.547, 2.995}};
    std::sort(ref.begin(), ref.end(), [](const Pt& x, const Pt& y) { return x.T < y.T; });
    double sum2 = 0, maxrel = 0;
    for (const Pt& r : ref) {
        sim.advance(r.T / tscale);
        const Particles& p = sim.particles();
        const double front = std::max(0.0, validation::frontMaxX(p));
        const double Z = front / a;
        const double rel = (Z - r.Z) / r.Z;
        std::printf("  T = %.3f  Z_sim = %.3f  Z_exp = %.3f  rel = %+.3f\n", r.T, Z, r.Z, rel);
        sum2 += rel * rel;
        maxrel = std::max(maxrel, std::abs(rel));
    }
    const double secs = wallSeconds() - t0;
    const double rms = std::sqrt(sum2 / ref.size());
    record("dambreak_2d_martin_moyce", "relative RMS of Z (T<=3)", rms, 0.10, sim.particles().n_owned,
           sim.state().step, secs);
    record("dambreak_2d_martin_moyce", "max relative deviation of Z (T<=3)", maxrel, 0, sim.particles().n_owned,
           sim.state().step, secs);
    CHECK(rms <= 0.10);
}

TEST_CASE("SPHERIC Test 2 3D dam break: water height H4 and P1 arrival against Kleefsman et al. (2005)",
          "[fluid][spheric]") {
    // validation.md §1.4 at dx = 0.035 (57,968 particles), walls 4 layers = one kernel support,
    // to t = 0.5 s: about 3 minutes on two cores. Measured at three spacings (notes/
    // measurements.md, session 12): H4 error / P1 arrival 5.2 % / +7.6 % at dx = 0.035,
    // 1.8 % / +9.5 % at 0.03, 2.5 % / +8.2 % at 0.025 (the GPU validation's dx): the arrival
    // is 8-9 % late at every spacing. The sampled peak of P1 is reported, not gated: the impact
    // spike of weakly compressible SPH is 3-5 times the sensor's (40-53 kPa against 11.2 kPa in
    // 2.5 ms samples of the mean over 2 dx).
    Communicator comm;
    const double dx = 0.035;
    Config cfg = loadCase("03_dambreak_3d_spheric/dambreak_3d.yaml", "spheric_3d", gputest::sphericOverrides(dx, 4));
    Simulation sim(cfg, comm);
    const double t0 = wallSeconds();
    sim.initialize();
    // gauge "H4" at x = 2.638 (in the water column): the experiment's heights
    const double t_h[] = {0.28, 0.35, 0.45, 0.50};
    const double h_exp[] = {0.494, 0.473, 0.443, 0.426};
    // P1 on the obstacle's face x = 0.8245 at y = 0.471, z = 0.021: the experiment's rise at
    // t = 0.402 s (7947 Pa) and largest value 11239 Pa at 0.415 s (rows 0.40-0.50 s). Sampled
    // every 2.5 ms as the mean over the fluid within 2 dx of the sensor.
    double herr = 0, p_peak = 0, t_peak = 0;
    std::vector<std::pair<double, double>> p1;
    int k = 0;
    for (double t = 0.28; t <= 0.5 + 1e-9; t += (t < 0.35 - 1e-9 ? 0.07 : 0.0025)) {
        sim.advance(t);
        const Particles& p = sim.particles();
        if (t >= 0.35 - 1e-9) {
            const double pr = sensorPressure(p, 0.8245, 0.471, 0.021, 2 * dx);
            p1.emplace_back(t, pr);
            if (pr > p_peak) { p_peak = pr; t_peak = t; }
        }
        if (k < 4 && std::abs(t - t_h[k]) < 1e-6) {
            const double h = gaugeHeight(p, 2.638, 0.5, dx);
            std::printf("  t = %.2f  H4 %.4f  exp %.3f  rel %+.3f  surge front x %.3f\n", t, h, h_exp[k],
                        (h - h_exp[k]) / h_exp[k], frontMinX(p));
            herr = std::max(herr, std::abs(h - h_exp[k]) / h_exp[k]);
            ++k;
        }
    }
    REQUIRE(k == 4);
    // arrival: the first sample above a quarter of the peak (validation.md 1.3's convention)
    double t_arrive = 0;
    for (const auto& s : p1)
        if (s.second > 0.25 * p_peak) { t_arrive = s.first; break; }
    const double secs = wallSeconds() - t0;
    const std::size_t n = sim.particles().n_owned;
    std::printf("  P1: arrival t = %.4f s (exp 0.402), peak %.0f Pa at t = %.4f s (exp 11239 Pa at 0.415)\n", t_arrive,
                p_peak, t_peak);
    record("spheric_3d_kleefsman", "max relative H4 error (t 0.28-0.50)", herr, 0.10, n, sim.state().step, secs);
    record("spheric_3d_kleefsman", "P1 arrival time relative error", std::abs(t_arrive - 0.402) / 0.402, 0.10, n,
           sim.state().step, secs);
    record("spheric_3d_kleefsman", "P1 peak relative error (2.5 ms samples)", std::abs(p_peak - 11239) / 11239, 0, n,
           sim.state().step, secs);
    CHECK(herr <= 0.10);
    CHECK(std::abs(t_arrive - 0.402) <= 0.10 * 0.402);
}
