# A constant that no derived expression uses changes nothing.
study: unused_constant
model: toy
constants:
  xi: 0.5
  zeta: 2
derived:
  kappa_a: "xi * Gamma"
