# Threshold of the odd block in physical units: the critical odd stiffness kappa_a,c over a
# grid of damping Gamma and moment of inertia I. Linear theory (docs/physics/odd-block.md):
# kappa_a,c = Gamma*sqrt(kappa/I), asserted point by point by tests/studies/test_odd_block.cpp.
study: hopf_kappa_a
model: odd_block
description: >-
  Critical odd stiffness kappa_a,c (N m/rad) against Gamma and I at the calibrated kappa and
  tau_max: a two-axis threshold curve, row-major over (Gamma, I).
parameters:
  kappa: 48.0e-3                 # N m/rad
  tau_max: 12.0e-3               # N m
sweep:
  Gamma: [1.0e-3, 2.8263343185959745e-3, 5.0e-3]   # N m s/rad; the middle one: Q = 2.6
  I: [0.5e-3, 1.125e-3, 2.0e-3]                    # kg m^2; the middle one: the hardware
threshold:
  parameter: kappa_a
  bracket: [1.0e-4, 0.1]
  criterion: growth_rate
  xtol: 1.0e-13
output: results/hopf_kappa_a.h5
