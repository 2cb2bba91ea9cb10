#!/usr/bin/env python
"""Run a tisph case: python scripts/run.py CASE [options] [PETSc options]; --help for the list."""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from tisph.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
