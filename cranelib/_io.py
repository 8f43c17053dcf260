"""Safe file output: the one atomic-write helper used for every file cranelib writes.

A file is written to a unique temporary name in the target folder, flushed and ``fsync``-ed, then
published at its name in one step: ``os.link`` (which refuses to replace an existing file) unless
``overwrite=True``, in which case ``os.replace``. The temporary file is removed on every exit path
(an exception, a full disk, Ctrl-C), so an interrupted or failed write leaves nothing behind and never
a half-written file at the target. Two writers racing for one name cannot both succeed: without
``overwrite`` the second one gets a :class:`FileExistsError`.

:func:`check_output_path` performs the same checks up front, so that a long computation can refuse a
missing folder or an existing file *before* it starts instead of losing its results afterwards.
"""

from __future__ import annotations

import errno
import json
import os
import tempfile
from typing import Callable

__all__ = ["atomic_write", "check_output_path", "write_json_atomic"]


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_UMASK = _read_umask()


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
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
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
    fd, tmp = tempfile.mkstemp(prefix=f".{os.path.basename(path)}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb" if binary else "w") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644 & ~_UMASK)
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
