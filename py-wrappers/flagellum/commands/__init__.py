"""Subcommands of the ``flagellum`` command line, one module each."""
