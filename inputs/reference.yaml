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

bodies:                  # the scene: a list of bodies, sampled on a lattice of spacing sph.dx at
                         # domain.lower + (i + 1/2) dx. Where bodies overlap, the earlier one in this
                         # list takes the particle. Required: at least one body of kind fluid.
  - name: water          # label [text]. Default "body<i>" (i = position in the list). Unique
    kind: fluid          # fluid | boundary. Default fluid. Boundary particles form fixed walls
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
    hydrostatic: true    # start with hydrostatic pressure and density. Default false.
                         # Only for fluid bodies; needs nonzero gravity and `surface`
    surface: 2.0         # free-surface height, measured along -gravity [m], for the hydrostatic
                         # start. Default 0. Required when hydrostatic is true, and then not below
                         # the top of the body; must stay 0 when hydrostatic is false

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
                         # drho (density rate), m (mass), id (global id), kind (fluid/boundary),
                         # material (material index). Default [v, rho, p, id, kind, material]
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

checks:                  # safety checks that stop a run going wrong
  max_density_deviation: 0.5   # stop if |rho/rho0 - 1| exceeds this anywhere. Default 0.5. Allowed: (0, 1]
  min_dt_ratio: 1.0e-4   # stop if dt < min_dt_ratio * first dt. Default 1e-4. Allowed: [0, 1)
