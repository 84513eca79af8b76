# n = 0 would give an empty axis.
study: no_values
model: toy
sweep:
  kappa:
    linspace: [0, 1, 0]
