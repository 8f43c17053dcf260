"""A fitted network surrogate as a small JSON document that a web page evaluates in plain JavaScript.

:func:`browser_model` turns a :class:`~cranelib.surrogate.Surrogate` whose regressor is a feed-forward network
(``"lm-mlp-fast"``, ``"lm-mlp"``, ``"mlp-lbfgs"``) into plain numbers; :func:`browser_json` writes them as
JSON (every float64 by its shortest round-trip representation, ``repr``, so that a browser's
``JSON.parse`` reads back the very same doubles). A page evaluates it in a few lines (the book's
``book/_static/crane-explorer.js``)::

    z   = (x - x_shift) / x_scale                        # the regressor's input map
    z   = act(W_k z + b_k)  for every hidden layer k     # "sigmoid" 1 / (1 + exp(-z)) or "tanh"
    eta = (W_out z + b_out) * y_scale + y_shift          # the p KL coordinates
    curve = mean + sum_i eta_i basis_i                   # Eq. 13, basis_i = sqrt(lambda_i) phi_i

on the time grid ``t`` (``{"start", "step", "n"}`` for a uniform grid: ``t_k = start + k step``, else the
list). The curve equals :meth:`Surrogate.predict` to rounding (about 1e-15 relative). ``inputs`` holds, per
input column, its name, unit and the training range outside which :meth:`Surrogate.predict` warns
(:class:`~cranelib.surrogate.ExtrapolationWarning`). :func:`evaluate` is that evaluation in numpy, from
the document alone (the reference a page is checked against).
"""

from __future__ import annotations

import json

import numpy as np

from .._io import atomic_write

__all__ = ["FORMAT", "VERSION", "browser_model", "browser_json", "evaluate"]

#: ``format`` and ``version`` of the document.
FORMAT, VERSION = "cranelib-surrogate-browser", 1


def _floats(a) -> list:
    a = np.asarray(a, dtype=np.float64)
    if not np.all(np.isfinite(a)):
        raise ValueError("the surrogate holds a non-finite number; it cannot be exported")
    return a.tolist()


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


def browser_model(sur, *, input_units=None, defaults=None, curve_unit=None) -> dict:
    """The surrogate as a JSON-ready dict (see the module docstring for the evaluation).

    Parameters
    ----------
    sur : cranelib.surrogate.Surrogate
        A fitted surrogate whose regressor is a feed-forward network (``"lm-mlp-fast"``, ``"lm-mlp"``,
        ``"mlp-lbfgs"``).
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
        ``unit``, ``min``, ``max``, ``default``), ``network`` (``activation``, ``x_shift``, ``x_scale``,
        ``layers`` as ``[{"W": rows, "b": ...}]``, ``y_scale``, ``y_shift``), ``t``, ``mean`` (nt,) and
        ``basis`` (p rows of nt).

    Raises
    ------
    ValueError
        For a regressor that is not a network, or ``input_units`` / ``defaults`` of the wrong length or
        non-finite ``defaults``.
    """
    parts = sur.regressor.network_parts()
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
    return {
        "format": FORMAT, "version": VERSION, "regressor": sur.regressor.name, "p": int(sur.p), "nt": int(sur.nt),
        "curve_unit": curve_unit, "inputs": inputs,
        "network": {"activation": parts["activation"], "x_shift": _floats(parts["x_shift"]),
                    "x_scale": _floats(parts["x_scale"]),
                    "layers": [{"W": _floats(W), "b": _floats(b)} for W, b in parts["layers"]],
                    "y_scale": _floats(parts["y_scale"]), "y_shift": _floats(parts["y_shift"])},
        "t": _grid(np.asarray(sur.t, dtype=np.float64)),
        "mean": _floats(B[sur.p]),
        "basis": _floats(B[: sur.p]),
    }


def browser_json(sur, path=None, *, overwrite: bool = False, **meta) -> str:
    """:func:`browser_model` as compact JSON text, written atomically to ``path`` when one is given.

    Parameters
    ----------
    sur : cranelib.surrogate.Surrogate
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
        The JSON text (about 22 bytes per number: 0.4 MB for p = 10 and 1501 time steps).
    """
    text = json.dumps(browser_model(sur, **meta), separators=(",", ":"), allow_nan=False, ensure_ascii=False)
    if path is not None:
        atomic_write(path, lambda fh: fh.write(text.encode()), overwrite=overwrite)
    return text


def evaluate(model, X) -> np.ndarray:
    """The curves a page computes from the document ``model`` (a dict from :func:`browser_model`, or its JSON
    text), for inputs ``X``, by the steps of the module docstring and nothing else.

    Parameters
    ----------
    model : dict or str
    X : array_like, shape (n, n_in) or (n_in,)
        Inputs in the units of ``model["inputs"]``.

    Returns
    -------
    ndarray, shape (n, nt) or (nt,)
    """
    m = json.loads(model) if isinstance(model, str) else model
    if m.get("format") != FORMAT or m.get("version") != VERSION:
        raise ValueError(f"model is not a {FORMAT} document of version {VERSION} "
                         f"(format {m.get('format')!r}, version {m.get('version')!r})")
    net = m["network"]
    Xa = np.asarray(X, dtype=np.float64)
    single = Xa.ndim == 1
    Xa = np.atleast_2d(Xa)
    if Xa.shape[1] != len(m["inputs"]) or not np.all(np.isfinite(Xa)):
        raise ValueError(f"X must hold finite rows of {len(m['inputs'])} inputs, got shape {np.shape(X)}")
    z = (Xa - np.array(net["x_shift"])) / np.array(net["x_scale"])
    layers = net["layers"]
    for k, layer in enumerate(layers):
        z = z @ np.array(layer["W"]).T + np.array(layer["b"])
        if k < len(layers) - 1:
            if net["activation"] == "sigmoid":
                e = np.exp(-np.abs(z))
                z = np.where(z >= 0, 1.0 / (1.0 + e), e / (1.0 + e))
            else:
                z = np.tanh(z)
    eta = z * np.array(net["y_scale"]) + np.array(net["y_shift"])
    out = np.array(m["mean"]) + eta @ np.array(m["basis"])
    return out[0] if single else out
