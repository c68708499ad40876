"""Other formats of a results file, written from its typed rows: Parquet (the ``[parquet]``
extra, pyarrow). The CSV stays the file a campaign appends to and resumes from; an export is a
snapshot of it (an OMPL benchmark log would be another exporter here)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from reactionless.campaign.row import columns
from reactionless.campaign.store import read_rows
from reactionless.errors import CampaignError

__all__ = ["to_parquet"]


def to_parquet(results: str | Path, out: str | Path, keys: Sequence[str] | None = None) -> Path:
    """Write the rows of the CSV ``results`` (only ``keys``, when given) to the Parquet file
    ``out``, one column per results column, typed (empty cells are nulls)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:
        raise CampaignError("Parquet needs pyarrow: pip install 'reactionless[parquet]'") from exc
    out = Path(out)
    if not out.parent.is_dir():
        raise CampaignError(f"--parquet {str(out)!r}: folder {str(out.parent)!r} does not exist")
    rows = read_rows(results, keys)
    cameras: list[str] = []
    for r in rows:
        cameras += [c.name for c in r.cameras if c.name not in cameras]
    cols = columns(cameras)
    records = [r.to_record(cameras) for r in rows]
    table = pa.Table.from_pylist(records, schema=None) if records else pa.table({})
    if records:
        table = table.select([c for c in cols if c in table.column_names])
    tmp = out.with_name(f".{out.name}.tmp")
    try:
        pq.write_table(table, tmp)
        tmp.replace(out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise CampaignError(f"--parquet {str(out)!r}: cannot write: {exc.strerror or exc}") from exc
    return out
