"""The order of the chapters: producers before their consumers, the longest chains first, ``jobs`` at a time,
a cached run reused instead of executed; a Ctrl-C stops the running chapters at once."""

from __future__ import annotations

import json
import signal
import sys
import threading
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from pathlib import Path

from .cache import BuildCache
from .chapter import CPU_SECONDS, allow_starts, check_notebook, run_chapter, stop_chapters
from .errors import BuildError

#: The chapters that run longest in the paper profile (measured 2026-12-24 on 2 cores, record
#: benchmarks/results/bench_book_20261224T131204Z.json: 10_surrogates 510 s, 11_uq 204 s, 12_scale 87 s,
#: 13_design 46 s; every other chapter under 40 s), in seconds: with no earlier build's
#: times at hand, the ready chapters start longest first (with the chapters waiting for them), so that the longest
#: is not left to start last. Only the order changes, never a chapter's numbers.
EXPECTED_SECONDS = {"10_surrogates": 510.0, "11_uq": 204.0, "12_scale": 87.0, "13_design": 46.0,
                    "14_fe": 131.0}  # 14_fe: papermill alone on 2 shared cores at load 5-7, 2026-12-25
#: Chapters that must finish before another starts (a chapter's parameter -> the chapter writing it).
PRODUCERS = {"surrogate_path": "05_training", "results_path": "05_training"}
#: The artifacts behind each of those parameters: part of a consumer's cache key, kept with the producer's entry.
ARTIFACT_FILES = {"surrogate_path": ("surrogate.npz", "surrogate.npz.json"), "results_path": ("results.json",)}


def expected_seconds(chapters: list[str], logs: Path) -> dict:
    """Each chapter's expected run time, s: its time in the last build that executed it (``logs/timings.json``),
    else :data:`EXPECTED_SECONDS`, else 0."""
    last = {}
    try:
        last = json.loads((logs / "timings.json").read_text()).get("chapters", {})
    except (OSError, ValueError, AttributeError):
        pass
    out = {}
    for c in chapters:
        t = last.get(c)
        out[c] = float(t) if isinstance(t, (int, float)) and t > 0 else EXPECTED_SECONDS.get(Path(c).name, 0.0)
    return out


def execute(chapters: list[str], params: dict[str, dict], src_dir: Path, logs: Path, cwd: Path, jobs: int,
            cache: BuildCache | None = None) -> dict:
    """Run the chapters, ``jobs`` at a time, respecting the producer -> consumer order; with a ``cache``, a
    chapter whose key matches a cached run is reused instead (its time is 0 in the returned timings)."""
    needs = {}
    for stem in chapters:
        needs[stem] = {s for k, prod in PRODUCERS.items() if k in params[stem]
                       for s in chapters if Path(s).name == prod and s != stem}
    timings, done, running, keys = {}, set(), {}, {}
    expected = expected_seconds(chapters, logs)
    # a chapter's rank: its own time plus the longest chain of chapters waiting for it (a producer of a long
    # consumer starts early); the ready ones start highest rank first (a stable sort: reading order on ties)
    rank = {}

    def chain(c):
        if c not in rank:
            rank[c] = expected[c] + max((chain(d) for d in chapters if c in needs[d]), default=0.0)
        return rank[c]

    todo = sorted(chapters, key=lambda c: -chain(c))
    live = jobs == 1
    try:
        from tqdm import tqdm

        bar = tqdm(total=len(chapters), desc="chapters", unit="ch", disable=live, file=sys.stdout)
    except ImportError:  # pragma: no cover
        bar = None

    def say(msg):
        if bar is not None and not live:
            bar.write(msg)
            bar.update(1)
        else:
            print(msg, flush=True)

    allow_starts()
    pool = ThreadPoolExecutor(max_workers=jobs)
    with Interrupts() as signals:
        try:
            while todo or running:
                signals.check()
                ready = [s for s in todo if needs[s] <= done]
                for stem in ready:  # reuse first: it frees the consumers early
                    if stem in keys:
                        continue
                    key, why = (None, "no cache") if cache is None else cache.reuse_or_key(stem, params[stem], src_dir)
                    if key is None and cache is not None:
                        todo.remove(stem)
                        done.add(stem)
                        timings[stem] = 0.0
                        say(f"  {stem}: {why}")
                        signals.check()
                        continue
                    keys[stem] = (key, why)
                if any(needs[s] <= done and s not in keys for s in todo):
                    continue  # a reuse made more chapters ready
                signals.check()
                for stem in [s for s in todo if needs[s] <= done][: max(0, jobs - len(running))]:
                    todo.remove(stem)
                    if live:
                        print(f"[{len(done) + len(running) + 1}/{len(chapters)}] executing {stem} "
                              f"({keys[stem][1]})", flush=True)
                    running[pool.submit(run_chapter, stem, params[stem], src_dir, logs, cwd, live)] = stem
                if not running:
                    if not todo:
                        break
                    raise BuildError(f"cannot order the chapters (dependency cycle among {todo})")
                finished = ()
                while not finished:  # in short waits: a Ctrl-C is answered within a tenth of a second
                    finished, _ = wait(running, timeout=0.1, return_when=FIRST_COMPLETED)
                    if not finished:  # a chapter that has finished is stored first (kept, as the message says)
                        signals.check()
                for fut in finished:
                    stem = running.pop(fut)
                    timings[stem] = fut.result()  # re-raises BuildError
                    key, why = keys.pop(stem)
                    if cache is not None and key is not None:
                        check_notebook(src_dir / f"{stem}.ipynb")  # a run with an error output is never stored
                        cache.store(key, src_dir / f"{stem}.ipynb", params[stem], timings[stem])
                    done.add(stem)
                    cpu = CPU_SECONDS.get(stem)
                    used = f", CPU {cpu['user'] + cpu['system']:.0f} s" if cpu else ""
                    say(f"  {stem}: executed in {timings[stem]:.1f} s{used} ({why})")
        except BaseException:  # a Ctrl-C, a failed chapter: the others stop now (the pool would wait for them)
            stop_chapters()
            raise
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
            if bar is not None:
                bar.close()
    return timings


class Interrupts:
    """While the chapters run, a SIGINT (Ctrl-C) or SIGTERM only sets a flag, which the scheduler reads between
    its steps (:meth:`check` raises KeyboardInterrupt there): a signal never lands inside a step, such as a
    finished chapter's store (it completes, and the chapter is kept), the start of the next chapter, or the
    locks of the thread pool and the progress bar, where an exception raised at any bytecode could leave a lock
    held and the builder waiting for ever. The previous handlers are restored on exit."""

    def __enter__(self):
        self.stop, self.saved = threading.Event(), {}
        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.saved[sig] = signal.signal(sig, self._received)
        return self

    def _received(self, signum, frame):
        self.stop.set()

    def check(self) -> None:
        if self.stop.is_set():
            raise KeyboardInterrupt

    def __exit__(self, *exc):
        for sig, handler in self.saved.items():
            signal.signal(sig, handler)
