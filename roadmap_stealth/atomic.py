"""Atomic output: write to a temporary file beside the target, then rename.

A reader (or a crash, or Ctrl-C) never sees a half-written output file, and a failed write leaves
an existing file as it was.
"""

from __future__ import annotations

import contextlib
import errno
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import IO


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str]) -> Iterator[str]:
    """Yield a temporary *path* next to ``path``; on success rename it over ``path``.

    For writers that take a filename (matplotlib's ``savefig``, Pillow's ``save``): the suffix is
    kept so format detection works. On any exception (KeyboardInterrupt included) the temporary
    file is removed and ``path`` is left as it was. The published file gets the mode a plainly
    created file would have (0666 less the umask), not mkstemp's 0600.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if not directory.is_dir():  # name the output, not the temporary file, in the error
        raise FileNotFoundError(errno.ENOENT, "the output's folder does not exist", str(target))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.stem}.", suffix=target.suffix,
                                   dir=directory)
    except OSError as exc:  # unwritable folder: name the output, not the temporary file
        raise _as_target(exc, None, target) from None
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_current_umask())
        os.replace(tmp, target)
    except OSError as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise _as_target(exc, tmp, target) from None
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _as_target(exc: OSError, tmp: str | None, target: Path) -> OSError:
    """``exc`` with the user's output path in place of the hidden temporary file's name."""
    named = exc.filename
    if named is not None and tmp is not None and os.fspath(named) != tmp:
        return exc  # about another file (an input read while writing): leave it as it is
    out = OSError(exc.errno, exc.strerror or str(exc), str(target))
    return out if exc.errno is not None else exc


def check_writable(path: str | os.PathLike[str], *, folder: bool = False) -> None:
    """Refuse, before any work, an output that could not be written at the end.

    ``path`` is a file to write (``folder``: a folder to create or fill). Raises InputError
    naming ``path`` as given: an empty name, a folder where a file is meant (or a file where a
    folder is), a missing or unwritable parent folder. Writability is probed by creating (and
    removing) a temporary file, the way the atomic write itself will, so read-only file systems
    and special folders are caught too.
    """
    from .errors import InputError

    text = os.fspath(path)
    if not text.strip():
        raise InputError("the output name is empty", repr(text))
    target = Path(text)
    if target.is_dir() and not folder:
        raise InputError("is a folder; give a file name", text)
    if target.exists() and folder and not target.is_dir():
        raise InputError("exists and is not a folder", text)
    directory = target.parent if str(target.parent) else Path(".")
    if folder:  # created with its parents: the first folder that exists must take it
        directory = target
        while not directory.exists() and directory != directory.parent:
            directory = directory.parent
    if not directory.is_dir():
        what = "is not a folder" if directory.exists() else "does not exist"
        raise InputError(f"the output's folder {os.fspath(directory)!r} {what}", text)
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-check.", dir=directory)
    except OSError as exc:
        raise InputError(exc.strerror or str(exc), text) from None
    os.close(fd)
    os.unlink(probe)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", **open_kwargs) -> Iterator[IO]:
    """Open a temporary file next to ``path`` for writing; on success rename it over ``path``."""
    with atomic_path(path) as tmp, open(tmp, mode, **open_kwargs) as handle:
        yield handle
