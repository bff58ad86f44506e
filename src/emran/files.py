"""Files written whole: to a temporary name in the same folder, then renamed with ``os.replace``.

An interrupted run (a crash, Ctrl-C, a full disk) then leaves the previous file or none, never a
half-written one. Every writer of results, CSV series, reports and figures goes through here
(saved learners have their own format in ``emran.network``, written the same way).
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["STAGING_PREFIX", "file_stem", "find_section", "inside", "null_non_finite", "publish",
           "remove_stale_staging", "replace_section", "save_figure", "staged", "write_json",
           "write_text", "written_whole"]

STAGING_PREFIX = ".emran-partial-"
"""The hidden folders inside an output folder where a command's files are written first
(:func:`staged`); the process id follows, so that a killed run's folder is known as stale."""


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


def file_stem(name: str) -> str:
    """``name`` (a controller's or scenario's display name) as a file name a shell takes
    unquoted: letters, digits and ``. _ + -``, every other run of characters one ``_``.

    >>> file_stem("NN-SMC, Table II rho_s, u_n = 0 outside")
    'NN-SMC_Table_II_rho_s_u_n_0_outside'
    >>> file_stem("NN-SMC (cold start)"), file_stem("TDE+NN-SMC")
    ('NN-SMC_cold_start', 'TDE+NN-SMC')
    """
    stem = re.sub(r"[^A-Za-z0-9.+-]+", "_", name).strip("_.")
    if not stem:
        raise ValueError(f"name: expected some letters or digits, got {name!r}")
    return stem


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, another user's
        return True
    return True


def remove_stale_staging(out: Path) -> list[Path]:
    """Remove the staging folders in ``out`` that a killed run left (their process is gone);
    returns them. A folder of a run still going is left alone."""
    removed = []
    for folder in Path(out).glob(STAGING_PREFIX + "*"):
        match = re.match(re.escape(STAGING_PREFIX) + r"(\d+)-", folder.name)
        if folder.is_dir() and not folder.is_symlink() and (
                match is None or not _pid_alive(int(match.group(1)))):
            shutil.rmtree(folder, ignore_errors=True)
            removed.append(folder)
    return removed


def inside(folder: str | Path, name: str | Path, what: str) -> Path:
    """``folder / name`` resolved (links followed); a ValueError naming ``what`` unless it
    stays inside ``folder`` (resolved too): an absolute ``name``, a ``..`` or a symbolic link
    that leads out is refused.

    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> inside(folder, "a.png", "figure") == (folder / "a.png").resolve()
    True
    >>> inside(folder, "../a.png", "figure")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: figure: '../a.png' leads outside ...
    """
    root = Path(folder).resolve()
    path = (root / name).resolve()
    if not path.is_relative_to(root):
        raise ValueError(f"{what}: {str(name)!r} leads outside {root} (to {path})")
    return path


def publish(staging: str | Path, out: str | Path) -> None:
    """Move every file and folder of ``staging`` into ``out``, each replacing the entry of its
    name (an entry, not what a link there points to), so a failed run leaves nothing behind
    that looks complete."""
    staging, out = Path(staging), Path(out)
    for item in sorted(staging.iterdir()):
        target = out / item.name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(item, target)


@contextmanager
def staged(out: str | Path) -> Iterator[Path]:
    """A fresh hidden folder inside ``out`` (made if needed) to write a command's files into;
    on a clean exit they are published into ``out`` (:func:`publish`), on an exception none
    is, and the folder is removed either way. The folders that killed runs left go first
    (:func:`remove_stale_staging`).

    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> with staged(out) as folder:
    ...     _ = write_text(folder / "a.txt", "whole")
    >>> sorted(p.name for p in out.iterdir())
    ['a.txt']
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    remove_stale_staging(out)
    folder = Path(tempfile.mkdtemp(prefix=f"{STAGING_PREFIX}{os.getpid()}-", dir=out))
    try:
        yield folder
        publish(folder, out)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
