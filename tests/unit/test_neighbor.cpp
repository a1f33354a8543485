// Cell-list neighbour search against brute force on random particles.
#include <amalgam/neighbor/cell_list.hpp>
#include <amalgam/neighbor/neighbor_batch.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstring>
#include <limits>
#include <random>
#include <set>

using namespace amalgam;

namespace {
Particles randomParticles(std::size_t n, int dim, const Vec3& lo, const Vec3& hi, unsigned seed) {
    Particles p;
    p.setOwned(n);
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    for (std::size_t i = 0; i < n; ++i) {
        p.x[i] = lo.x + (hi.x - lo.x) * u(rng);
        p.y[i] = lo.y + (hi.y - lo.y) * u(rng);
        p.z[i] = dim == 3 ? lo.z + (hi.z - lo.z) * u(rng) : 0;
        p.id[i] = static_cast<std::int64_t>(n - i) * 7; // ids not in slot order
        p.m[i] = static_cast<real>(i); // a tag to check that fields move together
    }
    return p;
}
} // namespace

TEST_CASE("cell-list pairs equal brute-force pairs on random particles", "[core][neighbor]") {
    for (int dim : {2, 3}) {
        const Vec3 lo{-0.3, 0.1, -0.2}, hi{0.7, 0.9, 0.4};
        const std::size_t n = dim == 2 ? 3000 : 4000;
        Particles p = randomParticles(n, dim, lo, hi, 42u + dim);
        // remember each particle's position by its id before the sort reorders the slots
        std::vector<std::pair<std::int64_t, double>> before;
        for (std::size_t i = 0; i < n; ++i) before.emplace_back(p.id[i], p.x[i] + 3 * p.y[i] + 5 * p.z[i] + p.m[i]);

        const real support = dim == 2 ? 0.041 : 0.083;
        CellList cl;
        cl.setGeometry(dim, lo, hi, support, support);
        cl.build(p);

        // fields moved together: the id -> (position, tag) map is unchanged
        std::vector<std::pair<std::int64_t, double>> after;
        for (std::size_t i = 0; i < n; ++i) after.emplace_back(p.id[i], p.x[i] + 3 * p.y[i] + 5 * p.z[i] + p.m[i]);
        std::sort(before.begin(), before.end());
        std::sort(after.begin(), after.end());
        CHECK(before == after);

        // sorted by cell, and by id within a cell
        const auto& cell = cl.cellOfSlot();
        for (std::size_t i = 1; i < n; ++i) {
            REQUIRE(cell[i - 1] <= cell[i]);
            if (cell[i - 1] == cell[i]) REQUIRE(p.id[i - 1] < p.id[i]);
        }

        std::set<std::pair<std::int64_t, std::int64_t>> found;
        const CellGridView g = cl.view();
        std::size_t visits = 0;
        for (std::uint32_t i = 0; i < n; ++i)
            forEachNeighbor(g, p.x.data(), p.y.data(), p.z.data(), i, support * support,
                            [&](std::uint32_t j, const Vec3& xij, real r2) {
                                ++visits;
                                CHECK(r2 == Approx(norm2(xij)));
                                found.emplace(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
                            });
        std::set<std::pair<std::int64_t, std::int64_t>> brute;
        for (auto [i, j] : bruteForcePairs(p, dim, support))
            brute.emplace(std::min(p.id[i], p.id[j]), std::max(p.id[i], p.id[j]));
        INFO("dim " << dim << ": " << brute.size() << " pairs");
        CHECK(brute.size() > 10 * n / 2); // a meaningful number of neighbours
        CHECK(found == brute);
        CHECK(visits == 2 * brute.size()); // each pair seen once from each side, never twice
    }
}

TEST_CASE("trimmed rows on grids of reach 1, 2 and 3 visit the whole block's pairs in its order", "[core][neighbor]") {
    // forEachNeighborAt skips the rows and cells of the block that cannot hold a neighbour
    // (RowTrim); the pairs and their order must stay those of the whole block. Points on a
    // lattice aligned with the cells (pairs at exactly the support, points on cell faces), in
    // random places, and outside the grid (clamped into its edge cells) are all tested.
    for (int dim : {2, 3}) {
        const Vec3 lo{-0.3, 0.1, -0.2}, hi{0.7, 0.9, 0.4};
        const real support = dim == 2 ? real(0.04) : real(0.08);
        Particles p = randomParticles(dim == 2 ? 2500 : 3500, dim, lo, hi, 91u + dim);
        const std::size_t nr = p.size();
        // a lattice of spacing support / 4 from the lower corner, and points beyond the grid
        const real h = support / 4;
        std::vector<Vec3> extra;
        for (int a = 0; a < 12; ++a)
            for (int b = 0; b < 12; ++b)
                for (int c = 0; c < (dim == 3 ? 6 : 1); ++c)
                    extra.push_back(Vec3{lo.x + a * h, lo.y + b * h, dim == 3 ? lo.z + c * h : real(0)});
        for (int k = 0; k < 40; ++k)
            extra.push_back(Vec3{k % 2 ? hi.x + real(0.3) : lo.x - real(0.25), lo.y + real(0.02) * k,
                                 dim == 3 ? hi.z + real(0.2) * (k % 3) : real(0)});
        p.setOwned(nr + extra.size());
        for (std::size_t k = 0; k < extra.size(); ++k) {
            p.x[nr + k] = extra[k].x;
            p.y[nr + k] = extra[k].y;
            p.z[nr + k] = extra[k].z;
            p.id[nr + k] = static_cast<std::int64_t>(100000 + k);
        }
        for (int reach : {1, 2, 3}) {
            CellList cl;
            cl.setGeometry(dim, lo, hi, support / reach, support, reach);
            Particles q = p;
            cl.build(q);
            const CellGridView g = cl.view();
            REQUIRE(g.reach == reach);
            const std::uint32_t n = static_cast<std::uint32_t>(q.n_owned);
            std::size_t trimmed_candidates = 0, block_candidates = 0;
            bool same = true;
            std::set<std::pair<std::int64_t, std::int64_t>> found;
            for (std::uint32_t i = 0; i < n && same; ++i) {
                std::vector<std::uint32_t> got, want;
                forEachNeighbor(g, q.x.data(), q.y.data(), q.z.data(), i, support * support,
                                [&](std::uint32_t j, const Vec3&, real) { got.push_back(j); });
                // the whole block, untrimmed
                const CellBlock b = neighborCells(g, q.x[i], q.y[i], q.z[i]);
                const RowTrim trim(g, q.x[i], q.y[i], q.z[i], support * support);
                for (int kz = b.z0; kz <= b.z1; ++kz)
                    for (int ky = b.y0; ky <= b.y1; ++ky) {
                        const std::uint32_t begin = g.cell_start[g.cellIndex(b.x0, ky, kz)];
                        const std::uint32_t end = g.cell_end[g.cellIndex(b.x1, ky, kz)];
                        block_candidates += end - begin;
                        int x0, x1;
                        if (trim.span(g, b, ky, kz, x0, x1))
                            trimmed_candidates += g.cell_end[g.cellIndex(x1, ky, kz)] -
                                                  g.cell_start[g.cellIndex(x0, ky, kz)];
                        for (std::uint32_t k = begin; k < end; ++k) {
                            const Vec3 xij{q.x[i] - q.x[k], q.y[i] - q.y[k], q.z[i] - q.z[k]};
                            if (norm2(xij) < support * support && k != i) want.push_back(k);
                        }
                    }
                same = got == want;
                for (std::uint32_t j : got) found.emplace(std::min(q.id[i], q.id[j]), std::max(q.id[i], q.id[j]));
            }
            std::set<std::pair<std::int64_t, std::int64_t>> brute;
            for (auto [i, j] : bruteForcePairs(q, dim, support))
                brute.emplace(std::min(q.id[i], q.id[j]), std::max(q.id[i], q.id[j]));
            INFO("dim " << dim << ", reach " << reach << ": " << brute.size() << " pairs, candidates "
                        << trimmed_candidates << " trimmed of " << block_candidates);
            CHECK(same);
            CHECK(found == brute);
            CHECK(brute.size() > 5 * n);
            // the trim pays: fewer candidates than the block, and fewer with a finer grid
            CHECK(trimmed_candidates < block_candidates);
        }
    }
}

TEST_CASE("cell-list order does not depend on the input order", "[core][neighbor]") {
    const int dim = 2;
    const Vec3 lo{0, 0, 0}, hi{1, 1, 0};
    Particles a = randomParticles(500, dim, lo, hi, 7);
    Particles b = a;
    // reverse b's slots
    std::vector<std::size_t> rev(500);
    for (std::size_t k = 0; k < 500; ++k) rev[k] = 499 - k;
    b.permute(rev);
    CellList ca, cb;
    ca.setGeometry(dim, lo, hi, 0.05, 0.05);
    cb.setGeometry(dim, lo, hi, 0.05, 0.05);
    ca.build(a);
    cb.build(b);
    CHECK(a.id == b.id);
    CHECK(a.x == b.x);
}

TEST_CASE("strided parts of the neighbour loop visit its pairs, each once", "[core][neighbor]") {
    for (int dim : {2, 3}) {
        const Vec3 lo{-0.3, 0.1, -0.2}, hi{0.7, 0.9, 0.4};
        Particles p = randomParticles(dim == 2 ? 2000 : 3000, dim, lo, hi, 17u + dim);
        const real support = dim == 2 ? 0.041 : 0.083;
        CellList cl;
        cl.setGeometry(dim, lo, hi, support, support);
        cl.build(p);
        const CellGridView g = cl.view();
        const std::uint32_t n = static_cast<std::uint32_t>(p.n_owned);
        std::vector<std::pair<std::uint32_t, std::uint32_t>> whole;
        for (std::uint32_t i = 0; i < n; ++i)
            forEachNeighbor(g, p.x.data(), p.y.data(), p.z.data(), i, support * support,
                            [&](std::uint32_t j, const Vec3&, real) { whole.emplace_back(i, j); });
        REQUIRE(whole.size() > 10 * n);
        for (std::uint32_t parts : {1u, 2u, 3u, 8u}) {
            std::vector<std::pair<std::uint32_t, std::uint32_t>> split;
            for (std::uint32_t i = 0; i < n; ++i)
                for (std::uint32_t part = 0; part < parts; ++part)
                    forEachNeighborStrided(g, p.x.data(), p.y.data(), p.z.data(), p.x[i], p.y[i], p.z[i], i,
                                           support * support, part, parts,
                                           [&](std::uint32_t j, const Vec3&, real) { split.emplace_back(i, j); });
            if (parts == 1) CHECK(split == whole); // one part is the loop, in its order
            std::sort(split.begin(), split.end());
            std::vector<std::pair<std::uint32_t, std::uint32_t>> sorted = whole;
            std::sort(sorted.begin(), sorted.end());
            INFO("dim " << dim << ", " << parts << " parts");
            CHECK(split == sorted);
        }
    }
}

TEST_CASE("the batched neighbour sum visits forEachNeighborAt's pairs in its order, with its x_ij and r^2", "[core][neighbor]") {
    // indexed views (the CPU force pass's), random points plus a dense cluster whose rows hold
    // more candidates than one batch (64), in 2D and 3D
    for (int dim : {2, 3}) {
        const Vec3 lo{-0.3, 0.1, -0.2}, hi{0.7, 0.9, 0.4};
        Particles p = randomParticles(dim == 2 ? 2000 : 3000, dim, lo, hi, 23u + dim);
        const std::size_t n0 = p.n_owned, extra = 600;
        Particles q = randomParticles(n0 + extra, dim, Vec3{0.2, 0.4, 0.0}, Vec3{0.24, 0.44, 0.04}, 5u);
        for (std::size_t i = 0; i < n0; ++i) {
            q.x[i] = p.x[i];
            q.y[i] = p.y[i];
            q.z[i] = p.z[i];
        }
        const real support = dim == 2 ? 0.041 : 0.083, s2 = support * support;
        CellList cl;
        cl.setGeometry(dim, lo, hi, support, support);
        cl.index(q);
        const CellGridView g = cl.indexView();
        const real *xs = cl.sortedX(), *ys = cl.sortedY(), *zs = cl.sortedZ();
        const std::vector<std::uint32_t>& slot = cl.sortedSlots();
        struct Pair {
            std::uint32_t i, j;
            real r2, dx, dy, dz;
        };
        const auto same = [](const Pair& a, const Pair& b) {
            return a.i == b.i && a.j == b.j && std::memcmp(&a.r2, &b.r2, sizeof(real)) == 0 &&
                   std::memcmp(&a.dx, &b.dx, sizeof(real)) == 0 && std::memcmp(&a.dy, &b.dy, sizeof(real)) == 0 &&
                   std::memcmp(&a.dz, &b.dz, sizeof(real)) == 0;
        };
        std::vector<Pair> loop, batched;
        bool entries = true;
        std::size_t longest = 0;
        for (std::uint32_t i = 0; i < q.n_owned; ++i) {
            forEachNeighborAt(g, xs, ys, zs, q.x[i], q.y[i], q.z[i], i, s2, [&](std::uint32_t j, const Vec3& d, real r2) {
                loop.push_back(Pair{i, j, r2, d.x, d.y, d.z});
            });
            const std::size_t before = batched.size();
            const std::size_t count = sumNeighborsBatched(
                g, xs, ys, zs, q.x[i], q.y[i], q.z[i], i, s2, std::size_t{0},
                [&](std::size_t& c, std::uint32_t j, std::uint32_t k, const Vec3& d, real r2) {
                    entries = entries && slot[k] == j && xs[k] == q.x[j] && ys[k] == q.y[j] && zs[k] == q.z[j];
                    batched.push_back(Pair{i, j, r2, d.x, d.y, d.z});
                    ++c;
                });
            CHECK(count == batched.size() - before);
            longest = std::max(longest, count);
        }
        INFO(dim << "d: " << loop.size() << " pairs, the most for one point " << longest);
        // the cluster: a point with more than a batch of neighbours, all within a few cells,
        // so its rows hold more than one batch of candidates (64)
        REQUIRE(longest > 64);
        CHECK(entries);
        REQUIRE(batched.size() == loop.size());
        std::size_t differ = 0;
        for (std::size_t e = 0; e < loop.size(); ++e) differ += same(loop[e], batched[e]) ? 0 : 1;
        CHECK(differ == 0);
    }
}

TEST_CASE("the cell grid puts far-away, infinite and NaN positions in a cell of the grid", "[core][neighbor]") {
    CellGridView g;
    g.dim = 3;
    g.origin = Vec3{-1, -1, -1};
    g.inv_cell = real(4); // cells of 0.25 m
    g.nx = 8; g.ny = 6; g.nz = 4;
    int cx, cy, cz;
    // inside: floor((q - o) / cell)
    g.globalCoords(real(0.3), real(-0.9), real(-0.01), cx, cy, cz);
    CHECK(cx == 5); CHECK(cy == 0); CHECK(cz == 3);
    // beyond the int range, infinite or NaN: clamped before the conversion (no overflow)
    const real inf = std::numeric_limits<real>::infinity(), nan = std::numeric_limits<real>::quiet_NaN();
    g.globalCoords(real(1e30), real(-1e30), nan, cx, cy, cz);
    CHECK(cx == 7); CHECK(cy == 0); CHECK(cz == 0);
    g.globalCoords(inf, -inf, real(2), cx, cy, cz);
    CHECK(cx == 7); CHECK(cy == 0); CHECK(cz == 3);
    g.globalCoords(nan, nan, nan, cx, cy, cz);
    CHECK(cx == 0); CHECK(cy == 0); CHECK(cz == 0);
    CHECK(g.cellOf(nan, inf, -inf) == g.cellIndex(0, 5, 0));
}

TEST_CASE("the last good state copies the owned slots of every allocated field, not the ghosts", "[core]") {
    for (const bool solid : {false, true}) {
        Particles p;
        p.solid_enabled = solid;
        p.setOwned(7);
        p.n_owned = 5; // slots 5, 6 play the ghosts
        p.n_ghost = 2;
        // every slot of every field a value of its own
        double v = 1;
        for (auto& f : p.realFields())
            for (auto& x : *f.data) x = static_cast<real>(v++);
        for (auto& f : p.intFields()) {
            if (f.data32) for (auto& x : *f.data32) x = static_cast<std::int32_t>(v++);
            else for (auto& x : *f.data64) x = static_cast<std::int64_t>(v++);
        }
        Particles b;
        b.setOwned(11); // larger, with old values: the copy shrinks it
        p.copyOwnedTo(b);
        CHECK(b.solid_enabled == solid);
        CHECK(b.n_owned == 5);
        CHECK(b.n_ghost == 0);
        auto pf = p.realFields(), bf = b.realFields();
        REQUIRE(pf.size() == bf.size());
        bool same = true;
        for (std::size_t k = 0; k < pf.size(); ++k) {
            same = same && bf[k].data->size() == 5;
            for (std::size_t i = 0; i < 5 && same; ++i) same = (*bf[k].data)[i] == (*pf[k].data)[i];
        }
        auto pi = p.intFields(), bi = b.intFields();
        REQUIRE(pi.size() == bi.size());
        for (std::size_t k = 0; k < pi.size(); ++k)
            for (std::size_t i = 0; i < 5; ++i)
                same = same && (pi[k].data32 ? (*bi[k].data32)[i] == (*pi[k].data32)[i] && bi[k].data32->size() == 5
                                             : (*bi[k].data64)[i] == (*pi[k].data64)[i] && bi[k].data64->size() == 5);
        CHECK(same);
        // a fluid-only store copies no solid field
        if (!solid) CHECK(b.sxx.empty());
    }
}

TEST_CASE("the per-cell block flag is the per-point neighbour-cell test of every point of the cell", "[core][neighbor]") {
    // the wall pass tests a wall's block of cells through its cell's flag (cellBlockFlagged)
    // instead of its own (anyNeighborCellFlagged): the same answer for every point, edges and
    // corners of the grid included; on grids of reach 1, 2 and 3 (the device's finer grids)
    for (int dim : {2, 3})
    for (int reach : {1, 2, 3}) {
        const Vec3 lo{-0.3, 0.1, -0.2}, hi{0.7, 0.9, 0.4};
        const real support = dim == 2 ? 0.041 : 0.083;
        Particles p = randomParticles(dim == 2 ? 3000 : 6000, dim, lo, hi, 5u + dim);
        CellList cl;
        cl.setGeometry(dim, lo, hi, support / reach, support, reach);
        cl.build(p);
        const CellGridView g = cl.view();
        const std::size_t ncell = static_cast<std::size_t>(g.nx) * g.ny * g.nz;
        // sparse flags, so blocks with and without one both occur
        std::vector<std::uint8_t> flag(ncell, 0), block(ncell, 0);
        std::mt19937 rng(3u + dim);
        for (std::size_t c = 0; c < ncell; ++c) flag[c] = rng() % (reach == 1 ? 23 : reach == 2 ? 160 : 500) == 0 ? 1 : 0;
        long set = 0;
        for (std::size_t c = 0; c < ncell; ++c) {
            block[c] = cellBlockFlagged(g, flag.data(), static_cast<std::uint32_t>(c));
            set += block[c];
        }
        INFO("dim " << dim << ", reach " << reach << ": " << ncell << " cells, " << set
                    << " with a flagged cell in their block");
        REQUIRE(set > 0);
        REQUIRE(set < static_cast<long>(ncell));
        // the device's axis passes (cellBlockAxisFlagged along x, y, then z) give every cell's flag
        std::vector<std::uint8_t> pass = flag, next(ncell);
        for (int axis = 0; axis < dim; ++axis) {
            for (std::size_t c = 0; c < ncell; ++c)
                next[c] = cellBlockAxisFlagged(g, pass.data(), static_cast<std::uint32_t>(c), axis);
            pass.swap(next);
        }
        CHECK(pass == block);
        long mismatches = 0;
        // the particles, and points outside the grid (clamped to its edge cells)
        for (std::size_t i = 0; i < p.n_owned; ++i) {
            for (const real s : {real(1), real(3)}) {
                const real x = lo.x + s * (p.x[i] - lo.x), y = p.y[i], z = p.z[i];
                mismatches += anyNeighborCellFlagged(g, flag.data(), x, y, z) != (block[g.cellOf(x, y, z)] != 0);
            }
        }
        CHECK(mismatches == 0);
    }
}
