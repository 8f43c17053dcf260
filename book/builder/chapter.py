"""One chapter's run: papermill in a session of its own, its CPU time, its stop (with every process it
started), and the check of its executed notebook."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import nbformat
import psutil
import yaml

from .errors import BuildError
from .sources import ROOT


def papermill_command(nb_in: Path, nb_out: Path, pfile: Path, cwd: Path) -> list[str]:
    """The command executing the notebook ``nb_in`` into ``nb_out`` with the parameters of the YAML file ``pfile``,
    its kernel working in ``cwd``."""
    return [sys.executable, "-m", "papermill", str(nb_in), str(nb_out), "-f", str(pfile), "-k", "python3",
            "--cwd", str(cwd), "--log-output", "--no-progress-bar"]


def run_chapter(stem: str, params: dict, src_dir: Path, logs: Path, cwd: Path, live: bool) -> float:
    """Execute one chapter with papermill into the staging folder; return seconds; raise on failure."""
    nb_in = ROOT / f"{stem}.ipynb"
    nb_out = src_dir / f"{stem}.ipynb"
    nb_out.parent.mkdir(parents=True, exist_ok=True)
    pfile = logs / f"{Path(stem).name}.params.yaml"
    pfile.write_text(yaml.safe_dump(params, sort_keys=True))
    cmd = papermill_command(nb_in, nb_out, pfile, cwd)
    log = logs / f"{Path(stem).name}.log"
    # one OpenBLAS thread: multithreaded BLAS inside a Jupyter kernel, next to numba's and torch's threads,
    # thrashes on a small machine (a 1501 x 1501 eigh went from 0.5 s to 7 s on 2 cores)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg", PYDEVD_DISABLE_FILE_VALIDATION="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        # its output goes to the log, never through a pipe: a process the chapter leaves behind (an orphan holding
        # the pipe) cannot keep the builder reading. A session of its own: a terminal's Ctrl-C is the builder's to
        # handle, which stops the chapter with every process of its sessions (stop_chapters). Started and listed
        # under one lock, so that a stop either sees it or keeps it from starting.
        with _RUNNING_LOCK:
            if _STOPPING.is_set():
                raise ChapterStopped(f"chapter {stem} was not started: the build is stopping")
            proc = subprocess.Popen(cmd, stdout=fh, stderr=subprocess.STDOUT, env=env, start_new_session=True)
            RUNNING.add(proc)
        echo = _Echo(log) if live else None
        try:
            rc = _wait_counting_cpu(proc, stem)
        finally:
            with _RUNNING_LOCK:
                RUNNING.discard(proc)
            if echo is not None:
                echo.finish()
    secs = time.perf_counter() - t0
    if rc != 0:
        raise BuildError(f"chapter {stem} failed after {secs:.1f} s: {_failure_summary(log)}\n"
                         f"  full log: {log}\n  executed notebook (with the error): {nb_out}")
    return secs


class ChapterStopped(BuildError):
    """A chapter was not started because the build is stopping (a Ctrl-C, a failed chapter)."""


class _Echo(threading.Thread):
    """Streams a chapter's log to the terminal while it runs (``--jobs 1``), each line indented."""

    def __init__(self, path: Path):
        super().__init__(daemon=True)
        self.path, self.done = path, threading.Event()
        self.start()

    def run(self):
        with open(self.path, errors="replace") as fh:
            part = ""
            while True:
                chunk = fh.read()
                if chunk:
                    *lines, part = (part + chunk).split("\n")
                    sys.stdout.write("".join(f"  {ln}\n" for ln in lines))
                    sys.stdout.flush()
                elif self.done.is_set():
                    if part:
                        sys.stdout.write(f"  {part}\n")
                    return
                else:
                    time.sleep(0.05)

    def finish(self):
        self.done.set()
        self.join(timeout=2.0)


#: The chapters' processes now running, each in a session of its own (see :func:`stop_chapters`).
RUNNING: set = set()
_RUNNING_LOCK = threading.Lock()
_STOPPING = threading.Event()


def allow_starts() -> None:
    """Let chapters start (again): a new schedule after a stop (:func:`stop_chapters`)."""
    _STOPPING.clear()


def stop_chapters(within: float = 2.0) -> None:
    """Stop every running chapter at once, and keep any other from starting (until :func:`allow_starts`).

    A chapter's processes are papermill (the leader of a session of its own), its descendants (the kernel, which
    jupyter_client puts in a session of its own, and the processes the kernel started) and every process in
    one of those sessions: also one no longer a descendant, left behind by a parent that went first. All are
    killed by SIGKILL, in rounds until none is left (a process forked while the first round was listed is
    found by the next), for at most ``within`` seconds: a stopped run is thrown away, never stored in the
    cache, and what a chapter writes is written atomically, so nothing needs its goodbye."""
    with _RUNNING_LOCK:
        _STOPPING.set()
        procs = [p for p in RUNNING if p.returncode is None]  # a reaped one's ids may be another's by now
    tops, sessions = [], {p.pid for p in procs}
    for proc in procs:
        try:
            tops.append(psutil.Process(proc.pid))
        except psutil.Error:
            pass
    deadline = time.monotonic() + within
    while tops:
        victims = _chapter_processes(tops, sessions)
        for v in victims:
            try:
                v.kill()
            except psutil.Error:  # gone already
                pass
        if not victims or time.monotonic() > deadline:
            return
        psutil.wait_procs(victims, timeout=0.05)


def _chapter_processes(tops: list, sessions: set) -> list:
    """The live (not zombie) processes of the chapters led by ``tops``: their descendants and the members of
    ``sessions`` (grown by the sessions the descendants lead); never the builder's own session."""
    found = {}
    for top in tops:
        try:
            found.update({p.pid: p for p in [top, *top.children(recursive=True)]})
        except psutil.Error:
            pass
    for p in list(found.values()):
        try:
            sessions.add(os.getsid(p.pid))
        except OSError:
            pass
    sessions.discard(os.getsid(0))
    for p in psutil.process_iter():
        try:
            if p.pid not in found and p.pid != os.getpid() and os.getsid(p.pid) in sessions:
                found[p.pid] = p
        except (OSError, psutil.Error):
            pass
    alive = []
    for p in found.values():
        try:
            if p.pid != os.getpid() and p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except psutil.Error:
            pass
    return alive


#: CPU seconds (user, system) of each chapter executed in this process: papermill, its kernel and the processes
#: the kernel waited for (the replicates' workers, a Dask cluster), from ``os.wait4``; written to timings.json.
CPU_SECONDS: dict = {}


def wait_with_cpu(proc) -> tuple[int, dict | None]:
    """Wait for the child ``proc`` (a ``subprocess.Popen``): its exit code and its CPU seconds ``{"user",
    "system"}`` with those of the descendants it waited for (``os.wait4``; None if it was already reaped)."""
    try:
        _, status, ru = os.wait4(proc.pid, 0)
    except ChildProcessError:  # already reaped (not expected): no CPU record
        return proc.wait(), None
    proc.returncode = os.waitstatus_to_exitcode(status)
    return proc.returncode, {"user": ru.ru_utime, "system": ru.ru_stime}


def _wait_counting_cpu(proc, stem: str) -> int:
    """Wait for ``proc`` and record its CPU time (with its waited-for descendants) in :data:`CPU_SECONDS`."""
    rc, cpu = wait_with_cpu(proc)
    if cpu is not None:
        CPU_SECONDS[stem] = {k: round(v, 1) for k, v in cpu.items()}
    return rc


def _failure_summary(log: Path) -> str:
    text = log.read_text(errors="replace")
    m = re.findall(r"^(\w*(?:Error|Exception)): (.+)$", text, flags=re.M)
    if m:
        return f"{m[-1][0]}: {m[-1][1]}"
    return text.strip().splitlines()[-1] if text.strip() else "no output"


def finish_notebook(path: Path) -> None:
    """Hide papermill's injected-parameters cell in the rendered page; refuse error outputs."""
    nb = check_notebook(path)
    for cell in nb.cells:
        tags = cell.metadata.setdefault("tags", [])
        if "injected-parameters" in tags and "remove-cell" not in tags:
            tags.append("remove-cell")
    nbformat.write(nb, path)


def check_notebook(path: Path):
    """The executed notebook at ``path``; raise BuildError if a cell has an error output."""
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            if out.get("output_type") == "error":
                raise BuildError(f"{path}: a cell raised {out.get('ename')}: {out.get('evalue')}")
    return nb
