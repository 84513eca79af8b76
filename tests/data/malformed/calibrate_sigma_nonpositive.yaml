# sigma scales the residual: it is positive.
study: calibrate_sigma
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets:
    - {observable: amplitude, value: 0.1, sigma: 0}
