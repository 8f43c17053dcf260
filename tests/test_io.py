"""The one atomic-write helper: nothing half-written, nothing left behind, nothing replaced unasked."""

import errno
import os
import threading

import numpy as np
import pytest

from cranelib._io import atomic_write, check_output_path, write_json_atomic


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
