# Oscillating cantilever plate (Gray, Monaghan & Swift 2001; validation.md 2.1), 2D plane strain.
# A plate L = 0.2 m long and H = 0.02 m thick (H/dx = 10) is clamped at x = 0: its continuation
# x in [-0.012, -0.002] (6 columns, more than the kernel support of 2.6 dx) is a fixed solid that
# carries stress but never moves. rho0 = 1000, E = 2e6 Pa, nu = 0.3975; artificial viscosity
# alpha = beta = 1 and artificial stress eps = 0.3, n = 4 as in the reference.
# Particles sit ON the plate's surfaces (y = -H/2 ... H/2: 11 rows, x = 0 ... L: 101 columns),
# the layout of the reference setups (Gray et al. 2001, PySPH, TrixiParticles) for solids: the
# domain's lower corner is offset by half a spacing so that the lattice lower + (i + 1/2) dx
# hits the surfaces; the boxes reach dx/20 beyond them to take those rows.
# Thin-plate theory: omega^2 = E H^2 K^4 / (12 rho0 (1 - nu^2)), K = 1.875 / L, T = 0.2540 s.
#
# Shows: elastic solid (Hooke + Jaumann rate), artificial stress, a fixed-solid clamp.
# Run:   amalgam inputs/10_oscillating_plate_2d/oscillating_plate_2d.yaml
#        (as written the plate starts straight and at rest and oscillates about its static
#        deflection under gravity, ~0.03 m, with the fundamental period)
# Validation (tests/validation/test_solid_validation.cpp, [solid][plate]): gravity off and the
# mode-1 velocity v_y(x) = V_f c_s [M (cos Kx - cosh Kx) - N (sin Kx - sinh Kx)] / Q with
# V_f = 0.01 set after initialize(); the tip's period from its zero crossings against 0.254 s.
domain:
  dim: 2
  lower: [-0.051, -0.101]        # lattice points at lower + (i + 1/2) dx = k dx
  upper: [0.3, 0.101]
gravity: [0, -9.81]
materials:
  plate:
    rest_density: 1000
    # sound_speed defaults to the bulk wave speed sqrt(K / rho0) = 57.03 m/s
    solid:
      youngs_modulus: 2.0e6
      poisson_ratio: 0.3975
bodies:
  - name: clamp
    kind: solid
    fixed: true
    material: plate
    shape: {box: {lower: [-0.0121, -0.0101], upper: [-0.0001, 0.0101]}}
  - name: plate
    kind: solid
    material: plate
    shape: {box: {lower: [-0.0001, -0.0101], upper: [0.2001, 0.0101]}}
sph:
  dx: 0.002
  h_factor: 1.3
  kernel: wendland_c2
  density: continuity
  artificial_viscosity: {alpha: 1.0, beta: 1.0}
  density_diffusion: {delta: 0.0}
  artificial_stress: {epsilon: 0.3, n: 4}
time:
  end: 1.0
  output_interval: 0.01
output:
  dir: output/oscillating_plate_2d
  fields: [v, rho, p, stress, id, kind]
