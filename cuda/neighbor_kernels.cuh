// SPDX-License-Identifier: BSD-3-Clause
//! \file neighbor_kernels.cuh
//! \brief The neighbour-sum stages as CUDA kernels. Each stage's per-particle body is the CPU
//! loop's body verbatim: forEachNeighbor + densityPair / wallPair + wallFinish / fluidPair from
//! the AMALGAM_HD headers. Only the mapping of threads to particles differs between modes:
//!  - PerParticle: thread k handles sorted slot k.
//!  - CellTasks: a persistent grid of warps walks a task list; at reach 1 a task is <= 32
//!    slots of one cell, so a warp's lanes scan identical cell rows (no divergence between
//!    cells); on a finer grid (CellGridView::reach > 1) it is a strip of <= 32 consecutive
//!    slots, and each lane scans its own trimmed rows (scanQueuedRows).
//!  - CellTasksQueued (forces only): as CellTasks, and the lanes first queue the neighbours
//!    that pass the cut-off in shared memory; when a lane's queue is nearly full, the group
//!    evaluates a few queued pairs of every lane (fluidPairOf), so the expensive pair
//!    body runs with most lanes active instead of the 15% that pass the cut-off per candidate.
//!    The pairs per particle and their order are those of forEachNeighborAt (at reach 1 the
//!    coherent scan tests the untrimmed cells, a superset of its trimmed candidates), so the
//!    sums are the same.
//!  - CellTasksPacked (forces only): as CellTasksQueued, and the queued pairs read the neighbour
//!    from interleaved copies (PackedFluid, filled by packFluid before the pass): x, y, z, m /
//!    vx, vy, vz, rho / p / rho^2, m / rho, rho / c^2, kind | material in three 16-byte loads.
//!    The same FluidPoint values reach fluidPairOf, in the same order (forceBodyQueued with a
//!    PackedSource instead of a SoaSource).
//! Included once per variant translation unit, which defines AMALGAM_NEIGHBOR_KERNELS_FACTORY
//! and AMALGAM_NEIGHBOR_KERNELS_NAME.
#pragma once

#include "cuda_util.cuh"
#include "loop_mappings.cuh"
#include "neighbor_kernels.hpp"

#include <amalgam/fluid/interact.hpp>
#include <amalgam/neighbor/cell_grid.hpp>

#ifndef AMALGAM_NEIGHBOR_KERNELS_FACTORY
#error "define AMALGAM_NEIGHBOR_KERNELS_FACTORY before including neighbor_kernels.cuh"
#endif

namespace amalgam::gpu::detail {
namespace {

constexpr int kNeighborBlock = 128;
//! Blocks per multiprocessor a packed force pass is compiled for (its __launch_bounds__
//! minimum): `n` on sm_80 and sm_90 (2048 threads per SM), else 1, which leaves the count to
//! the compiler (fewer threads per SM, e.g. nvcc's default sm_75).
constexpr int packedBlocks(int n) {
#if defined(__CUDA_ARCH__) && (__CUDA_ARCH__ == 800 || __CUDA_ARCH__ >= 900)
    return n;
#else
    (void)n;
    return 1;
#endif
}
//! The packed pass: 9 keeps it at 56 registers (56 % occupancy; its shared queues of 24 entries
//! allow 17 blocks, the threads 16). 8 (64 registers) measured no faster with them (H100,
//! session 19). The compile definition AMALGAM_PACKED_MIN_BLOCKS overrides it, for occupancy
//! studies.
#ifdef AMALGAM_PACKED_MIN_BLOCKS
constexpr int kPackedMinBlocks = AMALGAM_PACKED_MIN_BLOCKS;
#else
constexpr int kPackedMinBlocks = packedBlocks(9);
#endif

// ---------------------------------------------------------------- per-particle bodies

// Simulation::computeDensitySummation, fluid particle i.
__device__ __forceinline__ void densityBody(const FluidParams& P, const FluidView& V, const CellGridView& g,
                                            std::uint32_t i, real w0, real* rho_out) {
    if (V.kind[i] != kFluid) return;
    real rho = V.m[i] * w0;
    forEachNeighbor(g, V.x, V.y, V.z, i, P.support2,
                    [&](std::uint32_t j, const Vec3&, real r2) { rho += densityPair(P, V, j, r2); });
    rho_out[i] = rho;
}

// Simulation::computeWalls, second loop, boundary particle i, with the neighbour loop
// `loop(f)` (forEachNeighbor, or the queued loop: the same pairs in the same order). Boundary
// threads write p, rho, m of boundary slots only, and wallPair reads those of fluid slots only.
template <class Loop>
__device__ __forceinline__ void wallBodyWith(const FluidParams& P, const FluidView& V, const CellGridView& g,
                                             std::uint32_t i, const WallOut& out, const Loop& loop) {
    if (V.kind[i] != kBoundary) return;
    WallAccum acc;
    if (out.near_wet[g.cellOf(V.x[i], V.y[i], V.z[i])])
        loop([&](std::uint32_t j, const Vec3& xij, real r2) { wallPair(P, V, j, xij, r2, acc); });
    const WallState s = wallFinish(P, acc, Vec3{V.vx[i], V.vy[i], V.vz[i]}, Vec3{0, 0, 0}, V.material[i]);
    out.p[i] = s.p;
    out.rho[i] = s.rho;
    out.m[i] = s.rho * out.wall_volume;
    out.wvx[i] = s.v_noslip.x;
    out.wvy[i] = s.v_noslip.y;
    out.wvz[i] = s.v_noslip.z;
}

// The loop skips the rows of the block whose cells hold walls only (WallOut::row_wet), where
// wallPair adds nothing: the same sums, without the candidates of the rows behind a wall.
__device__ __forceinline__ void wallBody(const FluidParams& P, const FluidView& V, const CellGridView& g,
                                         std::uint32_t i, const WallOut& out) {
    const real xi = V.x[i], yi = V.y[i], zi = V.z[i];
    int cx, cy, cz;
    g.cellCoords(xi, yi, zi, cx, cy, cz);
    const auto wet_row = [&](int ky, int kz) { return !out.row_wet || out.row_wet[g.cellIndex(cx, ky, kz)] != 0; };
    wallBodyWith(P, V, g, i, out, [&](auto&& f) {
        forEachNeighborStrided(g, V.x, V.y, V.z, xi, yi, zi, i, P.support2, 0u, 1u, f, wet_row);
    });
}

__device__ __forceinline__ void forceStore(const FluidParams& P, std::uint32_t i, const FluidAccum& acc,
                                           const ForceOut& out) {
    out.ax[i] = acc.a.x + P.g.x;
    out.ay[i] = acc.a.y + P.g.y;
    out.az[i] = out.dim == 3 ? acc.a.z + P.g.z : real(0);
    out.drho[i] = out.continuity ? acc.drho : real(0);
}

__device__ __forceinline__ void forceZero(std::uint32_t i, const ForceOut& out) {
    out.ax[i] = out.ay[i] = out.az[i] = 0;
    out.drho[i] = 0;
}

// Simulation::computeForces, particle i.
__device__ __forceinline__ void forceBody(const FluidParams& P, const FluidView& V, const CellGridView& g,
                                          std::uint32_t i, const ForceOut& out) {
    if (V.kind[i] != kFluid) {
        forceZero(i, out);
        return;
    }
    FluidAccum acc;
    const FluidPoint I = fluidPoint(P, V, i); // once per particle, as the CPU loop
    forEachNeighbor(g, V.x, V.y, V.z, i, P.support2,
                    [&](std::uint32_t j, const Vec3& xij, real r2) { fluidPair(P, V, I, j, xij, r2, acc); });
    forceStore(P, i, acc, out);
}

// Where a queued force pass reads particles: the SoA fields (CellTasksQueued) or the packed
// copies (CellTasksPacked). point(j, xj) gives fluidPoint(P, V, j)'s values and j's position;
// position(k) the position a candidate is tested at (any index type: forEachNeighborQueued).
struct SoaSource {
    const FluidParams& P;
    const FluidView& V;
    __device__ __forceinline__ FluidPoint point(std::uint32_t j, Vec3& xj) const {
        xj = position(j);
        return fluidPoint(P, V, j);
    }
    template <class Index>
    __device__ __forceinline__ Vec3 position(Index k) const {
        return Vec3{V.x[k], V.y[k], V.z[k]};
    }
};

// One neighbour's packed copies as loaded, before PackedSource::unpack.
struct PackedRaw {
    Real4 a, b;
    PackedAux c;
};

// The wall velocity only where a material is viscous (fluidPairOf reads it nowhere else); p
// is not in the copies (fluidPairOf reads only p / rho^2).
template <bool Viscous>
struct PackedSource {
    const Real4* __restrict__ xm;
    const Real4* __restrict__ vr;
    const PackedAux* __restrict__ aux;
    const FluidView& V;
    __device__ __forceinline__ PackedSource(const PackedFluid& Q, const FluidView& V_)
        : xm(Q.xm), vr(Q.vr), aux(Q.aux), V(V_) {}
    __device__ __forceinline__ PackedRaw raw(std::uint32_t j) const { return PackedRaw{xm[j], vr[j], aux[j]}; }
    __device__ __forceinline__ FluidPoint unpack(std::uint32_t j, const PackedRaw& r, Vec3& xj) const {
        xj = Vec3{r.a.x, r.a.y, r.a.z};
        FluidPoint f;
        f.v = Vec3{r.b.x, r.b.y, r.b.z};
        f.rho = r.b.w;
        f.m = r.a.w;
        // the mass is read last in the pair body: an opaque copy keeps it in its register,
        // where nvcc would otherwise load it again (one more L1 request per pair, which the pass
        // is bound by; sm_90 SASS of the lean kernel)
        opaque(f.m);
        f.kind = r.c.kind_material & 0xffff;
        f.material = r.c.kind_material >> 16;
        if (Viscous) f.wv = Vec3{V.wvx[j], V.wvy[j], V.wvz[j]};
        f.inv_rho = real(1) / f.rho; // as fluidPointQuotients; read only for particle i
        f.pr2 = r.c.pr2;
        f.vol = r.c.vol;
        f.hgrad = r.c.hgrad;
        return f;
    }
    __device__ __forceinline__ FluidPoint point(std::uint32_t j, Vec3& xj) const { return unpack(j, raw(j), xj); }
    template <class Index>
    __device__ __forceinline__ Vec3 position(Index k) const {
        const Real4 a = xm[k];
        return Vec3{a.x, a.y, a.z};
    }
};

// The force sum over the queued neighbour loop (scanQueued): the pairs of forEachNeighborAt in
// its order, evaluated one after the other with most lanes of the group busy.
template <bool Rows, class Source, class Spec = RuntimePairs>
__device__ __forceinline__ void forceBodyQueued(const FluidParams& P, const CellGridView& g, std::uint32_t i,
                                                const ForceOut& out, const Source& src, std::uint32_t (*queue)[32],
                                                std::uint32_t lane) {
    Vec3 xi;
    const FluidPoint I = src.point(i, xi);
    if (I.kind != kFluid) {
        forceZero(i, out);
        return;
    }
    FluidAccum acc;
    std::uint32_t* mine = &queue[0][lane];
    const auto pos = [&](auto k) { return src.position(k); };
    forEachNeighborQueued<Rows>(g, pos, xi, i, P.support2, mine, out.queue_drain,
                          [&](std::uint32_t j, const Vec3& xij, real r2) {
                              Vec3 xj;
                              const FluidPoint J = src.point(j, xj);
                              fluidPairOf<Spec>(P, I, J, xij, r2, acc);
                          });
    forceStore(P, i, acc, out);
}

// ---------------------------------------------------------------- kernels (mappings: loop_mappings.cuh)

__global__ void __launch_bounds__(kNeighborBlock)
    densityPerParticle(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g,
                       std::uint32_t n, real w0, real* rho) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) densityBody(P, V, g, i, w0, rho);
}

__global__ void __launch_bounds__(kNeighborBlock)
    densityTasks(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g, const TaskList T,
                 real w0, real* rho) {
    forEachTask(T, [&](std::uint32_t i, std::uint32_t) { densityBody(P, V, g, i, w0, rho); });
}

__global__ void __launch_bounds__(kNeighborBlock)
    wallPerParticle(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g, std::uint32_t n,
                    const WallOut out) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) wallBody(P, V, g, i, out);
}

__global__ void __launch_bounds__(kNeighborBlock)
    wallTasks(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g, const TaskList T,
              const WallOut out) {
    forEachTask(T, [&](std::uint32_t i, std::uint32_t) { wallBody(P, V, g, i, out); });
}

// The wall pass over the queued loop (StepperOptions::queued_walls): Rows as forceTasksQueued.
template <bool Rows>
__global__ void __launch_bounds__(kNeighborBlock)
    wallTasksQueued(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g, const TaskList T,
                    const WallOut out) {
    __shared__ std::uint32_t queue[kNeighborBlock / 32][kQueue][32];
    std::uint32_t(*mine)[32] = queue[threadIdx.x >> 5];
    const SoaPositions pos{V.x, V.y, V.z};
    forEachTask(T, [&](std::uint32_t i, std::uint32_t lane) {
        wallBodyWith(P, V, g, i, out, [&](auto&& f) {
            forEachNeighborQueued<Rows>(g, pos, Vec3{V.x[i], V.y[i], V.z[i]}, i, P.support2, &mine[0][lane],
                                        out.queue_drain, f);
        });
    });
}

__global__ void __launch_bounds__(kNeighborBlock)
    forcePerParticle(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g,
                     std::uint32_t n, const ForceOut out) {
    const std::uint32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) forceBody(P, V, g, i, out);
}

__global__ void __launch_bounds__(kNeighborBlock)
    forceTasks(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g, const TaskList T,
               const ForceOut out) {
    forEachTask(T, [&](std::uint32_t i, std::uint32_t) { forceBody(P, V, g, i, out); });
}

// Rows: a grid of reach > 1 with strip tasks (scanQueuedRows), else cells of the support
// with cell tasks (scanQueued).
template <bool Rows>
__global__ void __launch_bounds__(kNeighborBlock)
    forceTasksQueued(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g,
                     const TaskList T, const ForceOut out) {
    __shared__ std::uint32_t queue[kNeighborBlock / 32][kQueue][32];
    std::uint32_t(*mine)[32] = queue[threadIdx.x >> 5];
    const SoaSource src{P, V};
    forEachTask(T, [&](std::uint32_t i, std::uint32_t lane) { forceBodyQueued<Rows>(P, g, i, out, src, mine, lane); });
}

// Spec: fluidPairOf's policy (LeanPairs where leanPairsApply holds and ForceOut::lean asks for it).
template <bool Viscous, bool Rows, class Spec = RuntimePairs>
__global__ void __launch_bounds__(kNeighborBlock, kPackedMinBlocks)
    forceTasksPacked(const __grid_constant__ FluidParams P, const FluidView V, const CellGridView g,
                     const TaskList T, const ForceOut out, const PackedFluid Q) {
    __shared__ std::uint32_t queue[kNeighborBlock / 32][kQueue][32];
    std::uint32_t(*mine)[32] = queue[threadIdx.x >> 5];
    const PackedSource<Viscous> src{Q, V};
    forEachTask(T, [&](std::uint32_t i, std::uint32_t lane) {
        forceBodyQueued<Rows, PackedSource<Viscous>, Spec>(P, g, i, out, src, mine, lane);
    });
}

__global__ void wetCellsKernel(const CellGridView g, const std::int32_t* kind, std::uint32_t ncell,
                               std::uint8_t* wet) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c < ncell) wet[c] = cellHoldsNonWall(g, kind, c);
}

__global__ void nearWetKernel(const CellGridView g, const std::uint8_t* wet, std::uint32_t ncell,
                              std::uint8_t* near) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c < ncell) near[c] = cellBlockFlagged(g, wet, c);
}

// One axis of the near-wet flags (cellBlockAxisFlagged): three passes give cellBlockFlagged.
__global__ void blockAxisKernel(const CellGridView g, const std::uint8_t* in, std::uint32_t ncell, int axis,
                                std::uint8_t* out) {
    const std::uint32_t c = blockIdx.x * blockDim.x + threadIdx.x;
    if (c < ncell) out[c] = cellBlockAxisFlagged(g, in, c, axis);
}

__global__ void packFluidKernel(const __grid_constant__ FluidParams P, const FluidView V, std::uint32_t n,
                                const PackedFluid Q) {
    const std::uint32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= n) return;
    const FluidPoint f = fluidPoint(P, V, k); // the quotients as the SoA passes compute them
    Q.xm[k] = Real4{V.x[k], V.y[k], V.z[k], f.m};
    Q.vr[k] = Real4{f.v.x, f.v.y, f.v.z, f.rho};
    Q.aux[k] = PackedAux{f.pr2, f.vol, f.hgrad, (f.kind & 0xffff) | (f.material << 16)};
}

// ---------------------------------------------------------------- launchers

void launchWetCells(const CellGridView& g, const std::int32_t* kind, std::uint32_t ncell, std::uint8_t* wet,
                    std::uint8_t* near, std::uint8_t* row, std::uint8_t* scratch, cudaStream_t s) {
    if (ncell == 0) return;
    const unsigned int blocks = gridFor(ncell, 256);
    wetCellsKernel<<<blocks, 256, 0, s>>>(g, kind, ncell, wet);
    AMALGAM_CUDA_LAUNCHED("wet cells");
    // near = the block OR of wet, axis by axis: x (wet -> row, kept: the rows' flags), then y
    // (row -> near in 2D; row -> scratch and z, scratch -> near, in 3D). On cells of the
    // support (reach 1: 27 cells a block) one pass over the blocks, and no rows' flags (the
    // wall loop skips no row there: WallOut::row_wet null).
    if (g.reach == 1) {
        nearWetKernel<<<blocks, 256, 0, s>>>(g, wet, ncell, near);
        AMALGAM_CUDA_LAUNCHED("near-wet cells");
        return;
    }
    blockAxisKernel<<<blocks, 256, 0, s>>>(g, wet, ncell, 0, row);
    if (g.dim == 3) {
        blockAxisKernel<<<blocks, 256, 0, s>>>(g, row, ncell, 1, scratch);
        blockAxisKernel<<<blocks, 256, 0, s>>>(g, scratch, ncell, 2, near);
    } else {
        blockAxisKernel<<<blocks, 256, 0, s>>>(g, row, ncell, 1, near);
    }
    AMALGAM_CUDA_LAUNCHED("near-wet cells");
}

void launchPack(const FluidParams& P, const FluidView& V, std::uint32_t n, const PackedFluid& Q, cudaStream_t s) {
    if (n == 0) return;
    packFluidKernel<<<gridFor(n, 256), 256, 0, s>>>(P, V, n, Q);
    AMALGAM_CUDA_LAUNCHED("pack");
}

void launchDensity(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n, real w0,
                   real* rho, LoopMode mode, const TaskList& T, cudaStream_t s) {
    if (n == 0) return;
    if (mode == LoopMode::PerParticle) {
        densityPerParticle<<<gridFor(n, kNeighborBlock), kNeighborBlock, 0, s>>>(P, V, g, n, w0, rho);
    } else {
        static const unsigned int blocks = persistentBlocks(densityTasks, kNeighborBlock);
        densityTasks<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, w0, rho);
    }
    AMALGAM_CUDA_LAUNCHED("density");
}

template <auto Kernel>
void launchQueuedWalls(const FluidParams& P, const FluidView& V, const CellGridView& g, const TaskList& T,
                       const WallOut& out, cudaStream_t s) {
    static const unsigned int blocks = persistentBlocks(Kernel, kNeighborBlock);
    Kernel<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, out);
}

void launchWalls(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n, const WallOut& out,
                 LoopMode mode, const TaskList& T, cudaStream_t s) {
    if (n == 0) return;
    if (mode == LoopMode::PerParticle) {
        wallPerParticle<<<gridFor(n, kNeighborBlock), kNeighborBlock, 0, s>>>(P, V, g, n, out);
    } else if (out.queue_drain > 0) {
        if (g.reach > 1) launchQueuedWalls<wallTasksQueued<true>>(P, V, g, T, out, s);
        else launchQueuedWalls<wallTasksQueued<false>>(P, V, g, T, out, s);
    } else {
        static const unsigned int blocks = persistentBlocks(wallTasks, kNeighborBlock);
        wallTasks<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, out);
    }
    AMALGAM_CUDA_LAUNCHED("walls");
}

// One of the packed force kernels over a persistent grid (its size asked once per kernel).
template <auto Kernel>
void launchPacked(const FluidParams& P, const FluidView& V, const CellGridView& g, const TaskList& T,
                  const ForceOut& out, const PackedFluid& Q, cudaStream_t s) {
    static const unsigned int blocks = persistentBlocks(Kernel, kNeighborBlock);
    Kernel<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, out, Q);
}

template <auto Kernel>
void launchQueued(const FluidParams& P, const FluidView& V, const CellGridView& g, const TaskList& T,
                  const ForceOut& out, cudaStream_t s) {
    static const unsigned int blocks = persistentBlocks(Kernel, kNeighborBlock);
    Kernel<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, out);
}

void launchForces(const FluidParams& P, const FluidView& V, const CellGridView& g, std::uint32_t n,
                  const ForceOut& out, LoopMode mode, const TaskList& T, const PackedFluid& Q, cudaStream_t s) {
    if (n == 0) return;
    if (mode == LoopMode::PerParticle) {
        forcePerParticle<<<gridFor(n, kNeighborBlock), kNeighborBlock, 0, s>>>(P, V, g, n, out);
    } else if (mode == LoopMode::CellTasks) {
        static const unsigned int blocks = persistentBlocks(forceTasks, kNeighborBlock);
        forceTasks<<<blocks, kNeighborBlock, 0, s>>>(P, V, g, T, out);
    } else if (mode == LoopMode::CellTasksQueued) {
        if (g.reach > 1) launchQueued<forceTasksQueued<true>>(P, V, g, T, out, s);
        else launchQueued<forceTasksQueued<false>>(P, V, g, T, out, s);
    } else {
        // without a viscous material the pass reads no wall velocity (a kernel of its own); on
        // the finer grids the lean pairs where they apply (the SPHERIC benchmark's kernel)
        const bool rows = g.reach > 1;
        if (rows && out.lean) { // the stepper (usesLeanPairs) asks only where leanPairsApply holds
            launchPacked<forceTasksPacked<false, true, LeanPairs>>(P, V, g, T, out, Q, s);
        } else if (P.viscous && rows) {
            launchPacked<forceTasksPacked<true, true>>(P, V, g, T, out, Q, s);
        } else if (P.viscous) {
            launchPacked<forceTasksPacked<true, false>>(P, V, g, T, out, Q, s);
        } else if (rows) {
            launchPacked<forceTasksPacked<false, true>>(P, V, g, T, out, Q, s);
        } else {
            launchPacked<forceTasksPacked<false, false>>(P, V, g, T, out, Q, s);
        }
    }
    AMALGAM_CUDA_LAUNCHED("forces");
}

} // namespace

NeighborKernels AMALGAM_NEIGHBOR_KERNELS_FACTORY() {
    return NeighborKernels{&launchDensity, &launchWalls, &launchForces, &launchWetCells, &launchPack, AMALGAM_NEIGHBOR_KERNELS_NAME};
}

} // namespace amalgam::gpu::detail
