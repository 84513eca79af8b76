# linspace [1, 4, 3] gives 1, 2.5, 4 for the integer parameter N.
study: generated_not_integer
model: toy
sweep:
  N: {linspace: [1, 4, 3]}
