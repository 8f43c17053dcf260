"""The crane block: every physical input a book parameter (``crane:`` of a parameters file), validated before
anything runs, carried through reproduce, and the paper's numbers context, not claims, on another crane."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import cranelib as cl
from cranelib import book as bu
from cranelib.book import scorecard
from builder.key import ChapterKey
from builder.pages import EXAMPLE, example_section, get_code_page
from cranelib.inputs import CRANE_KEYS, CraneSpec
from cranelib.studies.reproduce import reproduce, run_pipeline

ROOT = Path(__file__).resolve().parents[2]
BOOK = ROOT / "book"
sys.path.insert(0, str(BOOK))
from builder import profiles, sources  # noqa: E402  (book/builder/)

FAST = yaml.safe_load((ROOT / EXAMPLE).read_text())["crane"]


# --------------------------------------------------------------------------- validation
def test_the_block_is_validated_and_normalised():
    assert bu.validate("crane", {}) == {}
    assert bu.validate("crane", {"v": 3, "EI": 5e4}) == {"v": 3.0, "EI": 5e4}
    assert isinstance(bu.validate("crane", {"v": 3})["v"], float)
    assert tuple(bu.params.CRANE_SPECS) == CRANE_KEYS


@pytest.mark.parametrize("value, message", [
    ({"vv": 1.5}, r"unknown key 'vv' of parameter crane \(did you mean 'v'\?\); allowed: L, v, EI"),
    ({"speed": 1.5}, r"unknown key 'speed' of parameter crane; allowed: L, v, EI, m_b, m_c, m_p, l, sigma, theta0"),
    ({"v": -1.5}, r"parameter crane.v = -1.5 is invalid: out of range; allowed: a number > 0 and <= 10"),
    ({"sigma": 0.5}, r"parameter crane.sigma = 0.5 is invalid: out of range; allowed: a number > 0 and <= 0.3"),
    ({"theta0": 2.0}, r"parameter crane.theta0 = 2.0 is invalid: out of range"),
    ({"EI": float("nan")}, r"parameter crane.EI = nan is invalid: not finite"),
    ({"v": "fast"}, r"parameter crane.v = 'fast' is invalid: str is not a number"),
    ({"m_p": True}, r"parameter crane.m_p = True is invalid: bool is not a number"),
    ([1.5], r"parameter crane = \[1.5\] is invalid: list is not a mapping; allowed: a mapping of some of L, v"),
    ("v=1.5", r"parameter crane = 'v=1.5' is invalid: str is not a mapping"),
])
def test_a_bad_block_is_one_line_naming_key_value_and_range(value, message):
    with pytest.raises(bu.ParameterError, match=message) as exc:
        bu.validate("crane", value)
    assert "\n" not in str(exc.value)


def test_a_speed_whose_crossing_is_no_whole_number_of_steps_runs_at_the_rules_step():
    assert CraneSpec.from_mapping({"v": 1.5}).n_steps == 400  # 6 m / 1.5 m/s = 4 s = 400 steps
    bu.check_values({"crane": FAST, "dt": 0.01, "n_modes": 10})
    bu.check_values({"crane": {"v": 0.7}, "dt": 0.01})  # refused before the one rule (tests/inputs/test_crane_spec.py)
    assert bu.check_crane({"v": 0.7}, dt=0.01, n_modes=10).n_steps == 858
    assert bu.validate("crane", {"v": 0.75}) == {"v": 0.75}


def test_the_builder_refuses_a_bad_block_before_anything_runs(tmp_path):
    for text, message in [("crane:\n  vv: 1.5\n", "unknown key 'vv' of parameter crane"),
                          ("crane:\n  v: fast\n", "parameter crane.v = 'fast' is invalid"),
                          ("crane:\n  sigma: 0.9\n", "parameter crane.sigma = 0.9 is invalid")]:
        f = tmp_path / "my.yaml"
        f.write_text(text)
        r = subprocess.run([sys.executable, str(BOOK / "build.py"), "--profile", "quick", "--params", str(f),
                            "--output", str(tmp_path)], capture_output=True, text=True, timeout=120)
        assert r.returncode == 1 and message in r.stderr, r.stderr
        errors = [ln for ln in r.stderr.splitlines() if "book: error" in ln]
        assert len(errors) == 1 and message in errors[0]  # one line
        assert not (tmp_path / "_build" / "src").exists()


def test_the_block_reaches_the_chapters_and_the_profiles_hold_the_papers_crane():
    chapters = sources.toc_chapters(ROOT / "_toc.yml")
    declared = {Path(c).name: sources.declared_parameters(ROOT / f"{c}.ipynb") for c in chapters}
    profile = yaml.safe_load((BOOK / "profiles" / "quick.yaml").read_text())
    assert CraneSpec.from_mapping(profile["crane"]).is_papers  # the profiles state the paper's crane
    out = profiles.chapter_parameters(declared, [("quick", profile), ("fast", {"crane": FAST})])
    takes = [n for n in declared if "crane" in declared[n]]
    assert {"02_simulation", "03_kl_convergence", "04_eigenfunctions", "05_training", "06_prediction",
            "08_scorecard", "11_uq", "12_scale", "explorer"} <= set(takes)
    assert all(out[n]["crane"] == {"v": 1.5} for n in takes)


def test_the_block_is_part_of_the_executed_notebook_key(tmp_path):
    import nbformat
    from nbformat.v4 import new_code_cell, new_notebook

    (tmp_path / "cranelib").mkdir()
    (tmp_path / "cranelib" / "__init__.py").write_text("")
    nb = new_notebook(cells=[new_code_cell("crane: dict = {}", metadata={"tags": ["parameters"]})])
    env = {"python": "3.11", "machine": "x86_64", "lock": "abc", "packages": {}}

    def key(params):
        return ChapterKey.of("02_simulation", nb, params, build_dir="/b/_build", package_root=tmp_path / "cranelib",
                             lock=None, inputs={}, environment=env)

    paper, fast, again = key({"crane": {}}), key({"crane": {"v": 1.5}}), key({"crane": {"v": 1.5}})
    assert paper.key != fast.key and fast.key == again.key
    assert {p for p in paper.parts if paper.parts[p] != fast.parts[p]} == {"parameters"}
    assert nbformat  # the key is computed from the notebook object itself


# --------------------------------------------------------------------------- the chapter's crane
def test_check_records_the_block_and_notes_the_differing_inputs(monkeypatch):
    shown = []
    monkeypatch.setattr("IPython.display.display", lambda obj: shown.append(obj.data))
    ns = {}
    bu.start(ns)
    ns.update(crane={}, dt=0.01)
    bu.declare(ns)
    ns["crane"] = {"v": 1.5, "sigma": 0.05, "L": 6}  # papermill's injected cell
    bu.check(ns, show=False)
    assert bu.chapter_crane() == {"v": 1.5, "sigma": 0.05, "L": 6.0}
    assert bu.crane_sigma() == 0.05
    assert len(shown) == 1 and shown[0].startswith(":::{note}")
    line = shown[0].splitlines()[1]
    assert line.startswith("Built for another crane: v = 1.5 m/s instead of the paper's 0.4 m/s, sigma = 0.05 "
                           "instead of the paper's 0.1.")
    assert "L =" not in line  # equal to the paper's: not named
    assert "context, not claims" in line
    base = bu.check_crane(ns["crane"], dt=0.01, n_modes=4)
    assert (base.v, base.L, base.n_modes, base.EI) == (1.5, 6.0, 4, cl.CraneParams().EI)
    # the paper's crane, given in full or not at all: no note
    bu.start(ns)
    assert bu.chapter_crane() == {} and bu.crane_sigma() == 0.1
    assert bu.crane_note(CraneSpec().block()) == "" and bu.crane_note({}) == ""
    assert bu.crane_note({"v": 0.4}) == ""


def test_monte_carlo_samples_with_the_chapters_scatter(monkeypatch, tmp_path):
    seen = {}

    def fake_sample(n, seed=None, *, mean=None, sigma=None):
        seen.update(sigma=sigma, mean=mean)
        raise RuntimeError("stop")  # the draw is what is checked, not the simulation

    monkeypatch.setattr("cranelib.book.artifacts.sample_inputs", fake_sample)
    ns = {}
    bu.start(ns)
    ns.update(crane={})
    bu.declare(ns)
    ns["crane"] = {"sigma": 0.05, "v": 1.5}
    monkeypatch.setattr("IPython.display.display", lambda obj: None)
    bu.check(ns, show=False)
    base = bu.check_crane(ns["crane"])
    with pytest.raises(RuntimeError, match="stop"):
        bu.monte_carlo(20, 1, base, artifacts_dir=str(tmp_path))
    assert seen["sigma"] == 0.05 and seen["mean"].v == 1.5
    with pytest.raises(RuntimeError, match="stop"):
        bu.monte_carlo(20, 1, base, sigma=0.2, artifacts_dir=str(tmp_path))
    assert seen["sigma"] == 0.2
    bu.start(ns)


def test_the_verdict_says_context_on_another_crane_only(monkeypatch):
    glued = {}
    import importlib

    monkeypatch.setattr(importlib.import_module("cranelib.book.glue"), "glue_text", lambda k, v: glued.update({k: v}))
    monkeypatch.setattr("IPython.display.display", lambda obj: None)
    ns = {}
    bu.start(ns)
    bu.verdict_box("R² = 0.9999, above the paper's 0.9997.")
    assert glued[bu.VERDICT_KEY] == "R² = 0.9999, above the paper's 0.9997."
    ns.update(crane={})
    bu.declare(ns)
    ns["crane"] = {"v": 1.5}
    bu.check(ns, show=False)
    bu.verdict_box("R² = 0.9999, above the paper's 0.9997.")
    assert glued[bu.VERDICT_KEY].endswith("(Built for another crane than the paper's: comparisons with the paper "
                                          "are context.)")
    bu.start(ns)


# --------------------------------------------------------------------------- reproduce and the scorecard
TINY = dict(n_samples=40, n_heldout=5, epochs=3, restarts=1, hidden=(4,), p=3)


def test_reproduce_with_another_crane_uses_it():
    paper = run_pipeline("quick", seed=3, **TINY)
    fast = run_pipeline("quick", seed=3, crane={"v": 1.5, "sigma": 0.05}, **TINY)
    assert paper.t[-1] == pytest.approx(15.0) and fast.t[-1] == pytest.approx(4.0)
    assert fast.curves.shape == (40, 401) and fast.extra["t_half"] == pytest.approx(2.0)
    assert fast.settings["crane"] == {"v": 1.5, "sigma": 0.05} and paper.settings["crane"] == {}
    # the same seed: the same standard normal draws, scaled by the block's sigma
    mu = cl.CraneParams().inputs()
    assert np.allclose((fast.X / mu - 1) / 0.05, (paper.X / mu - 1) / 0.1)
    assert fast.extra["mean_config"]["u_max_mean_config_m"] != paper.extra["mean_config"]["u_max_mean_config_m"]
    rows = fast.network_row_errors("test")  # its distances in the block's sigma
    z = np.abs((fast.X[rows["index"]] / mu - 1) / 0.05).max(axis=1)
    assert np.allclose(rows["z_max"], z)
    from cranelib.studies.reproduce import settings_from

    settings = settings_from({"crane": {"v": 1.5}, "n_samples": 40, "seed": 1, "n_show": 3})
    assert settings == {"crane": {"v": 1.5}, "n_samples": 40}


def test_reproduce_records_the_crane_and_the_scorecard_makes_the_claims_context():
    res = reproduce("quick", seed=3, crane=FAST, **TINY)
    assert res["settings"]["crane"] == {"v": 1.5}
    assert not scorecard.paper_crane(res)
    judged = scorecard.as_judged(res)
    assert all(c["holds"] is None for c in judged["claims"])
    assert [c["holds_criterion"] for c in judged["claims"]] == [c["holds"] for c in res["claims"]]
    assert ("No claim is judged: this run is built for another crane (v = 1.5 m/s instead of the paper's 0.4 m/s), "
            "so every row") in scorecard.scorecard_verdict(judged)
    assert "(v = 1.5 m/s instead of the paper's 0.4 m/s), and the paper's numbers" in scorecard.scorecard_notes(judged)
    assert "· context" in scorecard.scorecard_table(judged) and "✓ holds" not in scorecard.scorecard_table(judged)


@pytest.mark.parametrize("crane, is_claim", [({}, True), (None, True), ({"v": 0.4, "L": 6.0}, True),
                                             ({"v": 1.5}, False), ({"sigma": 0.2}, False), ({"m_p": 50.0}, False)])
def test_claim_or_context_is_decided_by_the_crane(crane, is_claim):
    claims = [{"id": "r2_heldout", "statement": "s", "paper": 0.9997, "value": 0.9999, "holds": True},
              {"id": "sim_time_1000_s", "statement": "s", "paper": 60, "value": 0.5, "holds": True},
              {"id": "nn_mse_val", "statement": "s", "paper": 1e-5, "value": 1e-3, "holds": False},
              {"id": "u_max_mean_config_m", "statement": "s", "paper": None, "value": 0.01, "holds": None}]
    results = {"settings": {"crane": crane}, "claims": claims}
    assert scorecard.paper_crane(results) is is_claim
    judged = scorecard.as_judged(results)
    verdict = scorecard.scorecard_verdict(judged)
    if is_claim:
        assert judged is results and verdict == ("1 of the 2 claims hold; 1 row is context, and the time is set apart (a measurement, "
                                                  "not a claim).")
        assert "another crane" not in scorecard.scorecard_notes(judged)
    else:
        assert all(c["holds"] is None for c in judged["claims"]) and verdict.startswith("No claim is judged")
        assert scorecard.scorecard_notes(judged).startswith("* Every row is context")
        assert results["claims"][2]["holds"] is False  # the original is left alone


def test_results_without_a_crane_are_the_papers():
    assert scorecard.paper_crane({"settings": {}, "claims": []})
    assert scorecard.paper_crane({"claims": []})


# --------------------------------------------------------------------------- the worked example
def test_the_get_code_page_shows_the_worked_example():
    assert FAST == {"v": 1.5}
    text = example_section((ROOT / EXAMPLE).read_text(), ["02_simulation", "08_scorecard"], ["10_surrogates"])
    assert f"make book PARAMS={EXAMPLE}" in text and "crane:\n  v: 1.5" in text
    assert "(`02_simulation`, `08_scorecard`); the others (`10_surrogates`) use the paper's crane" in text
    page = get_code_page("https://example.org/c", {"02_simulation": 3.0}, "quick", None, text)
    assert page.rstrip().endswith(text.rstrip())
    assert "## A worked example" not in get_code_page("", {}, "quick")


@pytest.mark.slow
def test_a_chapter_built_for_another_crane_notes_it_and_uses_it(tmp_path):
    import nbformat
    import papermill as pm

    out = tmp_path / "out.ipynb"
    pm.execute_notebook(str(BOOK / "02_simulation.ipynb"), str(out), parameters={"n_samples": 20, "crane": FAST},
                        kernel_name="python3", progress_bar=False, cwd=str(tmp_path))
    nb = nbformat.read(out, as_version=4)
    outputs = [o for c in nb.cells for o in c.get("outputs", [])]
    notes = [o["data"]["text/markdown"] for o in outputs if "Built for another crane" in
             str(o.get("data", {}).get("text/markdown", ""))]
    assert len(notes) == 1 and "v = 1.5 m/s instead of the paper's 0.4 m/s" in notes[0] and "context, not claims" in notes[0]
    glued = {o["metadata"]["scrapbook"]["name"]: o["data"]["application/papermill.record/text/plain"]
             for o in outputs if o.get("metadata", {}).get("scrapbook")}
    assert float(glued["t_end"]) == pytest.approx(4.0) and int(glued["n_steps"]) == 400  # the base is that crane
    assert glued[bu.VERDICT_KEY].strip("'\"").endswith("comparisons with the paper are context.)")
