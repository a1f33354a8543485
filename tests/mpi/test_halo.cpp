// DomainComm on its own: migration keeps every particle and every field, the halo gives every
// particle the same neighbour sum as one rank does (with and without periodic boundaries),
// a ghost refresh sends exactly the field groups it is asked for, and the split refresh
// (beginRefresh / finishRefresh) with isInterior serves the overlap of exchange and interior work.
#include "../unit/precision.hpp"
#include "mpi_test_util.hpp"

#include <amalgam/comm/communicator.hpp>
#include <amalgam/comm/domain.hpp>
#include <amalgam/neighbor/cell_list.hpp>
#include <amalgam/sph/kernel.hpp>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

using namespace amalgam;
using namespace amalgam::mpitest;

namespace {


//! The same `n` random particles on every rank; this rank keeps those with id % keep_mod ==
//! keep_rem (so the start is far from the box layout). Every field gets a distinct value.
Particles randomCloud(std::size_t n, int dim, const Vec3& lo, const Vec3& hi, unsigned seed, int keep_mod,
                      int keep_rem) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<std::array<double, 3>> pos(n);
    for (auto& x : pos) {
        x[0] = lo.x + (hi.x - lo.x) * u(rng);
        x[1] = lo.y + (hi.y - lo.y) * u(rng);
        x[2] = dim == 3 ? lo.z + (hi.z - lo.z) * u(rng) : 0.0;
    }
    std::size_t mine = 0;
    for (std::size_t i = 0; i < n; ++i) mine += static_cast<int>(i % static_cast<std::size_t>(keep_mod)) == keep_rem;
    Particles p;
    p.setOwned(mine);
    std::size_t k = 0;
    for (std::size_t i = 0; i < n; ++i) {
        if (static_cast<int>(i % static_cast<std::size_t>(keep_mod)) != keep_rem) continue;
        p.x[k] = static_cast<real>(pos[i][0]);
        p.y[k] = static_cast<real>(pos[i][1]);
        p.z[k] = static_cast<real>(pos[i][2]);
        p.id[k] = static_cast<std::int64_t>(i) * 3 + 11;
        // masses are whole numbers: any summation order gives the exact total
        p.m[k] = static_cast<real>(1 + i % 97);
        p.vx[k] = real(0.5) + static_cast<real>(i);
        p.vy[k] = -static_cast<real>(i) / 7;
        p.vz[k] = static_cast<real>(i % 5);
        p.rho[k] = 1000 + static_cast<real>(i) / 3;
        p.p[k] = static_cast<real>(i) * real(1.25);
        p.ax[k] = static_cast<real>(i) / 11;
        p.drho[k] = static_cast<real>(i) / 13;
        p.kind[k] = static_cast<std::int32_t>(i % 2);
        p.material[k] = static_cast<std::int32_t>(i % 3);
        ++k;
    }
    return p;
}

DomainOptions options(int dim, const Vec3& lo, const Vec3& hi, bool periodic, real width) {
    DomainOptions o;
    o.dim = dim;
    o.lower = lo;
    o.upper = hi;
    o.periodic = {periodic, periodic, periodic && dim == 3};
    o.ghost_width = width;
    return o;
}

//! Summation density of the owned particles over owned + ghost neighbours.
std::vector<real> densitySum(const Particles& p, const CellList& cl, const Kernel& K) {
    const CellGridView g = cl.indexView();
    const real s2 = K.support() * K.support();
    std::vector<real> rho(p.n_owned);
    for (std::size_t i = 0; i < p.n_owned; ++i) {
        real r = p.m[i] * K.W(0);
        forEachNeighborAt(g, cl.sortedX(), cl.sortedY(), cl.sortedZ(), p.x[i], p.y[i], p.z[i],
                          static_cast<std::uint32_t>(i), s2,
                          [&](std::uint32_t j, const Vec3&, real r2) { r += p.m[j] * K.W(std::sqrt(r2)); });
        rho[i] = r;
    }
    return rho;
}

//! Decomposition, migration, owned sort, ghost rebuild and index: the halo layout of p.
void buildHalo(DomainComm& dom, CellList& cl, Particles& p, int dim, const Vec3& lo, const Vec3& hi, real support,
               real width) {
    dom.decompose(p);
    dom.migrate(p);
    cl.setGeometry(dim, lo, hi, support, 2 * support + width);
    cl.sortOwned(p);
    dom.rebuildGhosts(p);
    cl.index(p);
}

} // namespace

TEST_CASE("migration keeps every particle, every field and the total mass", "[mpi][core]") {
    Communicator comm;
    for (int dim : {2, 3}) {
        for (bool periodic : {false, true}) {
            const Vec3 lo{-0.5, 0.25, real(dim == 3 ? -1.0 : 0.0)}, hi{1.5, 1.0, real(dim == 3 ? 0.5 : 0.0)};
            const std::size_t n = 5000;
            Particles p = randomCloud(n, dim, lo, hi, 7u + dim, comm.size(), comm.rank());
            const Snapshot before = gather(p);
            double mass0 = 0;
            for (std::size_t i = 0; i < p.n_owned; ++i) mass0 += p.m[i];
            mass0 = comm.sum(mass0);

            DomainComm dom(comm, options(dim, lo, hi, periodic, 0.05));
            dom.decompose(p);
            dom.migrate(p);
            // every particle is now owned by the rank whose box holds it
            bool home = true;
            for (std::size_t i = 0; i < p.n_owned; ++i)
                home = home && dom.ownerOf(Vec3{p.x[i], p.y[i], p.z[i]}) == comm.rank();
            INFO("dim " << dim << (periodic ? " periodic" : ""));
            MPI_CHECK(home);
            const Snapshot after = gather(p);
            Diff d;
            if (comm.isRoot()) d = compare(before, after);
            INFO(d.text());
            MPI_CHECK(static_cast<std::size_t>(comm.sum(static_cast<std::int64_t>(p.n_owned))) == n);
            MPI_CHECK(rootSays(d.same_ids || !comm.isRoot()));
            MPI_CHECK(rootSays(d.bitwise || !comm.isRoot())); // every field arrives unchanged
            MPI_CHECK(dom.imbalance(p) < 1.05);

            // random moves (up to a fifth of the domain), then migrate again: the periodic
            // axes wrap, the others keep the particle inside the domain
            std::mt19937_64 rng(100u + comm.rank());
            std::uniform_real_distribution<double> u(-0.2, 0.2);
            for (int round = 0; round < 5; ++round) {
                for (std::size_t i = 0; i < p.n_owned; ++i) {
                    auto move = [&](real& c, real a, real b) {
                        c += static_cast<real>(u(rng) * (b - a));
                        if (!periodic) c = std::min(std::max(c, a), std::nextafter(b, a));
                    };
                    move(p.x[i], lo.x, hi.x);
                    move(p.y[i], lo.y, hi.y);
                    if (dim == 3) move(p.z[i], lo.z, hi.z);
                }
                const bool rebalanced = dom.migrate(p, true);
                (void)rebalanced;
                double mass = 0;
                bool inside = true;
                for (std::size_t i = 0; i < p.n_owned; ++i) {
                    mass += p.m[i];
                    inside = inside && dom.ownerOf(Vec3{p.x[i], p.y[i], p.z[i]}) == comm.rank();
                    for (int a = 0; a < dim; ++a) {
                        const real c = a == 0 ? p.x[i] : (a == 1 ? p.y[i] : p.z[i]);
                        inside = inside && c >= lo[a] && c < hi[a];
                    }
                }
                MPI_CHECK(inside);
                MPI_CHECK(static_cast<std::size_t>(comm.sum(static_cast<std::int64_t>(p.n_owned))) == n);
                MPI_CHECK(comm.sum(mass) == mass0); // whole-number masses: exact
                MPI_CHECK(dom.imbalance(p) <= 1.1);
            }
            const Snapshot last = gather(p);
            bool ids = true;
            if (comm.isRoot()) ids = last.id == before.id;
            MPI_CHECK(rootSays(ids));
        }
    }
}

TEST_CASE("the particles' work moves with them and weighs the bisection", "[mpi][core]") {
    // a 2D cloud whose left half carries 9 times the work of the right half (the pairs a
    // force pass would have counted): the cut by work puts fewer particles on the ranks of
    // the left, and after random moves and migrations each particle still carries its own
    Communicator comm;
    const int dim = 2;
    const Vec3 lo{0, 0, 0}, hi{2, 1, 0};
    const std::size_t n = 6000;
    Particles p = randomCloud(n, dim, lo, hi, 31u, comm.size(), comm.rank());
    auto workOf = [](const Particles& q, std::size_t i) { return q.x[i] < 1 ? real(89) : real(9); };
    std::vector<real> work(p.n_owned);
    for (std::size_t i = 0; i < p.n_owned; ++i) work[i] = workOf(p, i);
    DomainComm dom(comm, options(dim, lo, hi, false, 0.05));
    dom.setParticleWork(&work);
    dom.decompose(p);
    dom.migrate(p);
    // weighed by the work, (w + 1) / (mean + 1): 9 : 1 between the halves
    MPI_CHECK(dom.imbalance(p) < 1.05);
    bool carried = work.size() == p.n_owned;
    for (std::size_t i = 0; carried && i < p.n_owned; ++i) carried = work[i] == workOf(p, i);
    MPI_CHECK(carried);
    if (comm.size() > 1) {
        // by count alone the ranks would be far apart
        MPI_CHECK(dom.particleImbalance(p) > 1.3);
    }
    std::mt19937_64 rng(500u + comm.rank());
    std::uniform_real_distribution<double> u(-0.05, 0.05);
    for (int round = 0; round < 4; ++round) {
        // move within each half, so that every particle's work stays that of its half
        for (std::size_t i = 0; i < p.n_owned; ++i) {
            const real a = p.x[i] < 1 ? real(0) : real(1);
            p.x[i] = std::min(std::max(p.x[i] + static_cast<real>(u(rng)), a), std::nextafter(a + 1, a));
            p.y[i] = std::min(std::max(p.y[i] + static_cast<real>(u(rng)), real(0)), std::nextafter(real(1), real(0)));
        }
        dom.migrate(p, true);
        carried = work.size() == p.n_owned;
        for (std::size_t i = 0; carried && i < p.n_owned; ++i) carried = work[i] == workOf(p, i);
        MPI_CHECK(carried);
        MPI_CHECK(static_cast<std::size_t>(comm.sum(static_cast<std::int64_t>(p.n_owned))) == n);
        MPI_CHECK(dom.imbalance(p) <= 1.1);
    }
    // a rank without work (here: all of them) drops it: the kind weights alone again
    work.clear();
    dom.migrate(p, true);
    MPI_CHECK(work.empty());
    MPI_CHECK(dom.workFactor(p, 0) == 1.0);
}

TEST_CASE("halo: summation density on many ranks equals one rank's for every particle", "[mpi][core]") {
    Communicator comm;
    auto solo = comm.split(comm.rank() == 0 ? 0 : 1);
    for (int dim : {2, 3}) {
        for (bool periodic : {false, true}) {
            const Vec3 lo{0, 0, 0}, hi{1.0, 0.6, real(dim == 3 ? 0.5 : 0.0)};
            const std::size_t n = dim == 2 ? 4000 : 6000;
            const real h = dim == 2 ? real(0.02) : real(0.04);
            const Kernel K(KernelType::WendlandC2, dim, h);
            const real width = K.support() * real(1.25);
            auto run = [&](const Communicator& c, int mod, int rem) {
                Particles p = randomCloud(n, dim, lo, hi, 99u + dim, mod, rem);
                DomainComm dom(c, options(dim, lo, hi, periodic, width));
                CellList cl;
                buildHalo(dom, cl, p, dim, lo, hi, K.support(), width);
                const std::vector<real> rho = densitySum(p, cl, K);
                for (std::size_t i = 0; i < p.n_owned; ++i) p.rho[i] = rho[i];
                return p;
            };
            Particles multi = run(comm, comm.size(), comm.rank());
            const Snapshot a = gather(multi);
            Particles single;
            if (comm.isRoot()) single = run(*solo, 1, 0);
            const Snapshot b = gather(single);
            bool bitwise = true, brute_ok = true, ids = true;
            double worst = 0;
            if (comm.isRoot()) {
                ids = a.id == b.id;
                const auto &ra = a.field("rho"), &rb = b.field("rho");
                for (std::size_t k = 0; ids && k < a.size(); ++k) bitwise = bitwise && ra[k] == rb[k];
                // and against an O(N^2) sum with the minimum-image distance
                const auto &x = b.field("x"), &y = b.field("y"), &z = b.field("z"), &m = b.field("m");
                const double L[3] = {hi.x - lo.x, hi.y - lo.y, hi.z - lo.z};
                for (std::size_t i = 0; i < b.size(); ++i) {
                    double r = m[i] * K.W(0);
                    for (std::size_t j = 0; j < b.size(); ++j) {
                        if (j == i) continue;
                        double d[3] = {x[i] - x[j], y[i] - y[j], z[i] - z[j]};
                        for (int a2 = 0; a2 < dim && periodic; ++a2) d[a2] -= L[a2] * std::round(d[a2] / L[a2]);
                        const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
                        if (r2 < double(K.support()) * K.support()) r += m[j] * K.W(static_cast<real>(std::sqrt(r2)));
                    }
                    worst = std::max(worst, std::abs(r - rb[i]) / r);
                }
                // float: one-signed sums of 10-60 terms, a few ulps each (measured 4e-7 to 1.6e-6)
                brute_ok = worst < test::tol(1e-12, 1e-5);
            }
            INFO("dim " << dim << (periodic ? " periodic" : "") << ": " << comm.size()
                        << " ranks vs 1; worst relative difference to the O(N^2) sum " << worst);
            MPI_CHECK(rootSays(ids));
            MPI_CHECK(rootSays(bitwise)); // same neighbour order, so the same bits
            MPI_CHECK(rootSays(brute_ok));
        }
    }
}

TEST_CASE("ghost refresh sends only the requested, modified field groups", "[mpi][core]") {
    Communicator comm;
    const int dim = 3;
    const Vec3 lo{0, 0, 0}, hi{1, 1, 1};
    const real width = 0.1;
    Particles p = randomCloud(3000, dim, lo, hi, 5u, comm.size(), comm.rank());
    p.drho.clear(); // a field that is not allocated (on every rank) is never sent
    DomainComm dom(comm, options(dim, lo, hi, true, width));
    dom.decompose(p);
    dom.migrate(p);
    dom.rebuildGhosts(p);
    MPI_REQUIRE(p.drho.empty());
    const std::size_t entries = dom.sentGhostEntries();
    auto sent = [&] { return dom.stats().bytes_sent; };

    // nothing was modified: a refresh sends nothing
    double b0 = sent();
    dom.refreshGhosts(p, kGroupPosition | kGroupDensity);
    MPI_CHECK(sent() == b0);

    // positions modified; asking for positions and densities sends positions only
    for (std::size_t i = 0; i < p.n_owned; ++i) p.x[i] += real(1e-3);
    dom.markModified(kGroupPosition);
    b0 = sent();
    dom.refreshGhosts(p, kGroupPosition | kGroupDensity);
    MPI_CHECK(sent() - b0 == static_cast<double>(entries * 3 * sizeof(real)));
    MPI_CHECK((dom.staleGroups() & kGroupPosition) == 0u);

    // everything modified; the force stage's groups go, acceleration (owned only) does not
    dom.markModified(kGroupAll);
    const unsigned force_reads = kGroupPosition | kGroupVelocity | kGroupDensity | kGroupPressure | kGroupMass |
                                 kGroupStatic | kGroupWallVelocity;
    std::size_t per_entry = 0;
    for (auto& f : p.realFields())
        if ((f.group & force_reads) && !f.data->empty()) per_entry += sizeof(real);
    for (auto& f : p.intFields())
        if (f.group & force_reads) per_entry += f.data32 ? 4 : 8;
    b0 = sent();
    dom.refreshGhosts(p, force_reads);
    MPI_CHECK(sent() - b0 == static_cast<double>(entries * per_entry));

    // the ghost copies hold the owners' values (checked by id against a gather of the owners;
    // a periodic image carries its shifted position)
    const Snapshot owners = gather(p);
    std::vector<std::int64_t> gid(p.id.begin() + static_cast<long>(p.n_owned), p.id.end());
    std::vector<double> gx(p.x.begin() + static_cast<long>(p.n_owned), p.x.end());
    std::vector<double> grho(p.rho.begin() + static_cast<long>(p.n_owned), p.rho.end());
    // send the ghost lists to rank 0
    int ng = static_cast<int>(gid.size());
    std::vector<int> counts(static_cast<std::size_t>(comm.size())), displ(counts.size());
    MPI_Gather(&ng, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    int total = 0;
    for (std::size_t r = 0; r < counts.size(); ++r) { displ[r] = total; total += counts[r]; }
    std::vector<std::int64_t> all_id(static_cast<std::size_t>(std::max(total, 1)));
    std::vector<double> all_x(all_id.size()), all_rho(all_id.size());
    MPI_Gatherv(gid.data(), ng, MPI_INT64_T, all_id.data(), counts.data(), displ.data(), MPI_INT64_T, 0, MPI_COMM_WORLD);
    MPI_Gatherv(gx.data(), ng, MPI_DOUBLE, all_x.data(), counts.data(), displ.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD);
    MPI_Gatherv(grho.data(), ng, MPI_DOUBLE, all_rho.data(), counts.data(), displ.data(), MPI_DOUBLE, 0, MPI_COMM_WORLD);
    bool ok = true;
    if (comm.isRoot()) {
        const auto& ox = owners.field("x");
        const auto& orho = owners.field("rho");
        for (int k = 0; k < total; ++k) {
            const auto it = std::lower_bound(owners.id.begin(), owners.id.end(), all_id[static_cast<std::size_t>(k)]);
            const std::size_t o = static_cast<std::size_t>(it - owners.id.begin());
            ok = ok && it != owners.id.end() && *it == all_id[static_cast<std::size_t>(k)];
            if (!ok) break;
            const double shift = all_x[static_cast<std::size_t>(k)] - ox[o];
            ok = ok && orho[o] == all_rho[static_cast<std::size_t>(k)] &&
                 (shift == 0 || std::abs(std::abs(shift) - 1.0) < test::tol(1e-12, 1e-6)); // float: x + 1 rounds to ulp(2)
        }
    }
    MPI_CHECK(rootSays(ok));
}

TEST_CASE("overlap: interior particles need no ghost, so their sums can run during a split refresh",
          "[mpi][core]") {
    Communicator comm;
    const int dim = 3;
    const Vec3 lo{0, 0, 0}, hi{1.0, 0.6, 0.5};
    const Kernel K(KernelType::WendlandC2, dim, real(0.04));
    const real width = K.support() * real(1.25);
    for (bool periodic : {false, true}) {
        Particles p = randomCloud(6000, dim, lo, hi, 17u, comm.size(), comm.rank());
        DomainComm dom(comm, options(dim, lo, hi, periodic, width));
        CellList cl;
        buildHalo(dom, cl, p, dim, lo, hi, K.support(), width);
        const std::size_t n = p.n_owned, total = p.x.size();

        // isInterior(x, support) holds only where no ghost lies within the support
        std::vector<char> interior(n);
        std::size_t n_interior = 0, wrong = 0;
        const real s2 = K.support() * K.support();
        for (std::size_t i = 0; i < n; ++i) {
            interior[i] = dom.isInterior(Vec3{p.x[i], p.y[i], p.z[i]}, K.support()) ? 1 : 0;
            n_interior += interior[i];
            if (!interior[i]) continue;
            for (std::size_t g = n; g < total; ++g) {
                const real dx = p.x[i] - p.x[g], dy = p.y[i] - p.y[g], dz = p.z[i] - p.z[g];
                if (dx * dx + dy * dy + dz * dz < s2) ++wrong;
            }
        }
        INFO((periodic ? "periodic" : "walled") << ": " << n_interior << " of " << n << " owned particles interior on rank "
                                                 << comm.rank() << ", " << wrong << " interior-ghost pairs in reach");
        MPI_CHECK(wrong == 0u);
        // the test means something: on one walled rank everything is interior, else some are not
        if (comm.size() == 1 && !periodic) MPI_CHECK(n_interior == n);
        else MPI_CHECK(n_interior < n);
        MPI_CHECK(n_interior > 0u);

        // new owned masses; the ghosts' copies are poisoned until the refresh lands
        for (std::size_t i = 0; i < n; ++i) p.m[i] = p.m[i] * 2 + 1;
        for (std::size_t g = n; g < total; ++g) p.m[g] = std::numeric_limits<real>::quiet_NaN();
        dom.markModified(kGroupMass);
        dom.beginRefresh(p, kGroupMass);
        std::vector<real> rho(n, real(-1));
        auto sumOf = [&](std::size_t i) {
            real r = p.m[i] * K.W(0);
            forEachNeighborAt(cl.indexView(), cl.sortedX(), cl.sortedY(), cl.sortedZ(), p.x[i], p.y[i], p.z[i],
                              static_cast<std::uint32_t>(i), s2,
                              [&](std::uint32_t j, const Vec3&, real r2) { r += p.m[j] * K.W(std::sqrt(r2)); });
            return r;
        };
        for (std::size_t i = 0; i < n; ++i)
            if (interior[i]) rho[i] = sumOf(i); // before the ghosts' masses are in
        dom.finishRefresh(p);
        bool ghosts_in = true;
        for (std::size_t g = n; g < total; ++g) ghosts_in = ghosts_in && std::isfinite(p.m[g]);
        MPI_CHECK(ghosts_in);
        for (std::size_t i = 0; i < n; ++i)
            if (!interior[i]) rho[i] = sumOf(i);
        // the split order gives the bits of a sum over the refreshed halo
        const std::vector<real> ref = densitySum(p, cl, K);
        bool same = true;
        for (std::size_t i = 0; i < n; ++i) same = same && std::isfinite(rho[i]) && rho[i] == ref[i];
        MPI_CHECK(same);
    }
}
