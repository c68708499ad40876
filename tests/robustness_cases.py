"""Every bad input a user can meet, with the exact one-line answer and the exit code.

This single list drives ``tests/test_robustness_cli.py`` (each case is run through the command
line and must print exactly ``message`` on one stderr line and exit with ``exit_code``) and
``tools/make_errors_doc.py`` (which renders ``docs/errors.md`` from it; a test checks the file is
up to date). Add a case here, run ``python tools/make_errors_doc.py``, and both stay in step.

Each case's ``setup(folder)`` writes its input files into ``folder`` (the working directory of
the run) and returns the command-line arguments. Scenario cases edit the shipped ``symmetric``
scenario the way a user would by hand and save it as ``bad.toml``.
"""

from __future__ import annotations

import robustness_cases_options
import robustness_cases_outputs
import robustness_cases_robot
import robustness_cases_scenario
from robustness_inputs import Case, edited, make_valid_plan, symmetric_text

__all__ = ["CASES", "Case", "edited", "make_valid_plan", "symmetric_text"]

#: every case, in the order of docs/errors.md
CASES: list[Case] = [
    *robustness_cases_scenario.CASES,
    *robustness_cases_robot.CASES,
    *robustness_cases_options.CASES,
    *robustness_cases_outputs.CASES,
]
