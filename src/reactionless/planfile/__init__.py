"""Plan files (DESIGN section 6): a self-contained ``.npz`` that outside tools re-check.

Written atomically (temporary file in the same folder, then rename); read with
``allow_pickle=False``. The keys of DESIGN section 6 are a public contract: add, never change.
"""

from __future__ import annotations

from reactionless.planfile.contract import (
    ARRAY_KEYS,
    FORMAT,
    INTERPOLATIONS,
    META_KEYS,
    READ_VERSIONS,
    VERSION,
)
from reactionless.planfile.file import PlanFile
from reactionless.planfile.read import read_plan
from reactionless.planfile.write import (
    atomic_write_bytes,
    plan_arrays,
    plan_meta,
    versions,
    violation_meta,
    write_plan,
)

__all__ = [
    "FORMAT",
    "VERSION",
    "PlanFile",
    "write_plan",
    "read_plan",
    "plan_arrays",
    "atomic_write_bytes",
    "plan_meta",
    "versions",
    "violation_meta",
    "ARRAY_KEYS",
    "META_KEYS",
    "INTERPOLATIONS",
    "READ_VERSIONS",
]
