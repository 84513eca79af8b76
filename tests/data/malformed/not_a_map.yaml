# A study is a map, not a list.
- study: list
- model: toy
