# A parameter is fixed, swept or derived, only one of these.
study: derived_and_swept
model: toy
sweep:
  xi: [0.5, 1.5]
  kappa_a: [0.1, 0.2]
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
