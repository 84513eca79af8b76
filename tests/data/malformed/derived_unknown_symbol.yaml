# A misspelt symbol in a derived expression.
study: unknown_symbol
model: toy
sweep:
  xi: [0.5, 1.5]
derived:
  kappa_a: "xi * Gama * sqrt(kappa / I)"
