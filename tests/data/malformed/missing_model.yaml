# `model` is required.
study: no_model
parameters:
  kappa: 2
