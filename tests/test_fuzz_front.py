"""Fuzzing the front ends: hostile scenes (structure-aware mutations of sph/scenes/*.toml and byte-level
ones) through ``python -m sph run``, and hostile arguments for the three CLIs (sph, compare, foam_cases
with --check: interFoam is never started). Each case runs with a timeout and a 4 GiB address-space cap
(tests/fuzz/runner.py). The fast slice runs in ``make test``; the full run is ``make fuzz`` (-m fuzz).

Target: no traceback, no signal, no hang, and every exit 2 names the file and the key."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fuzz.generate import Case, cases, dumps, real_scenes  # noqa: E402
from fuzz.runner import BAD, Runner, report, tally  # noqa: E402

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def runner(tmp_path_factory):
    if not (REPO / "build" / "sph").is_file():
        pytest.skip("the SPH core is not built (make build/sph)")
    return Runner(tmp_path_factory.mktemp("fuzz"))


def _run_all(runner: Runner, cs: list[Case], title: str) -> None:
    out = [runner.run(c) for c in cs]
    text = report(out, title)
    print("\n" + text)
    c = tally(out)
    assert sum(c.values()) == len(cs)
    assert not any(c.get(k) for k in BAD), text


def test_generator_is_deterministic_and_covers_every_target():
    a, b = cases(400, seed=7), cases(400, seed=7)
    assert [(x.target, x.argv, x.scene) for x in a] == [(x.target, x.argv, x.scene) for x in b]
    assert {x.target for x in a} == {"sph", "compare", "foam"}
    assert sum(x.scene is not None and b"[weir]" in x.scene for x in a) > 5  # the weir scene too


def test_the_toml_writer_round_trips_the_real_scenes():
    import tomllib

    for name, d in real_scenes().items():
        assert tomllib.loads(dumps(d)) == d, name


def test_fuzz_slice(runner):
    """The fast deterministic slice: 320 cases."""
    _run_all(runner, cases(320, seed=12), "fuzz slice (seed 12)")


@pytest.mark.fuzz
def test_fuzz_full(runner):
    """The full run: 5,000 cases of another seed."""
    _run_all(runner, cases(5000, seed=2026), "fuzz full (seed 2026)")


@pytest.mark.parametrize("n,seed", [(400, 3), pytest.param(5000, 4, marks=pytest.mark.fuzz)])
def test_foam_parameters_validate_or_refuse_naming_the_key(n, seed):
    """The OpenFOAM parameters (the driver's validation only: nothing is written, interFoam never runs):
    a hostile value is refused with ParameterError naming its key, or the set is valid."""
    import dataclasses

    from fuzz.generate import foam_parameter_cases

    from foam_cases.case import ParameterError, Parameters

    names = {f.name for f in dataclasses.fields(Parameters)}
    counts = {"refused": 0, "valid": 0}
    for kw in foam_parameter_cases(n, seed):
        try:
            Parameters(**kw).validate()
            counts["valid"] += 1
        except ParameterError as e:
            key = str(e).split(": ")[1]
            assert key in names, e
            counts["refused"] += 1
    print(f"\nfoam parameters (seed {seed}): {n} cases: {counts}")
    assert sum(counts.values()) == n
