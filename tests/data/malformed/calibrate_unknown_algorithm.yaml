# COBYLA crawls along the curved valleys of a least-squares loss: not offered.
study: calibrate_algorithm
model: toy
calibrate:
  parameters: {kappa: [0.5, 2]}
  targets: [{observable: amplitude, value: 0.1}]
  algorithm: LN_COBYLA
