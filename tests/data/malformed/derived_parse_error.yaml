# A derived expression that does not parse.
study: parse_error
model: toy
sweep:
  xi: [0.5, 1.5]
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I"
