"""``reactionless animate PLAN``: an interactive 3-D page of a plan (or an execution file) and,
optionally, a video of the same frames."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from reactionless.cli.common import EXIT_OK, check_writable


def register(sub) -> None:
    a = sub.add_parser(
        "animate",
        help="write an interactive 3-D animation of a plan (one offline HTML file)",
        description="Write ONE self-contained HTML page (three.js inlined, works offline) "
        "showing the robot moving along the plan: play/pause, a time slider, the base frame "
        "with its attitude drift, camera frusta, target plates, end-effector paths and each "
        "camera's image. An execution file (reactionless execute) shows the executed motion "
        "beside the planned one. "
        "--video also renders the frames to MP4 or GIF.",
    )
    a.add_argument("file", metavar="PLAN", help="plan file or execution file (.npz)")
    a.add_argument("--plan", help="the plan an execution file flew (default: its meta.plan_file)")
    a.add_argument("--out", help="HTML page to write (default: the plan's name with .html)")
    a.add_argument("--video", metavar="FILE", help="also render a video: FILE.mp4 or FILE.gif")
    a.add_argument(
        "--renderer",
        choices=["auto", "mujoco", "matplotlib"],
        default="auto",
        help="video renderer: MuJoCo offscreen (EGL) where it works, else matplotlib (auto)",
    )
    a.add_argument("--fps", type=int, default=15, help="video frames per second (default 15)")
    a.add_argument("--max-frames", type=int, default=100, help="most video frames (default 100)")
    a.add_argument(
        "--mesh-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder to find URDF mesh files in (package:// or relative names); repeatable",
    )
    a.add_argument("--json", action="store_true", help="print one JSON object")
    a.add_argument("-q", "--quiet", action="store_true", help="print nothing")
    a.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from reactionless.animate import load_motion, write_html, write_video
    from reactionless.errors import ReactionlessError

    out = Path(args.out) if args.out else Path(args.file).with_suffix(".html")
    check_writable(out)
    if args.video:
        video = Path(args.video)
        check_writable(video, "--video")
        if video.suffix.lower() not in (".mp4", ".gif"):
            raise ReactionlessError(f"--video {args.video!r}: choose a .mp4 or .gif file")
    if args.fps < 1 or args.max_frames < 1:
        raise ReactionlessError("--fps and --max-frames must be at least 1")
    motion = load_motion(args.file, args.plan)
    html = write_html(motion, out, args.mesh_dir)
    info: dict[str, Any] = {
        "html": str(html),
        "html_bytes": html.stat().st_size,
        "samples": motion.plan.n_samples,
        "executed": motion.executed_q is not None,
    }
    if args.video:
        path, renderer = write_video(
            motion, args.video, args.renderer, args.fps, args.max_frames, args.mesh_dir
        )
        info.update(video=str(path), renderer=renderer)
    if args.json:
        print(json.dumps(info))
    elif not args.quiet:
        shown = "planned and executed motion" if info["executed"] else "planned motion"
        print(f"wrote {html} ({info['html_bytes'] / 1e6:.2f} MB, {shown}, open it in a browser)")
        if args.video:
            print(f"wrote {info['video']} (renderer: {info['renderer']})")
    return EXIT_OK
