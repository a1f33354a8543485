# SPHERIC Test 2: 3D dam break with a box obstacle (Kleefsman et al. 2005; validation.md 1.4).
# Tank 3.22 x 1 x 1 m (walls 0.08 m thick: 4 layers at
# dx = 0.02, one kernel support; open top), water column x in [1.992, 3.22],
# (at a coarser dx the walls are thinner than the support and water leaks through them:
# make them 4 dx thick, as tests/gpu/spheric_deck.hpp does; checks.thin_walls warns)
# full width, 0.55 m deep; box obstacle [0.6635, 0.8245] x [0.2955, 0.6985] x [0, 0.161] m.
#
# Shows: the 3D fluid path against the experiment (tests/validation "[spheric]": water height
# H4 and the impact time at sensor P1); used by the benchmarks (Wendland kernel, h = 2 dx so
# the support is 4 spacings and a particle has about 270 neighbours).
# Run:   amalgam inputs/03_dambreak_3d_spheric/dambreak_3d.yaml       (dx = 0.02, ~80k particles)
#        mpirun -np 4 amalgam inputs/03_dambreak_3d_spheric/dambreak_3d.yaml --set sph.dx=0.01
domain:
  dim: 3
  lower: [-0.08, -0.08, -0.08]
  upper: [3.30, 1.08, 1.2]
gravity: [0, 0, -9.81]
materials:
  water:
    rest_density: 1000
    sound_speed: 23.2            # 10 sqrt(g H), H = 0.55 m
    viscosity: 0.0
bodies:
  - name: column
    kind: fluid
    material: water
    shape: {box: {lower: [1.992, 0, 0], upper: [3.22, 1, 0.55]}}
    hydrostatic: true
    surface: 0.55
  - name: tank_and_obstacle
    kind: boundary
    material: water
    shape:
      union:
        - difference:
            - box: {lower: [-0.08, -0.08, -0.08], upper: [3.30, 1.08, 1.0]}
            - box: {lower: [0, 0, 0], upper: [3.22, 1, 1.1]}
        - box: {lower: [0.6635, 0.2955, 0], upper: [0.8245, 0.6985, 0.161]}
sph:
  dx: 0.02
  h_factor: 2.0
  kernel: wendland_c2
  density: continuity
  # alpha 0.02: with h = 2 dx, alpha = 0.1 acts as a kinematic viscosity alpha c h / 10 of
  # 0.012 m^2/s at dx = 0.025 and slows the surge: P1 on the obstacle rose 16 % late (0.4675 s
  # against 0.402); at 0.02 it rises 8-9 % late at dx = 0.035-0.025, H4 within 5 %
  artificial_viscosity: {alpha: 0.02, beta: 0.0}
  density_diffusion: {delta: 0.1}
time:
  end: 1.5
  output_interval: 0.05
output:
  dir: output/dambreak_3d
  fields: [v, rho, p, id, kind]
