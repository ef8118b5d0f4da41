"""Subcommands of the ``flagellum`` CLI defined in their own modules (see ``cli._PLUGINS``)."""
