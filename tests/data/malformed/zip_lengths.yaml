# zip walks the axes together: they need equal lengths.
study: zip_lengths
model: toy
sweep:
  kappa: {linspace: [1, 2, 5]}
  Gamma: [0.1, 0.2, 0.3]
combine: zip
