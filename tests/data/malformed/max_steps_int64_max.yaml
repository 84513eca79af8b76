# 2^63 - 1, as a double 2^63: shown as written.
study: max_steps_2_63
model: toy
integrator:
  max_steps: 9223372036854775807
