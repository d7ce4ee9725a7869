"""compare.surfaces: the kernel, the SPH fluid indicator, the VOF contour, reading surfaces off."""
import math

import numpy as np
import pytest

from compare._synthetic import lower_surface, upper_surface, write_foam_run
from compare.readers import read_run
from compare.surfaces import (Surface, cubic_spline_2d, foam_surface, particle_indicator, read_off,
                              surface_from_contour)


def _integral_2d(w, h):
    r = np.linspace(0, 2.2 * h, 200001)
    return float(np.trapezoid(w(r / h, h) * 2 * np.pi * r, r))


def test_cubic_spline_integrates_to_one_and_is_continuous():
    for h in (0.013, 1.0):
        assert _integral_2d(cubic_spline_2d, h) == pytest.approx(1.0, rel=1e-6)
        eps = 1e-9
        for q in (1.0, 2.0):
            assert cubic_spline_2d(q - eps, h) == pytest.approx(cubic_spline_2d(q + eps, h), abs=1e-6 / h ** 2)
        assert cubic_spline_2d(2.5, h) == 0.0


def test_the_papers_printed_eq12_is_neither_normalised_nor_continuous():
    """Eq. 12 as printed, (2 - q)^3 without 1/6: it jumps at q = 1 and integrates to 29/14 = 2.07, not 1."""
    def printed(q, h):
        a = 15 / (7 * math.pi * h * h)
        return a * np.where(q < 1, 2 / 3 - q * q + 0.5 * q ** 3, np.where(q <= 2, (2 - q) ** 3, 0.0))
    assert printed(1 - 1e-9, 1.0) != pytest.approx(printed(1 + 1e-9, 1.0), rel=0.1)
    assert _integral_2d(printed, 1.0) == pytest.approx(29 / 14, rel=2e-3)


def _lattice(dx, top, x0=-0.6, x1=0.6, depth=0.5, shape=None):
    xs = (np.arange(np.floor(x0 / dx), np.ceil(x1 / dx)) + 0.5) * dx
    ys = top - (np.arange(0, int(depth / dx)) + 0.5) * dx
    X, Y = np.meshgrid(xs, ys)
    X, Y = X.ravel(), Y.ravel()
    if shape is not None:
        keep = Y < shape(X)
        X, Y = X[keep], Y[keep]
    return np.column_stack([X, Y])


@pytest.mark.parametrize("dx", [0.01, 0.02, 0.04])
def test_indicator_recovers_a_flat_surface_from_a_lattice_below_it(dx):
    """Particles at y = -(k + 1/2) dx: the 0.5 iso-line lies at y = 0, to well under dx; 1 in the bulk."""
    xy = _lattice(dx, 0.0)
    grid = particle_indicator(xy, dx * dx, 1.3 * dx, dx / 2, (-0.5, -0.4, 0.5, 0.2))
    c = grid.point_data["indicator"].reshape(grid.dimensions[1], grid.dimensions[0])
    bulk = c[(np.arange(c.shape[0]) * dx / 2 - 0.4) < -0.1][:, 20:-20]
    assert np.abs(bulk - 1).max() < 0.005
    s = surface_from_contour(grid.contour([0.5], scalars="indicator"), 0.0)
    ys = np.concatenate([s.crossings(x) for x in np.linspace(-0.3, 0.3, 13)])
    assert np.abs(ys).max() < 0.01 * dx


def test_a_lone_particle_stays_below_one_half():
    dx = 0.02
    g = particle_indicator(np.array([[0.0, 0.0]]), dx * dx, 1.3 * dx, dx / 4, (-0.1, -0.1, 0.1, 0.1))
    assert g.point_data["indicator"].max() == pytest.approx((2 / 3) * 15 / (7 * math.pi * 1.69), rel=1e-3)
    assert g.point_data["indicator"].max() < 0.5


def test_indicator_recovers_the_eq1_surface_from_a_lattice_below_it():
    """A curved, sloping surface (Eq. 1, h = 0.5 m): the lattice itself steps by dx/2, the iso-line stays
    within a third of dx on average of the true surface."""
    dx, h = 0.02, 0.5
    xy = _lattice(dx, 0.6, -0.5, 1.0, 1.2, shape=lambda x: upper_surface(x, h))
    grid = particle_indicator(xy, dx * dx, 1.3 * dx, dx / 2, (-0.45, -0.6, 0.95, 0.7))
    s = surface_from_contour(grid.contour([0.5], scalars="indicator"), 0.0)
    x = np.linspace(-0.4, 0.9, 60)
    err = np.array([s.column(xk, 2 * dx)[0] for xk in x]) - upper_surface(x, h)
    assert np.sqrt(np.mean(err ** 2)) < 0.33 * dx
    assert np.abs(err).max() < 0.6 * dx


def _polyline(x, y):
    p = np.column_stack([x, y])
    return np.stack([p[:-1], p[1:]], axis=1)


def test_crossings_and_columns_on_analytic_segments():
    x = np.linspace(0, 1, 101)
    segs = np.concatenate([_polyline(x, 1.0 + 0 * x), _polyline(x, 0.2 + 0 * x),  # a water layer 0.2..1
                           _polyline(x, 1.5 + 0 * x), _polyline(x, 1.48 + 0 * x),  # a thin droplet above
                           _polyline(x, -0.5 + 0 * x)])  # a lone crossing below: a pool top
    s = Surface(0.0, segs)
    assert s.crossings(0.333) == pytest.approx([1.5, 1.48, 1.0, 0.2, -0.5])
    assert s.column(0.333) == pytest.approx((1.5, 1.48))
    assert s.column(0.333, min_thickness=0.05) == pytest.approx((1.0, 0.2))
    assert s.crossings(0.5).size == 5  # a shared vertex counts once
    bubble = Surface(0.0, np.concatenate([segs[:200], _polyline(x, 0.6 + 0 * x), _polyline(x, 0.59 + 0 * x)]))
    assert bubble.column(0.333) == pytest.approx((1.0, 0.6))  # a water column with an air gap in it
    assert bubble.column(0.333, min_thickness=0.05) == pytest.approx((1.0, 0.2))  # the gap closed
    assert all(math.isnan(v) for v in s.column(2.0))
    single = Surface(0.0, _polyline(x, 0.3 + 0 * x))
    top, bottom = single.column(0.5)
    assert top == pytest.approx(0.3) and math.isnan(bottom)


def test_read_off_exact_on_the_analytic_nappes():
    h = 0.56
    xu = np.linspace(-1.2 * h, 2.2 * h, 2001)
    xl = np.linspace(1e-6, 2.2 * h, 2001)
    s = Surface(3.0, np.concatenate([_polyline(xu, upper_surface(xu, h)), _polyline(xl, lower_surface(xl, h))]))
    x = np.linspace(-0.98 * h, 2 * h, 50)  # Eq. 1's range (the synthetic surface kinks at x = -h)
    p = read_off([s], x, 0.0, x_gauge=-0.9 * h)
    assert np.nanmax(np.abs(p.upper[0] - upper_surface(x, h))) < 1e-5
    low = x > 0
    assert np.nanmax(np.abs(p.lower[0, low] - lower_surface(x[low], h))) < 1e-5
    assert np.all(np.isnan(p.lower[0, ~low]))
    mean, lo, hi = p.stat("upper")
    assert np.array_equal(mean, lo) and np.array_equal(lo, hi)


def test_foam_contour_recovers_the_synthetic_surface(tmp_path):
    cell, h = 0.02, 0.5
    run = read_run(write_foam_run(tmp_path / "foam", h=h, cell=cell, times=(10.0,)))
    s, sl = foam_surface(run.foam_mesh(0), 10.0)
    assert "alpha.water" in sl.point_data
    x = np.linspace(0.05, 0.7, 30)
    p = read_off([s], x, 2 * cell)
    assert np.nanmax(np.abs(p.upper[0] - upper_surface(x, h))) < 0.25 * cell
    assert np.nanmax(np.abs(p.lower[0] - lower_surface(x, h))) < 0.25 * cell
    assert p.head[0] == pytest.approx(h, abs=0.05 * cell)


def _particles(xy, kind, density=None):
    import pyvista as pv
    poly = pv.PolyData(np.column_stack([xy, np.zeros(len(xy))]))
    poly.point_data["kind"] = np.asarray(kind, dtype=np.int32)
    poly.point_data["density"] = np.full(len(xy), 1000.0) if density is None else density
    return poly


def test_sph_surface_uses_fluid_particles_only_and_tolerates_disorder():
    """Wall (kind 1) and inlet-buffer (kind 2) particles above the water do not move the surface; a lattice
    jittered by +-0.15 dx still gives the flat surface to 0.08 dx RMS."""
    from compare.surfaces import sph_surface
    dx = 0.02
    fluid = _lattice(dx, 0.0)
    rng = np.random.default_rng(1)
    jittered = fluid + rng.uniform(-0.15 * dx, 0.15 * dx, fluid.shape)
    lid = np.column_stack([np.linspace(-0.6, 0.6, 61), np.full(61, 0.5 * dx)])  # touching the surface
    for xy in (fluid, jittered):
        p = _particles(np.concatenate([xy, lid, lid + [0, dx]]),
                       [0] * len(xy) + [1] * len(lid) + [2] * len(lid))
        s, _ = sph_surface(p, 0.0, dx, 1.3, (-0.5, -0.4, 0.5, 0.2))
        ys = np.array([s.column(x, 2 * dx)[0] for x in np.linspace(-0.3, 0.3, 25)])
        assert np.abs(ys).max() < 0.2 * dx  # the top row itself moves by up to 0.15 dx
        assert np.sqrt(np.mean(ys ** 2)) < 0.08 * dx  # smoother than the jitter itself (std 0.087 dx)


def test_sph_surface_volumes_follow_the_density():
    """V = m / rho: a lattice compressed to 0.99 dx spacing at rho = rho0 / 0.99^2 fills the same height."""
    from compare.surfaces import sph_surface
    dx = 0.02
    xy = _lattice(dx, 0.0) * 0.99
    p = _particles(xy, np.zeros(len(xy)), np.full(len(xy), 1000.0 / 0.99 ** 2))
    s, _ = sph_surface(p, 0.0, dx, 1.3, (-0.5, -0.4, 0.5, 0.2))
    assert s.column(0.05, 2 * dx)[0] == pytest.approx(0.0, abs=0.03 * dx)


def test_indicator_with_a_per_particle_h_equal_to_a_constant_is_the_scalar_one():
    """h as an array of one value per particle gives the scalar h's field bit for bit (a jittered lattice)."""
    dx = 0.02
    xy = _lattice(dx, 0.0, -0.3, 0.3, 0.2)
    xy = xy + np.random.default_rng(2).uniform(-0.2 * dx, 0.2 * dx, xy.shape)
    vol = np.full(len(xy), dx * dx)
    bounds = (-0.25, -0.25, 0.25, 0.1)
    scalar = particle_indicator(xy, vol, 1.3 * dx, dx / 2, bounds).point_data["indicator"]
    per = particle_indicator(xy, vol, np.full(len(xy), 1.3 * dx), dx / 2, bounds).point_data["indicator"]
    assert np.array_equal(scalar, per)


def _two_level_block(d, rho0=1000.0, x0=-0.4, x1=0.4, depth=0.3):
    """A block of water under y = 0: a lattice of spacing d for x < 0, d/2 for x > 0 (rows at -(k + 1/2) s, so
    the lattice's own top is y = 0 on both halves); positions [m], masses rho0 s^2 [kg/m], h = 1.3 s [m]."""
    parts = [_lattice(s, 0.0, a, b, depth) for s, a, b in ((d, x0, 0.0), (d / 2, 0.0, x1))]
    s = np.concatenate([np.full(len(p), sp) for p, sp in zip(parts, (d, d / 2))])
    return np.concatenate(parts), rho0 * s * s, 1.3 * s


def _top(s, x, d):
    return np.array([s.column(float(xk), 2 * d)[0] for xk in x])


def test_indicator_of_two_resolutions_is_one_inside_and_finds_the_top_on_both():
    """Spacing d left of x = 0, d/2 right of it (a quarter of the mass, half the h): c is 1 to 0.05 deep inside
    either half, and the 0.5 iso-line lies within d/2 of the block's top on both, across the change of level
    too (where c, a sum of kernels of two widths, departs from 1 by up to 0.17 in the bulk)."""
    d, rho0 = 0.02, 1000.0
    xy, mass, h = _two_level_block(d, rho0)
    grid = particle_indicator(xy, mass / rho0, h, d / 4, (-0.45, -0.35, 0.45, 0.1))
    c = grid.point_data["indicator"]
    X, Y = np.asarray(grid.points)[:, 0], np.asarray(grid.points)[:, 1]
    deep = (Y < -0.1) & (Y > -0.2)
    for half in ((X > -0.3) & (X < -0.1), (X > 0.1) & (X < 0.3)):
        assert np.abs(c[deep & half] - 1).max() < 0.05
    s = surface_from_contour(grid.contour([0.5], scalars="indicator"), 0.0)
    for x in (np.linspace(-0.35, -0.01, 35), np.linspace(0.01, 0.35, 35)):
        assert np.abs(_top(s, x, d)).max() < d / 2


def _with_levels(poly, h, mass):
    poly.point_data["h"] = np.asarray(h, dtype=np.float32)
    poly.point_data["mass"] = np.asarray(mass, dtype=np.float32)
    return poly


def test_sph_surface_without_the_new_arrays_is_todays_and_with_them_takes_each_particles_own(tmp_path):
    """No 'h' / 'mass' point data: the scalar indicator at h = 1.3 dx, V = rho0 dx^2 / rho, grid dx/2, bounds
    the fluid's box + 3h. With them (Float32 as the core writes them, read back from a .vtp): one level gives
    the same surface; two levels take each fluid particle's V = m / rho and h, the grid half the smallest
    spacing, the bounds 3 max(h) around the fluid, and the top on both halves; wall particles' stay out."""
    import pyvista as pv
    from compare.surfaces import sph_surface
    dx, rho0 = 0.02, 1000.0
    xy = _lattice(dx, 0.0, -0.3, 0.3, 0.2)
    rho = np.random.default_rng(3).uniform(990.0, 1010.0, len(xy))
    old = _particles(xy, np.zeros(len(xy)), rho)
    s0, g0 = sph_surface(old, 0.0, dx)
    lo, hi = xy.min(axis=0) - 3 * 1.3 * dx, xy.max(axis=0) + 3 * 1.3 * dx
    ref = particle_indicator(xy, rho0 * dx * dx / rho, 1.3 * dx, dx / 2, (lo[0], lo[1], hi[0], hi[1]))
    assert np.array_equal(g0.point_data["indicator"], ref.point_data["indicator"])
    assert g0.spacing[0] == dx / 2

    one = _with_levels(_particles(xy, np.zeros(len(xy)), rho), np.full(len(xy), 1.3 * dx),
                       np.full(len(xy), rho0 * dx * dx))
    one.save(tmp_path / "one.vtp", binary=True)
    one = pv.read(tmp_path / "one.vtp")
    assert one.point_data["h"].dtype == np.float32
    s1, g1 = sph_surface(one, 0.0, dx)
    assert g1.spacing[0] == pytest.approx(dx / 2, rel=1e-6) and g1.origin == pytest.approx(g0.origin, abs=1e-6)
    x = np.linspace(-0.2, 0.2, 21)
    assert _top(s1, x, dx) == pytest.approx(_top(s0, x, dx), abs=1e-6)

    d = dx
    fxy, mass, h = _two_level_block(d, rho0)
    wall = np.column_stack([np.linspace(-0.4, 0.4, 81), np.full(81, 0.25 * d)])  # on the top, tiny h, no mass
    two = _with_levels(_particles(np.concatenate([fxy, wall]), [0] * len(fxy) + [1] * len(wall)),
                       np.concatenate([h, np.full(len(wall), 1e-4)]), np.concatenate([mass, np.zeros(len(wall))]))
    two.save(tmp_path / "two.vtp", binary=True)
    two = pv.read(tmp_path / "two.vtp")
    s2, g2 = sph_surface(two, 0.0, d)
    assert g2.spacing[0] == pytest.approx(d / 4, rel=1e-6)
    lo = fxy.min(axis=0) - 3 * 1.3 * d  # the grid covers the fluid's box + 3 max(h), to a grid step
    hi = fxy.max(axis=0) + 3 * 1.3 * d
    assert g2.origin[:2] == pytest.approx(lo, abs=1e-6)
    assert np.all(np.asarray(g2.bounds)[[1, 3]] - hi >= -1e-6) and np.all(np.asarray(g2.bounds)[[1, 3]] - hi < d / 4)
    for x in (np.linspace(-0.35, -0.01, 18), np.linspace(0.01, 0.35, 18)):
        assert np.abs(_top(s2, x, d)).max() < d / 2
    two.point_data["density"] = np.full(two.n_points, 2 * rho0)  # V = m / rho: half the volume, c = 1/2
    _, g3 = sph_surface(two, 0.0, d, bounds=(-0.3, -0.2, -0.1, -0.1))
    assert g3.point_data["indicator"] == pytest.approx(0.5, abs=0.01)
    two.point_data["h"] = np.where(np.arange(two.n_points) == 0, 0.0, two.point_data["h"]).astype(np.float32)
    with pytest.raises(ValueError, match="'h'"):
        sph_surface(two, 0.0, d)
