# A parameter is either fixed or swept.
study: swept_and_fixed
model: toy
parameters:
  Gamma: 0.2
sweep:
  kappa: [1, 2]
  Gamma: [0.1, 0.3]
