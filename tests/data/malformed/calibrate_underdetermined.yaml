# Two fitted symbols need at least two targets.
study: calibrate_underdetermined
model: toy
calibrate:
  parameters:
    kappa: [0.5, 2]
    Gamma: [0.1, 1]
  targets: [{observable: amplitude, value: 0.1}]
