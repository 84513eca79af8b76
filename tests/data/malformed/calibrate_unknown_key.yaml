# A calibration key that does not exist.
study: calibrate_key
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets: [{observable: amplitude, value: 0.1}]
  tolerance: 1e-6
