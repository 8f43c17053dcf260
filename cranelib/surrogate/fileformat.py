"""The surrogate file format: a plain ``.npz`` of numeric and string arrays (no pickle), version checked.

Keys (format version 1): ``format`` (str ``"cranelib-surrogate"``), ``format_version``
(int), ``n_in``, ``p``, ``hidden`` (int array), ``activation`` (0 sigmoid, 1 tanh),
``input_names`` (str array), ``weight_k`` ``(n_{k+1}, n_k)`` and ``bias_k`` for each
layer ``k`` (``z_{k+1} = f(z_k @ weight_k.T + bias_k)``), ``x_min``/``x_max`` and
``eta_min``/``eta_max`` (Eq. 19 ranges), ``t``, ``kl_weights``, ``kl_mean``,
``kl_eigenvalues`` (all), ``kl_eigenfunctions`` ``(nt, p)``, ``kl_rank``; optionally the
training record ``best_epoch``, ``n_epochs``, ``stop_reason``, ``trainer``,
``train_time_s``, ``history_*`` and the split ``split_train``/``split_val``/``split_test``.
The training record also holds ``restart_index`` (which restart was kept) and ``restart_val_mse`` (the
validation MSE of every restart, eta units); files written without them load with ``restart_index = None``.

Every file also holds ``regressor`` (str id, :data:`cranelib.surrogate.regressors.REGRESSORS`; a file without it
is an ``"lm-mlp"`` file written before the other regressors existed). A file of another regressor holds
``format``, ``format_version``, ``regressor``, ``n_in``, ``p``, ``input_names``, the KL keys,
``domain_min``/``domain_max`` (the training inputs' range), the regressor's own arrays as ``reg_<name>``
(see its ``to_arrays``), optionally ``train_time_s`` and the split; it has no network keys, so a reader of
format version 1 that predates the key refuses it ("missing key 'hidden'") instead of misreading it: the
version stays 1. Only the registered regressors can be saved (a user's own ``Regressor`` subclass is refused
with a ``ValueError``: the file could not be read back).

Reading checks every key, dtype, shape and value and refuses anything else with one message,
``"not a cranelib surrogate file: <path>: <why>"``; files are written with :func:`cranelib._io.atomic_write`.
"""

from __future__ import annotations

import os
import zipfile
import zlib

import numpy as np

from .._io import atomic_write, describe_load_error
from ..kl.expansion import TruncatedKL
from ..nn.network import ACTIVATIONS, MLP, MinMaxScaler

__all__ = ["FORMAT_ID", "FORMAT_VERSION", "save", "load", "to_arrays", "from_arrays"]

#: Identifier stored in every surrogate file (key ``format``).
FORMAT_ID = "cranelib-surrogate"
#: Version of the file layout (key ``format_version``).
FORMAT_VERSION = 1

_ACT_NAMES = {code: name for name, code in ACTIVATIONS.items()}


def _fmt_err(path, why):
    return ValueError(f"not a cranelib surrogate file: {os.fspath(path)!r}: {why}")


def save(sur, path, overwrite: bool = False) -> None:
    """Write ``sur`` to ``path`` atomically (see :meth:`cranelib.surrogate.Surrogate.save`)."""
    arrays = to_arrays(sur)
    atomic_write(path, lambda fh: np.savez(fh, **arrays), overwrite=overwrite)


def _kl_arrays(sur) -> dict:
    tk = sur._tkl
    return {"t": tk.t, "kl_weights": tk.weights, "kl_mean": tk.mean, "kl_eigenvalues": tk.eigenvalues,
            "kl_eigenfunctions": np.ascontiguousarray(tk.eigenfunctions[:, : sur.p]),
            "kl_rank": np.array(tk.rank, dtype=np.int64)}


def _other_to_arrays(sur) -> dict:
    from .regressors import REGRESSORS

    if REGRESSORS.get(sur.regressor.name) is not type(sur.regressor):
        raise ValueError(f"regressor {sur.regressor.name!r} ({type(sur.regressor).__name__}) cannot be saved; allowed: "
                         f"the regressors of cranelib.surrogate.regressors.REGRESSORS ({', '.join(REGRESSORS)})")
    a = {"format": np.array(FORMAT_ID), "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
         "regressor": np.array(sur.regressor.name), "n_in": np.array(sur.n_in, dtype=np.int64),
         "p": np.array(sur.p, dtype=np.int64), "input_names": np.array(sur.input_names, dtype=np.str_),
         "domain_min": sur.domain[0], "domain_max": sur.domain[1], **_kl_arrays(sur)}
    for key, val in sur.regressor.to_arrays().items():
        val = np.asarray(val)
        if val.dtype == object:
            raise TypeError(f"regressor array {key!r} is an object array; only numeric and string arrays are saved")
        a[f"reg_{key}"] = val
    if sur.train_time_s is not None:
        a["train_time_s"] = np.array(sur.train_time_s, dtype=np.float64)
    if sur.split_indices is not None:
        for key, val in sur.split_indices.items():
            a[f"split_{key}"] = np.asarray(val, dtype=np.int64)
    return a


def to_arrays(sur) -> dict:
    """Every array of the file layout (see the module docstring) for surrogate ``sur``."""
    if sur.net is None:
        return _other_to_arrays(sur)
    tk = sur._tkl
    a = {
        "regressor": np.array("lm-mlp"),
        "format": np.array(FORMAT_ID),
        "format_version": np.array(FORMAT_VERSION, dtype=np.int64),
        "n_in": np.array(sur.net.n_in, dtype=np.int64),
        "p": np.array(sur.p, dtype=np.int64),
        "hidden": np.array(sur.net.hidden, dtype=np.int64),
        "activation": np.array(ACTIVATIONS[sur.net.activation], dtype=np.int64),
        "input_names": np.array(sur.input_names, dtype=np.str_),
        "x_min": sur.x_scaler.data_min,
        "x_max": sur.x_scaler.data_max,
        "eta_min": sur.eta_scaler.data_min,
        "eta_max": sur.eta_scaler.data_max,
        "t": tk.t,
        "kl_weights": tk.weights,
        "kl_mean": tk.mean,
        "kl_eigenvalues": tk.eigenvalues,
        "kl_eigenfunctions": np.ascontiguousarray(tk.eigenfunctions[:, : sur.p]),
        "kl_rank": np.array(tk.rank, dtype=np.int64),
    }
    for k, (W, b) in enumerate(sur.net.unflatten(sur.theta)):
        a[f"weight_{k}"] = np.ascontiguousarray(W)
        a[f"bias_{k}"] = np.ascontiguousarray(b)
    # optional training record
    if sur.best_epoch is not None:
        a["best_epoch"] = np.array(sur.best_epoch, dtype=np.int64)
        a["n_epochs"] = np.array(sur.n_epochs, dtype=np.int64)
        a["stop_reason"] = np.array(sur.stop_reason or "", dtype=np.str_)
        a["trainer"] = np.array(sur.trainer or "", dtype=np.str_)
        if sur.train_time_s is not None:
            a["train_time_s"] = np.array(sur.train_time_s, dtype=np.float64)
        if sur.restart_index is not None:
            a["restart_index"] = np.array(sur.restart_index, dtype=np.int64)
        if sur.restart_val_mse is not None:
            a["restart_val_mse"] = np.asarray(sur.restart_val_mse, dtype=np.float64).reshape(-1)
        for key, val in sur.history.items():
            a[f"history_{key}"] = np.asarray(val)
    if sur.split_indices is not None:
        for key, val in sur.split_indices.items():
            a[f"split_{key}"] = np.asarray(val, dtype=np.int64)
    return a


def load(path, cls):
    """Read the file at ``path`` into a ``cls`` (a :class:`~cranelib.surrogate.Surrogate`)."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"surrogate file {path!r} does not exist")
    try:
        f = np.load(path, allow_pickle=False)
        if not isinstance(f, np.lib.npyio.NpzFile):
            raise _fmt_err(path, f"not an npz archive (a single {type(f).__name__})")
        with f:
            data = {k: f[k] for k in f.files}
        bad = [k for k, v in data.items() if not isinstance(v, np.ndarray)]
        if bad:
            raise _fmt_err(path, f"members {bad} are not arrays")
    except ValueError as exc:
        if str(exc).startswith("not a cranelib surrogate file"):
            raise
        raise _fmt_err(path, f"cannot be read as an npz archive of plain arrays ({describe_load_error(exc)})") from None
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error, KeyError, RuntimeError,
            NotImplementedError) as exc:
        raise _fmt_err(path, f"truncated or corrupted archive ({type(exc).__name__}: {exc})") from None
    return from_arrays(path, data, cls)


# from_arrays is long by design: it checks every key of the file format in order, one line per rule
def from_arrays(path, d: dict, cls):
    """Check every array of ``d`` (read from ``path``) and build the ``cls`` they describe."""
    def need(key):
        if key not in d:
            raise _fmt_err(path, f"missing key {key!r}")
        return d[key]

    def scalar_int(key):
        v = need(key)
        if v.shape != () or v.dtype.kind not in "iu":
            raise _fmt_err(path, f"{key!r} must be an integer scalar, got dtype {v.dtype} shape {v.shape}")
        return int(v)

    def text(key):
        v = need(key)
        if v.shape != () or v.dtype.kind != "U":
            raise _fmt_err(path, f"{key!r} must be a string scalar, got dtype {v.dtype} shape {v.shape}")
        return str(v)

    def floats(key, shape):
        v = need(key)
        if v.dtype != np.float64:
            raise _fmt_err(path, f"{key!r} must be float64, got {v.dtype}")
        if v.shape != shape:
            raise _fmt_err(path, f"{key!r} has shape {v.shape}, expected {shape}")
        if not np.all(np.isfinite(v)):
            raise _fmt_err(path, f"{key!r} contains NaN or inf")
        return v

    fmt = text("format")
    if fmt != FORMAT_ID:
        raise _fmt_err(path, f"format id {fmt!r}, expected {FORMAT_ID!r}")
    ver = scalar_int("format_version")
    if ver != FORMAT_VERSION:
        raise _fmt_err(path, f"format_version {ver}, this cranelib reads version {FORMAT_VERSION}")
    reg_id = text("regressor") if "regressor" in d else "lm-mlp"
    if reg_id != "lm-mlp":
        return _other_from_arrays(path, d, cls, reg_id, scalar_int, text, floats)
    n_in = scalar_int("n_in")
    p = scalar_int("p")
    hidden = need("hidden")
    if hidden.ndim != 1 or (hidden.size and hidden.dtype.kind not in "iu"):
        raise _fmt_err(path, f"'hidden' must be a 1-D integer array, got dtype {hidden.dtype} shape {hidden.shape}")
    code = scalar_int("activation")
    if code not in _ACT_NAMES:
        raise _fmt_err(path, f"activation code {code}, allowed {sorted(_ACT_NAMES)}")
    try:
        net = MLP(n_in=n_in, n_out=p, hidden=tuple(int(h) for h in hidden), activation=_ACT_NAMES[code])
    except ValueError as exc:
        raise _fmt_err(path, f"invalid architecture ({exc})") from None
    layers = []
    for k, (_, _, shape) in enumerate(net.layer_slices()):
        layers.append((floats(f"weight_{k}", shape), floats(f"bias_{k}", (shape[0],))))
    extra = [k for k in d if k.startswith(("weight_", "bias_"))
             and k.split("_", 1)[1].isdigit() and int(k.split("_", 1)[1]) >= net.n_layers]
    if extra:
        raise _fmt_err(path, f"unexpected layer arrays {sorted(extra)} for hidden = {tuple(net.hidden)}")
    names = need("input_names")
    if names.shape != (n_in,) or names.dtype.kind != "U":
        raise _fmt_err(path, f"'input_names' must be {n_in} strings, got dtype {names.dtype} shape {names.shape}")
    try:
        x_scaler = MinMaxScaler(floats("x_min", (n_in,)), floats("x_max", (n_in,)))
        eta_scaler = MinMaxScaler(floats("eta_min", (p,)), floats("eta_max", (p,)))
    except ValueError as exc:
        if str(exc).startswith("not a cranelib"):
            raise
        raise _fmt_err(path, f"invalid normalization ranges ({exc})") from None
    tkl = _read_kl(path, d, p, floats, scalar_int)
    theta = net.flatten(layers)

    record = {}
    if "best_epoch" in d:
        try:
            record["best_epoch"] = scalar_int("best_epoch")
            record["n_epochs"] = scalar_int("n_epochs")
            record["stop_reason"] = text("stop_reason") or None
            record["trainer"] = text("trainer") or None
            if "train_time_s" in d:
                record["train_time_s"] = float(d["train_time_s"])
            if "restart_val_mse" in d:
                v = need("restart_val_mse")
                record["restart_val_mse"] = floats("restart_val_mse", (max(v.size, 1),))
            if "restart_index" in d:
                record["restart_index"] = scalar_int("restart_index")
                n_runs = record["restart_val_mse"].size if "restart_val_mse" in record else 1
                if not 0 <= record["restart_index"] < n_runs:
                    raise _fmt_err(path, f"restart_index {record['restart_index']} out of range 0..{n_runs - 1}")
        except ValueError as exc:
            if str(exc).startswith("not a cranelib"):
                raise
            raise _fmt_err(path, f"invalid training record ({exc})") from None
        record["history"] = {k[len("history_"):]: v for k, v in d.items() if k.startswith("history_")}
        if not 0 <= record["best_epoch"] <= record["n_epochs"]:
            raise _fmt_err(path, "best_epoch out of range 0..n_epochs")
        for k, v in record["history"].items():
            if v.shape != (record["n_epochs"] + 1,):
                raise _fmt_err(path, f"'history_{k}' has shape {v.shape}, expected ({record['n_epochs'] + 1},)")
    split = None
    if "split_train" in d:
        split = {}
        for k in ("train", "val", "test"):
            v = need(f"split_{k}")
            if v.ndim != 1 or (v.size and v.dtype.kind not in "iu"):
                raise _fmt_err(path, f"'split_{k}' must be a 1-D integer array")
            split[k] = v
    return cls(net, theta, x_scaler, eta_scaler, tkl, input_names=[str(s) for s in names],
               split_indices=split, record=record)


def _read_kl(path, d, p, floats, scalar_int):
    """The stored :class:`TruncatedKL` (keys ``t``, ``kl_*``), checked."""
    t = d.get("t")
    if t is None:
        raise _fmt_err(path, "missing key 't'")
    if t.ndim != 1 or t.size < 2:
        raise _fmt_err(path, f"'t' must be 1-D with at least 2 points, got shape {t.shape}")
    nt = t.size
    t = floats("t", (nt,))
    if not np.all(np.diff(t) > 0):
        raise _fmt_err(path, "'t' is not strictly increasing")
    w = floats("kl_weights", (nt,))
    if not np.all(w > 0):
        raise _fmt_err(path, "'kl_weights' must be positive")
    mean = floats("kl_mean", (nt,))
    lam = d.get("kl_eigenvalues")
    if lam is None or lam.ndim != 1 or lam.size < p:
        raise _fmt_err(path, f"'kl_eigenvalues' must be 1-D with at least p = {p} entries, got "
                             f"{'nothing' if lam is None else f'shape {lam.shape}'}")
    lam = floats("kl_eigenvalues", lam.shape)
    if not np.all(lam[:p] > 0):
        raise _fmt_err(path, f"the first p = {p} KL eigenvalues must be positive")
    phi = floats("kl_eigenfunctions", (nt, p))
    rank = scalar_int("kl_rank")
    if not p <= rank <= lam.size:
        raise _fmt_err(path, f"kl_rank = {rank} inconsistent with p = {p} and {lam.size} eigenvalues")
    return TruncatedKL(t, w, mean, lam, phi, rank)


def _other_from_arrays(path, d, cls, reg_id, scalar_int, text, floats):
    """A surrogate of a regressor other than ``"lm-mlp"`` (layout in the module docstring)."""
    from .regressors import REGRESSORS, ArrayReader

    if reg_id not in REGRESSORS:
        raise _fmt_err(path, f"regressor {reg_id!r}, allowed {sorted(REGRESSORS)}")
    n_in = scalar_int("n_in")
    p = scalar_int("p")
    if n_in < 1 or p < 1:
        raise _fmt_err(path, f"n_in = {n_in} and p = {p} must be >= 1")
    names = d.get("input_names")
    if names is None or names.shape != (n_in,) or names.dtype.kind != "U":
        raise _fmt_err(path, f"'input_names' must be {n_in} strings")
    lo, hi = floats("domain_min", (n_in,)), floats("domain_max", (n_in,))
    if not np.all(lo <= hi):
        raise _fmt_err(path, "'domain_min' exceeds 'domain_max'")
    tkl = _read_kl(path, d, p, floats, scalar_int)
    reader = ArrayReader({k[4:]: v for k, v in d.items() if k.startswith("reg_")}, lambda why: _fmt_err(path, why))
    reg = REGRESSORS[reg_id].from_arrays(reader)
    try:
        probe = np.asarray(reg.predict(lo[None, :]))
    except Exception as exc:  # noqa: BLE001 - any failure of the rebuilt regressor means a bad file
        raise _fmt_err(path, f"the stored {reg_id} regressor cannot predict ({type(exc).__name__}: {exc})") from None
    if probe.shape != (1, p):
        raise _fmt_err(path, f"the stored {reg_id} regressor predicts {probe.shape[1:]} outputs, expected p = {p}")
    record = {}
    if "train_time_s" in d:
        record["train_time_s"] = float(floats("train_time_s", ()))
    split = None
    if "split_train" in d:
        split = {}
        for k in ("train", "val", "test"):
            v = d.get(f"split_{k}")
            if v is None or v.ndim != 1 or (v.size and v.dtype.kind not in "iu"):
                raise _fmt_err(path, f"'split_{k}' must be a 1-D integer array")
            split[k] = v
    return cls.from_regressor(reg, tkl, p, (lo, hi), input_names=[str(s) for s in names], split_indices=split,
                              record=record)
