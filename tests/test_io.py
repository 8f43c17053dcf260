"""The one atomic-write helper: nothing half-written, nothing left behind, nothing replaced unasked."""

import errno
import os
import threading

import numpy as np
import pytest

from cranelib._common.io import atomic_write, check_output_path, write_json_atomic


def _leftovers(folder, name):
    return [f for f in os.listdir(folder) if f != name]


def test_interrupted_write_leaves_nothing(tmp_path):
    target = tmp_path / "big.npz"

    def write(fh):
        fh.write(b"x" * 1_000_000)  # part of the file is on disk when Ctrl-C arrives
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_write(target, write)
    assert not target.exists() and os.listdir(tmp_path) == []


def test_full_disk_gives_one_clear_message_and_leaves_the_disk_as_it_was(tmp_path):
    target = tmp_path / "runs.npz"
    (tmp_path / "keep.txt").write_text("a user's file")

    def write(fh):
        fh.write(b"y" * 100_000)
        raise OSError(errno.ENOSPC, "No space left on device")  # what the file system says when it is full

    with pytest.raises(OSError, match=r"no space left on the device of .* while writing .*runs\.npz.*nothing was written"):
        atomic_write(target, write)
    assert sorted(os.listdir(tmp_path)) == ["keep.txt"]


def test_existing_file_is_not_replaced_unasked(tmp_path):
    target = tmp_path / "r.json"
    target.write_text("mine")
    with pytest.raises(FileExistsError, match="refusing to overwrite it \\(pass --force to replace it\\)"):
        write_json_atomic(target, {"a": 1}, flag="--force")
    assert target.read_text() == "mine" and _leftovers(tmp_path, "r.json") == []
    write_json_atomic(target, {"a": 1}, overwrite=True)
    assert target.read_text().strip().startswith("{")


def test_concurrent_writers_one_wins_and_the_file_is_whole(tmp_path):
    target = tmp_path / "same.npz"
    results = {}
    barrier = threading.Barrier(4)

    def writer(k):
        data = np.full(200_000, k, dtype=np.int64)
        barrier.wait()
        try:
            atomic_write(target, lambda fh: np.save(fh, data))
            results[k] = "ok"
        except FileExistsError:
            results[k] = "refused"

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(4)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    winners = [k for k, v in results.items() if v == "ok"]
    assert len(winners) == 1 and sorted(results.values()).count("refused") == 3
    arr = np.load(target)
    assert arr.shape == (200_000,) and np.all(arr == winners[0])  # the winner's data, whole
    assert _leftovers(tmp_path, "same.npz") == []


def test_output_path_checks(tmp_path):
    with pytest.raises(FileNotFoundError, match="output folder .* does not exist; create it first"):
        check_output_path(tmp_path / "missing" / "x.npz")
    with pytest.raises(PermissionError, match="is a folder"):
        check_output_path(tmp_path)
    with pytest.raises(ValueError, match="output path is empty"):
        check_output_path("")
    assert check_output_path(tmp_path / "new.npz") == str(tmp_path / "new.npz")


# ------------------------------------------------------------------------ issue 23
def test_published_file_has_the_mode_of_an_ordinary_file(tmp_path):
    import stat

    from cranelib._common import io as _io

    plain = tmp_path / "plain.txt"
    with open(plain, "w") as fh:  # what any program's open() gives under this process's umask
        fh.write("x")
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(plain.stat().st_mode) == 0o666 & ~umask == _io.FILE_MODE
    for overwrite in (False, True):
        target = atomic_write(tmp_path / "a.bin", lambda fh: fh.write(b"1"), overwrite=overwrite)
        assert stat.S_IMODE(os.stat(target).st_mode) == 0o666 & ~umask, oct(os.stat(target).st_mode)


def test_a_killed_writers_temporary_is_removed_by_the_next_write(tmp_path):
    import subprocess
    import sys

    code = ("import os, sys; from cranelib._common.io import atomic_write\n"
            "def w(fh):\n    fh.write(b'partial'); fh.flush(); print('writing', flush=True); os.kill(os.getpid(), 9)\n"
            f"atomic_write({str(tmp_path / 'runs.npz')!r}, w)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path)))
    assert p.returncode == -9 and "writing" in p.stdout
    left = os.listdir(tmp_path)
    assert len(left) == 1 and left[0].startswith(".runs.npz.") and left[0].endswith(".tmp")  # SIGKILL: no cleanup
    alive = tmp_path / f".other.npz.{os.getpid()}-abc123.tmp"  # a temporary of a writer still running (this one)
    alive.write_bytes(b"in progress")
    mine = tmp_path / "keep.tmp"  # not a cranelib temporary
    mine.write_text("a user's file")
    write_json_atomic(tmp_path / "next.json", {"a": 1})
    assert sorted(os.listdir(tmp_path)) == sorted([alive.name, "keep.tmp", "next.json"])


def test_pid_reuse_does_not_keep_a_temporary_alive(tmp_path):
    from cranelib._common.io import remove_stale_temporaries

    ppid = os.getppid()  # alive, and started before this file was written ...
    young = tmp_path / f".a.npz.{ppid}-xyz.tmp"
    young.write_bytes(b"")
    assert remove_stale_temporaries(tmp_path) == [] and young.exists()
    os.utime(young, (1e9, 1e9))  # ... unless the file is older than the process: then the id was reused
    assert remove_stale_temporaries(tmp_path) == [young.name] and not young.exists()
