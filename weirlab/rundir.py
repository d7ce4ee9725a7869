"""The one run-directory rule of both solvers, and atomic writes.

A run directory is created fresh, or used when it exists and is empty; otherwise it is refused, unless
``force`` is given and the directory is recognisably an earlier run of the same tool (the tool's own
``is_ours`` test: nothing in it but what that tool writes), which is then replaced. Nothing else is ever
deleted.
"""
from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path
from typing import Callable, Iterator, Literal

Action = Literal["create", "empty", "replace"]


class RunDirError(ValueError):
    """A run directory that may not be used; the message names it and says why."""


def check(run: Path, force: bool, is_ours: Callable[[Path], bool], tool: str) -> Action:
    """What claiming ``run`` would do: 'create' (absent), 'empty' (an empty directory, used as it is) or
    'replace' (``force``, an earlier run of ``tool``). RunDirError when it may not be used. Changes nothing."""
    run = Path(run)
    if not (run.exists() or run.is_symlink()):
        return "create"
    if run.is_dir() and not run.is_symlink() and not any(run.iterdir()):
        return "empty"
    if not force:
        raise RunDirError(f"{run}: exists; give another -o, remove it, or --force to replace an earlier {tool} "
                          "run there")
    if not is_ours(run):
        # "an SPH run" (an acronym read letter by letter), "a foam_cases run"
        article = "an" if (tool.isupper() and tool[0] in "AEFHILMNORSX") or tool[0] in "aeiou" else "a"
        raise RunDirError(f"{run}: exists and is not {article} {tool} run directory (it holds other files); "
                          "not replacing it")
    return "replace"


def claim(run: Path, force: bool, is_ours: Callable[[Path], bool], tool: str, make: bool = True) -> Action:
    """Apply :func:`check`: remove an earlier run being replaced, then (``make``) create the empty
    directory and its parents. Returns the action taken."""
    run = Path(run)
    what = check(run, force, is_ours, tool)
    if what == "replace":
        shutil.rmtree(run)
    if make and what != "empty":
        run.mkdir(parents=True)
    return what


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` under a temporary name in the same directory, flushed to the disk, then
    rename it over: a reader sees the old file or the new one, whole."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def staged_dir(out: Path) -> Iterator[Path]:
    """A temporary directory beside ``out`` to write a page (report, sweep, rating) into: on a normal exit it
    replaces ``out`` as a whole (a reader sees the old page or the new one, whole); on an exception it is
    removed and ``out`` is left as it was."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.rename(out, old / out.name)
            os.rename(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.rename(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
