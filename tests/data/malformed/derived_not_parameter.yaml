# Only model parameters can be derived.
study: derived_pseudo
model: toy
sweep:
  xi: [0.5, 1.5]
derived:
  kappa_a: "xi * Gamma"
  omega: "sqrt(kappa / I)"
