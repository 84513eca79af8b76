# NLopt moves continuously: an integer parameter cannot be fitted.
study: calibrate_integer
model: toy
calibrate:
  parameters:
    N: [2, 8]
  targets: [{observable: amplitude, value: 0.1}]
