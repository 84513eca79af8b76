# The odd block's Hopf threshold located by adaptive refinement of a coarse (Q, xi) grid: the
# cells where the simulated growth rate changes sign are bisected, 6 levels deep, so the
# boundary ends up bracketed within 1/64 of the coarse xi step at every Q, with 64x fewer jobs
# than the uniform grid of that resolution (1039 against 66049). Linear theory puts it at
# xi_c = 1 for every Q (docs/physics/odd-block.md#hopf-bifurcation); the located threshold
# curve (/threshold) says the same. tests/studies/test_refine_planes.cpp asserts the bracket
# and the job count.
study: hopf_xi_refine
model: odd_block
description: >-
  Hopf threshold of the odd block in the (Q, xi) plane by adaptive refinement on the sign of
  the fitted growth rate of the simulated linear motion.
parameters:
  kappa: 48.0e-3                 # N m/rad
  tau_max: 12.0e-3               # N m
  I: 1.125e-3                    # kg m^2
sweep:
  Q: [0.8, 1.6, 3.2, 6.4, 12.8]  # quality factor of the hinges
  xi: {linspace: [0.55, 1.5, 5]} # drive ratio; 1 is not a grid value, and 1.5 grows slowly
                                 # enough for the fit everywhere (NaN would split cells too)
derived:
  Gamma: "sqrt(I * kappa) / Q"
  kappa_a: "xi * Gamma * sqrt(kappa / I)"
integrator:
  t_end: 12                      # s: the fit's 10 natural periods (0.96 s each) and no more
observables: [fitted_growth_rate, linear_growth_rate, regime]
refine:
  observable: fitted_growth_rate
  criterion: sign                # a zero crossing of the growth rate is the threshold
  depth: 6
  max_jobs: 20000
threshold:
  parameter: xi
  bracket: [0.25, 2.0]
  criterion: growth_rate
output: results/hopf_xi_refine.h5
