"""Helpers for the book's chapters: parameter checking, glue, figures, shared artifacts, timing.

Every chapter notebook follows the same pattern::

    # cell 1 (tag remove-cell)
    from cranelib import bookutils as bu
    bu.start(globals())

    # cell 2 (tag parameters): plain assignments, then one line recording them
    n_samples = 1000
    seed = 2023
    bu.declare(globals())

    # papermill injects its "injected-parameters" cell here

    # cell 3 (tag remove-input)
    bu.check(globals())

:func:`check` stops the chapter with a short :class:`ParameterError` when a parameter was injected
that the chapter does not declare ("unknown parameter 'n_sample'; did you mean 'n_samples'? this
chapter accepts: ...") or when a value breaks its :data:`SPECS` entry (type, range, choices). The
book builder (``book/build.py``) uses the same :data:`SPECS` to reject bad profile/``PARAMS`` values
before it executes anything.

Numbers that appear in the prose are glued with :func:`glue` (numpy scalars are turned into Python
numbers, so that myst-nb's ``{glue:text}`key:.3g``` formatting works), figures with
:func:`glue_figure` (a PNG, placed by a ``{glue:figure}`` directive with its caption).
"""

from __future__ import annotations

import difflib
import hashlib
import io
import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .reproduce import heldout_split, results_from_pipeline  # noqa: F401  (used by the chapters)

__all__ = [
    "SPECS", "Spec", "ParameterError", "start", "declare", "check", "validate", "glue", "glue_figure",
    "glue_text", "markdown", "table", "Stopwatch", "monte_carlo", "artifact_path", "read_json",
    "write_json", "fmt_sci", "fmt_time",
]


# ----------------------------------------------------------------------------- parameter specs
class ParameterError(ValueError):
    """A chapter parameter is unknown or has a bad value (the message names it and what is allowed)."""


@dataclass(frozen=True)
class Spec:
    """What a chapter parameter may hold.

    ``kind`` is one of ``int, float, str, bool, path, ints, floats`` (the last two are lists);
    ``lo``/``hi`` bound numbers (and every list element), ``lo_open`` makes ``lo`` exclusive;
    ``choices`` restricts a ``str``; ``min_len`` the length of a list.
    """

    kind: str
    doc: str
    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    choices: tuple = ()
    min_len: int = 1

    def describe(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        what = {"int": "an integer", "float": "a number", "str": "a string", "bool": "true or false",
                "path": "a file or folder path (a string; empty for none)", "ints": "a list of integers",
                "floats": "a list of numbers"}[self.kind]
        rng = []
        if self.lo is not None:
            rng.append(f"{'>' if self.lo_open else '>='} {self.lo:g}")
        if self.hi is not None:
            rng.append(f"<= {self.hi:g}")
        if rng:
            what += (" (each " if self.kind in ("ints", "floats") else " ") + " and ".join(rng)
            what += ")" if self.kind in ("ints", "floats") else ""
        return what


def _S(kind, doc, lo=None, hi=None, **kw):
    return Spec(kind, doc, lo, hi, **kw)


#: Every parameter any chapter may declare. A chapter's parameters cell must only use names from here.
SPECS: dict[str, Spec] = {
    # the Monte Carlo (chapters 2-6, 9)
    "n_samples": _S("int", "number of random crane configurations (paper: 1000)", 20, 100_000),
    "seed": _S("int", "seed of the input sampling (numpy default_rng)", 0, 2**32 - 1),
    "dt": _S("float", "Newmark time step, s (paper: 0.01); must divide L/v = 15 s", 0, 0.05, lo_open=True),
    "n_modes": _S("int", "number of girder modes N (paper: 10)", 1, 60),
    "scheme": _S("str", "time integration scheme", choices=("implicit", "paper")),
    "sigma": _S("float", "relative standard deviation of the random inputs (paper: 0.1)", 0, 0.3, lo_open=True),
    # chapter 1
    "n_modes_derivation": _S("int", "modes N of the symbolic derivation shown", 1, 3),
    # chapter 3
    "tolerances": _S("floats", "Err(p) tolerances whose truncation orders are reported", 0, 0.5, lo_open=True),
    "n_cov_points": _S("int", "number of sample sizes Ns at which Cov(Ns) is evaluated", 2, 500),
    "p_max_plot": _S("int", "largest truncation order shown in Fig. 4b", 2, 200),
    # chapters 4-6
    "p": _S("int", "truncation order of the KL expansion (paper: 10)", 1, 100),
    "n_show": _S("int", "configurations shown in Figs. 6 and 8", 1, 10),
    "n_eigen_shown": _S("int", "eigenfunctions shown in Fig. 5", 1, 10),
    "n_holdout": _S("int", "configurations kept out of training for the R² check (paper: 50)", 2, 10_000),
    "hidden": _S("ints", "neurons of each hidden layer (paper: 10, 10, 10, 10)", 1, 1000),
    "activation": _S("str", "hidden-layer activation", choices=("sigmoid", "tanh")),
    "trainer": _S("str", "training algorithm", choices=("lm", "adam")),
    "max_epochs": _S("int", "maximum number of training epochs", 1, 100_000),
    "restarts": _S("int", "independent trainings (new division and initial weights); the best validation is kept", 1, 50),
    "train_seed": _S("int", "seed of the network initialisation and data split", 0, 2**32 - 1),
    "surrogate_path": _S("path", "where chapter 5 saves the trained surrogate and chapter 6 reads it"),
    # chapter 7
    "dt_values": _S("floats", "time steps of the dt-convergence study, s", 0, 0.05, lo_open=True),
    "dt_reference": _S("float", "time step of the reference solution of the dt study, s", 0, 0.01, lo_open=True),
    "mode_values": _S("ints", "mode counts of the mode-convergence study", 1, 100),
    "n_modes_reference": _S("int", "mode count of the reference of the mode study", 2, 200),
    "dt_modes": _S("float", "time step of the mode-convergence study, s", 0, 0.01, lo_open=True),
    "dt_fryba": _S("float", "time step of the moving-force check, s", 0, 0.01, lo_open=True),
    "v_fryba": _S("float", "trolley speed of the moving-force check, m/s", 0, 10, lo_open=True),
    "v_static": _S("float", "trolley speed of the quasi-static check, m/s", 0, 0.1, lo_open=True),
    "dt_static": _S("float", "time step of the quasi-static check, s", 0, 0.1, lo_open=True),
    "dt_energy": _S("float", "time step of the energy check, s", 0, 0.01, lo_open=True),
    # chapter 8
    "results_path": _S("path", "reproduce() results JSON (computed and saved there when absent)"),
    "reproduce_profile": _S("str", "profile passed to cranelib.reproduce when results_path is absent",
                            choices=("paper", "quick")),
    # everywhere
    "artifacts_dir": _S("path", "folder where chapters share results (empty: share nothing)"),
    "profile": _S("str", "name of the build profile (informational)"),
}


def _closest(name, names):
    m = difflib.get_close_matches(name, list(names), n=1, cutoff=0.6)
    return f" (did you mean {m[0]!r}?)" if m else ""


def validate(name: str, value, spec: Spec | None = None):
    """Check ``value`` against the spec of ``name``; return it normalised (ints for integral floats...).

    Raises :class:`ParameterError` with a one-line message.
    """
    spec = SPECS.get(name) if spec is None else spec
    if spec is None:
        raise ParameterError(f"unknown parameter {name!r}{_closest(name, SPECS)}")

    def bad(why):
        return ParameterError(f"parameter {name} = {value!r} is invalid: {why}; allowed: {spec.describe()}")

    def number(x, integer):
        if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
            raise bad(f"{type(x).__name__} is not a number")
        x = float(x)
        if not math.isfinite(x):
            raise bad("not finite")
        if integer:
            if not x.is_integer():
                raise bad("not an integer")
            x = int(x)
        if spec.lo is not None and (x <= spec.lo if spec.lo_open else x < spec.lo):
            raise bad("out of range")
        if spec.hi is not None and x > spec.hi:
            raise bad("out of range")
        return x

    k = spec.kind
    if k in ("int", "float"):
        return number(value, k == "int")
    if k in ("ints", "floats"):
        if isinstance(value, (str, bytes)) or not hasattr(value, "__iter__"):
            raise bad("not a list")
        out = [number(x, k == "ints") for x in value]
        if len(out) < spec.min_len:
            raise bad(f"fewer than {spec.min_len} entries")
        return out
    if k == "bool":
        if not isinstance(value, (bool, np.bool_)):
            raise bad("not true/false")
        return bool(value)
    if k in ("str", "path"):
        if not isinstance(value, str):
            raise bad(f"{type(value).__name__} is not a string")
        if spec.choices and value not in spec.choices:
            raise bad("not an allowed choice")
        return value
    raise AssertionError(f"unknown spec kind {k!r}")


# ----------------------------------------------------------------------------- the three cells
_STATE = "_bookutils_state"
_PATHS = ("artifacts_dir", "surrogate_path", "results_path", "profile")  # shown briefly in the summary


def start(ns: dict) -> None:
    """Snapshot the notebook's globals (call in the cell before the parameters cell)."""
    ns[_STATE] = {"before": {k: id(v) for k, v in ns.items()}, "declared": None}


def declare(ns: dict) -> None:
    """Record the names assigned since :func:`start` as this chapter's parameters (last line of the
    parameters cell)."""
    st = ns.get(_STATE)
    if st is None:
        raise RuntimeError("bookutils.start(globals()) must run before bookutils.declare(globals())")
    st["declared"] = {k: ns[k] for k in ns if k not in st["before"] and not k.startswith("_")}
    undeclared_spec = sorted(set(st["declared"]) - set(SPECS))
    if undeclared_spec:
        raise RuntimeError(f"chapter parameter(s) without an entry in cranelib.bookutils.SPECS: {undeclared_spec}")


def check(ns: dict, show: bool = True) -> dict:
    """Reject unknown or invalid injected parameters; return ``{name: value}`` of the chapter's parameters.

    Unknown: a name injected after :func:`declare` that the parameters cell did not assign (or one that
    rebinds a name that existed before, e.g. a module). Values are checked against :data:`SPECS` and
    written back normalised. With ``show`` a one-line Markdown summary of the values is displayed.
    """
    st = ns.get(_STATE)
    if st is None or st["declared"] is None:
        raise RuntimeError("the parameters cell must end with bookutils.declare(globals())")
    declared = st["declared"]
    accepted = ", ".join(sorted(declared))
    unknown = []
    for k, v in ns.items():
        if k.startswith("_") or k in declared or k == _STATE:
            continue
        if k not in st["before"] or st["before"][k] != id(v):
            unknown.append(k)
    if unknown:
        k = sorted(unknown)[0]
        more = f" (and {len(unknown) - 1} more: {sorted(unknown)[1:]})" if len(unknown) > 1 else ""
        raise ParameterError(f"unknown parameter {k!r}{_closest(k, declared)}{more}; this chapter accepts: {accepted}") from None
    values = {}
    for k in declared:
        try:
            values[k] = validate(k, ns[k])
        except ParameterError as exc:
            raise ParameterError(str(exc)) from None
        ns[k] = values[k]
    changed = {k: v for k, v in values.items() if v != declared[k]}
    if show:
        from IPython.display import Markdown, display

        shown = [k for k in declared if k not in _PATHS]
        parts = [f"`{k} = {values[k]!r}`" + (" (set by the build)" if k in changed else "") for k in shown]
        paths = [k for k in declared if k in _PATHS and values[k] and k != "profile"]
        tail = f"; files passed by the build: {', '.join(f'`{k}`' for k in paths)}" if paths else ""
        display(Markdown("**Parameters of this run:** " + ", ".join(parts) + tail))
    return values


def check_crane(**kw):
    """Build the chapter's base :class:`~cranelib.CraneParams`; a bad value becomes a :class:`ParameterError`."""
    from .params import CraneParams

    try:
        return CraneParams(**kw)
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"invalid crane parameters: {exc}") from None


# ----------------------------------------------------------------------------- glue and display
def _plain(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    return value


def glue(name: str, value, display: bool = False):
    """``myst_nb.glue`` with numpy scalars made plain Python numbers (so ``{glue:text}`name:.3f``` works)."""
    from myst_nb import glue as _glue

    _glue(name, _plain(value), display=display)


def glue_text(name: str, text: str):
    """Glue a preformatted string; ``{glue:text}`name``` pastes it verbatim."""
    from myst_nb import glue as _glue

    _glue(name, str(text), display=False)


def figure_png(fig, dpi: int = 110) -> bytes:
    """PNG bytes of a matplotlib Figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def glue_figure(name: str, fig, dpi: int = 110):
    """Glue a Figure as a PNG image; place it with ``{glue:figure} name`` and a caption."""
    from IPython.display import Image
    from myst_nb import glue as _glue

    _glue(name, Image(data=figure_png(fig, dpi), format="png"), display=False)


def markdown(text: str):
    """Display Markdown (rendered by myst-nb as MyST, so math and tables work)."""
    from IPython.display import Markdown, display

    display(Markdown(text))


def table(header, rows, align=None) -> str:
    """A Markdown (pipe) table from a header and rows of cells (already formatted strings)."""
    def cell(x):
        return str(x).replace("|", "\\|").replace("\n", " ")

    align = align or ["l"] * len(header)
    sep = {"l": ":--", "r": "--:", "c": ":-:"}
    lines = ["| " + " | ".join(cell(h) for h in header) + " |",
             "|" + "|".join(sep[a] for a in align) + "|"]
    lines += ["| " + " | ".join(cell(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def fmt_sci(x: float, digits: int = 2) -> str:
    """``1.23 × 10⁻⁴`` style (Unicode superscripts), plain decimal between 0.01 and 1e4."""
    x = float(x)
    if x == 0 or not math.isfinite(x):
        return f"{x:g}"
    if 1e-2 <= abs(x) < 1e4:
        return f"{x:.{digits + 1}g}"
    e = int(math.floor(math.log10(abs(x))))
    m = x / 10**e
    sup = str(e).translate(str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹"))
    return f"{m:.{digits}f} × 10{sup}"


def fmt_time(seconds: float) -> str:
    """A duration in s or ms with 2–3 significant digits."""
    s = float(seconds)
    if s < 1:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


class Stopwatch:
    """``with Stopwatch() as sw: ...``; then ``sw.seconds`` (wall clock, ``time.perf_counter``)."""

    def __enter__(self):
        self._t0 = time.perf_counter()
        self.seconds = float("nan")
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self._t0
        return False


# ----------------------------------------------------------------------------- artifacts
def artifact_path(artifacts_dir: str, name: str) -> Path | None:
    """``artifacts_dir/name`` (folder created), or ``None`` when ``artifacts_dir`` is empty."""
    if not artifacts_dir:
        return None
    d = Path(artifacts_dir)
    d.mkdir(parents=True, exist_ok=True)
    return d / name


def write_json(path, data) -> None:
    """Write JSON atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2, default=_plain))
    os.replace(tmp, path)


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


def monte_carlo(n_samples: int, seed: int, base, *, scheme: str = "implicit", sigma: float = 0.1,
                artifacts_dir: str = "", progress: bool = True, model: str = "moving_mass", force: bool = False):
    """The Monte Carlo of the paper: ``sample_inputs(n_samples, seed)`` simulated with ``simulate_batch``.

    With an ``artifacts_dir`` the batch is cached there (``mc-<hash>.npz``, keyed by every argument
    that changes the numbers), so chapters of one build share one data set; a chapter run on its own
    simply recomputes it; ``force`` recomputes (and re-saves) even when the cache exists. Returns ``(BatchResponse, seconds, loaded)``; ``seconds`` is the wall time
    of the simulation (0 when loaded from the cache).
    """
    from .sampling import sample_inputs
    from .simulate import BatchResponse, simulate_batch

    key = dict(n_samples=int(n_samples), seed=int(seed), scheme=scheme, sigma=float(sigma), model=model,
               base=base.to_dict())
    digest = hashlib.sha1(json.dumps(key, sort_keys=True).encode()).hexdigest()[:12]
    path = artifact_path(artifacts_dir, f"mc-{digest}.npz")
    if path is not None and path.is_file() and not force:
        with np.load(path) as z:
            R = BatchResponse(t=z["t"], X=z["X"], x=float(z["x"]), displacement=z["displacement"],
                              velocity=z["velocity"], acceleration=z["acceleration"], theta=z["theta"],
                              base=base, scheme=scheme, model=model)
        return R, 0.0, True
    X = sample_inputs(int(n_samples), seed=int(seed), mean=base, sigma=float(sigma))
    with Stopwatch() as sw:
        R = simulate_batch(X, base=base, scheme=scheme, model=model, progress=progress)
    if path is not None:
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp.npz")
        np.savez(tmp, t=R.t, X=R.X, x=R.x, displacement=R.displacement, velocity=R.velocity,
                 acceleration=R.acceleration, theta=R.theta)
        os.replace(tmp, path)
    return R, sw.seconds, False


# ----------------------------------------------------------------------------- chapter 1: errata
def _symbolic_equations(n_modes: int):
    """The derived Lagrange residuals with plain symbols for the coordinates and their rates."""
    from .derivation import derive

    return derive(n_modes).plain()


def errata_check(n_modes: int = 2, seed: int = 0, params=None):
    """Compare the paper's printed Eqs. (4), (5) with the equations derived from its own energies.

    Every block of ``M, C, K, P`` is extracted from the sympy derivation (:mod:`cranelib.derivation`)
    and evaluated at a random state (large swing angle, accelerating trolley, so that no term
    vanishes); the printed and the derived formulas are evaluated at the same state. Returns a list of
    dicts ``{"term", "printed", "derived", "err_printed", "err_derived", "note"}`` where ``err_*`` is
    the relative difference ``||formula - derivation|| / ||derivation||`` of the block, and a dict
    with the state used.
    """
    import sympy as sp

    from .params import CraneParams

    p = CraneParams(n_modes=n_modes) if params is None else params.replace(n_modes=n_modes)
    E, S = _symbolic_equations(n_modes)
    N = n_modes
    rng = np.random.default_rng(seed)
    state = {"theta": 0.4, "dtheta": 0.7, "ddtheta": -0.3, "x_c": 2.2, "dx_c": 0.4, "ddx_c": 0.25}
    qv, dqv, ddqv = (rng.normal(0, 1e-3, N) for _ in range(3))
    vals = {S[k]: getattr(p, k) for k in ("EI", "m_b", "m_c", "m_p", "l", "L", "g")}
    vals.update({S[k]: v for k, v in state.items()})
    vals.update({s: v for s, v in zip(S["q"], qv)})
    vals.update({s: v for s, v in zip(S["dq"], dqv)})
    vals.update({s: v for s, v in zip(S["ddq"], ddqv)})
    u_rates = [S["dtheta"], *S["dq"]]
    u_acc = [S["ddtheta"], *S["ddq"]]
    zero_motion = {s: 0 for s in u_rates + u_acc}

    def ev(expr, extra=None):
        v = dict(vals)
        if extra:
            v.update(extra)
        return float(sp.N(sp.sympify(expr).subs(v)))

    Mv = np.array([[ev(sp.diff(e, a)) for a in u_acc] for e in E])
    Cv = np.array([[ev(sp.diff(e, r)) for r in S["dq"]] for e in E])  # columns q'_j (linear terms)
    centripetal = np.array([ev(e - e.subs(S["dtheta"], 0), {s: 0 for s in u_acc}) for e in E[1:]])
    Kq = np.array([[ev(sp.diff(e, qj), zero_motion) for qj in S["q"]] for e in E])
    Kq_static = np.array([[ev(sp.diff(e, qj), {**zero_motion, S["dx_c"]: 0, S["ddx_c"]: 0})
                           for qj in S["q"]] for e in E[1:]])
    base = {**zero_motion, **{s: 0 for s in S["q"]}}
    Ktt_theta = ev(E[0], {**base, S["ddx_c"]: 0})  # K_theta_theta * theta (trolley acceleration off)
    P_num = -np.array([ev(e, base) for e in E])
    P_num[0] += Ktt_theta  # the rest of the theta equation at q = 0 is the load

    from .model import mode_tables

    th, dth, x, xd, xdd = (state[k] for k in ("theta", "dtheta", "x_c", "dx_c", "ddx_c"))
    ph, dph, ddph = (a[0] for a in mode_tables([x], p.L, N))
    s, c = math.sin(th), math.cos(th)
    mcp, mp, l, g = p.m_c + p.m_p, p.m_p, p.l, p.g
    i = np.arange(1, N + 1)
    k4 = p.EI * math.pi**4 * i**4 / (2 * p.L**3)
    k3 = p.EI * math.pi**4 * i**3 / (2 * p.L**3)

    def rel(a, b):
        a, b = np.asarray(a, float), np.asarray(b, float)
        return float(np.linalg.norm(a - b) / np.linalg.norm(b))

    rows = []

    def row(term, printed, derived, fp, fd, truth, note=""):
        rows.append(dict(term=term, printed=printed, derived=derived, err_printed=rel(fp, truth),
                         err_derived=rel(fd, truth), note=note))

    row(r"$M_{\theta\theta}$", r"$m_p l^2$", r"$m_p l^2$", mp * l * l, mp * l * l, Mv[0, 0])
    row(r"$M_{\theta q}$", r"$-2m_p l\sin\theta\,\phi_i$", r"$-m_p l\sin\theta\,\phi_i$",
        -2 * mp * l * s * ph, -mp * l * s * ph, Mv[0, 1:], "factor 2")
    row(r"$M_{qq}$", r"$\frac{m_bL}{2}I + 2(m_p+m_c)\,\mathrm{diag}(\phi)[\phi]$",
        r"$\frac{m_bL}{2}I + (m_c+m_p)\,\phi\phi^T$",
        0.5 * p.m_b * p.L * np.eye(N) + 2 * mcp * np.outer(ph, ph),
        0.5 * p.m_b * p.L * np.eye(N) + mcp * np.outer(ph, ph), Mv[1:, 1:], "factor 2 on the trolley/payload mass")
    row(r"$K_{\theta\theta}$", r"$m_p g l \sin\theta/\theta$", r"$m_p g l \sin\theta/\theta$",
        mp * g * l * s / th, mp * g * l * s / th, Ktt_theta / th)
    row(r"$K_{\theta q}$", r"$-2m_p l\sin\theta(\ddot x_c\phi'_i+\dot x_c^2\phi''_i)$",
        r"$-m_p l\sin\theta(\ddot x_c\phi'_j+\dot x_c^2\phi''_j)$",
        -2 * mp * l * s * (xdd * dph + xd**2 * ddph), -mp * l * s * (xdd * dph + xd**2 * ddph), Kq[0], "factor 2")
    row(r"$K_{qq}$ stiffness", r"$\mathrm{diag}\left[\frac{EI\pi^4 i^3}{2L^3}\right]$",
        r"$\mathrm{diag}\left[\frac{EI\pi^4 i^4}{2L^3}\right]$", np.diag(k3), np.diag(k4), Kq_static,
        "exponent 3 for 4 (Eq. 3 has $i^4$)")
    coupling_truth = Kq[1:] - np.diag(k4)
    row(r"$K_{qq}$ coupling", r"$2(m_p+m_c)\,\mathrm{diag}(\phi)(\ddot x_c[\phi']+\dot x_c^2[\phi''])$",
        r"$(m_c+m_p)\,\phi(\dot x_c^2\phi''+\ddot x_c\phi')^T$",
        2 * mcp * np.outer(ph, xdd * dph + xd**2 * ddph), mcp * np.outer(ph, xd**2 * ddph + xdd * dph),
        coupling_truth, "factor 2")
    row(r"$C_{\theta q}$", r"$-2m_p l\,x_c\cos\theta\,\phi'_i$", r"$-2m_p l\,\dot x_c\sin\theta\,\phi'_j$",
        -2 * mp * l * x * c * dph, -2 * mp * l * xd * s * dph, Cv[0], r"$x_c$ for $\dot x_c$, cos for sin")
    row(r"$C_{q\theta}\,\dot\theta$", r"$-2m_p l\,x_c\sin\theta\,\phi'_i\,\dot\theta$",
        r"$-m_p l\,\dot\theta^2\cos\theta\,\phi_i$", -2 * mp * l * x * s * dph * dth,
        -mp * l * dth * c * ph * dth, centripetal, r"centripetal force, nonlinear in $\dot\theta$")
    row(r"$C_{qq}$", r"$2(m_p+m_c)\dot x_c\,\mathrm{diag}(\phi)[\phi']$", r"$2(m_c+m_p)\dot x_c\,\phi\phi'^T$",
        2 * mcp * xd * np.outer(ph, dph), 2 * mcp * xd * np.outer(ph, dph), Cv[1:], "same (notation)")
    row(r"$P_\theta$", r"$-m_p\ddot x_c l\cos\theta$", r"$-m_p\ddot x_c l\cos\theta$",
        -mp * xdd * l * c, -mp * xdd * l * c, P_num[0], "0 at constant speed")
    row(r"$P_q$", r"$(m_p+m_c)[\phi_i]$", r"$(m_c+m_p)\,g\,\phi_i$", mcp * ph, mcp * g * ph, P_num[1:], "$g$ missing")
    return rows, dict(state, q=qv.tolist())


def eq4_order_check(params=None, seed: int = 0):
    """Residual of the derivation against ``M u'' + C u' + K u - P`` (our order) and ``M u'' + K u' + C u - P``
    (the paper's Eq. 4), with the derived matrices of :func:`cranelib.model.system_matrices`.

    Returns ``(err_ours, err_printed)``: relative residuals ``||R_formula - R_derivation|| / ||R_derivation||``.
    """
    from .derivation import derive
    from .model import system_matrices
    from .params import CraneParams

    p = CraneParams(n_modes=3) if params is None else params
    N = p.n_modes
    rng = np.random.default_rng(seed)
    th, dth, ddth, x, xd, xdd = 0.4, 0.7, -0.3, 2.2, 0.4, 0.25
    q, dq, ddq = (rng.normal(0, 1e-3, N) for _ in range(3))
    R = derive(N).lambdify()(th, q, dth, dq, ddth, ddq, x, xd, xdd, p.EI, p.m_b, p.m_c, p.m_p, p.l, p.L, p.g)
    M, C, K, P = system_matrices(p, th, dth, x, xd, xdd)
    u, du, ddu = np.r_[th, q], np.r_[dth, dq], np.r_[ddth, ddq]
    ours = M @ ddu + C @ du + K @ u - P
    printed = M @ ddu + K @ du + C @ u - P
    n = np.linalg.norm(R)
    return float(np.linalg.norm(ours - R) / n), float(np.linalg.norm(printed - R) / n)


def newmark_constants_check(dt: float = 0.01, beta: float = 0.25, gamma: float = 0.5):
    """Eq. (8): the printed ``a1, a5`` against the values the Newmark update itself implies.

    From ``u''_{n+1} = a0 (u_{n+1} - u_n) - a2 u'_n - a3 u''_n`` and ``u'_{n+1} = u'_n + a6 u''_n +
    a7 u''_{n+1}`` it follows that ``u'_{n+1} = a1 (u_{n+1} - u_n) - a4 u'_n - a5 u''_n`` with
    ``a1 = a7 a0``, ``a4 = a7 a2 - 1`` and ``a5 = a7 a3 - a6``. Returns rows
    ``{"name", "printed", "consistent", "ours"}`` (``ours`` from :func:`cranelib.newmark.newmark_constants`).
    """
    from .newmark import newmark_constants

    a = newmark_constants(dt, beta, gamma)
    a0, a2, a3, a6, a7 = 1 / (beta * dt**2), 1 / (beta * dt), 1 / (2 * beta) - 1, dt * (1 - gamma), gamma * dt
    return [
        dict(name="a1", printed_formula=r"$\gamma/(\beta\Delta t^2)$", formula=r"$\gamma/(\beta\Delta t)$",
             printed=gamma / (beta * dt**2), consistent=a7 * a0, ours=float(a[1])),
        dict(name="a4", printed_formula=r"$\gamma/\beta-1$", formula=r"$\gamma/\beta-1$",
             printed=gamma / beta - 1, consistent=a7 * a2 - 1, ours=float(a[4])),
        dict(name="a5", printed_formula=r"$\frac{\Delta t}{2}(\gamma/\beta-1)$",
             formula=r"$\frac{\Delta t}{2}(\gamma/\beta-2)$", printed=dt / 2 * (gamma / beta - 1),
             consistent=a7 * a3 - a6, ours=float(a[5])),
    ]


# ----------------------------------------------------------------------------- the paper's numbers
#: Quantitative statements of Trinh (2023), quoted (glued) by the chapters next to ours.
PAPER = {
    "n_samples": 1000, "sigma": 0.1, "dt": 0.01, "n_steps": 1500, "p": 10,
    "p_tol": {1e-3: 10, 1e-4: 12, 1e-5: 15}, "hidden": (10, 10, 10, 10), "n_network": 950,
    "n_train": 760, "n_val": 95, "n_test": 95, "n_holdout": 50, "n_points": 75050, "best_epoch": 130,
    "mse_max": 1e-4, "r2": 0.9997, "t_sim": 800.0, "t_train": 160.0, "t_pred": 0.3, "v": 0.4,
}


def glue_paper(prefix: str = "paper_") -> None:
    """Glue the scalar entries of :data:`PAPER` as ``paper_<name>`` (and ``paper_p_1e-3`` ...)."""
    for k, v in PAPER.items():
        if isinstance(v, dict):
            for tol, pv in v.items():
                glue(f"{prefix}{k}_{tol:.0e}", pv)
        elif isinstance(v, tuple):
            glue_text(f"{prefix}{k}", "–".join(str(x) for x in v))
        else:
            glue(f"{prefix}{k}", v)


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


def crane_table(p) -> str:
    """The model parameters of ``p`` as a Markdown table (value, unit, meaning)."""
    rows = [
        ("$EI$", f"{p.EI:.4g}", "N·m²", "bending stiffness of the girder (random input)"),
        ("$m_b$", f"{p.m_b:.4g}", "kg/m", "distributed mass of the girder (random input)"),
        ("$m_c$", f"{p.m_c:.4g}", "kg", "trolley mass (random input; the paper prints kg/m)"),
        ("$m_p$", f"{p.m_p:.4g}", "kg", "payload mass (random input; the paper prints kg/m)"),
        ("$l$", f"{p.l:.4g}", "m", "rope length (random input)"),
        ("$L$", f"{p.L:.4g}", "m", "span of the girder"),
        ("$v$", f"{p.v:.4g}", "m/s", "trolley speed, from $x_c=0$ to $L$"),
        ("$g$", f"{p.g:.4g}", "m/s²", "gravity"),
        (r"$\theta(0)$", f"{p.theta0:.4g}", "rad", r"initial swing angle, $\dot\theta(0)=0$, $q(0)=\dot q(0)=0$"),
        (r"$\Delta t$", f"{p.dt:.4g}", "s", f"time step ({p.n_steps} steps over $L/v$ = {p.t_end:.4g} s)"),
        ("$N$", f"{p.n_modes}", "", "number of sine modes of the girder"),
    ]
    return table(["symbol", "value", "unit", "meaning"], rows, ["l", "r", "l", "l"])


def derivation_latex(d, expr) -> str:
    """LaTeX of an expression of a :class:`~cranelib.derivation.Derivation` with dotted plain symbols
    (``\\ddot{q}_1`` instead of ``Derivative(q1(t), (t, 2))``)."""
    import sympy as sp

    t = d.t
    names = [r"\theta"] + [f"q_{{{i}}}" for i in range(1, d.n_modes + 1)] + ["x_c"]
    subs = {}
    for c, name in zip(list(d.coords) + [d.x_c], names):
        subs[c.diff(t, 2)] = sp.Symbol(r"\ddot{%s}" % name)
        subs[c.diff(t)] = sp.Symbol(r"\dot{%s}" % name)
    expr = expr.subs(subs)
    expr = expr.subs({c: sp.Symbol(name) for c, name in zip(list(d.coords) + [d.x_c], names)})
    return sp.latex(expr)


# ----------------------------------------------------------------------------- chapters 3-6
def truncation_orders(kl, tolerances) -> list:
    """``kl.truncation_order(tol)`` for each tolerance, or ``None`` where the tolerance is unreachable."""
    out = []
    for tol in tolerances:
        try:
            out.append(kl.truncation_order(tol))
        except ValueError:
            out.append(None)
    return out


def pipeline(*, n_samples, seed, dt, n_modes, scheme, p, hidden, activation, max_epochs, n_holdout, restarts=1,
             progress=True):
    """:func:`cranelib.reproduce.run_pipeline` with the chapter parameters (simulate, KL, train, hold out)."""
    from .reproduce import run_pipeline

    return run_pipeline("paper", seed=int(seed), progress=progress, n_samples=int(n_samples),
                        n_heldout=int(n_holdout), p=int(p), hidden=tuple(int(h) for h in hidden),
                        activation=activation, epochs=int(max_epochs), restarts=int(restarts),
                        n_modes=int(n_modes), dt=float(dt), scheme=scheme)


def surrogate_key(**settings) -> dict:
    """The settings that identify a trained surrogate (stored beside it as ``<path>.json``)."""
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in sorted(settings.items())}


def save_surrogate(sur, path, key: dict, timings: dict) -> None:
    """Save ``sur`` to ``path`` (overwriting) and its settings/timings to ``path + '.json'``."""
    if not path:
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    sur.save(path, overwrite=True)
    write_json(str(path) + ".json", {"key": key, "timings": timings})


def load_surrogate(path, key: dict):
    """``(Surrogate, timings)`` from ``path`` if it exists and was trained with the same settings, else ``(None, None)``."""
    from .surrogate import Surrogate

    meta = read_json(str(path) + ".json") if path else None
    if not meta or not Path(path).is_file() or meta.get("key") != key:
        return None, None
    return Surrogate.load(path), meta.get("timings", {})


def regression_data(res) -> dict:
    """``{split: (targets, outputs)}`` of the network in KL coordinates (Fig. 7b–d), for a pipeline result."""
    sur = res.surrogate
    X, C = res.X[res.train_idx], res.curves[res.train_idx]
    out = {}
    for split, rows in sur.split_indices.items():
        if len(rows):
            out[split] = (sur.kl.transform(C[rows], sur.p), sur.predict_eta(X[rows]))
    return out


def time_call(fn) -> float:
    """Wall time of one call of ``fn()``, s."""
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


# ----------------------------------------------------------------------------- chapter 7: verification
def static_check(p, v: float, dt: float, scheme: str = "implicit") -> dict:
    """A very slow trolley: the midspan deflection when the trolley is at midspan against F L³/(48 EI).

    ``series`` is the N-mode static value ``sum F phi_i(L/2)² / k_i``; the simulated value is averaged
    over about ±4 s around midspan to remove the small free vibration left by the start.
    """
    from .analytic import static_deflection_exact, static_deflection_series
    from .simulate import simulate

    q = p.replace(v=v, theta0=0.0, dt=dt)
    r = simulate(q, scheme=scheme)
    i = len(r.t) // 2
    F = (q.m_c + q.m_p) * q.g
    exact = static_deflection_exact(q, q.L / 2, q.L / 2)  # F L^3 / (48 EI)
    series = static_deflection_series(q, q.L / 2, q.L / 2)
    half = max(1, int(round(4.0 / dt)))
    w_mid = float(r.displacement[max(0, i - half): i + half + 1].mean())
    return dict(x_c=r.x_c, w=r.displacement, F=F, exact=exact, series=series, w_mid=w_mid, params=q,
                err_exact=abs(w_mid - exact) / exact, err_series=abs(w_mid - series) / series,
                truncation=abs(series - exact) / exact)


def fryba_series(p, t, x):
    """Frýba's series for the moving force (see :func:`cranelib.analytic.moving_force_deflection`)."""
    from .analytic import moving_force_deflection

    return moving_force_deflection(p, t, x)


def fryba_check(p, dt: float, v: float, x=None, scheme: str = "implicit") -> dict:
    """``model="moving_force"`` against :func:`fryba_series` at girder position ``x`` (default midspan)."""
    from .simulate import simulate

    q = p.replace(dt=dt, v=v)
    x = q.L / 2 if x is None else x
    r = simulate(q, model="moving_force", scheme=scheme, x=x)
    ref = fryba_series(q, r.t, x)
    return dict(t=r.t, w=r.displacement, ref=ref, err=float(np.abs(r.displacement - ref).max() / np.abs(ref).max()),
                params=q)


def dt_study(p, dt_values, dt_reference: float, n_modes: int = 1) -> dict:
    """Max errors of displacement and swing angle against a fine reference, per scheme and time step.

    With one mode (default) the time steps are in the asymptotic range. Returns
    ``{"dt", "errors": {label: rel. errors}, "orders": {label: log2 ratio of the two finest}}``.
    """
    from .simulate import simulate

    q = p.replace(n_modes=n_modes)
    out, orders = {}, {}
    for scheme in ("implicit", "paper"):
        ref = simulate(q.replace(dt=dt_reference), scheme="implicit")
        ew, et = [], []
        for dt in dt_values:
            r = simulate(q.replace(dt=dt), scheme=scheme)
            s = int(round(dt / dt_reference))
            ew.append(np.abs(r.displacement - ref.displacement[::s]).max() / np.abs(ref.displacement).max())
            et.append(np.abs(r.theta - ref.theta[::s]).max() / np.abs(ref.theta).max())
        out[f"{scheme}: displacement"] = np.array(ew)
        out[f"{scheme}: swing angle"] = np.array(et)
    for k, e in out.items():
        orders[k] = float(np.log2(e[-2] / e[-1]) / np.log2(dt_values[-2] / dt_values[-1]))
    return {"dt": np.asarray(dt_values, float), "errors": out, "orders": orders}


def mode_study(p, mode_values, n_modes_reference: int, dt: float) -> dict:
    """Relative max errors of midspan displacement, velocity and acceleration against many modes."""
    from .simulate import simulate

    ref = simulate(p.replace(n_modes=n_modes_reference, dt=dt))
    errs = {"displacement": [], "velocity": [], "acceleration": []}
    for N in mode_values:
        r = simulate(p.replace(n_modes=int(N), dt=dt))
        for k in errs:
            a, b = getattr(r, k), getattr(ref, k)
            errs[k].append(np.abs(a - b).max() / np.abs(b).max())
    return {"modes": list(mode_values), "errors": {k: np.array(v) for k, v in errs.items()}}


def energy_check(p, dt: float, x: float = 2.2, theta0: float = -0.05) -> dict:
    """Trolley parked at ``x``: the total energy ``T + V`` must stay constant (undamped, autonomous)."""
    from .simulate import simulate
    from .trolley import AtRest

    q = p.replace(dt=dt, theta0=theta0)
    r = simulate(q, trolley=AtRest(x))
    E = r.energy()
    exchanged = (q.m_c + q.m_p) * q.g * np.abs(r.at(x)[0]).max()
    return dict(t=r.t, E=E, exchanged=float(exchanged), ptp=float(np.ptp(E)), rel=float(np.ptp(E) / exchanged),
                drift=float(abs(E[-1] - E[0]) / exchanged))


def pendulum_check(p, EI: float = 1e13, dt: float = 0.005) -> dict:
    """A rigid girder: the swing period against ``2 pi sqrt(l/g)`` (with the finite-amplitude and Newmark corrections)."""
    from .simulate import simulate

    q = p.replace(EI=EI, dt=dt)
    r = simulate(q, check_dt=False)
    th = r.theta
    z = np.flatnonzero((th[:-1] < 0) & (th[1:] >= 0))
    tz = r.t[z] - th[z] * (r.t[z + 1] - r.t[z]) / (th[z + 1] - th[z])
    T_num = float(np.diff(tz).mean())
    T0 = q.pendulum_period
    omega = 2 * math.pi / T0
    expected = T0 * (1 + q.theta0**2 / 16) * (1 + (omega * q.dt) ** 2 / 12)
    return dict(t=r.t, theta=th, T=T_num, T0=T0, expected=expected, err_T0=abs(T_num - T0) / T0,
                err_expected=abs(T_num - expected) / T0, w_max=float(np.abs(r.displacement).max()))


def scheme_comparison(p) -> dict:
    """The two schemes on one configuration: responses and their relative max differences."""
    from .simulate import simulate

    a, b = simulate(p), simulate(p, scheme="paper")
    return dict(t=a.t, implicit=a, paper=b,
                dw=float(np.abs(a.displacement - b.displacement).max() / np.abs(a.displacement).max()),
                dth=float(np.abs(a.theta - b.theta).max() / np.abs(a.theta).max()))


# ----------------------------------------------------------------------------- chapter 8: scorecard
def _fmt_value(v):
    if v is None:
        return "–"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float) and 0.99 < v < 1:
        return f"{v:.6f}"
    if isinstance(v, float):
        return fmt_sci(v, 2) if (abs(v) < 1e-2 or abs(v) >= 1e4) and v != 0 else f"{v:.4g}"
    return str(v)


def scorecard_table(results: dict) -> str:
    """Markdown table of the claims: statement, the paper's value, ours, and whether it holds."""
    mark = {True: "holds", False: "**does not hold**", None: "(context)"}
    rows = [[f"`{c['id']}`", c["statement"], _fmt_value(c["paper"]), f"**{_fmt_value(c['value'])}**", mark[c["holds"]]]
            for c in results["claims"]]
    return table(["claim", "statement", "paper", "ours", "verdict"], rows, ["l", "l", "r", "r", "l"])


#: Why a claim may fail here, by claim-id prefix (used by :func:`scorecard_notes`).
CLAIM_NOTES = {
    "kl_order": "Our displacement curves need fewer KL terms than the paper's for the same tolerance "
                "(chapter 3): neither the discretization of the eigenproblem nor the time scheme changes "
                "that. The paper's orders are consistent with curves that carry more vibration, which its "
                "misprinted equations would produce if they were what was integrated; this cannot be "
                "checked from the paper. "
                f"The paper's choice p = {PAPER['p']} is safely converged for ours.",
    "kl_err": "Err(p) at the paper's orders is computed on our curves; where it is above the tolerance the "
              "expansion converges more slowly than the paper's (chapter 3).",
    "kl_cov": "Cov(Ns) is a random estimate that keeps fluctuating like 1/sqrt(Ns); with a small Monte Carlo "
              "(the quick profile) the last step can still move it by more than the claim's threshold.",
    "nn_mse": "The paper does not state the scale of its MSE. In units of the unit-variance KL coordinates "
              f"ours is above {PAPER['mse_max']:g}; on the min–max normalized scale of Eq. 19 (the quantity the "
              "training minimizes; the `_normalized` rows) it is far smaller. Where a set still misses the bound "
              "on that scale, one configuration far in the tail of the input distribution, on which the network "
              "must extrapolate, dominates the set's mean (chapter 5). The curves themselves are predicted well "
              "(R² below): the poorly predicted coordinates are the ones with small eigenvalues.",
    "nn_best_epoch": "The best epoch is a property of one training run (initialisation, split), not of the "
                     "method; what is checked is that early stopping ended the training.",
    "r2_heldout": f"R² on the held-out curves is close to, but below, the paper's {PAPER['r2']} when it fails; the KL "
                  "projection alone would exceed it (next row), so the shortfall is the network's.",
    "sim_time": "Simulation time is machine-dependent; ours is an O(N)-per-step compiled solver.",
    "nn_train_time": "Training time is machine-dependent.",
    "nn_predict_time": "Prediction time is machine-dependent.",
}


def scorecard_notes(results: dict) -> str:
    """Markdown bullet list: for each claim that does not hold, why (from :data:`CLAIM_NOTES`)."""
    seen, lines = set(), []
    for c in results["claims"]:
        if c["holds"] is not False:
            continue
        for prefix, note in CLAIM_NOTES.items():
            if c["id"].startswith(prefix) and prefix not in seen:
                seen.add(prefix)
                ids = [d["id"] for d in results["claims"] if d["id"].startswith(prefix) and d["holds"] is False]
                lines.append(f"* {', '.join(f'`{i}`' for i in ids)}: {note}")
    return "\n".join(lines) if lines else "Every claim holds."


def glue_all(**values) -> None:
    """:func:`glue` every keyword argument under its name."""
    for name, value in values.items():
        glue(name, value)


def coordinate_r2(targets, outputs) -> np.ndarray:
    """R² of each column (KL coordinate) of ``outputs`` against ``targets``, shape ``(p,)``."""
    T, Y = np.asarray(targets, float), np.asarray(outputs, float)
    return 1 - ((T - Y) ** 2).sum(axis=0) / ((T - T.mean(axis=0)) ** 2).sum(axis=0)
