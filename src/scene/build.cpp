#include <amalgam/fluid/eos.hpp>
#include <amalgam/scene/build.hpp>
#include <amalgam/solid/constitutive.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include <cmath>
#include <functional>

namespace amalgam {
namespace {

// Lattice size along each axis.
void latticeSize(const Config& cfg, int n[3]) {
    n[0] = n[1] = n[2] = 1;
    for (int d = 0; d < cfg.domain.dim; ++d)
        n[d] = static_cast<int>(std::floor((cfg.domain.upper[d] - cfg.domain.lower[d]) / cfg.sph.dx + real(1e-9)));
}

// Visits the lattice points of rows [row_begin, row_end) (a row is one (j, k) pair, rows in
// k-major order, so rows in order visit points in lattice order) with the index of the body
// that claims each (or -1).
void forEachLatticePoint(const Config& cfg, long row_begin, long row_end,
                         const std::function<void(const Vec3&, int)>& f) {
    const int dim = cfg.domain.dim;
    const real dx = cfg.sph.dx;
    int n[3];
    latticeSize(cfg, n);
    for (long row = row_begin; row < row_end; ++row) {
        const int j = static_cast<int>(row % n[1]), k = static_cast<int>(row / n[1]);
        for (int i = 0; i < n[0]; ++i) {
            Vec3 x{cfg.domain.lower.x + (i + real(0.5)) * dx, cfg.domain.lower.y + (j + real(0.5)) * dx,
                   dim == 3 ? cfg.domain.lower.z + (k + real(0.5)) * dx : real(0)};
            int owner = -1;
            for (std::size_t b = 0; b < cfg.bodies.size(); ++b)
                if (cfg.bodies[b].shape.contains(x, dim)) {
                    owner = static_cast<int>(b);
                    break;
                }
            f(x, owner);
        }
    }
}

long latticeRows(const Config& cfg) {
    int n[3];
    latticeSize(cfg, n);
    return static_cast<long>(n[1]) * n[2];
}

} // namespace

std::vector<std::size_t> countBodyParticles(const Config& cfg) {
    std::vector<std::size_t> count(cfg.bodies.size(), 0);
    forEachLatticePoint(cfg, 0, latticeRows(cfg), [&](const Vec3&, int b) {
        if (b >= 0) ++count[b];
    });
    return count;
}

void buildScene(const Config& cfg, const Communicator& comm, Particles& p) {
    const int dim = cfg.domain.dim;
    const real vol = dim == 2 ? cfg.sph.dx * cfg.sph.dx : cfg.sph.dx * cfg.sph.dx * cfg.sph.dx;
    // each rank samples a contiguous block of lattice rows; ids follow lattice order, so a rank's
    // first id is the number of particles in the rows before its block
    const long rows = latticeRows(cfg), P = comm.size(), r = comm.rank();
    const long row_begin = r * (rows / P) + std::min(r, rows % P);
    const long row_end = row_begin + rows / P + (r < rows % P ? 1 : 0);
    std::int64_t mine = 0;
    forEachLatticePoint(cfg, row_begin, row_end, [&](const Vec3&, int b) { mine += b >= 0 ? 1 : 0; });
    const std::int64_t first = comm.exclusiveScan(mine);
    // solid fields exist only when a material is a solid (allocated by setOwned)
    p.solid_enabled = configHasSolids(cfg);
    p.setOwned(static_cast<std::size_t>(mine));

    const real gn = norm(cfg.gravity);
    std::int64_t id = first;
    std::size_t k = 0;
    forEachLatticePoint(cfg, row_begin, row_end, [&](const Vec3& x, int b) {
        if (b < 0) return;
        const std::int64_t my_id = id++;
        const BodyConfig& body = cfg.bodies[b];
        const MaterialConfig& mat = cfg.materials[body.material];
        const TaitEos eos(mat.rest_density, mat.sound_speed, mat.gamma);
        real rho = mat.rest_density, pres = 0;
        SymTensor3 s0{};
        if (body.hydrostatic && gn > 0) {
            const real height = -dot(x, cfg.gravity) / gn; // coordinate along -g
            const real depth = std::max(real(0), body.surface - height);
            const real q = mat.rest_density * gn * depth; // weight of the column above
            if (body.kind == BodyKind::Fluid) {
                pres = q;
            } else {
                // geostatic start: sigma = -q (K0 I + (1 - K0) g^ g^), the confined state
                const solid::GeostaticState st =
                    solid::geostaticState(q, solid::geostaticK0(mat.solid.poisson_ratio), (1 / gn) * cfg.gravity);
                pres = st.p;
                s0 = st.s;
            }
            rho = eos.density(pres);
        }
        p.x[k] = x.x; p.y[k] = x.y; p.z[k] = x.z;
        const bool fluid = body.kind == BodyKind::Fluid;
        const bool solid = body.kind == BodyKind::Solid;
        const bool moves = fluid || (solid && !body.fixed); // walls and fixed solids stay at rest
        p.vx[k] = moves ? body.velocity.x : 0;
        p.vy[k] = moves ? body.velocity.y : 0;
        p.vz[k] = moves ? body.velocity.z : 0;
        p.rho[k] = rho;
        p.p[k] = pres;
        p.m[k] = rho * vol;
        p.id[k] = my_id;
        p.kind[k] = fluid ? kFluid : (solid ? (body.fixed ? kFixedSolid : kSolid) : kBoundary);
        p.material[k] = body.material;
        if (p.solid_enabled) {
            p.sxx[k] = s0.xx; p.sxy[k] = s0.xy; p.sxz[k] = s0.xz;
            p.syy[k] = s0.yy; p.syz[k] = s0.yz; p.szz[k] = s0.zz;
        }
        ++k;
    });
}

} // namespace amalgam
