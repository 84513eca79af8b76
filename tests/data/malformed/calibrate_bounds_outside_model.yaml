# The bounds of a fit lie within the parameter's own bounds.
study: calibrate_outside
model: toy
calibrate:
  parameters:
    kappa_a: [-0.5, 2]
  targets: [{observable: amplitude, value: 0.1}]
