# Hydrostatic tank at rest (validation.md 1.1): a 1 m deep, 1 m wide water column in a closed
# tank, started with the hydrostatic density; after settling, p(y) = rho g (H - y).
#
# Shows: the wall method (Adami et al. 2012) gives a hydrostatic pressure at the walls and
# keeps the column at rest; the density diffusion term with hydrostatic correction does
# not drift.
# Run:   amalgam inputs/02_hydrostatic_2d/hydrostatic_2d.yaml
# Check: tests/validation (label validation;fluid) compares p with rho g (H - y) in the bulk.
domain:
  dim: 2
  lower: [-0.075, -0.075]
  upper: [1.075, 1.5]
gravity: [0, -9.81]
materials:
  water:
    rest_density: 1000
    sound_speed: 31.3            # 10 sqrt(g H)
    viscosity: 0.0
bodies:
  - name: water
    kind: fluid
    material: water
    shape: {box: {lower: [0, 0], upper: [1, 1]}}
    hydrostatic: true
    surface: 1.0
  - name: tank
    kind: boundary
    material: water
    shape:
      difference:
        - box: {lower: [-0.075, -0.075], upper: [1.075, 1.3]}
        - box: {lower: [0, 0], upper: [1, 1.4]}
sph:
  dx: 0.025
  h_factor: 1.3
  kernel: wendland_c2
  density: continuity
  artificial_viscosity: {alpha: 0.1, beta: 0.0}
  density_diffusion: {delta: 0.1}
time:
  end: 3.0
  output_interval: 0.1
output:
  dir: output/hydrostatic_2d
  fields: [v, rho, p, id, kind]
