# The odd wall's tables for drawing it (docs/physics/odd-wall.md#honeycomb-wall): one
# row per job, table 0 vertices, 1 bonds, 2 hinges, 3 motors, 4 hexagons; rows past a
# table's end are NaN (`count` is its length). Known answers
# (tests/studies/test_honeycomb_wall.cpp): 126 vertices (10 anchored), 173 bonds, 314 hinges,
# 108 motors in 18 rings of 6, 48 hexagons; every table fits in 320 rows.
study: wall_geometry
model: wall_geometry
description: Vertex, bond, hinge, motor and hexagon tables of the 5 x 10 odd wall.
parameters:
  rows: 5
  columns: 10
  motors: 1
  anchor_bottom: 1
sweep:
  table: [0, 1, 2, 3, 4]
  row: {range: [0, 320, 1]}
output: results/wall_geometry.h5
