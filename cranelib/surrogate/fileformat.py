"""The surrogate file format: a plain ``.npz`` of numeric and string arrays (no pickle), version checked.

Keys (format version 3, one layout for every regressor): ``format`` (str ``"cranelib-surrogate"``),
``format_version`` (int), ``regressor`` (str id, :data:`cranelib.surrogate.regressors.REGRESSORS`), ``n_in``,
``p``, ``input_names`` (str array), ``domain_min``/``domain_max`` (the training inputs' range), the KL keys
``t``, ``kl_weights``, ``kl_mean``, ``kl_eigenvalues`` (all), ``kl_eigenfunctions`` ``(nt, p)``, ``kl_rank``;
the regressor's own arrays as ``reg_<name>`` (see its ``to_arrays``; for ``"lm-mlp"``: ``reg_hidden``,
``reg_activation``, ``reg_theta``, ``reg_x_min`` ... ``reg_eta_max``); optionally ``train_time_s``, the
training record of a network (``best_epoch``, ``n_epochs``, ``stop_reason``, ``trainer``, ``restart_index``,
``restart_val_mse``, ``history_*``) and the split ``split_train``/``split_val``/``split_test``; ``target`` (str,
:data:`cranelib.surrogate.target.TARGETS`: what the KL describes) and the target's own arrays as ``target_<name>``
(``target_coefficient`` = ``g L³ / 48`` of ``"static"``). Only the
registered regressors can be saved (a user's own ``Regressor`` subclass is refused with a ``ValueError``:
the file could not be read back).

Version 1 files (cranelib up to commit 79575bd) are read too, and predict bit-identically: the network
layout of ``"lm-mlp"`` (no ``regressor`` key in the oldest; ``hidden``, ``activation`` code 0 sigmoid / 1 tanh,
``weight_k`` ``(n_{k+1}, n_k)`` and ``bias_k`` per layer, ``x_min``/``x_max``/``eta_min``/``eta_max``), and
the regressor layout of the others (version 2's without the training record). Version 2 is version 3
without the target keys. Files of versions 1 and 2 load with ``target = "curve"``, the only one they knew.

Optional in version 3 (read when present, ignored by older readers): ``band_scale`` and ``band_level``, the
calibrated band of a ``gp`` surrogate (:meth:`cranelib.surrogate.Surrogate.calibrate_band`).

**Ensembles** (:meth:`cranelib.surrogate.Ensemble.save`, format ``"cranelib-ensemble"`` version 1):
``format``, ``format_version``, ``n_members`` (>= 2), ``scale`` (the band scale), ``level``, optionally
``calibration_rows`` (int) and ``calibration_coverage``, and each member ``k`` in the surrogate layout above
with its keys prefixed ``member<k>_`` (``member0_format``, ``member0_kl_mean``, ...). A broken member is
reported as ``"member <k>: <why>"``.

Reading checks every key, dtype, shape and value and refuses anything else with one
:class:`~cranelib.surrogate.regressors.FormatError`, ``"not a cranelib surrogate file: <path>: <why>"``
(``"not a cranelib ensemble file: ..."`` for an ensemble); files are written with :func:`cranelib._common.io.atomic_write`.
"""

from __future__ import annotations

import os
import zipfile
import zlib

import numpy as np

from .._common.io import atomic_write, describe_load_error
from ..kl.expansion import TruncatedKL
from ..nn.network import ACTIVATIONS, MLP, MinMaxScaler
from .regressors import REGRESSORS, ArrayReader, FormatError, LMMLPRegressor
from .target import TARGETS, StaticTarget

__all__ = ["FORMAT_ID", "FORMAT_VERSION", "READ_VERSIONS", "ENSEMBLE_FORMAT_ID", "ENSEMBLE_FORMAT_VERSION",
           "FormatError", "save", "load", "to_arrays", "from_arrays", "save_ensemble", "load_ensemble"]

#: Identifier stored in every surrogate file (key ``format``).
FORMAT_ID = "cranelib-surrogate"
#: Version of the file layout written (key ``format_version``).
FORMAT_VERSION = 3
#: Versions read.
READ_VERSIONS = (1, 2, 3)
#: Identifier and layout version of an ensemble file (:meth:`cranelib.surrogate.Ensemble.save`).
ENSEMBLE_FORMAT_ID = "cranelib-ensemble"
ENSEMBLE_FORMAT_VERSION = 1

_ACT_NAMES = {code: name for name, code in ACTIVATIONS.items()}
_RECORD_TEXT = ("stop_reason", "trainer")


def save(sur, path, overwrite: bool = False) -> None:
    """Write ``sur`` to ``path`` atomically (see :meth:`cranelib.surrogate.Surrogate.save`)."""
    arrays = to_arrays(sur)
    atomic_write(path, lambda fh: np.savez(fh, **arrays), overwrite=overwrite)


def to_arrays(sur) -> dict:
    """Every array of the version-3 layout (see the module docstring) for surrogate ``sur``."""
    reg = sur.regressor
    if REGRESSORS.get(reg.name) is not type(reg):
        raise ValueError(f"regressor {reg.name!r} ({type(reg).__name__}) cannot be saved; allowed: "
                         f"the regressors of cranelib.surrogate.regressors.REGRESSORS ({', '.join(REGRESSORS)})")
    tk = sur._tkl
    a = {"format": np.array(FORMAT_ID), "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
         "regressor": np.array(reg.name), "n_in": np.array(sur.n_in, dtype=np.int64),
         "p": np.array(sur.p, dtype=np.int64), "input_names": np.array(sur.input_names, dtype=np.str_),
         "domain_min": sur.domain[0], "domain_max": sur.domain[1],
         "t": tk.t, "kl_weights": tk.weights, "kl_mean": tk.mean, "kl_eigenvalues": tk.eigenvalues,
         "kl_eigenfunctions": np.ascontiguousarray(tk.eigenfunctions[:, : sur.p]),
         "kl_rank": np.array(tk.rank, dtype=np.int64), "target": np.array(sur.target.name)}
    for key, val in sur.target.to_arrays().items():
        a[f"target_{key}"] = np.array(val, dtype=np.float64)
    for key, val in reg.to_arrays().items():
        val = np.asarray(val)
        if val.dtype == object:
            raise TypeError(f"regressor array {key!r} is an object array; only numeric and string arrays are saved")
        a[f"reg_{key}"] = val
    if sur.train_time_s is not None:
        a["train_time_s"] = np.array(sur.train_time_s, dtype=np.float64)
    if sur.best_epoch is not None:
        a["best_epoch"] = np.array(sur.best_epoch, dtype=np.int64)
        a["n_epochs"] = np.array(sur.n_epochs, dtype=np.int64)
        a["stop_reason"] = np.array(sur.stop_reason or "", dtype=np.str_)
        a["trainer"] = np.array(sur.trainer or "", dtype=np.str_)
        if sur.restart_index is not None:
            a["restart_index"] = np.array(sur.restart_index, dtype=np.int64)
        if sur.restart_val_mse is not None:
            a["restart_val_mse"] = np.asarray(sur.restart_val_mse, dtype=np.float64).reshape(-1)
        for key, val in sur.history.items():
            a[f"history_{key}"] = np.asarray(val)
    if sur.split_indices is not None:
        for key, val in sur.split_indices.items():
            a[f"split_{key}"] = np.asarray(val, dtype=np.int64)
    if sur.band_level is not None:
        a["band_scale"] = np.array(sur.band_scale, dtype=np.float64)
        a["band_level"] = np.array(sur.band_level, dtype=np.float64)
    return a


def load(path, cls):
    """Read the file at ``path`` into a ``cls`` (a :class:`~cranelib.surrogate.Surrogate`)."""
    return from_arrays(path, _read_npz(path, "surrogate"), cls)


def _read_npz(path, kind: str) -> dict:
    """Every array of the ``.npz`` file at ``path`` (no pickle); anything unreadable is one :class:`FormatError`."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"{kind} file {path!r} does not exist")
    try:
        f = np.load(path, allow_pickle=False)
        if not isinstance(f, np.lib.npyio.NpzFile):
            raise FormatError(path, f"not an npz archive (a single {type(f).__name__})", kind)
        with f:
            data = {k: f[k] for k in f.files}
        bad = [k for k, v in data.items() if not isinstance(v, np.ndarray)]
        if bad:
            raise FormatError(path, f"members {bad} are not arrays", kind)
    except FormatError:
        raise
    except ValueError as exc:
        raise FormatError(path, f"cannot be read as an npz archive of plain arrays ({describe_load_error(exc)})",
                          kind) from None
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error, KeyError, RuntimeError,
            NotImplementedError) as exc:
        raise FormatError(path, f"truncated or corrupted archive ({type(exc).__name__}: {exc})", kind) from None
    return data


def from_arrays(path, d: dict, cls):
    """Check every array of ``d`` (read from ``path``) and build the ``cls`` they describe (any read version)."""
    r = ArrayReader(d, path)
    fmt = r.text("format")
    if fmt != FORMAT_ID:
        raise r.fail(f"format id {fmt!r}, expected {FORMAT_ID!r}")
    ver = r.integer("format_version")
    if ver not in READ_VERSIONS:
        raise r.fail(f"format_version {ver}, this cranelib reads versions {', '.join(map(str, READ_VERSIONS))}")
    reg_id = r.text("regressor") if r.has("regressor") else "lm-mlp"
    if reg_id not in REGRESSORS:
        raise r.fail(f"regressor {reg_id!r}, allowed {sorted(REGRESSORS)}")
    n_in, p = r.integer("n_in"), r.integer("p")
    if ver == 1 and reg_id == "lm-mlp":
        reg, domain = _v1_network(r, n_in, p)
    else:
        if n_in < 1 or p < 1:
            raise r.fail(f"n_in = {n_in} and p = {p} must be >= 1")
        r.names("input_names", n_in)
        domain = r.floats("domain_min", (n_in,)), r.floats("domain_max", (n_in,))
        if not np.all(domain[0] <= domain[1]):
            raise r.fail("'domain_min' exceeds 'domain_max'")
        reg = None
    names = r.names("input_names", n_in)
    tkl = _read_kl(r, p)
    if reg is None:
        reg = REGRESSORS[reg_id].from_arrays(r.sub("reg_"))
        _probe(r, reg, reg_id, domain[0], p)
    record = _read_record(r)
    target = _read_target(r, ver, n_in)
    sur = cls(reg, tkl, p, domain, input_names=names, split_indices=_read_split(r), record=record, target=target)
    if r.has("band_level") or r.has("band_scale"):
        sur.band_scale = float(r.positive("band_scale", ()))
        sur.band_level = float(r.floats("band_level", ()))
        if not 0.0 < sur.band_level < 1.0:
            raise r.fail(f"band_level = {sur.band_level!r} out of range (0, 1)")
    return sur


# ------------------------------------------------------------------------------------------------ ensembles
def save_ensemble(ens, path, overwrite: bool = False) -> None:
    """Write the :class:`~cranelib.surrogate.Ensemble` ``ens`` to ``path`` atomically (layout: the module docstring)."""
    a = {"format": np.array(ENSEMBLE_FORMAT_ID), "format_version": np.array(ENSEMBLE_FORMAT_VERSION, dtype=np.int64),
         "n_members": np.array(ens.n_members, dtype=np.int64), "scale": np.array(ens.scale, dtype=np.float64),
         "level": np.array(ens.level, dtype=np.float64)}
    if ens.calibration_rows is not None:
        a["calibration_rows"] = np.asarray(ens.calibration_rows, dtype=np.int64).reshape(-1)
    if ens.calibration_coverage is not None:
        a["calibration_coverage"] = np.array(ens.calibration_coverage, dtype=np.float64)
    for k, m in enumerate(ens.members):
        a.update({f"member{k}_{key}": val for key, val in to_arrays(m).items()})
    atomic_write(path, lambda fh: np.savez(fh, **a), overwrite=overwrite)


def load_ensemble(path, cls, member_cls):
    """Read the ensemble file at ``path`` into a ``cls`` whose members are ``member_cls`` (a Surrogate)."""
    path = os.fspath(path)
    data = _read_npz(path, "ensemble")
    r = ArrayReader(data, path, kind="ensemble")
    fmt = r.text("format")
    if fmt != ENSEMBLE_FORMAT_ID:
        hint = " (a single surrogate: read it with Surrogate.load)" if fmt == FORMAT_ID else ""
        raise r.fail(f"format id {fmt!r}, expected {ENSEMBLE_FORMAT_ID!r}{hint}")
    ver = r.integer("format_version")
    if ver != ENSEMBLE_FORMAT_VERSION:
        raise r.fail(f"format_version {ver}, this cranelib reads version {ENSEMBLE_FORMAT_VERSION}")
    n = r.integer("n_members", 2)
    extra = sorted(k for k in data if k.startswith("member") and not
                   any(k.startswith(f"member{j}_") for j in range(n)))
    if extra:
        raise r.fail(f"unexpected key {extra[0]!r} for n_members = {n}")
    members = []
    for k in range(n):
        sub = r.sub(f"member{k}_").arrays
        if not sub:
            raise r.fail(f"member {k} of {n} is missing (no 'member{k}_*' keys)")
        try:
            members.append(from_arrays(path, sub, member_cls))
        except FormatError as exc:
            raise r.fail(f"member {k}: {exc.why}") from None
    rows = r.ints("calibration_rows") if r.has("calibration_rows") else None
    cov = float(r.floats("calibration_coverage", ())) if r.has("calibration_coverage") else None
    try:
        return cls(members, float(r.floats("scale", ())), float(r.floats("level", ())), calibration_rows=rows,
                   calibration_coverage=cov)
    except ValueError as exc:
        r.reraise(exc, "inconsistent ensemble")


def _read_target(r: ArrayReader, ver: int, n_in: int):
    """The stored target (``"curve"`` for versions 1 and 2, which had no other)."""
    if ver < 3:
        return TARGETS["curve"]()
    name = r.text("target", allowed=TARGETS)
    if name == "static":
        c = float(r.positive("target_coefficient", ()))
        target = StaticTarget(coefficient=c)
    else:
        target = TARGETS[name]()
    try:
        target.check_inputs(n_in)
    except ValueError as exc:
        r.reraise(exc, "the stored target does not fit the inputs")
    return target


def _probe(r: ArrayReader, reg, reg_id, lo, p):
    """Refuse a rebuilt regressor that cannot predict ``p`` outputs."""
    try:
        probe = np.asarray(reg.predict(lo[None, :]))
    except Exception as exc:  # noqa: BLE001 - any failure of the rebuilt regressor means a bad file
        raise r.fail(f"the stored {reg_id} regressor cannot predict ({type(exc).__name__}: {exc})") from None
    if probe.shape != (1, p):
        raise r.fail(f"the stored {reg_id} regressor predicts {probe.shape[1:]} outputs, expected p = {p}")


def _v1_network(r: ArrayReader, n_in: int, p: int):
    """The ``"lm-mlp"`` regressor and its domain from a version-1 network layout."""
    hidden = r.need("hidden")
    if hidden.ndim != 1 or (hidden.size and hidden.dtype.kind not in "iu"):
        raise r.fail(f"'hidden' must be a 1-D integer array, got dtype {hidden.dtype} shape {hidden.shape}")
    code = r.integer("activation")
    if code not in _ACT_NAMES:
        raise r.fail(f"activation code {code}, allowed {sorted(_ACT_NAMES)}")
    try:
        net = MLP(n_in=n_in, n_out=p, hidden=tuple(int(h) for h in hidden), activation=_ACT_NAMES[code])
    except ValueError as exc:
        raise r.fail(f"invalid architecture ({exc})") from None
    layers = [(r.floats(f"weight_{k}", shape), r.floats(f"bias_{k}", (shape[0],)))
              for k, (_, _, shape) in enumerate(net.layer_slices())]
    extra = [k for k in r.arrays if k.startswith(("weight_", "bias_"))
             and k.split("_", 1)[1].isdigit() and int(k.split("_", 1)[1]) >= net.n_layers]
    if extra:
        raise r.fail(f"unexpected layer arrays {sorted(extra)} for hidden = {tuple(net.hidden)}")
    r.names("input_names", n_in)
    try:
        x_scaler = MinMaxScaler(r.floats("x_min", (n_in,)), r.floats("x_max", (n_in,)))
        eta_scaler = MinMaxScaler(r.floats("eta_min", (p,)), r.floats("eta_max", (p,)))
    except ValueError as exc:
        r.reraise(exc, "invalid normalization ranges")
    reg = LMMLPRegressor.from_parts(net, net.flatten(layers), x_scaler, eta_scaler)
    return reg, reg.domain


def _read_kl(r: ArrayReader, p: int) -> TruncatedKL:
    """The stored :class:`TruncatedKL` (keys ``t``, ``kl_*``), checked."""
    t = r.need("t")
    if t.ndim != 1 or t.size < 2:
        raise r.fail(f"'t' must be 1-D with at least 2 points, got shape {t.shape}")
    nt = t.size
    t = r.floats("t", (nt,))
    if not np.all(np.diff(t) > 0):
        raise r.fail("'t' is not strictly increasing")
    w = r.positive("kl_weights", (nt,))
    mean = r.floats("kl_mean", (nt,))
    lam = r.arrays.get("kl_eigenvalues")
    if lam is None or lam.ndim != 1 or lam.size < p:
        raise r.fail(f"'kl_eigenvalues' must be 1-D with at least p = {p} entries, got "
                     f"{'nothing' if lam is None else f'shape {lam.shape}'}")
    lam = r.floats("kl_eigenvalues", lam.shape)
    if not np.all(lam[:p] > 0):
        raise r.fail(f"the first p = {p} KL eigenvalues must be positive")
    phi = r.floats("kl_eigenfunctions", (nt, p))
    rank = r.integer("kl_rank")
    if not p <= rank <= lam.size:
        raise r.fail(f"kl_rank = {rank} inconsistent with p = {p} and {lam.size} eigenvalues")
    return TruncatedKL(t, w, mean, lam, phi, rank)


def _read_record(r: ArrayReader) -> dict:
    """The optional training record: ``train_time_s`` and a network's epochs, stop reason, restarts, history."""
    record = {}
    if r.has("train_time_s"):
        record["train_time_s"] = float(r.floats("train_time_s", ()))
    if not r.has("best_epoch"):
        return record
    record["best_epoch"] = r.integer("best_epoch")
    record["n_epochs"] = r.integer("n_epochs")
    for key in _RECORD_TEXT:
        record[key] = r.text(key) or None
    if r.has("restart_val_mse"):
        record["restart_val_mse"] = r.floats("restart_val_mse", (max(r.need("restart_val_mse").size, 1),))
    if r.has("restart_index"):
        n_runs = record["restart_val_mse"].size if "restart_val_mse" in record else 1
        record["restart_index"] = r.integer("restart_index")
        if not 0 <= record["restart_index"] < n_runs:
            raise r.fail(f"restart_index {record['restart_index']} out of range 0..{n_runs - 1}")
    if not 0 <= record["best_epoch"] <= record["n_epochs"]:
        raise r.fail("best_epoch out of range 0..n_epochs")
    record["history"] = dict(r.sub("history_").arrays)
    for k, v in record["history"].items():
        if v.shape != (record["n_epochs"] + 1,):
            raise r.fail(f"'history_{k}' has shape {v.shape}, expected ({record['n_epochs'] + 1},)")
    return record


def _read_split(r: ArrayReader):
    """The optional ``{"train", "val", "test"}`` row indices."""
    if not r.has("split_train"):
        return None
    split = {}
    for k in ("train", "val", "test"):
        v = r.arrays.get(f"split_{k}")
        if v is None or v.ndim != 1 or (v.size and v.dtype.kind not in "iu"):
            raise r.fail(f"'split_{k}' must be a 1-D integer array")
        split[k] = v
    return split
