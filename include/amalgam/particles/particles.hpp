// SPDX-License-Identifier: BSD-3-Clause
//! \file particles.hpp
//! \brief The structure-of-arrays particle store.
//!
//! Slots [0, n_owned) are the rank's own particles, [n_owned, n_owned + n_ghost) ghost copies
//! (from neighbouring ranks or periodic images) that neighbour sums read but never update.
//! Every per-particle array is a separate contiguous std::vector, so the CPU loops and the
//! CUDA kernels read them with unit stride and a GPU copy is one memcpy per field.
//!
//! Fields are described once, in `realFields()` / `intFields()`: name, unit, description and
//! the ghost-refresh group. Migration, checkpoints and output iterate over these tables, so a
//! module that adds a field adds one line there and nothing else. Module fields that a deck
//! does not enable stay empty (size 0): no memory, no halo bytes.
#pragma once

#include <amalgam/core/types.hpp>

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

namespace amalgam {

//! Particle kinds.
enum ParticleKind : std::int32_t {
    kFluid = 0,      //!< moves; pressure, viscosity
    kBoundary = 1,   //!< wall particle at rest; state extrapolated from its neighbours (Adami)
    kSolid = 2,      //!< moves; carries deviatoric stress (elastoplastic solid, sand)
    kFixedSolid = 3, //!< solid held at rest (a clamp); carries stress, never moves
};

//! Ghost-refresh groups: each stage names the groups its neighbour sums read.
enum FieldGroup : unsigned {
    kGroupNone = 0,
    kGroupPosition = 1u << 0,  //!< x, y, z
    kGroupVelocity = 1u << 1,  //!< vx, vy, vz
    kGroupDensity = 1u << 2,   //!< rho
    kGroupPressure = 1u << 3,  //!< p
    kGroupStatic = 1u << 4,    //!< kind, material, id (constant between ghost rebuilds)
    kGroupAccel = 1u << 5,     //!< ax, ay, az, drho (owned only; never refreshed)
    kGroupMass = 1u << 6,      //!< m (wall particles' mass follows their density every step)
    kGroupWallVelocity = 1u << 7, //!< wvx, wvy, wvz: wall no-slip velocity (set by the wall stage)
    kGroupStress = 1u << 10,   //!< sxx..szz deviatoric stress, artificial stress, kernel correction (solid module)
    kGroupAll = ~0u,
};

//! Reorders entries [0, perm.size()) of d so that new entry k holds old entry perm[k] (`tmp`:
//! scratch, resized to perm.size()). Particles::permute applies it to every allocated real
//! field; arrays kept beside the particles (e.g. the solver's work per particle) follow the
//! same permutations with it.
template <class T>
inline void permuteEntries(std::vector<T>& d, const std::vector<std::size_t>& perm, std::vector<T>& tmp) {
    tmp.resize(perm.size());
    for (std::size_t k = 0; k < perm.size(); ++k) tmp[k] = d[perm[k]];
    std::copy(tmp.begin(), tmp.end(), d.begin());
}

struct RealFieldInfo {
    const char* name;
    const char* unit;
    const char* description;
    unsigned group;
    std::vector<real>* data;
};

struct IntFieldInfo {
    const char* name;
    const char* description;
    unsigned group;
    std::vector<std::int32_t>* data32; //!< exactly one of data32 / data64 is set
    std::vector<std::int64_t>* data64;
};

class Particles {
public:
    std::size_t n_owned{0};
    std::size_t n_ghost{0};

    std::vector<real> x, y, z;    //!< position [m]
    std::vector<real> vx, vy, vz; //!< velocity [m/s]
    std::vector<real> ax, ay, az; //!< acceleration [m/s^2]
    std::vector<real> rho;        //!< density [kg/m^3]
    std::vector<real> drho;       //!< density rate [kg/m^3/s]
    std::vector<real> p;          //!< pressure [Pa]
    std::vector<real> m;          //!< mass [kg]
    std::vector<real> wvx, wvy, wvz; //!< wall particles: no-slip velocity extrapolated from the fluid [m/s]
    std::vector<std::int64_t> id; //!< global stable id
    std::vector<std::int32_t> kind;     //!< ParticleKind
    std::vector<std::int32_t> material; //!< material index

    //! Elastoplastic solid module: allocated (listed in the tables) only when enabled.
    bool solid_enabled{false};
    std::vector<real> sxx, sxy, sxz, syy, syz, szz;       //!< deviatoric stress [Pa]
    std::vector<real> dsxx, dsxy, dsxz, dsyy, dsyz, dszz; //!< its rate [Pa/s]
    std::vector<real> rxx, rxy, rxz, ryy, ryz, rzz;       //!< artificial stress R [m^5/(kg s^2)], scratch
    std::vector<real> bxx, bxy, bxz, byy, byz, bzz;       //!< kernel gradient correction B = M^-1 [-], scratch
    std::vector<real> eps_p;                              //!< accumulated plastic strain [-]
    std::vector<std::int32_t> yielded;                    //!< 1 where the last step yielded

    std::size_t size() const { return n_owned + n_ghost; }

    std::vector<RealFieldInfo> realFields() {
        std::vector<RealFieldInfo> f = coreRealFields();
        if (solid_enabled) {
            const RealFieldInfo solid[] = {
                {"sxx", "Pa", "deviatoric stress xx", kGroupStress, &sxx},
                {"sxy", "Pa", "deviatoric stress xy", kGroupStress, &sxy},
                {"sxz", "Pa", "deviatoric stress xz", kGroupStress, &sxz},
                {"syy", "Pa", "deviatoric stress yy", kGroupStress, &syy},
                {"syz", "Pa", "deviatoric stress yz", kGroupStress, &syz},
                {"szz", "Pa", "deviatoric stress zz", kGroupStress, &szz},
                {"dsxx", "Pa/s", "deviatoric stress rate xx", kGroupAccel, &dsxx},
                {"dsxy", "Pa/s", "deviatoric stress rate xy", kGroupAccel, &dsxy},
                {"dsxz", "Pa/s", "deviatoric stress rate xz", kGroupAccel, &dsxz},
                {"dsyy", "Pa/s", "deviatoric stress rate yy", kGroupAccel, &dsyy},
                {"dsyz", "Pa/s", "deviatoric stress rate yz", kGroupAccel, &dsyz},
                {"dszz", "Pa/s", "deviatoric stress rate zz", kGroupAccel, &dszz},
                {"rxx", "m^5/(kg s^2)", "artificial stress xx", kGroupStress, &rxx},
                {"rxy", "m^5/(kg s^2)", "artificial stress xy", kGroupStress, &rxy},
                {"rxz", "m^5/(kg s^2)", "artificial stress xz", kGroupStress, &rxz},
                {"ryy", "m^5/(kg s^2)", "artificial stress yy", kGroupStress, &ryy},
                {"ryz", "m^5/(kg s^2)", "artificial stress yz", kGroupStress, &ryz},
                {"rzz", "m^5/(kg s^2)", "artificial stress zz", kGroupStress, &rzz},
                {"bxx", "1", "kernel gradient correction xx", kGroupStress, &bxx},
                {"bxy", "1", "kernel gradient correction xy", kGroupStress, &bxy},
                {"bxz", "1", "kernel gradient correction xz", kGroupStress, &bxz},
                {"byy", "1", "kernel gradient correction yy", kGroupStress, &byy},
                {"byz", "1", "kernel gradient correction yz", kGroupStress, &byz},
                {"bzz", "1", "kernel gradient correction zz", kGroupStress, &bzz},
                {"eps_p", "1", "accumulated plastic strain (von Mises equivalent)", kGroupAccel, &eps_p},
            };
            f.insert(f.end(), std::begin(solid), std::end(solid));
        }
        return f;
    }

    std::vector<RealFieldInfo> coreRealFields() {
        return {
            {"x", "m", "position x", kGroupPosition, &x},
            {"y", "m", "position y", kGroupPosition, &y},
            {"z", "m", "position z", kGroupPosition, &z},
            {"vx", "m/s", "velocity x", kGroupVelocity, &vx},
            {"vy", "m/s", "velocity y", kGroupVelocity, &vy},
            {"vz", "m/s", "velocity z", kGroupVelocity, &vz},
            {"ax", "m/s^2", "acceleration x", kGroupAccel, &ax},
            {"ay", "m/s^2", "acceleration y", kGroupAccel, &ay},
            {"az", "m/s^2", "acceleration z", kGroupAccel, &az},
            {"rho", "kg/m^3", "density", kGroupDensity, &rho},
            {"drho", "kg/m^3/s", "density rate of change", kGroupAccel, &drho},
            {"p", "Pa", "pressure (positive in compression)", kGroupPressure, &p},
            {"m", "kg", "mass", kGroupMass, &m},
            {"wvx", "m/s", "wall no-slip velocity x (wall particles)", kGroupWallVelocity, &wvx},
            {"wvy", "m/s", "wall no-slip velocity y (wall particles)", kGroupWallVelocity, &wvy},
            {"wvz", "m/s", "wall no-slip velocity z (wall particles)", kGroupWallVelocity, &wvz},
        };
    }
    std::vector<IntFieldInfo> intFields() {
        std::vector<IntFieldInfo> f = {
            {"id", "global particle id", kGroupStatic, nullptr, &id},
            {"kind", "particle kind: 0 fluid, 1 boundary, 2 solid, 3 fixed solid", kGroupStatic, &kind, nullptr},
            {"material", "material index (deck order)", kGroupStatic, &material, nullptr},
        };
        if (solid_enabled) f.push_back({"yielded", "1 where the solid yielded in the last step", kGroupAccel, &yielded, nullptr});
        return f;
    }

    //! Resize every allocated field to `n` slots (drops ghosts).
    void resize(std::size_t n) {
        for (auto& f : realFields()) f.data->resize(n, real(0));
        for (auto& f : intFields()) {
            if (f.data32) f.data32->resize(n, 0);
            if (f.data64) f.data64->resize(n, 0);
        }
    }
    void setOwned(std::size_t n) { n_owned = n; n_ghost = 0; resize(n); }

    //! Reorder slots [0, perm.size()) so that new slot k holds old slot perm[k].
    void permute(const std::vector<std::size_t>& perm) {
        std::vector<real> tmp;
        for (auto& f : realFields())
            if (f.data->size() >= perm.size()) permuteEntries(*f.data, perm, tmp); // else not allocated
        std::vector<std::int64_t> t64(perm.size());
        for (auto& f : intFields()) {
            if (f.data32) {
                auto& d = *f.data32;
                if (d.size() < perm.size()) continue;
                for (std::size_t k = 0; k < perm.size(); ++k) t64[k] = d[perm[k]];
                for (std::size_t k = 0; k < perm.size(); ++k) d[k] = static_cast<std::int32_t>(t64[k]);
            } else {
                auto& d = *f.data64;
                if (d.size() < perm.size()) continue;
                for (std::size_t k = 0; k < perm.size(); ++k) t64[k] = d[perm[k]];
                std::copy(t64.begin(), t64.end(), d.begin());
            }
        }
    }

    //! Make `dst` a copy of the owned slots [0, n_owned) of every allocated field, without the
    //! ghosts (the solver's last good state: ghosts are rebuilt from the owned slots). Reuses
    //! dst's storage, so a copy per step allocates nothing once the counts settle.
    void copyOwnedTo(Particles& dst) {
        dst.solid_enabled = solid_enabled;
        dst.n_owned = n_owned;
        dst.n_ghost = 0;
        const auto copy = [this](const auto& from, auto& to) {
            to.assign(from.begin(), from.begin() + static_cast<long>(std::min(from.size(), n_owned)));
        };
        std::vector<RealFieldInfo> from = realFields(), to = dst.realFields();
        for (std::size_t k = 0; k < from.size(); ++k) copy(*from[k].data, *to[k].data);
        std::vector<IntFieldInfo> ifrom = intFields(), ito = dst.intFields();
        for (std::size_t k = 0; k < ifrom.size(); ++k) {
            if (ifrom[k].data32) copy(*ifrom[k].data32, *ito[k].data32);
            else copy(*ifrom[k].data64, *ito[k].data64);
        }
    }

    Vec3 pos(std::size_t i) const { return {x[i], y[i], z[i]}; }
    Vec3 vel(std::size_t i) const { return {vx[i], vy[i], vz[i]}; }
};

} // namespace amalgam
