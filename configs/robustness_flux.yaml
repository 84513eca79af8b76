# Robustness of the odd projectile's flux to its fitted values and the hardware's tolerances
# (paper Fig. 3, Methods "Active projectile"; docs/physics/sensitivity.md#paper-study): the
# ring of configs/flux_kappa_a.yaml launched at 0.18 m/s at kappa_a = -9.9e-3 and +9.9e-3
# N m/rad (the paper's Fig. 3b-d runs), with each input uniform over the interval its printed
# digits allow (the paper gives no error bars):
#   kappa        20 mN m/rad, fitted to the projectile's runs (Methods)   [19.5, 20.5] mN m/rad
#   Gamma        4 mN m s/rad, fitted likewise, one printed digit          [3.5, 4.5] mN m s/rad
#   tau_max      "approximately 12 mN m": the load cell's resolution 1 mN m [11, 13] mN m
#   vertex_mass  0.2 kg, one printed digit                                  [0.15, 0.25] kg
#   a            7.5 cm                                                     [7.45, 7.55] cm
# Known answers, asserted by tests/postprocess/test_robustness.py: the ring and its launch are
# mirror symmetric, so every draw's flux at -kappa_a is minus its flux at +kappa_a: the means
# are opposite, the standard deviations and every index equal at the two kappa_a; the flux
# keeps its sign (Psi < 0 at +9.9e-3) in every draw that gives a value (the full run's draws,
# failed ones named, are docs/physics/sensitivity.json).
study: robustness_flux
model: ring_impact
description: >-
  The odd projectile's flux Psi and outgoing momenta at kappa_a = -9.9e-3 and +9.9e-3 N m/rad
  per draw of its fitted stiffness and damping and of the hardware's tolerances: spread and
  Sobol' indices.
parameters:
  N: 12
  v0: 0.18              # m/s
  t_c: 1.0              # s
sweep:
  kappa_a: [-9.9e-3, 9.9e-3]     # N m/rad
observables: [flux, px_out, py_out]
sample:
  method: sobol
  design: saltelli
  size: 32
  seed: 3
  bootstrap: 500
  inputs:
    kappa: {uniform: [19.5e-3, 20.5e-3]}
    Gamma: {uniform: [3.5e-3, 4.5e-3]}
    tau_max: {uniform: [11.0e-3, 13.0e-3]}
    vertex_mass: {uniform: [0.15, 0.25]}
    a: {uniform: [0.0745, 0.0755]}
output: results/robustness_flux.h5
