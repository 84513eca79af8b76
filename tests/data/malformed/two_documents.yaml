# A study file holds one YAML document.
study: first
model: toy
---
study: second
model: toy
