# A small, fast odd-block sweep for the engine's crash-safety, sharding and MPI tests:
# 48 jobs over both sides of the Hopf threshold, a few milliseconds each.
study: block_small
model: odd_block
description: fault-injection and distribution tests
sweep:
  xi: {linspace: [0.2, 1.6, 48]}
derived:
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
integrator:
  t_end: 20.0
record:
  jobs: [5, 40]
output: results/block_small.h5
