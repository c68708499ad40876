"""Polygon moments (Green's theorem) against shapes done by hand, invariants, and rendered images.

Pixelisation tolerance (``render_polygon(method="supersample")`` with S x S samples per pixel,
measured with ``image_moments``): on every sub-row of the S-times finer grid, the run inside the
polygon is counted to within one sample spacing 1/S [px], i.e. within 1/S^2 [px^2] of area; a
polygon crosses ``sum_edges |dy| S / 2 <= P S / 2`` (sub-row, run) pairs, ``P`` the perimeter
[px]. Hence

    |m00_img - m00| <= P / (2 S)        [px^2]
    |c_img - c|     <= P R / (2 S a)    [px]   (first order; R = largest vertex distance to c)

These are worst-case (every run off by a whole sample in the same direction). Sampling at the
sample centres is unbiased, so the mean error over many polygons is near zero: measured
|mean(dm00 S / P)| ~ 5e-4 over 300 random polygons, where cv2.fillPoly's half-pixel dilation
gives ~ +0.47 P (tested below, to keep the documentation honest).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from reactionless.errors import VisionError
from reactionless.vision import (
    Moments,
    PinholeCamera,
    image_moments,
    polygon_moments,
    render_polygon,
)

CAMERA = PinholeCamera.default()
HYPOTHESIS = settings(derandomize=True, max_examples=60, deadline=None)


def star_polygon(rng: np.random.Generator, center, r_min: float, r_max: float) -> np.ndarray:
    """A random star-shaped (hence simple) polygon, counter-clockwise, 3..8 vertices."""
    while True:
        k = int(rng.integers(3, 9))
        ang = np.sort(rng.uniform(0.0, 2.0 * np.pi, k))
        if np.diff(np.r_[ang, ang[0] + 2.0 * np.pi]).max() < 0.9 * np.pi:
            break  # the centre is inside every edge's wedge
    r = rng.uniform(r_min, r_max) * rng.uniform(0.5, 1.0, k)
    return np.asarray(center, float) + np.column_stack([r * np.cos(ang), r * np.sin(ang)])


@st.composite
def polygons(draw) -> np.ndarray:
    seed = draw(st.integers(0, 2**32 - 1))
    scale = draw(st.floats(1e-3, 1e3))
    center = draw(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)))
    return star_polygon(np.random.default_rng(seed), center, 0.2 * scale, scale)


def perimeter(P: np.ndarray) -> float:
    return float(np.linalg.norm(P - np.roll(P, -1, axis=0), axis=1).sum())


def assert_moments_close(m1: Moments, m2: Moments, rtol: float) -> None:
    """Close relative to the size of each order (absolute values can cancel to zero)."""
    a, r2 = m2.m00, m2.mu20 + m2.mu02
    np.testing.assert_allclose(m1.m00, a, rtol=rtol)
    np.testing.assert_allclose(m1.centroid, m2.centroid, atol=rtol * np.sqrt(r2 / a))
    np.testing.assert_allclose(
        [m1.mu20, m1.mu11, m1.mu02], [m2.mu20, m2.mu11, m2.mu02], atol=rtol * r2
    )


# --- known shapes -------------------------------------------------------------------------------


def test_rectangle_by_hand():
    x0, x1, y0, y1 = 1.5, 4.0, -2.0, 0.5
    m = polygon_moments(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
    w, h = x1 - x0, y1 - y0
    assert m.m00 == pytest.approx(w * h)
    assert m.m10 == pytest.approx(h * (x1**2 - x0**2) / 2)
    assert m.m01 == pytest.approx(w * (y1**2 - y0**2) / 2)
    assert m.m20 == pytest.approx(h * (x1**3 - x0**3) / 3)
    assert m.m02 == pytest.approx(w * (y1**3 - y0**3) / 3)
    assert m.m11 == pytest.approx((x1**2 - x0**2) * (y1**2 - y0**2) / 4)
    np.testing.assert_allclose(m.centroid, [(x0 + x1) / 2, (y0 + y1) / 2])
    assert m.mu20 == pytest.approx(w**3 * h / 12)
    assert m.mu02 == pytest.approx(w * h**3 / 12)
    assert m.mu11 == pytest.approx(0.0, abs=1e-12)
    assert m.n20 == pytest.approx(w**2 / 12)


def test_right_triangle_by_hand():
    b, h = 3.0, 2.0  # legs along x and y
    m = polygon_moments(np.array([[0.0, 0.0], [b, 0.0], [0.0, h]]))
    assert m.area == pytest.approx(b * h / 2)
    np.testing.assert_allclose(m.centroid, [b / 3, h / 3])
    assert m.m20 == pytest.approx(h * b**3 / 12)
    assert m.m11 == pytest.approx(b**2 * h**2 / 24)
    assert m.mu20 == pytest.approx(b**3 * h / 36)
    assert m.mu02 == pytest.approx(b * h**3 / 36)
    assert m.mu11 == pytest.approx(-(b**2) * h**2 / 72)


def test_zero_area_polygon_gives_nan_derived_quantities():
    m = polygon_moments(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]]))
    assert m.m00 == 0.0
    assert np.isnan(m.xg) and np.isnan(m.n20)


def test_polygon_moments_rejects_bad_input():
    with pytest.raises(VisionError):
        polygon_moments(np.zeros((2, 2)))
    with pytest.raises(VisionError):
        polygon_moments(np.zeros((4, 3)))
    with pytest.raises(VisionError):
        polygon_moments(np.array([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]]))


# --- invariants (hypothesis) ----------------------------------------------------------------------


@HYPOTHESIS
@given(polygons())
def test_orientation_and_start_vertex_do_not_matter(P):
    m = polygon_moments(P)
    assert m.m00 > 0
    for Q in (P[::-1], np.roll(P, 2, axis=0), np.roll(P[::-1], 1, axis=0)):
        assert_moments_close(polygon_moments(Q), m, rtol=1e-9)


@HYPOTHESIS
@given(polygons(), st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)))
def test_translation_moves_centroid_and_keeps_centred_moments(P, t):
    m, mt = polygon_moments(P), polygon_moments(P + np.asarray(t))
    assert mt.m00 == pytest.approx(m.m00, rel=1e-9)
    np.testing.assert_allclose(mt.centroid, m.centroid + t, atol=1e-9 * (1 + np.abs(t).max()))
    assert_moments_close(mt.affine(1, 1, -t[0], -t[1]), m, rtol=1e-7)
    scale = m.mu20 + m.mu02
    np.testing.assert_allclose(
        [mt.mu20, mt.mu11, mt.mu02], [m.mu20, m.mu11, m.mu02], atol=1e-7 * scale
    )


@HYPOTHESIS
@given(polygons(), st.floats(0.1, 10), st.floats(0.1, 10), st.booleans(), st.booleans())
def test_affine_matches_moments_of_mapped_polygon(P, sx, sy, flip_x, flip_y):
    """Moments.affine (used for normalised -> pixel) equals the moments of the mapped vertices,
    including mirror maps, which reverse the orientation."""
    sx, sy = (-sx if flip_x else sx), (-sy if flip_y else sy)
    tx, ty = 319.5, -12.25
    mapped = P * [sx, sy] + [tx, ty]
    assert_moments_close(polygon_moments(P).affine(sx, sy, tx, ty), polygon_moments(mapped), 1e-8)


@HYPOTHESIS
@given(polygons())
def test_moments_add_over_a_triangle_fan(P):
    """Signed moments add over the fan of triangles (o, v_i, v_{i+1}) from any point o (the
    decomposition behind Green's theorem); P is counter-clockwise, triangle i counts with the
    sign of its orientation. Checks the closed-form sums against the simplest case. (Raw sums
    lose the centred moments to cancellation far from the origin: centre P first.)"""
    P = P - P.mean(axis=0)
    m = polygon_moments(P)
    o = P.mean(axis=0) + np.array([0.3, -0.7]) * np.sqrt(m.m00)  # not necessarily inside
    total = np.zeros(6)
    for i in range(len(P)):
        (ux, uy), (vx, vy) = P[i] - o, P[(i + 1) % len(P)] - o
        tri = np.array([o, P[i], P[(i + 1) % len(P)]])
        total += np.sign(ux * vy - uy * vx) * polygon_moments(tri).as_array()
    assert_moments_close(Moments(*total), m, rtol=1e-8)


# --- measured on images -------------------------------------------------------------------------


def pixel_polygons(n: int, seed: int, a_min: float = 200.0):
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        P = star_polygon(rng, np.array([320.0, 240.0]) + rng.uniform(-100, 100, 2), 15.0, 90.0)
        if polygon_moments(P).m00 >= a_min:
            out.append(P)
    return out


@pytest.mark.parametrize("S", [1, 4])
def test_rendered_image_moments_within_pixelisation_bound(S):
    errors = []
    for P in pixel_polygons(40, seed=S):
        m = polygon_moments(P)
        mi = image_moments(render_polygon(CAMERA, P, supersample=S))
        per = perimeter(P)
        R = np.linalg.norm(P - m.centroid, axis=1).max()
        da = mi.m00 - m.m00
        assert abs(da) <= per / (2 * S)
        assert np.linalg.norm(mi.centroid - m.centroid) <= per * R / (2 * S * m.m00)
        # Second moments: the same boundary error weighted by up to R^2, plus the Sheppard
        # correction that image_moments applies to partially covered boundary pixels too.
        bound = per * R**2 / (2 * S) + per / 12
        for key in ("mu20", "mu11", "mu02"):
            assert abs(getattr(mi, key) - getattr(m, key)) <= bound
        errors.append(da * S / per)
    assert abs(np.mean(errors)) < 0.05  # unbiased (fillPoly's dilation would give ~0.47)


def test_rendered_centroid_within_a_small_fraction_of_a_pixel():
    """At S = 4 the measured centroid of polygons of >= 400 px^2 is within 0.1 px: the bound
    P R / (2 S a) is at most ~0.5 px for them, and the measured errors (~0.05 px max, 0.002 px
    median over 300 polygons) sit an order below it because the run errors have both signs."""
    errs = [
        np.linalg.norm(
            image_moments(render_polygon(CAMERA, P)).centroid - polygon_moments(P).centroid
        )
        for P in pixel_polygons(60, seed=7, a_min=400.0)
    ]
    assert max(errs) < 0.1
    assert np.median(errs) < 0.01


def test_fillpoly_renderer_is_biased_by_half_a_pixel_of_perimeter():
    """Keeps render.py's documentation honest: cv2.fillPoly (shift, LINE_AA) dilates the polygon
    by about half a pixel, m00_img - m00 ~ +0.5 P [px^2] (measured 0.3..0.7 P)."""
    ratios = []
    for P in pixel_polygons(20, seed=3):
        mi = image_moments(render_polygon(CAMERA, P, method="fillpoly"))
        ratios.append((mi.m00 - polygon_moments(P).m00) / perimeter(P))
    assert 0.25 < np.mean(ratios) < 0.75


def test_pixel_aligned_rectangle_renders_exactly():
    """Edges on pixel borders: every pixel is fully in or out, the moments are exact (with the
    Sheppard correction for the second order)."""
    P = np.array([[99.5, 49.5], [139.5, 49.5], [139.5, 79.5], [99.5, 79.5]])
    img = render_polygon(CAMERA, P, supersample=3)
    assert set(np.unique(img)) == {0.0, 1.0}
    assert img[50:80, 100:140].all() and img.sum() == 40 * 30
    m, mi = polygon_moments(P), image_moments(img)
    np.testing.assert_allclose(mi.as_array(), m.as_array(), rtol=1e-12)


def test_single_pixel_image_moments():
    img = np.zeros((5, 7))
    img[3, 2] = 1.0  # column 2, row 3 -> (u, v) = (2, 3)
    m = image_moments(img)
    assert m.m00 == 1.0 and tuple(m.centroid) == (2.0, 3.0)
    assert m.mu20 == pytest.approx(1 / 12) and m.mu02 == pytest.approx(1 / 12) and m.mu11 == 0.0
    assert image_moments(img, pixel_correction=False).mu20 == pytest.approx(0.0, abs=1e-12)


def test_image_moments_dtypes_and_full_scale():
    P = np.array([[10.2, 10.7], [60.3, 12.1], [40.8, 55.5]])
    f = render_polygon(CAMERA, P)
    u8 = render_polygon(CAMERA, P, dtype=np.uint8)
    assert u8.dtype == np.uint8 and u8.shape == (CAMERA.height, CAMERA.width)
    # uint8 quantisation: each pixel within 0.5/255 of its coverage.
    assert abs(image_moments(u8).m00 - image_moments(f).m00) <= 0.5 / 255 * np.count_nonzero(f)
    assert image_moments(f * 3.0, full_scale=3.0).m00 == pytest.approx(image_moments(f).m00)
    with pytest.raises(VisionError):
        image_moments(np.zeros((4, 4, 3)))
    with pytest.raises(VisionError):
        image_moments(np.zeros((4, 4), dtype=np.int64))


def test_render_edge_cases():
    outside = np.array([[-100.0, -100.0], [-50.0, -100.0], [-50.0, -60.0]])
    assert not render_polygon(CAMERA, outside).any()
    cover = np.array([[-10.0, -10.0], [700.0, -10.0], [700.0, 500.0], [-10.0, 500.0]])
    assert (render_polygon(CAMERA, cover) == 1.0).all()
    # Partly outside: only the inside part is drawn, still exact on pixel-aligned borders.
    half = np.array([[-20.0, 9.5], [20.5, 9.5], [20.5, 19.5], [-20.0, 19.5]])
    assert render_polygon(CAMERA, half).sum() == pytest.approx(21 * 10)
    with pytest.raises(VisionError):
        render_polygon(CAMERA, outside, noise_std=0.1)  # noise needs an explicit generator
    with pytest.raises(VisionError):
        render_polygon(CAMERA, outside, method="raytrace")
    with pytest.raises(VisionError):
        render_polygon(CAMERA, outside[:2])
    with pytest.raises(VisionError):
        render_polygon(CAMERA, outside, supersample=0)


def test_render_noise_is_reproducible_and_zero_mean():
    P = np.array([[100.0, 100.0], [300.0, 120.0], [200.0, 300.0]])
    a = render_polygon(CAMERA, P, noise_std=0.05, rng=np.random.default_rng(5))
    b = render_polygon(CAMERA, P, noise_std=0.05, rng=np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)
    clean = render_polygon(CAMERA, P)
    # Sum of N iid N(0, 0.05^2): std 0.05 sqrt(N) ~ 28 px^2 for N = 307200; 5 sigma.
    assert abs((a - clean).sum()) < 5 * 0.05 * np.sqrt(a.size)
