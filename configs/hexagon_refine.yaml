# The odd wheel's Hopf threshold in the (Q, kappa_a) plane by adaptive refinement
# (docs/physics/lattice.md#odd-wheel): the hexagon of configs/hexagon_cycle.yaml, poked into
# its linear regime, and the cells of a coarse grid where the simulated growth rate of the
# shear mode changes sign bisected 6 levels deep. The located threshold (/threshold, the
# linearisation's) is kappa_a,c = 21.843e-3 N m/rad at Q = 2.6 with kappa_a,c Q the same for
# every Q; the refined boundary brackets that curve within 1/64 of the coarse kappa_a step at
# every Q line, with 29x fewer jobs than the uniform grid of that resolution (1141 against
# 33153).
# tests/studies/test_refine_planes.cpp asserts both.
study: hexagon_refine
model: hexagon_wheel
description: >-
  Hopf threshold of the odd wheel in the (Q, kappa_a) plane by adaptive refinement on the sign
  of the fitted growth rate of the shear mode.
parameters:
  kappa: 48.0e-3          # N m/rad, rubber-band hinge stiffness
  tau_max: 12.0e-3        # N m, motor saturation torque
  vertex_mass: 0.2        # kg
  a: 0.075                # m, bond length
  bond_stiffness: 1.0e5   # N/m: rigid bars
  poke_shape: 0           # a shear poke ...
  poke_amplitude: 2.0e-3  # rad, ... inside the fit's linear range
  poke_angle: 0.5         # rad, direction in (S1, S2)
  fit_span: 0.5           # s: the growth rate from the first second of linear motion
  fit_floor: 1.0e-6       # rad: decay rates down to ~7/s stay measurable
  fit_ceiling: 0.05       # rad: growth rates up to ~3/s stay measurable
constants:
  inertia_ratio: 0.875    # I_cal / (m a^2) of the free block's symmetric mode
sweep:
  Q: [2.0, 2.6, 3.5]                    # 2.6: the hardware
  kappa_a: {linspace: [0.012, 0.032, 5]}  # N m/rad, step 5e-3
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"
integrator:
  t_end: 1.5              # s: the fit's stretch of twice fit_span, and the poke's settling
# Growth rates only: the late-time observables (regime, amplitude: the model's 3 s window)
# would span these 1.5 s of linear motion, poke included, and say nothing of the cycle.
observables: [fitted_growth_rate, linear_growth_rate]
refine:
  observable: fitted_growth_rate
  criterion: sign         # a zero crossing of the growth rate is the threshold
  depth: 6
  max_jobs: 20000
threshold:
  parameter: kappa_a
  bracket: [0.005, 0.045]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hexagon_refine.h5
