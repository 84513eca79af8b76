# The number of points must be an integer.
study: fractional_count
model: toy
sweep:
  kappa: {linspace: [0, 1, 2.5]}
