# An axis needs values.
study: empty_list
model: toy
sweep:
  kappa: []
