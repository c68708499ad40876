"""One self-contained HTML page of a plan: three.js (MIT, bundled in ``assets/``), the scene data
of :func:`reactionless.animate.scene_data` and the viewer script, all inlined: the page loads no
file and no network resource, so it works offline and from ``file://``.

Why three.js: it is the most used and best kept WebGL library (monthly releases, MIT, no
dependencies, one ES-module file), so the page stays small and readable; meshcat and viser also
render with three.js but their static exports embed a whole application and their own scene
protocol, which would put the kinematics out of our hands. Here the link poses come from
Pinocchio and the page only places objects (``window.scene`` is the three.js scene graph).
"""

from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path
from typing import Any

from reactionless.animate.scene import Motion, scene_data
from reactionless.planfile import atomic_write_bytes

__all__ = ["render_html", "write_html", "three_version"]


def _asset(name: str) -> str:
    return resources.files("reactionless.animate").joinpath("assets", name).read_text("utf-8")


def three_version() -> str:
    """Version of the bundled three.js."""
    return _asset("THREE_VERSION").strip()


def _safe(text: str) -> str:
    """Text that cannot end the ``<script>`` element it is inlined in."""
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def render_html(data: dict[str, Any]) -> str:
    """The page for the scene data ``data`` (a string of HTML)."""
    three = _asset("three.module.min.js")
    if "</script" in three.lower() or "<!--" in three:
        raise AssertionError("the bundled three.js cannot be inlined as it is")
    payload = json.dumps(data, separators=(",", ":"), allow_nan=False)
    title = data["title"].replace("&", "&amp;").replace("<", "&lt;")
    parts = {
        "TITLE": title,
        "THREE_VERSION": three_version(),
        "THREE_LICENSE": _asset("LICENSE-three.txt").replace("--", "- -"),
        "THREE": three,
        "DATA": _safe(payload),
        "VIEWER": _asset("viewer.js"),
    }
    # one pass, so that no inserted text is searched for a placeholder again
    return re.sub(r"\{\{([A-Z_]+)\}\}", lambda m: parts[m.group(1)], _asset("viewer.html"))


def write_html(motion: Motion, out: str | Path, mesh_dirs=()) -> Path:
    """Write the animation page of ``motion`` to ``out`` (atomically); returns the path."""
    text = render_html(scene_data(motion, mesh_dirs))
    path = Path(out)
    atomic_write_bytes(path, lambda f: f.write(text.encode("utf-8")))
    return path
