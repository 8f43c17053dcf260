"""A Ctrl-C of the book build, sent on purpose into each window where it once could hang: while a finished
chapter is being stored, while the next chapter starts, and beside a chapter that left a process holding its
output. The builder (book/builder/: its scheduler, chapter runs, cache and exit report, unchanged) runs in a
subprocess on small fake chapters: a fake papermill (the only stand-in) writes the executed notebook and then
works for ``seconds``. The signal is sent by the builder's own process at the chosen moment, so no test relies
on timing; each must see exit 130 within a second of the window's end, no process of the chapters left, and only the
finished chapters stored."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import nbformat
import pytest
from nbformat.v4 import new_code_cell, new_notebook

ROOT = Path(__file__).resolve().parents[2]

#: The fake papermill: argv nb_in nb_out params.yaml cwd. It writes the executed notebook (the source with an
#: output) at once, then works for the ``seconds`` of its parameters; ``orphan: true`` first leaves a
#: grandchild that is no longer its descendant (a double fork), holding its output and working for 60 s.
FAKE_PAPERMILL = textwrap.dedent("""
    import os, sys, time
    import nbformat, yaml
    from nbformat.v4 import new_output
    nb_in, nb_out, pfile, cwd = sys.argv[1:5]
    params = yaml.safe_load(open(pfile))
    os.chdir(cwd)
    nb = nbformat.read(os.path.join(os.environ["FAKE_REPO"], os.path.relpath(nb_in, os.environ["BUILDER_ROOT"])),
                       as_version=4)
    for c in nb.cells:
        if c.cell_type == "code":
            c.outputs = [new_output("stream", name="stdout", text="ran\\n")]
    nbformat.write(nb, nb_out)
    print("fake chapter started", flush=True)
    if params.get("orphan") and os.fork() == 0:
        if os.fork() == 0:  # the grandchild, reparented once its parent exits: papermill's descendant no more
            time.sleep(0.2)
            open(os.path.join(cwd, "..", "orphan-ready"), "w").close()
            time.sleep(60)
        os._exit(0)
    time.sleep(params["seconds"])
    sys.exit(params.get("exit", 0))
""")

#: The harness: one execute() of the builder with the fake papermill, the signal sent from the chosen window.
HARNESS = textwrap.dedent("""
    import os, signal, sys, time
    from pathlib import Path
    sys.path.insert(0, os.path.join(os.environ["BUILDER_ROOT"], "book"))
    from builder import cache as bcache, chapter, schedule, stages

    tmp, window, jobs = Path(sys.argv[1]), sys.argv[2], int(sys.argv[3])
    chapters = sys.argv[4].split(",")
    seconds = dict(zip(chapters, map(float, sys.argv[5].split(","))))
    fake = str(tmp / "fake_papermill.py")
    chapter.papermill_command = lambda nb_in, nb_out, pfile, cwd: [sys.executable, fake, str(nb_in), str(nb_out),
                                                                   str(pfile), str(cwd)]

    def interrupt():  # a terminal's Ctrl-C, from inside the chosen window; when the window closed, for the test
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.5)  # the window stays open: the signal arrives inside it
        (tmp / "window-closed").write_text(repr(time.monotonic()))

    def started(path, text, within=20.0):  # the other chapter is running (and, for "orphan", has left its orphan)
        t0 = time.monotonic()
        while not (path.exists() and text in path.read_text()) and time.monotonic() - t0 < within:
            time.sleep(0.02)

    if window in ("store", "orphan"):  # a finished chapter is being stored
        store = bcache.BuildCache.store
        def storing(self, *a, **k):
            started(tmp / "_build" / "logs" / "b.log", "fake chapter started")
            if window == "orphan":
                started(tmp / "orphan-ready", "")
            interrupt()
            return store(self, *a, **k)
        bcache.BuildCache.store = storing
    elif window == "start":  # the next chapter is starting
        run = schedule.run_chapter
        def starting(stem, *a, **k):
            if stem == chapters[-1]:
                interrupt()
            return run(stem, *a, **k)
        schedule.run_chapter = starting
    elif window == "fail":  # no signal: chapter a fails while b runs
        run = schedule.run_chapter
        def failing(stem, *a, **k):
            try:
                return run(stem, *a, **k)
            finally:
                (tmp / "window-closed").write_text(repr(time.monotonic()))
        schedule.run_chapter = failing

    out = tmp / "_build"
    src, logs, art, work = out / "src", out / "logs", out / "artifacts", tmp / "work"
    for d in (src, logs, art, work):
        d.mkdir(parents=True, exist_ok=True)
    params = {c: {"seconds": seconds[c], "orphan": window == "orphan" and seconds[c] > 1,
                  "exit": int(window == "fail" and seconds[c] < 1)} for c in chapters}
    cache = bcache.BuildCache(out / "cache", repo=os.environ["FAKE_REPO"], build_dir=out, artifacts=art,
                              record={"chapters": {}}, producers={}, artifact_files={})
    stages.leave(stages.reporting(lambda: schedule.execute(chapters, params, src, logs, work, jobs, cache=cache)))
""")


def _processes_in(folder: Path) -> list[str]:
    """The processes whose working folder is inside ``folder`` (the fake chapters and what they left)."""
    out = []
    for d in Path("/proc").iterdir():
        try:
            if d.name.isdigit() and Path(os.readlink(d / "cwd")).is_relative_to(folder):
                cmdline = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                out.append(f"{d.name}: {cmdline[:100]}")
        except OSError:
            pass
    return out


def _interrupted_build(tmp_path, window: str, jobs: int, seconds: dict) -> tuple[subprocess.CompletedProcess, float]:
    """Run the harness; return its result and the seconds from the end of the window (the signal was sent at its
    start, 0.5 s before) to the builder's exit."""
    repo = tmp_path / "repo"
    for stem in seconds:
        (repo / stem).parent.mkdir(parents=True, exist_ok=True)
        nb = new_notebook(cells=[new_code_cell("seconds: float = 1.0\norphan: bool = False",
                                               metadata={"tags": ["parameters"]}), new_code_cell(f"print({stem!r})")],
                          metadata={"kernelspec": {"name": "python3", "display_name": "Python 3"}})
        nbformat.write(nb, repo / f"{stem}.ipynb")
    (repo / "cranelib").mkdir()
    (tmp_path / "fake_papermill.py").write_text(FAKE_PAPERMILL)
    (tmp_path / "harness.py").write_text(HARNESS)
    env = dict(os.environ, BUILDER_ROOT=str(ROOT), FAKE_REPO=str(repo),
               PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    cmd = [sys.executable, str(tmp_path / "harness.py"), str(tmp_path), window, str(jobs), ",".join(seconds),
           ",".join(str(s) for s in seconds.values())]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         start_new_session=True)
    try:
        out, err = p.communicate(timeout=40)  # a hang waits for the 60 s chapter (or the orphan)
        ended = time.monotonic()
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, 9)
        out, err = p.communicate()
        pytest.fail(f"the builder did not exit within 40 s of the Ctrl-C sent while {window}:\n{out[-2000:]}\n"
                    f"{err[-2000:]}")
    finally:
        for line in _processes_in(tmp_path / "work"):  # clean up whatever a failed run left
            try:
                os.kill(int(line.split(":")[0]), 9)
            except OSError:
                pass
    closed = float((tmp_path / "window-closed").read_text())
    return subprocess.CompletedProcess(cmd, p.returncode, out, err), ended - closed


def _check_stopped(tmp_path, r, answered, finished: set, stopped: set):
    from builder.stages import INTERRUPTED

    assert r.returncode == 130, (r.stdout[-2000:], r.stderr[-3000:])
    assert r.stderr.strip().splitlines()[-1] == INTERRUPTED and "Traceback" not in r.stderr, r.stderr
    assert answered <= 1.0, f"Ctrl-C answered after {answered:.2f} s"
    time.sleep(0.2)  # for init to reap them
    assert not _processes_in(tmp_path / "work"), _processes_in(tmp_path / "work")
    executed = {c for c in finished | stopped if f"{c}: executed" in r.stdout}
    stored = {d.name for d in (tmp_path / "_build" / "cache").glob("*") if any(d.rglob("notebook.ipynb"))}
    assert executed == finished and stored == {Path(c).name for c in finished}, (executed, stored, r.stdout)


def test_a_ctrl_c_while_a_finished_chapter_is_stored_keeps_it_and_stops_the_other(tmp_path):
    """Chapter a has finished and is being stored when the signal comes, b is running (60 s): the store
    completes (a is kept, and said executed), b is stopped at once."""
    r, answered = _interrupted_build(tmp_path, "store", 2, {"book/a": 0.2, "book/b": 60})
    _check_stopped(tmp_path, r, answered, {"book/a"}, {"book/b"})


def test_a_ctrl_c_while_the_next_chapter_starts_does_not_start_it(tmp_path):
    """One job: a has finished, b (60 s) is being started when the signal comes. Before, the stop listed the
    running chapters before b's process existed, and the builder then waited for b to finish."""
    r, answered = _interrupted_build(tmp_path, "start", 1, {"book/a": 0.2, "book/b": 60})
    _check_stopped(tmp_path, r, answered, {"book/a"}, {"book/b"})
    log = tmp_path / "_build" / "logs" / "b.log"
    assert not log.exists() or "fake chapter started" not in log.read_text(), "chapter b was started after the stop"
    assert "  fake chapter started" in r.stdout  # one job: the chapter's output streamed to the terminal


def test_a_ctrl_c_beside_a_chapter_whose_orphan_holds_its_output_stops_it_all(tmp_path):
    """Chapter b (60 s) left a grandchild that is no longer its descendant, holding b's output (as a kernel's
    worker can, when its parent goes first); the signal comes while a is stored. Before, the builder read b's
    output until every holder had closed it: it waited for the orphan, 60 s."""
    r, answered = _interrupted_build(tmp_path, "orphan", 2, {"book/a": 0.2, "book/b": 60})
    _check_stopped(tmp_path, r, answered, {"book/a"}, {"book/b"})


def test_a_failed_chapter_stops_the_others_at_once(tmp_path):
    """Chapter a fails while b (60 s) runs: the build stops now, exit 1 naming a, b stopped and not stored
    (before, the builder waited for b to finish, then threw its run away)."""
    r, answered = _interrupted_build(tmp_path, "fail", 2, {"book/a": 0.2, "book/b": 60})
    assert r.returncode == 1 and "book: error: chapter book/a failed after" in r.stderr, r.stderr[-2000:]
    assert answered <= 1.0, f"the failure was answered after {answered:.2f} s"
    time.sleep(0.2)
    assert not _processes_in(tmp_path / "work"), _processes_in(tmp_path / "work")
    assert not any((tmp_path / "_build" / "cache").rglob("notebook.ipynb"))


def test_a_ctrl_c_stops_the_running_chapters_within_a_second(tmp_path):
    """The builder answers a Ctrl-C within a second: the running chapters (each its own process group: papermill,
    its kernel, chapter 12's Dask workers) are stopped, not waited for; one line says so, exit 130; none of their
    processes is left, and no run of theirs is stored (before: a traceback after the next chapter ended, 2.7 s).
    The real chapters, kernels and Dask cluster here; the windows where a signal could once hang the builder
    (a store, the next start, an orphan holding a chapter's output) are provoked on purpose by the tests above."""
    import signal
    import time

    cmd = [sys.executable, str(ROOT / "book" / "build.py"), "--profile", "quick", "--output", str(tmp_path),
           "--only", "book/11_uq", "book/12_scale", "--no-cache"]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    logs = tmp_path / "_build" / "logs"
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and p.poll() is None and not (
                logs.exists() and len(list(logs.glob("*.log"))) >= 2):
            time.sleep(0.05)  # both chapters started (each takes 20 s or more in the quick profile)
        time.sleep(5.0)  # into their work: kernels running, chapter 12's cluster started
        assert p.poll() is None, p.communicate()
        t0 = time.monotonic()
        os.killpg(p.pid, signal.SIGINT)  # a terminal's Ctrl-C: the builder's process group (not the chapters')
        out, err = p.communicate(timeout=30)
        answered = time.monotonic() - t0
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
    assert p.returncode == 130, err[-3000:]
    assert err.strip().splitlines()[-1].startswith("book: interrupted; the running chapters were stopped"), err
    assert "Traceback" not in err
    assert answered <= 1.0, f"Ctrl-C answered after {answered:.2f} s"
    time.sleep(0.2)  # for init to reap them (their kernel runs in a session of its own: killed one by one)
    assert not _processes_in(tmp_path), _processes_in(tmp_path)
    executed = {c for c in ("11_uq", "12_scale") if f"book/{c}: executed" in out}
    stored = {d.name for d in (tmp_path / "_build" / "cache").glob("*") if any(d.rglob("notebook.ipynb"))}
    assert stored == executed and len(executed) < 2, (stored, executed)
