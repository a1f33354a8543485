// SPDX-License-Identifier: BSD-3-Clause
//! \file config.hpp
//! \brief The resolved run configuration: every deck key, defaults filled in, checked.
//!
//! Produced by `amalgam::loadDeck` (src/deck/); consumed by the scene builder, the solver and
//! the writers. Units are SI throughout. The reference deck `inputs/reference.yaml` documents
//! every key; a test loads it in strict mode so this struct, the parser and the docs agree.
#pragma once

#include <amalgam/core/types.hpp>
#include <amalgam/scene/shape.hpp>

#include <array>
#include <string>
#include <vector>

namespace amalgam {

enum class KernelType { CubicSpline, WendlandC2 };
enum class DensityMethod { Continuity, Summation };
enum class BodyKind { Fluid, Boundary, Solid };
enum class OutputPrecision { Float32, Float64 };

struct DomainConfig {
    int dim{2};            //!< domain.dim: 2 or 3 (required)
    Vec3 lower{}, upper{}; //!< domain.lower / domain.upper [m] (required); particles leaving stop the run
    //! domain.periodic: per axis; a periodic axis wraps particles from upper back to lower
    std::array<bool, 3> periodic{false, false, false};
};

//! materials.<name>.solid: the elastoplastic (Drucker-Prager) part of a material.
struct SolidMaterialConfig {
    bool enabled{false};          //!< the material has a `solid` section
    std::string preset{"none"};   //!< solid.preset: none | elastic_jelly | plastic_jelly | dry_sand_20 | dry_sand_30 | dry_sand_40 | wet_sand | cohesive_soil
    real youngs_modulus{1e5};     //!< solid.youngs_modulus E [Pa]
    real poisson_ratio{0.3};      //!< solid.poisson_ratio nu, in (-1, 0.5)
    real friction_angle{0};       //!< solid.friction_angle phi [degrees]
    real dilatancy_angle{0};      //!< solid.dilatancy_angle psi [degrees]
    real cohesion{0};             //!< solid.cohesion k_c [Pa]
    std::string cone{"auto"};     //!< solid.cone: auto (2D plane strain, 3D compression) | compression | plane_strain | extension
    bool plasticity{false};       //!< solid.plasticity: flow rule (lambda_dot term of eq. 5)
    bool tension_cracking{false}; //!< solid.tension_cracking: return mapping (9)-(10)
    bool stress_scaling{false};   //!< solid.stress_scaling: return mapping (11)-(13)
    bool kernel_correction{true}; //!< solid.kernel_correction: first-order kernel gradient correction (velocity gradient, stress terms)
    real wall_friction_angle{0};  //!< solid.wall_friction_angle: Coulomb friction against walls [degrees], 0 = off
};

struct MaterialConfig {
    std::string name;
    real rest_density{1000};  //!< materials.<name>.rest_density [kg/m^3]
    real sound_speed{0};      //!< materials.<name>.sound_speed [m/s] (required, > 0)
    real viscosity{0};        //!< materials.<name>.viscosity, dynamic [Pa s]
    real gamma{7};            //!< materials.<name>.gamma, Tait exponent
    SolidMaterialConfig solid; //!< materials.<name>.solid (absent: not a solid)
};

struct BodyConfig {
    std::string name;     //!< bodies[i].name
    BodyKind kind{BodyKind::Fluid}; //!< bodies[i].kind: fluid | boundary | solid
    bool fixed{false};    //!< bodies[i].fixed: a solid body held at rest (a clamp)
    int material{0};      //!< index into materials (deck gives the name)
    Shape shape;          //!< bodies[i].shape
    Vec3 velocity{};      //!< bodies[i].velocity [m/s]
    bool hydrostatic{false}; //!< bodies[i].hydrostatic: start with hydrostatic pressure/density
    real surface{0};      //!< bodies[i].surface: free-surface height along -gravity [m] (hydrostatic)
};

struct SphConfig {
    real dx{0};                 //!< sph.dx: lattice spacing [m] (required)
    real h_factor{1.3};         //!< sph.h_factor: h = h_factor * dx; kernel support radius 2h
    KernelType kernel{KernelType::WendlandC2}; //!< sph.kernel: wendland_c2 | cubic_spline
    DensityMethod density{DensityMethod::Continuity}; //!< sph.density: continuity | summation
    real av_alpha{0.1};         //!< sph.artificial_viscosity.alpha
    real av_beta{0.0};          //!< sph.artificial_viscosity.beta
    real delta{0.1};            //!< sph.density_diffusion.delta (0 = off); Molteni-Colagrossi term
    std::string boundary{"adami"}; //!< sph.boundary: wall method (adami: Adami, Hu & Adams 2012)
    real as_epsilon{0.3};       //!< sph.artificial_stress.epsilon (Monaghan 2000; 0 = off; solids only)
    int as_n{4};                //!< sph.artificial_stress.n: exponent of (W(r)/W(dx))
};

struct TimeConfig {
    real end{0};                //!< time.end [s] (required)
    real output_interval{0};    //!< time.output_interval [s] (0 = only first and last)
    real cfl_acoustic{0.25};    //!< time.cfl.acoustic: dt <= C h / (c + |v|max)
    real cfl_force{0.25};       //!< time.cfl.force: dt <= C sqrt(h / |a|max)
    real cfl_viscous{0.125};    //!< time.cfl.viscous: dt <= C h^2 rho / mu
    real dt_max{1};             //!< time.dt_max [s]
    long max_steps{0};          //!< time.max_steps (0 = unlimited)
};

struct OutputConfig {
    std::string dir{"output"};     //!< output.dir (relative to the working directory)
    std::string prefix{"particles"}; //!< output.prefix
    std::vector<std::string> fields{"v", "rho", "p", "id", "kind", "material"}; //!< output.fields (position always)
    OutputPrecision precision{OutputPrecision::Float32}; //!< output.precision: float32 | float64
};

struct CheckpointConfig {
    real interval{0};        //!< checkpoint.interval: simulated time between checkpoints (0 = end only)
    real wall_interval{0};   //!< checkpoint.wall_interval: wall seconds between checkpoints (0 = off)
    bool keep_previous{true}; //!< checkpoint.keep_previous: keep the previous checkpoint as .prev
};

struct RunConfig {
    real wall_limit{0};          //!< run.wall_limit: wall seconds, then checkpoint and stop (0 = none)
    std::string stop_file{"STOP"}; //!< run.stop_file: if this file appears in output.dir, checkpoint and stop
    real progress_interval{2};   //!< run.progress_interval: wall seconds between progress lines
};

struct ParallelConfig {
    //! parallel.rebalance_factor: recompute the decomposition when the max/mean load per rank
    //! (owned particles weighted by kind: wall_cost, or the measured costs) exceeds this (>= 1)
    real rebalance_factor{1.1};
    //! parallel.wall_cost: the work of one wall (boundary) particle relative to a fluid one, for
    //! the bisection and the rebalance test (a wall particle runs one neighbour loop that reads
    //! few fields; measured 0.06-0.2 of a fluid particle, depending on the scene)
    real wall_cost{0.15};
    //! parallel.measure_cost: every 50 steps (first after 4), fit the work per particle of each
    //! kind from the ranks' measured compute times and rebalance when the boxes, weighed by
    //! it, exceed rebalance_factor (the decomposition then depends on timings; the results do
    //! not, since neighbour sums run in (cell, id) order on any layout)
    bool measure_cost{true};
    //! parallel.balance_work: on the CPU path, each particle also weighs its own work, the
    //! pairs its force or wall pass evaluated (kind weight x (pairs + 1) / (kind mean + 1)),
    //! carried with it through migrations; false: the kind weights alone
    bool balance_work{true};
    //! parallel.overlap: on several ranks (CPU), the wall, force and solid passes start their
    //! ghost refresh, run the particles whose sums reach no ghost while it is in flight, then
    //! finish it and run the rest (the results are the same bits either way)
    bool overlap{true};
};

struct ChecksConfig {
    real max_density_deviation{0.5}; //!< checks.max_density_deviation: stop if |rho/rho0 - 1| exceeds
    real min_dt_ratio{1e-4};         //!< checks.min_dt_ratio: stop if dt < ratio * first dt
    real min_time_step{1e-8};        //!< checks.min_time_step [s]: a deck whose stiffest material needs a smaller step is refused
    //! checks.thin_walls: what to do when a wall next to the initial fluid or solid is thinner
    //! than the kernel support needs (fluid then leaks through it): "warn", "error" or "off"
    enum class ThinWalls { Warn, Error, Off } thin_walls{ThinWalls::Warn};
    //! checks.gpu_backup_interval: on the GPU, copy the state to the host every this many steps
    //! (besides outputs and checkpoints), so that a failing run keeps a state at most this many
    //! steps old as its last good state; 0: only at outputs and checkpoints
    long gpu_backup_interval{200};
};

//! gpu: how the CUDA kernels run (used with --device cuda; the CPU path ignores it)
struct GpuConfig {
    //! gpu.loop: thread mapping of the fluid force pass: "auto" (default: packed in a single
    //! precision build, queued in double, the faster of the two on an H200 at 1M and 5M
    //! particles), "queued" (cell tasks, each lane's pairs queued), "packed" (queued pairs read
    //! interleaved copies: +48 B per particle in single, +96 in double), "tasks" (cell tasks, no
    //! queue) or "plain" (one thread per particle). Solid decks run their own force pass (per
    //! particle for "plain", cell tasks otherwise).
    enum class Loop { Auto, Queued, Packed, Tasks, Plain } loop{Loop::Auto};
    //! gpu.fast_math: the neighbour and solid kernels built with approximate division and
    //! square root (single precision only; in double it is the same code)
    bool fast_math{false};
    //! gpu.kind_tasks: the cell-task passes walk tasks of one kind's slots (walls for the wall
    //! pass, the rest for density and forces) instead of tasks of all slots: the same sums,
    //! the same bits, about 13 B per particle (StepperOptions::kind_tasks)
    bool kind_tasks{true};
    //! gpu.queued_solid: a solid deck's fused force pass queues each lane's neighbours (the
    //! fluid's queued loop) instead of the pair body under the cut-off test; the same bits
    //! (StepperOptions::queued_solid)
    bool queued_solid{true};
    //! gpu.chunked_reorder: scenes up to 2^19 particles reorder their fields at each rebuild
    //! eight per launch (small scenes are launch-bound), through 64 B per particle of scratch;
    //! the same bits (StepperOptions::fused_gather_max)
    bool chunked_reorder{true};
    //! gpu.dynamic_tasks: on a deck without solids, each warp of a cell-task pass takes its next
    //! task from a counter instead of every nwarps-th task; the same bits
    //! (StepperOptions::dynamic_tasks). Default true: 1.14x / 1.07x on the SPHERIC benchmark at
    //! 4.93M / 1M particles (single, packed, H100), 1.08x at 4.93M in double (queued). Solid
    //! decks keep the static order (the Table 2 scenes ran 1.07-1.17x slower with the counter)
    bool dynamic_tasks{true};
    //! gpu.cell_reach: on a deck without solids, the device grid has cells of support /
    //! cell_reach (1, 2 or 3) and the cell-task passes walk strips of slots, each lane its own
    //! trimmed rows (StepperOptions::cell_reach): fewer candidates per particle, other sums than
    //! the CPU's cells of the support (to the GPU tolerance). Default 3: on the SPHERIC
    //! benchmark (H100, session 20) 1.05x over 2 at 4.93M particles in single (packed; the
    //! same at 1M), 1.04x in double (queued); 2 was 1.20x over 1. Solid decks use 1.
    int cell_reach{3};
};

struct Config {
    DomainConfig domain;
    Vec3 gravity{};                 //!< gravity [m/s^2]
    std::vector<MaterialConfig> materials;
    std::vector<BodyConfig> bodies;
    SphConfig sph;
    TimeConfig time;
    OutputConfig output;
    CheckpointConfig checkpoint;
    RunConfig run;
    ChecksConfig checks;
    ParallelConfig parallel;
    GpuConfig gpu;

    std::string deck_path;      //!< file the deck came from
    std::string resolved_yaml;  //!< the fully resolved deck (defaults included), as YAML text
};

} // namespace amalgam
