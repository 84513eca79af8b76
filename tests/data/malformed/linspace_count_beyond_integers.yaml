study: linspace_huge
model: toy
sweep:
  kappa: {linspace: [1, 2, 99999999999999999999]}
