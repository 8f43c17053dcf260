"""The results of a simulation: :class:`Response` (one configuration) and :class:`BatchResponse` (many, on
one time grid), with the one file format for a batch of simulations (:meth:`BatchResponse.save`,
:meth:`BatchResponse.load`: arrays only, a format id and version, loads with ``allow_pickle=False``).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field

import numpy as np

from .._common.version import __version__
from .._common.io import atomic_write
from .._common.io import describe_load_error
from .schemes import SCHEMES
from .checks import MODELS, _check_choice, _check_positions
from .model import energy, mode_tables
from .params import INPUT_NAMES, CraneParams

__all__ = ["Response", "BatchResponse", "BATCH_FORMAT", "BATCH_FORMAT_VERSION", "CURVES"]

#: Format id and version of the batch files written by :meth:`BatchResponse.save`.
BATCH_FORMAT = "cranelib.batch"
BATCH_FORMAT_VERSION = 1
#: The curves of a batch: midspan deflection (m), velocity (m/s), acceleration (m/s²), swing angle (rad).
CURVES = ("displacement", "velocity", "acceleration", "theta")
_BATCH_ARRAYS = ("X", "t", *CURVES)


@dataclass(frozen=True)
class Response:
    """Response of one configuration.

    Attributes
    ----------
    t : ndarray (nt,)
        Time grid, s.
    x : float
        Girder position of the point outputs, m (default midspan ``L/2``).
    displacement, velocity, acceleration : ndarray (nt,)
        Girder deflection (positive downward, m), velocity (m/s) and acceleration (m/s²) at ``x``.
    theta, dtheta, ddtheta : ndarray (nt,)
        Swing angle (rad) and its rates.
    q, dq, ddq : ndarray (nt, N)
        Modal coordinates (m) and their rates.
    x_c, v_c : ndarray (nt,)
        Trolley position (m) and speed (m/s).
    params : CraneParams
    scheme, model : str
    """

    t: np.ndarray
    x: float
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    x_c: np.ndarray
    v_c: np.ndarray
    params: CraneParams
    scheme: str
    model: str

    def at(self, x):
        """Deflection, velocity and acceleration of the girder at position(s) ``x`` (m).

        Returns three arrays of shape ``(nt,)`` for a scalar ``x``, ``(nt, len(x))`` for an array.
        """
        xs = np.atleast_1d(np.asarray(x, dtype=float))
        _check_positions(xs, self.params.L)
        ph = mode_tables(xs, self.params.L, self.params.n_modes)[0]  # (nx, N)
        out = tuple(z @ ph.T for z in (self.q, self.dq, self.ddq))
        return tuple(o[:, 0] for o in out) if np.ndim(x) == 0 else out

    def energy(self):
        """Total mechanical energy ``T + V`` (J) along the run (Eqs. 2–3); conserved when the trolley rests."""
        return energy(self.params, self.theta, self.dtheta, self.q, self.dq, self.x_c, self.v_c)


@dataclass(frozen=True)
class BatchResponse:
    """Responses of many configurations on one time grid.

    Attributes
    ----------
    t : ndarray (nt,)
        Time grid, s.
    X : ndarray (ns, 5)
        The inputs ``[EI, m_b, m_c, m_p, l]`` of each row (N·m², kg/m, kg, kg, m).
    x : float
        Output position on the girder, m.
    displacement, velocity, acceleration, theta : ndarray (ns, nt) or None
        Deflection (m), velocity (m/s) and acceleration (m/s²) at ``x``; swing angle (rad). ``None``
        for a curve that ``simulate_batch(outputs=...)`` was not asked to keep.
    base : CraneParams
        The configuration that supplied everything but the five inputs.
    scheme, model : str
    input_names : tuple of str
    meta : dict
        Provenance written to and read from a batch file (``seed``, ``sigma``, ``cranelib_version``, ...).
    u_max, t_max : ndarray (ns,) or None
        With ``simulate_batch(outputs=(..., "peak"))``: the peak deflection at ``x`` (m) and its time (s),
        the first maximum, as :func:`cranelib.physics.qoi.quantities` finds it from the curve.
    """

    t: np.ndarray
    X: np.ndarray
    x: float
    displacement: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    theta: np.ndarray
    base: CraneParams
    scheme: str
    model: str
    input_names: tuple = field(default=INPUT_NAMES)
    meta: dict = field(default_factory=dict, compare=False)
    u_max: np.ndarray | None = None
    t_max: np.ndarray | None = None

    def __len__(self):
        return self.X.shape[0]

    def save(self, path, overwrite: bool = False, *, seed=None, sigma=None, flag: str = "overwrite=True") -> str:
        """Write the batch to ``path`` (``.npz``, arrays only: it loads with ``allow_pickle=False``).

        The file holds the arrays ``X, t, displacement, velocity, acceleration, theta``, the format id
        ``"cranelib.batch"`` and its version, and ``meta``: a JSON string with ``base_params``, ``scheme``,
        ``model``, ``x``, ``input_names``, ``seed``, ``sigma`` and ``cranelib_version``. It is written
        atomically (:func:`cranelib._common.io.atomic_write`): never half a file, and of two concurrent writers
        without ``overwrite`` only one succeeds.

        Parameters
        ----------
        path : str or os.PathLike
        overwrite : bool
            Replace an existing file (default: refuse with :class:`FileExistsError`).
        seed, sigma : optional
            Provenance of the inputs (default: taken from ``self.meta``).
        flag : str
            How the caller spells "overwrite" (for the error message), e.g. ``"--force"``.

        Returns
        -------
        str
            ``path``.
        """
        missing = [k for k in _BATCH_ARRAYS if getattr(self, k) is None]
        if missing:
            raise ValueError(f"cannot save a batch without its {', '.join(missing)} curves: a batch file holds all "
                             "four; simulate with the default outputs to save it")
        meta = dict(self.meta)
        meta.update(
            format=BATCH_FORMAT, format_version=BATCH_FORMAT_VERSION, cranelib_version=__version__,
            seed=_jsonable_seed(meta.get("seed") if seed is None else seed),
            sigma=meta.get("sigma") if sigma is None else float(sigma),
            scheme=self.scheme, model=self.model, x=float(self.x), base_params=self.base.to_dict(),
            input_names=list(self.input_names),
        )
        text = json.dumps(meta)
        arrays = {k: np.ascontiguousarray(getattr(self, k), dtype=np.float64) for k in _BATCH_ARRAYS}

        def write(fh):
            np.savez(fh, format=np.array(BATCH_FORMAT), format_version=np.array(BATCH_FORMAT_VERSION),
                     meta=np.array(text), input_names=np.array(self.input_names), **arrays)

        return atomic_write(path, write, overwrite=overwrite, flag=flag)

    @classmethod
    def load(cls, path) -> "BatchResponse":
        """Read a file written by :meth:`save` (also the older ``simulate --out`` files without a format id).

        Raises
        ------
        ValueError
            ``not a cranelib batch file: ...`` for a corrupt, truncated, foreign or pickled file.
        FileNotFoundError
            ``path`` does not exist.
        """
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileNotFoundError(f"batch file {path!r} does not exist")
        try:
            with np.load(path, allow_pickle=False) as z:
                files = set(z.files)
                data = {k: z[k] for k in files}
        except Exception as exc:  # noqa: BLE001 - a foreign file can fail in many ways
            raise _not_batch(path, describe_load_error(exc)) from None
        try:
            return cls._from_arrays(data)
        except (KeyError, TypeError, ValueError) as exc:
            raise _not_batch(path, str(exc).strip("'\"")) from None

    @classmethod
    def _from_arrays(cls, data):
        if "format" in data:
            fmt, ver = str(data["format"]), int(data["format_version"])
            if fmt != BATCH_FORMAT:
                raise ValueError(f"format id {fmt!r}, expected {BATCH_FORMAT!r}")
            if not 1 <= ver <= BATCH_FORMAT_VERSION:
                raise ValueError(f"format version {ver}, this cranelib reads 1..{BATCH_FORMAT_VERSION}")
        elif "meta" not in data:
            raise ValueError("no format id and no meta")
        missing = [k for k in _BATCH_ARRAYS + ("meta",) if k not in data]
        if missing:
            raise ValueError(f"missing arrays {missing}")
        meta = json.loads(str(data["meta"]))
        if not isinstance(meta, dict):
            raise ValueError("meta is not a JSON object")
        base = CraneParams(**meta["base_params"])
        arr = {k: np.asarray(data[k]) for k in _BATCH_ARRAYS}
        for k, a in arr.items():
            if a.dtype.kind != "f":
                raise ValueError(f"array {k} has dtype {a.dtype}, expected float")
        ns, nt = arr["X"].shape[0], arr["t"].shape[0]
        if arr["X"].shape != (ns, len(INPUT_NAMES)) or arr["t"].shape != (nt,):
            raise ValueError(f"X has shape {arr['X'].shape} and t {arr['t'].shape}")
        for k in _BATCH_ARRAYS[2:]:
            if arr[k].shape != (ns, nt):
                raise ValueError(f"{k} has shape {arr[k].shape}, expected {(ns, nt)}")
        _check_choice("scheme", meta["scheme"], SCHEMES)
        _check_choice("model", meta["model"], MODELS)
        names = tuple(str(n) for n in meta.get("input_names", INPUT_NAMES))
        return cls(t=arr["t"], X=arr["X"], x=float(meta["x"]), displacement=arr["displacement"],
                   velocity=arr["velocity"], acceleration=arr["acceleration"], theta=arr["theta"], base=base,
                   scheme=meta["scheme"], model=meta["model"], input_names=names, meta=meta)


def _not_batch(path, reason):
    return ValueError(f"not a cranelib batch file: {path!r} ({reason})")


def _jsonable_seed(seed):
    if seed is None or isinstance(seed, (bool, int, float, str)):
        return seed
    if isinstance(seed, np.integer):
        return int(seed)
    if isinstance(seed, (list, tuple, np.ndarray)):
        return [int(s) for s in seed]
    return repr(seed)
