# Derived parameters are evaluated in file order.
study: derived_order
model: toy
constants:
  xi: 0.5
derived:
  kappa_a: "xi * Gamma"
  Gamma: "2 * kappa"
  kappa: "kappa_a * 2"
