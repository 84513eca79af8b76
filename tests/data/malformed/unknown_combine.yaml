# combine is product or zip.
study: unknown_combine
model: toy
sweep:
  kappa: [1, 2]
combine: outer
