"""A fitted network surrogate, and the solver it imitates, as small JSON documents a web page evaluates in plain
JavaScript.

:func:`browser_model` turns a :class:`~cranelib.surrogate.Surrogate` whose regressor is a feed-forward network
(``"lm-mlp-fast"``, ``"lm-mlp"``, ``"mlp-lbfgs"``), or an :class:`~cranelib.surrogate.Ensemble` of them, into plain
numbers; :func:`browser_json` writes them as JSON (every float64 by its shortest round-trip representation,
``repr``, or by its bytes, so that a browser reads back the very same doubles). A page evaluates it in a few lines
(the book's ``book/_static/crane-explorer.js``), for every network ``m`` of ``networks`` (one for a surrogate, one
per member for an ensemble)::

    z     = (x - x_shift) / x_scale                      # the regressor's input map
    z     = act(W_k z + b_k)  for every hidden layer k   # "sigmoid" 1 / (1 + exp(-z)) or "tanh"
    eta   = (W_out z + b_out) * y_scale + y_shift        # the p KL coordinates
    c_m   = (mean + sum_i eta_i basis_i) * s(x)          # Eq. 13, basis_i = sqrt(lambda_i) phi_i

with ``s(x) = 1`` for ``target = {"name": "curve"}`` and ``s(x) = (m_c + m_p) coefficient / EI`` (the static
midspan deflection, ``coefficient = g L³ / 48``) for ``{"name": "static"}``. One network: the curve is ``c_1``.
An ensemble: the curve is the members' mean and ``band = {"level", "z", "scale"}`` gives the band
``mean ± scale z sd`` with ``sd`` their standard deviation (``ddof = 1``), both accumulated member by member as
:meth:`Ensemble.mean_std <cranelib.surrogate.Ensemble.mean_std>` does (``d = c_m - mean; mean += d / m;
m2 += d (c_m - mean)``, ``sd = sqrt(m2 / (n - 1))``). The time grid ``t`` is ``{"start", "step", "n"}`` for a
uniform grid (``t_k = start + k step``), else the list; ``mean`` and ``basis`` are float64 arrays as
``{"shape", "f64"}``, their bytes (little-endian) in base64 (:func:`unpack`), the network weights plain numbers. The curve equals :meth:`Surrogate.predict` (or
:meth:`Ensemble.predict`) to rounding (about 1e-15 relative). ``inputs`` holds, per input column, its name, unit
and the training range outside which :meth:`Surrogate.predict` warns
(:class:`~cranelib.surrogate.ExtrapolationWarning`). :func:`evaluate` is that evaluation in numpy, from the
document alone (the reference a page is checked against).

:func:`solver_model` describes the crane a page simulates itself: the span, speed, time step, modes, gravity,
initial swing, the Newmark constants and Newton's tolerances of :func:`cranelib.simulate` with
``scheme="implicit"``, from which the page's port of the solver reproduces ``simulate`` (tested to 1e-9).
"""

from __future__ import annotations

import base64
import json

import numpy as np

from .._common.io import atomic_write
from .band import running_mean_std
from ..physics import checks, newmark
from ..physics.simulate import NEWTON_ATOL, NEWTON_MAXIT, NEWTON_RTOL
from ..physics.params import CraneParams

__all__ = ["FORMAT", "VERSION", "SOLVER_FORMAT", "SOLVER_VERSION", "browser_model", "browser_json", "evaluate",
           "unpack", "solver_model"]

#: ``format`` and ``version`` of the surrogate document (version 2: ``networks``, ``target`` and ``band``).
FORMAT, VERSION = "cranelib-surrogate-browser", 2
#: ``format`` and ``version`` of the solver document.
SOLVER_FORMAT, SOLVER_VERSION = "cranelib-solver-browser", 1


def _floats(a) -> list:
    a = np.asarray(a, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError("the surrogate holds a non-finite number; it cannot be exported")
    return a.tolist()


def _packed(a) -> dict:
    """The float64 array ``a`` as ``{"shape", "f64"}``: its bytes, little-endian, in base64 (11 characters per number
    instead of about 22 as decimal text, the very same doubles)."""
    a = np.asarray(a, dtype=np.float64)
    _floats(a)  # refuses a non-finite number
    return {"shape": list(a.shape), "f64": base64.b64encode(a.astype("<f8").tobytes()).decode("ascii")}


def unpack(v) -> np.ndarray:
    """An array of the document: a ``{"shape", "f64"}`` record (:func:`browser_model`'s ``mean`` and ``basis``) or
    a list of numbers."""
    if isinstance(v, dict):
        return np.frombuffer(base64.b64decode(v["f64"]), dtype="<f8").astype(np.float64).reshape(v["shape"])
    return np.asarray(v, dtype=np.float64)


def _grid(t: np.ndarray):
    """``{"start", "step", "n"}`` when ``t`` is exactly ``start + k * step``, else the list of times."""
    n = t.size
    if n >= 2:
        step = (t[-1] - t[0]) / (n - 1)
        if np.array_equal(t, t[0] + step * np.arange(n)):
            return {"start": float(t[0]), "step": float(step), "n": int(n)}
    return _floats(t)


def _names(name, values, n):
    if values is None:
        return [None] * n
    out = list(values)
    if len(out) != n:
        raise ValueError(f"{name} has {len(out)} entries, expected one per input column ({n})")
    return out


def _network(sur) -> dict:
    parts = sur.regressor.network_parts()
    return {"activation": parts["activation"], "x_shift": _floats(parts["x_shift"]),
            "x_scale": _floats(parts["x_scale"]),
            "layers": [{"W": _floats(W), "b": _floats(b)} for W, b in parts["layers"]],
            "y_scale": _floats(parts["y_scale"]), "y_shift": _floats(parts["y_shift"])}


def _members(model):
    """``(members, band)``: the surrogates whose networks the page runs and the band record (None for one).

    An ensemble is recognised by its ``members`` (no import of :mod:`.ensemble`, which imports the surrogate)."""
    if hasattr(model, "members"):
        B = model.members[0].reconstruction_matrix()
        if any(not np.array_equal(m.reconstruction_matrix(), B) or m.target != model.members[0].target
               or not np.array_equal(m.domain, model.members[0].domain) for m in model.members):
            raise ValueError("the ensemble's members do not share one KL basis, target and training box; "
                             "allowed: an ensemble from Ensemble.fit")
        return model.members, {"level": float(model.level), "z": float(model.z), "scale": float(model.scale)}
    return [model], None


def browser_model(model, *, input_units=None, defaults=None, curve_unit=None) -> dict:
    """The surrogate (or ensemble) as a JSON-ready dict (see the module docstring for the evaluation).

    Parameters
    ----------
    model : cranelib.surrogate.Surrogate or cranelib.surrogate.Ensemble
        A fitted surrogate whose regressor is a feed-forward network (``"lm-mlp-fast"``, ``"lm-mlp"``,
        ``"mlp-lbfgs"``), or an ensemble of them (their shared basis is written once).
    input_units : sequence of str, optional
        Unit of each input column (for the crane :data:`cranelib.INPUT_UNITS`); stored for the page.
    defaults : array_like, shape (n_in,), optional
        The inputs a page starts from (for the crane the paper's mean configuration,
        ``cranelib.CraneParams().inputs()``); default the middle of the training range.
    curve_unit : str, optional
        Unit of the curves (for the crane's midspan deflection ``"m"``).

    Returns
    -------
    dict
        ``format``, ``version``, ``regressor``, ``p``, ``nt``, ``curve_unit``, ``inputs`` (per column ``name``,
        ``unit``, ``min``, ``max``, ``default``), ``networks`` (per network ``activation``, ``x_shift``,
        ``x_scale``, ``layers`` as ``[{"W": rows, "b": ...}]``, ``y_scale``, ``y_shift``), ``target``
        (``{"name": "curve"}`` or ``{"name": "static", "coefficient"}`` in m⁴/s²), ``band`` (None, or ``level``,
        ``z``, ``scale`` for an ensemble), ``t``, ``mean`` (nt,) and ``basis`` (p, nt), packed (:func:`unpack`).

    Raises
    ------
    ValueError
        For a regressor that is not a network, or ``input_units`` / ``defaults`` of the wrong length or
        non-finite ``defaults``.
    """
    members, band = _members(model)
    sur = members[0]
    networks = [_network(m) for m in members]
    lo, hi = sur.domain
    n = sur.n_in
    units = _names("input_units", input_units, n)
    if defaults is None:
        start = (lo + hi) / 2
    else:
        start = np.asarray(defaults, dtype=np.float64).reshape(-1)
        if start.size != n or not np.all(np.isfinite(start)):
            raise ValueError(f"defaults must be {n} finite numbers (one per input column), got {defaults!r}")
    B = sur.reconstruction_matrix()  # rows: sqrt(lambda_i) phi_i for i < p, then the mean curve
    inputs = [{"name": sur.input_names[j], "unit": None if units[j] is None else str(units[j]),
               "min": float(lo[j]), "max": float(hi[j]), "default": float(start[j])} for j in range(n)]
    target = {"name": sur.target.name, **{k: float(v) for k, v in sur.target.to_arrays().items()}}
    if target["name"] not in ("curve", "static"):
        raise ValueError(f"target = {target['name']!r} cannot be exported; allowed: 'curve', 'static'")
    return {
        "format": FORMAT, "version": VERSION, "regressor": sur.regressor.name, "p": int(sur.p), "nt": int(sur.nt),
        "curve_unit": curve_unit, "inputs": inputs, "networks": networks, "target": target, "band": band,
        "t": _grid(np.asarray(sur.t, dtype=np.float64)),
        "mean": _packed(B[sur.p]),
        "basis": _packed(B[: sur.p]),
    }


def _dumps(doc) -> str:
    return json.dumps(doc, separators=(",", ":"), allow_nan=False, ensure_ascii=False)


def browser_json(model, path=None, *, overwrite: bool = False, **meta) -> str:
    """:func:`browser_model` as compact JSON text, written atomically to ``path`` when one is given.

    Parameters
    ----------
    model : cranelib.surrogate.Surrogate or cranelib.surrogate.Ensemble
        As for :func:`browser_model`.
    path : str or os.PathLike, optional
        File to write (``.json``); an existing file raises :class:`FileExistsError` unless ``overwrite``.
    overwrite : bool
        Replace an existing ``path``. Default False.
    **meta
        ``input_units``, ``defaults``, ``curve_unit`` of :func:`browser_model`.

    Returns
    -------
    str
        The JSON text (about 11 bytes per number of the basis: 0.18 MB for p = 10 and 1501 time steps, plus 11 kB
        per network).
    """
    text = _dumps(browser_model(model, **meta))
    if path is not None:
        atomic_write(path, lambda fh: fh.write(text.encode()), overwrite=overwrite)
    return text


def _activate(z, activation):
    if activation == "sigmoid":
        e = np.exp(-np.abs(z))
        return np.where(z >= 0, 1.0 / (1.0 + e), e / (1.0 + e))
    return np.tanh(z)


def evaluate(model, X, *, band: bool = False):
    """The curves a page computes from the document ``model`` (a dict from :func:`browser_model`, or its JSON
    text), for inputs ``X``, by the steps of the module docstring and nothing else.

    Parameters
    ----------
    model : dict or str
    X : array_like, shape (n, n_in) or (n_in,)
        Inputs in the units of ``model["inputs"]``.
    band : bool
        Also return the band ``(lo, hi)`` (a document with a ``band``: an ensemble's).

    Returns
    -------
    ndarray, shape (n, nt) or (nt,), or a tuple ``(curve, lo, hi)`` of them
    """
    m = json.loads(model) if isinstance(model, str) else model
    if m.get("format") != FORMAT or m.get("version") != VERSION:
        raise ValueError(f"model is not a {FORMAT} document of version {VERSION} "
                         f"(format {m.get('format')!r}, version {m.get('version')!r})")
    if band and not m.get("band"):
        raise ValueError("band = True is invalid for this document: it has no band (one network); allowed: an "
                         "ensemble's document, or band = False")
    Xa = np.asarray(X, dtype=np.float64)
    single = Xa.ndim == 1
    Xa = np.atleast_2d(Xa)
    if Xa.shape[1] != len(m["inputs"]) or not np.all(np.isfinite(Xa)):
        raise ValueError(f"X must hold finite rows of {len(m['inputs'])} inputs, got shape {np.shape(X)}")
    target = m["target"]
    s = (Xa[:, 2] + Xa[:, 3]) * target["coefficient"] / Xa[:, 0] if target["name"] == "static" else None

    mean_curve, basis = unpack(m["mean"]), unpack(m["basis"])

    def member(net):
        z = (Xa - np.array(net["x_shift"])) / np.array(net["x_scale"])
        layers = net["layers"]
        for i, layer in enumerate(layers):
            z = z @ np.array(layer["W"]).T + np.array(layer["b"])
            if i < len(layers) - 1:
                z = _activate(z, net["activation"])
        eta = z * np.array(net["y_scale"]) + np.array(net["y_shift"])
        c = mean_curve + eta @ basis
        return c if s is None else c * s[:, None]

    if len(m["networks"]) == 1:
        mean = member(m["networks"][0])
        return mean[0] if single else mean
    mean, sd = running_mean_std(member(net) for net in m["networks"])
    if not band:
        return mean[0] if single else mean
    b = m["band"]
    half = b["scale"] * b["z"] * sd
    out = (mean, mean - half, mean + half)
    return tuple(a[0] for a in out) if single else out


def solver_model(base: CraneParams, *, scheme: str = "implicit", model: str = "moving_mass") -> dict:
    """What a page needs to run :func:`cranelib.simulate` itself for any five inputs on the crane ``base``.

    Parameters
    ----------
    base : CraneParams
        Supplies everything but the five inputs: span ``L`` (m), trolley speed ``v`` (m/s, from ``x = 0``),
        ``g`` (m/s²), initial swing ``theta0`` (rad) and ``dtheta0`` (rad/s), time step ``dt`` (s), ``n_modes``.
    scheme : {"implicit"}
        The consistent implicit Newmark scheme with Newton iterations (the only one the page runs).
    model : {"moving_mass"}
        The coupled trolley–payload–girder model (the only one the page runs).

    Returns
    -------
    dict
        ``format``, ``version``, ``scheme``, ``model``, ``L``, ``v``, ``x0`` (trolley start, m), ``g``, ``theta0``,
        ``dtheta0``, ``dt``, ``n_steps``, ``n_modes``, ``x`` (output position, midspan, m), ``beta``, ``gamma``
        (Newmark), ``newton`` (``rtol``, ``atol``, ``maxit``), and the checks of ``simulate``:
        ``deflection_limit`` (static deflections), ``min_steps_per_period``, ``warn_steps_per_period``,
        ``max_deflection_per_span``, ``max_swing_angle`` (rad).

    Raises
    ------
    ValueError
        For a ``base`` that is not a CraneParams, or another scheme or model.
    """
    if not isinstance(base, CraneParams):
        raise ValueError(f"base = {base!r} is invalid; allowed: a CraneParams")
    if scheme != "implicit":
        raise ValueError(f"scheme = {scheme!r} is invalid for the page's solver; allowed: 'implicit'")
    if model != "moving_mass":
        raise ValueError(f"model = {model!r} is invalid for the page's solver; allowed: 'moving_mass'")
    p = base
    return {"format": SOLVER_FORMAT, "version": SOLVER_VERSION, "scheme": scheme, "model": model,
            "L": float(p.L), "v": float(p.v), "x0": 0.0, "g": float(p.g), "theta0": float(p.theta0),
            "dtheta0": float(p.dtheta0), "dt": float(p.dt), "n_steps": int(p.n_steps), "n_modes": int(p.n_modes),
            "x": float(p.L / 2), "beta": float(newmark.BETA), "gamma": float(newmark.GAMMA),
            "newton": {"rtol": float(NEWTON_RTOL), "atol": float(NEWTON_ATOL), "maxit": int(NEWTON_MAXIT)},
            "deflection_limit": float(newmark.DEFLECTION_LIMIT),
            "min_steps_per_period": float(checks.MIN_STEPS_PER_PERIOD),
            "warn_steps_per_period": float(checks.WARN_STEPS_PER_PERIOD),
            "max_deflection_per_span": float(checks.MAX_DEFLECTION_PER_SPAN),
            "max_swing_angle": float(checks.MAX_SWING_ANGLE)}
