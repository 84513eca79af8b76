# Bounds of a fit are written [lower, upper].
study: calibrate_reversed
model: toy
calibrate:
  parameters:
    kappa: {bounds: [2, 1]}
  targets: [{observable: amplitude, value: 0.1}]
