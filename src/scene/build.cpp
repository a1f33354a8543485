#include <amalgam/fluid/eos.hpp>
#include <amalgam/scene/build.hpp>

#include <cmath>
#include <functional>

namespace amalgam {
namespace {

// Visits every lattice point with the index of the body that claims it (or -1).
void forEachLatticePoint(const Config& cfg, const std::function<void(const Vec3&, int)>& f) {
    const int dim = cfg.domain.dim;
    const real dx = cfg.sph.dx;
    int n[3] = {1, 1, 1};
    for (int d = 0; d < dim; ++d)
        n[d] = static_cast<int>(std::floor((cfg.domain.upper[d] - cfg.domain.lower[d]) / dx + real(1e-9)));
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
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

} // namespace

std::vector<std::size_t> countBodyParticles(const Config& cfg) {
    std::vector<std::size_t> count(cfg.bodies.size(), 0);
    forEachLatticePoint(cfg, [&](const Vec3&, int b) {
        if (b >= 0) ++count[b];
    });
    return count;
}

void buildScene(const Config& cfg, const Communicator& comm, Particles& p) {
    const int dim = cfg.domain.dim;
    const real vol = dim == 2 ? cfg.sph.dx * cfg.sph.dx : cfg.sph.dx * cfg.sph.dx * cfg.sph.dx;
    std::int64_t total = 0;
    forEachLatticePoint(cfg, [&](const Vec3&, int b) { total += b >= 0 ? 1 : 0; });
    const std::int64_t per = total / comm.size(), extra = total % comm.size();
    const std::int64_t first = comm.rank() * per + std::min<std::int64_t>(comm.rank(), extra);
    const std::int64_t mine = per + (comm.rank() < extra ? 1 : 0);
    p.setOwned(static_cast<std::size_t>(mine));

    const real gn = norm(cfg.gravity);
    std::int64_t id = 0;
    std::size_t k = 0;
    forEachLatticePoint(cfg, [&](const Vec3& x, int b) {
        if (b < 0) return;
        const std::int64_t my_id = id++;
        if (my_id < first || my_id >= first + mine) return;
        const BodyConfig& body = cfg.bodies[b];
        const MaterialConfig& mat = cfg.materials[body.material];
        const TaitEos eos(mat.rest_density, mat.sound_speed, mat.gamma);
        real rho = mat.rest_density, pres = 0;
        if (body.kind == BodyKind::Fluid && body.hydrostatic && gn > 0) {
            const real height = -dot(x, cfg.gravity) / gn; // coordinate along -g
            const real depth = std::max(real(0), body.surface - height);
            pres = mat.rest_density * gn * depth;
            rho = eos.density(pres);
        }
        p.x[k] = x.x; p.y[k] = x.y; p.z[k] = x.z;
        const bool fluid = body.kind == BodyKind::Fluid;
        p.vx[k] = fluid ? body.velocity.x : 0;
        p.vy[k] = fluid ? body.velocity.y : 0;
        p.vz[k] = fluid ? body.velocity.z : 0;
        p.rho[k] = rho;
        p.p[k] = pres;
        p.m[k] = rho * vol;
        p.id[k] = my_id;
        p.kind[k] = fluid ? kFluid : kBoundary;
        p.material[k] = body.material;
        ++k;
    });
}

} // namespace amalgam
