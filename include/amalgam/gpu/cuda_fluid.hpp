// SPDX-License-Identifier: BSD-3-Clause
//! \file cuda_fluid.hpp
//! \brief Device-resident SPH stepper: the particles live on the GPU and every stage of
//! Simulation::step() runs there, calling the same AMALGAM_HD physics as the CPU loops in
//! src/solver: for the fluid fluidPair, wallPair, wallFinish, densityPair, TaitEos; for the
//! elastoplastic solid the stage bodies of solver/solid_stages.hpp (solidPredictBody,
//! solidCorrectionBody, solidForceBody, solidCorrectBody); forEachNeighbor for every
//! neighbour sum. (The class keeps its first name, CudaFluidStepper.)
//!
//! Host-visible: this header includes no CUDA header, so host code (the app, tests, the solver)
//! can use it in any build. Without AMALGAM_ENABLE_CUDA the class exists but its constructor
//! throws, and `cudaDeviceAvailable()` says why (src/gpu/cuda_absent.cpp).
//!
//! Data model: one device array per core Particles field (x y z vx vy vz ax ay az rho drho p m
//! wvx wvy wvz id kind material), plus scratch (half-step velocity and density, sort keys, one
//! gather buffer, cell ranges and tasks). A deck with a solid material (configHasSolids) adds
//! the solid module's fields (s, ds, R, B: six each; eps_p, yielded) and the per-step scratch
//! of its stages (s_half, lambda, half-step yield flag); a fluid-only deck allocates none of
//! them. `rebuildNeighbors()` sorts by cell with a CUB radix sort, orders each cell's slots by
//! global id, and moves every field, so device slot k is entry k of the (cell, id) index
//! (CellList::index) of a grid of the device's reach: every neighbour sum visits the same
//! neighbours in the same order as the CPU loop over that grid.
//!
//! A module adds its GPU stages as the solid did (docs/architecture/cuda.md, "Adding the GPU
//! stage of a new module"): stage bodies in its AMALGAM_HD header, kernels in
//! cuda/<module>_kernels.cuh, its fields in the device storage (allocated only when the deck
//! enables it, moved by the rebuild, uploaded and downloaded), its stage calls in enqueueStep()
//! and evaluate().
//!
//! Several ranks (each with its own stepper, sharing one GPU or not): upload(p, plan, exchange)
//! takes the owned particles and their ghosts as DomainComm built them, with the flat ghost
//! plan. Device slot k remembers its host slot (`home`); after every reorder a scatter gives
//! each host slot its device slot (`where`), so a ghost refresh packs the plan's send entries
//! on the device (field-major per destination block, the CPU's message layout), copies them
//! through pinned host buffers (or hands device buffers to a CUDA-aware MPI,
//! StepperOptions::device_mpi), calls `exchange` (DomainComm::exchangeGhostBuffers) and
//! unpacks into the ghost slots. The step refreshes position, velocity and density after the
//! drift, [density after a summation], and the wall stage's p, rho, m, v_noslip after the
//! walls: the fields the CPU step's neighbour sums read. Every stage runs on ghosts too (their
//! results are overwritten by the next refresh); the checks and maxima see owned slots only.
//! Migration and ghost rebuilds stay on the host (download, DomainComm, upload), when the
//! solver's displacement bound says the halo's skin is used up. The CUDA graph is off with
//! ghosts. The stress group (s, R, B) of solid decks travels the same way. Periodic domains use
//! the mechanism on one rank as on many: the rank's own images are a block of the plan, shifted
//! in the pack and copied on the device.
#pragma once

#include <cstddef>

#include <amalgam/comm/domain.hpp>
#include <amalgam/deck/config.hpp>
#include <amalgam/fluid/interact.hpp>
#include <amalgam/particles/particles.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace amalgam::gpu {

//! True when the CUDA backend is built and a device can be used; otherwise `why` (if given)
//! gets a one-line reason ("built without CUDA", "no CUDA device", the driver's error).
bool cudaDeviceAvailable(std::string* why = nullptr);
//! "NVIDIA H100 80GB HBM3 (sm_90, 132 SMs, 79.1 GiB)" or "" without a device.
std::string cudaDeviceDescription();

//! Which run-time check failed (same order of precedence as Simulation::check).
enum class CheckFailure : int { None = 0, NonFinite = 1, LeftDomain = 2, Density = 3 };

//! Result of the device check: the first offending particle (lowest slot) of each kind.
struct CheckResult {
    CheckFailure failure{CheckFailure::None}; //!< the first kind that failed, in precedence order
    std::int64_t id{-1};                      //!< global id of that particle (-1: none)
    std::size_t slot{0};                      //!< its slot in the device order
    std::int64_t first_id[3]{-1, -1, -1};     //!< first offender per kind: non-finite, domain, density
    bool ok() const { return failure == CheckFailure::None; }
};

//! Max |v|^2 and |a|^2 over the moving particles, fluids and solids (double, as
//! Simulation::computeTimeStep).
struct StepMaxima {
    double vmax2{0}, amax2{0};
};

//! What one device step reports back (one small pinned copy per step).
struct StepReport {
    CheckResult after_drift; //!< check("after the drift")
    CheckResult after_step;  //!< check("after the step")
    StepMaxima maxima;       //!< at the end of the step, for the next dt
    bool ok() const { return after_drift.ok() && after_step.ok(); }
};

//! Accumulated device time per stage [ms] (cudaEvents; only with StepperOptions::time_stages).
struct StageTimes {
    double keys{0}, sort{0}, ranges{0}, reorder{0};
    double density{0}, eos{0}, walls{0}, forces{0}; //!< forces: the fused solid pass on solid decks
    double kick_drift{0}, final_kick{0}, checks{0}, copies{0};
    double halo{0}; //!< ghost pack/unpack kernels and their copies (not the MPI wait)
    double solid_predict{0}, solid_correction{0}, solid_correct{0}; //!< solid stages 1, 2a, 3
    long steps{0};
    double total() const {
        return keys + sort + ranges + reorder + density + eos + walls + forces + kick_drift + final_kick + checks +
               copies + halo + solid_predict + solid_correction + solid_correct;
    }
};

//! How threads map to particles in the neighbour kernels (see cuda/neighbor_kernels.cuh).
enum class LoopMode : int {
    PerParticle = 0,     //!< thread k = sorted slot k
    CellTasks = 1,       //!< persistent warps over tasks of <= 32 slots of one cell
    CellTasksQueued = 2, //!< CellTasks, and forces evaluate pairs from a per-lane queue
    CellTasksPacked = 3, //!< CellTasksQueued, the queued pairs read from interleaved copies
                         //!< (+48 B per particle in single, +96 in double; fluid-only decks)
};

//! Bounds and default of StepperOptions::queue_drain. A warp-efficiency model of the queued
//! force pass on the SPHERIC particles (scripts/gpu/warp_model.py) gives 56 % of the lanes busy
//! in the pair body with 8, against 40 % when every queue is drained.
//! kQueueDrainMax is also each lane's queue length in the fluid passes (loop_mappings.cuh
//! kQueue; the solid force pass keeps 32, solid_kernels.cuh kSolidQueue). The queues are the
//! queued passes' shared memory, which the multiprocessor takes from its L1 cache, and the
//! packed force pass is bound by its L1: 24 entries let 9 blocks fit the 132 KB carveout (32
//! needed 164 KB), 1.04x faster at 4.93M (SPHERIC single, H100 and H200; 16 with its full
//! drain and 8 were slower; session 19). A build may define AMALGAM_QUEUE_LEN (C++ and CUDA
//! flags alike) for studies (scripts/gpu-pack AMALGAM_PACK_QUEUE).
#ifdef AMALGAM_QUEUE_LEN
constexpr std::uint32_t kQueueDrainMax = AMALGAM_QUEUE_LEN;
#else
constexpr std::uint32_t kQueueDrainMax = 24;
#endif
constexpr std::uint32_t kQueueDrainMin = 4, kQueueDrainDefault = 8;
static_assert(kQueueDrainMax >= 8 && kQueueDrainMax % 4 == 0, "a queue holds the default drain and whole scan groups");
//! The drain the app gives the packed and queued force passes on a grid of reach > 1 (their
//! row scans): 16 measured 1.045x (packed, single) and 1.03x (queued, double) faster than 8
//! there (SPHERIC 4.93M, H100; 4 was 1.08x slower; a full drain, 32 of 32 entries, within 1 %;
//! 24 of 24, 1.6 % slower).
constexpr std::uint32_t kQueueDrainRows = kQueueDrainMax < 16 ? kQueueDrainMax : 16;
//! Entries past the capacity that the stepper's position buffers (and every buffer a reorder
//! may swap in for them, and the packed force pass's copies) hold: scanQueuedRows reads a
//! group of candidates from one base, past the last slot where a lane's row has ended (those
//! reads are never hits).
constexpr std::uint32_t kScanPad = 4;
//! StepperOptions::solid_split: 1 (off), 2, 4 or this.
constexpr std::uint32_t kSolidSplitMax = 8;

//! The chunked reorder's intended bound (StepperOptions::fused_gather_max): 2^19 particles.
constexpr std::size_t kChunkedReorderMax = std::size_t(1) << 19;

struct StepperOptions {
    //! The solid neighbour passes run per particle (PerParticle) or over cell tasks (both
    //! CellTasks modes); the fluid force pass of a fluid-only deck uses every mode.
    LoopMode loop{LoopMode::CellTasksQueued};
    //! Neighbour and solid kernels from the translation units built with -prec-div=false
    //! -prec-sqrt=false -ftz=true (float only; in double it is the same code).
    bool fast_math{false};
    //! Capture step() once in a CUDA graph and replay it (for small, launch-bound scenes).
    //! The rebuild then copies gathered fields back instead of swapping buffers. Solid decks
    //! too (the solid stages read dt from the device like the integrator).
    bool use_graph{false};
    //! Capacities up to this many particles reorder their fields at each rebuild in chunks of
    //! eight per launch, through a chunk scratch of 64 bytes per particle (small scenes are
    //! launch-bound: a solid deck gathers about 40 fields). Above it, one launch per field and
    //! no extra memory. 0 here (the reference the tests compare kChunkedReorderMax against,
    //! bitwise); the app passes kChunkedReorderMax (deck gpu.chunked_reorder, default true:
    //! 5-10 % faster on the Table 2 scenes, H200).
    std::size_t fused_gather_max{0};
    //! The cell-task modes: the wall pass walks tasks of each cell's wall slots, the density and
    //! force passes (a solid deck's fused force pass) tasks of its other slots. One split, built
    //! at each rebuild, about 13 B a particle; instead of tasks of all slots, where the skipped
    //! kind's lanes idle. The same per-particle sums in the same order, so the same bits
    //! (tested). false here (the tests' reference); the app turns it on (gpu.kind_tasks, default
    //! true: 1.16x / 1.11x on the SPHERIC benchmark at 1M / 5M particles with packed, H200).
    bool kind_tasks{false};
    //! The cell-task modes on a solid deck: the fused force pass queues each lane's neighbours
    //! and evaluates them with most lanes busy (the fluid's queued loop), instead of the pair
    //! body under the cut-off test. The same pairs in the same order (tested bitwise). false
    //! here (the tests' reference): the plain cell-task loop; the app turns it on (gpu.queued_solid,
    //! default true: 1.2-1.35x on the Table 2 scenes, H200).
    bool queued_solid{false};
    //! The cell-task passes (density, walls, forces, the solid correction and force passes
    //! unless split): each warp takes its next task from a counter instead of every nwarps-th
    //! task (static round robin), so no warp finishes its share long after the others. The
    //! same sums, the same bits (tested); one 4-byte clear before each pass.
    bool dynamic_tasks{false};
    //! The cell-task modes on a solid deck: the correction and fused force passes split each
    //! task's neighbour loops over this many warps of a block (1: off; 2, 4 or kSolidSplitMax),
    //! each taking every split-th candidate of a row, and add the parts in order. For small
    //! scenes, whose few tasks leave most of the GPU idle. The sums are added in another order than the
    //! CPU's (tested against the CPU at the GPU tolerance, not bitwise). Overrides
    //! queued_solid. 1 (default): off; measured 1.05-1.15x on the Table 2 scenes at the paper's
    //! counts, behind queued_solid, and slower at 10x (H200).
    std::uint32_t solid_split{1};
    //! The queued loops (the fluid force pass's queued and packed modes, queued_solid): when a
    //! lane's queue of neighbours is nearly full, every lane evaluates up to this many of its
    //! queued pairs (kQueueDrainMin..kQueueDrainMax; the largest drains every fluid queue, the
    //! scheme before the partial drains, and 24 of the solid pass's 32). The same pairs in the
    //! same order at any value.
    std::uint32_t queue_drain{kQueueDrainDefault};
    //! Cells of the device grid per kernel support on each axis (1 to 3): cells of support /
    //! cell_reach, so a neighbour loop visits the (2 cell_reach + 1)^dim cells around a
    //! particle's cell, each row trimmed to the cells that can hold a neighbour (RowTrim).
    //! Above 1, the cell-task passes walk strips of 32 consecutive slots (of one kind) instead
    //! of cells, and the queued force pass scans each lane's own rows (scanQueuedRows): 684
    //! candidates per particle in the bulk at 2 against 1728 at 1. The same pairs in the same
    //! order as the CPU loop over a grid of that reach, so other sums than the CPU's cells of
    //! the support (tested to the GPU tolerance). Fluid-only decks: a solid deck is refused.
    //! 1 here (the tests' reference); the app sets gpu.cell_reach.
    int cell_reach{1};
    //! The cell-task modes: the wall pass queues each wall's neighbours and evaluates them with
    //! most lanes busy (the force pass's queued loop, with queue_drain), instead of the pair
    //! body under the cut-off test. The same pairs in the same order: the same bits (tested).
    //! false here and in the app (bench suffix -qwalls): 0.88 against 0.80 ms at reach 2, 2.09
    //! against 2.03 at reach 3 (SPHERIC 4.93M, single, H100, session 19).
    bool queued_walls{false};
    //! The packed force pass on a grid of reach > 1 evaluates its pairs with the LeanPairs
    //! policy where leanPairsApply holds (Wendland kernel, one sound speed, no viscosity): no
    //! kernel-type, viscosity or per-material tests in the pair body, the same bits (tested).
    //! The queued pass of double does not take it: there nvcc contracted the two bodies into
    //! FMAs differently (1.05x faster, but not bitwise; H100, session 19). false here (the
    //! tests' reference); the app turns it on (bench suffix -lean).
    bool lean_pairs{false};
    //! Record cudaEvents around every stage (StageTimes). Off in graph mode.
    bool time_stages{false};
    //! Margin of the cell grid beyond the domain [m] (Simulation's: 2 support + skin with
    //! periodic axes, for the images); 0: one kernel support.
    real grid_margin{0};
    //! The CUDA device to use (cudaSetDevice); -1: the current one.
    int device{-1};
    //! Ghost refreshes hand device buffers to the exchange (a CUDA-aware MPI) instead of
    //! copying through pinned host buffers.
    bool device_mpi{false};
};

//! Carries one ghost refresh between ranks: DomainComm::exchangeGhostBuffers.
using GhostExchange = std::function<void(const void* send, void* recv, std::size_t bytes_per_entry)>;

//! Neighbour statistics of the current grid (diagnostics for the benchmark floor).
struct NeighborStats {
    double candidates_per_particle{0}; //!< slots scanned by forEachNeighbor (its trimmed rows)
    double neighbors_per_particle{0};  //!< pairs with r < support
    double fluid_fraction{0};
};

class CudaFluidStepper {
public:
    //! `cfg` and `fp` as the CPU Simulation builds them (Simulation::fluidParams()).
    CudaFluidStepper(const Config& cfg, const FluidParams& fp, StepperOptions opt = {});
    ~CudaFluidStepper();
    CudaFluidStepper(const CudaFluidStepper&) = delete;
    CudaFluidStepper& operator=(const CudaFluidStepper&) = delete;

    //! Copy all fields of owned particles to the device (through pinned buffers), the solid
    //! fields too on a solid deck. The device order is the host order until the next
    //! rebuildNeighbors(). Throws if p.n_ghost > 0, or if p.solid_enabled differs from
    //! hasSolids().
    void upload(const Particles& p);
    //! Owned particles plus their ghosts (p.n_ghost > 0, as DomainComm::rebuildGhosts left
    //! them), the plan of that rebuild and the exchange that carries a refresh. Collective in
    //! effect: every rank's step() calls `exchange` at the same points.
    void upload(const Particles& p, const GhostPlan& plan, GhostExchange exchange);
    //! Copy all fields of the owned particles back (device order, ghosts left out); p gets
    //! n_owned = ownedSize(), n_ghost = 0, and solid_enabled = hasSolids() with the solid fields.
    void download(Particles& p) const;
    std::size_t size() const;       //!< owned + ghost slots on the device
    std::size_t ownedSize() const;  //!< owned particles
    //! A material of the deck is a solid: the solid fields and stages are on.
    bool hasSolids() const;

    // ---- stages of Simulation, same semantics, all on the device (asynchronous) ----
    void rebuildNeighbors();          //!< keys, radix sort by (cell, id), cell ranges, reorder
    void computeDensitySummation();   //!< rho of fluid = m W(0) + sum densityPair
    void computeWalls();              //!< fluid p from the EOS, then Adami walls (p, rho, m, v_noslip)
    //! a, drho of fluid (0 for walls); with solids Simulation::computeForces: the correction
    //! pass (computeSolidCorrection) and the fused pass (computeSolidForces). dt: the step's,
    //! after kickDrift(dt) (0: an evaluation; solids' wall friction acts only within a step).
    void computeForces(double dt = 0);
    //! First half of step(): vh, rhoh, x, predicted v, rho (fluids and solids move; fixed
    //! solids integrate their density only).
    void kickDrift(double dt);
    //! Last loop of step(): v, rho, p (without the solid correct stage).
    void finalKick(double dt);
    //! rebuild + (summation) + (solid predict, dt = 0) + walls + forces at the current state,
    //! like Simulation::evaluate().
    void evaluate();

    // ---- solid stages (solid_stages.hpp; throw std::logic_error on a deck without solids)
    //! Stage 1 (Simulation::computeSolidPredict). dt = 0: an evaluation (rho_half = rho);
    //! dt > 0: after kickDrift(dt) and the rebuild, with kickDrift's half-step density.
    void computeSolidPredict(double dt);
    void computeSolidCorrection(); //!< stage 2a: B of solids, Shepard wall stress
    //! Stage 2b: the fused pass (a, drho of all; ds, lambda of solids); dt as computeForces's.
    void computeSolidForces(double dt = 0);
    void computeSolidCorrect(double dt); //!< stage 3, after finalKick(dt): s, p, eps_p, yielded
    //! The half-step density of the last kickDrift (device order), as Simulation's rhoh: every
    //! slot, ghosts included (unlike download(), which keeps the owned ones).
    void downloadHalfStepDensity(std::vector<real>& rho_half) const;
    //! The half-kick velocity of the last kickDrift (device order, every slot), as Simulation's vh.
    void downloadHalfStepVelocity(std::vector<real>& vx, std::vector<real>& vy, std::vector<real>& vz) const;

    //! Run-time check over owned particles (synchronises).
    CheckResult check();
    //! Max |v|^2, |a|^2 over the moving particles (synchronises).
    StepMaxima maxima();
    //! Simulation::computeTimeStep on the device maxima (synchronises).
    double computeTimeStep(std::string& limiter);

    //! One whole step with time step dt (Simulation::step without the backup, the time
    //! bookkeeping and the dt-collapse check): kickDrift, check, rebuild, [density],
    //! [solid predict], walls, forces, finalKick, [solid correct], check + maxima. One
    //! synchronisation at the end.
    StepReport step(double dt);

    //! Wait for all queued device work.
    void synchronize() const;

    const StageTimes& stageTimes() const;
    void resetStageTimes();
    //! Switch the per-stage cudaEvents on or off (ignored in graph mode).
    void setTimeStages(bool on);
    //! Bytes of device memory this stepper allocated (fields, scratch, sort storage, grid).
    std::size_t deviceBytes() const;
    NeighborStats neighborStats();
    const StepperOptions& options() const;
    //! The force pass runs the LeanPairs body: lean_pairs asked for it, the packed pass on a
    //! grid of reach > 1, and leanPairsApply holds for the deck's parameters.
    bool leanPairs() const;

    struct Impl;

private:
    void uploadSlots(const Particles& p);
    std::unique_ptr<Impl> impl_;
};

//! The card's ceilings, measured: device-to-device copy bandwidth (bytes read + written) and
//! the rate of dependent-free FMA chains (2 flops per FMA) in float and double.
struct DeviceCeilings {
    double copy_bytes_per_s{0};
    double fp32_flops{0};
    double fp64_flops{0};
};
DeviceCeilings measureDeviceCeilings();

} // namespace amalgam::gpu
