# A target is one run: it sets every swept axis.
study: calibrate_axis
model: toy
sweep:
  Gamma: [0.1, 0.2]
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets:
    - observable: amplitude
      value: 0.1
