"""python -m compare: the report (compare/cli.py), or `python -m compare sweep ...` (compare/sweep.py)."""
import sys

from .cli import main

sys.exit(main(sys.argv[1:]))
