"""Chapter parameters: what each may hold (:data:`SPECS`) and the three-cell protocol of every chapter.

Every chapter notebook opens with the same three cells::

    # cell 1 (tag remove-cell)
    from cranelib import book as bu
    bu.start(globals())

    # cell 2 (tag parameters): annotated assignments, then one line recording them
    n_samples: int = 1000   # random crane configurations
    seed: int = 2023        # seed of the input sampling
    bu.declare(globals())  # = the end of the parameters

    # papermill injects its "injected-parameters" cell here

    # cell 3 (tag remove-input)
    bu.check(globals())

:func:`check` stops the chapter with a one-line :class:`ParameterError` when a parameter was injected
that the chapter does not declare ("unknown parameter 'n_sample' (did you mean 'n_samples'?); this
chapter accepts: ...") or when a value breaks its :data:`SPECS` entry (type, range, choices). The book
builder (``book/build.py``) uses the same :data:`SPECS` to reject bad profile or ``PARAMS`` values
before it executes anything.
"""

from __future__ import annotations

import difflib
import math
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from ..inputs import CRANE_KEYS, CRANE_UNITS, DT_MAX, CraneSpec
from ..studies.reproduce import check_heldout

__all__ = ["SPECS", "CRANE_SPECS", "Spec", "ParameterError", "validate", "start", "declare", "check", "check_crane",
           "parameter_errors", "check_split", "chapter_crane", "crane_sigma", "crane_spec", "crane_note",
           "crane_differences_text", "step_note", "check_values"]


# ----------------------------------------------------------------------------- parameter specs
class ParameterError(ValueError):
    """A chapter parameter is unknown or has a bad value (the message names it and what is allowed)."""

    def _render_traceback_(self):
        # IPython (and so papermill) shows only this line: the error is the reader's input, not our code
        return [f"ParameterError: {self}"]


@dataclass(frozen=True)
class Spec:
    """What a chapter parameter may hold.

    ``kind`` is one of ``int, float, str, bool, path, ints, floats`` (the last two are lists) or ``crane`` (a
    mapping of some of :data:`CRANE_SPECS`' keys to numbers, the crane block);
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

    @property
    def python_type(self) -> str:
        """The annotation of the parameter in a chapter's parameters cell (``int``, ``list``, ...)."""
        return {"int": "int", "float": "float", "str": "str", "bool": "bool", "path": "str", "ints": "list",
                "floats": "list", "crane": "dict"}[self.kind]

    def describe(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind == "crane":
            return "a mapping of some of " + ", ".join(CRANE_SPECS) + " to numbers ({} for the paper's crane)"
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


#: The keys of the crane block (``crane:`` in a parameters file; :class:`cranelib.inputs.CraneSpec`), each a
#: number in its range; :class:`~cranelib.inputs.CraneSpec` checks the physics besides and picks the time step.
CRANE_SPECS: dict[str, Spec] = {
    "L": _S("float", "span of the girder, m (paper: 6)", 0, 100, lo_open=True),
    "v": _S("float", "trolley speed, m/s (paper: 0.4); any speed: the step is the largest <= dt that divides L/v", 0, 10, lo_open=True),
    "EI": _S("float", "mean bending stiffness of the girder, N·m² (paper: 4.5e4)", 0, 1e12, lo_open=True),
    "m_b": _S("float", "mean distributed mass of the girder, kg/m (paper: 163.2)", 0, 1e5, lo_open=True),
    "m_c": _S("float", "mean trolley mass, kg (paper: 97.9)", 0, 1e6, lo_open=True),
    "m_p": _S("float", "mean payload mass, kg (paper: 97.9)", 0, 1e6, lo_open=True),
    "l": _S("float", "mean rope length, m (paper: 2)", 0, 100, lo_open=True),
    "sigma": _S("float", "relative standard deviation of the five random inputs (paper: 0.1)", 0, 0.3, lo_open=True),
    "theta0": _S("float", "initial swing angle of the payload, rad (paper: -0.01)", -1.5, 1.5),
    "dtheta0": _S("float", "initial angular velocity of the payload, rad/s (paper: 0)", -10, 10),
}
assert tuple(CRANE_SPECS) == CRANE_KEYS

#: Every parameter any chapter may declare. A chapter's parameters cell must only use names from here.
SPECS: dict[str, Spec] = {
    # the Monte Carlo (chapters 2-6, 9)
    "n_samples": _S("int", "number of random crane configurations (paper: 1000)", 20, 100_000),
    "seed": _S("int", "seed of the input sampling (numpy default_rng)", 0, 2**32 - 1),
    "dt": _S("float", "largest Newmark time step, s (paper: 0.01); the step used is the largest not above it that divides the crossing L/v", 0, 0.05, lo_open=True),
    "n_modes": _S("int", "number of girder modes N (paper: 10)", 1, 60),
    "scheme": _S("str", "time integration scheme", choices=("implicit", "paper")),
    "sigma": _S("float", "relative standard deviation of the random inputs (paper: 0.1)", 0, 0.3, lo_open=True),
    # chapter 1
    "n_modes_derivation": _S("int", "modes N of the symbolic derivation and the errata check (N >= 2: at N = 1 the i³-vs-i⁴ misprint of Eq. 5 is invisible)", 2, 3),
    # chapter 3
    "tolerances": _S("floats", "Err(p) tolerances whose truncation orders are reported", 0, 0.5, lo_open=True),
    "n_cov_points": _S("int", "number of sample sizes Ns at which Cov(Ns) is evaluated", 2, 500),
    "p_max_plot": _S("int", "largest truncation order shown in Fig. 4b", 2, 200),
    # chapters 4-6
    "p": _S("int", "truncation order of the KL expansion (paper: 10)", 1, 100),
    "n_show": _S("int", "configurations shown in Figs. 6 and 8", 1, 10),
    "n_eigen_shown": _S("int", "eigenfunctions shown in Fig. 5", 1, 10),
    "n_heldout": _S("int", "configurations held out of the KL fit and the training, for the R² check (paper: 50)", 2, 10_000),
    "hidden": _S("ints", "neurons of each hidden layer (paper: 10, 10, 10, 10)", 1, 1000),
    "activation": _S("str", "hidden-layer activation", choices=("sigmoid", "tanh")),
    "trainer": _S("str", "training algorithm", choices=("lm", "adam")),
    "epochs": _S("int", "maximum number of training epochs (MATLAB trainParam.epochs; paper: 1000)", 1, 100_000),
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
    "reproduce_profile": _S("str", "profile passed to cranelib.studies.reproduce when results_path is absent",
                            choices=("paper", "quick")),
    # chapter 10 (surrogates side by side): specs added by the surrogate-comparison work go here
    "cmp_replicates": _S("int", "replicates of the paper's pipeline per regressor (new sample, hold-out, division, weights)", 1, 1000),
    "cmp_sizes": _S("ints", "training sizes of the learning curves", 10, 100_000),
    "cmp_lc_replicates": _S("int", "replicates of each learning-curve point", 1, 100),
    "cmp_design_n": _S("int", "training simulations of each design in the design comparison", 20, 100_000),
    "cmp_design_heldout": _S("int", "random held-out configurations shared by the designs", 10, 100_000),
    "cmp_design_replicates": _S("int", "replicates of the design comparison", 1, 100),
    "cmp_settings": _S("str", "regressor settings of the comparison (cranelib.studies.comparison.regressor_options)",
                       choices=("paper", "quick")),
    "cmp_jobs": _S("int", "worker processes running the comparison's replicates side by side (the records do not "
                   "depend on it)", 1, 256),
    # chapter 11 (uncertainty and sensitivity): specs added by the UQ work go here
    "n_uq_direct": _S("int", "direct simulations of the UQ Monte Carlo (the first of the surrogate's inputs)", 100, 10_000_000),
    "n_uq_surrogate": _S("int", "surrogate evaluations of the UQ Monte Carlo (>= n_uq_direct)", 100, 10_000_000),
    "uq_seed": _S("int", "seed of the UQ inputs, Sobol' design, bootstrap and importance sampling", 0, 2**32 - 1),
    "sobol_n_base": _S("int", "Saltelli base sample, a power of 2 (7 x this many runs per model)", 16, 2**20),
    "sobol_n_times": _S("int", "times of the time-resolved Sobol' indices", 2, 500),
    "n_speeds": _S("int", "trolley speeds of the moving-load sweep", 3, 200),
    "speed_n_mc": _S("int", "random configurations simulated at each speed", 5, 100_000),
    "rare_p": _S("float", "FORM probability of the rare limit", 0, 0.01, lo_open=True),
    "rare_n_direct": _S("int", "importance-sampling budget of the direct solver", 100, 1_000_000),
    "rare_n_surrogate": _S("int", "importance-sampling budget of the surrogate", 100, 10_000_000),
    "tail_replicates": _S("int", "replicates of the tail study (new training designs and fits)", 1, 50),
    "tail_directions": _S("int", "directions of the tail study's error-against-distance check", 1, 1000),
    "rel_limits": _S("floats", "deflection limits of the reliability comparison, m", 0, 10, lo_open=True, min_len=1),
    "rel_halfwidth": _S("float", "relative half-width asked of each reliability estimate", 0, 1, lo_open=True),
    "rel_max_direct": _S("int", "direct-run budget of active learning", 50, 100_000),
    # chapter 12 (sweeps beyond one machine): specs added by the sweep work go here
    # chapter 13
    "design_speeds": _S("floats", "trolley speeds of the trade-off curve, m/s (0.2 to 3.0)", 0.2, 3.0, min_len=1),
    "design_span_ratio": _S("float", "deflection limit L/n: n (issue 20: 600)", 1, 100_000),
    "design_pf": _S("float", "target probability of exceeding the limit (issue 20: 1e-3)", 0, 0.5, lo_open=True),
    "design_population": _S("int", "importance-sampling population of each speed's surrogate estimate", 1000, 1_000_000),
    "design_max_train": _S("int", "budget of the surrogate's solver runs", 20, 10_000),
    "design_peer_speeds": _S("floats", "speeds at which the brute-force bisection is run, m/s", 0.2, 3.0, min_len=1),
    "design_peer_samples": _S("int", "importance-sampling draws per bisection step of the peer", 100, 1_000_000),
    "design_n_heldout": _S("int", "held-out solver runs of the surrogate's accuracy check", 10, 100_000),
    # chapter 14
    "fe_elements": _S("int", "girder elements of the FE model in the reliability and design studies", 2, 200),
    "fe_check_elements": _S("ints", "meshes of the FE convergence check (elements)", 2, 400, min_len=1),
    "fe_check_n": _S("int", "random configurations of the FE-modal agreement check", 1, 10_000),
    "fe_speeds": _S("floats", "trolley speeds of the FE design, m/s (0.2 to 3.0)", 0.2, 3.0, min_len=1),
    "fe_rel_scale": _S("float", "girder scale s of the non-uniform girder's reliability", 0.5, 4.0),
    "fe_rel_speed": _S("float", "trolley speed of the non-uniform girder's reliability, m/s", 0.2, 3.0),
    "fe_population": _S("int", "importance-sampling population of each speed's surrogate estimate (FE design)", 1000, 1_000_000),
    "fe_max_train": _S("int", "budget of the FE design's learning runs", 20, 10_000),
    "fe_peer_samples": _S("int", "importance-sampling draws per bisection step of the brute-force peer", 100, 1_000_000),
    "n_sweep": _S("int", "curves of the large Dask sweep (chapter 12)", 200, 100_000_000),
    "sweep_chunk": _S("int", "configurations per Dask task of the sweep (a multiple of sweep_block)", 10, 1_000_000),
    "sweep_block": _S("int", "configurations per generator, simulate_batch call and Zarr chunk of the sweep", 10, 100_000),
    # everywhere
    "crane": _S("crane", "the crane's physical inputs and their scatter (empty: the paper's crane)"),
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
    if k == "crane":
        if not isinstance(value, dict):
            raise bad(f"{type(value).__name__} is not a mapping")
        out = {}
        for key, x in value.items():
            if key not in CRANE_SPECS:
                raise ParameterError(f"unknown key {key!r} of parameter {name}{_closest(str(key), CRANE_SPECS)}; "
                                     f"allowed: {', '.join(CRANE_SPECS)}")
            out[key] = validate(f"{name}.{key}", x, CRANE_SPECS[key])
        try:  # the physics (any speed runs: the time step is chosen for it)
            CraneSpec.from_mapping(out)
        except ValueError as exc:
            raise ParameterError(str(exc)) from None
        return out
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
_STATE = "_cranelib_book_state"
_PATHS = ("artifacts_dir", "surrogate_path", "results_path", "profile")  # shown briefly in the summary


#: The crane block of the chapter running in this kernel (set by :func:`check`, reset by :func:`start`).
_CHAPTER_CRANE: dict = {}


def start(ns: dict) -> None:
    """Snapshot the notebook's globals (call in the cell before the parameters cell)."""
    ns[_STATE] = {"before": {k: id(v) for k, v in ns.items()}, "declared": None}
    _CHAPTER_CRANE.clear()


def chapter_crane() -> dict:
    """The validated crane block of the chapter running here (``{}``: the paper's crane, also outside a chapter):
    what :func:`check` found in the chapter's ``crane`` parameter."""
    return dict(_CHAPTER_CRANE)


def crane_sigma(crane: dict | None = None) -> float:
    """The relative scatter of the random inputs of a crane block (default: the chapter's, :func:`chapter_crane`);
    the paper's 0.1 where the block does not set it."""
    return crane_spec(crane).sigma


def crane_differences_text(crane: dict | None) -> str:
    """The inputs where a crane block differs from the paper's crane, in words (``"v = 1.5 m/s instead of the
    paper's 0.4 m/s"``; ``""``: none)."""
    units = {k: f" {u}" if u else "" for k, u in CRANE_UNITS.items()}
    return ", ".join(f"{k} = {v:g}{units[k]} instead of the paper's {p:g}{units[k]}"
                     for k, (v, p) in CraneSpec.from_mapping(crane).differences().items())


def step_note(spec: CraneSpec) -> str:
    """One sentence on the time step where the rule shortened it for the crane's speed (``""`` where the asked
    step divides the crossing)."""
    if spec.dt == spec.dt_max:
        return ""
    return (f"The time step is {spec.dt:.6g} s: the largest step not above {spec.dt_max:g} s that divides the "
            f"crossing L/v = {spec.t_end:.6g} s into whole steps ({spec.n_steps}).")


def crane_note(crane: dict | None, dt: float = DT_MAX) -> str:
    """One line naming the inputs where the crane block differs from the paper's crane, and saying that the
    comparisons with the paper's numbers are context (``""`` for the paper's crane); with the time step the
    crane's speed needs at the chapter's largest step ``dt`` (s) where it is not ``dt`` itself."""
    text = crane_differences_text(crane)
    if not text:
        return ""
    step = step_note(CraneSpec.from_mapping(crane, dt_max=dt))
    return (f"Built for another crane: {text}. The comparisons with the paper's "
            "numbers on this page are context, not claims." + (f" {step}" if step else ""))


def declare(ns: dict) -> None:
    """Record the names assigned since :func:`start` as this chapter's parameters (last line of the
    parameters cell)."""
    st = ns.get(_STATE)
    if st is None:
        raise RuntimeError("bu.start(globals()) must run before bu.declare(globals())")
    st["declared"] = {k: ns[k] for k in ns if k not in st["before"] and not k.startswith("_")}
    undeclared_spec = sorted(set(st["declared"]) - set(SPECS))
    if undeclared_spec:
        raise RuntimeError(f"chapter parameter(s) without an entry in cranelib.book.params.SPECS: {undeclared_spec}")


def check(ns: dict, show: bool = True) -> dict:
    """Reject unknown or invalid injected parameters; return ``{name: value}`` of the chapter's parameters.

    Unknown: a name injected after :func:`declare` that the parameters cell did not assign (or one that
    rebinds a name that existed before, e.g. a module). Values are checked against :data:`SPECS` and
    written back normalised. With ``show`` a one-line Markdown summary of the values is displayed.
    """
    st = ns.get(_STATE)
    if st is None or st["declared"] is None:
        raise RuntimeError("the parameters cell must end with bu.declare(globals())")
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
    if "crane" in values:
        _CHAPTER_CRANE.clear()
        _CHAPTER_CRANE.update(values["crane"])
        note = crane_note(values["crane"], values.get("dt", DT_MAX))
        if note:
            from IPython.display import Markdown, display

            display(Markdown(f":::{{note}}\n{note}\n:::"))
    if show:
        from IPython.display import Markdown, display

        shown = [k for k in declared if k not in _PATHS]
        parts = [f"`{k} = {values[k]!r}`" + (" (set by the build)" if k in changed else "") for k in shown]
        paths = [k for k in declared if k in _PATHS and values[k] and k != "profile"]
        tail = f"; files passed by the build: {', '.join(f'`{k}`' for k in paths)}" if paths else ""
        display(Markdown(":::{admonition} Parameters of this run\n:class: dropdown\n"
                         + ", ".join(parts) + tail + "\n:::"))
    return values


def crane_spec(crane: dict | None = None, *, dt: float = DT_MAX, n_modes: int = 10) -> CraneSpec:
    """The chapter's :class:`~cranelib.inputs.CraneSpec`: the crane block ``crane`` (default the chapter's,
    :func:`chapter_crane`; ``{}``: the paper's crane) at the largest time step ``dt`` (s) and ``n_modes`` modes; its
    ``params`` is the base configuration, its ``inputs`` the distribution every study samples from. A bad value
    becomes a one-line :class:`ParameterError`."""
    try:
        return CraneSpec.from_mapping(chapter_crane() if crane is None else crane, dt_max=dt, n_modes=n_modes)
    except (TypeError, ValueError) as exc:
        raise ParameterError(str(exc)) from None


def check_crane(crane: dict | None = None, **kw):
    """The chapter's base :class:`~cranelib.CraneParams`, ``crane_spec(crane, **kw).params`` (``kw``: ``dt``,
    ``n_modes``; any speed runs, at the step :class:`~cranelib.inputs.CraneSpec` picks for it)."""
    unknown = sorted(set(kw) - {"dt", "n_modes"})
    if unknown:
        raise TypeError(f"check_crane: unknown setting(s) {unknown}; the crane's inputs go in the crane block")
    return crane_spec({} if crane is None else crane, **kw).params


def check_values(values: dict) -> None:
    """Check a chapter's resolved parameters together (the book builder, before anything runs): the crane
    block with the chapter's time step and modes. Raises a one-line :class:`ParameterError`."""
    if "crane" in values:
        check_crane(values["crane"], **{k: values[k] for k in ("dt", "n_modes") if k in values})


@contextmanager
def parameter_errors():
    """``with parameter_errors(): ...``: a ``ValueError`` raised inside (a library check's one-line message)
    becomes a :class:`ParameterError`, shown to the reader as that one line."""
    try:
        yield
    except ParameterError:
        raise
    except ValueError as exc:
        raise ParameterError(str(exc)) from None


def check_split(n_samples: int, n_heldout: int) -> None:
    """:func:`cranelib.studies.reproduce.check_heldout` for a chapter: a bad hold-out size is a
    :class:`ParameterError`."""
    with parameter_errors():
        check_heldout(n_samples, n_heldout)
