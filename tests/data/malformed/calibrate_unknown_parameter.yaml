# A misspelt calibrated symbol.
study: calibrate_unknown
model: toy
constants:
  Q: 2.0
derived:
  Gamma: "sqrt(I * kappa) / Q"
calibrate:
  parameters:
    Qq: [1, 3]
  targets: [{observable: amplitude, value: 0.1}]
