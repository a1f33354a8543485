// SPDX-License-Identifier: BSD-3-Clause
// I/O module: viewing output (HDF5 + XDMF) and checkpoints, on one rank.
// Files go to io_test_tmp/ under the working directory (ctest: <build>/tests) and, for the
// pvpython test's fixture, to <build>/tests/io_fixture/.
#include <catch2/catch.hpp>

#include <amalgam/comm/communicator.hpp>
#include <amalgam/core/config.hpp>
#include <amalgam/io/checkpoint.hpp>
#include <amalgam/io/particle_writer.hpp>

#include <hdf5.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

using namespace amalgam;
namespace fs = std::filesystem;

namespace {

const std::vector<std::string> kAllFields{"v", "a", "rho", "p", "drho", "m", "id", "kind", "material"};

std::string freshDir(const std::string& name) {
    const fs::path d = fs::path("io_test_tmp") / name;
    fs::remove_all(d);
    fs::create_directories(d);
    return d.string();
}

Config makeConfig(int dim, const std::string& dir, OutputPrecision prec, std::vector<std::string> fields) {
    Config c;
    c.domain.dim = dim;
    c.output.dir = dir;
    c.output.prefix = "particles";
    c.output.fields = std::move(fields);
    c.output.precision = prec;
    c.resolved_yaml = "domain:\n  dim: " + std::to_string(dim) + "\noutput:\n  dir: " + dir + "\n# <&> \"quoted\"\n";
    return c;
}

//! n owned particles (+ n_ghost ghost slots filled with junk), values not exact in float.
Particles makeParticles(int dim, std::size_t n, std::size_t n_ghost = 0, double shift = 0) {
    Particles p;
    p.setOwned(n + n_ghost);
    p.n_owned = n;
    p.n_ghost = n_ghost;
    for (std::size_t i = 0; i < n + n_ghost; ++i) {
        const double s = static_cast<double>(i) + shift;
        p.x[i] = real(0.1 * s / 3.0);
        p.y[i] = real(1.0 - 0.07 * s / 7.0);
        p.z[i] = dim == 3 ? real(0.3 + s / 11.0) : real(5.0); // 2D: junk z, the writer must write 0
        p.vx[i] = real(s / 13.0);
        p.vy[i] = real(-s / 17.0);
        p.vz[i] = dim == 3 ? real(s / 19.0) : real(0);
        p.ax[i] = real(-9.81 + s / 23.0);
        p.ay[i] = real(s / 29.0);
        p.az[i] = dim == 3 ? real(s / 31.0) : real(0);
        p.rho[i] = real(1000.0 + s / 37.0);
        p.drho[i] = real(s / 41.0 - 1.0);
        p.p[i] = real(101325.0 + s / 43.0);
        p.m[i] = real(1e-3 + s * 1e-7);
        p.id[i] = 1000000000000LL + static_cast<std::int64_t>(i); // needs 64 bits
        p.kind[i] = static_cast<std::int32_t>(i % 2);
        p.material[i] = static_cast<std::int32_t>(i % 3);
        if (i >= n) { p.x[i] = real(-777); p.id[i] = -1; } // ghosts: must not be written
    }
    return p;
}

// ------------------------------------------------------------------ a tiny XML scan
struct XmlElem {
    std::string tag;
    std::map<std::string, std::string> attrs;
    std::string text; //!< character data up to the next tag (trimmed)
};

std::string unescape(std::string s) {
    const std::pair<const char*, const char*> ents[] = {
        {"&lt;", "<"}, {"&gt;", ">"}, {"&quot;", "\""}, {"&apos;", "'"}, {"&amp;", "&"}};
    for (const auto& e : ents)
        for (std::size_t k; (k = s.find(e.first)) != std::string::npos;) s.replace(k, std::strlen(e.first), e.second);
    return s;
}

std::vector<XmlElem> scanXml(const std::string& s) {
    std::vector<XmlElem> out;
    std::size_t i = 0;
    while ((i = s.find('<', i)) != std::string::npos) {
        if (s.compare(i, 2, "<?") == 0 || s.compare(i, 2, "</") == 0 || s.compare(i, 4, "<!--") == 0) {
            i = s.find('>', i);
            continue;
        }
        const std::size_t end = s.find('>', i);
        REQUIRE(end != std::string::npos);
        std::string body = s.substr(i + 1, end - i - 1);
        bool self_closing = !body.empty() && body.back() == '/';
        if (self_closing) body.pop_back();
        XmlElem e;
        std::size_t k = body.find_first_of(" \t\n");
        e.tag = body.substr(0, k);
        while (k != std::string::npos && k < body.size()) {
            const std::size_t eq = body.find('=', k);
            if (eq == std::string::npos) break;
            std::string key = body.substr(k, eq - k);
            key.erase(0, key.find_first_not_of(" \t\n"));
            const std::size_t q0 = body.find('"', eq), q1 = body.find('"', q0 + 1);
            e.attrs[key] = unescape(body.substr(q0 + 1, q1 - q0 - 1));
            k = q1 + 1;
        }
        if (!self_closing) {
            const std::size_t next = s.find('<', end);
            std::string t = s.substr(end + 1, next - end - 1);
            t.erase(0, t.find_first_not_of(" \t\n"));
            t.erase(t.find_last_not_of(" \t\n") + 1);
            e.text = unescape(t);
        }
        out.push_back(std::move(e));
        i = end;
    }
    return out;
}

std::string slurp(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    REQUIRE(f.good());
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// ------------------------------------------------------------------ raw HDF5 helpers
struct H5File {
    hid_t id;
    explicit H5File(const std::string& path, unsigned mode = H5F_ACC_RDONLY)
        : id(H5Fopen(path.c_str(), mode, H5P_DEFAULT)) {}
    ~H5File() { if (id >= 0) H5Fclose(id); }
};

bool hasStringAttr(hid_t obj, const char* name, std::string* value = nullptr) {
    if (H5Aexists(obj, name) <= 0) return false;
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    hid_t t = H5Aget_type(a);
    bool ok = H5Tget_class(t) == H5T_STRING && H5Tis_variable_str(t) == 0;
    if (ok && value) {
        std::vector<char> buf(H5Tget_size(t) + 1, '\0');
        H5Aread(a, t, buf.data());
        *value = buf.data();
    }
    H5Tclose(t);
    H5Aclose(a);
    return ok;
}

template <class T> T readAttr(hid_t obj, const char* name, hid_t mtype) {
    T v{};
    REQUIRE(H5Aexists(obj, name) > 0);
    hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
    REQUIRE(H5Aread(a, mtype, &v) >= 0);
    H5Aclose(a);
    return v;
}

template <class T> std::vector<T> readDataset(hid_t f, const std::string& name, hid_t mtype, std::size_t count) {
    std::vector<T> v(count);
    hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
    REQUIRE(d >= 0);
    if (count) REQUIRE(H5Dread(d, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
    H5Dclose(d);
    return v;
}

//! Check every DataItem of an .xmf against the HDF5 file it names; returns the number checked.
int checkXmfAgainstHdf5(const std::string& xmf_path, std::vector<double>* times = nullptr) {
    const auto elems = scanXml(slurp(xmf_path));
    const fs::path base = fs::path(xmf_path).parent_path();
    int checked = 0;
    long n_grid = -1;
    std::string parent; // Geometry / Attribute owning the next DataItem
    std::string parent_type;
    for (const auto& e : elems) {
        if (e.tag == "Grid" && e.attrs.at("GridType") == "Uniform") n_grid = -1;
        if (e.tag == "Time" && times) times->push_back(std::stod(e.attrs.at("Value")));
        if (e.tag == "Topology") {
            CHECK(e.attrs.at("TopologyType") == "Polyvertex");
            CHECK(e.attrs.at("NodesPerElement") == "1");
            n_grid = std::stol(e.attrs.at("NumberOfElements"));
        }
        if (e.tag == "Geometry") {
            CHECK(e.attrs.at("GeometryType") == "XYZ");
            parent = "Geometry";
        }
        if (e.tag == "Attribute") {
            CHECK(e.attrs.at("Center") == "Node");
            parent = "Attribute";
            parent_type = e.attrs.at("AttributeType");
        }
        if (e.tag != "DataItem") continue;
        INFO(xmf_path << ": DataItem " << e.text);
        CHECK(e.attrs.at("Format") == "HDF");
        const auto colon = e.text.find(":/");
        REQUIRE(colon != std::string::npos);
        const std::string file = e.text.substr(0, colon), dset = e.text.substr(colon + 2);
        CHECK(fs::path(file).filename().string() == file); // relative to the .xmf: a basename
        H5File f((base / file).string());
        REQUIRE(f.id >= 0);
        REQUIRE(H5Lexists(f.id, dset.c_str(), H5P_DEFAULT) > 0);
        hid_t d = H5Dopen2(f.id, dset.c_str(), H5P_DEFAULT);
        REQUIRE(d >= 0);
        hid_t sp = H5Dget_space(d);
        const int nd = H5Sget_simple_extent_ndims(sp);
        std::vector<hsize_t> dims(static_cast<std::size_t>(nd));
        H5Sget_simple_extent_dims(sp, dims.data(), nullptr);
        std::vector<hsize_t> xdims;
        std::istringstream ds(e.attrs.at("Dimensions"));
        for (hsize_t v; ds >> v;) xdims.push_back(v);
        CHECK(xdims == dims);
        REQUIRE(n_grid >= 0);
        CHECK(dims.at(0) == static_cast<hsize_t>(n_grid));
        if (parent == "Geometry") CHECK(xdims == std::vector<hsize_t>{dims[0], 3});
        if (parent == "Attribute") CHECK((parent_type == "Vector") == (xdims.size() == 2 && xdims[1] == 3));
        hid_t t = H5Dget_type(d);
        const std::string nt = e.attrs.at("NumberType");
        CHECK(((nt == "Float" && H5Tget_class(t) == H5T_FLOAT) || (nt == "Int" && H5Tget_class(t) == H5T_INTEGER)));
        CHECK(std::to_string(H5Tget_size(t)) == e.attrs.at("Precision"));
        std::string unit, desc;
        CHECK(hasStringAttr(d, "unit", &unit));
        CHECK(hasStringAttr(d, "description", &desc));
        CHECK(!unit.empty());
        CHECK(!desc.empty());
        H5Tclose(t);
        H5Sclose(sp);
        H5Dclose(d);
        ++checked;
    }
    return checked;
}

bool bitsEqual(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

template <class T> bool slotsEqual(const std::vector<T>& a, const std::vector<T>& b, std::size_t n) {
    return a.size() >= n && b.size() >= n && (n == 0 || std::memcmp(a.data(), b.data(), n * sizeof(T)) == 0);
}

void requireSameState(const RunState& a, const RunState& b) {
    CHECK(a.step == b.step);
    CHECK(bitsEqual(a.time, b.time));
    CHECK(bitsEqual(a.dt, b.dt));
    CHECK(bitsEqual(a.dt_first, b.dt_first));
    CHECK(bitsEqual(a.next_output, b.next_output));
    CHECK(bitsEqual(a.next_checkpoint, b.next_checkpoint));
    CHECK(a.output_index == b.output_index);
    REQUIRE(a.outputs.size() == b.outputs.size());
    for (std::size_t i = 0; i < a.outputs.size(); ++i) {
        CHECK(a.outputs[i].step == b.outputs[i].step);
        CHECK(bitsEqual(a.outputs[i].time, b.outputs[i].time));
        CHECK(a.outputs[i].n_particles == b.outputs[i].n_particles);
        CHECK(a.outputs[i].file == b.outputs[i].file);
    }
}

bool noTmpLeft(const std::string& dir) {
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().extension() == ".tmp") return false;
    return true;
}

//! Write `n_out` outputs of `n` particles at times k * dt_out, rho shifted by k.
RunState writeSeries(ParticleWriter& w, int dim, std::size_t n, int n_out, double dt_out, std::size_t n_ghost = 0) {
    RunState st;
    for (int k = 0; k < n_out; ++k) {
        Particles p = makeParticles(dim, n, n_ghost, 0);
        for (std::size_t i = 0; i < n; ++i) p.rho[i] = real(1000 + k);
        st.step = 10 * k;
        st.time = k * dt_out;
        w.writeOutput(p, st);
    }
    return st;
}

} // namespace

TEST_CASE("io: output layout follows the deck's output.fields", "[io]") {
    Config c = makeConfig(2, "unused", OutputPrecision::Float32, {"rho", "v", "x", "rho", "id", "material"});
    const OutputLayout L = makeOutputLayout(c);
    REQUIRE(L.datasets.size() == 5);
    CHECK(L.dim == 2);
    CHECK(L.datasets[0].name == "x");
    CHECK(L.datasets[0].components == 3);
    CHECK(L.datasets[0].precision == 4);
    CHECK(L.datasets[0].unit == "m");
    CHECK(L.datasets[0].sources == std::vector<std::string>{"x", "y", "z"});
    CHECK(L.datasets[1].name == "rho");
    CHECK(L.datasets[1].unit == "kg/m^3");
    CHECK(L.datasets[1].description == "density");
    CHECK(L.datasets[1].xdmf_type == "Scalar");
    CHECK(L.datasets[2].name == "v");
    CHECK(L.datasets[2].xdmf_type == "Vector");
    CHECK(L.datasets[2].unit == "m/s");
    CHECK(L.datasets[3].name == "id");
    CHECK(L.datasets[3].number == NumberType::Int);
    CHECK(L.datasets[3].precision == 8);
    CHECK(L.datasets[3].xdmf_type == "GlobalId");
    CHECK(L.datasets[4].name == "material");
    CHECK(L.datasets[4].precision == 4);

    c.output.precision = OutputPrecision::Float64;
    CHECK(makeOutputLayout(c).datasets[0].precision == 8);
    c.output.fields = {"rho", "pressure"};
    CHECK_THROWS_WITH(makeOutputLayout(c), Catch::Contains("pressure"));
    CHECK(outputStem("particles", 120) == "particles_000120");
    CHECK(outputStem("run", 1234567) == "run_1234567");
    CHECK(formatExactDouble(0.1) == "0.1");
    CHECK(formatExactDouble(1.0 / 3.0) == "0.33333333333333331");
    CHECK(std::stod(formatExactDouble(1.0 / 3.0)) == 1.0 / 3.0);
}

TEST_CASE("io: XDMF master and per-step files agree with the HDF5 datasets", "[io]") {
    Communicator comm;
    for (int dim : {2, 3}) {
        for (auto prec : {OutputPrecision::Float32, OutputPrecision::Float64}) {
            const bool f32 = prec == OutputPrecision::Float32;
            DYNAMIC_SECTION("dim " << dim << (f32 ? " float32" : " float64")) {
                const std::string dir = freshDir("xdmf_" + std::to_string(dim) + (f32 ? "f" : "d"));
                const Config cfg = makeConfig(dim, dir, prec, kAllFields);
                ParticleWriter w(cfg, comm);
                const std::size_t n = 50;
                RunState st = writeSeries(w, dim, n, 3, 0.125, 4);

                CHECK(st.output_index == 3);
                REQUIRE(st.outputs.size() == 3);
                CHECK(st.outputs[1].file == "particles_000001.h5");
                CHECK(st.outputs[2].step == 20);
                CHECK(st.outputs[2].time == 0.25);
                CHECK(st.outputs[2].n_particles == 50);
                CHECK(noTmpLeft(dir));
                CHECK(w.masterPath() == (fs::path(dir) / "particles.xmf").string());
                CHECK(w.outputPath(7) == (fs::path(dir) / "particles_000007.h5").string());

                // Master: 3 grids in a temporal collection, 10 datasets each.
                std::vector<double> times;
                CHECK(checkXmfAgainstHdf5(w.masterPath(), &times) == 3 * 10);
                CHECK(times == std::vector<double>{0.0, 0.125, 0.25});
                const auto elems = scanXml(slurp(w.masterPath()));
                int temporal = 0, uniform = 0;
                for (const auto& e : elems) {
                    if (e.tag != "Grid") continue;
                    if (e.attrs.at("GridType") == "Collection" && e.attrs.at("CollectionType") == "Temporal") ++temporal;
                    if (e.attrs.at("GridType") == "Uniform") ++uniform;
                }
                CHECK(temporal == 1);
                CHECK(uniform == 3);
                for (int k = 0; k < 3; ++k) {
                    std::vector<double> t1;
                    const std::string step_xmf = (fs::path(dir) / (outputStem("particles", k) + ".xmf")).string();
                    CHECK(checkXmfAgainstHdf5(step_xmf, &t1) == 10);
                    CHECK(t1 == std::vector<double>{0.125 * k});
                }

                // Heavy data and file attributes of output 2.
                const Particles ref = makeParticles(dim, n);
                H5File f(w.outputPath(2));
                REQUIRE(f.id >= 0);
                CHECK(readAttr<double>(f.id, "time", H5T_NATIVE_DOUBLE) == 0.25);
                CHECK(readAttr<std::int64_t>(f.id, "step", H5T_NATIVE_INT64) == 20);
                CHECK(readAttr<std::int32_t>(f.id, "dim", H5T_NATIVE_INT32) == dim);
                std::string version, deck;
                REQUIRE(hasStringAttr(f.id, "code_version", &version));
                CHECK(version == std::string(AMALGAM_VERSION) + " (git " + AMALGAM_GIT_HASH + ")");
                REQUIRE(hasStringAttr(f.id, "deck", &deck));
                CHECK(deck == cfg.resolved_yaml);

                const auto x = readDataset<double>(f.id, "x", H5T_NATIVE_DOUBLE, 3 * n);
                const auto v = readDataset<double>(f.id, "v", H5T_NATIVE_DOUBLE, 3 * n);
                const auto rho = readDataset<double>(f.id, "rho", H5T_NATIVE_DOUBLE, n);
                const auto id = readDataset<std::int64_t>(f.id, "id", H5T_NATIVE_INT64, n);
                const auto mat = readDataset<std::int32_t>(f.id, "material", H5T_NATIVE_INT32, n);
                auto as_file = [&](real r) { return f32 ? double(float(r)) : double(r); };
                for (std::size_t i = 0; i < n; ++i) {
                    CHECK(x[3 * i + 0] == as_file(ref.x[i]));
                    CHECK(x[3 * i + 1] == as_file(ref.y[i]));
                    CHECK(x[3 * i + 2] == (dim == 2 ? 0.0 : as_file(ref.z[i])));
                    CHECK(v[3 * i + 1] == as_file(ref.vy[i]));
                    CHECK(rho[i] == 1002.0);
                    CHECK(id[i] == ref.id[i]);
                    CHECK(mat[i] == ref.material[i]);
                }
            }
        }
    }
}

TEST_CASE("io: a restart rebuilds the same XDMF master from the checkpoint", "[io]") {
    Communicator comm;
    const std::string dir = freshDir("master_rebuild");
    Config cfg = makeConfig(3, dir, OutputPrecision::Float32, {"v", "rho", "id", "kind"});
    std::string master_before;
    {
        ParticleWriter w(cfg, comm);
        RunState st = writeSeries(w, 3, 20, 4, 0.1);
        Particles p = makeParticles(3, 20);
        w.writeCheckpoint(p, st);
        master_before = slurp(w.masterPath());
        fs::remove(w.masterPath());
    }
    ParticleWriter w2(cfg, comm); // fresh writer: knows nothing about the earlier files
    Particles p;
    RunState st;
    readCheckpoint(checkpointPath(cfg), p, st, comm, 3);
    REQUIRE(st.outputs.size() == 4);
    w2.writeMaster(st);
    CHECK(slurp(w2.masterPath()) == master_before);

    // The next output continues the series.
    w2.writeOutput(p, st);
    CHECK(st.outputs.size() == 5);
    CHECK(st.outputs.back().file == "particles_000004.h5");
    std::vector<double> times;
    CHECK(checkXmfAgainstHdf5(w2.masterPath(), &times) == 5 * 5);
    CHECK(times.size() == 5);
}

TEST_CASE("io: zero particles still write valid files", "[io]") {
    Communicator comm;
    const std::string dir = freshDir("empty");
    const Config cfg = makeConfig(2, dir, OutputPrecision::Float32, kAllFields);
    ParticleWriter w(cfg, comm);
    Particles p;
    RunState st;
    w.writeOutput(p, st);
    CHECK(checkXmfAgainstHdf5(w.masterPath()) == 10);
    w.writeCheckpoint(p, st);
    Particles q = makeParticles(2, 5);
    RunState s2;
    readCheckpoint(checkpointPath(cfg), q, s2, comm);
    CHECK(q.n_owned == 0);
    CHECK(q.n_ghost == 0);
    requireSameState(st, s2);
}

TEST_CASE("io: checkpoint round trip is bitwise exact", "[io]") {
    Communicator comm;
    for (int dim : {2, 3}) {
        DYNAMIC_SECTION("dim " << dim) {
            const std::string dir = freshDir("ckpt_" + std::to_string(dim));
            Config cfg = makeConfig(dim, dir, OutputPrecision::Float32, kAllFields);
            cfg.resolved_yaml.append(200000, 'y'); // beyond HDF5's 64 KiB compact-attribute limit
            ParticleWriter w(cfg, comm);

            const std::size_t n = 50, n_ghost = 7;
            Particles p;
            p.setOwned(n + n_ghost);
            p.n_owned = n;
            p.n_ghost = n_ghost;
            std::mt19937_64 rng(1234 + dim);
            std::uniform_real_distribution<double> U(-1e3, 1e3);
            for (auto& f : p.realFields())
                for (auto& v : *f.data) v = real(U(rng));
            for (auto& f : p.intFields()) {
                if (f.data32) for (auto& v : *f.data32) v = static_cast<std::int32_t>(rng());
                if (f.data64) for (auto& v : *f.data64) v = static_cast<std::int64_t>(rng());
            }
            p.drho.clear(); // a field that is not allocated stays unallocated

            RunState st;
            st.step = 123456789012L;
            st.time = 1.0 / 3.0;
            st.dt = 1e-300;
            st.dt_first = std::nextafter(1e-5, 1.0);
            st.next_output = -0.0;
            st.next_checkpoint = 2.0 / 7.0;
            st.output_index = 3;
            st.outputs = {{0, 0.0, 50, "particles_000000.h5"},
                          {17, 0.1, 51, "particles_000001.h5"},
                          {34, 0.2000000000000001, 49, "particles_000002.h5"}};

            const std::string path = checkpointPath(cfg);
            CHECK(path == (fs::path(dir) / "particles_checkpoint.h5").string());
            w.writeCheckpoint(p, st, path);
            CHECK(fs::exists(path));
            CHECK(!fs::exists(path + ".tmp"));

            Particles q = makeParticles(dim, 3, 2); // stale content must be replaced
            RunState s2;
            const CheckpointInfo info = readCheckpoint(path, q, s2, comm, dim);
            CHECK(info.dim == dim);
            CHECK(info.n_particles == 50);
            CHECK(info.deck == cfg.resolved_yaml);
            CHECK(info.code_version == std::string(AMALGAM_VERSION) + " (git " + AMALGAM_GIT_HASH + ")");
            CHECK(q.n_owned == n);
            CHECK(q.n_ghost == 0);
            auto pf = p.realFields();
            auto qf = q.realFields();
            for (std::size_t k = 0; k < pf.size(); ++k) {
                INFO("field " << pf[k].name);
                if (pf[k].data->empty()) {
                    CHECK(qf[k].data->empty());
                    continue;
                }
                CHECK(qf[k].data->size() == n);
                CHECK(slotsEqual(*pf[k].data, *qf[k].data, n));
            }
            auto pi = p.intFields();
            auto qi = q.intFields();
            for (std::size_t k = 0; k < pi.size(); ++k) {
                INFO("field " << pi[k].name);
                if (pi[k].data32) CHECK(slotsEqual(*pi[k].data32, *qi[k].data32, n));
                if (pi[k].data64) CHECK(slotsEqual(*pi[k].data64, *qi[k].data64, n));
            }
            CHECK(q.drho.empty());
            requireSameState(st, s2);
            CHECK(std::signbit(s2.next_output));

            // The file says what it holds: double precision, units, descriptions.
            H5File f(path);
            REQUIRE(f.id >= 0);
            hid_t d = H5Dopen2(f.id, "/particles/rho", H5P_DEFAULT);
            hid_t t = H5Dget_type(d);
            CHECK(H5Tget_class(t) == H5T_FLOAT);
            CHECK(H5Tget_size(t) == 8);
            std::string unit;
            CHECK(hasStringAttr(d, "unit", &unit));
            CHECK(unit == "kg/m^3");
            CHECK(hasStringAttr(d, "description"));
            H5Tclose(t);
            H5Dclose(d);
            CHECK(readAttr<std::int64_t>(f.id, "n_particles", H5T_NATIVE_INT64) == 50);
        }
    }
}

TEST_CASE("io: checkpoint keeps the previous one as .prev", "[io]") {
    Communicator comm;
    for (bool keep : {true, false}) {
        DYNAMIC_SECTION("keep_previous " << keep) {
            const std::string dir = freshDir(keep ? "prev_keep" : "prev_nokeep");
            Config cfg = makeConfig(3, dir, OutputPrecision::Float64, kAllFields);
            cfg.checkpoint.keep_previous = keep;
            ParticleWriter w(cfg, comm);
            const std::string path = checkpointPath(cfg);
            Particles p1 = makeParticles(3, 10), p2 = makeParticles(3, 12, 0, 0.5);
            RunState s1, s2;
            s1.step = 1;
            s2.step = 2;
            w.writeCheckpoint(p1, s1);
            CHECK(!fs::exists(path + ".prev"));
            w.writeCheckpoint(p2, s2);
            CHECK(fs::exists(path + ".prev") == keep);
            CHECK(noTmpLeft(dir));
            Particles q;
            RunState r;
            readCheckpoint(path, q, r, comm);
            CHECK(r.step == 2);
            CHECK(q.n_owned == 12);
            CHECK(slotsEqual(q.x, p2.x, 12));
            if (keep) {
                readCheckpoint(path + ".prev", q, r, comm);
                CHECK(r.step == 1);
                CHECK(q.n_owned == 10);
                CHECK(slotsEqual(q.x, p1.x, 10));
            }
        }
    }
}

TEST_CASE("io: checkpoint reader errors name the file and the dataset", "[io]") {
    Communicator comm;
    const std::string dir = freshDir("errors");
    const Config cfg = makeConfig(2, dir, OutputPrecision::Float32, kAllFields);
    ParticleWriter w(cfg, comm);
    Particles p = makeParticles(2, 30);
    RunState st;
    const std::string good = checkpointPath(cfg);
    w.writeCheckpoint(p, st);
    w.writeOutput(p, st);
    Particles q;
    RunState r;

    const std::string missing = (fs::path(dir) / "no_such_checkpoint.h5").string();
    CHECK_THROWS_WITH(readCheckpoint(missing, q, r, comm), Catch::Contains(missing) && Catch::Contains("not found"));

    const std::string trunc = (fs::path(dir) / "truncated.h5").string();
    fs::copy_file(good, trunc);
    fs::resize_file(trunc, fs::file_size(good) / 2);
    CHECK_THROWS_WITH(readCheckpoint(trunc, q, r, comm), Catch::Contains(trunc));

    CHECK_THROWS_WITH(readCheckpoint(good, q, r, comm, 3),
                      Catch::Contains(good) && Catch::Contains("dim = 2") && Catch::Contains("dim = 3"));

    CHECK_THROWS_WITH(readCheckpoint(w.outputPath(0), q, r, comm),
                      Catch::Contains(w.outputPath(0)) && Catch::Contains("not an amalgam checkpoint"));

    const std::string lacking = (fs::path(dir) / "lacking.h5").string();
    fs::copy_file(good, lacking);
    {
        H5File f(lacking, H5F_ACC_RDWR);
        REQUIRE(f.id >= 0);
        REQUIRE(H5Ldelete(f.id, "/particles/rho", H5P_DEFAULT) >= 0);
    }
    CHECK_THROWS_WITH(readCheckpoint(lacking, q, r, comm),
                      Catch::Contains(lacking) && Catch::Contains("/particles/rho") && Catch::Contains("missing"));

    const std::string extra = (fs::path(dir) / "extra.h5").string();
    fs::copy_file(good, extra);
    {
        H5File f(extra, H5F_ACC_RDWR);
        REQUIRE(f.id >= 0);
        REQUIRE(H5Lcopy(f.id, "/particles/p", f.id, "/particles/temperature", H5P_DEFAULT, H5P_DEFAULT) >= 0);
    }
    CHECK_THROWS_WITH(readCheckpoint(extra, q, r, comm),
                      Catch::Contains(extra) && Catch::Contains("/particles/temperature"));

    const std::string shortds = (fs::path(dir) / "short.h5").string();
    fs::copy_file(good, shortds);
    {
        H5File f(shortds, H5F_ACC_RDWR);
        REQUIRE(f.id >= 0);
        hid_t a = H5Aopen(f.id, "n_particles", H5P_DEFAULT);
        const std::int64_t wrong = 31;
        REQUIRE(H5Awrite(a, H5T_NATIVE_INT64, &wrong) >= 0);
        H5Aclose(a);
    }
    CHECK_THROWS_WITH(readCheckpoint(shortds, q, r, comm),
                      Catch::Contains(shortds) && Catch::Contains("/particles/") && Catch::Contains("30 entries"));
}

// Fixture for the pvpython test (tests/io_pvpython.cmake): two small series with known
// content that ParaView's XDMF readers must see. 50 particles, times 0, 0.25, 0.5,
// rho = 1000 + output index, id = 0..49. The ctest io.xdmf_fixture sets
// AMALGAM_IO_FIXTURE_DIR=<build>/tests/io_fixture; plain `[io]` runs write to io_test_tmp/
// instead, so a parallel ctest never rewrites the files pvpython is reading.
TEST_CASE("io: fixture series for the ParaView reader test", "[io][io_fixture]") {
    Communicator comm;
    const char* env = std::getenv("AMALGAM_IO_FIXTURE_DIR");
    const fs::path root = env && *env ? fs::path(env) : fs::path("io_test_tmp") / "fixture";
    for (int dim : {2, 3}) {
        const fs::path dir = root / (std::to_string(dim) + "d");
        fs::remove_all(dir);
        const Config cfg = makeConfig(dim, dir.string(), dim == 3 ? OutputPrecision::Float32 : OutputPrecision::Float64,
                                      kAllFields);
        ParticleWriter w(cfg, comm);
        RunState st;
        for (int k = 0; k < 3; ++k) {
            Particles p = makeParticles(dim, 50);
            for (std::size_t i = 0; i < 50; ++i) {
                p.rho[i] = real(1000 + k);
                p.id[i] = static_cast<std::int64_t>(i);
            }
            st.step = k * 100;
            st.time = 0.25 * k;
            w.writeOutput(p, st);
        }
        CHECK(checkXmfAgainstHdf5(w.masterPath()) == 30);
    }
}
