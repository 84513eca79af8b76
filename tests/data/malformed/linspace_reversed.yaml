# Generated sweeps ascend.
study: reversed
model: toy
sweep:
  kappa: {linspace: [2, 1, 5]}
