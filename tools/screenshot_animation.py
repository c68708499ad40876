"""Make docs/img/animation.png, the README's screenshot of ``reactionless animate``.

Runs the quick start (``reactionless plan``: built-in ``symmetric`` scenario, seed 0) and
``reactionless animate`` on its plan, opens
it in headless Debian Chromium (Playwright, no browser download), moves the time slider to the
middle of the motion and saves a screenshot.

Usage: python tools/screenshot_animation.py [--out docs/img/animation.png] [--frame 0.5]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

from playwright.sync_api import sync_playwright

from reactionless.animate.browser import launch, open_animation

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(ROOT / "docs" / "img" / "animation.png"))
    ap.add_argument("--frame", type=float, default=0.3, help="slider position, 0..1")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        for cmd in (["plan", "--quiet"], ["animate", "plan.npz", "--quiet"]):
            subprocess.run([sys.executable, "-m", "reactionless.cli", *cmd], cwd=tmp, check=True)
        html = Path(tmp) / "plan.html"
        with sync_playwright() as p:
            browser = launch(p)
            page, errors, _ = open_animation(browser, html)
            n = page.evaluate("window.animation.nFrames")
            page.locator("#slider").fill(str(round(args.frame * (n - 1))))
            if errors:
                raise SystemExit(f"the page logged errors: {errors}")
            Path(args.out).parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=args.out)
            browser.close()
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
