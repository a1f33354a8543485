// SPDX-License-Identifier: BSD-3-Clause
// Validation on the GPU: the 2D dam break (Martin & Moyce 1952, validation.md §1.2) and the
// SPHERIC Test 2 3D dam break (Kleefsman et al. 2005, validation.md §1.4) run through
// Simulation with the CUDA backend and with the CPU path, from the same deck. Both must meet
// the experiment's gate, and their metrics must agree with each other: the two paths differ
// by round-off per step, which the flow amplifies, so the comparison is of the measured
// quantities (surge front, water height), to a fraction of a particle spacing.
#include <catch2/catch.hpp>

#include "gpu_compare.hpp"
#include "../validation/fluid_metrics.hpp"

#include <amalgam/solver/simulation.hpp>

#include <chrono>
#include <cmath>
#include <memory>

using namespace amalgam;
using namespace amalgam::gputest;
using amalgam::validation::frontMaxX;
using amalgam::validation::frontMinX;
using amalgam::validation::gaugeHeight;

namespace {

double seconds() {
    using namespace std::chrono;
    return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::unique_ptr<Simulation> start(const Config& cfg, bool gpu) {
    auto sim = std::make_unique<Simulation>(cfg, comm());
    if (gpu) {
        const std::string why = sim->useCuda();
        INFO("useCuda: " << why);
        REQUIRE(why.empty());
    }
    sim->initialize();
    return sim;
}

} // namespace

TEST_CASE("GPU validation: 2D dam break front against Martin & Moyce, as on the CPU", "[fluid][gpu][validation]") {
    const double a = 1.0, g = 9.81, tscale = std::sqrt(2 * g / a), dx = 0.02;
    const Config cfg = deck2d({"sph.dx=0.02"});
    // validation.md §1.2, both n^2 = 2 series, T <= 3, in time order
    const double T[] = {0.832, 0.849, 1.212, 1.219, 1.602, 1.997, 2.283, 2.547, 2.950};
    const double Z[] = {1.217, 1.245, 1.443, 1.474, 1.884, 2.292, 2.689, 2.995, 3.728};
    double rms[2] = {0, 0}, secs[2] = {0, 0}, zsim[2][9];
    long steps[2] = {0, 0};
    for (int dev = 0; dev < 2; ++dev) {
        const double t0 = seconds();
        auto sim = start(cfg, dev == 1);
        for (int k = 0; k < 9; ++k) {
            sim->advance(T[k] / tscale);
            zsim[dev][k] = frontMaxX(sim->particles()) / a;
            const double rel = (zsim[dev][k] - Z[k]) / Z[k];
            rms[dev] += rel * rel;
        }
        rms[dev] = std::sqrt(rms[dev] / 9);
        secs[dev] = seconds() - t0;
        steps[dev] = sim->state().step;
    }
    double dz = 0;
    for (int k = 0; k < 9; ++k) {
        std::printf("GPUVAL 2d dambreak T = %.3f  Z_cpu = %.4f  Z_gpu = %.4f  Z_exp = %.3f\n", T[k], zsim[0][k],
                    zsim[1][k], Z[k]);
        dz = std::max(dz, std::abs(zsim[1][k] - zsim[0][k]) * a / dx);
    }
    std::printf("GPUVAL 2d dambreak RMS rel: cpu %.4f (%ld steps, %.2f s)  gpu %.4f (%ld steps, %.2f s)  "
                "max |front_gpu - front_cpu| = %.3f dx\n",
                rms[0], steps[0], secs[0], rms[1], steps[1], secs[1], dz);
    CHECK(rms[0] <= 0.10); // the CPU validation's gate (tests/validation)
    CHECK(rms[1] <= 0.10);
    CHECK(std::abs(rms[1] - rms[0]) <= 0.005);
    CHECK(dz <= 0.5);
    // dt follows v_max, which the two paths' rounding differences reach over thousands of steps
    CHECK(std::abs(steps[0] - steps[1]) <= 2);
}

TEST_CASE("GPU validation: SPHERIC Test 2 water height H4 and surge front, as on the CPU",
          "[fluid][gpu][validation]") {
    // dx = 0.025 (about 44k fluid particles), walls 4 layers = one kernel support
    const double dx = 0.025;
    const Config cfg = deck("inputs/03_dambreak_3d_spheric/dambreak_3d.yaml", sphericOverrides(dx, 4), "3d_val");
    // validation.md §1.4: gauge "H4" at x = 2.638 (in the water column), experimental heights
    const double t[] = {0.28, 0.35, 0.45, 0.50};
    const double h_exp[] = {0.494, 0.473, 0.443, 0.426};
    double h[2][4], front[2][4], secs[2];
    std::size_t n = 0;
    for (int dev = 0; dev < 2; ++dev) {
        const double t0 = seconds();
        auto sim = start(cfg, dev == 1);
        n = sim->particles().n_owned;
        for (int k = 0; k < 4; ++k) {
            sim->advance(t[k]);
            h[dev][k] = gaugeHeight(sim->particles(), 2.638, 0.5, dx);
            front[dev][k] = frontMinX(sim->particles());
        }
        secs[dev] = seconds() - t0;
    }
    double herr[2] = {0, 0}, dh = 0, dfront = 0;
    for (int k = 0; k < 4; ++k) {
        std::printf("GPUVAL spheric t = %.2f  H4 cpu %.4f gpu %.4f exp %.3f   front x cpu %.4f gpu %.4f\n", t[k],
                    h[0][k], h[1][k], h_exp[k], front[0][k], front[1][k]);
        for (int dev = 0; dev < 2; ++dev) herr[dev] = std::max(herr[dev], std::abs(h[dev][k] - h_exp[k]) / h_exp[k]);
        dh = std::max(dh, std::abs(h[1][k] - h[0][k]) / dx);
        dfront = std::max(dfront, std::abs(front[1][k] - front[0][k]) / dx);
    }
    std::printf("GPUVAL spheric %zu particles: max rel H4 error cpu %.4f (%.1f s)  gpu %.4f (%.1f s); "
                "max |gpu - cpu|: H4 %.3f dx, front %.3f dx\n",
                n, herr[0], secs[0], herr[1], secs[1], dh, dfront);
    CHECK(herr[0] <= 0.10);
    CHECK(herr[1] <= 0.10);
    CHECK(dh <= 0.5);
    CHECK(dfront <= 0.5);
}
