"""Open an animation page in headless Chromium (Playwright, the system's Debian ``chromium``; no
browser download): for the tests and for ``tools/screenshot_animation.py``.

WebGL on GPU-less machines comes from SwiftShader (``--use-angle=swiftshader``,
``--enable-unsafe-swiftshader``); the page's renderer keeps its drawing buffer so that the canvas
can be read back.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["CHROMIUM", "CHROMIUM_ARGS", "launch", "open_animation"]

#: the browser used; override with the environment variable REACTIONLESS_CHROMIUM
CHROMIUM = os.environ.get("REACTIONLESS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--headless=new",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)


def launch(playwright, executable: str = CHROMIUM):
    """A headless Chromium browser from a started ``sync_playwright()`` object."""
    return playwright.chromium.launch(executable_path=executable, args=list(CHROMIUM_ARGS))


def open_animation(
    browser, html: str | Path, width: int = 1280, height: int = 720, timeout_ms: float = 120_000
):
    """Open the page in a new tab and wait until the viewer is ready; returns
    ``(page, errors, requests)``: console errors and page errors, and every URL requested."""
    page = browser.new_page(viewport={"width": width, "height": height})
    errors: list[str] = []
    requests: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url))
    page.goto(Path(html).resolve().as_uri())
    page.wait_for_function("window.animation && window.animation.ready", timeout=timeout_ms)
    return page, errors, requests
