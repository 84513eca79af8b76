# A key without a value: the message points at the key.
study: empty_value
model: toy
integrator:
  rtol:
  atol: 1e-12
