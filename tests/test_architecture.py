"""The layers import only downward, and the public names exist (no drifting ``__all__``)."""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import reactionless

SRC = Path(reactionless.__file__).parent
# layer of each top-level module or package; faces are layer 5
LAYER = {"errors": 0, "jit": 0, "robot": 1, "vision": 2, "servo": 3, "planner": 4}
FACES = 5


def layer_of(module: str) -> int:
    parts = module.split(".")
    if parts[0] != "reactionless" or len(parts) == 1:
        return -1
    return LAYER.get(parts[1], FACES)


def imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return {m for m in out if m.startswith("reactionless")}


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_modules_import_only_downward(path):
    rel = path.relative_to(SRC).with_suffix("")
    if rel.name == "__init__" and len(rel.parts) == 1:
        return  # the top-level package re-exports lazily
    module = "reactionless." + ".".join(p for p in rel.parts if p != "__init__")
    mine = layer_of(module)
    for imp in imports(path):
        other = layer_of(imp)
        same_package = imp.split(".")[:2] == module.split(".")[:2]
        assert other < mine or same_package or (mine == FACES and other == FACES), (
            f"{module} (layer {mine}) imports {imp} (layer {other})"
        )


def test_public_names_exist():
    for name in reactionless.__all__:
        assert getattr(reactionless, name) is not None
    for pkg in ("robot", "vision", "servo", "planner"):
        mod = importlib.import_module(f"reactionless.{pkg}")
        for name in mod.__all__:
            assert hasattr(mod, name), f"reactionless.{pkg}.{name}"
