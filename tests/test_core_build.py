"""The core as built: its symmetric pair loops are vectorised.

About 80 % of a weir run is the symmetric pair loop (sph/forces_pairs.h). Its ``omp simd`` loop is vectorised
only where GCC can if-convert the kernels' ``q < 2 ?`` selects; with trapping math (GCC's default) it sinks
the kernel terms into the branch and leaves the whole loop scalar, silently, and a weir run then takes about
1.3x longer. The Makefile's -fno-trapping-math allows it. This test reads the built binary: every
instantiation of the symmetric loop (sympair_<kernel>_<viscosity>_<boundary>_<density>) must hold packed
double-precision multiplies (x86-64: mulpd / vmulpd / vfmadd...pd), on a machine with AVX2 in 32-byte
registers (with 32-bit neighbour indices GCC ran the 4 lanes as pairs of 16-byte vectors). Skipped where
objdump is missing or the machine is not x86-64.
"""
from __future__ import annotations

import platform
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SPH = ROOT / "build" / "sph"
PACKED = re.compile(r"\b(v?mulpd|vfn?m(add|sub)\d{3}pd)\b")
MIN_PACKED = 20  # a vectorised instantiation holds 80-130 of them; a scalar one none


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64") or shutil.which("objdump") is None,
                    reason="reads x86-64 machine code with objdump")
def test_every_symmetric_pair_loop_is_vectorised():
    subprocess.run(["make", "-s", "-C", str(ROOT), "build/sph"], check=True, capture_output=True)
    asm = subprocess.run(["objdump", "-d", "--no-show-raw-insn", str(SPH)], check=True, capture_output=True,
                         text=True).stdout
    # with AVX2 (-march=native) the lanes must run in 32-byte (or, AVX-512, 64-byte) registers, not as pairs of
    # 16-byte ones
    try:
        avx2 = " avx2" in Path("/proc/cpuinfo").read_text()
    except OSError:
        avx2 = False
    counts: dict[str, int] = {}
    fn = None
    for line in asm.splitlines():
        m = re.match(r"^[0-9a-f]+ <([^>]+)>:$", line)
        if m:
            fn = m.group(1)
            if fn.startswith("sympair_"):
                counts[fn] = 0
            continue
        if fn in counts and PACKED.search(line) and (not avx2 or "%ymm" in line or "%zmm" in line):
            counts[fn] += 1
    assert len(counts) >= 24, sorted(counts)  # every kernel x viscosity x boundary x density of schemes.def
    scalar = {f: n for f, n in counts.items() if n < MIN_PACKED}
    assert not scalar, f"pair loops left scalar (packed multiplies per instantiation): {scalar}"
    assert "sympair_wendland_laminar_dynamic_delta" in counts  # the weir's scheme (sph/scenes/weir.toml)


def test_bench_times_a_baseline_core_beside_this_one(tmp_path: Path):
    """`make bench BASELINE=core`: each run is made with both cores, and the ratio printed; a missing baseline
    stops at input (exit 2). Here the baseline is this core itself: the ratio is a number, not a timing claim."""
    py = ROOT / ".venv" / "bin" / "python"
    cmd = [str(py), "-m", "sph", "bench", "--dx", "0.08", "--weir-dx", "0", "--steps", "5", "--threads", "1",
           "--schemes", "paper"]
    r = subprocess.run(cmd + ["--baseline", str(SPH)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("this core vs baseline"))
    ratio = r"\S+ vs \S+: \d+\.\d\dx"
    assert re.search(rf"dam break dx = 0\.08 m, paper, 1 thread\(s\): particle-steps/s {ratio}; per CPU second {ratio}$",
                     line), line
    bad = subprocess.run(cmd + ["--baseline", str(tmp_path / "nope")], cwd=ROOT, capture_output=True, text=True)
    assert bad.returncode == 2 and "--baseline" in bad.stderr
