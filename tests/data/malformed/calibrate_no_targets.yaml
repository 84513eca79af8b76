# A calibration without anything to reproduce.
study: calibrate_targets
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  apply: true
