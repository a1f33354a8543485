# Rotating elastic square (the paper's Fig. 3, a rotating cube, here in 2D plane strain): a
# free 0.2 m x 0.2 m elastic jelly square spins about its centre at omega = 5 rad/s with no
# gravity. With the Jaumann (objective) stress rate the square turns as a body and its corner
# particles stay attached to their neighbours; a non-objective rate would stretch the corners
# off. One turn takes 2 pi / omega = 1.257 s.
#
# Shows: objectivity of the stress rate, artificial stress under the centrifugal tension.
# Run:   amalgam inputs/11_rotating_square_2d/rotating_square_2d.yaml
#        (the deck starts the square at rest: a body velocity is uniform; the rotation
#        v = omega e_z x (x - x_c) is set by the validation test after initialize())
# Validation (tests/validation/test_solid_validation.cpp, [solid][rotating]): the largest
# change of distance between a corner particle and its initial neighbours over one turn.
domain:
  dim: 2
  lower: [-0.3, -0.3]
  upper: [0.3, 0.3]
gravity: [0, 0]
materials:
  jelly:
    rest_density: 1000
    solid: {preset: elastic_jelly}   # E = 1e5 Pa, nu = 0.3: c_P = 11.6 m/s
bodies:
  - name: square
    kind: solid
    material: jelly
    shape: {box: {lower: [-0.1, -0.1], upper: [0.1, 0.1]}}
sph:
  dx: 0.01
  h_factor: 1.3
  artificial_viscosity: {alpha: 0.1, beta: 0.0}
  density_diffusion: {delta: 0.0}
  artificial_stress: {epsilon: 0.3, n: 4}
time:
  end: 1.2566
  output_interval: 0.02
output:
  dir: output/rotating_square_2d
  fields: [v, p, stress, id]
