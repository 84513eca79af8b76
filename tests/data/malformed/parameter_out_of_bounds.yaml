# kappa_a of the toy model lies in [-1, 1].
study: out_of_bounds
model: toy
parameters:
  kappa_a: 1.5
