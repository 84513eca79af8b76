# Every feature of the study schema, on the test model `toy` (tests/engine/study_test_models.hpp).
study: toy_every_feature
model: toy
description: |
  A sweep of the drive ratio xi and the damping Gamma,
  with the odd stiffness derived from them.
constants:
  scale: 0.5
parameters:
  kappa: 1.5
  N: 8
sweep:
  xi: {linspace: [0, 2, 5]}
  Gamma: [0.3, 0.1, 0.2]
derived:
  kappa_a: "scale * xi * Gamma * sqrt(kappa / I)"
integrator:
  method: cvode_adams
  linear_solver: dense
  rtol: 1e-6
  t_end: 50
  max_steps: 20000
observables: [frequency, amplitude]
record:
  jobs: [14, 0]
  series: [angles]
threshold:
  parameter: xi
  bracket: [0, 2]
  criterion: observable
  observable: amplitude
  level: 0.1
  xtol: 1e-8
  scan_points: 11
  max_evaluations: 50
calibrate:
  parameters:
    kappa: {bounds: [1, 2]}   # starts at its fixed value, 1.5
    scale: [0.1, 1]           # a constant; starts at 0.5
  targets:
    - {observable: amplitude, value: 0.2, sigma: 0.05, at: {xi: 1, Gamma: 0.2}}
  data: ../calibration/every_feature_targets.csv
  loss: absolute
  algorithm: LN_NELDERMEAD
  xtol_rel: 1e-6
  ftol_abs: 1e-12
  max_evaluations: 50
  apply: true
output: results/custom.h5
