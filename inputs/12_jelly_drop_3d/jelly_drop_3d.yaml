# Deformable jelly (the paper's Fig. 4): three jelly cubes, 0.21 m on a side, dropped from
# 0.15 m onto a plane: left an elastic jelly (bounces and keeps its shape), middle a plastic
# jelly (phi = 10 deg, cohesion 2 kPa: dents and stays flattened a little), right a softer
# plastic jelly (cohesion 500 Pa: slumps into a mound). The floor is 3 layers of wall
# particles with a low rim. dx = 0.01: 27.8k solid + 28.3k wall particles = 56.1k (the paper: ~50k).
#
# Shows: elastic and elastoplastic solids (Drucker-Prager, return mapping), solids on walls,
# several solid materials in one scene. Colour by eps_p (plastic strain) or yielded.
# Run:   amalgam inputs/12_jelly_drop_3d/jelly_drop_3d.yaml
#        mpirun -np 4 amalgam inputs/12_jelly_drop_3d/jelly_drop_3d.yaml --set sph.dx=0.005   (8x the particles)
# View:  output/jelly_drop_3d/particles.xmf in ParaView (XDMF Reader), threshold kind >= 2.
domain:
  dim: 3
  lower: [-0.65, -0.04, -0.35]
  upper: [0.65, 0.6, 0.35]
gravity: [0, -9.81, 0]
materials:
  elastic:
    rest_density: 1000
    solid: {preset: elastic_jelly}                  # E = 1e5 Pa, nu = 0.3, never yields
  plastic:
    rest_density: 1000
    solid: {preset: plastic_jelly}                  # phi = 10 deg, cohesion 2 kPa
  soft:
    rest_density: 1000
    solid: {preset: plastic_jelly, cohesion: 500}   # yields at a quarter of the stress
bodies:
  - name: elastic_cube
    kind: solid
    material: elastic
    shape: {box: {lower: [-0.5, 0.15, -0.1], upper: [-0.29, 0.36, 0.11]}}
  - name: plastic_cube
    kind: solid
    material: plastic
    shape: {box: {lower: [-0.1, 0.15, -0.1], upper: [0.11, 0.36, 0.11]}}
  - name: soft_cube
    kind: solid
    material: soft
    shape: {box: {lower: [0.3, 0.15, -0.1], upper: [0.51, 0.36, 0.11]}}
  - name: floor                  # 3 layers, with a rim 3 layers high that catches what slides off
    kind: boundary
    material: elastic
    shape:
      union:
        - box: {lower: [-0.63, -0.03, -0.33], upper: [0.63, 0.0, 0.33]}
        - difference:
            - box: {lower: [-0.63, 0.0, -0.33], upper: [0.63, 0.03, 0.33]}
            - box: {lower: [-0.6, 0.0, -0.3], upper: [0.6, 0.03, 0.3]}
sph:
  dx: 0.01
  h_factor: 1.3
  artificial_viscosity: {alpha: 0.2, beta: 0.0}
  density_diffusion: {delta: 0.0}
  artificial_stress: {epsilon: 0.3, n: 4}
time:
  end: 1.5
  output_interval: 0.02
output:
  dir: output/jelly_drop_3d
  fields: [v, p, stress, eps_p, yielded, id, kind, material]
