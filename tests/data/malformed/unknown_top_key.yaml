# A misspelt top-level key is rejected with the list of allowed keys.
study: typo
model: toy
integrater:
  rtol: 1e-6
