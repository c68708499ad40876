"""The random-goal sampler (paper Section III-B; planner/sampling.py): centroid bounds kept away
from the border by the target's half extent plus the margin, area between the initial and the
desired one, and the polar corner sampling (direction and scaled distance between the initial and
desired ones, padded), on a head-on square whose image is known by hand."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from reactionless.planner import FeatureSampler
from reactionless.planner.sampling import ANGLE_PAD
from reactionless.vision import FeatureSpec, PinholeCamera, PlanarTarget, observe

CAM = PinholeCamera(500.0, 500.0, 319.5, 239.5, 640, 480)
# a 0.2 m square 1 m ahead, seen head-on: a 100 px square centred on the principal point, area
# 1e4 px^2, corner 0 at offset (-50, +50) px from the centroid (direction 135 deg, |.| / sqrt(a)
# = 0.7071)
SQUARE = PlanarTarget.rectangle([0, 0, 1.0], [0, 0, -1.0], 0.2, 0.2, up=[0, -1, 0])


def _observation(spec=FeatureSpec(corner=0)):  # noqa: B008 (immutable)
    return observe(CAM, SQUARE, pin.SE3.Identity(), spec)


def _desired(centroid, area, corner_deg, rho):
    """Desired 5-vector: centroid [px], area [px^2], corner at ``rho sqrt(area)`` along
    ``corner_deg`` from the centroid."""
    phi = np.deg2rad(corner_deg)
    off = rho * np.sqrt(area) * np.array([np.cos(phi), np.sin(phi)])
    return np.array([*centroid, area, *(np.asarray(centroid) + off)])


def test_initial_observation_is_the_hand_computed_square():
    obs = _observation()
    np.testing.assert_allclose(obs.values, [319.5, 239.5, 1e4, 269.5, 289.5], atol=1e-9)


def test_bounds_of_centroid_area_and_polar_corner():
    """Desired: twice the side (area 4e4, half extent 100 px), corner turned by +30 deg and at
    0.8 sqrt(a); margin 10 px."""
    s_d = _desired((300.0, 200.0), 4e4, 165.0, 0.8)
    sp = FeatureSampler([CAM], [_observation()], [s_d], image_margin=10.0)
    assert sp.low.shape == sp.high.shape == (5,)
    m = 100.0 + 10.0  # the larger half extent plus the margin
    np.testing.assert_allclose(
        sp.low,
        [-0.5 + m, -0.5 + m, 1e4, np.deg2rad(135.0) - ANGLE_PAD, np.sqrt(0.5)],
        rtol=1e-12,
    )
    np.testing.assert_allclose(
        sp.high,
        [639.5 - m, 479.5 - m, 4e4, np.deg2rad(165.0) + ANGLE_PAD, 0.8],
        rtol=1e-12,
    )


def test_a_target_at_the_centroid_bound_touches_the_shrunk_image():
    """The centroid bounds let the whole target (at its larger size) stay in view, and no more."""
    s_d = _desired((300.0, 200.0), 4e4, 135.0, np.sqrt(0.5))
    obs = _observation()
    sp = FeatureSampler([CAM], [obs], [s_d], image_margin=10.0)
    half = 0.5 * (obs.corners_px.max(axis=0) - obs.corners_px.min(axis=0)) * 2.0  # side doubled
    for x in (sp.low[0], sp.high[0]):
        for y in (sp.low[1], sp.high[1]):
            lo, hi = np.array([x, y]) - half, np.array([x, y]) + half
            assert (lo >= -0.5 + 10.0 - 1e-9).all() and (hi <= [639.5 - 10.0, 479.5 - 10.0]).all()
    assert sp.low[0] - half[0] == pytest.approx(-0.5 + 10.0)
    assert sp.high[1] + half[1] == pytest.approx(479.5 - 10.0)


def test_smaller_goal_keeps_the_initial_extent_and_orders_the_area():
    s_d = _desired((300.0, 200.0), 2500.0, 105.0, 0.6)  # half the side, corner turned -30 deg
    sp = FeatureSampler([CAM], [_observation()], [s_d], image_margin=0.0)
    assert sp.low[0] == pytest.approx(-0.5 + 50.0) and sp.high[1] == pytest.approx(479.5 - 50.0)
    assert (sp.low[2], sp.high[2]) == pytest.approx((2500.0, 1e4))
    assert sp.low[3] == pytest.approx(np.deg2rad(105.0) - ANGLE_PAD)
    assert sp.high[3] == pytest.approx(np.deg2rad(135.0) + ANGLE_PAD)
    assert (sp.low[4], sp.high[4]) == pytest.approx((0.6, np.sqrt(0.5)))


def test_corner_direction_takes_the_short_way_round():
    """From 135 deg to -165 deg is +60 deg through 180, not -300 deg."""
    s_d = _desired((320.0, 240.0), 1e4, -165.0, np.sqrt(0.5))
    sp = FeatureSampler([CAM], [_observation()], [s_d])
    assert sp.low[3] == pytest.approx(np.deg2rad(135.0) - ANGLE_PAD)
    assert sp.high[3] == pytest.approx(np.deg2rad(195.0) + ANGLE_PAD)


def test_margin_larger_than_the_image_pins_the_centroid_to_the_centre():
    s_d = _desired((300.0, 200.0), 4e4, 165.0, 0.8)
    sp = FeatureSampler([CAM], [_observation()], [s_d], image_margin=400.0)
    assert (sp.low[0], sp.high[0]) == (319.5, 319.5)
    assert (sp.low[1], sp.high[1]) == (239.5, 239.5)


def test_samples_fill_the_box_and_corners_are_polar_about_the_sampled_centroid():
    s_d = _desired((300.0, 200.0), 4e4, 165.0, 0.8)
    sp = FeatureSampler([CAM, CAM], [_observation()] * 2, [s_d, s_d], image_margin=10.0)
    assert sp.low.shape == (10,)
    rng = np.random.default_rng(3)
    s = np.array([sp.sample(rng) for _ in range(4000)]).reshape(-1, 5)
    lo, hi = sp.low[:5], sp.high[:5]
    for j in range(3):  # centroid and area: uniform in the box, reaching both ends
        assert (s[:, j] >= lo[j]).all() and (s[:, j] <= hi[j]).all()
        span = hi[j] - lo[j]
        assert s[:, j].min() < lo[j] + 0.01 * span and s[:, j].max() > hi[j] - 0.01 * span
    off = s[:, 3:5] - s[:, :2]
    phi = np.arctan2(off[:, 1], off[:, 0])
    phi = np.where(phi < lo[3] - 1e-9, phi + 2 * np.pi, phi)  # the range crosses 180 deg
    rho = np.hypot(off[:, 0], off[:, 1]) / np.sqrt(s[:, 2])
    assert (phi >= lo[3] - 1e-9).all() and (phi <= hi[3] + 1e-9).all()
    assert (rho >= lo[4] - 1e-12).all() and (rho <= hi[4] + 1e-12).all()
    assert phi.min() < lo[3] + 0.01 and phi.max() > hi[3] - 0.01
    assert rho.min() < lo[4] + 0.002 and rho.max() > hi[4] - 0.002


def test_three_features_sample_centroid_and_area_only():
    obs = _observation(FeatureSpec())
    sp = FeatureSampler([CAM], [obs], [np.array([300.0, 200.0, 4e4])], image_margin=10.0)
    assert sp.low.shape == sp.high.shape == (3,)
    s = sp.sample(np.random.default_rng(0))
    assert ((s >= sp.low) & (s <= sp.high)).all()


def test_same_generator_state_same_samples():
    s_d = _desired((300.0, 200.0), 4e4, 165.0, 0.8)
    sp = FeatureSampler([CAM], [_observation()], [s_d])
    a = [sp.sample(np.random.default_rng(5)) for _ in range(2)]
    np.testing.assert_array_equal(a[0], a[1])
