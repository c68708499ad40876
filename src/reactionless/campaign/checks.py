"""Value checks of campaign specs: unknown keys (with a "did you mean"), seeds, feature
counts, scenario files. Each raises through ``fail(key, message)``: one line naming the key."""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Any

SEED_KEYS = ("start", "count")


def _scenario_file(label: str, folder: Path, builtins: list[str], key: str, fail) -> str:
    sp = Path(label).expanduser()
    sp = sp if sp.is_absolute() else folder / sp
    if not sp.is_file():
        close = difflib.get_close_matches(label, builtins, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise fail(
            f"{key}.name",
            f"no scenario {label!r}: not a built-in ({', '.join(builtins)}) nor a file{hint}",
        )
    return str(sp.resolve())


def _known(d: dict, key: str, allowed: tuple[str, ...], fail) -> None:
    for k in d:
        if k not in allowed:
            close = difflib.get_close_matches(k, allowed, n=1)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of {', '.join(allowed)}"
            )
            raise fail(f"{key}.{k}" if key else k, f"unknown key{hint}")


def _seeds(v: Any, fail) -> list[int]:
    if isinstance(v, dict):
        _known(v, "seeds", SEED_KEYS, fail)
        start, count = v.get("start", 0), v.get("count")
        if not _is_int(start) or start < 0:
            raise fail("seeds.start", f"expected an integer >= 0, got {start!r}")
        if count is None:
            raise fail("seeds.count", "missing key")
        if not _is_int(count) or count < 1:
            raise fail("seeds.count", f"expected an integer >= 1, got {count!r}")
        return list(range(start, start + count))
    if not isinstance(v, list) or not v:
        raise fail(
            "seeds", f"expected a non-empty list of integers or {{start, count}}, got {_tname(v)}"
        )
    for i, s in enumerate(v):
        if not _is_int(s) or s < 0:
            raise fail(f"seeds[{i}]", f"expected an integer >= 0, got {s!r}")
        if s in v[:i]:
            raise fail(f"seeds[{i}]", f"duplicate seed {s}")
    return list(v)


def _features(v: Any, key: str, fail) -> list[int]:
    vals = v if isinstance(v, list) else [v]
    if not vals:
        raise fail(key, "expected 6, 10 or a list of them, got an empty list")
    for i, n in enumerate(vals):
        # 3 or 5 per camera (6 or 10 for two cameras): the scenario checks its own cameras
        if not _is_int(n) or n < 3 or (n % 3 and n % 5):
            where = f"{key}[{i}]" if isinstance(v, list) else key
            raise fail(where, f"expected 6 or 10 (3 or 5 per camera), got {n!r}")
    if len(set(vals)) != len(vals):
        raise fail(key, f"duplicate feature counts in {vals}")
    return vals


def _is_int(v: object) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _tname(v: Any) -> str:
    return {dict: "a table", list: "a list", str: "a string", bool: "a boolean"}.get(
        type(v), type(v).__name__
    )


def _line(text: str) -> str:
    return " ".join(str(text).split())
