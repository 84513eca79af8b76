study: ishigami_sobol
model: ishigami
description: >-
  Sobol' indices of the Ishigami function (a = 7, b = 0.1), the known answer of variance-based
  sensitivity: S1 = 0.3139, 0.4424, 0 and ST = 0.5576, 0.4424, 0.2437
  (docs/physics/sensitivity.md#ishigami).
sample:
  method: sobol
  design: saltelli
  size: 4096
  seed: 2026
  bootstrap: 500
  inputs:
    x1: {uniform: [-3.141592653589793, 3.141592653589793]}
    x2: {uniform: [-3.141592653589793, 3.141592653589793]}
    x3: {uniform: [-3.141592653589793, 3.141592653589793]}
