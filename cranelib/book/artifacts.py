"""Files the chapters of one build pass each other (``_build/artifacts``): the Monte Carlo data set, the
trained surrogate with the settings it was trained with, timings and the reproduce results.

Every file is written atomically (:mod:`cranelib._common.io`); an artifact is replaced only once its successor
exists, and a cached file is reused only when the settings that produced it match exactly.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from .._common.io import write_json_atomic
from ..studies.comparison import load_records, save_records, study_key
from ..studies.reproduce import load_results, reproduce, run_pipeline
from .glue import Stopwatch, plain, table
from .params import chapter_crane, crane_sigma
from .scorecard import as_judged
from ..inputs.sampling import sample_inputs
from ..physics import BatchResponse, simulate_batch

__all__ = ["artifact_path", "read_json", "write_json", "update_json", "monte_carlo", "build_info",
           "build_table", "surrogate_key", "save_surrogate", "load_surrogate", "ChapterSurrogate",
           "surrogate_for", "results_for", "cached_study"]


def artifact_path(artifacts_dir: str, name: str) -> Path | None:
    """``artifacts_dir/name`` (folder created), or ``None`` when ``artifacts_dir`` is empty."""
    if not artifacts_dir:
        return None
    d = Path(artifacts_dir)
    d.mkdir(parents=True, exist_ok=True)
    return d / name


def write_json(path, data) -> None:
    """Write JSON atomically, replacing an earlier version of this build's file (folder created)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json_atomic(path, data, overwrite=True, default=plain)


def read_json(path, default=None):
    """Read a JSON file, or return ``default`` if the path is empty or absent."""
    if not path or not Path(path).is_file():
        return default
    return json.loads(Path(path).read_text())


def update_json(path, **items) -> None:
    """Merge ``items`` into the JSON object at ``path`` (created if absent); no-op for an empty path."""
    if not path:
        return
    data = read_json(path, {}) or {}
    data.update(items)
    write_json(path, data)


def monte_carlo(n_samples: int, seed: int, base, *, scheme: str = "implicit", sigma: float | None = None,
                artifacts_dir: str = "", progress: bool = True, model: str = "moving_mass", force: bool = False):
    """The Monte Carlo of the paper: ``sample_inputs(n_samples, seed, mean=base, sigma=sigma)`` simulated with
    ``simulate_batch``; ``sigma`` None is the scatter of the chapter's crane block
    (:func:`~cranelib.book.params.crane_sigma`: the paper's 0.1 unless the block sets it).

    With an ``artifacts_dir`` the batch is cached there (``mc-<hash>.npz``, keyed by every argument
    that changes the numbers), so chapters of one build share one data set; a chapter run on its own
    simply recomputes it; ``force`` recomputes (and re-saves) even when the cache exists. Returns
    ``(BatchResponse, seconds, loaded)``; ``seconds`` is the wall time of the simulation (0 when loaded).
    """
    if sigma is None:
        sigma = crane_sigma()
    key = dict(n_samples=int(n_samples), seed=int(seed), scheme=scheme, sigma=float(sigma), model=model,
               base=base.to_dict())
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]
    path = artifact_path(artifacts_dir, f"mc-{digest}.npz")
    if path is not None and path.is_file() and not force:
        return BatchResponse.load(path), 0.0, True
    X = sample_inputs(int(n_samples), seed=int(seed), mean=base, sigma=float(sigma))
    with Stopwatch() as sw:
        R = simulate_batch(X, base=base, scheme=scheme, model=model, progress=progress)
    if path is not None:
        R.save(path, overwrite=True, seed=int(seed), sigma=float(sigma))
    return R, sw.seconds, False


def build_info(artifacts_dir: str):
    """The builder's record ``build.json`` of this build (profile and each chapter's parameters), or None."""
    return read_json(artifact_path(artifacts_dir, "build.json")) if artifacts_dir else None


def build_table(info: dict) -> str:
    """A Markdown table: chapter, parameters it was executed with (builder-set paths left out)."""
    rows = []
    for ch, params in info["chapters"].items():
        shown = {k: v for k, v in params.items() if k not in ("artifacts_dir", "surrogate_path", "results_path", "profile")}
        rows.append([f"`{ch}`", ", ".join(f"`{k} = {v!r}`" for k, v in sorted(shown.items())) or "(defaults)"])
    return table(["chapter", "parameters set by the profile"], rows)


def surrogate_key(**settings) -> dict:
    """The settings that identify a trained surrogate (stored beside it as ``<path>.json``)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in sorted(settings.items())}


def save_surrogate(sur, path, key: dict, timings: dict) -> None:
    """Save ``sur`` to ``path`` (replacing this build's earlier file) and its settings/timings to
    ``path + '.json'``; no-op for an empty path."""
    if not path:
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    sur.save(path, overwrite=True)
    write_json(str(path) + ".json", {"key": key, "timings": timings})


def load_surrogate(path, key: dict):
    """``(Surrogate, timings)`` from ``path`` if it exists and was trained with the same settings, else
    ``(None, None)``."""
    from ..surrogate.surrogate import Surrogate

    meta = read_json(str(path) + ".json") if path else None
    if not meta or not Path(path).is_file() or meta.get("key") != key:
        return None, None
    return Surrogate.load(path), meta.get("timings", {})


@dataclass(frozen=True)
class ChapterSurrogate:
    """The surrogate a chapter uses (:func:`surrogate_for`), the timings of its training and where it came from."""

    surrogate: object
    timings: dict
    trained_here: bool

    @property
    def origin(self) -> str:
        """Where the surrogate came from, in words."""
        return ("trained in this chapter: no matching file from chapter 5" if self.trained_here
                else "loaded from the file chapter 5 saved")


def surrogate_for(settings: dict, seed: int, path, *, progress: bool = False) -> ChapterSurrogate:
    """The surrogate chapter 5 trained with these pipeline ``settings`` and ``seed``, loaded from ``path``
    (:func:`load_surrogate`), or, on its own or with other settings, trained here as chapter 5 does
    (:func:`~cranelib.studies.reproduce.run_pipeline`)."""
    sur, timings = load_surrogate(path, surrogate_key(seed=seed, **settings))
    if sur is not None:
        return ChapterSurrogate(sur, timings, False)
    res = run_pipeline(seed=seed, progress=progress, **settings)
    return ChapterSurrogate(res.surrogate, res.timings, True)


def results_for(results_path, profile: str, seed: int, *, crane: dict | None = None,
                progress: bool = True) -> tuple[dict, str]:
    """``(results, origin)``: the reproduce results this build wrote to ``results_path`` (chapter 5's run), or,
    when absent, :func:`~cranelib.studies.reproduce.reproduce` run here with ``profile``, ``seed`` and the crane
    block ``crane`` (None: the chapter's, :func:`~cranelib.book.params.chapter_crane`), and written to
    ``results_path`` if one is given; ``origin`` says which, in words."""
    if results_path and Path(results_path).is_file():
        return as_judged(load_results(results_path)), "read from the results file of this build (chapter 5's run)"
    if crane is None:
        crane = chapter_crane()
    results = reproduce(profile=profile, seed=seed, crane=crane, progress=progress)
    if results_path:
        write_json(results_path, results)
    return as_judged(results), f"computed here by `cranelib.studies.reproduce(profile={profile!r})`"


def cached_study(study, artifacts_dir: str, **arguments):
    """``study(**arguments)`` (a study of :mod:`cranelib.studies.comparison`), or its records read back from
    ``artifacts_dir/study-<name>-<hash>.npz`` when that file was written with the same key
    (:func:`~cranelib.studies.comparison.records.study_key`: the arguments, the package sources, the numerical
    packages' versions); the result is then saved there. Without an ``artifacts_dir`` it simply runs. A study
    returning ``(records, value)`` (the velocity study) is stored and returned the same way."""
    key = study_key(study.__name__, **arguments)
    digest = hashlib.sha1(json.dumps(key, sort_keys=True, default=str).encode()).hexdigest()[:12]
    path = artifact_path(artifacts_dir, f"study-{study.__name__}-{digest}.npz")
    if path is not None:
        got = load_records(path, key)
        if got is not None:
            return got[0] if got[1] is None else got
    out = study(**arguments)
    if path is not None:
        records, extra = (out if isinstance(out, tuple) else (out, None))
        save_records(path, records, key, extra)
    return out
