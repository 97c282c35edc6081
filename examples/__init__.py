"""Examples that run against the project from a clone (``examples.plugins``: user optimizers)."""
