# A small odd-block sweep whose results file the Python loader tests read
# (tests/postprocess/conftest.py runs `oddsweep run` on it): a 3 x 2 product sweep with
# both regimes, two recorded jobs, and the Hopf threshold kappa_a,c = Gamma sqrt(kappa / I)
# located along kappa_a at each Gamma.
study: results_small
model: odd_block
description: odd block over kappa_a and Gamma, for the loader tests
parameters:
  tau_max: 12.0e-3
sweep:
  kappa_a: [0.0, 0.01, 0.03]
  Gamma: {linspace: [0.002, 0.004, 2]}
integrator:
  t_end: 60.0
observables: [amplitude, frequency, regime, linear_growth_rate, linear_frequency]
record:
  jobs: [0, 5]
threshold:
  parameter: kappa_a
  bracket: [0.0, 0.1]
  xtol: 1.0e-12
output: results/results_small.h5
