# A quoted number is a string in YAML.
study: quoted_number
model: toy
integrator:
  atol: "1e-12"
