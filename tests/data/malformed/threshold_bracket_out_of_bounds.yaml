# The bracket of a model parameter lies within its bounds.
study: threshold_bounds
model: toy
threshold:
  parameter: kappa_a
  bracket: [-0.5, 2]
