# One axis, one spacing rule.
study: two_spacings
model: toy
sweep:
  kappa: {linspace: [0, 1, 5], range: [0, 1, 0.25]}
