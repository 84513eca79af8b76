# apply is true or false.
study: calibrate_apply
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets: [{observable: amplitude, value: 0.1}]
  apply: yes
