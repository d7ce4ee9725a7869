"""compare.animate (the GIF of a run pair) and compare.paraview_view (the pvpython script), on synthetic runs
of both solvers (compare._synthetic: the water body of Eqs. 1-2)."""
from __future__ import annotations

import ast
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from compare import animate as anim
from compare._synthetic import write_foam_run, write_sph_run
from compare.cli import main as compare_main
from compare.paraview_view import script_text, write_view
from weirlab.reference import lower_nappe, upper_nappe

TIMES = (1.0, 2.0, 3.0, 4.0)


@pytest.fixture(scope="module")
def pair(tmp_path_factory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("pair")
    s = write_sph_run(d / "sph", h=0.5, dx=0.04, times=TIMES, shifts=(0.0, 0.02, 0.04, 0.0), t_end=4.0)
    f = write_foam_run(d / "foam", h=0.5, cell=0.04, times=TIMES, shifts=(0.0, 0.02, 0.04, 0.0), t_end=4.0)
    return s, f


def test_frame_plan_takes_the_nearest_frame_of_each_run():
    """Yardstick: times spread over [latest first frame, earliest last frame]; indices nearest in time."""
    plan = anim.frame_plan(np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.5, 1.5, 2.5]), 5)
    assert [round(t, 6) for t, _, _ in plan] == [0.5, 1.0, 1.5, 2.0, 2.5]
    assert [i for _, i, _ in plan] == [0, 1, 1, 2, 2] or [i for _, i, _ in plan] == [1, 1, 2, 2, 3]
    assert [j for _, _, j in plan] == [0, 0, 1, 1, 2] or [j for _, _, j in plan] == [0, 1, 1, 2, 2]
    for t, i, j in plan:
        assert abs([0.0, 1.0, 2.0, 3.0][i] - t) <= 0.5 and abs([0.5, 1.5, 2.5][j] - t) <= 0.5


def test_nappes_are_eqs_1_and_2_in_metres_inside_their_ranges():
    """Yardstick: Eq. 1 on -1 < x/h < 2 and Eq. 2 on 0 < x/h < 1.5, scaled by h, to 1e-12."""
    h = 0.4
    xu, yu, xl, yl = anim.nappes(h)
    assert xu.min() == pytest.approx(-h) and xu.max() == pytest.approx(2 * h)
    assert xl.min() == pytest.approx(0.0) and xl.max() == pytest.approx(1.5 * h)
    np.testing.assert_allclose(yu, h * upper_nappe(xu / h), atol=1e-12)
    np.testing.assert_allclose(yl, h * lower_nappe(xl / h), atol=1e-12)


def test_the_gif_has_the_frames_and_is_small_enough_to_embed(pair, tmp_path):
    """Yardstick: as many frames as asked, under 2 MB, the two panels drawn (the left panel holds the
    pressure colours of the particles, the right panel the VOF water colour)."""
    s, f = pair
    out = anim.animate(s, f, tmp_path / "a.gif", frames=6)
    assert out.stat().st_size < 2e6
    im = Image.open(out)
    assert im.n_frames == 6
    im.seek(3)
    rgb = np.asarray(im.convert("RGB")).astype(int)
    w = rgb.shape[1]
    water = (np.abs(rgb - np.array([0x9E, 0xCA, 0xE1])).sum(axis=2) < 30)
    assert water[:, w // 2:].sum() > 50 * water[:, : w // 2].sum() + 100  # the VOF water, right only
    assert not list(tmp_path.glob(".*tmp*"))  # the temporary file was renamed


def test_the_cli_refuses_what_it_did_not_write(pair, tmp_path):
    s, f = pair
    other = tmp_path / "notes.gif"
    other.write_text("my notes")
    assert anim.main([str(s), str(f), "-o", str(other)]) == 2
    assert other.read_text() == "my notes"
    assert anim.main([str(s), str(f), "-o", str(s / "x.gif")]) == 2  # inside a run directory
    assert not (s / "x.gif").exists()
    assert anim.main([str(s), str(f), "-o", str(tmp_path / "x.png")]) == 2
    assert anim.main([str(s), str(f), "--frames", "0", "-o", str(tmp_path / "y.gif")]) == 2
    assert anim.main([str(f), str(s), "-o", str(tmp_path / "z.gif")]) == 1  # solvers swapped
    assert not (tmp_path / "z.gif").exists()
    ok = tmp_path / "ok.gif"
    assert compare_main(["animate", str(s), str(f), "-o", str(ok), "--frames", "2"]) == 0
    assert anim.main([str(s), str(f), "-o", str(ok), "--frames", "3"]) == 0  # an earlier GIF is replaced
    assert Image.open(ok).n_frames == 3


def test_paraview_script_opens_both_runs_with_one_camera(pair, tmp_path):
    """The script parses as Python, names the runs' series.pvd and case.foam by absolute path, links the two
    views' cameras and draws Eqs. 1-2; with pvpython (and an X server: xvfb-run) on the machine it renders."""
    s, f = pair
    text = script_text(s, f)
    ast.parse(text)
    assert repr(str((s / "series.pvd").resolve())) in text and repr(str((f / "case.foam").resolve())) in text
    assert "AddCameraLink(left, right" in text and "PVDReader" in text and "OpenFOAMReader" in text
    tree = ast.parse(text)
    consts = {t.targets[0].id: ast.literal_eval(t.value) for t in tree.body
              if isinstance(t, ast.Assign) and isinstance(t.targets[0], ast.Name) and t.targets[0].id.endswith(("EQ1", "EQ2"))}
    eq1 = np.array(consts["FOAM_EQ1"]).reshape(-1, 3)
    h = eq1[-1, 0] / 2.0  # the last point is x/h = 2
    np.testing.assert_allclose(eq1[:, 1], h * upper_nappe(eq1[:, 0] / h), atol=2e-5)
    out = write_view(s, f, tmp_path / "view.py")
    pv, xvfb = shutil.which("pvpython"), shutil.which("xvfb-run")
    if not (pv and xvfb):
        pytest.skip("pvpython or xvfb-run not installed: the script was checked for syntax and paths only")
    png = tmp_path / "view.png"
    for attempt in range(4):  # more tries where the X server (xvfb-run -a) did not come up on a busy machine
        r = subprocess.run([xvfb, "-a", "-s", "-screen 0 1280x1024x24", pv, "--force-offscreen-rendering", str(out),
                            "--screenshot", str(png)], capture_output=True, text=True, timeout=300)
        if r.returncode == 0 and png.is_file():
            break
        time.sleep(2.0 * (attempt + 1))
    assert r.returncode == 0 and png.is_file(), r.stdout[-2000:] + r.stderr[-2000:]
    assert Image.open(png).size == (1600, 600)


def test_report_with_animate_holds_the_gif_and_the_script(pair, tmp_path):
    s, f = pair
    out = tmp_path / "rep"
    assert compare_main([str(s), str(f), "-o", str(out), "--animate", "--max-frames", "4"]) == 0
    assert (out / "animation.gif").is_file() and (out / "paraview_view.py").is_file()
    assert "data:image/gif;base64," in (out / "index.html").read_text()
    assert "animation.gif" in (out / "report.md").read_text()
    assert compare_main([str(s), str(f), "-o", str(out), "--max-frames", "4"]) == 0  # replaced as a report
    assert not (out / "animation.gif").exists()


def test_module_entry_point(pair, tmp_path):
    s, f = pair
    r = subprocess.run([sys.executable, "-m", "compare.animate", str(s), str(f), "-o", str(tmp_path / "m.gif"),
                        "--frames", "2"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "MB, 2 frames" in r.stdout
