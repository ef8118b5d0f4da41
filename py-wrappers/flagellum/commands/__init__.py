"""Subcommands of the ``flagellum`` CLI, one module each with ``register(sub)``."""
