"""Fuzzing the SPH core's reader of the resolved scene (build/sph RUN/scene.json).

Hostile scene.json files are derived from real resolved scenes (`python -m sph resolve` of sph/scenes/*.toml
at a coarse dx): structure-aware mutations (a quarter of them mild: other valid schemes, numbers scaled by 0.5..2; the
others hostile: a value replaced by a hostile one of any type, numbers scaled by
powers of ten, keys dropped or added, lists emptied, duplicated or blown up to thousands of vertices, names
with separators, quotes, control characters or too many characters, coordinates far away) and byte-level
mutations of the JSON text (flips, insertions, deletions, truncation, NUL and non-UTF-8 bytes, 400-digit
numbers). Each case runs the core on one thread with a timeout, an address-space cap (not under ASan, which
reserves terabytes of address space) and --max-steps / --max-particles so that accepted cases stay small.

Outcomes by class: `refused` (exit 2 and one line `scene.json: KEY: problem (got VALUE)`), `ran` (exit 0, or
exit 1 with summary.json status failed), and the defects: `unnamed` (exit 2 without naming scene.json and the
key), `other_exit` (any other status, or no summary.json), `signal`, `sanitizer` (an ASan/UBSan report),
`hang` (past the timeout). Target: no defect at all.

The fast slice (300 cases, fixed seed) is part of `make test` and of `make test-asan` (SPH_FUZZ_CORE points
it at build/asan/sph); the full run (5,000 cases) is marked `fuzz` (`make fuzz-core`).
"""
from __future__ import annotations

import collections
import copy
import json
import os
import random
import re
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from sph import scene as S

ROOT = Path(__file__).resolve().parents[1]
SPH = Path(os.environ.get("SPH_FUZZ_CORE", ROOT / "build" / "sph")).resolve()  # the cases run in their own cwd
ASAN = "asan" in SPH.parts or "asan" in SPH.name
TIMEOUT = 120.0 if ASAN else 30.0  # [s] a case past this is a hang (accepted cases run 5 steps)
AS_CAP = 4 << 30  # [bytes] address-space cap of each case (plain build)
CORE_ARGS = ["--quiet", "--threads", "1", "--max-steps", "5", "--max-particles", "200000"]
NAMED = re.compile(r"^scene\.json: [^:\n]+: .+\(got .*\)$")

# coarse resolved scenes: (scene file, overrides)
SEEDS = [
    ("weir.toml", ["numerics.dx=0.08", "run.t_end=0.05"]),
    ("dambreak.toml", ["numerics.dx=0.05", "run.t_end=0.05"]),
    ("still_water.toml", ["numerics.dx=0.05", "run.t_end=0.05"]),
    ("bench_dambreak.toml", ["numerics.dx=0.08", "run.t_end=0.05"]),
]

HOSTILE = [
    None, True, False, 0, -1, 1, 2, 0.5, -0.5, 1e-308, 5e-324, 1e308, -1e308, 2**31, 2**31 - 1, -2**31, 2**63,
    2**64, 10**400, 1e4, -1e4, 1e6, 1e7, 1e-5, 1e-9, "", " ", "x" * 63, "x" * 64, "y" * 5000, "a,b", 'q"q',
    "line\nbreak", "tab\t", "\u00e9\u6c34", "../../etc", "/abs/path", "NaN", "inf", "1e3", [], [0], [1, 2],
    [1, 2, 3, 4], [[0, 0]], [[0, 0], [1, 0]], [[0, 0], [1, 0], [1, 1]], [None, None], [[1e300, 1e300]] * 3,
    {}, {"a": 1}, [[0, 0], [0, 0], [0, 0]],
]
NAMES = ["a,b", 'x"y', "", "x" * 64, "x" * 63, "t", "energy", "new\nline", "ok", "\u00e9t\u00e9", "head"]


def _resolve(out: Path, toml: str, sets: list[str]) -> dict:
    cmd = [sys.executable, "-m", "sph", "resolve", str(ROOT / "sph" / "scenes" / toml), "-o", str(out)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
    return json.loads(out.read_text())


@pytest.fixture(scope="module")
def seeds(tmp_path_factory) -> list[dict]:
    subprocess.run(["make", "-s", "-C", str(ROOT), "build/sph"], check=True, capture_output=True)
    if not SPH.exists():
        pytest.skip(f"{SPH} is not built")
    d = tmp_path_factory.mktemp("seeds")
    return [_resolve(d / f"{i}.json", toml, sets) for i, (toml, sets) in enumerate(SEEDS)]


# ---------------------------------------------------------------------------------------------- mutations
def _paths(node, prefix=()):
    """every (container path) of the tree: dict keys and list indices"""
    yield prefix
    if len(prefix) > 12:  # deep nesting from an earlier mutation: not walked into
        return
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node[:8]):
            yield from _paths(v, prefix + (i,))


def _get(root, path):
    for p in path:
        root = root[p]
    return root


def _set(root, path, value):
    if not path:
        return value
    _get(root, path[:-1])[path[-1]] = value
    return root


def _mutate_tree(rng: random.Random, sc):
    paths = [p for p in _paths(sc) if p]
    path = rng.choice(paths)
    cur = _get(sc, path)
    parent = _get(sc, path[:-1])
    op = rng.randrange(12)
    if op == 0:  # a hostile value of any type
        return _set(sc, path, copy.deepcopy(rng.choice(HOSTILE)))
    if op == 1 and isinstance(cur, (int, float)) and not isinstance(cur, bool):  # scale by a power of ten
        return _set(sc, path, cur * 10.0 ** rng.randint(-9, 9) * rng.choice([1, 1, -1]))
    if op == 2:  # drop the key / element
        if isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent.pop(path[-1])
        return sc
    if op == 3 and isinstance(parent, dict):  # an unknown key beside it
        parent["unknown_" + str(rng.randrange(100))] = rng.choice(HOSTILE)
        return sc
    if op == 4 and isinstance(cur, list) and cur:  # duplicate or blow up a list
        n = rng.choice([2, 3, 20, 200, 5000])
        return _set(sc, path, [copy.deepcopy(rng.choice(cur)) for _ in range(n)])
    if op == 5 and isinstance(cur, list):  # empty or shuffle
        if rng.random() < 0.5:
            return _set(sc, path, [])
        rng.shuffle(cur)
        return sc
    if op == 6 and isinstance(cur, str):  # hostile names
        return _set(sc, path, rng.choice(NAMES))
    if op == 7:  # the number as a string, the string as a number
        return _set(sc, path, str(cur) if not isinstance(cur, str) else rng.choice([1, 0.0, -3]))
    if op == 8 and isinstance(cur, (int, float)) and not isinstance(cur, bool):  # far coordinates
        return _set(sc, path, rng.choice([1e4, -1e4, 1e6, -1e6, 1e6 + 1, 3e5]))
    if op == 9:  # deep nesting
        v = 0
        for _ in range(rng.choice([10, 50, 150])):  # deeper: _mutate_bytes (copy.deepcopy's recursion)
            v = [v]
        return _set(sc, path, v)
    return _special(rng, sc)


def _special(rng: random.Random, sc):
    """mutations aimed at the limits and the silent-corruption cases"""
    k = rng.randrange(10)
    if k == 0 and isinstance(sc.get("numerics"), dict):
        sc["numerics"]["dx"] = rng.choice([1e-5, 1e-4, 1e-3, 0.002, 0.01])
    elif k == 1:
        sc["domain"] = rng.choice([[-1e4, -1e4, 1e4, 1e4], [-1e6, -1e6, 1e6, 1e6], [0, 0, 1e-3, 1e-3]])
    elif k == 2 and isinstance(sc.get("walls"), list) and sc["walls"] and isinstance(sc["walls"][0], dict):
        n = rng.choice([4097, 6000])  # zig-zag wall of many vertices, close to the fluid
        sc["walls"].append({"name": "zig", "polyline": [[-1.0 + 1e-4 * i, 5.0 + 0.01 * (i % 2)] for i in range(n)]})
    elif k == 3:
        sc["probes"] = [{"name": rng.choice(NAMES) + str(i % 3), "x": 0.1 * i} for i in range(rng.choice([2, 17]))]
    elif k == 4 and isinstance(sc.get("run"), dict):
        sc["run"][rng.choice(["t_end", "probe_interval", "snapshot_interval"])] = rng.choice([1e6, 1e-7, 1e-6, 1e5])
    elif k == 5 and isinstance(sc.get("inlets"), list) and sc["inlets"]:
        sc["inlets"] = [copy.deepcopy(sc["inlets"][0]) for _ in range(rng.choice([2, 127, 128, 300]))]
    elif k == 6 and isinstance(sc.get("fluid"), list) and sc["fluid"] and isinstance(sc["fluid"][0], dict):
        f = sc["fluid"][0]
        f["polygon"] = [[1e4 * rng.choice([-1, 1]), 1e4 * rng.choice([-1, 1])] for _ in range(4)]
    elif k == 7 and isinstance(sc.get("physics"), dict):
        sc["physics"]["gravity"] = rng.choice([[0, 0], [0, -1e5], [1e308, 0], [0, 9.81]])
    elif k == 8:
        sc["name"] = rng.choice(["x" * 64, "a/b", "../..", "\u00e9"])
    else:
        sc["outlets"] = [{"name": "o", "box": [0, 0, 1, 1]}] * rng.choice([1, 1001])
    return sc


def _mutate_bytes(rng: random.Random, text: bytes) -> bytes:
    b = bytearray(text)
    for _ in range(rng.choice([1, 1, 2, 5, 20])):
        op = rng.randrange(9)
        i = rng.randrange(len(b) + 1)
        if op == 0 and b:
            b[min(i, len(b) - 1)] ^= 1 << rng.randrange(8)
        elif op == 1:
            b[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
        elif op == 2:
            del b[i:i + rng.randint(1, 64)]
        elif op == 3:
            b = b[:i]
        elif op == 4:
            b[i:i] = b"\x00"
        elif op == 5:
            b[i:i] = rng.choice([b"\xff\xfe", b"\xc3(", b"\xed\xa0\x80"])
        elif op == 6:
            m = re.search(rb"[0-9]+", bytes(b[i:]))
            if m:
                s = i + m.start()
                b[s:s + len(m.group())] = b"9" * rng.choice([20, 400, 5000])
        elif op == 7:
            j = rng.randrange(len(b) + 1)
            b[j:j] = b[i:i + 200]
        else:  # nesting beyond cJSON's limit (1000)
            n = rng.choice([999, 1001, 5000])
            b = bytearray(b"[" * n) + b + bytearray(b"]" * n)
    return bytes(b)


# the scheme keys and their names: the rows of sph/scene_keys.toml, whose names are sph/schemes.def's
SCHEMES = {k.key.split(".")[1]: list(k.allowed) for k in S.JSON_KEYS if k.schemes}


def _mild(rng: random.Random, sc: dict) -> dict:
    """a plausible scene: other valid schemes, numbers scaled by 0.5..2 (the runs of the core get fuzzed)"""
    num = sc["numerics"]
    for k, names in SCHEMES.items():
        if rng.random() < 0.5:
            num[k] = rng.choice(names)
    paths = [p for p in _paths(sc) if p and isinstance(_get(sc, p), float)]
    for p in rng.sample(paths, min(len(paths), rng.choice([1, 2, 5]))):
        _set(sc, p, _get(sc, p) * rng.uniform(0.5, 2.0))
    return sc


def make_case(rng: random.Random, seeds: list[dict]) -> bytes:
    sc = copy.deepcopy(rng.choice(seeds))
    if rng.random() < 0.25:
        return json.dumps(_mild(rng, sc)).encode()
    for _ in range(rng.choice([1, 1, 1, 2, 3])):
        try:
            sc = _mutate_tree(rng, sc) if isinstance(sc, (dict, list)) and sc else sc
        except RecursionError:  # a value nested too deep for Python to copy: keep the scene as it is
            break
    try:
        text = json.dumps(sc).encode()  # an overflowed number gives an Infinity token: invalid JSON
    except RecursionError:
        text = b"[" * 3000
    if rng.random() < 0.3:
        text = _mutate_bytes(rng, text)
    return text


# ---------------------------------------------------------------------------------------------- execution
def _limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (AS_CAP, AS_CAP))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))


def run_case(case_dir: Path, text: bytes) -> tuple[str, str]:
    """run the core on one scene; (outcome class, the first stderr line)"""
    case_dir.mkdir(parents=True)
    (case_dir / "scene.json").write_bytes(text)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    try:
        r = subprocess.run([str(SPH), str(case_dir / "scene.json"), *CORE_ARGS], capture_output=True, timeout=TIMEOUT,
                           env=env, preexec_fn=None if ASAN else _limit_memory, cwd=case_dir)
    except subprocess.TimeoutExpired:
        return "hang", ""
    err = r.stderr.decode(errors="replace")
    first = err.strip().splitlines()[0] if err.strip() else ""
    if "Sanitizer" in err or "runtime error:" in err or r.returncode == 86:
        return "sanitizer", err[-2000:]
    if r.returncode < 0:
        return "signal", f"signal {-r.returncode}: {first}"
    if r.returncode == 2:
        return ("refused" if NAMED.match(first) and len(err.strip().splitlines()) == 1 else "unnamed"), first
    if r.returncode in (0, 1):
        try:
            status = json.loads((case_dir / "summary.json").read_text())["status"]
        except (OSError, ValueError, KeyError):
            return "other_exit", f"exit {r.returncode} without a readable summary.json: {first}"
        want = ("completed", "steady") if r.returncode == 0 else ("failed",)
        return ("ran" if status in want else "other_exit"), f"exit {r.returncode}, status {status}"
    return "other_exit", f"exit {r.returncode}: {first}"


DEFECTS = ("unnamed", "other_exit", "signal", "sanitizer", "hang")


def fuzz(seeds: list[dict], n: int, seed: int, work: Path) -> collections.Counter:
    rng = random.Random(seed)
    counts: collections.Counter = collections.Counter()
    bad: list[str] = []
    keep = work / "defects"
    for i in range(n):
        text = make_case(rng, seeds)
        d = work / f"case{i:05d}"
        cls, msg = run_case(d, text)
        counts[cls] += 1
        if cls in DEFECTS:
            keep.mkdir(exist_ok=True)
            shutil.copy(d / "scene.json", keep / f"case{i:05d}.json")
            bad.append(f"case {i} ({keep / f'case{i:05d}.json'}): {cls}: {msg[:300]}")
        shutil.rmtree(d)  # the case's own directory (this test wrote it)
    print(f"\n{SPH}: {n} cases (seed {seed}): " + ", ".join(f"{k} {counts[k]}" for k in ("refused", "ran") + DEFECTS))
    for b in bad[:20]:
        print("  " + b)
    assert not bad, f"{len(bad)} defects: " + "; ".join(bad[:5])
    return counts


def test_fuzz_core_fast_slice(seeds, tmp_path: Path) -> None:
    counts = fuzz(seeds, 300, seed=12, work=tmp_path)
    # the slice exercises both sides: refusals and runs
    assert counts["refused"] > 50 and counts["ran"] > 20, counts


@pytest.mark.fuzz
def test_fuzz_core_full(seeds, tmp_path: Path) -> None:
    counts = fuzz(seeds, int(os.environ.get("SPH_FUZZ_CASES", "5000")), seed=1212, work=tmp_path)
    assert counts["refused"] > 500 and counts["ran"] > 200, counts


def test_fuzz_case_generator_is_deterministic(seeds) -> None:
    a = [make_case(random.Random(5), seeds) for _ in range(3)]
    b = [make_case(random.Random(5), seeds) for _ in range(3)]
    assert a == b
