"""Files written whole: to a temporary name in the same folder, then renamed with ``os.replace``.

An interrupted run (a crash, Ctrl-C, a full disk) then leaves the previous file or none, never a
half-written one. Every writer of results, CSV series, reports and figures goes through here
(saved learners have their own format in ``emran.network``, written the same way).
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["find_section", "null_non_finite", "replace_section", "save_figure", "write_json",
           "write_text", "written_whole"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def written_whole(path: str | Path, mode: str = "w", **open_kw) -> Iterator:
    """Open a temporary file beside ``path`` for writing; on a clean exit it becomes ``path``.

    ``mode`` is "w" (text, ``open_kw`` such as ``newline``) or "wb". On an exception the
    temporary file is removed and ``path`` is left as it was.

    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> with written_whole(folder / "a.txt") as fh:
    ...     _ = fh.write("whole")
    >>> (folder / "a.txt").read_text(), sorted(p.name for p in folder.iterdir())
    ('whole', ['a.txt'])
    """
    if mode not in ("w", "wb"):
        raise ValueError(f"mode must be 'w' or 'wb', got {mode!r}")
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".partial")
    try:
        with os.fdopen(fd, mode, **open_kw) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes the file private; give it the permissions a plain open() would
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` whole; returns the path."""
    with written_whole(path) as fh:
        fh.write(text)
    return Path(path)


def write_json(path: str | Path, data, **dumps_kw) -> Path:
    """Serialise ``data`` first (``json.dumps(data, **dumps_kw)``), then write it whole: a value
    JSON cannot take raises before the file is touched."""
    return write_text(path, json.dumps(data, **dumps_kw))


def find_section(text: str, start: str, end: str, where="the text") -> tuple[int, int]:
    """(first, last): where the markers ``start`` and ``end`` begin in ``text``; ValueError
    naming ``where`` unless both are there, in that order."""
    first, last = text.find(start), text.find(end)
    if first < 0 or last < first:
        raise ValueError(f"{where} has no section between {start!r} and {end!r}")
    return first, last


def replace_section(path: str | Path, start: str, end: str, section: str) -> Path:
    """Replace the text of ``path`` from the line ``start`` to the line ``end`` (both markers
    included) by ``section`` (which carries the markers again), written whole; a file without
    both markers, in that order, is refused before anything is written."""
    path = Path(path)
    text = path.read_text()
    first, last = find_section(text, start, end, path)
    return write_text(path, text[:first] + section + text[last + len(end):])


def null_non_finite(value):
    """``value`` (nested dicts, lists, tuples) with every non-finite float replaced by None:
    JSON has no NaN or inf, and a diverged run's metric is a fact to keep, not an error."""
    if isinstance(value, dict):
        return {k: null_non_finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [null_non_finite(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def save_figure(fig, path: str | Path, **savefig_kw) -> Path:
    """``fig.savefig`` to ``path`` whole, in the format its suffix names."""
    path = Path(path)
    with written_whole(path, "wb") as fh:
        fig.savefig(fh, format=path.suffix.lstrip(".") or "png", **savefig_kw)
    return path
