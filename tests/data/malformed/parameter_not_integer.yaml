# N counts hinges: it must be an integer.
study: fractional_count
model: toy
parameters:
  N: 2.5
