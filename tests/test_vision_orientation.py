"""The orientation feature ``alpha`` (Chaumette 2004): third-order polygon moments, the analytic
interaction row against central finite differences on SE(3), its pixel definition with unequal
focal lengths, its continuity along a roll through +-pi/2, its scale, and the feature lists.

Finite differences as in ``test_vision_interaction.py`` (LOCAL twists ``oMc * exp6(+-eps e_j)``,
``eps = 1e-6``, error per row ``max_j |L_fd - L| / ||L_row||``). The alpha rows measure below
~2e-8 over 200 views (tilted planes, random polygons, fx = 700, fy = 820), against ``TOL = 1e-6``.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from reactionless.errors import VisionError
from reactionless.vision import (
    VALID_FEATURE_LISTS,
    FeatureSpec,
    PinholeCamera,
    PlanarTarget,
    feature_scale,
    feature_slices,
    observe,
    orientation,
    orientation_interaction,
    polygon_moments,
    raw_moment_interaction,
    raw_moments_3,
    specs_from_names,
    unwrap_half_turn,
)
from test_vision_interaction import (
    CAMERA,
    TOL,
    camera_plane,
    fd_jacobian,
    project_norm,
    random_view,
    row_rel_error,
)


def general_polygon_moment(v: np.ndarray, p: int, q: int) -> float:
    """Reference: the general Green's-theorem moment of any order (vectorised, binomials)."""
    x, y = v[:, 0], v[:, 1]
    x1, y1 = np.roll(x, -1), np.roll(y, -1)
    c = x * y1 - x1 * y
    s = np.zeros_like(x)
    for k in range(p + 1):
        for l_ in range(q + 1):
            s += (
                math.comb(k + l_, l_)
                * math.comb(p + q - k - l_, q - l_)
                * x**k
                * x1 ** (p - k)
                * y**l_
                * y1 ** (q - l_)
            )
    m = float((c * s).sum()) / ((p + q + 2) * (p + q + 1) * math.comb(p + q, p))
    return m if float(c.sum()) > 0 else -m


def test_third_order_moments_match_the_general_formula_and_a_rectangle():
    rng = np.random.default_rng(0)
    for _ in range(20):
        target, oMc = random_view(rng, polygon=True)
        xy = project_norm(target, oMc)[0]
        m = raw_moments_3(xy.tolist())
        for p in range(4):
            for q in range(4 - p):
                ref = general_polygon_moment(xy, p, q)
                assert m[p, q] == pytest.approx(ref, rel=1e-10, abs=1e-15)
        assert np.all(m[np.add.outer(np.arange(4), np.arange(4)) > 3] == 0.0)
        # orders <= 2 agree with polygon_moments (the other Green's-theorem code)
        pm = polygon_moments(xy)
        np.testing.assert_allclose(m[[0, 1, 0, 2, 1, 0], [0, 0, 1, 0, 1, 2]], pm.as_array(), 1e-10)
    # [x0, x1] x [y0, y1] by hand: m_pq = (x1^{p+1} - x0^{p+1})(y1^{q+1} - y0^{q+1}) / ((p+1)(q+1))
    x0, x1, y0, y1 = 0.2, 0.7, -0.3, 0.1
    rect = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    m = raw_moments_3(rect[::-1])  # clockwise: still the region's moments
    for p in range(4):
        for q in range(4 - p):
            ref = (x1 ** (p + 1) - x0 ** (p + 1)) * (y1 ** (q + 1) - y0 ** (q + 1))
            assert m[p, q] == pytest.approx(ref / ((p + 1) * (q + 1)), rel=1e-12)


@pytest.mark.parametrize("polygon", [False, True], ids=["rectangle", "polygon"])
def test_raw_moment_rows_match_finite_differences(polygon):
    """Chaumette's general L_mij for the six moments of order <= 2."""
    rng = np.random.default_rng(30 + polygon)
    worst = 0.0
    for _ in range(30):
        target, oMc = random_view(rng, polygon)

        def m(M, target=target):
            mm = raw_moments_3(project_norm(target, M)[0].tolist())
            return np.array([mm[i, j] for i, j in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))])

        mm = raw_moments_3(project_norm(target, oMc)[0].tolist())
        A, B, C = camera_plane(target, oMc)
        L = np.array(
            [
                raw_moment_interaction(mm, i, j, A, B, C)
                for i, j in ((0, 0), (1, 0), (0, 1), (2, 0), (1, 1), (0, 2))
            ]
        )
        worst = max(worst, row_rel_error(fd_jacobian(m, oMc), L))
    assert worst < TOL


@pytest.mark.parametrize("fx, fy", [(1.0, 1.0), (700.0, 820.0)], ids=["normalised", "fx!=fy"])
@pytest.mark.parametrize("polygon", [False, True], ids=["rectangle", "polygon"])
def test_orientation_row_matches_finite_differences_on_tilted_planes(polygon, fx, fy):
    rng = np.random.default_rng(40 + polygon)
    worst = tilt = 0.0
    for _ in range(50):
        target, oMc = random_view(rng, polygon)
        A, B, C = camera_plane(target, oMc)
        tilt = max(tilt, np.hypot(A, B) / abs(C))
        alpha, L = orientation_interaction(
            raw_moments_3(project_norm(target, oMc)[0].tolist()), A, B, C, fx, fy
        )

        def f(M, target=target, ref=alpha):
            mm = raw_moments_3(project_norm(target, M)[0].tolist())
            a = orientation_interaction(mm, *camera_plane(target, M), fx, fy)[0]
            return np.array([unwrap_half_turn(a, ref)])

        worst = max(worst, row_rel_error(fd_jacobian(f, oMc), L[None, :]))
    assert tilt > 0.5  # strongly tilted planes are in the sample
    assert worst < TOL


@pytest.mark.parametrize("corner", [None, 2])
def test_observe_with_orientation_matches_finite_differences(corner):
    """The full observe() L (unequal fx/fy, off-centre principal point), alpha row included."""
    rng = np.random.default_rng(50 + (corner or 0))
    spec = FeatureSpec(corner, orientation=True)
    worst = 0.0
    for polygon in (False, True):
        for _ in range(25):
            target, oMc = random_view(rng, polygon)
            obs = observe(CAMERA, target, oMc, spec)
            assert obs.in_front and obs.L.shape == (spec.size, 6)
            ref = obs.values

            def s(M, t=target, ref=ref):
                return observe(CAMERA, t, M, spec, alpha_ref=float(ref[3])).values

            worst = max(worst, row_rel_error(fd_jacobian(s, oMc), obs.L))
    assert worst < TOL


def test_alpha_is_measured_in_pixels():
    """observe's alpha is the orientation of the pixel image (not of the normalised one, which
    differs when fx != fy); with fx = fy a pure roll turns alpha at exactly -1 rad/rad."""
    rng = np.random.default_rng(60)
    differs = 0.0
    for _ in range(20):
        target, oMc = random_view(rng)
        obs = observe(CAMERA, target, oMc, FeatureSpec(orientation=True))
        xy = project_norm(target, oMc)[0]
        px = polygon_moments(CAMERA.to_pixels(xy))
        assert obs.values[3] == pytest.approx(orientation(px.mu20, px.mu11, px.mu02), abs=1e-9)
        nm = polygon_moments(xy)
        d = orientation(nm.mu20, nm.mu11, nm.mu02) - obs.values[3]
        differs = max(differs, abs(math.remainder(d, math.pi)))
        square = PinholeCamera(800.0, 800.0, 319.5, 239.5, 640, 480)
        L = observe(square, target, oMc, FeatureSpec(orientation=True)).L
        assert L[3, 5] == pytest.approx(-1.0, abs=1e-12)
    assert differs > 1e-3  # fx = 700, fy = 820: the two orientations really differ


def test_alpha_continuous_along_a_roll_through_half_turns():
    """Roll the camera about its optical axis by two full turns (plus a translation) in small
    steps, carrying the previous value as the reference: alpha never jumps, and it turns by
    -4 pi in all (the image turns against the camera). Without the reference it jumps by ~pi
    at each +-pi/2 crossing."""
    target = PlanarTarget.rectangle([0.0, 0.0, 2.0], [0.0, 0.0, -1.0], 0.6, 0.3, up=[0, -1, 0])
    spec = FeatureSpec(orientation=True)
    steps = 720
    ref = None
    alphas, raw = [], []
    for k in range(steps + 1):
        t = k / steps
        oMc = pin.SE3(pin.exp3(np.array([0.0, 0.0, 4.0 * math.pi * t])), np.array([0.1 * t, 0, 0]))
        obs = observe(CAMERA, target, oMc, spec, alpha_ref=ref)
        ref = float(obs.values[3])
        alphas.append(ref)
        raw.append(float(observe(CAMERA, target, oMc, spec).values[3]))
    step = np.abs(np.diff(alphas))
    assert step.max() < 0.05  # 4 pi / 720 = 0.017 rad per step, plus the pixel aspect
    assert alphas[-1] - alphas[0] == pytest.approx(-4.0 * math.pi, abs=1e-6)
    assert np.abs(np.diff(raw)).max() > 3.0  # the raw value wraps
    assert max(abs(a) for a in raw) <= math.pi / 2 + 1e-12


def test_unwrap_half_turn():
    assert unwrap_half_turn(1.5, -1.5) == pytest.approx(1.5 - math.pi)
    assert unwrap_half_turn(0.2, 10.0) == pytest.approx(0.2 + 3 * math.pi)
    assert unwrap_half_turn(0.2, None) == 0.2
    assert unwrap_half_turn(0.2, math.nan) == 0.2


def test_square_target_has_no_orientation():
    target = PlanarTarget.rectangle([0.0, 0.0, 2.0], [0.0, 0.0, -1.0], 0.4, 0.4, up=[0, -1, 0])
    square = PinholeCamera(800.0, 800.0, 319.5, 239.5, 640, 480)
    obs = observe(square, target, pin.SE3.Identity(), FeatureSpec(orientation=True))
    assert math.isnan(obs.values[3]) and not obs.visible
    assert math.isnan(orientation(1.0, 0.0, 1.0))


def test_feature_scale_of_alpha_is_half_the_root_area():
    s_d = np.array([300.0, 200.0, 40000.0, 0.3, 320.0, 240.0, 10000.0, -0.2, 330.0, 250.0])
    specs = [FeatureSpec(orientation=True), FeatureSpec(1, orientation=True)]
    S = feature_scale(s_d, specs)
    np.testing.assert_allclose(S, [1, 1, 1 / 400.0, 100.0, 1, 1, 1 / 200.0, 50.0, 1, 1], rtol=1e-15)
    # the historical form (equal blocks, no orientation) is unchanged
    s6 = np.array([300.0, 200.0, 40000.0, 320.0, 240.0, 10000.0])
    np.testing.assert_array_equal(feature_scale(s6, 2), feature_scale(s6, [FeatureSpec()] * 2))


def test_feature_lists_specs_and_names():
    for kinds in VALID_FEATURE_LISTS:
        spec = FeatureSpec.from_kinds(list(kinds), 1 if "corner" in kinds else None)
        assert spec.kinds == list(kinds)
        assert FeatureSpec.from_kinds(list(reversed(kinds)), spec.corner) == spec
    assert FeatureSpec.from_kinds(["centroid", "area", "corner"]).corner == 0
    full = FeatureSpec(2, orientation=True)
    assert full.size == 6 and full.alpha_index == 3 and full.corner_index == 4
    assert full.names("c") == ["c.xg", "c.yg", "c.a", "c.alpha", "c.p2.x", "c.p2.y"]
    for bad in (["centroid"], ["area", "orientation"], ["centroid", "area", "area"], ["x"]):
        with pytest.raises(VisionError, match="is not one of"):
            FeatureSpec.from_kinds(bad)
    with pytest.raises(VisionError, match="'corner' is not in"):
        FeatureSpec.from_kinds(["centroid", "area"], corner=1)
    with pytest.raises(VisionError):
        FeatureSpec(orientation=1)  # type: ignore[arg-type]
    specs = [FeatureSpec(orientation=True), FeatureSpec(3), FeatureSpec(), full]
    cams = ["a", "b.x", "c", "d"]
    names = [n for c, s in zip(cams, specs, strict=True) for n in s.names(c)]
    assert specs_from_names(names, cams) == specs
    assert [sl.stop - sl.start for sl in feature_slices(specs)] == [4, 5, 3, 6]
    with pytest.raises(VisionError):
        specs_from_names(names[:-1], cams)
    with pytest.raises(VisionError):
        specs_from_names(names + ["d.xg"], cams)
