# configs/robustness_hopf.yaml at 32 base points (224 draws, a few seconds): the demo's step and
# the known-answer test's run (tests/postprocess/test_robustness.py).
# Robustness of the odd wheel's Hopf threshold to the hardware's tolerances (paper Fig. 2;
# docs/physics/sensitivity.md#paper-study). The hexagon of configs/hexagon_cycle.yaml at Q
# drawn with the other calibrated values, each uniform over the interval its printed digits
# allow (the paper gives no error bars: docs/physics/sensitivity.md says each source):
#   kappa        48 mN m/rad, a linear fit (S2, Fig. S2A)         [47.5, 48.5] mN m/rad
#   Q            2.6, one decay fit (S2, Fig. S2C)                 [2.55, 2.65]
#   tau_max      "approximately 12 mN m" (S2, Fig. S2B): the load
#                cell's torque resolution, 1 mN m                  [11, 13] mN m
#   vertex_mass  0.2 kg (Methods), one printed digit                [0.15, 0.25] kg
#   a            7.5 cm (Methods)                                  [7.45, 7.55] cm
# The threshold is searched per draw (growth_rate: the linearisation, so the jobs themselves
# are short). Known answers, asserted by tests/postprocess/test_robustness.py: the threshold
# of rigid bars is kappa_a,c = c kappa / Q (Gamma = sqrt(7/8 m a^2 kappa)/Q and
# kappa_a,c ~ Gamma sqrt(kappa/(m a^2))): tau_max, the mass and the arm have indices 0 (the
# motors are linear below saturation; m a^2 cancels), and S(kappa), S(Q) are those of a
# product of two independent uniform laws (closed form in the test).
study: robustness_hopf_quick
model: hexagon_wheel
description: >-
  The odd wheel's Hopf threshold kappa_a,c per draw of the hardware's calibrated values
  (kappa, Q, tau_max, vertex mass, arm) within their printed digits: its spread and Sobol'
  indices.
parameters:
  bond_stiffness: 1.0e5     # N/m: rigid bars
  poke_angle: 0.5           # rad: S2 != 0 at the start, where the crossing event would sit
constants:
  inertia_ratio: 0.875      # I_cal / (m a^2) of the free block's symmetric mode (hexagon_cycle)
derived:
  Gamma: "sqrt(inertia_ratio * vertex_mass * a^2 * kappa) / Q"
observables: [max_bond_strain]
integrator:
  t_end: 0.05               # s: the jobs only check the draw builds; the search linearises
sample:
  method: sobol
  design: saltelli
  size: 32
  seed: 2
  bootstrap: 500
  inputs:
    kappa: {uniform: [47.5e-3, 48.5e-3]}
    Q: {uniform: [2.55, 2.65]}
    tau_max: {uniform: [11.0e-3, 13.0e-3]}
    vertex_mass: {uniform: [0.15, 0.25]}
    a: {uniform: [0.0745, 0.0755]}
threshold:
  parameter: kappa_a
  bracket: [0.005, 0.045]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/robustness_hopf_quick.h5
