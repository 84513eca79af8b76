# A swept name that is neither a parameter nor used by a derived expression is a typo.
study: misspelt_axis
model: toy
sweep:
  Gama: [0.1, 0.2]
