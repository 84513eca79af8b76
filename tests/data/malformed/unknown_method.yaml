# The integration method must be one the engine has.
study: unknown_method
model: toy
integrator:
  method: rk45
