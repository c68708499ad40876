"""See a plan: an interactive, self-contained 3-D animation page (three.js, bundled) and a video.

``write_html(load_motion("plan.npz"), "plan.html")`` writes one HTML file that works offline;
``write_video(motion, "plan.mp4")`` renders the same frames with matplotlib. See docs/animate.md.
"""

from reactionless.animate.html import write_html
from reactionless.animate.meshes import MeshError, read_mesh
from reactionless.animate.scene import (
    EXECUTED_KEYS,
    EXECUTION_FORMAT,
    Motion,
    link_poses,
    load_motion,
    scene_data,
)
from reactionless.animate.video import write_video

__all__ = [
    "EXECUTED_KEYS",
    "EXECUTION_FORMAT",
    "MeshError",
    "Motion",
    "link_poses",
    "load_motion",
    "read_mesh",
    "scene_data",
    "write_html",
    "write_video",
]
