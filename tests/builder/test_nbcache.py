"""The builder's executed-notebook cache (book/builder/cache.py and its use in the builder), on small fake
chapters: no chapter is executed."""

from __future__ import annotations

import json
import os
import random
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook, new_output

from builder import cache as nbcache  # noqa: E402  (book/builder/, on the path by tests/conftest.py)
from builder import key as cachekey  # noqa: E402
from builder.cache import BuildCache, NotebookCache  # noqa: E402
from builder.key import ChapterKey  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "book"))
from builder import chapter, schedule, sources  # noqa: E402  (book/builder/)

ENV = {"python": "3.11", "machine": "x86_64", "lock": "abc", "packages": {"numpy": "2.0"}}


def _chapter(code=("x = 1",), prose=("# Title", "Some prose."), params="n: int = 3", tags=()):
    cells = [new_markdown_cell(prose[0]), new_code_cell(params, metadata={"tags": ["parameters"]})]
    cells += [new_code_cell(src, metadata={"tags": list(tags)}) for src in code]
    cells += [new_markdown_cell(p) for p in prose[1:]]
    return new_notebook(cells=cells, metadata={"kernelspec": {"name": "python3", "display_name": "Python 3"}})


def _package(root: Path) -> Path:
    pkg = root / "cranelib"
    for rel, text in {"__init__.py": "", "physics/solve.py": "def f(): return 1\n",
                      "book/chapters/ch10_x.py": "A = 1\n", "book/chapters/ch11_y.py": "B = 2\n",
                      "book/chapters/__init__.py": ""}.items():
        (pkg / rel).parent.mkdir(parents=True, exist_ok=True)
        (pkg / rel).write_text(text)
    return pkg


def _key(nb, pkg, params=None, inputs=None, env=ENV, build_dir="/b/_build", stem="10_x"):
    return ChapterKey.of(stem, nb, {"n": 3} if params is None else params, build_dir=build_dir, package_root=pkg,
                         lock=None, inputs=inputs or {}, environment=env)


# ------------------------------------------------------------------------------------------- the key
def test_the_key_is_stable_and_survives_a_round_trip(tmp_path):
    pkg = _package(tmp_path)
    nb = _chapter(code=("from cranelib.book.chapters import ch10_x as ch",))
    path = tmp_path / "c.ipynb"
    nbformat.write(nb, path)
    a, b = _key(nb, pkg), _key(nbformat.read(path, as_version=4), pkg)
    assert a.key == b.key and a.parts == b.parts and len(a.key) == 64


IMPORT = "from cranelib.book.chapters import ch10_x as ch\n"


# each change: (what it does to the notebook/package/params, the key parts it must change; () = none)
def _edits():
    return {
        "code edited": (lambda c: c.update(code=(IMPORT + "x = 2",)), {"code"}),
        "code cell added": (lambda c: c.update(code=(IMPORT + "x = 1", "y = 2")), {"code"}),
        "parameter value": (lambda c: c.update(params={"n": 4}), {"parameters"}),
        "parameter added": (lambda c: c.update(params={"n": 3, "m": 1}), {"parameters"}),
        "package file edited": (lambda c: (c["pkg"] / "physics/solve.py").write_text("def f(): return 2\n"),
                                {"package"}),
        "package file added": (lambda c: (c["pkg"] / "physics/new.py").write_text("Z = 0\n"), {"package"}),
        "own sentence module": (lambda c: (c["pkg"] / "book/chapters/ch10_x.py").write_text("A = 2\n"), {"package"}),
        "environment": (lambda c: c.update(env={**ENV, "packages": {"numpy": "2.1"}}), {"environment"}),
        "input file": (lambda c: c.update(inputs={"surrogate.npz": "f00"}), {"inputs"}),
        "prose edited": (lambda c: c.update(prose=("# Title", "Other prose.")), set()),
        "prose cell added": (lambda c: c.update(prose=("# Title", "Some prose.", "More.")), set()),
        "tags changed": (lambda c: c.update(tags=("hide-input",)), set()),
        "other chapter's module": (lambda c: (c["pkg"] / "book/chapters/ch11_y.py").write_text("B = 3\n"), set()),
        "compiled cache": (lambda c: (c["pkg"] / "physics/__pycache__").mkdir() or
                           (c["pkg"] / "physics/__pycache__/solve.cpython-311.py").write_text("junk"), set()),
        "build folder moved": (lambda c: c.update(params={"n": 3, "artifacts_dir": "/elsewhere/_build/artifacts"},
                                                  build_dir="/elsewhere/_build"), set()),
    }


@pytest.mark.parametrize("edit", list(_edits()))
def test_the_key_changes_when_and_only_when_an_input_of_the_numbers_changes(tmp_path, edit):
    pkg = _package(tmp_path)
    base = dict(code=(IMPORT + "x = 1",), prose=("# Title", "Some prose."),
                tags=(), params={"n": 3}, env=ENV, inputs={"surrogate.npz": "e00"}, build_dir="/b/_build", pkg=pkg)
    if edit == "build folder moved":
        base["params"] = {"n": 3, "artifacts_dir": "/b/_build/artifacts"}

    def key_of(c):
        nb = _chapter(code=c["code"], prose=c["prose"], tags=c["tags"])
        return _key(nb, pkg, c["params"], c["inputs"], c["env"], c["build_dir"])

    before = key_of(base)
    change, parts = _edits()[edit]
    after_cfg = dict(base)
    change(after_cfg)
    after = key_of(after_cfg)
    assert {p for p in before.parts if before.parts[p] != after.parts[p]} == parts
    assert (before.key != after.key) == bool(parts)
    if edit.startswith("prose") or edit == "tags changed":
        assert before.render != after.render  # what triggers the splice


def test_random_edits_change_the_key_exactly_when_code_or_parameters_change(tmp_path):
    """Property over seeded random notebooks: an edit of prose never changes the key, one of code or a
    parameter always does."""
    pkg = _package(tmp_path)
    rng = random.Random(2023)
    for _ in range(60):
        code = tuple(f"v{i} = {rng.randint(0, 9)}" for i in range(rng.randint(1, 4)))
        prose = tuple(f"prose {rng.random()}" for _ in range(rng.randint(1, 4)))
        params = {"n": rng.randint(1, 5)}
        k0 = _key(_chapter(code, prose), pkg, params)
        what = rng.choice(["prose", "code", "param"])
        if what == "prose":
            i = rng.randrange(len(prose))
            prose = prose[:i] + (prose[i] + " edited",) + prose[i + 1:]
        elif what == "code":
            i = rng.randrange(len(code))
            code = code[:i] + (code[i] + " + 1",) + code[i + 1:]
        else:
            params = {"n": params["n"] + rng.randint(1, 3)}
        k1 = _key(_chapter(code, prose), pkg, params)
        assert (k0.key != k1.key) == (what != "prose"), what


def test_chapter_modules_follow_mentions_and_imports(tmp_path):
    pkg = _package(tmp_path)
    (pkg / "book/chapters/ch10_x.py").write_text("from .ch11_y import B\n")
    assert cachekey.chapter_modules(["from cranelib.book.chapters import ch10_x as ch"], pkg) == [
        "cranelib/book/chapters/ch10_x.py", "cranelib/book/chapters/ch11_y.py"]
    assert cachekey.chapter_modules(["x = 1  # ch99_missing"], pkg) == []


def test_describe_changes_names_what_changed(tmp_path):
    pkg = _package(tmp_path)
    old = _key(_chapter(), pkg, {"n": 3, "seed": 1})
    rec = {"format": cachekey.CACHE_FORMAT, "parts": old.parts, "details": old.details}
    assert cachekey.describe_changes(None, old) == "no cached run"
    assert cachekey.describe_changes(rec, _key(_chapter(), pkg, {"n": 4, "seed": 1})) == "parameters changed (n: 3 -> 4)"
    (pkg / "physics/solve.py").write_text("changed\n")
    assert cachekey.describe_changes(rec, _key(_chapter(), pkg, {"n": 3, "seed": 1})) == \
        "cranelib changed (cranelib/physics/solve.py)"
    new = _key(_chapter(code=("x = 5",)), pkg, {"n": 3, "seed": 1}, env={**ENV, "python": "3.12"})
    assert cachekey.describe_changes(rec, new) == "code cells changed; cranelib changed (cranelib/physics/solve.py); " \
                                                 "environment changed (python)"
    assert cachekey.describe_changes({**rec, "format": -1}, new) == "the cache format changed"


# ------------------------------------------------------------------------------------------- the store
def _executed(nb):
    """``nb`` as papermill would leave it: an injected cell after the parameters, outputs on every code cell."""
    out = nbformat.from_dict(json.loads(nbformat.writes(nb)))
    i = next(j for j, c in enumerate(out.cells) if "parameters" in c.metadata.get("tags", []))
    out.cells.insert(i + 1, new_code_cell("n = 4", metadata={"tags": ["injected-parameters"]}))
    for k, c in enumerate(out.cells):
        if c.cell_type == "code":
            c.outputs = [new_output("stream", name="stdout", text=f"out {k}\n")]
            c.execution_count = k
    out.metadata["papermill"] = {"duration": 1.5, "start_time": "2026-01-01T00:00:00"}
    return out


def _stored(tmp_path, nb, key, artifacts=None):
    path = tmp_path / "run.ipynb"
    nbformat.write(_executed(nb), path)
    return NotebookCache(tmp_path / "cache").store(key, path, artifacts or {}, 1.5)


def test_store_then_lookup_hits_and_splices_the_new_prose(tmp_path):
    pkg = _package(tmp_path)
    nb = _chapter()
    key = _key(nb, pkg)
    cache = NotebookCache(tmp_path / "cache")
    assert not cache.lookup(key).hit and cache.lookup(key).why == "no cached run"
    entry = _stored(tmp_path, nb, key)
    assert sorted(p.name for p in entry.iterdir()) == ["entry.json", "notebook.ipynb"]
    look = cache.lookup(key)
    assert look.hit and not look.prose_changed
    edited = _chapter(prose=("# Title", "Rewritten prose."))
    look = cache.lookup(_key(edited, pkg))
    assert look.hit and look.prose_changed
    cache.restore(look.entry, edited, tmp_path / "src" / "c.ipynb", tmp_path / "art")
    got = nbformat.read(tmp_path / "src" / "c.ipynb", as_version=4)
    assert [c.source for c in got.cells if c.cell_type == "markdown"] == ["# Title", "Rewritten prose."]
    assert [c.metadata.get("tags") for c in got.cells if c.cell_type == "code"] == [
        ["parameters"], ["injected-parameters"], []]
    assert [c.outputs[0]["text"] for c in got.cells if c.cell_type == "code"] == ["out 1\n", "out 2\n", "out 3\n"]
    assert got.metadata["cranelib_cache"]["reused"] and got.metadata["papermill"]["duration"] == 1.5
    nbformat.validate(got)


def test_splice_refuses_other_code():
    with pytest.raises(ValueError, match="code cells"):
        nbcache.splice(_chapter(code=("x = 2",)), _executed(_chapter()))


def test_an_interrupted_store_leaves_no_entry(tmp_path, monkeypatch):
    pkg = _package(tmp_path)
    nb = _chapter()
    key = _key(nb, pkg)

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(nbcache, "write_json_atomic", interrupted)  # after the notebook was copied
    with pytest.raises(KeyboardInterrupt):
        _stored(tmp_path, nb, key)
    folder = tmp_path / "cache" / "10_x"
    assert list(folder.iterdir()) == []  # neither an entry nor its temporary folder
    assert not NotebookCache(tmp_path / "cache").lookup(key).hit


def test_a_killed_store_is_ignored_and_cleaned_up(tmp_path):
    pkg = _package(tmp_path)
    key = _key(_chapter(), pkg)
    folder = tmp_path / "cache" / "10_x"
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()  # a process id that is gone
    dead = folder / f".tmp-{key.key[:20]}-{proc.pid}-deadbeef"
    alive = folder / f".tmp-{key.key[:20]}-{os.getppid()}-cafecafe"  # a writer still running
    for d in (dead, alive):
        d.mkdir(parents=True)
        (d / "notebook.ipynb").write_text("half")
    cache = NotebookCache(tmp_path / "cache")
    assert not cache.lookup(key).hit and cache.entries("10_x") == []
    assert cache.remove_stale() == [dead]
    assert not dead.exists() and alive.exists()


def test_a_damaged_entry_misses(tmp_path):
    pkg = _package(tmp_path)
    key = _key(_chapter(), pkg)
    entry = _stored(tmp_path, _chapter(), key)
    (entry / "notebook.ipynb").unlink()
    assert not NotebookCache(tmp_path / "cache").lookup(key).hit


def _damaged(entry: Path, how: str) -> None:
    """Damage a stored entry: an output's text edited (still valid JSON), a file truncated, an artifact edited."""
    nb_path = entry / "notebook.ipynb"
    if how == "edited notebook":
        nb = json.loads(nb_path.read_text())
        cell = next(c for c in nb["cells"] if c["cell_type"] == "code" and c.get("outputs"))
        cell["outputs"][0]["text"] = ["out 1 (edited)\n"]
        nb_path.write_text(json.dumps(nb))
    elif how == "truncated notebook":
        nb_path.write_bytes(nb_path.read_bytes()[:100])
    elif how == "truncated entry.json":
        (entry / "entry.json").write_bytes((entry / "entry.json").read_bytes()[:100])
    elif how == "edited artifact":
        (entry / "artifacts" / "surrogate.npz").write_bytes(b"not the trained one")
    elif how == "missing artifact":
        (entry / "artifacts" / "surrogate.npz").unlink()


@pytest.mark.parametrize("how, named", [
    ("edited notebook", "notebook.ipynb does not match the SHA-256 recorded in entry.json"),
    ("truncated notebook", "notebook.ipynb does not match the SHA-256 recorded in entry.json"),
    ("truncated entry.json", "entry.json is unreadable: JSONDecodeError"),
    ("edited artifact", "artifacts/surrogate.npz does not match the SHA-256 recorded in entry.json"),
    ("missing artifact", "artifacts/surrogate.npz is missing")])
def test_a_damaged_entry_is_named_dropped_and_missed(tmp_path, how, named):
    """Every file an entry serves is checked against the digest entry.json records: an altered notebook (valid
    JSON, one output changed) was served as "reused"; a truncated notebook or entry.json crashed the build."""
    pkg = _package(tmp_path)
    key = _key(_chapter(), pkg)
    art = tmp_path / "art"
    art.mkdir()
    (art / "surrogate.npz").write_bytes(b"trained")
    entry = _stored(tmp_path, _chapter(), key, {"surrogate.npz": art / "surrogate.npz"})
    cache = NotebookCache(tmp_path / "cache")
    assert cache.lookup(key).hit and cache.damage(entry)[1] is None
    _damaged(entry, how)
    look = cache.lookup(key)
    assert not look.hit and named in look.why and f"the cached run 10_x/{entry.name} was damaged" in look.why, look.why
    assert not entry.exists()  # dropped: the next store writes a sound one
    assert cache.lookup(key).why == "no cached run"


@pytest.mark.parametrize("how", ["edited notebook", "truncated notebook", "truncated entry.json", "edited artifact"])
def test_the_build_executes_a_chapter_whose_cached_run_is_damaged(tmp_path, monkeypatch, capsys, how):
    """The builder's view: the damaged chapter is executed again, the line says why, the fresh run is stored
    and reused next time; the sound consumer is reused (its input, the surrogate, is the same)."""
    repo = _repo(tmp_path)
    _run_build(tmp_path, repo, monkeypatch, capsys)
    entry = next((tmp_path / "out" / "_build" / "cache" / "05_training").iterdir())
    _damaged(entry, how)
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == ["book/05_training"], lines
    line = next(ln for ln in lines if "05_training: executed" in ln)
    assert f"(the cached run 05_training/{entry.name} was damaged (" in line, line
    assert any("06_prediction: reused" in ln for ln in lines), lines
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == [] and sum(": reused (key " in ln for ln in lines) == 2, lines


def test_prune_keeps_the_newest_entries(tmp_path):
    pkg = _package(tmp_path)
    keys = [_key(_chapter(), pkg, {"n": n}) for n in range(nbcache.KEEP + 2)]
    for k in keys:
        _stored(tmp_path, _chapter(), k)
    cache = NotebookCache(tmp_path / "cache")
    assert [e.name for e, _ in cache.entries("10_x")] == [k.key[:20] for k in reversed(keys)][: nbcache.KEEP]
    assert cache.lookup(keys[-1]).hit and not cache.lookup(keys[0]).hit
    assert "parameters changed (n: 5 -> 0)" == cache.lookup(keys[0]).why


def test_produced_artifacts_are_kept_and_restored(tmp_path):
    pkg = _package(tmp_path)
    art = tmp_path / "art"
    art.mkdir()
    (art / "surrogate.npz").write_bytes(b"trained")
    key = _key(_chapter(), pkg)
    entry = _stored(tmp_path, _chapter(), key, {"surrogate.npz": art / "surrogate.npz"})
    (art / "surrogate.npz").write_bytes(b"another profile's surrogate")
    cache = NotebookCache(tmp_path / "cache")
    assert cache.restore(entry, _chapter(), tmp_path / "src" / "c.ipynb", art) == ["surrogate.npz"]
    assert (art / "surrogate.npz").read_bytes() == b"trained"
    assert cache.restore(entry, _chapter(), tmp_path / "src" / "c.ipynb", art) == []  # already in place


# ------------------------------------------------------------------------------------------- the builder
def _repo(tmp_path):
    """A fake repository: a producer chapter (writes the surrogate), a consumer reading it, and the package."""
    repo = tmp_path / "repo"
    _package(repo)
    (repo / "environment").mkdir()
    (repo / "environment" / "requirements.txt").write_text("numpy==2.0\n")
    (repo / "book").mkdir()
    nbformat.write(_chapter(code=("save()",), params="surrogate_path: str = ''"), repo / "book" / "05_training.ipynb")
    nbformat.write(_chapter(code=("load()",), params="surrogate_path: str = ''"), repo / "book" / "06_prediction.ipynb")
    return repo


def _run_build(tmp_path, repo, monkeypatch, capsys, surrogate=b"trained", reuse=True):
    """One execute() of the fake book with a fake papermill; returns (printed lines, chapters run)."""
    out = tmp_path / "out" / "_build"
    art, src, logs = out / "artifacts", out / "src", out / "logs"
    for d in (art, src, logs):
        d.mkdir(parents=True, exist_ok=True)
    ran = []

    def fake_run(stem, p, src_dir, logs_, cwd, live):
        ran.append(stem)
        if stem.endswith("05_training"):
            (art / "surrogate.npz").write_bytes(surrogate)
        nb = nbformat.read(repo / f"{stem}.ipynb", as_version=4)
        (src_dir / f"{stem}.ipynb").parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(_executed(nb), src_dir / f"{stem}.ipynb")
        return 2.0

    monkeypatch.setattr(schedule, "run_chapter", fake_run)
    chapters = ["book/05_training", "book/06_prediction"]
    params = {c: {"surrogate_path": str(art / "surrogate.npz")} for c in chapters}
    cache = BuildCache(out / "cache", repo=repo, build_dir=out, artifacts=art, record={"chapters": {}},
                       producers=schedule.PRODUCERS, artifact_files=schedule.ARTIFACT_FILES, reuse=reuse)
    capsys.readouterr()
    schedule.execute(chapters, params, src, logs, art, 1, cache=cache)  # one job: every line printed
    return capsys.readouterr().out.splitlines(), ran


def test_the_build_says_what_it_executed_and_reused_and_why(tmp_path, monkeypatch, capsys):
    repo = _repo(tmp_path)
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == ["book/05_training", "book/06_prediction"]
    assert any("05_training: executed in 2.0 s (no cached run)" in ln for ln in lines), lines
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == []
    reused = [ln for ln in lines if ": reused (key " in ln]
    assert len(reused) == 2 and all("code, parameters, package, environment and inputs unchanged" in ln
                                    for ln in reused), lines
    # a prose edit in the consumer: still nothing executed
    nbformat.write(_chapter(code=("load()",), params="surrogate_path: str = ''", prose=("# T", "New words.")),
                   repo / "book" / "06_prediction.ipynb")
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == [] and any("06_prediction: reused" in ln and "prose changed" in ln for ln in lines), lines
    # a code edit in the producer: it runs, writes another surrogate, so the consumer's input changed
    nbformat.write(_chapter(code=("save(better=True)",), params="surrogate_path: str = ''"),
                   repo / "book" / "05_training.ipynb")
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys, surrogate=b"trained better")
    assert ran == ["book/05_training", "book/06_prediction"]
    assert any("05_training: executed" in ln and "(code cells changed)" in ln for ln in lines), lines
    assert any("06_prediction: executed" in ln and "(inputs changed (surrogate.npz))" in ln for ln in lines), lines
    # --no-cache executes everything
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys, surrogate=b"trained better", reuse=False)
    assert len(ran) == 2 and any("--no-cache" in ln for ln in lines)


def test_a_reused_producer_puts_its_artifacts_back(tmp_path, monkeypatch, capsys):
    repo = _repo(tmp_path)
    _run_build(tmp_path, repo, monkeypatch, capsys)
    art = tmp_path / "out" / "_build" / "artifacts"
    (art / "surrogate.npz").write_bytes(b"a quick build's surrogate")  # e.g. another profile ran meanwhile
    lines, ran = _run_build(tmp_path, repo, monkeypatch, capsys)
    assert ran == [] and (art / "surrogate.npz").read_bytes() == b"trained"
    assert any("05_training: reused" in ln and "restored surrogate.npz" in ln for ln in lines), lines


def test_the_book_chapters_have_keys(tmp_path):
    """The real chapters: every key computes, and chapter 10 depends on its own sentences only."""
    out = tmp_path / "_build"
    cache = BuildCache(out / "cache", repo=ROOT, build_dir=out, artifacts=out / "artifacts", record={"chapters": {}},
                       producers=schedule.PRODUCERS, artifact_files=schedule.ARTIFACT_FILES)
    for stem in sources.toc_chapters(ROOT / "_toc.yml"):
        k = cache.key(stem, {})
        mine = [f for f in k.details["package"] if f.startswith("cranelib/book/chapters/ch")]
        if stem == "book/10_surrogates":
            assert mine == ["cranelib/book/chapters/ch10_surrogates.py"]
        if stem == "book/00_intro":
            assert "build.json" in k.details["inputs"]
    shutil.rmtree(tmp_path, ignore_errors=True)


def test_ready_chapters_start_longest_first_by_the_last_build_or_the_measured_hints(tmp_path, monkeypatch):
    """Scheduling only: with one job the run order shows the start order. No earlier times: the hint table
    (chapter 10 first); with the last build's times in logs/timings.json: those; a consumer still waits for
    its producer."""
    import json as _json

    logs = tmp_path / "logs"
    logs.mkdir()
    chapters = ["book/00_intro", "book/05_training", "book/06_prediction", "book/10_surrogates", "book/12_scale"]
    params = {c: {} for c in chapters}
    params["book/06_prediction"] = {"surrogate_path": "x"}
    ran = []
    monkeypatch.setattr(schedule, "run_chapter", lambda stem, *a: ran.append(stem) or 1.0)
    schedule.execute(chapters, params, tmp_path, logs, tmp_path, 1)
    assert ran == ["book/10_surrogates", "book/12_scale", "book/00_intro", "book/05_training", "book/06_prediction"]
    (logs / "timings.json").write_text(_json.dumps({"chapters": {"book/06_prediction": 50.0, "book/00_intro": 9.0,
                                                                 "book/10_surrogates": 0.0}}))
    expected = schedule.expected_seconds(chapters, logs)
    assert expected["book/10_surrogates"] == schedule.EXPECTED_SECONDS["10_surrogates"]  # a reused chapter's 0: no time
    ran.clear()
    schedule.execute(chapters, params, tmp_path, logs, tmp_path, 1)  # 05 carries its consumer's 50 s, ahead of 00's 9
    assert ran == ["book/10_surrogates", "book/12_scale", "book/05_training", "book/06_prediction", "book/00_intro"]
    (logs / "timings.json").write_text(_json.dumps({"chapters": {"book/00_intro": 900.0}}))
    ran.clear()
    schedule.execute(chapters, params, tmp_path, logs, tmp_path, 1)
    assert ran[0] == "book/00_intro"
    # a short producer of a long consumer starts before a chapter longer than itself: 5 + 700 > 600
    (logs / "timings.json").write_text(_json.dumps({"chapters": {"book/05_training": 5.0, "book/06_prediction": 700.0}}))
    ran.clear()
    schedule.execute(chapters, params, tmp_path, logs, tmp_path, 1)
    assert ran[:2] == ["book/05_training", "book/06_prediction"] and ran[2] == "book/10_surrogates"


def test_a_chapter_s_cpu_time_counts_the_processes_it_waited_for():
    """The build's CPU record of a chapter includes a grandchild that its child waited for (the replicates'
    worker processes, a Dask cluster); it is CPU time, not wall time (the grandchild burns 0.3 s of CPU)."""
    burn = ("import time\nt = time.process_time()\nwhile time.process_time() - t < 0.3:\n    pass\n")
    child = f"import subprocess, sys\nsubprocess.run([sys.executable, '-c', {burn!r}], check=True)\n"
    proc = subprocess.Popen([sys.executable, "-c", child])
    assert chapter._wait_counting_cpu(proc, "book/zz_probe") == 0
    cpu = chapter.CPU_SECONDS.pop("book/zz_probe")
    assert cpu["user"] + cpu["system"] >= 0.3
    proc = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    assert chapter._wait_counting_cpu(proc, "book/zz_probe") == 3 and proc.returncode == 3
    chapter.CPU_SECONDS.pop("book/zz_probe")
