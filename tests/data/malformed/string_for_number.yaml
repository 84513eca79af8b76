# A word where a number is expected.
study: string_for_number
model: toy
integrator:
  rtol: small
