"""The chapter sources and their parameter checking (no full book build: see test_book.py)."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
BOOK = ROOT / "book"
sys.path.insert(0, str(BOOK))
from builder import profiles, sources, stages  # noqa: E402  (book/builder/)

from cranelib import book as bu  # noqa: E402

CHAPTERS = sources.toc_chapters(ROOT / "_toc.yml")
SOURCES = [ROOT / f"{c}.ipynb" for c in CHAPTERS]


def _params_cell(nb):
    return [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]


def test_toc_names_every_chapter_source():
    on_disk = sorted(p.relative_to(ROOT).with_suffix("").as_posix() for p in BOOK.glob("*.ipynb"))
    assert sorted(CHAPTERS) == on_disk
    assert CHAPTERS[0] == "book/00_intro"


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: p.stem)
def test_source_is_output_free_with_one_parameters_cell(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == "python3"
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name}: a code cell has outputs"
            assert cell.execution_count is None
    params = _params_cell(nb)
    assert len(params) == 1, f"{path.name}: {len(params)} cells tagged 'parameters'"
    src = params[0].source
    assert src.strip().splitlines()[-1].split("#")[0].strip() == "bu.declare(globals())"
    assigned = sources.parameter_assignments(src)
    names = [name for name, _, _ in assigned]
    assert names, "no parameters declared"
    for name, value, annotation in assigned:
        assert name in bu.SPECS, f"{path.name}: parameter {name!r} has no spec in cranelib.book.params.SPECS"
        bu.validate(name, ast.literal_eval(value))
        # annotated with the Python type of its spec, so that `papermill --help-notebook` shows it
        assert annotation == bu.SPECS[name].python_type, f"{path.name}: {name}: {annotation!r}"
    # the cell before snapshots the globals, the one after checks them
    i = nb.cells.index(params[0])
    assert "bu.start(globals())" in nb.cells[i - 1].source
    assert "bu.check(globals()" in nb.cells[i + 1].source


#: The longest code cell a chapter may hold (its parameters cell aside, which declares what a profile may set):
#: longer logic belongs in the chapter's module of cranelib/book/chapters, where it is read, tested and reused.
MAX_CELL_LINES = 15


def _defines_a_function(tree) -> list[str]:
    """What ``tree`` (a cell's code) defines that is a function or a class: a ``def``, a ``class``, a lambda
    assigned to a name (a lambda passed as an argument, e.g. ``key=lambda ...``, defines nothing)."""
    out = [f"{type(n).__name__} {n.name} (line {n.lineno})" for n in ast.walk(tree)
           if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))]
    out += [f"a lambda assigned on line {n.lineno}" for n in ast.walk(tree)
            if isinstance(n, (ast.Assign, ast.AnnAssign, ast.NamedExpr)) and isinstance(n.value, ast.Lambda)]
    return out


def test_the_rule_sees_defs_classes_and_assigned_lambdas():
    found = _defines_a_function(ast.parse("def f():\n    pass\nclass C:\n    pass\ng = lambda x: x\n"
                                          "(h := lambda: 1)\nsorted([2, 1], key=lambda v: -v)\n"))
    assert [w.split()[0] for w in found] == ["FunctionDef", "ClassDef", "a", "a"], found


@pytest.mark.parametrize("path", sorted(BOOK.glob("*.ipynb")), ids=lambda p: p.stem)
def test_no_code_cell_is_long_and_none_defines_a_function(path):
    """Every notebook of book/ (the chapters and the explorer): no code cell over MAX_CELL_LINES lines (the
    parameters cell aside) and no function or class defined in a cell."""
    nb = nbformat.read(path, as_version=4)
    bad = []
    for i, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        n = len(cell.source.splitlines())
        if n > MAX_CELL_LINES and "parameters" not in cell.metadata.get("tags", []):
            bad.append(f"cell {i}: {n} lines (at most {MAX_CELL_LINES})")
        bad += [f"cell {i}: {what}" for what in _defines_a_function(ast.parse(cell.source))]
    assert not bad, f"{path.name}: move the logic into cranelib/book/chapters: " + "; ".join(bad)


def test_profiles_only_use_declared_parameters():
    declared = {Path(c).name: sources.declared_parameters(ROOT / f"{c}.ipynb") for c in CHAPTERS}
    for prof in sorted((BOOK / "profiles").glob("*.yaml")):
        out = profiles.chapter_parameters(declared, [(prof.name, yaml.safe_load(prof.read_text()))])
        assert out  # raises BuildError on an unknown key or a bad value


def test_quick_and_paper_profiles_exist():
    assert {p.stem for p in (BOOK / "profiles").glob("*.yaml")} >= {"paper", "quick"}


# --------------------------------------------------------------------------- the builder's checks
def _builder(tmp_path, text):
    f = tmp_path / "my.yaml"
    f.write_text(text)
    return subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--params", str(f),
                           "--output", str(tmp_path)], capture_output=True, text=True, timeout=120)


def test_builder_rejects_an_unknown_key(tmp_path):
    r = _builder(tmp_path, "n_sample: 5\n")
    assert r.returncode == 1
    assert "unknown parameter 'n_sample'" in r.stderr and "did you mean 'n_samples'" in r.stderr
    assert not (tmp_path / "_build" / "html").exists()


@pytest.mark.parametrize("text, message", [
    ("n_samples: -3\n", "parameter n_samples = -3 is invalid"),
    ("scheme: euler\n", "parameter scheme = 'euler' is invalid"),
    ("hidden: 10\n", "parameter hidden = 10 is invalid"),
    ("05_training:\n  bogus: 1\n", "chapter 05_training has no parameter 'bogus'"),
    ("artifacts_dir: /tmp\n", "set by the builder"),
])
def test_builder_rejects_a_bad_value(tmp_path, text, message):
    r = _builder(tmp_path, text)
    assert r.returncode == 1
    assert message in r.stderr, r.stderr


# --------------------------------------------------------------------------- papermill on one chapter
def _run_chapter(tmp_path, parameters):
    import papermill as pm

    out = tmp_path / "out.ipynb"
    with pytest.raises(pm.PapermillExecutionError) as exc:
        pm.execute_notebook(str(BOOK / "02_simulation.ipynb"), str(out), parameters=parameters, kernel_name="python3",
                            progress_bar=False, cwd=str(tmp_path))
    return exc.value


@pytest.mark.slow
def test_unknown_parameter_stops_the_chapter(tmp_path):
    err = _run_chapter(tmp_path, {"n_sample": 5})
    assert err.ename == "ParameterError"
    assert "unknown parameter 'n_sample' (did you mean 'n_samples'?); this chapter accepts:" in err.evalue
    assert "this chapter accepts: artifacts_dir, crane, dt, n_modes, n_samples, scheme, seed" in err.evalue


@pytest.mark.slow
@pytest.mark.parametrize("parameters, message", [
    ({"n_samples": 5}, "parameter n_samples = 5 is invalid: out of range"),
    ({"dt": 0.06}, "parameter dt = 0.06 is invalid: out of range"),  # any dt <= 0.05 s runs (the one time-step rule)
    ({"scheme": "rk4"}, "allowed: one of 'implicit', 'paper'"),
])
def test_bad_value_stops_the_chapter(tmp_path, parameters, message):
    err = _run_chapter(tmp_path, parameters)
    assert err.ename == "ParameterError"
    assert message in err.evalue


@pytest.mark.slow
def test_papermill_command_line_reports_the_message(tmp_path):
    r = subprocess.run([sys.executable, "-m", "papermill", str(BOOK / "02_simulation.ipynb"), str(tmp_path / "o.ipynb"),
                        "-p", "n_sample", "5", "-k", "python3", "--cwd", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode != 0
    assert "unknown parameter 'n_sample'" in r.stderr + r.stdout


# --------------------------------------------------------------------------- chapter parameter checking
def test_validate_normalises_and_rejects():
    assert bu.validate("n_samples", 2000.0) == 2000 and isinstance(bu.validate("n_samples", 2000.0), int)
    assert bu.validate("hidden", (10, 10)) == [10, 10]
    assert isinstance(bu.validate("v_fryba", 1), float)
    for name, value in [("n_samples", True), ("n_samples", 2.5), ("seed", -1), ("dt", 0.0), ("p", "10"),
                        ("tolerances", []), ("activation", "relu"), ("artifacts_dir", 3)]:
        with pytest.raises(bu.ParameterError, match=f"parameter {name} = "):
            bu.validate(name, value)
    with pytest.raises(bu.ParameterError, match="unknown parameter 'n_sampels' \\(did you mean 'n_samples'\\?\\)"):
        bu.validate("n_sampels", 3)


def test_check_cell_logic_without_a_kernel():
    ns = {"np": object()}
    bu.start(ns)
    ns.update(n_samples=1000, seed=2023)
    bu.declare(ns)
    ns["n_samples"] = 300  # papermill's injected cell
    assert bu.check(ns, show=False) == {"n_samples": 300, "seed": 2023}
    ns["np"] = 3  # rebinding a pre-existing name is not a parameter either
    with pytest.raises(bu.ParameterError, match="unknown parameter 'np'"):
        bu.check(ns, show=False)


def test_builder_stops_clearly_without_a_local_mathjax(tmp_path):
    env = dict(__import__("os").environ, CRANELIB_MATHJAX_DIR=str(tmp_path / "nowhere"))
    r = subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--output", str(tmp_path)],
                       capture_output=True, text=True, timeout=120, env=env)
    assert r.returncode == 1
    assert "no local MathJax 2 found" in r.stderr and "apt-get install libjs-mathjax" in r.stderr


@pytest.mark.slow
def test_params_overlay_reaches_the_chapters(tmp_path):
    f = tmp_path / "my.yaml"
    f.write_text("n_samples: 300\n04_eigenfunctions:\n  n_show: 3\n")
    r = subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--params", str(f),
                        "--output", str(tmp_path), "--only", "00_intro"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    info = __import__("json").loads((tmp_path / "_build" / "artifacts" / "build.json").read_text())
    ch = info["chapters"]
    assert ch["02_simulation"]["n_samples"] == 300 and ch["05_training"]["n_samples"] == 300
    assert ch["04_eigenfunctions"]["n_show"] == 3 and "n_show" not in ch["09_beyond"]
    assert ch["05_training"]["epochs"] == 150  # from the quick profile
    assert ch["06_prediction"]["surrogate_path"].endswith("surrogate.npz")


@pytest.mark.slow
@pytest.mark.parametrize("chapter, parameters", [
    ("04_eigenfunctions", {"n_samples": 60, "n_show": 2}),
    ("06_prediction", {"n_samples": 80, "n_heldout": 10, "epochs": 20}),  # no surrogate file: trains itself
    ("13_design", yaml.safe_load((BOOK / "profiles" / "quick.yaml").read_text())["13_design"]),
    ("14_fe", yaml.safe_load((BOOK / "profiles" / "quick.yaml").read_text())["14_fe"]),
])
def test_a_chapter_runs_on_its_own(tmp_path, chapter, parameters):
    import papermill as pm

    out = tmp_path / "out.ipynb"
    pm.execute_notebook(str(BOOK / f"{chapter}.ipynb"), str(out), parameters=parameters, kernel_name="python3",
                        progress_bar=False, cwd=str(tmp_path))
    nb = nbformat.read(out, as_version=4)
    glued = [o for c in nb.cells for o in c.get("outputs", []) if "application/papermill.record/text/plain" in str(o)
             or o.get("metadata", {}).get("scrapbook")]
    assert glued, "the chapter glued nothing"
    assert not any(o.get("output_type") == "error" for c in nb.cells for o in c.get("outputs", []))


@pytest.mark.slow
def test_builder_keeps_earlier_artifacts(tmp_path):
    art = tmp_path / "_build" / "artifacts"
    art.mkdir(parents=True)
    (art / "surrogate.npz").write_bytes(b"an earlier build's surrogate")
    (art / "results.json").write_text("{}")
    r = subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--output", str(tmp_path),
                        "--only", "00_intro"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (art / "surrogate.npz").read_bytes() == b"an earlier build's surrogate"
    assert (art / "results.json").read_text() == "{}"
    assert "earlier artifacts kept" in r.stdout and "surrogate.npz" in r.stdout


@pytest.mark.slow
def test_parameter_error_is_one_line_without_traceback(tmp_path):
    err = _run_chapter(tmp_path, {"n_samples": 5})
    assert err.traceback == [f"ParameterError: {err.evalue}"]


def test_papermill_help_shows_the_parameter_types():
    r = subprocess.run([sys.executable, "-m", "papermill", "--help-notebook", str(BOOK / "05_training.ipynb")],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0
    assert "n_samples: int (default 1000)" in r.stdout and "hidden: list (default [10, 10, 10, 10])" in r.stdout
    assert "Unknown type" not in r.stdout and "bu.declare" not in r.stdout


# --------------------------------------------------------------------------- fast checks of the builder (issue 23)
@pytest.mark.parametrize("text, message", [
    ("n_samples: 300\nseed: 1\nn_samples: 400\n", "key 'n_samples' is given twice (lines 1 and 3)"),
    ("05_training:\n  epochs: 5\n  epochs: 6\n", "key 'epochs' is given twice (lines 2 and 3)"),
])
def test_builder_refuses_a_key_given_twice(tmp_path, text, message):
    r = _builder(tmp_path, text)
    assert r.returncode == 1 and message in r.stderr, r.stderr
    assert not (tmp_path / "_build").exists()  # before anything was prepared


def test_builder_refuses_a_misspelt_only_chapter(tmp_path):
    r = subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--output", str(tmp_path),
                        "--only", "00_intro", "05_trainig"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert "--only '05_trainig' is no chapter (did you mean '05_training'?); allowed: 00_intro" in r.stderr
    assert not (tmp_path / "_build").exists()


def test_a_second_only_build_reuses_its_staging_folder(tmp_path, monkeypatch):
    # the chapters themselves are not executed here (test_params_overlay_reaches_the_chapters does that)
    ran = []
    monkeypatch.setattr(stages, "execute", lambda run, *a, **k: ran.append(list(run)) or {c: 0.0 for c in run})
    monkeypatch.setattr(stages, "finish_notebook", lambda path: None)
    for _ in range(2):  # the second run used to stop on the existing _build/src/_static (FileExistsError)
        out = stages.build("quick", output=str(tmp_path), only=["00_intro"])
    assert ran == [["book/00_intro"], ["book/00_intro"]]
    assert sorted(p.name for p in (out / "src" / "_static").iterdir()) == sorted(p.name for p in (BOOK / "_static").iterdir())
