"""Campaigns: many runs (scenarios x seeds x a grid of planner options, in named experiments),
one typed row each, on local processes or a Dask cluster; resumable (``docs/campaigns.md``).

The one experiment harness of the project: ``reactionless campaign SPEC.toml`` and
``reactionless reproduce`` (shipped specs, :mod:`reactionless.reproduce`) both run here.

- :mod:`~reactionless.campaign.spec`: parsing and validation (:func:`load_spec`);
- :mod:`~reactionless.campaign.row`: the typed row (:class:`RunRow`) and the column names;
- :mod:`~reactionless.campaign.worker`: the one run function (:func:`run_one`);
- :mod:`~reactionless.campaign.store`: the results file (CSV, locking, resuming, profiles);
- :mod:`~reactionless.campaign.backends`: local processes, Dask LocalCluster, a scheduler;
- :mod:`~reactionless.campaign.driver`: :func:`run_campaign`;
- :mod:`~reactionless.campaign.export`: :func:`to_parquet` (the ``[parquet]`` extra).
"""

from reactionless.campaign.driver import CampaignReport, Progress, run_campaign, summary_table
from reactionless.campaign.export import to_parquet
from reactionless.campaign.row import (
    CAMERA_COLUMNS,
    TIMING_COLUMNS,
    CameraFigures,
    RunRow,
    columns,
)
from reactionless.campaign.spec import KINDS, CampaignSpec, Run, load_spec, parse_spec, run_key
from reactionless.campaign.store import ResultsFile, read_profile, read_rows
from reactionless.campaign.worker import limit_threads, run_one

__all__ = [
    "CAMERA_COLUMNS",
    "KINDS",
    "TIMING_COLUMNS",
    "CampaignReport",
    "CampaignSpec",
    "CameraFigures",
    "Progress",
    "ResultsFile",
    "Run",
    "RunRow",
    "columns",
    "limit_threads",
    "load_spec",
    "parse_spec",
    "read_profile",
    "read_rows",
    "run_campaign",
    "run_key",
    "run_one",
    "summary_table",
    "to_parquet",
]
