"""The headless CLI: ``python -m core run|validate|schema|info|sweep ...``."""

from __future__ import annotations

import sys

from .cli import main

if __name__ == "__main__":
    sys.exit(main())
