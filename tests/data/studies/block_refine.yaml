# A small odd-block (Q, xi) grid with three levels of refinement on the sign of the simulated
# growth rate, for the engine's refinement tests (threads, resume, shards, MPI): 10 grid jobs
# and a few dozen refined ones, a few milliseconds each.
study: block_refine
model: odd_block
description: refinement tests
sweep:
  Q: [1.3, 5.0]
  xi: {linspace: [0.2, 1.6, 5]}
derived:
  Gamma: "sqrt(I * kappa) / Q"
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
integrator:
  t_end: 12.0
observables: [fitted_growth_rate, regime]
refine:
  observable: fitted_growth_rate
  criterion: sign
  depth: 3
threshold:                      # linear theory: xi_c = 1 at every Q
  parameter: xi
  bracket: [0.25, 2.0]
output: results/block_refine.h5
