# Rebound momenta of the odd projectile (docs/physics/ring-and-flux.md#rebound; paper Methods
# "Center of mass motion", Fig. 3f): the ring of 12 of configs/flux_kappa_a.yaml hits the flat wall
# at both launch speeds over the experiments' kappa_a/kappa, and its outgoing centre-of-mass
# momentum is compared with the shear-box model (configs/rebound_box.yaml, Sigma = 0.42, and
# configs/rebound_box_lattice.yaml, Sigma fitted to this study's own kappa_a = 0 rebound).
#
# Calibration (the `calibrate` block): the wall contact's damping c_c is fitted so that the
# passive ring (kappa_a = 0) launched at 0.18 m/s rebounds with p_y,out/p_y,in = 0.42, the
# paper's Sigma; the sweep then runs at the fitted damping. A weak lever, measured (on
# c_c = 1, 3, 6.5, 10, 20, 30, 40, 60, 110, 120 N s/m; tests/postprocess/test_rebound_momenta.py,
# test_the_wall_damping_is_a_weak_lever): the passive rebound moves only between 0.4193 and
# 0.4205 at 0.18 m/s and between 0.3861 and 0.3885 at 0.26 m/s, and not monotonically (largest
# at 40 N s/m): the ring's own hinge and bond damping, not the wall, set its restitution. So the
# fit has one target, met exactly, and bounds [1, 20] N s/m that bracket the scan's one root at
# 0.18 m/s (between 6.5 and 10 N s/m; above it the rebound stays above 0.42 up to 120 N s/m);
# a least-squares fit of both speeds would sit on that flat
# maximum near 40 N s/m, decided by the 0.18 m/s run alone. The 0.26 m/s passive rebound (0.388,
# asserted to 5e-4) is then a prediction of the lattice, not a fit.
#
# Known answers, asserted by tests/postprocess/test_rebound_momenta.py on this whole study:
#   the fit converges inside its bounds and the sweep's passive rebound at 0.18 m/s is 0.42 to
#   1e-8 (the same job as the fit's target); the fit is deterministic; p_y,out/p_y,in is even
#   and p_x,out/p_y,in odd in kappa_a to 1e-6, p_x,out = 0 at kappa_a = 0; every job rebounds
#   (outcome 0); the rebound is enhanced: p_y,out/p_y,in grows monotonically with |kappa_a|
#   from 0.42 to 0.676 (0.18 m/s) and from 0.388 to 0.553 (0.26 m/s); p_x,out > 0 for
#   kappa_a > 0, the sign of the paper's mechanism (the counter-clockwise wave pushes down on
#   the left, so the centre of mass goes right) and the shear box's (configs/rebound_box.yaml,
#   same handedness).
# Figure: postprocess/figures/rebound_momenta.py (Fig. 3f); the whole pipeline: scripts/demo.
study: rebound_momenta
model: ring_impact
description: >-
  Ring of 12 motorized vertices (the flux study's fitted values) hitting a flat wall at 0.18 and
  0.26 m/s: outgoing momenta p_x,out/p_y,in and p_y,out/p_y,in against kappa_a/kappa, with the
  wall's contact damping calibrated to the paper's passive rebound Sigma = 0.42.
parameters:
  N: 12
  a: 0.075              # m
  vertex_mass: 0.2      # kg
  kappa: 20.0e-3        # N m/rad
  Gamma: 4.0e-3         # N m s/rad
  tau_max: 12.0e-3      # N m
  contact_damping: 10.0    # N s/m, the start of the fit (replaced by the fitted value)
sweep:
  v0: [0.18, 0.26]                                   # m/s, the two launch speeds
  kappa_a_over_kappa: {linspace: [-1.1, 1.1, 45]}    # step 0.05: kappa_a in [-22e-3, 22e-3]
derived:
  kappa_a: "kappa_a_over_kappa * kappa"              # N m/rad
observables: [outcome, contacts, contact_time, px_out_over_py_in, py_out_over_py_in,
              outgoing_angle, spin_out, flux, max_bond_strain, max_penetration]
calibrate:
  parameters:
    contact_damping: {bounds: [1.0, 20.0], start: 10.0}    # N s/m
  targets:
    - {observable: py_out_over_py_in, value: 0.42, at: {v0: 0.18, kappa_a_over_kappa: 0}}
  xtol_rel: 1.0e-7
  apply: true
output: results/rebound_momenta.h5
