# A misspelt integrator setting.
study: integrator_key
model: toy
integrator:
  rtol: 1e-6
  t_final: 30
