# Response of the odd half plane y < 0 to a point force at the origin (paper Eq. (5), Fig. 4f;
# docs/physics/continuum.md#point-force) at the paper's nu^o = 0.2, nu = 1, on a polar grid
# (r, phi), phi from the force direction -y towards +x. Sizes are illustrative (F / E = 1 m): the
# figure shows u_y up to a rigid shift. Known answers (tests/studies/test_wall_impact.cpp): the
# surface rises towards +x (contact_tilt = nu^o F / (E r) > 0), so a bounce is steered towards -x,
# the sign of the lattice's alpha for nu^o > 0.
study: point_force_field
model: point_force
description: u_y of Eq. (5) on a polar grid around a point force, nu^o = 0.2, nu = 1.
parameters:
  E: 1.0      # N/m
  nu: 1.0
  nu_o: 0.2
  F: 1.0      # N, pushing into the half plane
sweep:
  r: {linspace: [0.02, 1.0, 50]}                                    # m
  phi: {linspace: [-1.5707963267948966, 1.5707963267948966, 91]}    # rad, step 2 degrees
output: results/point_force_field.h5
