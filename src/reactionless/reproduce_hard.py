"""The report sections of the ``hard`` suite (``src/reactionless/campaigns/hard.toml``)."""

from __future__ import annotations

from typing import Any

from reactionless.reproduce_report import ReportContext, Section

__all__ = ["SECTIONS", "TITLE", "intro", "passed"]

TITLE = "Hard goals: the planner where the direct servo fails"


def intro(ctx: ReportContext) -> list[str]:
    return [f"Regenerate with `{ctx.command}`."]


def passed(summary: dict[str, Any]) -> bool:
    rows = summary.get("rows", [])
    return bool(rows) and all(r["success_rate"] >= 0.95 for r in rows)


SECTIONS: tuple[Section, ...] = ()
