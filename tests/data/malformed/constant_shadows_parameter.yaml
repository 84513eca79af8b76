# A constant is not passed to the model: it may not take a parameter's name.
study: shadow
model: toy
constants:
  kappa: 2
