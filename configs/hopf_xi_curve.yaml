# Threshold curve of the odd block in the drive ratio xi against the quality factor Q of the hinges
# (Gamma = sqrt(I kappa)/Q): linear theory puts the Hopf bifurcation at xi_c = 1 for every Q
# (docs/physics/odd-block.md#hopf-bifurcation), which tests/studies/test_odd_block.cpp asserts.
study: hopf_xi_curve
model: odd_block
description: >-
  Hopf threshold xi_c against the quality factor Q at the calibrated kappa, tau_max and I.
parameters:
  kappa: 48.0e-3                 # N m/rad
  tau_max: 12.0e-3               # N m
  I: 1.125e-3                    # kg m^2
constants:
  xi: 1.2                        # the sweep's jobs run above threshold; the search overrides it
sweep:
  Q: [0.8, 1.3, 2.6, 5.0, 10.0, 20.0]   # 2.6: the hardware
derived:
  Gamma: "sqrt(I * kappa) / Q"
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
threshold:
  parameter: xi
  bracket: [0.25, 2.0]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/hopf_xi_curve.h5
