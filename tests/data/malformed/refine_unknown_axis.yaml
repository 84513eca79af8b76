# A refined axis is an axis of the sweep.
study: refine_unknown_axis
model: toy
sweep:
  kappa: [1, 2, 3]
  Gamma: [0.1, 0.2]
refine:
  observable: amplitude
  axes: [I]
  depth: 2
