# The odd wheel over a bumpy terrain (paper Extended Data "Locomotion over complex terrain";
# docs/physics/climbing-wheel.md): the climbing wheel of configs/climbing_wheel.yaml on a
# profile inclined by 2.5 deg carrying sin^2 bumps of 1 cm every 30 cm from 25 cm ahead of the
# start. The recorded centre-of-mass trajectory, coloured by the phase of the S1-S2 cycle, is
# the figure. Known answers (tests/studies/test_climbing_wheel.cpp): the wheel crosses the
# bumps uphill (its centre passes the third bump's crest), clockwise cycle and roll for
# kappa_a > 0, and the energy balance closes over the whole run.
study: climbing_terrain
model: climbing_wheel
description: >-
  The odd wheel crossing a bumpy profile: trajectory of the centre of mass and phase of the
  S1-S2 cycle.
parameters:
  kappa_a: 0.06           # N m/rad
  profile_angle: 2.5      # deg
  profile_behind: 0.5     # m
  profile_ahead: 2.5      # m
  terrain_height: 0.01    # m: 2 cm stop it at the first bump (measured)
  terrain_wavelength: 0.3 # m
  terrain_start: 0.25     # m
  window: 18              # s: the energy terms over the whole run
constants:
  Q: 3.5                  # as configs/climbing_wheel.yaml
derived:
  Gamma: "sqrt(vertex_mass * a^2 * kappa) / Q"
integrator:
  t_end: 18              # s: past the third crest (1.11 m; 0.90 m at 15 s)
record:
  jobs: [0]
  series: [centre, shear, phase, orientation]
output: results/climbing_terrain.h5
