"""The results file: one CSV line per run, appended and flushed as each run finishes, locked
while a campaign writes it, read back for resuming and for reports.

Profiles (the sampled velocity profiles of the runs asked for them, for figures) go beside the
file, one JSON file per run key in ``<results stem>.profiles/``.
"""

from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from reactionless.campaign.row import RunRow
from reactionless.errors import CampaignError

__all__ = ["ResultsFile", "read_rows", "read_profile", "profiles_dir"]


def profiles_dir(path: str | Path) -> Path:
    """The folder of the profiles of the results file ``path``."""
    p = Path(path)
    return p.with_name(p.stem + ".profiles")


class ResultsFile:
    """The CSV results file: read what is there, append rows (one writer, flushed per row).

    ``fresh`` empties the file first (its profiles too); else the rows already there are in
    ``existing`` (by run key) and a last line cut short is dropped (``dropped_partial``).
    """

    def __init__(self, path: str | Path, header: Sequence[str], fresh: bool = False):
        path = Path(path)
        self.path = path
        self.dropped_partial = False
        self.existing: dict[str, dict[str, str]] = {}
        if path.suffix.lower() == ".parquet":
            raise CampaignError(
                f"--out {str(path)!r}: results are written as CSV (name it .csv); convert "
                "afterwards with pandas.read_csv(...).to_parquet(...)"
            )
        parent = path.parent if str(path.parent) else Path(".")
        if path.is_dir():
            raise CampaignError(f"--out {str(path)!r} is a directory")
        if not parent.is_dir():
            raise CampaignError(f"--out {str(path)!r}: folder {str(parent)!r} does not exist")
        self.header = list(header)
        try:
            self.f = open(path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        except OSError as exc:
            raise CampaignError(
                f"--out {str(path)!r}: cannot write: {exc.strerror or exc}"
            ) from exc
        self._lock()  # before reading: another campaign may be appending
        try:
            if fresh:
                self.f.truncate(0)
                self.f.seek(0)
                for old in profiles_dir(path).glob("*.json"):
                    old.unlink()
            self._read(self.header)
        except BaseException:
            self.f.close()
            raise
        self.writer = csv.DictWriter(
            self.f, fieldnames=self.header, lineterminator="\n", extrasaction="ignore", restval=""
        )
        if self.f.tell() == 0:
            self.writer.writeheader()
            self.f.flush()

    def _read(self, header: list[str]) -> None:
        raw = self.path.read_bytes()
        if raw and not raw.endswith(b"\n"):  # a row cut short (the writer was killed mid-line)
            cut = raw.rfind(b"\n") + 1
            self.f.truncate(cut)
            self.f.seek(0, os.SEEK_END)
            raw = raw[:cut]
            self.dropped_partial = True
        if not raw:
            return
        try:
            reader = csv.DictReader(io.StringIO(raw.decode("utf-8"), newline=""))
            have = list(reader.fieldnames or [])
        except (UnicodeDecodeError, csv.Error) as exc:
            raise CampaignError(f"{self.path}: not a CSV results file ({exc})") from exc
        missing = [c for c in header if c not in have]
        if missing:
            raise CampaignError(
                f"{self.path}: not this campaign's results format (missing columns "
                f"{', '.join(missing[:5])}{' ...' if len(missing) > 5 else ''}); "
                "write to a new --out"
            )
        self.header = have
        for r in reader:
            k = r.get("run_key")
            if k and k not in self.existing:
                self.existing[k] = r

    def _lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # not POSIX: no lock
            return
        try:
            fcntl.flock(self.f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            self.f.close()
            raise CampaignError(
                f"{self.path}: another campaign is writing this file (locked)"
            ) from exc

    def write(self, row: RunRow) -> None:
        """Append one row (and its profile, when it has one), flushed at once."""
        if row.profile is not None:
            folder = profiles_dir(self.path)
            folder.mkdir(exist_ok=True)
            tmp = folder / f".{row.run_key}.json.tmp"
            tmp.write_text(json.dumps(row.profile))
            tmp.replace(folder / f"{row.run_key}.json")
        rec = row.to_record([c for c in _cameras(self.header)])
        self.writer.writerow({k: _cell(v) for k, v in rec.items()})
        self.f.flush()

    def close(self) -> None:
        try:
            self.f.flush()
            os.fsync(self.f.fileno())
        except OSError:
            pass
        self.f.close()


def _cameras(header: Sequence[str]) -> list[str]:
    from reactionless.campaign.row import CAMERA_COLUMNS

    first = CAMERA_COLUMNS[0] + "_"
    return [h[len(first) :] for h in header if h.startswith(first)]


def _cell(v: Any) -> Any:
    if v is None:
        return ""
    if isinstance(v, str):
        return " ".join(v.split())
    return v


def read_rows(path: str | Path, keys: Sequence[str] | None = None) -> list[RunRow]:
    """The typed rows of a results file (only those of ``keys``, in that order, when given;
    the first row of a key wins)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as exc:
        raise CampaignError(f"{p}: no such results file") from exc
    cut = text.rfind("\n") + 1
    by_key: dict[str, RunRow] = {}
    for rec in csv.DictReader(io.StringIO(text[:cut], newline="")):
        k = rec.get("run_key") or ""
        if k and k not in by_key:
            by_key[k] = RunRow.from_record(rec)
    if keys is None:
        return list(by_key.values())
    return [by_key[k] for k in keys if k in by_key]


def read_profile(path: str | Path, run_key: str) -> dict[str, Any] | None:
    """The stored profile of a run of the results file ``path``, or None."""
    p = profiles_dir(path) / f"{run_key}.json"
    try:
        return json.loads(p.read_text())
    except FileNotFoundError:
        return None
