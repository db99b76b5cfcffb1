"""RoadSurface: bilinear heights and slopes, clamping, friction maps, box averages and bounds."""

import time

import numpy as np
import pytest

from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.road_surface import DEFAULT_MU, RoadSurface

RNG = np.random.default_rng(20240607)


def _grid(fn, nx=41, ny=21, dx=0.01, dy=0.02, x0=1.5, y0=-0.2):
    x = x0 + dx * np.arange(nx)
    y = y0 + dy * np.arange(ny)
    return RoadGrid(fn(x[:, None], y[None, :]), dx, dy, x0, y0)


def _inside(road, n):
    (xa, xb), (ya, yb) = road.x_range, road.y_range
    return RNG.uniform(xa, xb, n), RNG.uniform(ya, yb, n)


def test_bilinear_is_exact_on_a_plane_and_its_gradient_too():
    road = RoadSurface(_grid(lambda x, y: 0.3 + 0.05 * x - 0.02 * y))
    x, y = _inside(road, 2000)
    z, zx, zy = road.height_and_slope(x, y)
    np.testing.assert_allclose(z, 0.3 + 0.05 * x - 0.02 * y, atol=1e-14)
    np.testing.assert_allclose(zx, 0.05, atol=1e-12)
    np.testing.assert_allclose(zy, -0.02, atol=1e-12)
    np.testing.assert_array_equal(road.height(x, y), z)


def test_bilinear_is_exact_on_a_bilinear_patch():
    # z = a + b x + c y + d x y is reproduced exactly by bilinear interpolation, and so is its gradient.
    a, b, c, d = 0.1, 0.4, -0.3, 2.0
    road = RoadSurface(_grid(lambda x, y: a + b * x + c * y + d * x * y))
    x, y = _inside(road, 2000)
    z, zx, zy = road.height_and_slope(x, y)
    np.testing.assert_allclose(z, a + b * x + c * y + d * x * y, atol=1e-13)
    np.testing.assert_allclose(zx, b + d * y, atol=1e-11)
    np.testing.assert_allclose(zy, c + d * x, atol=1e-11)


def test_gradient_matches_finite_differences_inside_cells():
    road = RoadSurface(_grid(lambda x, y: 0 * x + 0 * y).with_z(RNG.normal(size=(41, 21)) * 1e-3))
    # Points away from cell edges so a small finite difference stays in one cell.
    ix, iy = RNG.integers(0, 40, 500), RNG.integers(0, 20, 500)
    x = road.x0 + road.dx * (ix + RNG.uniform(0.2, 0.8, 500))
    y = road.y0 + road.dy * (iy + RNG.uniform(0.2, 0.8, 500))
    eps = 1e-6
    _, zx, zy = road.height_and_slope(x, y)
    np.testing.assert_allclose(zx, (road.height(x + eps, y) - road.height(x - eps, y)) / (2 * eps), rtol=1e-6,
                               atol=1e-9)
    np.testing.assert_allclose(zy, (road.height(x, y + eps) - road.height(x, y - eps)) / (2 * eps), rtol=1e-6,
                               atol=1e-9)


def test_points_outside_are_clamped_to_the_edge_and_counted():
    road = RoadSurface(_grid(lambda x, y: x + 10 * y))
    (xa, xb), (ya, yb) = road.x_range, road.y_range
    x = np.array([xa - 1.0, xb + 0.3, 0.5 * (xa + xb), 0.5 * (xa + xb)])
    y = np.array([0.0, 0.0, ya - 2.0, yb + 0.1])
    z, zx, zy = road.height_and_slope(x, y)
    np.testing.assert_allclose(z, [xa + 0.0, xb + 0.0, x[2] + 10 * ya, x[3] + 10 * yb], atol=1e-12)
    # Across a clamped edge the road is level; along it, it keeps its slope.
    np.testing.assert_allclose(zx, [0.0, 0.0, 1.0, 1.0], atol=1e-12)
    np.testing.assert_allclose(zy, [10.0, 10.0, 0.0, 0.0], atol=1e-12)
    assert road.queries == 4 and road.out_of_grid_queries == 4
    road.height(np.array([xa, xb]), np.array([ya, yb]))  # the exact corners are inside
    assert road.queries == 6 and road.out_of_grid_queries == 4
    road.reset_counters()
    assert road.queries == road.out_of_grid_queries == 0


def test_out_of_grid_raise_rule():
    road = RoadSurface(_grid(lambda x, y: 0 * x + 0 * y), out_of_grid="raise")
    road.height(1.6, 0.0)
    with pytest.raises(ValueError, match="1 query point"):
        road.height(np.array([1.6, 0.0]), np.array([0.0, 0.0]))
    with pytest.raises(ValueError, match="out_of_grid"):
        RoadSurface(_grid(lambda x, y: 0 * x + 0 * y), out_of_grid="wrap")


def test_holes_are_rejected_with_their_count():
    grid = _grid(lambda x, y: 0 * x + 0 * y)
    z = grid.z.copy()
    z[3, 4] = z[10, 2] = z[0, 0] = np.nan
    with pytest.raises(ValueError, match="3 NaN"):
        RoadSurface(grid.with_z(z))


def test_non_finite_query_points_raise():
    road = RoadSurface.flat(1.0, 0.4, 0.01)
    with pytest.raises(ValueError, match="finite"):
        road.height(np.array([0.1, np.nan]), np.array([0.0, 0.0]))


def test_flat_constructor():
    road = RoadSurface.flat(2.0, 0.4, 0.005, z_m=0.25)
    assert road.x_range == (0.0, 2.0)
    assert road.y_range == pytest.approx((-0.2, 0.2))
    assert road.height(0.7, 0.1) == pytest.approx(0.25)
    np.testing.assert_allclose(road.mean_normal, [0, 0, 1])
    with pytest.raises(ValueError, match="step_m"):
        RoadSurface.flat(2.0, 0.4, -1.0)


def test_mean_plane_recovers_grade_and_cross_slope():
    road = RoadSurface(_grid(lambda x, y: 2.0 + 0.05 * x - 0.01 * y + 1e-3 * np.sin(40 * x) * np.cos(30 * y)))
    _z0, sx, sy = road.mean_plane
    assert sx == pytest.approx(0.05, abs=2e-3) and sy == pytest.approx(-0.01, abs=2e-3)
    n = road.mean_normal
    assert np.linalg.norm(n) == pytest.approx(1.0) and n[2] > 0


def test_friction_uniform_grid_callable_and_sections():
    grid = _grid(lambda x, y: 0 * x + 0 * y)
    x, y = _inside(RoadSurface(grid), 50)
    np.testing.assert_array_equal(RoadSurface(grid).mu(x, y), DEFAULT_MU)
    np.testing.assert_array_equal(RoadSurface(grid, mu=0.6).mu(x, y), 0.6)
    # A grid map is interpolated like the heights: exact on a plane.
    mu_grid = 0.5 + 0.1 * (grid.x[:, None] - grid.x0) + 0 * grid.y[None, :]
    np.testing.assert_allclose(RoadSurface(grid, mu=mu_grid).mu(x, y), 0.5 + 0.1 * (x - grid.x0), atol=1e-12)
    np.testing.assert_allclose(RoadSurface(grid, mu=lambda x, y: 0.9 - 0.0 * x).mu(x, y), 0.9)
    sections = RoadSurface(grid, mu=[(1.6, 0.8), (1.7, 0.3)])
    np.testing.assert_array_equal(sections.mu(np.array([1.0, 1.65, 1.7, 5.0]), np.zeros(4)), [0.8, 0.8, 0.3, 0.3])


@pytest.mark.parametrize("mu, match", [
    (-0.1, ">= 0"),
    (np.nan, ">= 0"),
    (np.ones((3, 3)), "shape"),
    ([(1.0, 0.5), (0.5, 0.6)], "increasing"),
    ([(1.0, -0.5)], ">= 0"),
])
def test_bad_friction_is_rejected(mu, match):
    with pytest.raises(ValueError, match=match):
        RoadSurface(_grid(lambda x, y: 0 * x + 0 * y), mu=mu)


def test_bad_friction_callable_output_is_rejected():
    road = RoadSurface(_grid(lambda x, y: 0 * x + 0 * y), mu=lambda x, y: -np.ones_like(x))
    with pytest.raises(ValueError, match="callable"):
        road.mu(np.array([1.6]), np.array([0.0]))


def test_box_average_keeps_planes_and_attenuates_a_sinusoid_like_a_sinc():
    dx = 0.0005
    wavelength, box = 0.02, 0.005
    road = RoadSurface(_grid(lambda x, y: 0.3 * x + 1e-3 * np.sin(2 * np.pi * x / wavelength) + 0 * y,
                             nx=801, ny=11, dx=dx, dy=0.01, x0=0.0))
    avg = road.box_averaged(box, 0.02)
    assert avg.averaging_box_m == (box, 0.02)
    x = np.linspace(0.05, 0.35, 400)
    gain = np.sinc(box / wavelength)  # mean of a sinusoid over a box
    expected = 0.3 * x + gain * 1e-3 * np.sin(2 * np.pi * x / wavelength)
    # The piecewise-linear interpolant of the samples is what is averaged: agreement to the
    # interpolation error of 40 samples per wavelength (under 1 % of the amplitude).
    np.testing.assert_allclose(avg.height(x, 0.0), expected, atol=1e-5)
    # A plane stays a plane away from the edges (the level extension beyond them is averaged in).
    flat = RoadSurface(_grid(lambda x, y: 0.3 * x - 0.2 * y)).box_averaged(0.03, 0.06)
    xi, yi = np.meshgrid(flat.grid.x[3:-3], flat.grid.y[3:-3], indexing="ij")
    np.testing.assert_allclose(flat.height(xi, yi), 0.3 * xi - 0.2 * yi, atol=1e-12)


def test_height_upper_bound_never_below_the_surface():
    road = RoadSurface(_grid(lambda x, y: 0 * x + 0 * y).with_z(RNG.normal(size=(41, 21))))
    n = 3000
    size = 0.03
    x_lo, y_lo = _inside(road, n)
    x_lo, y_lo = x_lo - 0.05, y_lo - 0.05  # some boxes stick out of the grid
    x_hi, y_hi = x_lo + RNG.uniform(0, size, n), y_lo + RNG.uniform(0, size, n)
    bound = road.height_upper_bound(x_lo, x_hi, y_lo, y_hi, size)
    u = RNG.uniform(size=(n, 30))
    v = RNG.uniform(size=(n, 30))
    px = x_lo[:, None] + u * (x_hi - x_lo)[:, None]
    py = y_lo[:, None] + v * (y_hi - y_lo)[:, None]
    assert np.all(bound[:, None] >= road.height(px, py))
    with pytest.raises(ValueError, match="max_box_m"):
        road.height_upper_bound(0.0, 1.0, 0.0, 0.01, 0.1)


def test_lookup_cost_is_about_a_tenth_of_a_microsecond_per_point():
    road = RoadSurface(RoadGrid(RNG.normal(size=(5001, 401)) * 1e-3, 0.001, 0.001))
    x = RNG.uniform(0.0, 5.0, 200_000)
    y = RNG.uniform(0.0, 0.4, 200_000)
    road.height_and_slope(x, y)
    best = min(_timed(road.height_and_slope, x, y) for _ in range(3))
    # About 0.05-0.1 us per point on the study's machine; a loose bound for a busy one.
    assert best / x.size < 1e-6, f"{best / x.size * 1e6:.3f} us per point"


def _timed(fn, *args):
    t0 = time.perf_counter()
    fn(*args)
    return time.perf_counter() - t0
