# 10^5 x 10^5 = 10^10 jobs, ten times the limit.
study: too_many
model: toy
sweep:
  kappa: {linspace: [1, 2, 100000]}
  Gamma: {linspace: [0.1, 0.2, 100000]}
