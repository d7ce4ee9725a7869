"""python -m studies sweep|weir-runs ...: see studies/__init__.py."""
from __future__ import annotations

import sys

from studies import sweep, weir_runs

COMMANDS = {"sweep": sweep.main, "weir-runs": weir_runs.main}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] not in COMMANDS:
        print("usage: python -m studies {" + "|".join(COMMANDS) + "} [options]  (COMMAND --help for each)",
              file=sys.stderr)
        return 0 if argv[:1] in (["-h"], ["--help"]) else 2
    return COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
