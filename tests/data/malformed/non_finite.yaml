# Every number must be finite.
study: non_finite
model: toy
parameters:
  kappa: .inf
