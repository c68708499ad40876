"""The mutation table of tools/mutate.py stays honest without being run: each old text is in its
file exactly once, each test exists, and tests/README.md shows the generated table."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def _load():
    spec = importlib.util.spec_from_file_location("mutate", ROOT / "tools" / "mutate.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules["mutate"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


def test_the_mutation_table_matches_the_code_tests_and_readme():
    mutate = _load()
    assert mutate.check(ROOT) == []
    assert len(mutate.MUTATIONS) >= 40


def test_the_check_sees_a_stale_entry(tmp_path):
    mutate = _load()
    m = mutate.MUTATIONS[0]
    stale = (mutate.Mutation(m.name, m.file, m.old + "  # gone", m.new, m.tests, m.what),)
    problems = mutate.check(ROOT, stale)
    assert any("occurs 0 times" in p for p in problems)
    assert any("out of date" in p for p in problems)


def test_every_test_file_is_described_in_the_readme():
    text = (ROOT / "tests" / "README.md").read_text()
    missing = [p.name for p in sorted((ROOT / "tests").glob("*.py")) if f"`{p.name}`" not in text]
    assert missing == []
