"""What every command shares: exit codes, the signal scope, output checks, the progress bar."""

from __future__ import annotations

import math
import os
import signal
import sys
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_FAILURE, EXIT_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class Stop:
    """Flag raised by SIGINT / SIGTERM while a long command runs.

    Inside ``with Stop() as stop:`` the first Ctrl-C only sets ``stop.requested`` (the work ends
    at its next check and what is done is saved); a second one raises ``KeyboardInterrupt``.
    """

    def __init__(self) -> None:
        self.requested = False
        self._old: dict[int, Any] = {}

    def __enter__(self) -> Stop:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._old[sig] = signal.signal(sig, self._handler)
        return self

    def _handler(self, signum, frame) -> None:
        if self.requested:  # second Ctrl-C: give up at once
            raise KeyboardInterrupt
        self.requested = True

    def __exit__(self, *exc) -> None:
        for sig, old in self._old.items():
            signal.signal(sig, old)

    def __call__(self) -> bool:
        return self.requested


def fmt(x: float) -> str:
    """A number in 3 significant digits, scientific outside [1e-3, 1e4)."""
    return f"{x:.3g}" if (x == 0 or 1e-3 <= abs(x) < 1e4) else f"{x:.2e}"


def check_writable(path: Path | str, option: str = "--out", example: str = "plan.npz") -> None:
    """Refuse an output file that cannot be written, before any work is done: an empty name, a
    folder, something that is not a regular file (``/dev/null`` would be replaced: files are
    written atomically by renaming over them), a missing or read-only folder."""
    from reactionless.errors import PlanFileError

    if not str(path).strip():
        raise PlanFileError(f"{option}: expected a file name, got ''")
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if path.exists() and not path.is_dir() and not path.is_file():
        raise PlanFileError(
            f"{option} {str(path)!r} is not a regular file (a device or a pipe); give a file name"
        )
    if path.is_dir():
        raise PlanFileError(
            f"{option} {str(path)!r} is a folder; give a file name such as {str(path / example)!r}"
        )
    if not parent.is_dir():
        what = "is not a folder" if parent.exists() else "does not exist"
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(parent)!r} {what}")
    if not can_create_in(parent):
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(parent)!r} is not writable")


def check_folder(path: Path | str, option: str) -> None:
    """Refuse an output folder that is empty-named, a file or cannot be created or written."""
    from reactionless.errors import PlanFileError

    if not str(path).strip():
        raise PlanFileError(f"{option}: expected a folder name, got ''")
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise PlanFileError(f"{option} {str(path)!r} is a file, expected a folder")
    base = path
    while not base.exists() and base != base.parent:
        base = base.parent
    if not base.is_dir():
        raise PlanFileError(f"{option} {str(path)!r}: {str(base)!r} is not a folder")
    if not can_create_in(base):
        raise PlanFileError(f"{option} {str(path)!r}: folder {str(base)!r} is not writable")


def can_create_in(folder: Path) -> bool:
    """Whether a file can really be created in ``folder`` (a probe: permissions, read-only
    file systems and quotas all count)."""
    import tempfile

    try:
        fd, tmp = tempfile.mkstemp(prefix=".reactionless-probe.", dir=folder)
    except OSError:
        return False
    os.close(fd)
    os.unlink(tmp)
    return True


def progress_bar(enabled: bool, total: int, unit: str = "it"):
    """A tqdm bar on stderr, or ``None`` when disabled (quiet, JSON or not a terminal)."""
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, file=sys.stderr, dynamic_ncols=True, leave=False)


def show_progress(args) -> bool:
    """Progress bars only for a person watching: not with --quiet or --json, only on a tty."""
    return not (getattr(args, "quiet", False) or getattr(args, "json", False)) and (
        sys.stderr.isatty()
    )


def jsonable(d: Any) -> Any:
    """``d`` with non-finite floats as strings (JSON has no inf or nan)."""
    if isinstance(d, dict):
        return {k: jsonable(v) for k, v in d.items()}
    if isinstance(d, list):
        return [jsonable(v) for v in d]
    if isinstance(d, float) and not math.isfinite(d):
        return str(d)
    return d
