# Without a start, a fit starts from the study's value, here the default kappa = 1.
study: calibrate_default_start
model: toy
calibrate:
  parameters:
    kappa: [2, 3]
  targets: [{observable: amplitude, value: 0.1}]
