# 10^400 is not a double.
study: logspace_overflow
model: toy
sweep:
  kappa: {logspace: [0, 400, 5]}
