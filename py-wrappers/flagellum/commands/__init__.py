"""CLI subcommands, one module each, registered in ``flagellum.cli._PLUGINS``."""
