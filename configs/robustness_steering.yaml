# Robustness of the odd wall's steering to the hardware's tolerances (paper Fig. 4;
# docs/physics/sensitivity.md#paper-study): the passive disc of configs/steering_nu_o.yaml
# against the 5 x 10 wall at kappa_a = +22e-3 N m/rad, with each hardware value uniform over
# the interval its printed digits allow (the paper gives no error bars):
#   kappa        48 mN m/rad (S2, Fig. S2A)                            [47.5, 48.5] mN m/rad
#   Q            2.6, one decay fit (S2, Fig. S2C); Gamma = sqrt(m a^2 kappa)/Q as the
#                model's default                                         [2.55, 2.65]
#   tau_max      "approximately 12 mN m": the load cell's resolution     [11, 13] mN m
#   vertex_mass  0.2 kg, one printed digit                               [0.15, 0.25] kg
#   a            7.5 cm                                                  [7.45, 7.55] cm
# A run of 16 base points (112 impacts) takes about a minute on two cores (its time, indices
# and every draw are docs/physics/sensitivity.json): not a demo step. Known answers, asserted
# by tests/postprocess/test_robustness.py on two draws run at +22e-3 and -22e-3: the wall is
# mirror symmetric with its motors reversed, so each draw's alpha at -kappa_a is minus its
# alpha at +kappa_a; and the draws at +22e-3 are those of the JSON, value for value.
study: robustness_steering
model: wall_impact
description: >-
  The odd wall's steering angle alpha, spin and centre of vibration at kappa_a = +22e-3 N m/rad
  per draw of the hardware's calibrated values within their printed digits: spread and Sobol'
  indices.
parameters:
  bond_stiffness: 1.0e5     # N/m
  projectile_mass: 8.2      # kg
  projectile_radius: 0.15   # m
  projectile_speed: 0.5     # m/s
  friction: 0.5
  window: 2.0               # s after the first contact
  kappa_a: 22.0e-3          # N m/rad
derived:
  Gamma: "sqrt(vertex_mass * a^2 * kappa) / Q"
observables: [alpha, spin, ell]
sample:
  method: sobol
  design: saltelli
  size: 16
  seed: 4
  bootstrap: 500
  inputs:
    kappa: {uniform: [47.5e-3, 48.5e-3]}
    Q: {uniform: [2.55, 2.65]}
    tau_max: {uniform: [11.0e-3, 13.0e-3]}
    vertex_mass: {uniform: [0.15, 0.25]}
    a: {uniform: [0.0745, 0.0755]}
output: results/robustness_steering.h5
