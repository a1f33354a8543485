// Validation of the WCSPH fluid against reference data (../shared/docs/validation.md §1).
// Each case prints its error metric beside its run time and particle count and appends it
// to validation_record.csv, the error-against-run-time record.
#include "validation_util.hpp"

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
        double front = 0;
        for (std::size_t i = 0; i < p.n_owned; ++i)
            if (p.kind[i] == kFluid) front = std::max(front, double(p.x[i]));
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
