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
import yaml

from .errors import BuildError
from .sources import ROOT


def run_chapter(stem: str, params: dict, src_dir: Path, logs: Path, cwd: Path, live: bool) -> float:
    """Execute one chapter with papermill into the staging folder; return seconds; raise on failure."""
    nb_in = ROOT / f"{stem}.ipynb"
    nb_out = src_dir / f"{stem}.ipynb"
    nb_out.parent.mkdir(parents=True, exist_ok=True)
    pfile = logs / f"{Path(stem).name}.params.yaml"
    pfile.write_text(yaml.safe_dump(params, sort_keys=True))
    cmd = [sys.executable, "-m", "papermill", str(nb_in), str(nb_out), "-f", str(pfile), "-k", "python3",
           "--cwd", str(cwd), "--log-output", "--no-progress-bar"]
    log = logs / f"{Path(stem).name}.log"
    # one OpenBLAS thread: multithreaded BLAS inside a Jupyter kernel, next to numba's and torch's threads,
    # thrashes on a small machine (a 1501 x 1501 eigh went from 0.5 s to 7 s on 2 cores)
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg", PYDEVD_DISABLE_FILE_VALIDATION="1", OPENBLAS_NUM_THREADS="1")
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        # a session of its own: a terminal's Ctrl-C is the builder's to handle, which stops the chapter with all
        # its descendants at once (stop_chapters)
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True, bufsize=1,
                                start_new_session=True)
        with _RUNNING_LOCK:
            RUNNING.add(proc)
        try:
            for line in proc.stdout:
                fh.write(line)
                if live:
                    sys.stdout.write(f"  {line}")
            rc = _wait_counting_cpu(proc, stem)
        finally:
            with _RUNNING_LOCK:
                RUNNING.discard(proc)
    secs = time.perf_counter() - t0
    if rc != 0:
        raise BuildError(f"chapter {stem} failed after {secs:.1f} s: {_failure_summary(log)}\n"
                         f"  full log: {log}\n  executed notebook (with the error): {nb_out}")
    return secs


#: The chapters' processes now running, each in a session of its own (see :func:`stop_chapters`).
RUNNING: set = set()
_RUNNING_LOCK = threading.Lock()


def stop_chapters() -> None:
    """Stop every running chapter at once: papermill and every process descended from it
    (the kernel runs in a session of its own, jupyter_client's choice, and would go only when its parent poll
    noticed, about a second later; then the processes the kernel started), by SIGKILL: a stopped run is thrown
    away, never stored in the cache, and what a chapter writes is written atomically, so nothing needs its
    goodbye."""
    import psutil

    with _RUNNING_LOCK:
        procs = [p for p in RUNNING if p.returncode is None]  # a reaped one's ids may be another's by now
    victims = []
    for proc in procs:  # all of them listed before any goes (an orphan is no longer papermill's descendant)
        try:
            top = psutil.Process(proc.pid)
            victims += [top, *top.children(recursive=True)]
        except psutil.Error:
            pass
    for v in victims:
        try:
            v.kill()
        except psutil.Error:  # gone already
            pass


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
