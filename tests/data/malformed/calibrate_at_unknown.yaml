# A misspelt symbol under a target's at.
study: calibrate_at_unknown
model: toy
calibrate:
  parameters:
    kappa: [0.5, 2]
  targets:
    - {observable: amplitude, value: 0.1, at: {kapa: 1}}
