"""Reading a user's input file within a size limit, with errors that name the file.

Shared by every reader of user files (plans, the images and archive members they point to,
graphs, point lists); a module of its own so that the format readers need not import the
loaders' front door (:mod:`roadmap_stealth.loaders`), which imports them.
"""

from __future__ import annotations

import os

from ..errors import InputError

#: Files above this size are refused before they are read.
MAX_FILE_BYTES = 64 * 1024 * 1024


def read_input(
    path: str | os.PathLike[str], error: type[InputError] = InputError, what: str = "file",
    limit: int = MAX_FILE_BYTES,
) -> bytes:
    """The bytes of an input file; a missing, oversized or unreadable file raises ``error``
    naming the file (shared by every reader of user files: plans, graphs, point lists)."""
    source = str(path)
    try:
        size = os.path.getsize(source)
        if size > limit:
            raise error(f"{what} of {size} bytes exceeds the limit of {limit}", source)
        with open(source, "rb") as handle:
            return handle.read()
    except FileNotFoundError:
        raise error(f"no such {what}", source) from None
    except IsADirectoryError:
        raise error(f"is a directory, not a {what}", source) from None
    except OSError as exc:
        raise error(f"cannot read the {what}: {exc.strerror or exc}", source) from None
