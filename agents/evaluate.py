"""``python -m agents.evaluate RUN_DIR``: the same as ``flagellum evaluate RUN_DIR``
(:mod:`flagellum.agents.evaluate`)."""

import sys

from flagellum.agents.evaluate import main

if __name__ == "__main__":
    sys.exit(main())
