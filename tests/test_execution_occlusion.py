"""Occlusion along a flight (issue 11, item 4): does an arm link hide a target corner?"""

from __future__ import annotations

import numpy as np
import pytest

from reactionless.execution.occlusion import OcclusionCheck
from reactionless.scenario import load_scenario
from reactionless.servo import CameraMount
from reactionless.vision import PlanarTarget


@pytest.fixture(scope="module")
def scene():
    sc = load_scenario("symmetric-physical")
    return sc, OcclusionCheck(sc.robot, sc.mounts)


def _behind_the_base(sc, k):
    """Camera k with a small plate on the far side of the base (the 0.5 m box at the origin):
    every line of sight from the camera to it crosses the base."""
    c = sc.robot.camera_poses(sc.q_init)[k].translation
    target = PlanarTarget.rectangle(-c, c / np.linalg.norm(c), 0.1, 0.1)
    m = sc.mounts[k]
    return CameraMount(m.name, m.frame, m.camera, target)


def test_no_corner_is_hidden_at_the_start_of_the_shipped_scenario(scene):
    sc, check = scene
    assert [h.tolist() for h in check.hidden(sc.q_init)] == [[False] * 4, [False] * 4]


def test_a_link_between_camera_and_corner_hides_it(scene):
    sc, _ = scene
    check = OcclusionCheck(sc.robot, [_behind_the_base(sc, 0), sc.mounts[1]])
    hidden = check.hidden(sc.q_init)
    assert hidden[0].all() and not hidden[1].any()
    report = check.report()
    report.record(0.0, check.hidden(sc.q_init))
    report.record(0.5, hidden)
    d = report.to_dict()
    assert d["cam1"] == {"occluded_samples": 2, "first_time_s": 0.0}
    assert d["cam2"] == {"occluded_samples": 0, "first_time_s": None}


def test_the_cameras_own_link_does_not_hide_its_view(scene):
    """The lens sits on its own link: that link is left out, every other link is checked."""
    sc, check = scene
    model = sc.robot.model
    own = model.frames[model.getFrameId(sc.mounts[0].frame)].parentJoint
    parents = {check.geom.geometryObjects[i].parentJoint for i in check.checked[0]}
    every = {g.parentJoint for g in check.geom.geometryObjects}
    assert own in every and parents == every - {own}
