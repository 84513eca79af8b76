# The model must be registered.
study: wrong_model
model: toyy
