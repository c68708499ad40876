"""docs/errors.md is exactly what tools/make_errors_doc.py renders from the tested cases."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from robustness_cases import CASES

ROOT = Path(__file__).resolve().parent.parent


def load_tool():
    spec = importlib.util.spec_from_file_location(
        "make_errors_doc", ROOT / "tools/make_errors_doc.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_errors_doc_is_up_to_date():
    text = load_tool().render()
    assert (ROOT / "docs/errors.md").read_text() == text, (
        "docs/errors.md is stale: run python tools/make_errors_doc.py"
    )


def test_every_case_is_in_the_doc():
    doc = (ROOT / "docs/errors.md").read_text()
    for c in CASES:
        assert c.stable.replace("|", "\\|") in doc, c.id


def test_the_issue_s_cases_are_all_covered():
    """The bad inputs the robustness issue lists, each with at least one case."""
    ids = {c.id for c in CASES}
    required = {
        "unknown-camera-key",
        "missing-table",
        "wrong-type-number",
        "wrong-shape-vector",
        "not-finite",
        "focal-zero",
        "width-negative",
        "target-collinear",
        "target-self-intersecting",
        "target-not-planar",
        "target-behind-camera",
        "target-outside-image",
        "initial-joint-limits",
        "singular-start",
        "desired-features-outside",
        "desired-out-of-view",
        "urdf-missing",
        "urdf-unreadable",
        "urdf-no-camera-frame",
        "urdf-joint-count",
        "feature-count",
        "option-dt-negative",
        "option-alpha-zero",
        "option-alpha-large",
        "option-k-zero",
        "option-radius-zero",
        "out-no-folder",
        "out-not-writable",
        "plan-pickled",
        "plan-version",
        "plan-truncated",
        "plan-corrupted",
        "plan-missing-meta-key",
        "plan-missing-array",
    }
    assert required <= ids, required - ids
