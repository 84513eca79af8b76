# The circular chain's dispersion omega^2(n) (docs/physics/ring-and-flux.md#circular-chain;
# paper Supplementary S0 "Geometry 2: circle"): mode n of the lattice ring's linearisation
# (the p(kappa_a/kappa)
# sin(2 pi n/N), not the Supplementary's printed odd term ((n^2 + 5)/(n^2 - 1) times larger);
# omega^2 even and Im omega^2 odd in kappa_a; the ring of 48 is closer to the continuum circle
# than the ring of 12. Figure: postprocess/figures/circular_chain.py.
study: circular_chain
model: circular_chain
description: >-
  Dispersion omega^2(n) of the closed odd ring, lattice linearisation against the closed forms
  of the discrete ring and the continuum circle (Supplementary S1).
parameters:
  a: 0.075              # m
  vertex_mass: 0.2      # kg
  kappa: 20.0e-3        # N m/rad, the projectile fit
  Gamma: 0.0            # N m s/rad: undamped, omega^2 real for kappa_a = 0
  bond_stiffness: 1.0e7 # N/m
sweep:
  N: [12, 48]
  kappa_a: [-9.9e-3, 0.0, 9.9e-3]   # N m/rad, the paper's Fig. 3b-d runs
  n: [2, 3, 4, 5, 688888888888888888888888888888888888888888888888888888888888888]
output: results/circular_chain.h5
