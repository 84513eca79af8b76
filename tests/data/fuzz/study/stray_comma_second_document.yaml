study: s
model: odd_block
---
,
