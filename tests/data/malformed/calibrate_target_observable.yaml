# A target names an observable of the model.
study: calibrate_observable
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets:
    - {observable: period, value: 1}
