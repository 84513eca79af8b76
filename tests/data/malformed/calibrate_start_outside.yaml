# The start of a fit lies within its bounds.
study: calibrate_start
model: toy
calibrate:
  parameters:
    kappa: {bounds: [1, 2], start: 3}
  targets: [{observable: amplitude, value: 0.1}]
