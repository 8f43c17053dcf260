"""The book's downloads (the execution page's list): which files of a build's ``_build/artifacts`` the site
offers, what each one holds, and the small files made for the reader from each Monte Carlo batch.

A Monte Carlo batch (``mc-<hash>.npz``: four float64 curves per configuration, 48 MB at the paper's 1000 x 1501)
is not offered as it is: :func:`batch_downloads` writes from it

- ``mc-<scheme>-n<n>-seed<seed>-displacement-f32.npz``: the inputs and the midspan deflection only, in float32
  (6 MB at the paper's size), loadable with ``numpy.load`` alone;
- ``mc-<scheme>-n<n>-seed<seed>-qoi.csv``: one row per configuration, its five inputs and its quantities of
  interest (:func:`cranelib.physics.qoi.quantities`: ``u_max``, ``t_max``, ``u_static``, ``DAF``), with units.

:func:`write_downloads` is the one function that decides what the site offers; the test of the size budget
(:data:`BUDGET_BYTES`) calls the same function on batches of the paper profile's shapes.
"""

from __future__ import annotations

import io
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from cranelib._common.io import atomic_write
from cranelib.book.glue import fmt_sci
from cranelib.physics import BatchResponse
from cranelib.physics.params import INPUT_NAMES
from cranelib.physics.qoi import QOI_NAMES, quantities

__all__ = ["Download", "BUDGET_BYTES", "OTHER_ALLOWANCE_BYTES", "SMALL_FILES", "INPUT_UNITS", "QOI_UNITS", "batch_stem", "batch_downloads",
           "write_downloads", "downloads_list", "total_bytes", "size_words", "relative_paths"]

#: The site's downloads in all (data files and executed notebooks) must stay below this, bytes (issue 22: 30 MB).
BUDGET_BYTES = 30_000_000
#: What the executed notebooks and the small files may take of :data:`BUDGET_BYTES`, bytes: their size does not
#: follow the Monte Carlo's shapes (the figures are PNGs of fixed size; the surrogate's file follows ``p``, the time
#: grid and the network, the same in both profiles). The quick build measured 8.3 MB of them; the builder warns, and
#: ``tests/builder/test_book.py`` fails, if a build's notebooks and small files exceed it.
OTHER_ALLOWANCE_BYTES = 12_000_000
#: Files of ``_build/artifacts`` offered as they are, with what each holds.
SMALL_FILES = {
    "surrogate.npz": "the trained surrogate of chapter 5 (KL basis and network; `cranelib.Surrogate.load`)",
    "surrogate.npz.json": "the settings and the timings that surrogate was trained with (JSON)",
    "results.json": "the claims of the scorecard (`cranelib.studies.reproduce.load_results`)",
    "build.json": "the parameters every chapter was executed with (JSON)",
}
#: Units of the five inputs, in the order of :data:`cranelib.physics.params.INPUT_NAMES`.
INPUT_UNITS = {"EI": "N·m²", "m_b": "kg/m", "m_c": "kg", "m_p": "kg", "l": "m"}
#: Units (and meaning) of the quantities of interest in the CSV.
QOI_UNITS = {"u_max": "m (peak midspan deflection)", "t_max": "s (time of the peak)",
             "u_static": "m (static midspan deflection)", "daf": "1 (dynamic amplification u_max / u_static)"}
#: How each Newmark scheme is named in a file's description.
SCHEME_WORDS = {"implicit": "the consistent implicit Newmark scheme (the book's, second order in Δt)",
                "paper": "the paper's Eq. (7) Newmark scheme (matrices frozen at t, only first-order consistent in Δt)"}


@dataclass(frozen=True)
class Download:
    """One file the site offers: its name, what it holds (one line) and its size, bytes."""

    name: str
    what: str
    size: int


def batch_stem(R) -> str:
    """``mc-<scheme>-n<n>-seed<seed>``: the name a batch's downloads share (what it holds, not a hash)."""
    seed = R.meta.get("seed")
    return f"mc-{R.scheme}-n{len(R)}-seed{seed if seed is not None else 'none'}"


def _provenance(R) -> str:
    seed, sigma = R.meta.get("seed"), R.meta.get("sigma")
    scheme = SCHEME_WORDS.get(R.scheme, f"the {R.scheme!r} scheme")
    return (f"{len(R)} configurations drawn with seed {seed}" + (f" and σ = {sigma:g}" if sigma is not None else "")
            + f", simulated with {scheme}, the {R.model.replace('_', ' ')} model, Δt = {R.base.dt:g} s")


def batch_downloads(R, dest) -> list[Download]:
    """Write the two downloads of the Monte Carlo batch ``R`` (a :class:`~cranelib.physics.BatchResponse`) into
    ``dest``: the displacement-only float32 ``.npz`` and the CSV of inputs and quantities of interest."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    stem, prov = batch_stem(R), _provenance(R)
    n, nt = R.displacement.shape
    meta = {"holds": "midspan deflection of each configuration, m, float32; inputs X, float64; time grid t, s",
            "scheme": R.scheme, "model": R.model, "seed": R.meta.get("seed"), "sigma": R.meta.get("sigma"),
            "x_m": float(R.x), "shapes": {"X": [n, 5], "t": [nt], "displacement": [n, nt]},
            "input_names": list(R.input_names), "input_units": [INPUT_UNITS[k] for k in R.input_names],
            "base_params": R.base.to_dict()}
    arrays = dict(X=np.ascontiguousarray(R.X, dtype=np.float64), t=np.ascontiguousarray(R.t, dtype=np.float64),
                  displacement=np.ascontiguousarray(R.displacement, dtype=np.float32), meta=np.array(json.dumps(meta)))
    npz = dest / f"{stem}-displacement-f32.npz"
    atomic_write(npz, lambda fh: np.savez(fh, **arrays), overwrite=True)

    q = quantities(R.X, R.displacement, R.t, base=R.base)
    cols = [R.X[:, j] for j in range(R.X.shape[1])] + [getattr(q, k) for k in QOI_NAMES]
    units = [INPUT_UNITS[k] for k in R.input_names] + [QOI_UNITS[k].split(" ")[0] for k in QOI_NAMES]
    buf = io.StringIO()
    buf.write(f"# {prov}; the midspan point x = {R.x:g} m. One row per configuration: its inputs, then its "
              "quantities of interest (cranelib.physics.qoi.quantities). Units in the second header line.\n")
    buf.write(",".join(list(R.input_names) + list(QOI_NAMES)) + "\n")
    buf.write("# " + ",".join(units) + "\n")
    np.savetxt(buf, np.column_stack(cols), delimiter=",", fmt="%.9g")
    text = buf.getvalue()
    csv = dest / f"{stem}-qoi.csv"
    atomic_write(csv, lambda fh: fh.write(text), overwrite=True, binary=False)
    return [
        Download(npz.name, f"the midspan deflection alone, float32, shape ({n}, {nt}) in m, with the inputs X "
                 f"({n}, 5; {', '.join(f'{k} in {INPUT_UNITS[k]}' for k in INPUT_NAMES)}) and the time grid t "
                 f"({nt},) in s: {prov} (`numpy.load`; provenance in its `meta`)", npz.stat().st_size),
        Download(csv.name, f"one row per configuration, {n} rows: the five inputs and u_max (m), t_max (s), "
                 f"u_static (m) and the DAF; {prov}", csv.stat().st_size),
    ]


def write_downloads(artifacts, dest, *, samples=None, load=None) -> list[Download]:
    """Write into ``dest`` everything the site offers from the build's ``artifacts`` folder: the
    :func:`batch_downloads` of every Monte Carlo batch ``mc-*.npz`` (the batch file itself stays out: four
    float64 curves, 48 MB at the paper's size) and the :data:`SMALL_FILES` as they are.

    ``samples``: the ``(n_samples, seed)`` pairs of this build's chapters; a batch of any other size or seed (left
    in ``artifacts`` by an earlier build) is not offered. ``None`` offers every batch. ``load`` reads a batch file
    (default :meth:`cranelib.physics.BatchResponse.load`). Returns the downloads in the order the page lists them.
    """
    load = load or BatchResponse.load
    artifacts, dest = Path(artifacts), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = []
    files = sorted(artifacts.iterdir()) if artifacts.is_dir() else []
    for f in files:
        if f.is_file() and f.name.startswith("mc-") and f.suffix == ".npz":
            R = load(f)
            if samples is None or (len(R), R.meta.get("seed")) in samples:
                out += batch_downloads(R, dest)
    for f in files:
        if f.is_file() and f.name in SMALL_FILES:
            if f.name == "build.json":   # the build machine's paths stay on it
                (dest / f.name).write_text(json.dumps(relative_paths(json.loads(f.read_text()), artifacts.parent.parent),
                                                      indent=1))
            else:
                shutil.copy2(f, dest / f.name)
            out.append(Download(f.name, SMALL_FILES[f.name], (dest / f.name).stat().st_size))
    return out


def relative_paths(value, root):
    """``value`` (parsed JSON) with every string that is an absolute path under ``root`` written relative to it
    (``/home/u/cranelib/_build/artifacts`` -> ``_build/artifacts``), and any other absolute path reduced to its
    file name: the published build record names no folder of the build machine."""
    root = Path(root).resolve()
    if isinstance(value, dict):
        return {k: relative_paths(v, root) for k, v in value.items()}
    if isinstance(value, list):
        return [relative_paths(v, root) for v in value]
    if isinstance(value, str) and value.startswith("/"):
        path = Path(value)
        try:
            return str(path.resolve().relative_to(root))
        except ValueError:
            return path.name
    return value


def total_bytes(downloads, notebooks=()) -> int:
    """The site's downloads in all: the data files plus the executed notebooks (paths) it links."""
    return sum(d.size for d in downloads) + sum(Path(p).stat().st_size for p in notebooks)


def downloads_list(downloads, folder: str = "downloads") -> str:
    """The MyST bullet list of the execution page: a ``{download}`` link, what the file holds and its size."""
    if not downloads:
        return "No artifacts were kept by this build."
    return "\n".join(f"* {{download}}`{d.name} <{folder}/{d.name}>`: {d.what} ({size_words(d.size)})"
                     for d in downloads)


def size_words(size: int) -> str:
    """A file size in words, two significant figures (three from 100 on), by :func:`~cranelib.book.glue.fmt_sci`:
    ``"4.6 kB"``, ``"188 kB"``, ``"6.0 MB"``."""
    s = float(size)
    if s < 1e3:
        return f"{int(s)} B"
    value, unit = (s / 1e3, "kB") if s < 1e6 else (s / 1e6, "MB")
    return f"{fmt_sci(value, 1)} {unit}"
