# An axis takes each value once.
study: duplicate_value
model: toy
sweep:
  kappa: [0.5, 1, 2, 1.0]
