"""``python -m agents.train CONFIG``: the same as ``flagellum train CONFIG``
(:mod:`flagellum.agents.train`)."""

import sys

from flagellum.agents.train import main

if __name__ == "__main__":
    sys.exit(main())
