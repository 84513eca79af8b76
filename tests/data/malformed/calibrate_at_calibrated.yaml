# A target cannot set a fitted symbol.
study: calibrate_at_fitted
model: toy
calibrate:
  parameters:
    kappa: [0.5, 2]
  targets:
    - {observable: amplitude, value: 0.1, at: {kappa: 1}}
