# The stop of a range is excluded, so [a, a, step] is empty.
study: empty_range
model: toy
sweep:
  Gamma: {range: [0.5, 0.5, 0.1]}
