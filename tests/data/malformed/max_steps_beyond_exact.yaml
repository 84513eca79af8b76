# 2^53 is the first integer a double cannot tell from its neighbour.
study: max_steps_2_53
model: toy
integrator:
  max_steps: 9007199254740992
