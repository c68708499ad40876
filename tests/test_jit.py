"""The compiled kernels (``reactionless.jit``): compiled without a usable cache too, cached
where ``NUMBA_CACHE_DIR`` says, the same numbers from the cache as freshly compiled, and no kernel
calling a kernel of another file (numba's cache is invalidated per source file)."""

from __future__ import annotations

import ast
import json
import os
import subprocess
import sys
from pathlib import Path

import numba
import numpy as np

import reactionless
from reactionless import jit

SRC = Path(reactionless.__file__).parent


def _kernels(path: Path) -> dict[str, ast.FunctionDef]:
    tree = ast.parse(path.read_text())
    return {
        node.name: node
        for node in tree.body
        if isinstance(node, ast.FunctionDef)
        and any(isinstance(d, ast.Name) and d.id == "kernel" for d in node.decorator_list)
    }


def test_a_kernel_calls_only_kernels_of_its_own_file():
    by_file = {p: _kernels(p) for p in sorted(SRC.rglob("*.py"))}
    owner = {name: p for p, ks in by_file.items() for name in ks}
    assert len(owner) >= 10  # the kernels were found
    bad = []
    for path, ks in by_file.items():
        for name, fn in ks.items():
            for node in ast.walk(fn):
                if isinstance(node, ast.Call) and isinstance(node.func, ast.Name):
                    other = owner.get(node.func.id)
                    if other is not None and other != path:
                        bad.append(f"{path.name}:{name} calls {node.func.id} of {other.name}")
    assert bad == []


def test_a_kernel_compiles_without_a_cache_locator(monkeypatch):
    """Where numba finds no writable cache directory (``njit(cache=True)`` raises), the kernel
    is compiled in-process instead of failing."""
    real = numba.njit

    def no_cache(*args, **kwargs):
        if kwargs.get("cache"):
            raise RuntimeError("cannot cache function 'f': no locator available for file 'x'")
        return real(*args, **kwargs)

    monkeypatch.setattr(jit.numba, "njit", no_cache)

    def f(x):
        return 2.0 * x

    k = jit.kernel(f)
    assert isinstance(k, numba.core.registry.CPUDispatcher)
    assert k(1.5) == 3.0


_PROBE = """
import json, sys
import numpy as np
from reactionless.scenario import load_scenario
sc = load_scenario("symmetric")
st = sc.system().evaluate(sc.q_init)
print(json.dumps([st.features.tolist(), st.law.J_r.tolist(), st.B_r.tolist(), st.mu]))
"""


def test_kernels_are_cached_in_numba_cache_dir_and_give_the_same_bits(tmp_path):
    """A process with ``NUMBA_CACHE_DIR`` set writes the kernels' cache there (the directory
    numba uses when the package's own is read-only); a second process loads them and computes
    the same numbers, bit for bit, as the first (which compiled them)."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    env["PYTHONPATH"] = os.pathsep.join([str(SRC.parent), env.get("PYTHONPATH", "")])
    runs = []
    for _ in range(2):
        out = subprocess.run(
            [sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=900
        )
        assert out.returncode == 0, out.stderr
        runs.append(json.loads(out.stdout))
    index = list((tmp_path / "cache").rglob("*.nbi"))
    assert {p.name.split(".")[0] for p in index} >= {"model", "kernels"}
    assert runs[0] == runs[1]
    # and the same as this process's (its kernels cached wherever numba put them)
    from reactionless.scenario import load_scenario

    sc = load_scenario("symmetric")
    st = sc.system().evaluate(sc.q_init)
    here = [st.features.tolist(), st.law.J_r.tolist(), st.B_r.tolist(), st.mu]
    assert runs[0] == json.loads(json.dumps(here))
    assert np.isfinite(st.mu)
