// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/io/checkpoint.hpp>

#include "io/h5_util.hpp"

#include <algorithm>
#include <filesystem>
#include <set>

namespace amalgam {

namespace fs = std::filesystem;

std::string checkpointPath(const Config& cfg) {
    return (fs::path(cfg.output.dir) / (cfg.output.prefix + "_checkpoint.h5")).string();
}

namespace {

herr_t collectName(hid_t, const char* name, const H5L_info_t*, void* op) {
    static_cast<std::vector<std::string>*>(op)->emplace_back(name);
    return 0;
}

std::string joined(const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
}

//! Open /particles/<name>, check it is 1-D of length `len` and of the expected type class
//! (and size for integers, 0 = any), return it.
h5::Id openField(hid_t g, const std::string& name, const std::string& where, std::int64_t n_total,
                 H5T_class_t cls, std::size_t int_size, bool& allocated) {
    h5::Id d = h5::dataset(H5Dopen2(g, name.c_str(), H5P_DEFAULT));
    if (!d.valid()) h5::fail(where, "cannot open dataset");
    allocated = h5::readScalarAttr<std::int32_t>(d, "allocated", where) != 0;
    const std::int64_t want = allocated ? n_total : 0;
    h5::Id sp = h5::space(H5Dget_space(d));
    if (H5Sget_simple_extent_ndims(sp) != 1) h5::fail(where, "dataset is not 1-D");
    hsize_t len = 0;
    H5Sget_simple_extent_dims(sp, &len, nullptr);
    if (static_cast<std::int64_t>(len) != want)
        h5::fail(where, "dataset has " + std::to_string(len) + " entries, expected " + std::to_string(want) +
                            " (n_particles = " + std::to_string(n_total) + ")");
    h5::Id t = h5::type(H5Dget_type(d));
    if (H5Tget_class(t) != cls) h5::fail(where, "dataset has the wrong number type");
    if (int_size && H5Tget_size(t) != int_size)
        h5::fail(where, "dataset has " + std::to_string(8 * H5Tget_size(t)) + "-bit integers, expected " +
                            std::to_string(8 * int_size) + "-bit");
    return d;
}

} // namespace

CheckpointInfo readCheckpoint(const std::string& path, Particles& p, RunState& state, const Communicator& comm,
                              int expected_dim) {
    h5::onRoot(comm, [&] {
        std::error_code ec;
        if (!fs::exists(path, ec)) throw std::runtime_error("checkpoint " + path + ": file not found");
        if (!fs::is_regular_file(path, ec)) throw std::runtime_error("checkpoint " + path + ": not a regular file");
    });

    h5::QuietErrors quiet;
    CheckpointInfo info;
    RunState st;
    const std::string where = "checkpoint " + path;

    auto reals = p.realFields();
    auto ints = p.intFields();
    std::vector<std::vector<double>> rbuf(reals.size());
    std::vector<std::vector<std::int32_t>> i32buf(ints.size());
    std::vector<std::vector<std::int64_t>> i64buf(ints.size());
    std::vector<bool> ralloc(reals.size()), ialloc(ints.size());
    std::int64_t start = 0, count = 0;
    {
        h5::Id fapl = h5::mpioAccess(mpiComm(comm));
        h5::Id f = h5::file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl));
        if (!f.valid()) h5::fail(where, "cannot open as an HDF5 file (truncated, or not HDF5)");
        {
            if (H5Aexists(f, "format") <= 0 || h5::readStringAttr(f, "format", where) != "amalgam-checkpoint")
                h5::fail(where, "not an amalgam checkpoint (root attribute 'format' is not \"amalgam-checkpoint\")");
            const auto version = h5::readScalarAttr<std::int32_t>(f, "format_version", where);
            if (version != 1) h5::fail(where, "unsupported format_version " + std::to_string(version));
            info.dim = h5::readScalarAttr<std::int32_t>(f, "dim", where);
            info.n_particles = h5::readScalarAttr<std::int64_t>(f, "n_particles", where);
            info.code_version = h5::readStringAttr(f, "code_version", where);
            info.deck = h5::readStringAttr(f, "deck", where);
            if (expected_dim != 0 && info.dim != expected_dim)
                h5::fail(where, "written with dim = " + std::to_string(info.dim) + ", this run has dim = " +
                                    std::to_string(expected_dim));
            if (info.n_particles < 0) h5::fail(where, "negative n_particles");

            st.step = static_cast<long>(h5::readScalarAttr<std::int64_t>(f, "step", where));
            st.time = h5::readScalarAttr<double>(f, "time", where);
            st.dt = h5::readScalarAttr<double>(f, "dt", where);
            st.dt_first = h5::readScalarAttr<double>(f, "dt_first", where);
            st.next_output = h5::readScalarAttr<double>(f, "next_output", where);
            st.next_checkpoint = h5::readScalarAttr<double>(f, "next_checkpoint", where);
            st.output_index = static_cast<long>(h5::readScalarAttr<std::int64_t>(f, "output_index", where));
            const auto n_out = h5::readScalarAttr<std::int64_t>(f, "n_outputs", where);
            const auto o_step = h5::readArrayAttr<std::int64_t>(f, "outputs_step", where);
            const auto o_time = h5::readArrayAttr<double>(f, "outputs_time", where);
            const auto o_n = h5::readArrayAttr<std::int64_t>(f, "outputs_n_particles", where);
            const auto o_file = h5::readStringArrayAttr(f, "outputs_file", where);
            const auto no = static_cast<std::size_t>(n_out);
            if (n_out < 0 || o_step.size() != no || o_time.size() != no || o_n.size() != no || o_file.size() != no)
                h5::fail(where, "outputs_* attributes do not all have n_outputs = " + std::to_string(n_out) + " entries");
            for (std::size_t i = 0; i < no; ++i)
                st.outputs.push_back(OutputRecord{static_cast<long>(o_step[i]), o_time[i], o_n[i], o_file[i]});

            const std::string gwhere = where + ", group /particles";
            if (H5Lexists(f, "particles", H5P_DEFAULT) <= 0) h5::fail(gwhere, "group missing");
            h5::Id g = h5::group(H5Gopen2(f, "particles", H5P_DEFAULT));
            if (!g.valid()) h5::fail(gwhere, "cannot open group");
            std::vector<std::string> in_file;
            hsize_t idx = 0;
            if (H5Literate(g, H5_INDEX_NAME, H5_ITER_INC, &idx, collectName, &in_file) < 0)
                h5::fail(gwhere, "cannot list datasets");
            std::vector<std::string> expected;
            for (const auto& r : reals) expected.emplace_back(r.name);
            for (const auto& i : ints) expected.emplace_back(i.name);
            const std::set<std::string> fset(in_file.begin(), in_file.end()), eset(expected.begin(), expected.end());
            for (const auto& e : expected)
                if (!fset.count(e))
                    h5::fail(where + ", dataset /particles/" + e,
                             "missing: the checkpoint's field set differs from this build's (file has: " +
                                 joined(in_file) + "; expected: " + joined(expected) + ")");
            for (const auto& name : in_file)
                if (!eset.count(name))
                    h5::fail(where + ", dataset /particles/" + name,
                             "not a particle field of this build: the field set differs (expected: " +
                                 joined(expected) + ")");

            // This rank's block of the stored particles.
            const std::int64_t P = comm.size(), r = comm.rank(), N = info.n_particles;
            start = r * (N / P) + std::min(r, N % P);
            count = N / P + (r < N % P ? 1 : 0);

            h5::Id dxpl = h5::collectiveTransfer();
            for (std::size_t k = 0; k < reals.size(); ++k) {
                const std::string dw = where + ", dataset /particles/" + reals[k].name;
                bool alloc = false;
                h5::Id d = openField(g, reals[k].name, dw, N, H5T_FLOAT, 0, alloc);
                ralloc[k] = alloc;
                rbuf[k].resize(alloc ? static_cast<std::size_t>(count) : 0);
                h5::readSlab(d, H5T_NATIVE_DOUBLE, alloc ? start : 0, alloc ? count : 0, rbuf[k].data(), dxpl, dw);
            }
            for (std::size_t k = 0; k < ints.size(); ++k) {
                const std::string dw = where + ", dataset /particles/" + ints[k].name;
                bool alloc = false;
                const bool is32 = ints[k].data32 != nullptr;
                h5::Id d = openField(g, ints[k].name, dw, N, H5T_INTEGER, is32 ? 4 : 8, alloc);
                ialloc[k] = alloc;
                const std::size_t m = alloc ? static_cast<std::size_t>(count) : 0;
                if (is32) {
                    i32buf[k].resize(m);
                    h5::readSlab(d, H5T_NATIVE_INT32, alloc ? start : 0, alloc ? count : 0, i32buf[k].data(), dxpl, dw);
                } else {
                    i64buf[k].resize(m);
                    h5::readSlab(d, H5T_NATIVE_INT64, alloc ? start : 0, alloc ? count : 0, i64buf[k].data(), dxpl, dw);
                }
            }
        }
        f.reset();
    }

    // Everything read: commit to the particle store and the run state.
    p.n_owned = static_cast<std::size_t>(count);
    p.n_ghost = 0;
    for (std::size_t k = 0; k < reals.size(); ++k) {
        auto& v = *reals[k].data;
        if (!ralloc[k]) { v.clear(); continue; }
        v.resize(rbuf[k].size());
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<real>(rbuf[k][i]);
    }
    for (std::size_t k = 0; k < ints.size(); ++k) {
        if (ints[k].data32) {
            if (ialloc[k]) *ints[k].data32 = std::move(i32buf[k]); else ints[k].data32->clear();
        } else {
            if (ialloc[k]) *ints[k].data64 = std::move(i64buf[k]); else ints[k].data64->clear();
        }
    }
    state = std::move(st);
    return info;
}

} // namespace amalgam
