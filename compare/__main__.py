"""python -m compare: the report of run directories, or `python -m compare validation` (compare/cli.py)."""
import sys

from .cli import main

sys.exit(main(sys.argv[1:]))
