# A map where the list [a, b, n] is expected.
study: map_for_list
model: toy
sweep:
  kappa:
    linspace: {from: 0, to: 1, n: 5}
