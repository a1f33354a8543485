# 2D dam break (Martin & Moyce 1952, n^2 = 2): a water column a = 1 m wide and 2a high
# collapses along a dry bed. The default scene of the README.
#
# Shows: WCSPH with Tait EOS, Adami wall particles, artificial viscosity, adaptive dt.
# Run:   amalgam inputs/01_dambreak_2d/dambreak_2d.yaml
#        mpirun -np 2 amalgam inputs/01_dambreak_2d/dambreak_2d.yaml
# View:  open output/dambreak_2d/particles.xmf in ParaView ("XDMF Reader").
# Validation (tests/validation): the surge front z(t)/a against Martin & Moyce for
# T = t sqrt(2 g / a) <= 3, run at dx = 0.02 with `--set sph.dx=0.02`.
domain:
  dim: 2
  lower: [-0.075, -0.075]      # walls are 3 layers of boundary particles outside [0, 5] x [0, 3]
  upper: [5.075, 4.0]
gravity: [0, -9.81]
materials:
  water:
    rest_density: 1000
    sound_speed: 62.6            # 10 sqrt(2 g H), H = 2 m: Mach <= 0.1
    viscosity: 0.0
bodies:
  - name: column
    kind: fluid
    material: water
    shape: {box: {lower: [0, 0], upper: [1, 2]}}
    hydrostatic: true
    surface: 2.0
  - name: tank
    kind: boundary
    material: water
    shape:
      difference:
        - box: {lower: [-0.075, -0.075], upper: [5.075, 3.0]}
        - box: {lower: [0, 0], upper: [5, 3.1]}
sph:
  dx: 0.025
  h_factor: 1.3
  kernel: wendland_c2
  density: continuity
  artificial_viscosity: {alpha: 0.1, beta: 0.0}
  density_diffusion: {delta: 0.1}
time:
  end: 1.0
  output_interval: 0.02
output:
  dir: output/dambreak_2d
  fields: [v, rho, p, id, kind]
