# The continuum companion of configs/flux_kappa_a.yaml (docs/physics/continuum.md#flux-line;
# paper Methods Eqs. (M12), (M14), (M17); Fig. 3e): the odd chain's second harmonic over the same
# kappa_a, at the projectile's fitted values. Known answers, each asserted by
# tests/studies/test_ring_impact.cpp:
#   growth_rate = omega_0 Im omega~_+ at q~ = sgn(kappa~_a) 4 pi vanishes at
#   kappa_a = +-2 pi Gamma sqrt(kappa/m) / (N a) = +-8.8307e-3 N m/rad (the dashed lines of
#   Fig. 3e), located here by NLopt through the growth-rate criterion of the model's
#   linearisation (a Hopf pair at 16 pi^2 omega_0);
#   flux (the theory line) is odd in kappa_a and < 0 for kappa_a > 0, like the lattice's Psi.
study: flux_theory
model: chain_dispersion
description: >-
  Continuum theory of the odd projectile: dispersion of the ring's second harmonic, its growth
  rate, the flux theory line and the threshold kappa_a,c, over the kappa_a of flux_kappa_a.
parameters:
  N: 12
  a: 0.075              # m
  vertex_mass: 0.2      # kg
  kappa: 20.0e-3        # N m/rad
  Gamma: 4.0e-3         # N m s/rad
  t_c: 1.0              # s
sweep:
  kappa_a: {linspace: [-22.0e-3, 22.0e-3, 41]}    # N m/rad, as in flux_kappa_a.yaml
threshold:
  parameter: kappa_a
  bracket: [1.0e-3, 22.0e-3]
  criterion: growth_rate
  xtol: 1.0e-10
output: results/flux_theory.h5
