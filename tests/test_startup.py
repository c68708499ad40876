"""Start-up of the plan command: no plotting code unless figures are asked for (issue 13 item 5).

``plan --figures`` still drawing its figures is ``test_cli.py::test_plan_json_verify_and_figures``.
"""

from __future__ import annotations

import os
import subprocess
import sys

CODE = """
import sys
import reactionless, reactionless.cli, reactionless.cli.plan
from reactionless.cli import main
assert "matplotlib" not in sys.modules, "imported by the modules"
code = main(["plan", "--max-iterations", "1", "--out", sys.argv[1], "--quiet"])
figures = sorted(m for m in sys.modules if m.startswith("reactionless.figures"))
print(code, "matplotlib" in sys.modules, figures)
"""


def test_plan_imports_no_plotting_code_without_figures(tmp_path):
    res = subprocess.run(
        [sys.executable, "-c", CODE, str(tmp_path / "p.npz")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=os.environ | {"PYTHONWARNINGS": "ignore"},
        timeout=300,
    )
    assert res.returncode == 0, res.stderr
    code, mpl, figure_modules = res.stdout.split(maxsplit=2)
    assert code == "1"  # one iteration: the budget is exhausted, but the plan file is written
    assert (tmp_path / "p.npz").exists()
    assert mpl == "False"
    assert figure_modules.strip() == "[]"
