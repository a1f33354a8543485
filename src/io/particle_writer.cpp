// SPDX-License-Identifier: BSD-3-Clause
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/io/particle_writer.hpp>

#include "io/h5_util.hpp"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>

namespace amalgam {

namespace fs = std::filesystem;

namespace {

//! Write `text` to `path` atomically (temp name, then rename). Rank-local.
void writeTextAtomic(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp";
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw std::runtime_error(tmp + ": cannot open for writing");
        f << text;
        f.flush();
        if (!f) throw std::runtime_error(tmp + ": write failed");
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
}

struct Sources {
    std::map<std::string, std::vector<real>*> reals;
    std::map<std::string, std::vector<std::int32_t>*> i32;
    std::map<std::string, std::vector<std::int64_t>*> i64;
    explicit Sources(Particles& p) {
        for (auto& f : p.realFields()) reals[f.name] = f.data;
        for (auto& f : p.intFields()) {
            if (f.data32) i32[f.name] = f.data32;
            if (f.data64) i64[f.name] = f.data64;
        }
    }
    std::size_t size(const std::string& name) const {
        if (auto it = reals.find(name); it != reals.end()) return it->second->size();
        if (auto it = i32.find(name); it != i32.end()) return it->second->size();
        if (auto it = i64.find(name); it != i64.end()) return it->second->size();
        return 0;
    }
};

//! Interleave the dataset's source fields of slots [0, n) into `buf`, in the file type.
void stage(const OutputDataset& d, const Sources& src, std::size_t n, bool zero_z, std::vector<unsigned char>& buf) {
    const std::size_t nc = static_cast<std::size_t>(d.components);
    buf.assign(n * nc * static_cast<std::size_t>(d.precision) + 8, 0);
    for (std::size_t c = 0; c < nc; ++c) {
        const std::string& s = d.sources[c];
        const bool zero = zero_z && c == 2;
        if (d.number == NumberType::Float) {
            const std::vector<real>& v = *src.reals.at(s);
            if (d.precision == 4) {
                auto* out = reinterpret_cast<float*>(buf.data());
                for (std::size_t i = 0; i < n; ++i) out[i * nc + c] = zero ? 0.0f : static_cast<float>(v[i]);
            } else {
                auto* out = reinterpret_cast<double*>(buf.data());
                for (std::size_t i = 0; i < n; ++i) out[i * nc + c] = zero ? 0.0 : static_cast<double>(v[i]);
            }
        } else if (d.precision == 4) {
            const std::vector<std::int32_t>& v = *src.i32.at(s);
            auto* out = reinterpret_cast<std::int32_t*>(buf.data());
            for (std::size_t i = 0; i < n; ++i) out[i * nc + c] = v[i];
        } else {
            const std::vector<std::int64_t>& v = *src.i64.at(s);
            auto* out = reinterpret_cast<std::int64_t*>(buf.data());
            for (std::size_t i = 0; i < n; ++i) out[i * nc + c] = v[i];
        }
    }
}

hid_t fileType(const OutputDataset& d) {
    if (d.number == NumberType::Float) return d.precision == 4 ? H5T_IEEE_F32LE : H5T_IEEE_F64LE;
    return d.precision == 4 ? H5T_STD_I32LE : H5T_STD_I64LE;
}
hid_t memType(const OutputDataset& d) {
    if (d.number == NumberType::Float) return d.precision == 4 ? H5T_NATIVE_FLOAT : H5T_NATIVE_DOUBLE;
    return d.precision == 4 ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64;
}

struct ProbeCtx {
    std::vector<std::string> names;
};
herr_t collectName(hid_t, const char* name, const H5L_info_t*, void* op) {
    static_cast<ProbeCtx*>(op)->names.emplace_back(name);
    return 0;
}

//! Rank 0 only: rebuild the layout of an existing output file (restart case).
OutputLayout probeLayout(const std::string& path) {
    h5::QuietErrors quiet;
    h5::Id f = h5::file(H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT));
    if (!f.valid()) h5::fail(path, "cannot open output file");
    OutputLayout layout;
    layout.dim = h5::readScalarAttr<std::int32_t>(f, "dim", path);
    ProbeCtx ctx;
    hsize_t idx = 0;
    if (H5Literate(f, H5_INDEX_CRT_ORDER, H5_ITER_INC, &idx, collectName, &ctx) < 0) {
        ctx.names.clear();
        idx = 0;
        H5Literate(f, H5_INDEX_NAME, H5_ITER_INC, &idx, collectName, &ctx);
    }
    for (const auto& name : ctx.names) {
        const std::string where = path + ":/" + name;
        h5::Id d = h5::dataset(H5Dopen2(f, name.c_str(), H5P_DEFAULT));
        if (!d.valid()) continue; // not a dataset
        h5::Id sp = h5::space(H5Dget_space(d));
        hsize_t dims[2] = {0, 1};
        const int rank = H5Sget_simple_extent_ndims(sp);
        if (rank < 1 || rank > 2) h5::fail(where, "unexpected rank");
        H5Sget_simple_extent_dims(sp, dims, nullptr);
        h5::Id t = h5::type(H5Dget_type(d));
        OutputDataset ds;
        ds.name = name;
        ds.components = rank == 2 ? static_cast<int>(dims[1]) : 1;
        ds.number = H5Tget_class(t) == H5T_FLOAT ? NumberType::Float : NumberType::Int;
        ds.precision = static_cast<int>(H5Tget_size(t));
        if (H5Aexists(d, "unit") > 0) ds.unit = h5::readStringAttr(d, "unit", where);
        if (H5Aexists(d, "description") > 0) ds.description = h5::readStringAttr(d, "description", where);
        ds.xdmf_type = name == "x" ? std::string() : xdmfAttributeType(name, ds.components);
        if (name == "x")
            layout.datasets.insert(layout.datasets.begin(), std::move(ds));
        else
            layout.datasets.push_back(std::move(ds));
    }
    if (layout.datasets.empty() || layout.datasets.front().name != "x") h5::fail(path, "no dataset /x");
    return layout;
}

} // namespace

ParticleWriter::ParticleWriter(const Config& cfg, const Communicator& comm)
    : cfg_(cfg), comm_(comm), layout_(makeOutputLayout(cfg)) {}

std::string ParticleWriter::outputPath(long index) const {
    return (fs::path(cfg_.output.dir) / (outputStem(cfg_.output.prefix, index) + ".h5")).string();
}

std::string ParticleWriter::masterPath() const {
    return (fs::path(cfg_.output.dir) / (cfg_.output.prefix + ".xmf")).string();
}

void ParticleWriter::ensureOutputDir() const {
    h5::onRoot(comm_, [&] {
        if (cfg_.output.dir.empty()) return;
        std::error_code ec;
        fs::create_directories(cfg_.output.dir, ec);
        if (ec) throw std::runtime_error("cannot create output folder " + cfg_.output.dir + ": " + ec.message());
    });
}

void ParticleWriter::writeOutput(Particles& p, RunState& state) {
    const std::int64_t n = static_cast<std::int64_t>(p.n_owned);
    const std::int64_t n_total = comm_.sum(n);
    const std::int64_t offset = comm_.exclusiveScan(n);
    const std::string h5path = outputPath(state.output_index);
    const std::string tmp = h5path + ".tmp";

    Sources src(p);
    bool ok = true;
    for (const auto& d : layout_.datasets)
        for (const auto& s : d.sources)
            if (src.size(s) < p.n_owned) ok = false;
    if (!comm_.allTrue(ok))
        throw std::runtime_error(h5path + ": an output field has fewer than n_owned entries on some rank");
    ensureOutputDir();

    {
        MPI_Comm mc = mpiComm(comm_);
        h5::Id fapl = h5::mpioAccess(mc);
        h5::Id fcpl = h5::plist(H5Pcreate(H5P_FILE_CREATE));
        H5Pset_link_creation_order(fcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
        h5::Id f = h5::file(h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, fapl), tmp, "cannot create file"));
        {
            h5::writeScalarAttr<double>(f, "time", state.time, tmp);
            h5::writeScalarAttr<std::int64_t>(f, "step", state.step, tmp);
            h5::writeScalarAttr<std::int32_t>(f, "dim", cfg_.domain.dim, tmp);
            h5::writeScalarAttr<std::int64_t>(f, "n_particles", n_total, tmp);
            h5::writeStringAttr(f, "code_version", h5::codeVersion(), tmp);
            h5::writeStringAttr(f, "deck", cfg_.resolved_yaml, tmp);
            h5::Id dxpl = h5::collectiveTransfer();
            std::vector<unsigned char> buf;
            for (const auto& d : layout_.datasets) {
                const std::string where = tmp + ":/" + d.name;
                stage(d, src, p.n_owned, d.name == "x" && cfg_.domain.dim == 2, buf);
                h5::Id ds = h5::writeSlab(f, d.name, fileType(d), memType(d), n_total, d.components, offset, n, buf.data(),
                                          dxpl, where);
                h5::writeStringAttr(ds, "unit", d.unit, where);
                h5::writeStringAttr(ds, "description", d.description, where);
            }
        }
        h5::checkErr(H5Fflush(f, H5F_SCOPE_GLOBAL), tmp, "flush failed");
        f.reset();
    }
    comm_.barrier();

    OutputRecord rec;
    rec.step = state.step;
    rec.time = state.time;
    rec.n_particles = n_total;
    rec.file = fs::path(h5path).filename().string();
    h5::onRoot(comm_, [&] {
        std::error_code ec;
        fs::rename(tmp, h5path, ec);
        if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + h5path + ": " + ec.message());
        written_[rec.file] = layout_;
        const std::string xmf = (fs::path(h5path).replace_extension(".xmf")).string();
        writeTextAtomic(xmf, xdmfStepDocument(XdmfStep{rec, layout_}));
        std::vector<OutputRecord> all = state.outputs;
        all.push_back(rec);
        const std::string err = writeMasterRoot(all);
        if (!err.empty()) throw std::runtime_error(err);
    });
    state.outputs.push_back(rec);
    ++state.output_index;
}

std::string ParticleWriter::writeMasterRoot(const std::vector<OutputRecord>& outputs) {
    std::vector<XdmfStep> steps;
    steps.reserve(outputs.size());
    for (const auto& r : outputs) {
        auto it = written_.find(r.file);
        if (it == written_.end()) {
            const std::string path = (fs::path(cfg_.output.dir) / r.file).string();
            if (!fs::exists(path)) {
                std::cerr << "amalgam: warning: output " << path << " is missing; left out of " << masterPath()
                          << "\n";
                continue;
            }
            try {
                it = written_.emplace(r.file, probeLayout(path)).first;
            } catch (const std::exception& e) {
                std::cerr << "amalgam: warning: " << e.what() << "; left out of " << masterPath() << "\n";
                continue;
            }
        }
        steps.push_back(XdmfStep{r, it->second});
    }
    try {
        writeTextAtomic(masterPath(), xdmfMasterDocument(steps, cfg_.output.prefix));
    } catch (const std::exception& e) {
        return e.what();
    }
    return {};
}

void ParticleWriter::writeMaster(const RunState& state) {
    ensureOutputDir();
    h5::onRoot(comm_, [&] {
        const std::string err = writeMasterRoot(state.outputs);
        if (!err.empty()) throw std::runtime_error(err);
    });
}

void ParticleWriter::writeCheckpoint(Particles& p, const RunState& state) {
    writeCheckpoint(p, state, checkpointPath(cfg_));
}

void ParticleWriter::writeCheckpoint(Particles& p, const RunState& state, const std::string& path) {
    const std::int64_t n = static_cast<std::int64_t>(p.n_owned);
    const std::int64_t n_total = comm_.sum(n);
    const std::int64_t offset = comm_.exclusiveScan(n);
    const std::string tmp = path + ".tmp";

    auto reals = p.realFields();
    auto ints = p.intFields();
    // A field is stored if it is allocated on any rank; then every rank must have n_owned values.
    std::vector<int> allocated;
    bool ok = true;
    auto decide = [&](std::size_t sz) {
        const bool alloc = comm_.max(static_cast<std::int64_t>(sz > 0 ? 1 : 0)) > 0;
        if (alloc && sz < p.n_owned) ok = false;
        allocated.push_back(alloc ? 1 : 0);
    };
    for (auto& f : reals) decide(f.data->size());
    for (auto& f : ints) decide(f.data32 ? f.data32->size() : f.data64->size());
    if (!comm_.allTrue(ok))
        throw std::runtime_error(path + ": a particle field has fewer than n_owned entries on some rank");

    {
        const fs::path parent = fs::path(path).parent_path();
        h5::onRoot(comm_, [&] {
            if (parent.empty()) return;
            std::error_code ec;
            fs::create_directories(parent, ec);
            if (ec) throw std::runtime_error("cannot create folder " + parent.string() + ": " + ec.message());
        });
    }

    {
        MPI_Comm mc = mpiComm(comm_);
        h5::Id fapl = h5::mpioAccess(mc);
        h5::Id fcpl = h5::plist(H5Pcreate(H5P_FILE_CREATE));
        H5Pset_link_creation_order(fcpl, H5P_CRT_ORDER_TRACKED | H5P_CRT_ORDER_INDEXED);
        h5::Id f = h5::file(h5::check(H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, fcpl, fapl), tmp, "cannot create file"));
        {
            h5::writeStringAttr(f, "format", "amalgam-checkpoint", tmp);
            h5::writeScalarAttr<std::int32_t>(f, "format_version", 1, tmp);
            h5::writeStringAttr(f, "code_version", h5::codeVersion(), tmp);
            h5::writeStringAttr(f, "deck", cfg_.resolved_yaml, tmp);
            h5::writeScalarAttr<std::int32_t>(f, "dim", cfg_.domain.dim, tmp);
            h5::writeScalarAttr<std::int64_t>(f, "n_particles", n_total, tmp);
            h5::writeScalarAttr<std::int32_t>(f, "real_bytes", static_cast<std::int32_t>(sizeof(real)), tmp);
            h5::writeScalarAttr<std::int64_t>(f, "step", state.step, tmp);
            h5::writeScalarAttr<double>(f, "time", state.time, tmp);
            h5::writeScalarAttr<double>(f, "dt", state.dt, tmp);
            h5::writeScalarAttr<double>(f, "dt_first", state.dt_first, tmp);
            h5::writeScalarAttr<double>(f, "next_output", state.next_output, tmp);
            h5::writeScalarAttr<double>(f, "next_checkpoint", state.next_checkpoint, tmp);
            h5::writeScalarAttr<std::int64_t>(f, "output_index", state.output_index, tmp);
            std::vector<std::int64_t> o_step, o_n;
            std::vector<double> o_time;
            std::vector<std::string> o_file;
            for (const auto& r : state.outputs) {
                o_step.push_back(r.step);
                o_time.push_back(r.time);
                o_n.push_back(r.n_particles);
                o_file.push_back(r.file);
            }
            h5::writeScalarAttr<std::int64_t>(f, "n_outputs", static_cast<std::int64_t>(state.outputs.size()), tmp);
            h5::writeArrayAttr(f, "outputs_step", o_step, tmp);
            h5::writeArrayAttr(f, "outputs_time", o_time, tmp);
            h5::writeArrayAttr(f, "outputs_n_particles", o_n, tmp);
            h5::writeStringArrayAttr(f, "outputs_file", o_file, tmp);

            h5::Id g = h5::group(h5::check(H5Gcreate2(f, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), tmp,
                                           "cannot create group /particles"));
            h5::Id dxpl = h5::collectiveTransfer();
            std::size_t k = 0;
            std::vector<double> dbuf;
            for (auto& fld : reals) {
                const bool alloc = allocated[k++] != 0;
                const std::string where = tmp + ":/particles/" + fld.name;
                dbuf.assign(p.n_owned, 0.0);
                if (alloc)
                    for (std::size_t i = 0; i < p.n_owned; ++i) dbuf[i] = static_cast<double>((*fld.data)[i]);
                h5::Id ds = h5::writeSlab(g, fld.name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, alloc ? n_total : 0, 1, alloc ? offset : 0,
                                          alloc ? n : 0, dbuf.data(), dxpl, where);
                h5::writeStringAttr(ds, "unit", fld.unit, where);
                h5::writeStringAttr(ds, "description", fld.description, where);
                h5::writeScalarAttr<std::int32_t>(ds, "allocated", alloc ? 1 : 0, where);
            }
            for (auto& fld : ints) {
                const bool alloc = allocated[k++] != 0;
                const std::string where = tmp + ":/particles/" + fld.name;
                const void* data = fld.data32 ? static_cast<const void*>(fld.data32->data())
                                              : static_cast<const void*>(fld.data64->data());
                h5::Id ds = h5::writeSlab(g, fld.name, fld.data32 ? H5T_STD_I32LE : H5T_STD_I64LE,
                                          fld.data32 ? H5T_NATIVE_INT32 : H5T_NATIVE_INT64,
                                          alloc ? n_total : 0, 1, alloc ? offset : 0, alloc ? n : 0, data, dxpl,
                                          where);
                h5::writeStringAttr(ds, "unit", "1", where);
                h5::writeStringAttr(ds, "description", fld.description, where);
                h5::writeScalarAttr<std::int32_t>(ds, "allocated", alloc ? 1 : 0, where);
            }
        }
        h5::checkErr(H5Fflush(f, H5F_SCOPE_GLOBAL), tmp, "flush failed");
        f.reset();
    }
    comm_.barrier();
    h5::onRoot(comm_, [&] {
        std::error_code ec;
        if (cfg_.checkpoint.keep_previous && fs::exists(path)) {
            fs::rename(path, path + ".prev", ec);
            if (ec) throw std::runtime_error("cannot rename " + path + " to " + path + ".prev: " + ec.message());
        }
        fs::rename(tmp, path, ec);
        if (ec) throw std::runtime_error("cannot rename " + tmp + " to " + path + ": " + ec.message());
    });
}

} // namespace amalgam
