# amalgam reference deck: lists EVERY key the reader knows, each with its meaning, unit,
# default and allowed range. It is also a small, valid 2D dam break:
#   a water column 1 m wide and 2 m high at rest in a 4 m x 4 m tank (open at the top) whose
#   walls are 3 particle layers thick (3 x dx = 0.15 m), made as a difference of two boxes.
#
# How to run:
#   amalgam check inputs/reference.yaml                 # load and check only, print the resolved deck
#   mpiexec -n 2 amalgam inputs/reference.yaml          # run it
#   amalgam inputs/reference.yaml --set sph.dx=0.025 --set time.end=0.5   # override keys
# An override is key.path=value; the value is YAML (--set gravity=[0,-9.81]); list entries
# are addressed by index (--set bodies[0].velocity=[1,0]); it replaces the whole value there.
#
# Rules that hold for the whole deck:
#   - SI units throughout (m, s, kg, Pa).
#   - Strict: an unknown or misspelt key, a wrong type, a value out of range or a
#     contradiction between keys stops the run before any particle is made, with file:line:col.
#   - "required" keys have no default; every other key may be left out.
#   - A vector is a list of `domain.dim` numbers ([x, y] in 2D, [x, y, z] in 3D). In 2D a
#     3-entry vector is accepted when its z is 0.
#   - tests/unit/test_deck.cpp loads this file in strict mode and checks that every key of the
#     reader appears here (the shapes not used by the scene are in the examples marked #@).

domain:                  # the simulation box; a particle leaving it stops the run
  dim: 2                 # spatial dimension. Required. Allowed: 2 or 3
  lower: [-0.15, -0.15]  # lower corner [m]. Required. Must be < upper in every dimension
  upper: [4.15, 4.5]     # upper corner [m]. Required. (0.5 m of head room above the 4 m walls)
  periodic: [false, false] # per axis: a particle leaving through upper re-enters at lower (and
                         # back); neighbour sums see across. Default: all false. One boolean per
                         # axis. A periodic extent must be a whole multiple of sph.dx and at
                         # least 5 h (twice the halo: kernel support 2h plus a skin of h/2)

gravity: [0.0, -9.81]    # body acceleration [m/s^2]. Default: zero vector. Any finite numbers

materials:               # name -> properties. Required: at least one. Names: letters, digits, _ and -,
                         # starting with a letter or _; each name once. Bodies refer to them by name.
  water:
    rest_density: 1000   # rest density rho0 [kg/m^3]. Default 1000. Must be > 0
    sound_speed: 45      # artificial speed of sound c0 [m/s] of the Tait equation of state. Required.
                         # Must be > 0. Rule of thumb: >= 10 x the largest flow speed (here
                         # sqrt(2 g H) = 6.3 m/s) so density varies by about 1 %
    viscosity: 1.0e-3    # dynamic viscosity mu [Pa s]. Default 0 (inviscid). Must be >= 0
    gamma: 7             # Tait exponent: p = rho0 c0^2 / gamma ((rho/rho0)^gamma - 1).
                         # Default 7. Allowed: [1, 20]
  jelly:                 # a solid material: it has a `solid` section (Drucker-Prager elastoplastic)
    rest_density: 1000
    # sound_speed may be left out for a solid: it defaults to the bulk wave speed sqrt(K / rho0)
    solid:
      preset: elastic_jelly   # starting constants: none | elastic_jelly | plastic_jelly | dry_sand_20 |
                              # dry_sand_30 | dry_sand_40 | wet_sand | cohesive_soil. Default none.
                              # Every key below overrides the preset. elastic_jelly: E 1e5, nu 0.3, no
                              # yield; plastic_jelly: phi 10, cohesion 2 kPa; dry_sand_*: E 3.537e5,
                              # nu 0.3, phi 20/30/40, no cohesion; wet_sand: phi 30, cohesion 1 kPa;
                              # cohesive_soil: E 1.8e6, phi 20, cohesion 5 kPa
      youngs_modulus: 1.0e5   # Young's modulus E [Pa]. Must be > 0. K = E/(3(1-2nu)), G = E/(2(1+nu))
      poisson_ratio: 0.3      # Poisson ratio nu. Allowed: (-1, 0.5). The time step follows the P-wave
                              # speed sqrt((K + 4G/3)/rho0); see checks.min_time_step
      friction_angle: 0       # Drucker-Prager friction angle phi [degrees]. Allowed: [0, 89]
      dilatancy_angle: 0      # dilatancy angle psi [degrees] (0 in the paper). Allowed: [0, 89]
      cohesion: 0             # cohesion k_c [Pa]. >= 0
      cone: auto              # Drucker-Prager fit to Mohr-Coulomb: auto (2D: plane_strain, Bui et al.
                              # 2008; 3D: compression, Chen et al. 2012) | compression | plane_strain |
                              # extension. Default auto
      plasticity: false       # flow rule (plastic multiplier of eq. 6 in the stress rate). Default false
      tension_cracking: false # return mapping (9)-(10): pressure shifted to the cone apex. Default false
      stress_scaling: false   # return mapping (11)-(13): deviator scaled back onto the cone. Default false
      kernel_correction: true # first-order kernel gradient correction B = (sum_j V_j (x_j - x_i) (x) gradW_ij)^-1
                              # in the velocity gradient and in the stress terms between solids (and walls):
                              # exact for linear fields also at free surfaces, so a rigid rotation strains
                              # nothing and a thin plate keeps its bending stiffness. Default true;
                              # false: the plain SPH sums (falls back to them where M is near singular)
      wall_friction_angle: 0  # Coulomb friction of this solid against wall particles [degrees]; 0 = off
                              # (default). Not in the paper: a boundary condition for rough floors. Where
                              # a wall pushes a solid particle with normal acceleration a_n, the wall
                              # traction tangential to that push is held to tan(angle) |a_n| (the
                              # deviatoric wall stress counts towards it), and a particle that this
                              # bound can stop within the step sticks. Allowed: [0, 89]

bodies:                  # the scene: a list of bodies, sampled on a lattice of spacing sph.dx at
                         # domain.lower + (i + 1/2) dx. Where bodies overlap, the earlier one in this
                         # list takes the particle. Required: at least one body of kind fluid or
                         # solid.
  - name: water          # label [text]. Default "body<i>" (i = position in the list). Unique
    kind: fluid          # fluid | boundary | solid. Default fluid. Boundary particles form fixed walls;
                         # a solid body needs a material with a `solid` section
    material: water      # the name of a material defined above. Required
    shape:               # the region the body fills. Required. Exactly one of:
                         #   box:        {lower: vector, upper: vector}      lower < upper per dim [m]
                         #   sphere:     {center: vector, radius: > 0}       [m]; a disc in 2D
                         #   cylinder:   {center: vector, radius: > 0, length: > 0, axis: x|y|z}
                         #               center is the centre of the base disc [m]; length runs
                         #               along +axis [m]; axis default z. In 2D a cylinder is a
                         #               disc: length (default 0, >= 0) and axis are ignored
                         #   union:      [shape, ...]        inside any of 1 or more shapes
                         #   difference: [shape, shape, ...] inside the first, outside the others
                         # union and difference nest freely. The shape's bounding box must lie
                         # inside the domain (for a difference: the first shape's box).
      box:
        lower: [0.0, 0.0]   # lower corner [m]. Required. Must be < upper in every dimension
        upper: [1.0, 2.0]   # upper corner [m]. Required
    velocity: [0.0, 0.0] # initial velocity [m/s]. Default zero. Boundary bodies stay at rest
    hydrostatic: true    # start at rest under gravity. Default false. Fluid and solid bodies;
                         # needs nonzero gravity and `surface`. A fluid gets p = rho0 g depth; a
                         # solid the geostatic (at-rest) stress sigma = -rho0 g depth (K0 I +
                         # (1 - K0) g^ g^), K0 = nu / (1 - nu) (a laterally confined elastic layer
                         # under its own weight), p = rho0 g depth (1 + 2 K0) / 3; both with the
                         # Tait density of their p. depth = surface - height along -gravity, so
                         # the state is the static one of a layer whose top is normal to gravity.
                         # Where that state lies outside the yield cone (2D plane-strain cone with
                         # phi below 34 deg at nu = 0.3) the first evaluation maps it onto
                         # the cone
    surface: 2.0         # free-surface height, measured along -gravity [m], for the hydrostatic
                         # start. Default 0. Required when hydrostatic is true, and then not below
                         # the top of the body; must stay 0 when hydrostatic is false

  - name: block          # an elastic jelly block resting on the floor at the far end of the tank
    kind: solid
    material: jelly
    shape: {box: {lower: [3.5, 0.0], upper: [3.9, 0.3]}}
    fixed: false         # a solid body held at rest (a clamp: it carries stress but never moves).
                         # Default false. Only for kind: solid

  - name: walls
    kind: boundary
    material: water
    shape:
      difference:        # the outer box minus the inner one: the bottom and two side walls
        - box:
            lower: [-0.15, -0.15]
            upper: [4.15, 4.0]
        - box:           # the inside of the tank, reaching above the walls: open at the top
            lower: [0.0, 0.0]
            upper: [4.0, 4.5]
    velocity: [0.0, 0.0]
    hydrostatic: false
    surface: 0.0

# Shape examples, one per line after "#@". Any of them may replace the water column's shape
# (the test loads this deck with --set bodies[0].shape=<example> for each of them):
#@ {sphere: {center: [2.0, 1.0], radius: 0.5}}
#@ {cylinder: {center: [2.0, 1.0, 0.0], radius: 0.5, length: 1.0, axis: z}}
#@ {union: [{box: {lower: [0.0, 0.0], upper: [1.0, 2.0]}}, {sphere: {center: [2.0, 0.5], radius: 0.4}}]}
#@ {difference: [{box: {lower: [0.0, 0.0], upper: [1.0, 2.0]}}, {cylinder: {center: [0.5, 1.0], radius: 0.2}}]}

sph:                     # discretisation
  dx: 0.05               # lattice spacing = initial particle spacing [m]. Required. Must be > 0 and
                         # leave at least 4 particles across the domain in every dimension
  h_factor: 1.3          # smoothing length h = h_factor * dx; kernel support radius 2h.
                         # Default 1.3. Allowed: (0.5, 3]
  kernel: wendland_c2    # smoothing kernel: wendland_c2 | cubic_spline. Default wendland_c2
  density: continuity    # density update: continuity (integrate drho/dt) | summation (sum m W).
                         # Default continuity
  artificial_viscosity:  # Monaghan artificial viscosity
    alpha: 0.1           # linear term. Default 0.1. Allowed: [0, 5]
    beta: 0.0            # quadratic term. Default 0. Allowed: [0, 10]
  density_diffusion:     # Molteni-Colagrossi density diffusion term
    delta: 0.1           # coefficient (0 = off). Default 0.1. Allowed: [0, 1]
  boundary: adami        # wall method: adami (Adami, Hu & Adams 2012). Default adami
  artificial_stress:     # Monaghan (2000) artificial stress against the tensile instability (solids only)
    epsilon: 0.3         # strength. Default 0.3 (0 = off). Allowed: [0, 1]
    n: 4                 # exponent of (W(r)/W(dx)). Default 4. Whole number in [1, 8]

time:                    # time stepping
  end: 1.0               # simulated end time [s]. Required. Must be > 0
  output_interval: 0.05  # simulated time between outputs [s] (0 = first and last only).
                         # Default 0. Allowed: [0, time.end]
  cfl:                   # time-step limits; dt is the smallest of them and dt_max
    acoustic: 0.25       # dt <= C h / (c0 + |v|max). Default 0.25. Allowed: (0, 1]
    force: 0.25          # dt <= C sqrt(h / |a|max). Default 0.25. Allowed: (0, 1]
    viscous: 0.125       # dt <= C h^2 rho / mu. Default 0.125. Allowed: (0, 1]
  dt_max: 1.0            # largest time step [s]. Default 1. Must be > 0
  max_steps: 0           # stop after this many steps (0 = unlimited). Default 0. Whole number >= 0

output:                  # particle output (HDF5 + XDMF for ParaView)
  dir: output            # output folder, relative to the working directory. Default output. Non-empty
  prefix: particles      # file name prefix: <dir>/<prefix>_<step>.h5. Default particles.
                         # A plain name without '/'
  fields: [v, rho, p, id, kind, material]
                         # fields written besides the position, each at most once. Allowed names:
                         # v (velocity), rho (density), p (pressure), a (acceleration),
                         # drho (density rate), m (mass), id (global id), kind (0 fluid, 1 boundary,
                         # 2 solid, 3 fixed solid), material (material index); with a solid material
                         # also stress (deviatoric stress s, N x 6: xx xy xz yy yz zz, XDMF Tensor6;
                         # the Cauchy stress is -p I + s), eps_p (accumulated plastic strain) and
                         # yielded (1 where the solid yielded in the last step).
                         # Default [v, rho, p, id, kind, material]
  precision: float32     # floating-point size of the written fields: float32 | float64.
                         # Default float32 (checkpoints are always float64)

checkpoint:              # restart files
  interval: 0.5          # simulated time between checkpoints [s] (0 = at the end only). Default 0. >= 0
  wall_interval: 0       # wall-clock seconds between checkpoints (0 = off). Default 0. >= 0
  keep_previous: true    # keep the previous checkpoint as .prev. Default true. true | false

run:                     # run control
  wall_limit: 0          # wall-clock seconds after which the run checkpoints and stops (0 = none).
                         # Default 0. >= 0
  stop_file: STOP        # if a file of this name appears in output.dir, checkpoint and stop.
                         # Default STOP. A plain name without '/'
  progress_interval: 2   # wall-clock seconds between progress lines. Default 2. >= 0

parallel:                # MPI domain decomposition (one box per rank, recursive coordinate bisection)
  rebalance_factor: 1.1  # recompute the boxes when the largest rank's load exceeds this times the
                         # mean load per rank; the load is the particle count weighted by kind (wall
                         # particles by wall_cost, or by the measured costs with measure_cost).
                         # Default 1.1. >= 1
  wall_cost: 0.15        # work of a wall particle relative to a fluid one, which the boxes balance
                         # (measured 0.06-0.2: lower it when wall-heavy ranks wait for the others).
                         # Default 0.15. Allowed: (0, 10]
  measure_cost: true     # every 50 steps fit the work per particle of each kind from the ranks'
                         # measured compute times, and rebalance by it (the boxes then depend on
                         # timings; the results do not). Default true. true | false
  balance_work: true     # CPU path: each particle also weighs its own work, the pairs its force or
                         # wall pass evaluated, carried with it when it migrates (the boxes then
                         # follow where the neighbours are; the results do not). Default true.
                         # true | false
  overlap: true          # on several ranks (CPU path), the wall, force and solid passes run the
                         # particles that read no ghost while their ghost refresh is in flight,
                         # the rest after it (same results, bitwise). Default true. true | false

gpu:                     # how the CUDA kernels run (amalgam --device cuda; the CPU path ignores it)
  loop: auto             # thread mapping of the fluid force pass: auto (packed in a single
                         # precision build, queued in double: the faster of the two), queued (cell
                         # tasks, pairs queued per lane), packed (queued, pairs read interleaved
                         # copies: +48 B per particle in single, +96 in double), tasks (cell
                         # tasks), plain (one thread per particle). Solid decks: plain = per
                         # particle, else cell tasks. Default auto. auto | queued | packed | tasks | plain
  fast_math: false       # kernels with approximate division and square root (single precision
                         # builds; in double the same code). Default false. true | false
  kind_tasks: true       # cell tasks of one kind's slots (walls apart from the rest): the same
                         # results, ~13 B per particle. Default true. true | false
  queued_solid: true     # a solid deck's force pass queues each lane's neighbours: the same
                         # results, faster. Default true. true | false
  chunked_reorder: true  # scenes up to 2^19 particles reorder fields eight per launch (64 B per
                         # particle of scratch): the same results. Default true. true | false
  dynamic_tasks: true    # decks without solids: warps take cell tasks from a counter instead of
                         # in turn: the same results, faster. Default true. true | false
  cell_reach: 3          # decks without solids: device cells of support / cell_reach, each lane
                         # scanning its own trimmed rows (fewer candidates; sums to the GPU
                         # tolerance of the CPU's). Default 3. 1 | 2 | 3

checks:                  # safety checks that stop a run going wrong
  max_density_deviation: 0.5   # stop if |rho/rho0 - 1| exceeds this anywhere (solids with tension
                               # cracking: only rho/rho0 - 1, compression; grains that fly off lose
                               # density harmlessly). Default 0.5. Allowed: (0, 1]
  min_dt_ratio: 1.0e-4   # stop if dt < min_dt_ratio * first dt. Default 1e-4. Allowed: [0, 1)
  min_time_step: 1.0e-8  # refuse (before any particle is made) a deck whose stiffest solid needs an
                         # acoustic time step below this [s]. Default 1e-8. Must be > 0
  thin_walls: warn       # a wall next to the initial fluid or solid thinner than the kernel support
                         # needs lets fluid leak through: warn (print where), error (stop before the
                         # first step) or off. Default warn. warn | error | off
  gpu_backup_interval: 200  # on the GPU, copy the state to the host every this many steps (and at
                         # outputs), so a failing run keeps a state at most this old as its last
                         # good state (0: outputs only). Default 200. Whole number >= 0
