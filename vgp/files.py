"""Reading input files: the one place every file a user names is opened.

Regular files only: a FIFO, device, socket or directory is refused from its ``stat``, before
any ``open`` that could block (a FIFO's open waits for a writer) or read forever (``/dev/zero``).
A size cap bounds memory before a byte is read; bad UTF-8 is reported at the line and column
of the first bad byte. Every refusal is an :class:`InputError` naming the file.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from vgp.errors import InputError

# The largest input shipped or benchmarked is 40 KB (tests/rules/port_rules.yaml); the biggest
# files vgp writes that it may read back are exported PDDL problems, whose distance table grows
# as the cells squared: 5.3 MB for a 20x20 board, about 27 MB for 30x30. 64 MiB keeps a 2x
# margin over those while bounding what a stray multi-gigabyte file costs before it is refused.
MAX_INPUT_BYTES = 64 * 2**20

_KINDS = (
    (stat.S_ISDIR, "is a directory, not a file"),
    (stat.S_ISFIFO, "is a FIFO (named pipe), not a regular file"),
    (stat.S_ISCHR, "is a character device, not a regular file"),
    (stat.S_ISBLK, "is a block device, not a regular file"),
    (stat.S_ISSOCK, "is a socket, not a regular file"),
)


def _refuse_special(mode: int, path: Path) -> None:
    for test, message in _KINDS:
        if test(mode):
            raise InputError(message, path)
    if not stat.S_ISREG(mode):
        raise InputError("not a regular file", path)


def not_regular(path: str | Path) -> str | None:
    """Why an existing ``path`` is no regular file (``"is a FIFO ..."``), or None when it is
    one or does not exist; from ``stat`` alone, so it never blocks."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    try:
        _refuse_special(mode, Path(path))
    except InputError as e:
        return e.message
    return None


def _too_large(size: int, limit: int, path: Path) -> InputError:
    return InputError(f"file too large: {size} bytes (the limit is {limit} bytes)", path)


def check_file(path: str | Path) -> Path:
    """``path`` if it names a regular file within the size cap; an :class:`InputError` if not."""
    p = Path(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputError("no such file", p) from None
    except OSError as e:
        raise InputError(f"cannot read file: {e.strerror}", p) from None
    _refuse_special(st.st_mode, p)
    if st.st_size > MAX_INPUT_BYTES:
        raise _too_large(st.st_size, MAX_INPUT_BYTES, p)
    return p


def read_bytes(path: str | Path, limit: int = MAX_INPUT_BYTES) -> bytes:
    """A regular file's bytes, at most ``limit`` of them (see the module doc)."""
    p = check_file(path)
    try:
        # O_NONBLOCK: should the path turn into a FIFO between stat and open, open returns at
        # once instead of waiting for a writer; fstat below then refuses it.
        fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError("no such file", p) from None
    except OSError as e:
        raise InputError(f"cannot read file: {e.strerror}", p) from None
    with os.fdopen(fd, "rb") as f:
        _refuse_special(os.fstat(f.fileno()).st_mode, p)
        data = f.read(limit + 1)  # one byte more tells a file that grew past the cap
    if len(data) > limit:
        raise _too_large(max(len(data), os.stat(p).st_size), limit, p)
    return data


def decode_utf8(data: bytes, path: str | Path | None = None) -> str:
    """``data`` as UTF-8 text; a bad byte is an :class:`InputError` at its line:col."""
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        start = data.rfind(b"\n", 0, e.start) + 1
        line = data.count(b"\n", 0, e.start) + 1
        col = len(data[start:e.start].decode("utf-8", errors="replace")) + 1
        raise InputError(
            f"not valid UTF-8: byte 0x{data[e.start]:02x} ({e.reason})", path, line, col
        ) from None


def read_text(path: str | Path, limit: int = MAX_INPUT_BYTES) -> str:
    """A regular UTF-8 text file's contents, checked as the module doc says."""
    return decode_utf8(read_bytes(path, limit), path)
