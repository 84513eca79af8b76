# Only the model's parameters can be fixed.
study: unknown_parameter
model: toy
parameters:
  kappa: 2
  kapa: 3
