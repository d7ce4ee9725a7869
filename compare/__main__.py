"""python -m compare: the report (compare/cli.py), or `python -m compare sweep ...` (compare/sweep.py)."""
import sys


def _dispatch(argv: list[str]) -> int:
    if argv[:1] == ["sweep"]:
        from .sweep import main as sweep_main

        return sweep_main(argv[1:])
    from .cli import main

    return main(argv)


sys.exit(_dispatch(sys.argv[1:]))
