"""Reading the member files of a folder or a zip archive, safely.

An archive is hostile until proven otherwise: member names that climb out of the archive
(``../``, absolute paths, drive letters) are refused, as are encrypted members, archives with
too many members, and members that decompress to more than the caps (a zip bomb declares small
sizes and inflates: every read is bounded, whatever the header says). Nothing is extracted to
disk; members are read into memory by name.
"""

from __future__ import annotations

import os
import zipfile
from pathlib import Path, PurePosixPath

from ..errors import FloorPlanError
from .reading import read_input

#: Most members an archive may list.
MAX_ARCHIVE_MEMBERS = 2000
#: Most bytes all members read from one archive may decompress to together.
MAX_ARCHIVE_BYTES = 64 * 1024 * 1024


class MemberReader:
    """``read(name)`` gives the bytes of the member whose base name is ``name`` (in the
    archive's root or in its one top folder), or None when there is none."""

    def __init__(self, path: str) -> None:
        self.source = path
        self.total = 0
        self._zip: zipfile.ZipFile | None = None
        self._names: dict[str, str] = {}
        if os.path.isdir(path):
            for entry in sorted(Path(path).iterdir()):
                if entry.is_file():
                    self._names.setdefault(entry.name.lower(), str(entry))
            return
        try:
            self._zip = zipfile.ZipFile(path)
        except (zipfile.BadZipFile, OSError) as exc:
            raise FloorPlanError(f"not a readable zip archive ({exc})", path) from None
        infos = self._zip.infolist()
        if len(infos) > MAX_ARCHIVE_MEMBERS:
            raise FloorPlanError(f"the archive lists {len(infos)} members, more than the limit "
                                 f"of {MAX_ARCHIVE_MEMBERS}", path)
        for info in infos:
            _check_member_name(info.filename, path)
            parts = PurePosixPath(info.filename).parts
            if info.is_dir() or len(parts) > 2:
                continue
            self._names.setdefault(parts[-1].lower(), info.filename)

    def names(self) -> list[str]:
        return sorted(self._names)

    def read(self, name: str) -> bytes | None:
        member = self._names.get(name.lower())
        if member is None:
            return None
        if self._zip is None:
            data = read_input(member, FloorPlanError, "archive member")
        else:
            data = self._read_zip_member(member)
        self.total += len(data)
        if self.total > MAX_ARCHIVE_BYTES:
            raise FloorPlanError(f"the archive's members decompress to more than "
                                 f"{MAX_ARCHIVE_BYTES} bytes; refused", self.source)
        return data

    def _read_zip_member(self, member: str) -> bytes:
        assert self._zip is not None
        info = self._zip.getinfo(member)
        if info.flag_bits & 0x1:
            raise FloorPlanError(f"archive member {member!r} is encrypted", self.source)
        left = MAX_ARCHIVE_BYTES - self.total
        if info.file_size > left:
            raise FloorPlanError(f"archive member {member!r} declares {info.file_size} bytes, "
                                 f"more than the limit of {MAX_ARCHIVE_BYTES}", self.source)
        try:
            with self._zip.open(info) as handle:
                data = handle.read(left + 1)  # bounded: a lying header cannot inflate past it
        except (zipfile.BadZipFile, OSError, EOFError, NotImplementedError) as exc:
            raise FloorPlanError(f"archive member {member!r} cannot be read ({exc})",
                                 self.source) from None
        if len(data) > left:
            raise FloorPlanError(f"archive member {member!r} decompresses to more than "
                                 f"{MAX_ARCHIVE_BYTES} bytes (a zip bomb?); refused", self.source)
        return data

    def close(self) -> None:
        if self._zip is not None:
            self._zip.close()


def _check_member_name(name: str, source: str) -> None:
    """Refuse names that would land outside the archive if extracted (path traversal)."""
    posix = name.replace("\\", "/")
    parts = PurePosixPath(posix).parts
    if posix.startswith("/") or ".." in parts or (parts and ":" in parts[0]):
        raise FloorPlanError(f"archive member {name!r} points outside the archive (path "
                             "traversal); refused", source)
