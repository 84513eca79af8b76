# Stored observables must be the model's.
study: unknown_observable
model: toy
observables: [amplitude, period]
