# A threshold searches a symbol that is set, not one that is derived.
study: threshold_derived
model: toy
constants:
  xi: 1
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
threshold:
  parameter: kappa_a
  bracket: [0, 1]
