# A range with its ends swapped.
study: reversed_range
model: toy
sweep:
  Gamma: {range: [1.0, 0.1, 0.1]}
