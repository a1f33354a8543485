// SPDX-License-Identifier: BSD-3-Clause
//! \file cuda_fluid_stepper.cu
//! \brief CudaFluidStepper: device arrays, the neighbour rebuild (keys, CUB radix sort by
//! (cell, id), cell ranges, reorder, cell tasks), the integrator, the checks and reductions,
//! stage timing and the CUDA graph of one step. The neighbour sums are in neighbor_kernels.cuh
//! (fluid) and solid_kernels.cuh (the elastoplastic solid's four stages).
#include "cuda_util.cuh"
#include "neighbor_kernels.hpp"
#include "solid_kernels.hpp"

#include <amalgam/gpu/cuda_fluid.hpp>
#include <amalgam/gpu/time_step.hpp>
#include <amalgam/neighbor/cell_list.hpp>
#include <amalgam/solver/solid_stages.hpp>

#include <cub/device/device_radix_sort.cuh>
#include <cub/device/device_scan.cuh>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace amalgam::gpu {

bool cudaDeviceAvailable(std::string* why) {
    int count = 0;
    const cudaError_t e = cudaGetDeviceCount(&count);
    if (e != cudaSuccess) {
        if (why) *why = std::string("no CUDA device (") + cudaGetErrorName(e) + ": " + cudaGetErrorString(e) + ")";
        (void)cudaGetLastError();
        return false;
    }
    if (count == 0) {
        if (why) *why = "no CUDA device";
        return false;
    }
    return true;
}

std::string cudaDeviceDescription() {
    if (!cudaDeviceAvailable()) return {};
    int dev = 0;
    if (cudaGetDevice(&dev) != cudaSuccess) return {};
    cudaDeviceProp prop{};
    if (cudaGetDeviceProperties(&prop, dev) != cudaSuccess) return {};
    std::ostringstream o;
    o.precision(3);
    o << prop.name << " (sm_" << prop.major << prop.minor << ", " << prop.multiProcessorCount << " SMs, "
      << double(prop.totalGlobalMem) / double(1u << 30) << " GiB)";
    return o.str();
}

namespace detail {
namespace {

constexpr int kBlock = 256;
constexpr int kMaxHaloFields = 32; // 12 fluid reals + 18 of the stress group

//! Device result of one check: lowest failing slot per kind (0xffffffff: none), maxima as the
//! bit patterns of non-negative doubles (they order like unsigned integers), ids of the slots.
struct DeviceCheck {
    unsigned int bad[3];
    unsigned int pad;
    unsigned long long vmax2, amax2;
    long long id[3];
    long long pad2;
};

// ---------------------------------------------------------------- rebuild kernels

// The sort keys: each slot's cell (the sort orders by cell; cellIdOrderKernel then orders
// each cell's slots by global id). ids_of (null: none): a check of the slots as they are,
// whose offenders' ids the first three threads read before the sort moves the slots (a launch
// of its own saved).
__global__ void keysKernel(const CellGridView g, std::uint32_t n, const real* x, const real* y, const real* z,
                           const std::int64_t* id, std::uint32_t* keys, std::uint32_t* vals, DeviceCheck* ids_of) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (ids_of && k < 3 && ids_of->bad[k] < n) ids_of->id[k] = id[ids_of->bad[k]];
    if (k >= n) return;
    keys[k] = g.cellOf(x[k], y[k], z[k]);
    vals[k] = k;
}

// start[c] = number of sorted slots in cells < c, for c in (cell(k-1), cell(k)], k >= 1.
__global__ void cellStartInteriorKernel(std::uint32_t n, const std::uint32_t* keys, std::uint32_t* start) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k == 0 || k >= n) return;
    const std::uint32_t c = keys[k], pc = keys[k - 1];
    for (std::uint32_t cc = pc + 1; cc <= c; ++cc) start[cc] = k;
}

// Cells before the first particle's start at 0; those after the last particle's at n.
__global__ void cellStartEndsKernel(std::uint32_t n, std::uint32_t ncell, const std::uint32_t* keys,
                                    std::uint32_t* start) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c > ncell) return;
    const std::uint32_t first = keys[0], last = keys[n - 1];
    if (c <= first) start[c] = 0;
    else if (c > last) start[c] = n;
}

// The sorted slots of cell c, perm[start[c], start[c + 1]), put in the order of their
// particles' global ids: after the sort by cell, the (cell, id) order of a sort of 64-bit
// (cell, id) keys (ids are unique, so exactly that order), in 3 radix passes of 32-bit keys
// instead of 6 of 64-bit ones. Insertion sort for the few particles of a cell; heap sort above
// kInsertionMax (a clamped edge cell of a run gone wrong may hold very many).
constexpr std::uint32_t kInsertionMax = 32;
__device__ __forceinline__ void siftDown(std::uint32_t* a, const std::int64_t* id, std::uint32_t root,
                                         std::uint32_t count) {
    const std::uint32_t v = a[root];
    const std::int64_t key = id[v];
    for (;;) {
        std::uint32_t child = 2 * root + 1;
        if (child >= count) break;
        if (child + 1 < count && id[a[child + 1]] > id[a[child]]) ++child;
        if (id[a[child]] <= key) break;
        a[root] = a[child];
        root = child;
    }
    a[root] = v;
}
__global__ void cellIdOrderKernel(std::uint32_t ncell, const std::uint32_t* start, const std::int64_t* id,
                                  std::uint32_t* perm) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= ncell) return;
    const std::uint32_t b = start[c], e = start[c + 1];
    if (e - b < 2) return;
    std::uint32_t* a = perm + b;
    const std::uint32_t count = e - b;
    if (count <= kInsertionMax) {
        for (std::uint32_t k = 1; k < count; ++k) {
            const std::uint32_t v = a[k];
            const std::int64_t key = id[v];
            std::uint32_t j = k;
            for (; j > 0 && id[a[j - 1]] > key; --j) a[j] = a[j - 1];
            a[j] = v;
        }
        return;
    }
    for (std::uint32_t r = count / 2; r-- > 0;) siftDown(a, id, r, count);
    for (std::uint32_t end = count - 1; end > 0; --end) {
        const std::uint32_t t = a[0];
        a[0] = a[end];
        a[end] = t;
        siftDown(a, id, 0, end);
    }
}

//! Up to kGatherChunk fields gathered by one launch (small scenes: CudaFluidStepper::Impl::FieldReorder).
constexpr int kGatherChunk = 8;
struct GatherChunk {
    void* field[kGatherChunk]; //!< the field's storage (read through perm, then written back)
    void* tmp[kGatherChunk];   //!< its slice of the chunk scratch
    int wide[kGatherChunk];    //!< 1: 8-byte elements, 0: 4-byte
    int count;
};

// tmp[f][k] = field[f][perm[k]] for the chunk's fields
__global__ void gatherChunkKernel(std::uint32_t n, const std::uint32_t* __restrict__ perm,
                                  const __grid_constant__ GatherChunk c) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const std::uint32_t j = perm[k];
    for (int f = 0; f < c.count; ++f) {
        if (c.wide[f]) static_cast<std::uint64_t*>(c.tmp[f])[k] = static_cast<const std::uint64_t*>(c.field[f])[j];
        else static_cast<std::uint32_t*>(c.tmp[f])[k] = static_cast<const std::uint32_t*>(c.field[f])[j];
    }
}

// field[f][k] = tmp[f][k]
__global__ void copyBackChunkKernel(std::uint32_t n, const __grid_constant__ GatherChunk c) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    for (int f = 0; f < c.count; ++f) {
        if (c.wide[f]) static_cast<std::uint64_t*>(c.field[f])[k] = static_cast<const std::uint64_t*>(c.tmp[f])[k];
        else static_cast<std::uint32_t*>(c.field[f])[k] = static_cast<const std::uint32_t*>(c.tmp[f])[k];
    }
}

template <class T>
__global__ void gatherKernel(std::uint32_t n, const std::uint32_t* __restrict__ perm, const T* __restrict__ src,
                             T* __restrict__ dst) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n) dst[k] = src[perm[k]];
}

// gatherKernel of two fields of one type, the permutation read once for both
template <class T>
__global__ void gatherPairKernel(std::uint32_t n, const std::uint32_t* __restrict__ perm, const T* __restrict__ a,
                                 T* __restrict__ da, const T* __restrict__ b, T* __restrict__ db) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const std::uint32_t j = perm[k];
    da[k] = a[j];
    db[k] = b[j];
}

__global__ void taskCountKernel(std::uint32_t ncell, const std::uint32_t* start, std::uint32_t* count) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c < ncell) count[c] = (start[c + 1] - start[c] + 31u) / 32u;
    else if (c == ncell) count[c] = 0;
}

__global__ void taskFillKernel(std::uint32_t ncell, const std::uint32_t* start, const std::uint32_t* offset,
                               uint2* tasks) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c >= ncell) return;
    const std::uint32_t b = start[c], e = start[c + 1];
    std::uint32_t t = offset[c];
    for (std::uint32_t s = b; s < e; s += 32u) tasks[t++] = make_uint2(s, min(s + 32u, e));
}

// Strips of at most 32 consecutive entries: of [0, w) and then of [w, n), w = *split_at (n
// where null), into tasks[0, a + b); *first = a (the strips of [0, w)) and, where given,
// *all = a + b. One thread per task, and one more for the counts.
__global__ void stripTasksKernel(std::uint32_t n, const std::uint32_t* split_at, uint2* tasks, std::uint32_t* first,
                                 std::uint32_t* all) {
    const std::uint32_t t = blockIdx.x * blockDim.x + threadIdx.x;
    const std::uint32_t w = split_at ? *split_at : n;
    const std::uint32_t a = (w + 31u) / 32u, b = (n - w + 31u) / 32u;
    if (t < a) tasks[t] = make_uint2(32u * t, min(32u * t + 32u, w));
    else if (t < a + b) tasks[t] = make_uint2(w + 32u * (t - a), min(w + 32u * (t - a) + 32u, n));
    else if (t == a + b) {
        *first = a;
        if (all) *all = a + b;
    }
}

// The wall / other split of the slots (TaskList::slots): flag the walls, exclusive scan, then
// the compacted list holds the wall slots at [0, W) and every other slot at [W, n), each in slot
// order, W = pre[n]. Each cell's range in it is cut into tasks by taskCount/taskFill over
// 2 ncell + 1 pseudo-cells: the cells' wall ranges, an empty one, the cells' other ranges.
__global__ void wallFlagKernel(std::uint32_t n, const std::int32_t* kind, std::uint32_t* flag) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n) flag[k] = kind[k] == kBoundary ? 1u : 0u;
    else if (k == n) flag[k] = 0;
}

__global__ void wallSplitScatterKernel(std::uint32_t n, const std::int32_t* kind, const std::uint32_t* pre,
                                       std::uint32_t* slots) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const std::uint32_t w = pre[k];
    slots[kind[k] == kBoundary ? w : pre[n] + (k - w)] = k;
}

// start[c] (c <= ncell): cell c's wall range begins; start[ncell + 1 + c]: its other range.
__global__ void wallSplitStartKernel(std::uint32_t n, std::uint32_t ncell, const std::uint32_t* cell_start,
                                     const std::uint32_t* pre, std::uint32_t* start) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c > ncell) return;
    const std::uint32_t s = cell_start[c], w = pre[s];
    start[c] = w;
    start[ncell + 1 + c] = pre[n] + (s - w);
}

// ---------------------------------------------------------------- per-particle kernels

// Simulation::computeWalls, first loop: fluid pressure from the EOS.
__global__ void eosKernel(const __grid_constant__ FluidParams P, std::uint32_t n, const std::int32_t* kind,
                          const std::int32_t* material, const real* rho, real* p) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n && kind[i] == kFluid) p[i] = P.eos[material[i]].pressure(rho[i]);
}

// ---------------------------------------------------------------- checks and reductions

struct CheckView {
    const real *x, *y, *z, *vx, *vy, *vz, *rho, *ax, *ay, *az, *p;
    const std::int32_t *kind, *material;
    const std::int64_t* id;
    Vec3 lower, upper;
    real max_density_deviation;
    int dim;
    bool periodic[3];          //!< periodic axes are not checked for domain exit (wrapped at migration)
    const std::uint32_t* home; //!< host slot of each device slot; null: every slot is owned
    std::uint32_t n_owned;     //!< host slots >= n_owned are ghosts
    const real* s[6];            //!< deviatoric stress (solid decks; null otherwise)
    bool cracks[kMaxMaterials];  //!< tension cracking on: the solid's density check is one-sided
    //! Slot i is checked: an owned slot, not a ghost.
    __device__ __forceinline__ bool owned(std::uint32_t i) const { return !home || home[i] < n_owned; }
};

__global__ void checkResetKernel(DeviceCheck* c, int count) {
    const int k = threadIdx.x;
    if (k >= count) return;
    for (int q = 0; q < 3; ++q) {
        c[k].bad[q] = 0xffffffffu;
        c[k].id[q] = -1;
    }
    c[k].vmax2 = 0;
    c[k].amax2 = 0;
}

__device__ __forceinline__ bool finiteReal(real v) { return isfinite(v); }

//! What the check reads of one slot (the kernels that fuse it pass the values they computed).
struct CheckPoint {
    real x, y, z, vx, vy, vz, rho, ax, ay, az, p;
    std::int32_t kind;
};

//! A thread's part of a check: the lowest failing slot of each kind, the maxima of |v|^2, |a|^2.
struct CheckAccum {
    unsigned int bad_nan{0xffffffffu}, bad_dom{0xffffffffu}, bad_rho{0xffffffffu};
    double v2{0}, a2{0};
};

__device__ __forceinline__ CheckPoint loadCheckPoint(const CheckView& C, std::uint32_t i) {
    return CheckPoint{C.x[i],  C.y[i],  C.z[i],  C.vx[i], C.vy[i],  C.vz[i],
                      C.rho[i], C.ax[i], C.ay[i], C.az[i], C.p[i], C.kind[i]};
}

// Simulation::check of owned slot i with state q (stress_finite: the solid stress, if any, is
// finite), and the maxima of computeTimeStep.
__device__ __forceinline__ void checkPoint(const FluidParams& P, const CheckView& C, std::uint32_t i,
                                           const CheckPoint& q, bool stress_finite, CheckAccum& acc) {
    // & rather than &&: with loads behind them every load is issued at once instead of one
    // after each test (the same value; the kernel is a stream over the fields)
    const bool finite = finiteReal(q.x) & finiteReal(q.y) & finiteReal(q.z) & finiteReal(q.vx) & finiteReal(q.vy) &
                        finiteReal(q.vz) & finiteReal(q.rho) & finiteReal(q.ax) & finiteReal(q.ay) &
                        finiteReal(q.az) & finiteReal(q.p) & stress_finite;
    const std::int32_t k = q.kind;
    if (!finite) {
        acc.bad_nan = i;
    } else {
        for (int d = 0; d < C.dim; ++d) {
            if (C.periodic[d]) continue;
            const real xd = d == 0 ? q.x : (d == 1 ? q.y : q.z);
            if (xd < C.lower[d] || xd > C.upper[d]) acc.bad_dom = i;
        }
        if (k == kFluid) {
            const real rho0 = P.eos[C.material[i]].rho0;
            if (std::abs(q.rho / rho0 - 1) > C.max_density_deviation) acc.bad_rho = i;
        } else if (hasOwnDensity(k)) {
            // solids with tension cracking: only compression is checked (Simulation::check)
            const int m = C.material[i];
            const real dev = q.rho / P.eos[m].rho0 - 1;
            if ((C.cracks[m] ? dev : std::abs(dev)) > C.max_density_deviation) acc.bad_rho = i;
        }
    }
    if (movesKind(k)) {
        const double vx = q.vx, vy = q.vy, vz = q.vz;
        const double ax = q.ax, ay = q.ay, az = q.az;
        acc.v2 = __dadd_rn(__dadd_rn(__dmul_rn(vx, vx), __dmul_rn(vy, vy)), __dmul_rn(vz, vz));
        acc.a2 = __dadd_rn(__dadd_rn(__dmul_rn(ax, ax), __dmul_rn(ay, ay)), __dmul_rn(az, az));
    }
}

// The block's part of a check into `out` (every thread of the block calls it).
__device__ __forceinline__ void checkReduce(CheckAccum acc, DeviceCheck* out) {
    unsigned int bad_nan = acc.bad_nan, bad_dom = acc.bad_dom, bad_rho = acc.bad_rho;
    unsigned long long v2b = static_cast<unsigned long long>(__double_as_longlong(acc.v2));
    unsigned long long a2b = static_cast<unsigned long long>(__double_as_longlong(acc.a2));
    for (int off = 16; off > 0; off >>= 1) {
        bad_nan = min(bad_nan, __shfl_down_sync(0xffffffffu, bad_nan, off));
        bad_dom = min(bad_dom, __shfl_down_sync(0xffffffffu, bad_dom, off));
        bad_rho = min(bad_rho, __shfl_down_sync(0xffffffffu, bad_rho, off));
        v2b = max(v2b, __shfl_down_sync(0xffffffffu, v2b, off));
        a2b = max(a2b, __shfl_down_sync(0xffffffffu, a2b, off));
    }
    // then over the block's warps, so that one thread per block (not per warp) meets the
    // others at the same five addresses: the per-warp atomics of 4.9M particles queued at
    // those addresses for most of the kernel's time
    constexpr int kWarps = kBlock / 32;
    __shared__ unsigned int s_bad[3][kWarps];
    __shared__ unsigned long long s_max[2][kWarps];
    const unsigned int warp = threadIdx.x >> 5;
    if ((threadIdx.x & 31u) == 0) {
        s_bad[0][warp] = bad_nan;
        s_bad[1][warp] = bad_dom;
        s_bad[2][warp] = bad_rho;
        s_max[0][warp] = v2b;
        s_max[1][warp] = a2b;
    }
    __syncthreads();
    if (threadIdx.x == 0) {
        for (int w = 1; w < kWarps; ++w) {
            bad_nan = min(bad_nan, s_bad[0][w]);
            bad_dom = min(bad_dom, s_bad[1][w]);
            bad_rho = min(bad_rho, s_bad[2][w]);
            v2b = max(v2b, s_max[0][w]);
            a2b = max(a2b, s_max[1][w]);
        }
        if (bad_nan != 0xffffffffu) atomicMin(&out->bad[0], bad_nan);
        if (bad_dom != 0xffffffffu) atomicMin(&out->bad[1], bad_dom);
        if (bad_rho != 0xffffffffu) atomicMin(&out->bad[2], bad_rho);
        if (v2b) atomicMax(&out->vmax2, v2b);
        if (a2b) atomicMax(&out->amax2, a2b);
    }
}

// Simulation::check (first offending slot of each kind) and the maxima of computeTimeStep.
__global__ void checkKernel(const __grid_constant__ FluidParams P, std::uint32_t n, const CheckView C,
                            DeviceCheck* out) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    CheckAccum acc;
    if (i < n && C.owned(i)) {
        const bool stress_finite =
            !C.s[0] || (finiteReal(C.s[0][i]) & finiteReal(C.s[1][i]) & finiteReal(C.s[2][i]) &
                        finiteReal(C.s[3][i]) & finiteReal(C.s[4][i]) & finiteReal(C.s[5][i]));
        checkPoint(P, C, i, loadCheckPoint(C, i), stress_finite, acc);
    }
    checkReduce(acc, out);
}

struct IntegratorView {
    real *x, *y, *z, *vx, *vy, *vz;
    const real *ax, *ay, *az, *drho;
    real *rho, *p;
    const std::int32_t *kind, *material;
    real *vhx, *vhy, *vhz, *rhoh;
};

// Simulation::step, first loop (kick, drift, prediction), slot i, with the CPU's types and
// rounding: hdt = real(0.5 dt); x += dt * vh in double (dt is double), stored as real. Fluids
// and solids move; fixed solids keep x and v but integrate their density; walls keep
// everything. Returns the slot's state after it, as the check reads it.
__device__ __forceinline__ CheckPoint kickDriftSlot(std::uint32_t i, double dt, bool continuity,
                                                    const IntegratorView& I) {
    const real hdt = static_cast<real>(0.5 * dt);
    const std::int32_t k = I.kind[i];
    const real ax = I.ax[i], ay = I.ay[i], az = I.az[i];
    if (!movesKind(k)) {
        const real vx = I.vx[i], vy = I.vy[i], vz = I.vz[i];
        real rho = I.rho[i];
        I.vhx[i] = vx;
        I.vhy[i] = vy;
        I.vhz[i] = vz;
        I.rhoh[i] = rho;
        if (k == kFixedSolid) {
            const real rhoh = addRn(rho, mulRn(hdt, I.drho[i]));
            I.rhoh[i] = rhoh;
            rho = addRn(rhoh, mulRn(hdt, I.drho[i]));
            I.rho[i] = rho;
        }
        return CheckPoint{I.x[i], I.y[i], I.z[i], vx, vy, vz, rho, ax, ay, az, I.p[i], k};
    }
    // solids always integrate their density (continuity), whatever sph.density says
    const bool cont_i = continuity || k == kSolid;
    const real vhx = addRn(I.vx[i], mulRn(hdt, ax));
    const real vhy = addRn(I.vy[i], mulRn(hdt, ay));
    const real vhz = addRn(I.vz[i], mulRn(hdt, az));
    const real rhoh = cont_i ? addRn(I.rho[i], mulRn(hdt, I.drho[i])) : I.rho[i];
    I.vhx[i] = vhx;
    I.vhy[i] = vhy;
    I.vhz[i] = vhz;
    I.rhoh[i] = rhoh;
    CheckPoint q;
    q.x = static_cast<real>(__dadd_rn(static_cast<double>(I.x[i]), __dmul_rn(dt, static_cast<double>(vhx))));
    q.y = static_cast<real>(__dadd_rn(static_cast<double>(I.y[i]), __dmul_rn(dt, static_cast<double>(vhy))));
    q.z = static_cast<real>(__dadd_rn(static_cast<double>(I.z[i]), __dmul_rn(dt, static_cast<double>(vhz))));
    q.vx = addRn(vhx, mulRn(hdt, ax));
    q.vy = addRn(vhy, mulRn(hdt, ay));
    q.vz = addRn(vhz, mulRn(hdt, az));
    q.rho = cont_i ? addRn(rhoh, mulRn(hdt, I.drho[i])) : I.rho[i];
    I.x[i] = q.x;
    I.y[i] = q.y;
    I.z[i] = q.z;
    I.vx[i] = q.vx;
    I.vy[i] = q.vy;
    I.vz[i] = q.vz;
    if (cont_i) I.rho[i] = q.rho;
    q.ax = ax;
    q.ay = ay;
    q.az = az;
    q.p = I.p[i];
    q.kind = k;
    return q;
}

// slot(i) (kickDriftSlot or finalKickSlot) over the slots [0, n). Checked: the check of the
// state they leave, fused (checkKernel's result without reading the fields again: fluid
// decks, whose check reads no stress), into *check. Unchecked, the CheckPoint's loads that
// only the check uses are dead and compiled away.
template <bool Checked, class Slot>
__device__ __forceinline__ void slotsChecked(std::uint32_t n, const FluidParams& P, const CheckView& C,
                                             DeviceCheck* check, const Slot& slot) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    CheckAccum acc;
    if (i < n) {
        const CheckPoint q = slot(i);
        if (Checked && C.owned(i)) checkPoint(P, C, i, q, true, acc);
    }
    if (Checked) checkReduce(acc, check);
}

template <bool Checked>
__global__ void kickDriftKernel(std::uint32_t n, const double* dt_dev, double dt_val, bool continuity,
                                const IntegratorView I, const __grid_constant__ FluidParams P, const CheckView C,
                                DeviceCheck* check) {
    const double dt = dt_dev ? *dt_dev : dt_val;
    slotsChecked<Checked>(n, P, C, check, [&](std::uint32_t i) { return kickDriftSlot(i, dt, continuity, I); });
}

// Simulation::step, last loop (final kick, pressure; the solids' pressure is then replaced by
// the solid correct stage), slot i. Returns the slot's state after it, as the check reads it.
__device__ __forceinline__ CheckPoint finalKickSlot(const FluidParams& P, std::uint32_t i, double dt,
                                                    bool continuity, const IntegratorView& I) {
    const std::int32_t k = I.kind[i];
    const real ax = I.ax[i], ay = I.ay[i], az = I.az[i];
    if (!hasOwnDensity(k))
        return CheckPoint{I.x[i], I.y[i], I.z[i], I.vx[i], I.vy[i], I.vz[i], I.rho[i], ax, ay, az, I.p[i], k};
    const real hdt = static_cast<real>(0.5 * dt);
    CheckPoint q;
    if (k != kFixedSolid) {
        q.vx = addRn(I.vhx[i], mulRn(hdt, ax));
        q.vy = addRn(I.vhy[i], mulRn(hdt, ay));
        q.vz = addRn(I.vhz[i], mulRn(hdt, az));
        I.vx[i] = q.vx;
        I.vy[i] = q.vy;
        I.vz[i] = q.vz;
    } else {
        q.vx = I.vx[i];
        q.vy = I.vy[i];
        q.vz = I.vz[i];
    }
    if (continuity || k != kFluid) {
        q.rho = addRn(I.rhoh[i], mulRn(hdt, I.drho[i]));
        I.rho[i] = q.rho;
    } else {
        q.rho = I.rho[i];
    }
    q.p = P.eos[I.material[i]].pressure(q.rho);
    I.p[i] = q.p;
    q.x = I.x[i];
    q.y = I.y[i];
    q.z = I.z[i];
    q.ax = ax;
    q.ay = ay;
    q.az = az;
    q.kind = k;
    return q;
}

template <bool Checked>
__global__ void finalKickKernel(const __grid_constant__ FluidParams P, std::uint32_t n, const double* dt_dev,
                                double dt_val, bool continuity, const IntegratorView I, const CheckView C,
                                DeviceCheck* check) {
    const double dt = dt_dev ? *dt_dev : dt_val;
    slotsChecked<Checked>(n, P, C, check, [&](std::uint32_t i) { return finalKickSlot(P, i, dt, continuity, I); });
}

// The ids of the offending slots of checks [first, count), read before the slots move (a
// rebuild reorders them: the step's check after the drift has its ids read by the keys kernel).
__global__ void checkFinishKernel(DeviceCheck* c, int first, int count, std::uint32_t n, const std::int64_t* id) {
    const int k = first + static_cast<int>(threadIdx.x);
    if (k >= count) return;
    for (int q = 0; q < 3; ++q)
        if (c[k].bad[q] < n) c[k].id[q] = id[c[k].bad[q]];
}

// ---------------------------------------------------------------- ghost halo

//! The real fields of one refresh, in the order they are packed.
struct HaloFields {
    real* f[kMaxHaloFields];
    int count;
    int pos; //!< index of x in f (y, z follow) when the refresh carries positions, else -1
};

//! The periodic shifts of the plan (shift[0] is zero), added to the positions of images.
struct HaloShifts {
    real s[27][3];
};

// where[home[k]] = k: the device slot of every host slot, after a reorder.
__global__ void whereKernel(std::uint32_t n, const std::uint32_t* home, std::uint32_t* where) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k < n) where[home[k]] = k;
}

// Entry e of a block of `cnt` entries starting at entry `base`: field f at real index
// base * F + f * cnt + (e - base) (field-major inside the block, as DomainComm packs).
__device__ __forceinline__ std::size_t haloIndex(std::uint32_t e, std::uint32_t base, std::uint32_t cnt, int f,
                                                 int nf) {
    return std::size_t(base) * std::size_t(nf) + std::size_t(f) * cnt + (e - base);
}

__global__ void haloPackKernel(std::uint32_t ne, const std::uint32_t* slot, const std::uint8_t* shift,
                               const std::uint32_t* base, const std::uint32_t* cnt, const std::uint32_t* where,
                               const HaloFields F, const __grid_constant__ HaloShifts S, real* buf) {
    const std::uint32_t e = blockIdx.x * blockDim.x + threadIdx.x;
    if (e >= ne) return;
    const std::uint32_t k = where[slot[e]];
    const std::uint32_t b = base[e], c = cnt[e];
    const int sh = shift[e];
    for (int f = 0; f < F.count; ++f) {
        real v = F.f[f][k];
        // a periodic image: its position shifted, in real arithmetic like DomainComm's pack
        if (sh != 0 && F.pos >= 0 && f >= F.pos && f < F.pos + 3) {
            const real d = S.s[sh][f - F.pos];
            if (d != real(0)) v = v + d;
        }
        buf[haloIndex(e, b, c, f, F.count)] = v;
    }
}

__global__ void haloUnpackKernel(std::uint32_t ng, std::uint32_t n_owned, const std::uint32_t* base,
                                 const std::uint32_t* cnt, const std::uint32_t* where, const HaloFields F,
                                 const real* buf) {
    const std::uint32_t g = blockIdx.x * blockDim.x + threadIdx.x;
    if (g >= ng) return;
    const std::uint32_t k = where[n_owned + g];
    const std::uint32_t b = base[g], c = cnt[g];
    for (int f = 0; f < F.count; ++f) F.f[f][k] = buf[haloIndex(g, b, c, f, F.count)];
}

// ---------------------------------------------------------------- diagnostics

__global__ void statsKernel(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g,
                            std::uint32_t n, unsigned long long* out) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    unsigned long long cand = 0, pairs = 0, fluid = 0;
    if (i < n) {
        // the row ranges forEachNeighbor scans, trimmed (RowTrim)
        const CellBlock b = neighborCells(g, V.x[i], V.y[i], V.z[i]);
        const RowTrim trim(g, V.x[i], V.y[i], V.z[i], P.support2);
        for (int kz = b.z0; kz <= b.z1; ++kz)
            for (int ky = b.y0; ky <= b.y1; ++ky) {
                int x0, x1;
                if (trim.span(g, b, ky, kz, x0, x1))
                    cand += g.cell_end[g.cellIndex(x1, ky, kz)] - g.cell_start[g.cellIndex(x0, ky, kz)];
            }
        forEachNeighbor(g, V.x, V.y, V.z, i, P.support2, [&](std::uint32_t, const Vec3&, real) { ++pairs; });
        fluid = V.kind[i] == kFluid ? 1 : 0;
    }
    for (int off = 16; off > 0; off >>= 1) {
        cand += __shfl_down_sync(0xffffffffu, cand, off);
        pairs += __shfl_down_sync(0xffffffffu, pairs, off);
        fluid += __shfl_down_sync(0xffffffffu, fluid, off);
    }
    if ((threadIdx.x & 31u) == 0) {
        atomicAdd(&out[0], cand);
        atomicAdd(&out[1], pairs);
        atomicAdd(&out[2], fluid);
    }
}

int bitWidth(std::uint64_t v) {
    int b = 0;
    while (v) {
        ++b;
        v >>= 1;
    }
    return b;
}

} // namespace
} // namespace detail

using namespace detail;

// ==================================================================== Impl

enum Stage : int {
    kKeys, kSort, kRanges, kReorder, kDensity, kEos, kWalls, kForces, kKick, kFinal, kChecks, kCopies, kHalo,
    kSolidPredict, kSolidCorrection, kSolidCorrect
};

// Particles::coreRealFields() order
enum RealField : int { fX, fY, fZ, fVX, fVY, fVZ, fAX, fAY, fAZ, fRHO, fDRHO, fP, fM, fWVX, fWVY, fWVZ, kRealFields };
// The solid module's fields, in Particles::realFields() order after the core ones: s, ds, R, B
// (six components each, Tensor6 order), eps_p; plus the int field yielded.
enum SolidField : int { sS = 0, sDS = 6, sR = 12, sB = 18, sEPS = 24, kSolidRealFields = 25 };

struct CudaFluidStepper::Impl {
    Config cfg;
    FluidParams fp;
    StepperOptions opt;
    NeighborKernels nk{};
    cudaStream_t stream{nullptr};

    // elastoplastic solid (only when a material of the deck is a solid)
    bool solids{false};
    SolidStageParams sp{};
    SolidKernels sk{};

    std::size_t n{0}, cap{0};
    bool continuity{true};
    real wall_volume{0};
    real w0{0};

    // device storage (all pointers into `allocations`; swapped by the reorder)
    std::vector<void*> allocations;
    std::size_t allocated{0};
    std::size_t fixed_allocations{0}, fixed_bytes{0}; //!< the constructor's (kept by freeParticleStorage)
    real* rf[kRealFields]{};
    void* id{nullptr};       // int64
    void* kind{nullptr};     // int32
    void* material{nullptr}; // int32
    real *vhx{nullptr}, *vhy{nullptr}, *vhz{nullptr}, *rhoh{nullptr};
    real* tmp_real{nullptr};
    // chunk scratch of the fused reorder (kGatherChunk slices of cap 8-byte slots; capacities
    // up to opt.fused_gather_max only, else null and every field is gathered by its own launch)
    unsigned char* gather_tmp{nullptr};
    // solid fields (solid decks only): persistent ones, then the per-step scratch of the stages
    real* sf[kSolidRealFields]{};
    void* yielded{nullptr}; // int32
    real* sh[6]{};          // s_half
    real* lam{nullptr};     // plastic multiplier of the last force pass
    void* yh{nullptr};      // int32: the half-step return mapping was active
    void* keys[2]{};         // 8 bytes a slot: the uint32 cell keys; the alternate one doubles as the gather
                             // buffer of int64 fields (and, in double, of a paired gather's second real)
    void* vals[2]{};         // uint32; the alternate one doubles as the gather buffer of int32 fields (and,
                             // in single, of a paired gather's second real)
    int key_sel{0}, val_sel{0};
    void* cub_temp{nullptr};
    std::size_t cub_bytes{0};
    PackedFluid packed{}; // LoopMode::CellTasksPacked on a fluid-only deck only
    // the wall / other split (usesKindTasks(): the cell-task modes). The other slots are the
    // fluid ones on a fluid-only deck, the solids (and any fluid) on a solid deck.
    struct WallSplit {
        std::uint32_t* flag{nullptr};   // cap + 1: 1 for a wall slot
        std::uint32_t* pre{nullptr};    // cap + 1: its exclusive scan
        std::uint32_t* slots{nullptr};  // cap: wall slots, then the others, each in slot order
        std::uint32_t* start{nullptr};  // 2 ncell + 2: the pseudo-cells' ranges in `slots`
        std::uint32_t* count{nullptr};  // 2 ncell + 2: their task counts
        std::uint32_t* offset{nullptr}; // 2 ncell + 2: their first tasks (last = all tasks)
        uint2* tasks{nullptr};          // 2 task_cap
    };
    WallSplit split{};

    std::uint32_t* cell_start{nullptr}; // ncell + 1
    std::uint8_t* wet{nullptr};         // 4 ncell: the cells holding a particle that is not a wall,
                                        // the near-wet cells, the wet rows, scratch
    std::uint32_t* task_count{nullptr}; // ncell + 1
    std::uint32_t* task_offset{nullptr}; // ncell + 1 (last = number of tasks)
    // strips (grid of reach > 1), instead of task_count / task_offset and the split's per-cell
    // arrays: [0] the strips of all slots; [1] the wall strips (the first other strip); [2] all
    // strips of the split
    std::uint32_t* strip_counts{nullptr};
    std::uint32_t* task_cursor{nullptr}; // StepperOptions::dynamic_tasks: the passes' task counter
    uint2* tasks{nullptr};
    std::size_t task_cap{0};
    DeviceCheck* d_check{nullptr}; // [2]
    double* d_dt{nullptr};
    unsigned long long* d_stats{nullptr};

    // grid
    CellGridView grid{};
    std::uint32_t ncell{0};
    int cellbits{1}; // bits of a cell index: the sort's key width
    bool grid_valid{false};
    bool wet_fresh{false}; // `wet` holds the wall stage's flags of the current grid

    // pinned host memory
    void* stage_buf[2]{};
    std::size_t stage_bytes{0};
    cudaEvent_t stage_ev[2]{};
    DeviceCheck* h_check{nullptr}; // [2]
    double* h_dt{nullptr};

    // timing
    struct Mark {
        int stage;
        cudaEvent_t a, b;
    };
    std::vector<cudaEvent_t> events;
    std::size_t event_next{0};
    std::vector<Mark> marks;
    StageTimes times;
    bool capturing{false};

    // graph
    cudaGraphExec_t graph_exec{nullptr};
    bool graph_warm{false};

    // ghosts (several ranks): slots [0, n) hold n_owned owned particles and n - n_owned ghosts
    std::size_t n_owned{0};
    std::vector<void*> ghost_allocations;
    std::size_t ghost_bytes{0};
    std::uint32_t* home{nullptr};  // cap: host slot of each device slot (reordered with the fields)
    std::uint32_t* home_tmp{nullptr};
    std::uint32_t* where{nullptr}; // cap: device slot of each host slot
    std::uint32_t *send_slot{nullptr}, *send_base{nullptr}, *send_cnt{nullptr};
    std::uint8_t* send_shift{nullptr};
    HaloShifts shifts{};
    std::size_t self_send{0}, self_recv{0}, self_count{0}; // this rank's own periodic images
    std::uint32_t *recv_base{nullptr}, *recv_cnt{nullptr};
    std::size_t n_send{0};
    real *d_send{nullptr}, *d_recv{nullptr};       // the widest refresh's reals per entry
    real *h_send{nullptr}, *h_recv{nullptr};       // pinned
    GhostExchange exchange;
    bool halo{false}; // uploaded with a ghost plan: every step refreshes the ghosts
    std::size_t halo_width{0}; // reals per entry the halo buffers hold

    Impl(const Config& c, const FluidParams& f, StepperOptions o) : cfg(c), fp(f), opt(o) {
        if (opt.device >= 0) {
            // ranks of a node share its GPUs round-robin (several ranks on one GPU)
            int count = 0;
            AMALGAM_CUDA_CHECK(cudaGetDeviceCount(&count));
            AMALGAM_CUDA_CHECK(cudaSetDevice(opt.device % std::max(count, 1)));
        }
        if (opt.queue_drain < kQueueDrainMin || opt.queue_drain > kQueueDrainMax)
            throw std::invalid_argument("StepperOptions::queue_drain = " + std::to_string(opt.queue_drain) +
                                        ": expected " + std::to_string(kQueueDrainMin) + " to " +
                                        std::to_string(kQueueDrainMax));
        if (opt.solid_split != 1 && opt.solid_split != 2 && opt.solid_split != 4 && opt.solid_split != kSolidSplitMax)
            throw std::invalid_argument("StepperOptions::solid_split = " + std::to_string(opt.solid_split) +
                                        ": expected 1 (off), 2, 4 or " + std::to_string(kSolidSplitMax));
        if (opt.cell_reach < 1 || opt.cell_reach > 3)
            throw std::invalid_argument("StepperOptions::cell_reach = " + std::to_string(opt.cell_reach) +
                                        ": expected 1, 2 or 3");
        nk = opt.fast_math ? neighborKernelsFast() : neighborKernelsPrecise();
        if (opt.use_graph) opt.time_stages = false;
        continuity = cfg.sph.density == DensityMethod::Continuity;
        solids = configHasSolids(cfg);
        if (solids && opt.cell_reach != 1)
            throw std::invalid_argument("StepperOptions::cell_reach = " + std::to_string(opt.cell_reach) +
                                        ": a deck with solids runs on cells of the support (1)");
        if (solids) {
            // the constants the CPU's SolidStages use (Simulation builds them the same way)
            sp = makeSolidStageParams(cfg, fp.kernel);
            sk = opt.fast_math ? solidKernelsFast() : solidKernelsPrecise();
        }
        const real dx = cfg.sph.dx;
        wall_volume = cfg.domain.dim == 2 ? dx * dx : dx * dx * dx;
        w0 = fp.kernel.W(0);
        // Simulation's CellList grid, or one cell_reach times finer on each axis
        CellList cl;
        cl.setGeometry(cfg.domain.dim, cfg.domain.lower, cfg.domain.upper, fp.kernel.support() / opt.cell_reach,
                       opt.grid_margin > 0 ? opt.grid_margin : fp.kernel.support(), opt.cell_reach);
        grid = cl.view();
        if (cl.numCells() >= 0xffffffffull) throw std::runtime_error("CUDA stepper: too many cells for 32-bit ranges");
        ncell = static_cast<std::uint32_t>(cl.numCells());
        cellbits = std::max(1, bitWidth(ncell - 1));
        AMALGAM_CUDA_CHECK(cudaStreamCreateWithFlags(&stream, cudaStreamNonBlocking));
        AMALGAM_CUDA_CHECK(cudaEventCreateWithFlags(&stage_ev[0], cudaEventDisableTiming));
        AMALGAM_CUDA_CHECK(cudaEventCreateWithFlags(&stage_ev[1], cudaEventDisableTiming));
        AMALGAM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&h_check), 2 * sizeof(DeviceCheck)));
        AMALGAM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&h_dt), sizeof(double)));
        // grid-sized and fixed-size device storage
        cell_start = alloc<std::uint32_t>(std::size_t(ncell) + 1);
        if (strips()) {
            strip_counts = alloc<std::uint32_t>(3);
        } else {
            task_count = alloc<std::uint32_t>(std::size_t(ncell) + 1);
            task_offset = alloc<std::uint32_t>(std::size_t(ncell) + 1);
        }
        if (opt.dynamic_tasks) task_cursor = alloc<std::uint32_t>(1);
        d_check = alloc<DeviceCheck>(2);
        d_dt = alloc<double>(1);
        d_stats = alloc<unsigned long long>(3);
        wet = alloc<std::uint8_t>(4 * std::size_t(ncell)); // wet, near-wet cells, wet rows, scratch
        grid.cell_start = cell_start;
        grid.cell_end = cell_start + 1;
        // what freeParticleStorage keeps: these grid-sized and fixed-size buffers (their count
        // depends on the options, e.g. the task counter of dynamic_tasks)
        fixed_allocations = allocations.size();
        fixed_bytes = allocated;
    }

    ~Impl() {
        if (graph_exec) cudaGraphExecDestroy(graph_exec);
        if (stream) cudaStreamSynchronize(stream);
        freeGhostStorage();
        for (void* p : allocations) cudaFree(p);
        for (void* p : stage_buf)
            if (p) cudaFreeHost(p);
        if (h_check) cudaFreeHost(h_check);
        if (h_dt) cudaFreeHost(h_dt);
        for (cudaEvent_t e : events) cudaEventDestroy(e);
        for (cudaEvent_t e : stage_ev)
            if (e) cudaEventDestroy(e);
        if (stream) cudaStreamDestroy(stream);
    }

    template <class T>
    T* alloc(std::size_t count) {
        void* p = nullptr;
        const std::size_t bytes = std::max<std::size_t>(count, 1) * sizeof(T);
        AMALGAM_CUDA_CHECK(cudaMalloc(&p, bytes));
        allocations.push_back(p);
        allocated += bytes;
        return static_cast<T*>(p);
    }

    template <class T>
    T* ghostAlloc(std::size_t count) {
        void* p = nullptr;
        const std::size_t bytes = std::max<std::size_t>(count, 1) * sizeof(T);
        AMALGAM_CUDA_CHECK(cudaMalloc(&p, bytes));
        ghost_allocations.push_back(p);
        ghost_bytes += bytes;
        return static_cast<T*>(p);
    }
    void freeGhostStorage() {
        for (void* p : ghost_allocations) cudaFree(p);
        ghost_allocations.clear();
        if (h_send) cudaFreeHost(h_send);
        if (h_recv) cudaFreeHost(h_recv);
        h_send = h_recv = nullptr;
        ghost_bytes = 0;
        home = home_tmp = where = send_slot = send_base = send_cnt = recv_base = recv_cnt = nullptr;
        send_shift = nullptr;
        self_count = 0;
        d_send = d_recv = nullptr;
        n_send = 0;
    }

    void freeParticleStorage() {
        // keep the grid-sized and fixed-size buffers (the constructor's allocations)
        AMALGAM_CUDA_CHECK(cudaStreamSynchronize(stream));
        for (std::size_t k = fixed_allocations; k < allocations.size(); ++k) AMALGAM_CUDA_CHECK(cudaFree(allocations[k]));
        allocations.resize(fixed_allocations);
        allocated = fixed_bytes;
    }

    void allocate(std::size_t count) {
        invalidateGraph();
        if (cap > 0) freeParticleStorage();
        cap = count;
        // the buffers that hold (or, swapped in by a reorder, become) positions carry kScanPad
        // entries past the capacity: the row scans of the finer grids read a group of
        // candidates from one base. That is every buffer of a fluid deck's reorder: the real
        // fields, their scratch, and the integer fields too, whose scratch (the idle sort
        // buffers) a paired gather hands to a real field. (A solid deck runs on cells of the
        // support, whose scans read no slot past a row; its solid fields are not padded.)
        const std::size_t padded = cap + kScanPad;
        for (int f = 0; f < kRealFields; ++f) rf[f] = alloc<real>(padded);
        id = alloc<std::int64_t>(padded);
        kind = alloc<std::int32_t>(padded);
        material = alloc<std::int32_t>(padded);
        vhx = alloc<real>(padded);
        vhy = alloc<real>(padded);
        vhz = alloc<real>(padded);
        rhoh = alloc<real>(padded);
        tmp_real = alloc<real>(padded);
        gather_tmp = opt.fused_gather_max > 0 && cap <= opt.fused_gather_max
                         ? alloc<unsigned char>(std::size_t(kGatherChunk) * cap * sizeof(std::uint64_t))
                         : nullptr;
        keys[0] = alloc<std::uint64_t>(padded);
        keys[1] = alloc<std::uint64_t>(padded);
        vals[0] = alloc<std::uint32_t>(padded);
        vals[1] = alloc<std::uint32_t>(padded);
        // at most one partial task per non-empty cell, plus the full ones (strips: one partial
        // task per list)
        task_cap = (cap + 31) / 32 + (strips() ? 2 : std::min<std::size_t>(cap, ncell));
        tasks = alloc<uint2>(task_cap);
        // CUB temporary storage: the larger of the sort's and the scan's
        std::size_t sort_bytes = 0, scan_bytes = 0;
        cub::DoubleBuffer<std::uint32_t> dk(static_cast<std::uint32_t*>(keys[0]), static_cast<std::uint32_t*>(keys[1]));
        cub::DoubleBuffer<std::uint32_t> dv(static_cast<std::uint32_t*>(vals[0]), static_cast<std::uint32_t*>(vals[1]));
        AMALGAM_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(nullptr, sort_bytes, dk, dv, static_cast<int>(cap), 0, 32,
                                                           stream));
        if (!strips())
            AMALGAM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, scan_bytes, task_count, task_offset,
                                                             static_cast<int>(ncell + 1), stream));
        cub_bytes = std::max(sort_bytes, scan_bytes);
        split = WallSplit{};
        if (usesKindTasks()) {
            const std::size_t cells2 = 2 * std::size_t(ncell) + 2;
            split.flag = alloc<std::uint32_t>(cap + 1);
            split.pre = alloc<std::uint32_t>(cap + 1);
            split.slots = alloc<std::uint32_t>(cap);
            split.tasks = alloc<uint2>(2 * task_cap);
            std::size_t flag_bytes = 0, count_bytes = 0;
            AMALGAM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, flag_bytes, split.flag, split.pre,
                                                             static_cast<int>(cap + 1), stream));
            if (!strips()) { // strips cut the two lists without per-cell ranges
                split.start = alloc<std::uint32_t>(cells2);
                split.count = alloc<std::uint32_t>(cells2);
                split.offset = alloc<std::uint32_t>(cells2);
                AMALGAM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(nullptr, count_bytes, split.count, split.offset,
                                                                 static_cast<int>(cells2), stream));
            }
            cub_bytes = std::max({cub_bytes, flag_bytes, count_bytes});
        }
        cub_temp = alloc<unsigned char>(cub_bytes);
        packed = PackedFluid{};
        if (usesPacked()) packed = PackedFluid{alloc<Real4>(padded), alloc<Real4>(padded), alloc<PackedAux>(padded)};
        if (solids) {
            for (real*& f : sf) f = alloc<real>(cap);
            yielded = alloc<std::int32_t>(cap);
            for (real*& f : sh) f = alloc<real>(cap);
            lam = alloc<real>(cap);
            yh = alloc<std::int32_t>(cap);
        }
        grid_valid = false;
        wet_fresh = false;
    }

    void ensureStaging(std::size_t bytes) {
        if (bytes <= stage_bytes) return;
        AMALGAM_CUDA_CHECK(cudaStreamSynchronize(stream));
        for (void*& p : stage_buf) {
            if (p) AMALGAM_CUDA_CHECK(cudaFreeHost(p));
            AMALGAM_CUDA_CHECK(cudaMallocHost(&p, bytes));
        }
        stage_bytes = bytes;
    }

    // ---------------------------------------------------------------- views
    FluidView view() const {
        return FluidView{rf[fX],   rf[fY],   rf[fZ], rf[fVX],
                         rf[fVY],  rf[fVZ],  rf[fRHO], rf[fP],
                         rf[fM],   static_cast<const std::int32_t*>(kind), static_cast<const std::int32_t*>(material),
                         rf[fWVX], rf[fWVY], rf[fWVZ]};
    }
    IntegratorView integrator() const {
        return IntegratorView{rf[fX],  rf[fY],    rf[fZ], rf[fVX], rf[fVY], rf[fVZ],
                              rf[fAX], rf[fAY],   rf[fAZ], rf[fDRHO], rf[fRHO], rf[fP],
                              static_cast<const std::int32_t*>(kind), static_cast<const std::int32_t*>(material),
                              vhx,     vhy,       vhz,    rhoh};
    }
    CheckView checkView() const {
        CheckView c{rf[fX], rf[fY], rf[fZ], rf[fVX], rf[fVY], rf[fVZ], rf[fRHO], rf[fAX], rf[fAY], rf[fAZ], rf[fP],
                    static_cast<const std::int32_t*>(kind), static_cast<const std::int32_t*>(material),
                    static_cast<const std::int64_t*>(id), cfg.domain.lower, cfg.domain.upper,
                    cfg.checks.max_density_deviation, cfg.domain.dim,
                    {cfg.domain.periodic[0], cfg.domain.periodic[1], cfg.domain.periodic[2]}, halo ? home : nullptr,
                    static_cast<std::uint32_t>(n_owned), {}, {}};
        for (int q = 0; q < 6; ++q) c.s[q] = solids ? sf[sS + q] : nullptr;
        for (int m = 0; m < kMaxMaterials; ++m) c.cracks[m] = solids && sp.is_solid[m] && sp.mat[m].tension_cracking;
        return c;
    }
    static solid::SymField symField(real* const* c) { return solid::SymField{{c[0], c[1], c[2], c[3], c[4], c[5]}}; }
    //! What the solid stage bodies read and write (solid decks only).
    SolidStageView solidView() const {
        return SolidStageView{view(),
                              SolidView{symField(sf + sS), symField(sf + sDS), symField(sf + sR), symField(sf + sB),
                                        sf[sEPS], static_cast<std::int32_t*>(yielded)},
                              SolidScratchView{symField(sh), lam, static_cast<std::int32_t*>(yh)},
                              rf[fP],
                              rf[fAX],
                              rf[fAY],
                              rf[fAZ],
                              rf[fDRHO],
                              vhx,
                              vhy,
                              vhz};
    }
    //! The packed copies exist only where the fluid force pass reads them.
    bool usesPacked() const { return opt.loop == LoopMode::CellTasksPacked && !solids; }
    bool usesLeanPairs() const { return opt.lean_pairs && usesPacked() && opt.cell_reach > 1 && leanPairsApply(fp); }
    //! The solid neighbour passes run per particle or over cell tasks (not queued).
    LoopMode solidLoop() const { return opt.loop == LoopMode::PerParticle ? LoopMode::PerParticle : LoopMode::CellTasks; }
    TaskList taskList() const { return TaskList{tasks, strips() ? strip_counts : task_offset + ncell}; }
    bool usesKindTasks() const { return opt.kind_tasks && opt.loop != LoopMode::PerParticle; }
    //! Tasks are strips of consecutive slots, not cells (a grid of reach > 1).
    bool strips() const { return opt.cell_reach > 1 && opt.loop != LoopMode::PerParticle; }
    //! The wall pass's tasks: the wall slots' where usesKindTasks(), else all slots.
    TaskList wallTaskList() const {
        if (!usesKindTasks()) return taskList();
        return TaskList{split.tasks, strips() ? strip_counts + 1 : split.offset + ncell, split.slots};
    }
    //! The density and force passes' tasks (a solid deck's fused force pass): every slot but the
    //! walls' where usesKindTasks(), else all slots.
    TaskList otherTaskList() const {
        if (!usesKindTasks()) return taskList();
        if (strips()) return TaskList{split.tasks, strip_counts + 2, split.slots, strip_counts + 1};
        return TaskList{split.tasks, split.offset + 2 * std::size_t(ncell) + 1, split.slots, split.offset + ncell + 1};
    }
    //! T as a pass launches it: with the task counter, cleared on the stream, where
    //! StepperOptions::dynamic_tasks (one counter serves every pass: they run in stream order).
    TaskList launched(TaskList T) {
        if (!opt.dynamic_tasks || opt.loop == LoopMode::PerParticle) return T;
        AMALGAM_CUDA_CHECK(cudaMemsetAsync(task_cursor, 0, sizeof(std::uint32_t), stream));
        T.cursor = task_cursor;
        return T;
    }
    std::uint32_t n32() const { return static_cast<std::uint32_t>(n); }

    // ---------------------------------------------------------------- timing
    bool timing() const { return opt.time_stages && !capturing; }
    cudaEvent_t nextEvent() {
        if (event_next == events.size()) {
            cudaEvent_t e;
            AMALGAM_CUDA_CHECK(cudaEventCreate(&e));
            events.push_back(e);
        }
        return events[event_next++];
    }
    struct Scope {
        Impl& s;
        bool on;
        Scope(Impl& self, int stage) : s(self), on(self.timing()) {
            if (!on) return;
            Mark m{stage, s.nextEvent(), s.nextEvent()};
            AMALGAM_CUDA_CHECK(cudaEventRecord(m.a, s.stream));
            s.marks.push_back(m);
        }
        ~Scope() {
            if (on) cudaEventRecord(s.marks.back().b, s.stream);
        }
    };
    // Call after a synchronisation.
    void collectTimes() {
        for (const Mark& m : marks) {
            float ms = 0;
            AMALGAM_CUDA_CHECK(cudaEventElapsedTime(&ms, m.a, m.b));
            double* slot[] = {&times.keys,          &times.sort,          &times.ranges,        &times.reorder,
                              &times.density,       &times.eos,           &times.walls,         &times.forces,
                              &times.kick_drift,    &times.final_kick,    &times.checks,        &times.copies,
                              &times.halo,          &times.solid_predict, &times.solid_correction,
                              &times.solid_correct};
            *slot[m.stage] += ms;
        }
        marks.clear();
        event_next = 0;
    }

    void requireGrid(const char* what) const {
        if (!grid_valid)
            throw std::logic_error(std::string("CudaFluidStepper::") + what + ": call rebuildNeighbors() first");
    }
    void requireSolids(const char* what) const {
        if (!solids)
            throw std::logic_error(std::string("CudaFluidStepper::") + what + ": the deck has no solid material");
    }

    // ---------------------------------------------------------------- stages (enqueue only)
    // a field takes the gathered copy in its scratch: the buffers swap, or (a CUDA graph keeps
    // the pointers it captured) the copy goes back into the field
    template <class T>
    void adoptGathered(T*& field, T*& scratch) {
        if (opt.use_graph) AMALGAM_CUDA_CHECK(cudaMemcpyAsync(field, scratch, n * sizeof(T), cudaMemcpyDeviceToDevice, stream));
        else std::swap(field, scratch);
    }
    template <class T>
    void reorderField(T*& field, T*& scratch, const std::uint32_t* perm) {
        gatherKernel<T><<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), perm, field, scratch);
        AMALGAM_CUDA_LAUNCHED("gather");
        adoptGathered(field, scratch);
    }
    // reorderField of two fields in one launch
    template <class T>
    void reorderPair(T*& a, T*& sa, T*& b, T*& sb, const std::uint32_t* perm) {
        gatherPairKernel<T><<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), perm, a, sa, b, sb);
        AMALGAM_CUDA_LAUNCHED("gather pair");
        adoptGathered(a, sa);
        adoptGathered(b, sb);
    }
    template <class T>
    void reorderVoid(void*& field, void*& scratch, const std::uint32_t* perm) {
        T* f = static_cast<T*>(field);
        T* s = static_cast<T*>(scratch);
        reorderField(f, s, perm);
        field = f;
        scratch = s;
    }

    //! Gathers fields into the sorted order. Small scenes (a chunk scratch exists) take
    //! kGatherChunk fields per launch, then copy them back with one more launch: two
    //! launches per chunk instead of one or two per field, for the launch-bound rebuild.
    //! Larger ones gather each field into its scratch, the real fields two per launch (the
    //! second into the integer scratch of real's width), the others one (reorderField).
    struct FieldReorder {
        Impl& s;
        const std::uint32_t* perm;
        void*& tmp64; // scratch of the 8-byte fields (per-field path): integers, and in double a pair's second real
        void*& tmp32; // scratch of the 4-byte fields (per-field path): integers, and in single a pair's second real
        GatherChunk chunk{};
        real** pending{nullptr}; // per-field path: a real field waiting for a second one
        void add(void* field, bool wide) {
            const std::size_t slice = s.cap * sizeof(std::uint64_t);
            chunk.field[chunk.count] = field;
            chunk.tmp[chunk.count] = s.gather_tmp + std::size_t(chunk.count) * slice;
            chunk.wide[chunk.count] = wide ? 1 : 0;
            if (++chunk.count == kGatherChunk) flush();
        }
        void real_(real*& f) {
            if (s.gather_tmp) {
                add(f, sizeof(real) == 8);
            } else if (!pending) {
                pending = &f;
            } else {
                void*& wide = sizeof(real) == 8 ? tmp64 : tmp32;
                real* second = static_cast<real*>(wide);
                s.reorderPair(*pending, s.tmp_real, f, second, perm);
                wide = second;
                pending = nullptr;
            }
        }
        template <class T>
        void int_(void*& f) {
            static_assert(sizeof(T) == 4 || sizeof(T) == 8, "4- or 8-byte integers");
            if (s.gather_tmp) add(f, sizeof(T) == 8);
            else s.reorderVoid<T>(f, sizeof(T) == 8 ? tmp64 : tmp32, perm);
        }
        void u32(std::uint32_t*& f, std::uint32_t*& scratch) {
            if (s.gather_tmp) add(f, false);
            else s.reorderField(f, scratch, perm);
        }
        void flush() {
            if (pending) {
                s.reorderField(*pending, s.tmp_real, perm);
                pending = nullptr;
            }
            if (chunk.count == 0) return;
            gatherChunkKernel<<<gridFor(s.n, kBlock), kBlock, 0, s.stream>>>(s.n32(), perm, chunk);
            AMALGAM_CUDA_LAUNCHED("gather chunk");
            copyBackChunkKernel<<<gridFor(s.n, kBlock), kBlock, 0, s.stream>>>(s.n32(), chunk);
            AMALGAM_CUDA_LAUNCHED("copy back chunk");
            chunk.count = 0;
        }
    };

    // ids_of: a check whose offenders' ids the keys kernel reads (keysKernel)
    void rebuild(bool in_step, DeviceCheck* ids_of = nullptr) {
        if (n == 0) {
            AMALGAM_CUDA_CHECK(cudaMemsetAsync(cell_start, 0, (std::size_t(ncell) + 1) * sizeof(std::uint32_t), stream));
            if (strips()) {
                AMALGAM_CUDA_CHECK(cudaMemsetAsync(strip_counts, 0, 3 * sizeof(std::uint32_t), stream));
                grid_valid = true;
                wet_fresh = false;
                return;
            }
            AMALGAM_CUDA_CHECK(cudaMemsetAsync(task_offset, 0, (std::size_t(ncell) + 1) * sizeof(std::uint32_t), stream));
            if (usesKindTasks())
                AMALGAM_CUDA_CHECK(cudaMemsetAsync(split.offset, 0, (2 * std::size_t(ncell) + 2) * sizeof(std::uint32_t),
                                                   stream));
            grid_valid = true;
            wet_fresh = false;
            return;
        }
        {
            Scope t(*this, kKeys);
            keysKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(grid, n32(), rf[fX], rf[fY], rf[fZ],
                                                                  static_cast<const std::int64_t*>(id),
                                                                  static_cast<std::uint32_t*>(keys[0]),
                                                                  static_cast<std::uint32_t*>(vals[0]), ids_of);
            AMALGAM_CUDA_LAUNCHED("keys");
        }
        {
            Scope t(*this, kSort);
            // by cell only (cellbits bits); cellIdOrderKernel below orders each cell by id
            cub::DoubleBuffer<std::uint32_t> dk(static_cast<std::uint32_t*>(keys[0]),
                                                static_cast<std::uint32_t*>(keys[1]));
            cub::DoubleBuffer<std::uint32_t> dv(static_cast<std::uint32_t*>(vals[0]),
                                                static_cast<std::uint32_t*>(vals[1]));
            std::size_t bytes = cub_bytes;
            AMALGAM_CUDA_CHECK(cub::DeviceRadixSort::SortPairs(cub_temp, bytes, dk, dv, static_cast<int>(n), 0,
                                                               cellbits, stream));
            key_sel = dk.selector;
            val_sel = dv.selector;
        }
        const auto* sorted_keys = static_cast<const std::uint32_t*>(keys[key_sel]);
        auto* perm = static_cast<std::uint32_t*>(vals[val_sel]);
        {
            Scope t(*this, kRanges);
            cellStartInteriorKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), sorted_keys, cell_start);
            AMALGAM_CUDA_LAUNCHED("cell start");
            cellStartEndsKernel<<<gridFor(std::size_t(ncell) + 1, kBlock), kBlock, 0, stream>>>(n32(), ncell,
                                                                                               sorted_keys, cell_start);
            AMALGAM_CUDA_LAUNCHED("cell ends");
        }
        {
            Scope t(*this, kSort);
            cellIdOrderKernel<<<gridFor(ncell, kBlock), kBlock, 0, stream>>>(
                ncell, cell_start, static_cast<const std::int64_t*>(id), perm);
            AMALGAM_CUDA_LAUNCHED("cell id order");
        }
        {
            Scope t(*this, kReorder);
            // scratch: the alternate key buffer (8 bytes a slot) and value buffer (4 bytes)
            void*& tmp64 = keys[key_sel ^ 1];
            void*& tmp32 = vals[val_sel ^ 1];
            FieldReorder r{*this, perm, tmp64, tmp32};
            const int fields_in_step[] = {fX, fY, fZ, fVX, fVY, fVZ, fRHO, fM, fWVX, fWVY, fWVZ};
            if (in_step) {
                // a, drho and p are recomputed for every particle before they are read
                for (int f : fields_in_step) r.real_(rf[f]);
            } else {
                for (int f = 0; f < kRealFields; ++f) r.real_(rf[f]);
            }
            // the half-step velocity and density: a rebuild between kickDrift and finalKick
            // (the step's, or a caller's) keeps them with their particles
            r.real_(vhx);
            r.real_(vhy);
            r.real_(vhz);
            r.real_(rhoh);
            r.int_<std::int64_t>(id);
            r.int_<std::int32_t>(kind);
            r.int_<std::int32_t>(material);
            if (solids) {
                // in a step B is recomputed for every particle (correction) before it is read,
                // and the scratch is written (predict, forces) before it is read (correct)
                for (int f = 0; f < kSolidRealFields; ++f)
                    if (!in_step || f < sB || f >= sB + 6) r.real_(sf[f]);
                r.int_<std::int32_t>(yielded);
                if (!in_step) {
                    for (real*& f : sh) r.real_(f);
                    r.real_(lam);
                    r.int_<std::int32_t>(yh);
                }
            }
            if (halo) r.u32(home, home_tmp);
            r.flush();
            if (halo) {
                whereKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), home, where);
                AMALGAM_CUDA_LAUNCHED("where");
            }
        }
        if (strips()) {
            Scope t(*this, kRanges);
            stripTasksKernel<<<gridFor(n / 32 + 2, kBlock), kBlock, 0, stream>>>(n32(), nullptr, tasks, strip_counts,
                                                                               nullptr);
            AMALGAM_CUDA_LAUNCHED("strip tasks");
            if (usesKindTasks()) buildWallSplit();
        } else if (opt.loop != LoopMode::PerParticle) {
            Scope t(*this, kRanges);
            taskCountKernel<<<gridFor(std::size_t(ncell) + 1, kBlock), kBlock, 0, stream>>>(ncell, cell_start,
                                                                                             task_count);
            AMALGAM_CUDA_LAUNCHED("task count");
            std::size_t bytes = cub_bytes;
            AMALGAM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(cub_temp, bytes, task_count, task_offset,
                                                             static_cast<int>(ncell + 1), stream));
            taskFillKernel<<<gridFor(ncell, kBlock), kBlock, 0, stream>>>(ncell, cell_start, task_offset, tasks);
            AMALGAM_CUDA_LAUNCHED("task fill");
            if (usesKindTasks()) buildWallSplit();
        }
        grid_valid = true;
        wet_fresh = false;
    }

    //! The wall / other split of the current sort and its tasks (WallSplit).
    void buildWallSplit() {
        const auto* kd = static_cast<const std::int32_t*>(kind);
        const std::uint32_t cells = 2 * ncell + 1; // pseudo-cells
        wallFlagKernel<<<gridFor(n + 1, kBlock), kBlock, 0, stream>>>(n32(), kd, split.flag);
        AMALGAM_CUDA_LAUNCHED("wall flags");
        std::size_t bytes = cub_bytes;
        AMALGAM_CUDA_CHECK(
            cub::DeviceScan::ExclusiveSum(cub_temp, bytes, split.flag, split.pre, static_cast<int>(n + 1), stream));
        wallSplitScatterKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), kd, split.pre, split.slots);
        AMALGAM_CUDA_LAUNCHED("wall split slots");
        if (strips()) {
            // the wall strips, then the others'
            stripTasksKernel<<<gridFor(n / 32 + 3, kBlock), kBlock, 0, stream>>>(n32(), split.pre + n, split.tasks,
                                                                               strip_counts + 1, strip_counts + 2);
            AMALGAM_CUDA_LAUNCHED("wall split strips");
            return;
        }
        wallSplitStartKernel<<<gridFor(std::size_t(ncell) + 1, kBlock), kBlock, 0, stream>>>(n32(), ncell, cell_start,
                                                                                            split.pre, split.start);
        AMALGAM_CUDA_LAUNCHED("wall split ranges");
        taskCountKernel<<<gridFor(std::size_t(cells) + 1, kBlock), kBlock, 0, stream>>>(cells, split.start, split.count);
        AMALGAM_CUDA_LAUNCHED("wall split task count");
        bytes = cub_bytes;
        AMALGAM_CUDA_CHECK(cub::DeviceScan::ExclusiveSum(cub_temp, bytes, split.count, split.offset,
                                                         static_cast<int>(cells + 1), stream));
        taskFillKernel<<<gridFor(cells, kBlock), kBlock, 0, stream>>>(cells, split.start, split.offset, split.tasks);
        AMALGAM_CUDA_LAUNCHED("wall split task fill");
    }

    void density() {
        requireGrid("computeDensitySummation");
        Scope t(*this, kDensity);
        nk.density(fp, view(), grid, n32(), w0, rf[fRHO], opt.loop, launched(otherTaskList()), stream);
    }

    void walls() {
        requireGrid("computeWalls");
        if (n == 0) return;
        {
            Scope t(*this, kEos);
            eosKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(fp, n32(), static_cast<const std::int32_t*>(kind),
                                                                 static_cast<const std::int32_t*>(material), rf[fRHO],
                                                                 rf[fP]);
            AMALGAM_CUDA_LAUNCHED("eos");
        }
        Scope t(*this, kWalls);
        std::uint8_t* const near = wet + ncell;
        std::uint8_t* const rows = near + ncell;
        WallOut out{rf[fP],      rf[fRHO],    rf[fM],      rf[fWVX],
                    rf[fWVY],    rf[fWVZ],    wall_volume, near,
                    grid.reach > 1 ? rows : nullptr};
        out.queue_drain = opt.queued_walls ? opt.queue_drain : 0u;
        nk.wetCells(grid, static_cast<const std::int32_t*>(kind), ncell, wet, near, rows, rows + ncell, stream);
        wet_fresh = true;
        nk.walls(fp, view(), grid, n32(), out, opt.loop, launched(wallTaskList()), stream);
    }

    // ---- solid stages (solid_kernels.cuh), in the order of Simulation::step()
    void solidPredict(const double* dt_dev, double dt, bool half_step) {
        requireSolids("computeSolidPredict");
        requireGrid("computeSolidPredict");
        Scope t(*this, kSolidPredict);
        sk.predict(sp, fp, solidView(), n32(), half_step ? rhoh : nullptr, dt_dev, dt, stream);
    }
    void solidCorrection() {
        requireSolids("computeSolidCorrection");
        requireGrid("computeSolidCorrection");
        Scope t(*this, kSolidCorrection);
        // the wall stage's wet cells of this grid let dry walls skip their wall-stress sum (a
        // correction run alone, without the walls since the rebuild, sums every wall)
        SolidStageView A = solidView();
        A.wet = wet_fresh ? wet : nullptr;
        sk.correction(sp, fp, A, grid, n32(), solidLoop(), opt.solid_split, launched(taskList()), stream);
    }
    void solidForces(const double* dt_dev, double dt) {
        requireSolids("computeSolidForces");
        requireGrid("computeSolidForces");
        Scope t(*this, kForces);
        if (usesKindTasks() && n > 0) {
            // the walls' outputs of solidForceBody (it skips them): zero a, drho and multiplier
            for (real* f : {rf[fAX], rf[fAY], rf[fAZ], rf[fDRHO], lam})
                AMALGAM_CUDA_CHECK(cudaMemsetAsync(f, 0, n * sizeof(real), stream));
        }
        // solid_split > 1 runs in the CellTasks mode and overrides queued_solid
        const LoopMode mode = opt.queued_solid && opt.solid_split == 1 && solidLoop() == LoopMode::CellTasks
                                  ? LoopMode::CellTasksQueued
                                  : solidLoop();
        sk.forces(sp, fp, solidView(), grid, n32(), continuity, dt_dev, dt, mode, opt.queue_drain, opt.solid_split,
                  launched(otherTaskList()), stream);
    }
    void solidCorrect(const double* dt_dev, double dt) {
        requireSolids("computeSolidCorrect");
        Scope t(*this, kSolidCorrect);
        sk.correct(sp, fp, solidView(), n32(), dt_dev, dt, stream);
    }

    // Simulation::computeForces: with solids the correction pass, then the fused pass.
    void forces(const double* dt_dev, double dt) {
        requireGrid("computeForces");
        if (solids) {
            solidCorrection();
            solidForces(dt_dev, dt);
            return;
        }
        Scope t(*this, kForces);
        const ForceOut out{rf[fAX],   rf[fAY],          rf[fAZ],        rf[fDRHO], cfg.domain.dim,
                           continuity, opt.queue_drain, usesLeanPairs()};
        if (usesPacked()) nk.pack(fp, view(), n32(), packed, stream);
        if (usesKindTasks() && n > 0) {
            // the fluid tasks leave the other slots alone: they get the zeros of forceZero
            for (int f : {fAX, fAY, fAZ, fDRHO}) AMALGAM_CUDA_CHECK(cudaMemsetAsync(rf[f], 0, n * sizeof(real), stream));
        }
        nk.forces(fp, view(), grid, n32(), out, opt.loop, launched(otherTaskList()), packed, stream);
    }

    // check: the check of the state it leaves (fusedCheck), or null
    void kickDrift(const double* dt_dev, double dt, DeviceCheck* check = nullptr) {
        if (n == 0) return;
        Scope t(*this, kKick);
        auto kernel = check ? kickDriftKernel<true> : kickDriftKernel<false>;
        kernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(n32(), dt_dev, dt, continuity, integrator(), fp, checkView(),
                                                          check);
        AMALGAM_CUDA_LAUNCHED("kick-drift");
    }

    void finalKick(const double* dt_dev, double dt, DeviceCheck* check = nullptr) {
        if (n == 0) return;
        Scope t(*this, kFinal);
        auto kernel = check ? finalKickKernel<true> : finalKickKernel<false>;
        kernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(fp, n32(), dt_dev, dt, continuity, integrator(), checkView(),
                                                          check);
        AMALGAM_CUDA_LAUNCHED("final kick");
    }

    // A fluid deck's step checks its state in the kick kernels (the same result as checkInto
    // after them, without reading the fields again); a solid deck's check reads the stress,
    // and its second one follows the solid correction: checkInto.
    DeviceCheck* fusedCheck(int slot) const { return solids ? nullptr : d_check + slot; }
    // A step's check `slot` where it was not fused into the kick kernel before it.
    void completeCheck(int slot) {
        if (!fusedCheck(slot)) checkInto(slot);
    }

    void checkReset(int count) {
        checkResetKernel<<<1, 32, 0, stream>>>(d_check, count);
        AMALGAM_CUDA_LAUNCHED("check reset");
    }
    void checkInto(int slot) {
        if (n == 0) return;
        Scope t(*this, kChecks);
        checkKernel<<<gridFor(n, kBlock), kBlock, 0, stream>>>(fp, n32(), checkView(), d_check + slot);
        AMALGAM_CUDA_LAUNCHED("check");
    }
    // the ids of checks [first, count) (those the keys kernel did not read), and the copy
    void checkFinish(int first, int count) {
        checkFinishKernel<<<1, 32, 0, stream>>>(d_check, first, count, n32(), static_cast<const std::int64_t*>(id));
        AMALGAM_CUDA_LAUNCHED("check finish");
        Scope t(*this, kCopies);
        AMALGAM_CUDA_CHECK(
            cudaMemcpyAsync(h_check, d_check, count * sizeof(DeviceCheck), cudaMemcpyDeviceToHost, stream));
    }

    // The whole step, reading dt from d_dt (so a graph replays it with a new dt).
    void enqueueStep() {
        AMALGAM_CUDA_CHECK(cudaMemcpyAsync(d_dt, h_dt, sizeof(double), cudaMemcpyHostToDevice, stream));
        checkReset(2);
        kickDrift(d_dt, 0, fusedCheck(0));
        completeCheck(0);
        rebuild(true, d_check); // the ids of the check after the drift
        if (!continuity) density();
        // solids: s_half, predicted s* (return-mapped), p*, R* before the walls read p
        if (solids) solidPredict(d_dt, 0, true);
        walls();
        forces(d_dt, 0);
        finalKick(d_dt, 0, fusedCheck(1));
        if (solids) solidCorrect(d_dt, 0);
        completeCheck(1);
        checkFinish(1, 2);
    }

    HaloFields haloFields(unsigned groups) {
        HaloFields F{};
        const struct {
            unsigned group;
            int field;
        } table[] = {{kGroupPosition, fX},      {kGroupPosition, fY},      {kGroupPosition, fZ},
                     {kGroupVelocity, fVX},     {kGroupVelocity, fVY},     {kGroupVelocity, fVZ},
                     {kGroupDensity, fRHO},     {kGroupPressure, fP},      {kGroupMass, fM},
                     {kGroupWallVelocity, fWVX}, {kGroupWallVelocity, fWVY}, {kGroupWallVelocity, fWVZ}};
        F.pos = -1;
        for (const auto& t : table)
            if (groups & t.group) {
                if (t.field == fX) F.pos = F.count;
                F.f[F.count++] = rf[t.field];
            }
        // the solid's kGroupStress: s, R and B (the neighbour sums read all three)
        if (solids && (groups & kGroupStress))
            for (int base : {int(sS), int(sR), int(sB)})
                for (int q = 0; q < 6; ++q) F.f[F.count++] = sf[base + q];
        return F;
    }

    // Copies entries [0, count) of a halo buffer (nf reals each) between host and device,
    // except this rank's own periodic images [self_at, self_at + self_count): MPI never touches
    // them, they are copied device to device.
    void copyAroundSelf(real* dst, const real* src, std::size_t count, std::size_t self_at, std::size_t nf,
                        cudaMemcpyKind kind) {
        const std::size_t a = std::min(self_at, count), b = std::min(self_at + self_count, count);
        if (a > 0) AMALGAM_CUDA_CHECK(cudaMemcpyAsync(dst, src, a * nf * sizeof(real), kind, stream));
        if (count > b)
            AMALGAM_CUDA_CHECK(
                cudaMemcpyAsync(dst + b * nf, src + b * nf, (count - b) * nf * sizeof(real), kind, stream));
    }

    // One ghost refresh of `groups` (the real fields the next stage's neighbour sums read):
    // pack on the device, through pinned host memory (or device memory with a CUDA-aware
    // MPI) to the exchange, unpack into the ghost slots. Synchronises the stream.
    void refreshGhosts(unsigned groups) {
        if (!halo) return;
        const HaloFields F = haloFields(groups);
        const std::size_t nf = static_cast<std::size_t>(F.count);
        if (nf > halo_width) throw std::logic_error("CudaFluidStepper: a ghost refresh wider than its buffers");
        const std::size_t ng = n - n_owned;
        {
            Scope t(*this, kHalo);
            if (n_send > 0) {
                haloPackKernel<<<gridFor(n_send, kBlock), kBlock, 0, stream>>>(
                    static_cast<std::uint32_t>(n_send), send_slot, send_shift, send_base, send_cnt, where, F, shifts,
                    d_send);
                AMALGAM_CUDA_LAUNCHED("halo pack");
            }
            if (!opt.device_mpi) copyAroundSelf(h_send, d_send, n_send, self_send, nf, cudaMemcpyDeviceToHost);
        }
        AMALGAM_CUDA_CHECK(cudaStreamSynchronize(stream));
        if (opt.device_mpi) exchange(d_send, d_recv, nf * sizeof(real));
        else exchange(h_send, h_recv, nf * sizeof(real));
        Scope t(*this, kHalo);
        if (!opt.device_mpi) copyAroundSelf(d_recv, h_recv, ng, self_recv, nf, cudaMemcpyHostToDevice);
        // this rank's own periodic images: its send block is its receive block (same count,
        // same layout), copied on the device after the exchange, which leaves it alone
        if (self_count > 0)
            AMALGAM_CUDA_CHECK(cudaMemcpyAsync(d_recv + self_recv * nf, d_send + self_send * nf,
                                               self_count * nf * sizeof(real), cudaMemcpyDeviceToDevice, stream));
        if (ng > 0) {
            haloUnpackKernel<<<gridFor(ng, kBlock), kBlock, 0, stream>>>(
                static_cast<std::uint32_t>(ng), static_cast<std::uint32_t>(n_owned), recv_base, recv_cnt, where, F,
                d_recv);
            AMALGAM_CUDA_LAUNCHED("halo unpack");
        }
    }

    // enqueueStep with ghost refreshes between the stages (host synchronisations; no graph).
    void stepWithGhosts() {
        AMALGAM_CUDA_CHECK(cudaMemcpyAsync(d_dt, h_dt, sizeof(double), cudaMemcpyHostToDevice, stream));
        checkReset(2);
        kickDrift(d_dt, 0, fusedCheck(0));
        completeCheck(0);
        refreshGhosts(kGroupPosition | kGroupVelocity | kGroupDensity);
        rebuild(true, d_check); // the ids of the check after the drift
        neighbourStages(d_dt, true);
        finalKick(d_dt, 0, fusedCheck(1));
        if (solids) solidCorrect(d_dt, 0);
        completeCheck(1);
        checkFinish(1, 2);
    }

    // The stages between the rebuild and the final kick, with the ghost refreshes of the CPU
    // step (Simulation::step's refreshGhosts calls; no-ops on one rank): [density], solid
    // predict (s*, p*, R*), walls, solid correction (B, wall stress), forces.
    void neighbourStages(const double* dt_dev, bool half_step) {
        if (!continuity) {
            density();
            refreshGhosts(kGroupDensity);
        }
        if (solids) {
            solidPredict(dt_dev, 0, half_step);
            refreshGhosts(kGroupPressure | kGroupStress);
        }
        walls();
        refreshGhosts(kGroupPressure | kGroupDensity | kGroupMass | kGroupWallVelocity);
        if (solids) {
            solidCorrection();
            refreshGhosts(kGroupStress);
            solidForces(half_step ? dt_dev : nullptr, 0);
        } else {
            forces(nullptr, 0);
        }
    }

    void invalidateGraph() {
        if (graph_exec) {
            AMALGAM_CUDA_CHECK(cudaGraphExecDestroy(graph_exec));
            graph_exec = nullptr;
        }
        graph_warm = false;
    }

    void captureGraph() {
        cudaGraph_t g = nullptr;
        AMALGAM_CUDA_CHECK(cudaStreamBeginCapture(stream, cudaStreamCaptureModeThreadLocal));
        capturing = true;
        try {
            enqueueStep();
        } catch (...) {
            capturing = false;
            cudaStreamEndCapture(stream, &g);
            if (g) cudaGraphDestroy(g);
            throw;
        }
        capturing = false;
        AMALGAM_CUDA_CHECK(cudaStreamEndCapture(stream, &g));
        AMALGAM_CUDA_CHECK(cudaGraphInstantiate(&graph_exec, g, 0));
        AMALGAM_CUDA_CHECK(cudaGraphDestroy(g));
    }

    CheckResult toResult(const DeviceCheck& c) const {
        CheckResult r;
        for (int q = 0; q < 3; ++q) r.first_id[q] = c.bad[q] < n ? c.id[q] : -1;
        for (int q = 0; q < 3; ++q)
            if (c.bad[q] < n) {
                r.failure = static_cast<CheckFailure>(q + 1);
                r.id = c.id[q];
                r.slot = c.bad[q];
                break;
            }
        return r;
    }
    static StepMaxima toMaxima(const DeviceCheck& c) {
        StepMaxima m;
        std::memcpy(&m.vmax2, &c.vmax2, sizeof(double));
        std::memcpy(&m.amax2, &c.amax2, sizeof(double));
        return m;
    }

    void sync() {
        AMALGAM_CUDA_CHECK(cudaStreamSynchronize(stream));
        if (!marks.empty()) collectTimes();
    }

    // one check of the current state into h_check[0]
    DeviceCheck checkNow() {
        checkReset(1);
        checkInto(0);
        checkFinish(0, 1);
        sync();
        return h_check[0];
    }
};

// ==================================================================== public

CudaFluidStepper::CudaFluidStepper(const Config& cfg, const FluidParams& fp, StepperOptions opt) {
    std::string why;
    if (!cudaDeviceAvailable(&why)) throw std::runtime_error("CudaFluidStepper: " + why);
    impl_ = std::make_unique<Impl>(cfg, fp, opt);
}

CudaFluidStepper::~CudaFluidStepper() = default;

namespace {
std::vector<real>* realVector(Particles& p, int f) {
    std::vector<real>* v[] = {&p.x,  &p.y,   &p.z, &p.vx, &p.vy,  &p.vz,  &p.ax,  &p.ay,
                              &p.az, &p.rho, &p.drho, &p.p, &p.m, &p.wvx, &p.wvy, &p.wvz};
    static_assert(sizeof(v) / sizeof(v[0]) == kRealFields, "one entry per device real field");
    return v[f];
}
std::vector<real>* solidVector(Particles& p, int f) {
    std::vector<real>* v[] = {&p.sxx,  &p.sxy,  &p.sxz,  &p.syy,  &p.syz,  &p.szz,  &p.dsxx, &p.dsxy, &p.dsxz,
                              &p.dsyy, &p.dsyz, &p.dszz, &p.rxx,  &p.rxy,  &p.rxz,  &p.ryy,  &p.ryz,  &p.rzz,
                              &p.bxx,  &p.bxy,  &p.bxz,  &p.byy,  &p.byz,  &p.bzz,  &p.eps_p};
    static_assert(sizeof(v) / sizeof(v[0]) == kSolidRealFields, "one entry per device solid field");
    return v[f];
}
} // namespace

void CudaFluidStepper::upload(const Particles& p) {
    if (p.n_ghost > 0)
        throw std::invalid_argument("CudaFluidStepper::upload: particles with ghosts need the ghost plan");
    uploadSlots(p);
}

void CudaFluidStepper::upload(const Particles& p, const GhostPlan& plan, GhostExchange exchange) {
    Impl& s = *impl_;
    const std::size_t P = plan.send_begin.empty() ? 0 : plan.send_begin.size() - 1;
    if (P == 0 || plan.recv_begin.size() != P + 1 || plan.recv_begin[P] != p.n_ghost || !exchange)
        throw std::invalid_argument("CudaFluidStepper::upload: the ghost plan does not match the particles");
    const std::size_t self = static_cast<std::size_t>(plan.self);
    if (plan.send_begin[self + 1] - plan.send_begin[self] != plan.recv_begin[self + 1] - plan.recv_begin[self])
        throw std::invalid_argument("CudaFluidStepper::upload: the plan's own images do not match");
    if (plan.shifts.size() > 27) throw std::invalid_argument("CudaFluidStepper::upload: more than 27 periodic shifts");
    uploadSlots(p); // frees the previous plan's storage
    const std::size_t n = s.n, ne = plan.send_slot.size(), ng = p.n_ghost;
    s.n_owned = p.n_owned;
    s.n_send = ne;
    s.exchange = std::move(exchange);
    s.halo = true;
    s.home = s.ghostAlloc<std::uint32_t>(s.cap);
    s.home_tmp = s.ghostAlloc<std::uint32_t>(s.cap);
    s.where = s.ghostAlloc<std::uint32_t>(s.cap);
    s.send_slot = s.ghostAlloc<std::uint32_t>(ne);
    s.send_base = s.ghostAlloc<std::uint32_t>(ne);
    s.send_cnt = s.ghostAlloc<std::uint32_t>(ne);
    s.send_shift = s.ghostAlloc<std::uint8_t>(ne);
    s.shifts = HaloShifts{};
    for (std::size_t k = 0; k < plan.shifts.size(); ++k)
    {
        s.shifts.s[k][0] = plan.shifts[k].x;
        s.shifts.s[k][1] = plan.shifts[k].y;
        s.shifts.s[k][2] = plan.shifts[k].z;
    }
    s.self_send = plan.send_begin[self];
    s.self_recv = plan.recv_begin[self];
    s.self_count = plan.send_begin[self + 1] - plan.send_begin[self];
    s.recv_base = s.ghostAlloc<std::uint32_t>(ng);
    s.recv_cnt = s.ghostAlloc<std::uint32_t>(ng);
    // the widest refresh: 7 reals (x, v, rho) or 6 (p, rho, m, v_noslip); with solids p + 18
    const std::size_t width = s.solids ? 19 : 7;
    s.halo_width = width;
    s.d_send = s.ghostAlloc<real>(ne * width);
    s.d_recv = s.ghostAlloc<real>(ng * width);
    AMALGAM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&s.h_send), std::max<std::size_t>(ne, 1) * width * sizeof(real)));
    AMALGAM_CUDA_CHECK(cudaMallocHost(reinterpret_cast<void**>(&s.h_recv), std::max<std::size_t>(ng, 1) * width * sizeof(real)));
    // host tables: home = identity (device order = host order until the first rebuild)
    std::vector<std::uint32_t> home(n), sbase(ne), scnt(ne), rbase(ng), rcnt(ng);
    for (std::size_t k = 0; k < n; ++k) home[k] = static_cast<std::uint32_t>(k);
    for (std::size_t r = 0; r < P; ++r) {
        for (std::size_t e = plan.send_begin[r]; e < plan.send_begin[r + 1]; ++e) {
            sbase[e] = static_cast<std::uint32_t>(plan.send_begin[r]);
            scnt[e] = static_cast<std::uint32_t>(plan.send_begin[r + 1] - plan.send_begin[r]);
        }
        for (std::size_t g = plan.recv_begin[r]; g < plan.recv_begin[r + 1]; ++g) {
            rbase[g] = static_cast<std::uint32_t>(plan.recv_begin[r]);
            rcnt[g] = static_cast<std::uint32_t>(plan.recv_begin[r + 1] - plan.recv_begin[r]);
        }
    }
    // on the stepper's stream (non-blocking: a plain cudaMemcpy would not order it), then wait
    // before the host vectors go away
    auto put = [&](std::uint32_t* dst, const std::vector<std::uint32_t>& v) {
        if (!v.empty())
            AMALGAM_CUDA_CHECK(cudaMemcpyAsync(dst, v.data(), v.size() * sizeof(std::uint32_t), cudaMemcpyHostToDevice,
                                               s.stream));
    };
    put(s.home, home);
    put(s.where, home);
    put(s.send_slot, plan.send_slot);
    put(s.send_base, sbase);
    put(s.send_cnt, scnt);
    if (ne > 0)
        AMALGAM_CUDA_CHECK(cudaMemcpyAsync(s.send_shift, plan.send_shift.data(), ne, cudaMemcpyHostToDevice, s.stream));
    AMALGAM_CUDA_CHECK(cudaStreamSynchronize(s.stream));
    put(s.recv_base, rbase);
    put(s.recv_cnt, rcnt);
}

void CudaFluidStepper::uploadSlots(const Particles& p) {
    Impl& s = *impl_;
    if (p.solid_enabled != s.solids)
        throw std::invalid_argument(s.solids ? "CudaFluidStepper::upload: the deck has a solid material but the "
                                               "particles have no solid fields (Particles::solid_enabled)"
                                             : "CudaFluidStepper::upload: the particles carry solid fields but "
                                               "the deck has no solid material");
    if (s.halo) {
        AMALGAM_CUDA_CHECK(cudaStreamSynchronize(s.stream));
        s.freeGhostStorage();
        s.halo = false;
    }
    const std::size_t n = p.n_owned + p.n_ghost;
    AMALGAM_CUDA_CHECK(cudaStreamSynchronize(s.stream));
    s.invalidateGraph(); // a graph captured for another particle count must not replay
    if (n > s.cap || s.cap == 0) s.allocate(std::max<std::size_t>(n, 1));
    s.n = n;
    s.n_owned = n;
    for (std::size_t i = 0; i < n; ++i)
        if (p.id[i] < 0) throw std::invalid_argument("CudaFluidStepper::upload: negative particle id");
    s.ensureStaging(std::max<std::size_t>(n, 1) * 8);
    int k = 0;
    auto put = [&](void* dst, const void* src, std::size_t bytes) {
        if (bytes == 0) return;
        const int b = k++ & 1;
        AMALGAM_CUDA_CHECK(cudaEventSynchronize(s.stage_ev[b]));
        std::memcpy(s.stage_buf[b], src, bytes);
        AMALGAM_CUDA_CHECK(cudaMemcpyAsync(dst, s.stage_buf[b], bytes, cudaMemcpyHostToDevice, s.stream));
        AMALGAM_CUDA_CHECK(cudaEventRecord(s.stage_ev[b], s.stream));
    };
    Particles& q = const_cast<Particles&>(p); // realVector only reads through the pointers
    for (int f = 0; f < kRealFields; ++f) {
        const std::vector<real>& v = *realVector(q, f);
        if (v.size() < n) throw std::invalid_argument("CudaFluidStepper::upload: a core field is shorter than its slots");
        put(s.rf[f], v.data(), n * sizeof(real));
    }
    put(s.id, p.id.data(), n * sizeof(std::int64_t));
    put(s.kind, p.kind.data(), n * sizeof(std::int32_t));
    put(s.material, p.material.data(), n * sizeof(std::int32_t));
    const std::size_t rb = std::max<std::size_t>(n, 1) * sizeof(real);
    for (real* z : {s.vhx, s.vhy, s.vhz, s.rhoh}) AMALGAM_CUDA_CHECK(cudaMemsetAsync(z, 0, rb, s.stream));
    if (s.solids) {
        for (int f = 0; f < kSolidRealFields; ++f) {
            const std::vector<real>& v = *solidVector(q, f);
            if (v.size() < n)
                throw std::invalid_argument("CudaFluidStepper::upload: a solid field is shorter than n_owned");
            put(s.sf[f], v.data(), n * sizeof(real));
        }
        if (p.yielded.size() < n) throw std::invalid_argument("CudaFluidStepper::upload: yielded is shorter than n_owned");
        put(s.yielded, p.yielded.data(), n * sizeof(std::int32_t));
        for (real* z : s.sh) AMALGAM_CUDA_CHECK(cudaMemsetAsync(z, 0, rb, s.stream));
        AMALGAM_CUDA_CHECK(cudaMemsetAsync(s.lam, 0, rb, s.stream));
        AMALGAM_CUDA_CHECK(cudaMemsetAsync(s.yh, 0, std::max<std::size_t>(n, 1) * sizeof(std::int32_t), s.stream));
    }
    AMALGAM_CUDA_CHECK(cudaStreamSynchronize(s.stream));
    s.grid_valid = false;
    s.wet_fresh = false;
}

void CudaFluidStepper::download(Particles& p) const {
    Impl& s = *impl_;
    const std::size_t n = s.n;
    AMALGAM_CUDA_CHECK(cudaStreamSynchronize(s.stream));
    p.solid_enabled = s.solids; // allocates (setOwned) the solid fields of a solid deck
    p.setOwned(n);
    if (n == 0) return;
    s.ensureStaging(n * 8);
    struct Item {
        const void* src;
        void* dst;
        std::size_t bytes;
    };
    std::vector<Item> items;
    for (int f = 0; f < kRealFields; ++f) items.push_back({s.rf[f], realVector(p, f)->data(), n * sizeof(real)});
    items.push_back({s.id, p.id.data(), n * sizeof(std::int64_t)});
    items.push_back({s.kind, p.kind.data(), n * sizeof(std::int32_t)});
    items.push_back({s.material, p.material.data(), n * sizeof(std::int32_t)});
    if (s.solids) {
        for (int f = 0; f < kSolidRealFields; ++f) items.push_back({s.sf[f], solidVector(p, f)->data(), n * sizeof(real)});
        items.push_back({s.yielded, p.yielded.data(), n * sizeof(std::int32_t)});
    }
    // copy k to pinned buffer k % 2 while the host drains k - 1
    for (std::size_t k = 0; k <= items.size(); ++k) {
        if (k < items.size()) {
            const int b = static_cast<int>(k & 1);
            AMALGAM_CUDA_CHECK(cudaMemcpyAsync(s.stage_buf[b], items[k].src, items[k].bytes, cudaMemcpyDeviceToHost,
                                               s.stream));
            AMALGAM_CUDA_CHECK(cudaEventRecord(s.stage_ev[b], s.stream));
        }
        if (k > 0) {
            const int b = static_cast<int>((k - 1) & 1);
            AMALGAM_CUDA_CHECK(cudaEventSynchronize(s.stage_ev[b]));
            std::memcpy(items[k - 1].dst, s.stage_buf[b], items[k - 1].bytes);
        }
    }
    if (s.halo) {
        // keep the owned slots, in device order
        std::vector<std::uint32_t> home(n);
        AMALGAM_CUDA_CHECK(cudaMemcpy(home.data(), s.home, n * sizeof(std::uint32_t), cudaMemcpyDeviceToHost));
        std::vector<std::size_t> keep;
        keep.reserve(s.n_owned);
        for (std::size_t k = 0; k < n; ++k)
            if (home[k] < s.n_owned) keep.push_back(k);
        p.permute(keep);
        p.setOwned(keep.size());
    }
}

std::size_t CudaFluidStepper::size() const { return impl_->n; }
std::size_t CudaFluidStepper::ownedSize() const { return impl_->n_owned; }

void CudaFluidStepper::rebuildNeighbors() { impl_->rebuild(false); }
void CudaFluidStepper::computeDensitySummation() { impl_->density(); }
void CudaFluidStepper::computeWalls() { impl_->walls(); }
void CudaFluidStepper::computeForces(double dt) { impl_->forces(nullptr, dt); }
void CudaFluidStepper::kickDrift(double dt) { impl_->kickDrift(nullptr, dt); }
void CudaFluidStepper::finalKick(double dt) { impl_->finalKick(nullptr, dt); }

void CudaFluidStepper::evaluate() {
    Impl& s = *impl_;
    s.rebuild(false);
    s.neighbourStages(nullptr, false);
}

bool CudaFluidStepper::hasSolids() const { return impl_->solids; }
void CudaFluidStepper::computeSolidPredict(double dt) { impl_->solidPredict(nullptr, dt, dt > 0); }
void CudaFluidStepper::computeSolidCorrection() { impl_->solidCorrection(); }
void CudaFluidStepper::computeSolidForces(double dt) { impl_->solidForces(nullptr, dt); }
void CudaFluidStepper::computeSolidCorrect(double dt) { impl_->solidCorrect(nullptr, dt); }

namespace {
// Owned and ghost slots [0, n) of a device array into `out` (synchronises).
void downloadSlots(const real* src, std::size_t n, cudaStream_t stream, std::vector<real>& out) {
    out.assign(n, real(0));
    if (n > 0) AMALGAM_CUDA_CHECK(cudaMemcpyAsync(out.data(), src, n * sizeof(real), cudaMemcpyDeviceToHost, stream));
    AMALGAM_CUDA_CHECK(cudaStreamSynchronize(stream));
}
} // namespace

void CudaFluidStepper::downloadHalfStepDensity(std::vector<real>& rho_half) const {
    downloadSlots(impl_->rhoh, impl_->n, impl_->stream, rho_half);
}

void CudaFluidStepper::downloadHalfStepVelocity(std::vector<real>& vx, std::vector<real>& vy,
                                                std::vector<real>& vz) const {
    const Impl& s = *impl_;
    downloadSlots(s.vhx, s.n, s.stream, vx);
    downloadSlots(s.vhy, s.n, s.stream, vy);
    downloadSlots(s.vhz, s.n, s.stream, vz);
}

CheckResult CudaFluidStepper::check() {
    const DeviceCheck c = impl_->checkNow();
    return impl_->toResult(c);
}

StepMaxima CudaFluidStepper::maxima() { return Impl::toMaxima(impl_->checkNow()); }

double CudaFluidStepper::computeTimeStep(std::string& limiter) {
    const StepMaxima m = maxima();
    return timeStepFromMaxima(impl_->cfg, impl_->fp, std::sqrt(m.vmax2), std::sqrt(m.amax2), limiter);
}

StepReport CudaFluidStepper::step(double dt) {
    Impl& s = *impl_;
    // no grid needed: the step's rebuild makes it (the drift reads a and drho, and s, ds of
    // solids, in upload order; the fields the in-step reorder leaves behind are recomputed
    // before they are read)
    *s.h_dt = dt;
    if (s.halo) {
        s.stepWithGhosts();
    } else if (s.opt.use_graph && s.graph_warm) {
        if (!s.graph_exec) s.captureGraph();
        AMALGAM_CUDA_CHECK(cudaGraphLaunch(s.graph_exec, s.stream));
    } else {
        s.enqueueStep();
        s.graph_warm = true;
    }
    s.sync();
    s.times.steps += 1;
    StepReport r;
    r.after_drift = s.toResult(s.h_check[0]);
    r.after_step = s.toResult(s.h_check[1]);
    r.maxima = Impl::toMaxima(s.h_check[1]);
    return r;
}

void CudaFluidStepper::synchronize() const { impl_->sync(); }
bool CudaFluidStepper::leanPairs() const { return impl_->usesLeanPairs(); }

const StageTimes& CudaFluidStepper::stageTimes() const { return impl_->times; }
void CudaFluidStepper::resetStageTimes() { impl_->times = StageTimes{}; }
void CudaFluidStepper::setTimeStages(bool on) { impl_->opt.time_stages = on && !impl_->opt.use_graph; }
std::size_t CudaFluidStepper::deviceBytes() const { return impl_->allocated + impl_->ghost_bytes; }
const StepperOptions& CudaFluidStepper::options() const { return impl_->opt; }

NeighborStats CudaFluidStepper::neighborStats() {
    Impl& s = *impl_;
    s.requireGrid("neighborStats");
    NeighborStats st;
    if (s.n == 0) return st;
    AMALGAM_CUDA_CHECK(cudaMemsetAsync(s.d_stats, 0, 3 * sizeof(unsigned long long), s.stream));
    statsKernel<<<gridFor(s.n, kBlock), kBlock, 0, s.stream>>>(s.fp, s.view(), s.grid, s.n32(), s.d_stats);
    AMALGAM_CUDA_LAUNCHED("stats");
    unsigned long long h[3];
    AMALGAM_CUDA_CHECK(cudaMemcpyAsync(h, s.d_stats, sizeof h, cudaMemcpyDeviceToHost, s.stream));
    s.sync();
    st.candidates_per_particle = double(h[0]) / double(s.n);
    st.neighbors_per_particle = double(h[1]) / double(s.n);
    st.fluid_fraction = double(h[2]) / double(s.n);
    return st;
}

} // namespace amalgam::gpu
