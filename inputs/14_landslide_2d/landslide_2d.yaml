# Landslide (the paper's Fig. 2), 2D plane strain: a 1 m high bank of weak cohesive soil
# (phi = 25 deg, cohesion 200 Pa, rho0 = 1800) with a concave 51-degree slope face from (1.0, 1.0)
# down to (1.8, 0): the bank minus a disc of radius 1.577 m centred at (2.525, 1.4). The soil
# rests against a wall at x = 0 on a rough floor. The slope is steeper than this soil can
# hold (Taylor's stability number needs c ~ 1.2 kPa), so a wedge slides along a curved slip
# surface and runs out over the floor; colour by eps_p to see the slip band.
#
# Shows: elastoplastic soil with cohesion (Drucker-Prager, plane-strain cone of Bui et al.
# 2008), both return mappings, plastic strain output.
# Run:   amalgam inputs/14_landslide_2d/landslide_2d.yaml                 (~3.4k soil particles)
#        amalgam inputs/14_landslide_2d/landslide_2d.yaml --set sph.dx=0.01
# View:  output/landslide_2d/particles.xmf in ParaView, colour by eps_p.
domain:
  dim: 2
  lower: [-0.1, -0.1]
  upper: [4.1, 1.3]
gravity: [0, -9.81]
materials:
  soil:
    rest_density: 1800
    solid:
      preset: cohesive_soil      # E = 1.8e6 Pa, nu = 0.3 (c_P = 36.7 m/s); phi and cohesion below
      friction_angle: 25
      cohesion: 200
bodies:
  - name: walls
    kind: boundary
    material: soil
    shape:
      union:
        - box: {lower: [-0.06, -0.06], upper: [4.0, 0.0]}   # floor, 3 layers
        - box: {lower: [-0.06, 0.0], upper: [0.0, 1.2]}     # back wall
  - name: bank
    kind: solid
    material: soil
    shape:
      difference:
        - box: {lower: [0.0, 0.0], upper: [3.0, 1.0]}
        - cylinder: {center: [2.525, 1.4], radius: 1.577}
sph:
  dx: 0.02
  h_factor: 1.3
  artificial_viscosity: {alpha: 0.1, beta: 0.0}
  density_diffusion: {delta: 0.0}
  artificial_stress: {epsilon: 0.3, n: 4}
time:
  end: 3.0
  output_interval: 0.05
output:
  dir: output/landslide_2d
  fields: [v, p, stress, eps_p, yielded, id, kind]
