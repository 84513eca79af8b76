# The bare model declares no series, so nothing can be recorded.
study: record_bare
model: bare
record:
  jobs: [0]
