# An unclosed flow sequence is a YAML syntax error.
study: broken
model: toy
sweep:
  kappa: [1, 2, 3
  Gamma: [0.1]
