"""Safe file output: the one atomic-write helper used for every file cranelib writes.

A file is written to a unique temporary name in the target folder, flushed and ``fsync``-ed, then
published at its name in one step: ``os.link`` (which refuses to replace an existing file) unless
``overwrite=True``, in which case ``os.replace``. The published file has the mode an ordinary
``open(path, "w")`` would give it (``0o666`` less the umask). The temporary file is removed on every exit
path (an exception, a full disk, Ctrl-C), so an interrupted or failed write leaves nothing behind and
never a half-written file at the target. A writer killed outright (``SIGKILL``, a power cut) cannot
clean up: its temporary, named ``.<name>.<pid>-<random>.tmp``, is removed by the next write into the
same folder once the process ``<pid>`` no longer exists (or is a younger process that reused the id). Two writers racing for one name cannot both succeed: without
``overwrite`` the second one gets a :class:`FileExistsError`.

:func:`check_output_path` performs the same checks up front, so that a long computation can refuse a
missing folder or an existing file *before* it starts instead of losing its results afterwards.
"""

from __future__ import annotations

import errno
import json
import os
import re
import tempfile
from typing import Callable

__all__ = ["atomic_write", "check_output_path", "write_json_atomic", "remove_stale_temporaries",
           "describe_load_error"]


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()
#: Mode of a published file: what ``open(path, "w")`` gives under the umask of this process.
FILE_MODE = 0o666 & ~_UMASK
_TEMP = re.compile(r"^\..+\.(\d+)-[A-Za-z0-9_]+\.tmp$")


def _process_start(pid: int):
    """Start time (s since the epoch) of process ``pid``; None if there is no such process, NaN if unknown."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return None
    except (PermissionError, OSError):
        pass  # it exists (another user's)
    try:
        with open(f"/proc/{pid}/stat") as f:
            ticks = int(f.read().rsplit(")", 1)[1].split()[19])  # field 22, after the command name
        with open("/proc/stat") as f:
            boot = next(int(line.split()[1]) for line in f if line.startswith("btime"))
        return boot + ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError, StopIteration):
        return float("nan")


def remove_stale_temporaries(folder) -> list[str]:
    """Remove the temporaries of :func:`atomic_write` in ``folder`` whose writer is gone: no process has
    their ``pid`` any more, or the process that has it started after the file was last written (the id
    was reused). Returns the names removed."""
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in names:
        m = _TEMP.match(name)
        if not m or int(m.group(1)) == os.getpid():
            continue
        path = os.path.join(folder, name)
        try:
            mtime = os.lstat(path).st_mtime
        except OSError:
            continue
        start = _process_start(int(m.group(1)))
        if start is None or start > mtime + 1.0:  # 1 s: the resolution of the start time
            try:
                os.unlink(path)
                removed.append(name)
            except OSError:
                pass
    return removed


def describe_load_error(exc: BaseException) -> str:
    """One line on why ``numpy.load(..., allow_pickle=False)`` refused a file, without numpy's advice to
    load it unsafely (a pickle can run any code: cranelib never loads one)."""
    text = str(exc)
    if "pickle" in text.lower():
        return "it holds pickled Python objects, which cranelib never loads (unpickling can run arbitrary code)"
    return f"{type(exc).__name__}: {text}"


def _exists_message(path: str, flag: str) -> str:
    return f"{path!r} already exists; refusing to overwrite it (pass {flag} to replace it)"


def check_output_path(path, *, overwrite: bool = False, flag: str = "overwrite=True") -> str:
    """Check that ``path`` can be written, before any work is done; return it as a string.

    Raises
    ------
    FileExistsError
        ``path`` exists and ``overwrite`` is False (the message names ``flag``, e.g. ``--force``).
    FileNotFoundError
        The folder of ``path`` does not exist.
    PermissionError
        The folder is not writable, or ``path`` is a folder.
    """
    path = os.fspath(path)
    if not path:
        raise ValueError("output path is empty; give a file name")
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise PermissionError(f"{path!r} is a folder; give a file name")
    if os.path.lexists(path) and not overwrite:
        raise FileExistsError(_exists_message(path, flag))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"output folder {folder!r} of {path!r} does not exist; create it first")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PermissionError(f"output folder {folder!r} of {path!r} is not writable")
    return path


def _publish(tmp: str, path: str, overwrite: bool, flag: str) -> None:
    if overwrite:
        os.replace(tmp, path)
        return
    try:
        os.link(tmp, path)  # atomic "create only if absent"
    except FileExistsError:
        raise FileExistsError(_exists_message(path, flag)) from None
    except OSError as exc:  # a file system without hard links: O_EXCL placeholder, then replace
        if exc.errno not in (errno.EPERM, errno.EOPNOTSUPP, errno.ENOTSUP, errno.EXDEV, errno.EMLINK):
            raise
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, FILE_MODE)
        except FileExistsError:
            raise FileExistsError(_exists_message(path, flag)) from None
        os.close(fd)
        os.replace(tmp, path)


def atomic_write(path, write: Callable, *, overwrite: bool = False, binary: bool = True,
                 flag: str = "overwrite=True") -> str:
    """Write a file atomically: ``write(fh)`` fills an open temporary file, which is then published.

    Parameters
    ----------
    path : str or os.PathLike
        Target file, used exactly as given.
    write : callable
        Called once with the open temporary file (binary unless ``binary=False``).
    overwrite : bool
        Replace an existing ``path``. Default False: an existing file (also one that appeared while
        ``write`` ran, e.g. from a concurrent writer) raises :class:`FileExistsError` and is left as it was.
    flag : str
        How the caller spells "overwrite" in its own interface, for the error message.

    Returns
    -------
    str
        ``path``.

    Raises
    ------
    OSError
        On a full disk, one line naming ``path`` and saying that nothing was written (the partial
        temporary file is removed, so the disk is left as it was).
    """
    path = check_output_path(path, overwrite=overwrite, flag=flag)
    folder = os.path.dirname(os.path.abspath(path))
    remove_stale_temporaries(folder)
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.{os.getpid()}-", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, FILE_MODE)
        _publish(tmp, path, overwrite, flag)
    except OSError as exc:
        if exc.errno in (errno.ENOSPC, errno.EDQUOT):
            raise OSError(exc.errno, f"no space left on the device of {folder!r} while writing {path!r}; "
                                     "nothing was written (free some space and run again)") from None
        raise
    finally:
        if os.path.lexists(tmp):
            os.unlink(tmp)
    return path


def write_json_atomic(path, data, *, overwrite: bool = False, default=None,
                      flag: str = "overwrite=True") -> str:
    """Write ``data`` as indented JSON through :func:`atomic_write`."""
    text = json.dumps(data, indent=2, default=default)  # serialise first: a bad value writes nothing
    return atomic_write(path, lambda fh: fh.write(text), overwrite=overwrite, binary=False, flag=flag)
