# A derived parameter follows its expression: calibrate what it is derived from.
study: calibrate_derived
model: toy
constants:
  xi: 0.5
derived:
  kappa_a: "xi * Gamma"
calibrate:
  parameters:
    kappa_a: [-1, 1]
  targets: [{observable: amplitude, value: 0.1}]
