# A swept constant: the sweep would override the constant's value.
study: constant_swept
model: toy
constants:
  xi: 0.5
sweep:
  xi: {linspace: [0, 1, 3]}
derived:
  kappa_a: "xi * Gamma"
