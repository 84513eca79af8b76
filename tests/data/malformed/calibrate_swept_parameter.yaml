# A swept parameter takes a value per job: no one fitted value could be applied.
study: calibrate_swept
model: toy
sweep:
  kappa: [1, 2]
calibrate:
  parameters:
    kappa: [0.5, 3]
  targets: [{observable: amplitude, value: 0.1, at: {kappa: 1}}]
