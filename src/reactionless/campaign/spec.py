"""Campaign specs: parsing and validation, up front, into the runs to do (``docs/campaigns.md``).

A spec is scenarios x feature counts x a grid of planner options x seeds. It may be split into
named ``[[experiments]]`` (as the shipped reproduction suites are): each experiment takes the
top-level keys as defaults and may set its own ``scenarios``, ``features``, ``seeds``, ``grid``,
``kind`` (``rrt``: the planner; ``direct``: direct visual servoing), ``preset``, ``profiles``
and ``tags``, and adds its ``[options]`` over the top-level ones. ``preset = "NAME"`` replaces,
for every option some preset sets, the scenario's value by preset NAME's (``[options]`` still
win): ``preset = "paper"`` runs the paper's planner on scenarios that use the default preset.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from reactionless.campaign.checks import (
    _features,
    _is_int,
    _known,
    _line,
    _scenario_file,
    _seeds,
    _tname,
)
from reactionless.errors import CampaignError, ReactionlessError

__all__ = ["CampaignSpec", "Run", "KINDS", "load_spec", "parse_spec", "run_key"]

SPEC_KEYS = (
    "name",
    "description",
    "scenarios",
    "features",
    "seeds",
    "max_seeds",
    "options",
    "grid",
    "verify",
    "retries",
    "kind",
    "preset",
    "profiles",
    "flight",
    "ompl",
    "experiments",
)
EXPERIMENT_KEYS = (
    "name",
    "description",
    "scenarios",
    "features",
    "seeds",
    "max_seeds",
    "options",
    "grid",
    "kind",
    "preset",
    "profiles",
    "flight",
    "tags",
    "ompl",
)
SCENARIO_KEYS = ("name", "features")
#: what a run does: plan with the image-space RRT, servo directly (the baseline), or fly a plan
#: in MuJoCo under model errors (``campaign/flight.py``)
#: ... or plan with one of OMPL's control planners on the same problem (``campaign/ompl_peer.py``)
KINDS = ("rrt", "direct", "execute", "ompl")


@dataclass(frozen=True)
class Run:
    """One run of a campaign: plain data, what the worker receives.

    Attributes:
        key: the stable run key (:func:`run_key`).
        scenario: the scenario as the spec names it (the ``scenario`` column).
        source: what the worker loads: a built-in name or an absolute file path.
        features: 6 or 10.
        seed: the planner's seed.
        options: every planner option (``PlannerOptions.to_dict()``).
        group: the grid values of this run (the summary's option columns).
        experiment: the experiment's name ("" in a spec without ``[[experiments]]``).
        kind: ``"rrt"`` or ``"direct"``.
        profile: keep the sampled velocity profiles (for figures).
        tags: the experiment's tags.
    """

    key: str
    scenario: str
    source: str
    features: int
    seed: int
    options: dict[str, Any]
    group: tuple[tuple[str, Any], ...]
    experiment: str = ""
    kind: str = "rrt"
    profile: bool = False
    tags: tuple[str, ...] = ()
    flight: tuple[tuple[str, Any], ...] = ()
    ompl: tuple[tuple[str, Any], ...] = ()

    def worker_kwargs(self, verify: bool) -> dict[str, Any]:
        """The keyword arguments of :func:`reactionless.campaign.run_one` for this run."""
        extra = {"ompl": dict(self.ompl)} if self.ompl else {}
        return extra | {
            "scenario": self.source,
            "features": self.features,
            "seed": self.seed,
            "options": self.options,
            "label": self.scenario,
            "verify": verify,
            "kind": self.kind,
            "experiment": self.experiment,
            "profile": self.profile,
            "flight": dict(self.flight) or None,
        }


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign spec (:func:`load_spec`); ``runs`` in execution order; ``cameras``
    the camera names of its scenarios, in order of appearance (the per-camera columns)."""

    name: str
    description: str
    source: str
    runs: tuple[Run, ...]
    grid_keys: tuple[str, ...]
    verify: bool
    retries: int
    cameras: tuple[str, ...]
    experiments: tuple[str, ...] = ("",)

    def subset(self, keep) -> CampaignSpec:
        """The same spec with only the runs for which ``keep(run)`` is true."""
        from dataclasses import replace

        return replace(self, runs=tuple(r for r in self.runs if keep(r)))


def run_key(
    scenario: str,
    features: int,
    seed: int,
    options: dict[str, Any],
    kind: str = "rrt",
    experiment: str = "",
    flight: tuple[tuple[str, Any], ...] = (),
    ompl: dict[str, Any] | None = None,
) -> str:
    """The stable key of a run: a digest of the scenario name (as the spec writes it), the
    feature count, the seed, every planner option, and the kind and experiment when they are not
    the defaults. The same inputs give the same key in every process, on every machine."""
    ident: dict[str, Any] = {
        "scenario": scenario,
        "features": int(features),
        "seed": int(seed),
        "options": options,
    }
    if kind != "rrt":
        ident["kind"] = kind
    if experiment:
        ident["experiment"] = experiment
    if flight:
        ident["flight"] = dict(flight)
    if ompl:
        ident["ompl"] = ompl
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_spec(path: str | Path, seeds: int | None = None) -> CampaignSpec:
    """Read and validate a campaign spec file. Raises :class:`CampaignError` (one line naming the
    file and the key). ``seeds``: replace the top-level seeds by ``0..seeds-1``."""
    p = Path(path)
    try:
        text = p.read_text()
    except FileNotFoundError as exc:
        raise CampaignError(f"{p}: no such campaign spec") from exc
    except (OSError, UnicodeDecodeError) as exc:
        raise CampaignError(f"{p}: cannot read: {getattr(exc, 'strerror', None) or exc}") from exc
    return parse_spec(_toml(text, str(p)), str(p), p.resolve().parent, seeds=seeds)


def _toml(text: str, where: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CampaignError(f"{where}: not valid TOML: {exc}") from exc


def parse_spec(
    data: dict[str, Any],
    where: str = "spec",
    folder: Path | None = None,
    seeds: int | None = None,
) -> CampaignSpec:
    """Validate a campaign spec given as data (the parsed TOML); scenario paths are relative to
    ``folder`` (default: the current directory); ``seeds`` as in :func:`load_spec`."""
    folder = folder or Path.cwd()

    def fail(key: str, msg: str) -> CampaignError:
        return CampaignError(f"{where}: {key}: {msg}")

    if not isinstance(data, dict):
        raise CampaignError(f"{where}: expected a table")
    _known(data, "", SPEC_KEYS, fail)
    name = data.get("name", Path(where).stem)
    if not isinstance(name, str) or not name:
        raise fail("name", f"expected a non-empty string, got {_tname(name)}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise fail("description", f"expected a string, got {_tname(description)}")
    verify = data.get("verify", True)
    if not isinstance(verify, bool):
        raise fail("verify", f"expected true or false, got {_tname(verify)}")
    retries = data.get("retries", 2)
    if not _is_int(retries) or not 0 <= retries <= 100:
        raise fail("retries", f"expected an integer in 0..100, got {retries!r}")
    if seeds is not None:
        if not _is_int(seeds) or seeds < 1:
            raise CampaignError(f"--seeds {seeds!r}: expected an integer >= 1")
        data = data | {"seeds": {"start": 0, "count": seeds}}
    experiments = data.get("experiments")
    if experiments is None:
        entries = [("", data, "")]
    else:
        if not isinstance(experiments, list) or not experiments:
            raise fail(
                "experiments", f"expected a non-empty list of tables, got {_tname(experiments)}"
            )
        entries = []
        seen: set[str] = set()
        for i, e in enumerate(experiments):
            key = f"experiments[{i}]"
            if not isinstance(e, dict):
                raise fail(key, f"expected a table, got {_tname(e)}")
            _known(e, key, EXPERIMENT_KEYS, fail)
            en = e.get("name")
            if not isinstance(en, str) or not en:
                raise fail(f"{key}.name", f"expected a non-empty string, got {_tname(en)}")
            if en in seen:
                raise fail(f"{key}.name", f"duplicate experiment {en!r}")
            seen.add(en)
            merged = data | {k: v for k, v in e.items() if k != "options"}
            top, own = data.get("options", {}), e.get("options", {})
            if not isinstance(own, dict):
                raise fail(f"{key}.options", f"expected a table, got {_tname(own)}")
            if isinstance(top, dict):
                merged["options"] = top | own
            top_f, own_f = data.get("flight"), e.get("flight")
            if isinstance(top_f, dict) and isinstance(own_f, dict):
                merged["flight"] = top_f | own_f  # an experiment's flight keys over the top's
            entries.append((en, merged, f"{key}."))
    runs: list[Run] = []
    cameras: list[str] = []
    grid_keys: list[str] = []
    keys: dict[str, str] = {}
    for exp, d, prefix in entries:
        for run, cams in _expand(exp, d, prefix, folder, fail):
            if run.key in keys:
                raise fail(prefix.rstrip(".") or "scenarios", f"repeats a run of {keys[run.key]}")
            keys[run.key] = exp or "this spec"
            runs.append(run)
            cameras += [c for c in cams if c not in cameras]
        grid_keys += [k for k in d.get("grid", {}) if k not in grid_keys]
    return CampaignSpec(
        name=name,
        description=description,
        source=where,
        runs=tuple(runs),
        grid_keys=tuple(grid_keys),
        verify=verify,
        retries=retries,
        cameras=tuple(cameras),
        experiments=tuple(e for e, _, _ in entries),
    )


def _expand(exp: str, data: dict[str, Any], prefix: str, folder: Path, fail):
    """The runs of one experiment (or of a spec without experiments), with camera names."""
    from reactionless.planner import PlannerOptions
    from reactionless.scenario import SUITES, builtin_scenarios, load_scenario

    def pfail(key: str, msg: str) -> CampaignError:
        return fail(prefix + key, msg)

    preset = _preset_values(data.get("preset"), pfail)

    kind = data.get("kind", "rrt")
    if kind not in KINDS:
        raise pfail("kind", f"expected one of {', '.join(KINDS)}, got {kind!r}")
    flight: tuple[tuple[str, Any], ...] = ()
    if kind == "execute":
        from reactionless.campaign.flight import flight_table

        flight = flight_table(data.get("flight", {}), pfail)
    elif "flight" in data:
        raise pfail("flight", "only an experiment of kind 'execute' flies")
    ompl = _ompl_settings(kind, data.get("ompl"), pfail, exp)
    profiles = data.get("profiles", False)
    if not isinstance(profiles, bool):
        raise pfail("profiles", f"expected true or false, got {_tname(profiles)}")
    tags = data.get("tags", [])
    if not isinstance(tags, list) or not all(isinstance(t, str) and t for t in tags):
        raise pfail("tags", f"expected a list of strings, got {_tname(tags)}")
    if "seeds" not in data:
        raise pfail("seeds", "missing key (a list of seeds, or {start = 0, count = N})")
    seeds = _seeds(data["seeds"], pfail)
    if "max_seeds" in data:  # at most the first N seeds (e.g. an ablation under --seeds 20)
        cap = data["max_seeds"]
        if not _is_int(cap) or cap < 1:
            raise pfail("max_seeds", f"expected an integer >= 1, got {cap!r}")
        seeds = seeds[:cap]

    option_names = tuple(f.name for f in fields(PlannerOptions))
    fixed = data.get("options", {})
    if not isinstance(fixed, dict):
        raise pfail("options", f"expected a table of planner options, got {_tname(fixed)}")
    _known(fixed, "options", option_names, pfail)
    grid = data.get("grid", {})
    if not isinstance(grid, dict):
        raise pfail("grid", f"expected a table of planner options to lists, got {_tname(grid)}")
    _known(grid, "grid", option_names, pfail)
    for k, values in grid.items():
        if k in fixed:
            raise pfail(f"grid.{k}", "also set in [options]; set it in one place")
        if not isinstance(values, list) or not values:
            raise pfail(f"grid.{k}", f"expected a non-empty list of values, got {_tname(values)}")

    def normal(opts: dict[str, Any], key: str) -> dict[str, Any]:
        try:
            return PlannerOptions.from_dict(opts).to_dict()
        except (ReactionlessError, TypeError, ValueError) as exc:
            raise pfail(key, _line(str(exc))) from exc

    base = PlannerOptions().to_dict()
    fixed_n = {k: normal(base | {k: v}, f"options.{k}")[k] for k, v in fixed.items()}
    grid_n: dict[str, list[Any]] = {}
    for k, values in grid.items():
        norm = [normal(base | fixed | {k: v}, f"grid.{k}[{i}]")[k] for i, v in enumerate(values)]
        for i, v in enumerate(norm):
            if v in norm[:i]:
                raise pfail(f"grid.{k}[{i}]", f"duplicate value {values[i]!r}")
        grid_n[k] = norm

    default_features = data.get("features")
    if default_features is not None:
        _features(default_features, "features", pfail)
    if "scenarios" not in data:
        raise pfail("scenarios", "missing key (a list of scenario names, paths or tables)")
    entries = data["scenarios"]
    if not isinstance(entries, list) or not entries:
        raise pfail("scenarios", f"expected a non-empty list, got {_tname(entries)}")
    builtins = builtin_scenarios() + [n for suite in SUITES for n in builtin_scenarios(suite)]
    loaded = []
    seen: dict[tuple[str, int], str] = {}
    for i, entry in enumerate(entries):
        key = f"scenarios[{i}]"
        if isinstance(entry, str):
            entry = {"name": entry}
        if not isinstance(entry, dict):
            raise pfail(
                key, f"expected a scenario name or a table {{name = ...}}, got {_tname(entry)}"
            )
        _known(entry, key, SCENARIO_KEYS, pfail)
        label = entry.get("name")
        if not isinstance(label, str) or not label:
            raise pfail(f"{key}.name", f"expected a scenario name or path, got {_tname(label)}")
        source = label if label in builtins else _scenario_file(label, folder, builtins, key, pfail)
        if "features" in entry:
            flist: list[int | None] = list(_features(entry["features"], f"{key}.features", pfail))
        elif default_features is not None:
            flist = list(_features(default_features, "features", pfail))
        else:
            flist = [None]  # the scenario's own count
        for nf in flist:
            try:
                sc = load_scenario(source, features=nf)
            except ReactionlessError as exc:
                raise pfail(key, str(exc)) from exc
            ident = (label, sc.n_features)
            if ident in seen:
                raise pfail(key, f"{label!r} with {sc.n_features} features repeats {seen[ident]}")
            seen[ident] = key
            loaded.append((label, source, sc, key))

    grid_keys = tuple(grid_n)
    combos = list(itertools.product(*grid_n.values())) if grid_n else [()]
    for label, source, sc, key in loaded:
        cams = [m.name for m in sc.mounts]
        for combo in combos:
            over = fixed_n | dict(zip(grid_keys, combo, strict=True))
            opts = normal(sc.options.to_dict() | preset | over, key)
            group = tuple(zip(grid_keys, combo, strict=True))
            for j, seed in enumerate(seeds):
                k = run_key(label, sc.n_features, seed, opts, kind, exp, flight, ompl or None)
                yield (
                    Run(
                        k,
                        label,
                        source,
                        sc.n_features,
                        seed,
                        opts,
                        group,
                        experiment=exp,
                        kind=kind,
                        profile=profiles and j == 0,
                        tags=tuple(tags),
                        flight=flight,
                        ompl=tuple(ompl.items()),
                    ),
                    cams,
                )


def _preset_values(name: Any, pfail) -> dict[str, Any]:
    """The options an experiment's ``preset = NAME`` puts over a scenario's: preset NAME's
    value of every option that some preset sets, and the ``preset`` label ({} without one)."""
    from reactionless.planner import PlannerOptions
    from reactionless.planner.options import PRESETS

    if name is None:
        return {}
    if not isinstance(name, str) or name not in PRESETS:
        raise pfail("preset", f"expected one of {', '.join(map(repr, PRESETS))}, got {name!r}")
    values = PlannerOptions.from_preset(name).to_dict()
    keys = {k for p in PRESETS.values() for k in p}
    return {k: values[k] for k in sorted(keys)} | {"preset": name}


def _ompl_settings(kind: str, table: Any, pfail, experiment: str) -> dict[str, Any]:
    """The validated ``ompl`` table of a ``kind = "ompl"`` experiment ({} for other kinds)."""
    if kind != "ompl":
        if table is not None and not experiment:  # experiments may inherit a top-level table
            raise pfail("ompl", 'only for kind = "ompl"')
        return {}
    from reactionless.campaign.ompl_peer import OmplSettings

    return OmplSettings.from_dict({} if table is None else table, pfail).to_dict()
