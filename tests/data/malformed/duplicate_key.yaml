# A key given twice.
study: duplicate
model: toy
parameters:
  kappa: 1
  Gamma: 0.2
  kappa: 2
