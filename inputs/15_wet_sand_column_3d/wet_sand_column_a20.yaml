# Wet sand column: the dry-sand column of H/R = 2 (inputs/13_sand_column_3d/sand_column_a20.yaml,
# r0 = 0.1 m, H = 0.2 m, 3D) with an apparent (capillary) cohesion of 200 Pa. A vertical cut of
# this sand stands up to H_c ~ 4 c / (rho g) tan(45 + phi/2) = 6.4 cm, so the column still
# collapses, but the cohesion stops it early: the deposit is higher, steeper and shorter than
# the dry one (dry: runout (r_inf - r0)/r0 ~ 1.6 a^(1/2) = 2.26), and clods break off
# instead of grains.
#
# Shows: cohesion (gamma_dp > 0, the cone apex moves to p = -c cot(phi)), tension cracking at
# the apex rather than at p = 0.
# Run:   amalgam inputs/15_wet_sand_column_3d/wet_sand_column_a20.yaml          (~104k particles)
#        amalgam inputs/15_wet_sand_column_3d/wet_sand_column_a20.yaml --set materials.sand.solid.cohesion=1000
#        (the preset's 1 kPa: the column stands)
domain:
  dim: 3
  lower: [-0.42, -0.02, -0.42]
  upper: [0.42, 0.23, 0.42]
gravity: [0, -9.81, 0]
materials:
  sand:
    rest_density: 2200
    solid:
      preset: wet_sand           # E = 3.537e5 Pa, nu = 0.3, phi = 30 deg, cohesion 1 kPa (overridden)
      wall_friction_angle: 30    # the rough floor of the dry columns (Coulomb friction on the walls)
      cohesion: 200
bodies:
  - name: column
    kind: solid
    material: sand
    shape: {cylinder: {center: [0, 0, 0], radius: 0.1, length: 0.2, axis: y}}
  - name: floor
    kind: boundary
    material: sand
    shape:                         # a disc 3 layers thick, with a rim 3 layers high at its edge that
      union:                       # catches the odd grain sliding off (far outside the deposit)
        - cylinder: {center: [0, -0.015, 0], radius: 0.395, length: 0.015, axis: y}
        - difference:
            - cylinder: {center: [0, 0, 0], radius: 0.395, length: 0.015, axis: y}
            - cylinder: {center: [0, 0, 0], radius: 0.38, length: 0.015, axis: y}
sph:
  dx: 0.005
  h_factor: 1.3
  artificial_viscosity: {alpha: 0.1, beta: 0.0}
  density_diffusion: {delta: 0.0}
  artificial_stress: {epsilon: 0.3, n: 4}
time:
  end: 1.0
  output_interval: 0.02
output:
  dir: output/wet_sand_column_a20
  fields: [v, p, stress, eps_p, yielded, id, kind]
