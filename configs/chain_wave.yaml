# Fig. 3e's inset: the odd chain's wave equation (Eq. (4)) integrated in time by the method of
# lines (docs/physics/continuum.md#time-evolution; paper Methods "Non-Hermitian wave
# mechanics"), at the projectile's fitted values over the flux study's kappa_a, from the
# paper's second harmonic (both branches at q~ = 4 pi, travelling: 0) and from the dominant
# travelling branch alone (travelling: 1). Known answers, asserted by
# tests/postprocess/test_chain_wave.py (and by tests/studies/test_chain_wave.cpp):
#   from the travelling branch the growth rate and phase rate are the dispersion relation's
#   (omega_0 Im omega~_+ and -sgn(kappa_a) omega_0 Re omega~_+ at q~ = sgn(kappa_a) 4 pi) to
#   1e-7 1/s and 1e-7 rad/s, the phase velocity Re omega / q to 1e-8 m/s;
#   from the second harmonic the ratio of averages is odd in kappa_a and goes to 0 linearly at
#   kappa_a = 0, while the unweighted <phi'> jumps there, as the theory line does
#   (continuum.md#the-jump-at-zero).
# Figure: postprocess/figures/chain_wave.py (the inset's colour map of dtheta(lambda, t) at
# kappa_a = 9.9e-3 N m/rad and the estimators against the dispersion relation).
study: chain_wave
model: chain_wave
description: >-
  The odd chain's wave equation, Eq. (4), integrated by the method of lines (spectral, 32
  points): the second harmonic's growth and phase rate against the dispersion relation.
parameters:
  N: 12
  a: 0.075              # m
  vertex_mass: 0.2      # kg
  kappa: 20.0e-3        # N m/rad
  Gamma: 4.0e-3         # N m s/rad
  t_c: 1.0              # s
sweep:
  travelling: [0, 1]
  kappa_a: {linspace: [-22.0e-3, 22.0e-3, 41]}    # N m/rad, as in flux_kappa_a.yaml
record:
  # kappa_a = -9.9e-3 and +9.9e-3 from the paper's second harmonic: job = 41 * travelling + i
  jobs: [11, 29]
  series: [modes, dtheta]
output: results/chain_wave.h5
