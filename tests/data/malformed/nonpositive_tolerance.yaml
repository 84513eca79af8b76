# Tolerances are positive.
study: tolerance
model: toy
integrator:
  rtol: 0
