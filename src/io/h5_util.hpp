// SPDX-License-Identifier: BSD-3-Clause
// Internal to src/io: small RAII and attribute helpers over the HDF5 C API, and the
// collective slab write/read that every rank calls (zero-count selection when a rank has
// no particles). Nothing outside src/io includes this.
#pragma once

#include "comm/mpi_handle.hpp"

#include <amalgam/core/config.hpp>

#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace amalgam::h5 {

//! "<version> (git <hash>)", the `code_version` attribute of every file we write.
inline std::string codeVersion() { return std::string(AMALGAM_VERSION) + " (git " + AMALGAM_GIT_HASH + ")"; }

//! Run `f` on rank 0 only; an exception there is re-thrown on every rank (collective).
template <class F>
void onRoot(const Communicator& comm, F&& f) {
    std::string err;
    if (comm.isRoot()) {
        try {
            f();
        } catch (const std::exception& e) {
            err = e.what();
            if (err.empty()) err = "unknown error";
        }
    }
    comm.broadcastString(err);
    if (!err.empty()) throw std::runtime_error(err);
}

//! Owns one HDF5 id and closes it with the matching H5?close.
class Id {
public:
    using Closer = herr_t (*)(hid_t);
    Id() = default;
    Id(hid_t id, Closer c) : id_(id), close_(c) {}
    Id(const Id&) = delete;
    Id& operator=(const Id&) = delete;
    Id(Id&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
    Id& operator=(Id&& o) noexcept {
        if (this != &o) { reset(); id_ = o.id_; close_ = o.close_; o.id_ = -1; }
        return *this;
    }
    ~Id() { reset(); }
    void reset() {
        if (id_ >= 0 && close_) close_(id_);
        id_ = -1;
    }
    hid_t get() const { return id_; }
    operator hid_t() const { return id_; }
    bool valid() const { return id_ >= 0; }

private:
    hid_t id_{-1};
    Closer close_{nullptr};
};

inline Id file(hid_t id) { return Id(id, H5Fclose); }
inline Id dataset(hid_t id) { return Id(id, H5Dclose); }
inline Id space(hid_t id) { return Id(id, H5Sclose); }
inline Id type(hid_t id) { return Id(id, H5Tclose); }
inline Id plist(hid_t id) { return Id(id, H5Pclose); }
inline Id attr(hid_t id) { return Id(id, H5Aclose); }
inline Id group(hid_t id) { return Id(id, H5Gclose); }

//! Turns HDF5's automatic error-stack printing off for its lifetime (we report our own).
class QuietErrors {
public:
    QuietErrors() {
        H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
        H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    }
    ~QuietErrors() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
    QuietErrors(const QuietErrors&) = delete;
    QuietErrors& operator=(const QuietErrors&) = delete;

private:
    H5E_auto2_t func_{nullptr};
    void* data_{nullptr};
};

//! `where` names the file (and dataset) so the message says what failed on which object.
inline void fail(const std::string& where, const std::string& what) {
    throw std::runtime_error(where + ": " + what);
}
inline hid_t check(hid_t id, const std::string& where, const char* what) {
    if (id < 0) fail(where, what);
    return id;
}
inline void checkErr(herr_t e, const std::string& where, const char* what) {
    if (e < 0) fail(where, what);
}

template <class T> hid_t nativeType();
template <> inline hid_t nativeType<double>() { return H5T_NATIVE_DOUBLE; }
template <> inline hid_t nativeType<float>() { return H5T_NATIVE_FLOAT; }
template <> inline hid_t nativeType<std::int32_t>() { return H5T_NATIVE_INT32; }
template <> inline hid_t nativeType<std::int64_t>() { return H5T_NATIVE_INT64; }

//! Fixed-length, NUL-terminated C string type of `len` characters (+1 for the NUL).
inline Id stringType(std::size_t len) {
    Id t = type(H5Tcopy(H5T_C_S1));
    H5Tset_size(t, len + 1);
    H5Tset_strpad(t, H5T_STR_NULLTERM);
    H5Tset_cset(t, H5T_CSET_UTF8);
    return t;
}

inline void writeStringAttr(hid_t obj, const char* name, const std::string& v, const std::string& where) {
    Id t = stringType(v.size());
    Id s = space(H5Screate(H5S_SCALAR));
    Id a = attr(check(H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT), where,
                      (std::string("cannot create attribute ") + name).c_str()));
    checkErr(H5Awrite(a, t, v.c_str()), where, (std::string("cannot write attribute ") + name).c_str());
}

template <class T>
void writeScalarAttr(hid_t obj, const char* name, T v, const std::string& where) {
    Id s = space(H5Screate(H5S_SCALAR));
    Id a = attr(check(H5Acreate2(obj, name, nativeType<T>(), s, H5P_DEFAULT, H5P_DEFAULT), where,
                      (std::string("cannot create attribute ") + name).c_str()));
    checkErr(H5Awrite(a, nativeType<T>(), &v), where, (std::string("cannot write attribute ") + name).c_str());
}

//! 1-D attribute; an empty vector gives an H5S_NULL (empty) attribute.
template <class T>
void writeArrayAttr(hid_t obj, const char* name, const std::vector<T>& v, const std::string& where) {
    hsize_t n = v.size();
    Id s = space(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL));
    Id a = attr(check(H5Acreate2(obj, name, nativeType<T>(), s, H5P_DEFAULT, H5P_DEFAULT), where,
                      (std::string("cannot create attribute ") + name).c_str()));
    if (n) checkErr(H5Awrite(a, nativeType<T>(), v.data()), where, (std::string("cannot write attribute ") + name).c_str());
}

inline void writeStringArrayAttr(hid_t obj, const char* name, const std::vector<std::string>& v,
                                 const std::string& where) {
    std::size_t len = 0;
    for (const auto& s : v) len = std::max(len, s.size());
    std::vector<char> buf(v.size() * (len + 1), '\0');
    for (std::size_t i = 0; i < v.size(); ++i) v[i].copy(&buf[i * (len + 1)], v[i].size());
    Id t = stringType(len);
    hsize_t n = v.size();
    Id s = space(n ? H5Screate_simple(1, &n, nullptr) : H5Screate(H5S_NULL));
    Id a = attr(check(H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT), where,
                      (std::string("cannot create attribute ") + name).c_str()));
    if (n) checkErr(H5Awrite(a, t, buf.data()), where, (std::string("cannot write attribute ") + name).c_str());
}

//! Number of elements of an attribute's dataspace (0 for H5S_NULL).
inline hssize_t attrSize(hid_t a) {
    Id s = space(H5Aget_space(a));
    if (H5Sget_simple_extent_type(s) == H5S_NULL) return 0;
    return H5Sget_simple_extent_npoints(s);
}

inline Id openAttr(hid_t obj, const char* name, const std::string& where) {
    QuietErrors q;
    if (H5Aexists(obj, name) <= 0) fail(where, std::string("attribute '") + name + "' missing");
    return attr(check(H5Aopen(obj, name, H5P_DEFAULT), where, (std::string("cannot open attribute ") + name).c_str()));
}

inline std::string readStringAttr(hid_t obj, const char* name, const std::string& where) {
    Id a = openAttr(obj, name, where);
    Id ft = type(H5Aget_type(a));
    if (H5Tget_class(ft) != H5T_STRING) fail(where, std::string("attribute '") + name + "' is not a string");
    std::string out;
    if (H5Tis_variable_str(ft) > 0) {
        char* p = nullptr;
        Id mt = type(H5Tcopy(H5T_C_S1));
        H5Tset_size(mt, H5T_VARIABLE);
        H5Tset_cset(mt, H5Tget_cset(ft));
        checkErr(H5Aread(a, mt, &p), where, "cannot read string attribute");
        if (p) { out = p; H5free_memory(p); }
        return out;
    }
    std::size_t n = H5Tget_size(ft);
    std::vector<char> buf(n + 1, '\0');
    Id mt = type(H5Tcopy(H5T_C_S1));
    H5Tset_size(mt, n + 1);
    H5Tset_strpad(mt, H5T_STR_NULLTERM);
    H5Tset_cset(mt, H5Tget_cset(ft)); // HDF5 does not convert between ASCII and UTF-8
    checkErr(H5Aread(a, mt, buf.data()), where, (std::string("cannot read attribute ") + name).c_str());
    return std::string(buf.data());
}

template <class T>
T readScalarAttr(hid_t obj, const char* name, const std::string& where) {
    Id a = openAttr(obj, name, where);
    if (attrSize(a) != 1) fail(where, std::string("attribute '") + name + "' is not a scalar");
    T v{};
    checkErr(H5Aread(a, nativeType<T>(), &v), where, (std::string("cannot read attribute ") + name).c_str());
    return v;
}

template <class T>
std::vector<T> readArrayAttr(hid_t obj, const char* name, const std::string& where) {
    Id a = openAttr(obj, name, where);
    std::vector<T> v(static_cast<std::size_t>(attrSize(a)));
    if (!v.empty())
        checkErr(H5Aread(a, nativeType<T>(), v.data()), where, (std::string("cannot read attribute ") + name).c_str());
    return v;
}

inline std::vector<std::string> readStringArrayAttr(hid_t obj, const char* name, const std::string& where) {
    Id a = openAttr(obj, name, where);
    std::size_t n = static_cast<std::size_t>(attrSize(a));
    std::vector<std::string> out;
    if (n == 0) return out;
    Id ft = type(H5Aget_type(a));
    if (H5Tget_class(ft) != H5T_STRING || H5Tis_variable_str(ft) > 0)
        fail(where, std::string("attribute '") + name + "' is not a fixed-length string array");
    std::size_t len = H5Tget_size(ft);
    std::vector<char> buf(n * len);
    checkErr(H5Aread(a, ft, buf.data()), where, (std::string("cannot read attribute ") + name).c_str());
    for (std::size_t i = 0; i < n; ++i) {
        const char* s = &buf[i * len];
        std::size_t k = 0;
        while (k < len && s[k] != '\0') ++k;
        out.emplace_back(s, k);
    }
    return out;
}

//! File-access list for MPI-IO on `comm`, 1.8 object format (large attributes go to dense
//! storage, so a long deck fits), collective metadata.
inline Id mpioAccess(MPI_Comm comm) {
    Id fapl = plist(H5Pcreate(H5P_FILE_ACCESS));
    H5Pset_fapl_mpio(fapl, comm, MPI_INFO_NULL);
    H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_V18);
    H5Pset_all_coll_metadata_ops(fapl, true);
    H5Pset_coll_metadata_write(fapl, true);
    return fapl;
}

inline Id collectiveTransfer() {
    Id dxpl = plist(H5Pcreate(H5P_DATASET_XFER));
    H5Pset_dxpl_mpio(dxpl, H5FD_MPIO_COLLECTIVE);
    return dxpl;
}

//! Collectively create dataset `name` of shape (n_total[, comps]) with file type `type` and
//! write this rank's rows [offset, offset + count) from `buf` (memory type `mtype`, the
//! native twin of `type` so no conversion breaks the collective transfer; row-major).
//! Every rank calls this, also with count == 0.
inline Id writeSlab(hid_t loc, const std::string& name, hid_t type, hid_t mtype, std::int64_t n_total, int comps,
                    std::int64_t offset, std::int64_t count, const void* buf, hid_t dxpl,
                    const std::string& where) {
    const int rank = comps > 1 ? 2 : 1;
    hsize_t dims[2] = {static_cast<hsize_t>(n_total), static_cast<hsize_t>(comps)};
    Id fspace = space(H5Screate_simple(rank, dims, nullptr));
    Id dcpl = plist(H5Pcreate(H5P_DATASET_CREATE));
    H5Pset_fill_time(dcpl, H5D_FILL_TIME_NEVER);
    H5Pset_alloc_time(dcpl, H5D_ALLOC_TIME_EARLY);
    Id d = dataset(check(H5Dcreate2(loc, name.c_str(), type, fspace, H5P_DEFAULT, dcpl, H5P_DEFAULT),
                         where, "cannot create dataset"));
    hsize_t start[2] = {static_cast<hsize_t>(offset), 0};
    hsize_t cnt[2] = {static_cast<hsize_t>(count), static_cast<hsize_t>(comps)};
    hsize_t mdims[2] = {static_cast<hsize_t>(count > 0 ? count : 1), static_cast<hsize_t>(comps)};
    Id mspace = space(H5Screate_simple(rank, mdims, nullptr));
    if (count > 0) {
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, cnt, nullptr);
    } else {
        H5Sselect_none(fspace);
        H5Sselect_none(mspace);
    }
    static const double dummy[3] = {0, 0, 0};
    // An empty dataset (n_total == 0 on every rank alike) has no storage to write to.
    if (n_total == 0) return d;
    checkErr(H5Dwrite(d, mtype, mspace, fspace, dxpl, count > 0 ? buf : dummy), where, "cannot write dataset");
    return d;
}

//! Collectively read rows [offset, offset + count) of a 1-D dataset into `buf` (memory type
//! `mtype`). Every rank calls this, also with count == 0.
inline void readSlab(hid_t d, hid_t mtype, std::int64_t offset, std::int64_t count, void* buf, hid_t dxpl,
                     const std::string& where) {
    Id fspace = space(H5Dget_space(d));
    hsize_t start = static_cast<hsize_t>(offset), cnt = static_cast<hsize_t>(count);
    hsize_t mdim = count > 0 ? cnt : 1;
    Id mspace = space(H5Screate_simple(1, &mdim, nullptr));
    if (count > 0) {
        H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &start, nullptr, &cnt, nullptr);
    } else {
        H5Sselect_none(fspace);
        H5Sselect_none(mspace);
    }
    double dummy[1];
    if (H5Sget_simple_extent_npoints(fspace) == 0) return; // empty dataset: same on every rank
    checkErr(H5Dread(d, mtype, mspace, fspace, dxpl, count > 0 ? buf : dummy), where, "cannot read dataset");
}

} // namespace amalgam::h5
