# A range steps upwards.
study: negative_step
model: toy
sweep:
  Gamma: {range: [0.1, 1.0, -0.1]}
