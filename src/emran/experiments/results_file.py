"""Reading a ``results.json`` that ``emran reproduce`` may not have written: the one place it is
checked, against the JSON Schema shipped beside this module (``results.schema.json``, format
version 2 of the README).

:func:`load_results` refuses, with a ValueError on one line naming the file, the JSON path and
the expectation: a file larger than :data:`MAX_BYTES` (before reading it), one that is not
JSON, nested deeper than :data:`MAX_DEPTH`, and any document the schema refuses (a wrong type, a
missing key, a version other than 2, a number that is not finite or larger than
:data:`MAX_MAGNITUDE`, as NaN, ``1e400`` or an integer beyond a float: JSON has no NaN, yet
Python's reader takes one). What passes is what
the report's code reads, so it renders without a TypeError or an OverflowError.
"""

from __future__ import annotations

import functools
import json
import math
from importlib import resources
from pathlib import Path

__all__ = ["MAX_BYTES", "MAX_DEPTH", "MAX_MAGNITUDE", "SCHEMA_FILE", "load_results", "schema",
           "validate_results"]

MAX_BYTES = 16 * 2**20
"""The largest results.json read (bytes): a run of ``emran reproduce`` writes some 200 kB."""
MAX_DEPTH = 64
"""The deepest nesting of objects and arrays read (the format goes 6 deep; the settings a
little more)."""
SCHEMA_FILE = "results.schema.json"
_MESSAGE_CHARS = 200  # a refused value is quoted, cut to this many characters
MAX_MAGNITUDE = 1e100
"""The largest number read: a figure of the format is far below (an IAE of a diverged run is
null), and the squares of a larger one overflow in the paired comparisons."""


@functools.cache
def schema() -> dict:
    """The JSON Schema of results.json (shipped with the package)."""
    return json.loads((resources.files("emran.experiments") / SCHEMA_FILE).read_text("utf-8"))


def _finite_number(checker, instance) -> bool:
    # a JSON number the report can format, square and divide: NaN and the infinities are no
    # JSON, and an integer past the largest float overflows the first float() it meets
    if isinstance(instance, bool) or not isinstance(instance, int | float):
        return False
    return abs(instance) <= MAX_MAGNITUDE  # False for NaN too


def _integer(checker, instance) -> bool:
    if isinstance(instance, bool):
        return False
    if isinstance(instance, float):
        return math.isfinite(instance) and instance.is_integer() and abs(instance) <= 2**53
    return isinstance(instance, int) and abs(instance) <= 2**53


@functools.cache
def _validator():
    import jsonschema

    base = jsonschema.Draft202012Validator
    checker = base.TYPE_CHECKER.redefine_many({"number": _finite_number, "integer": _integer})
    kind = jsonschema.validators.extend(base, type_checker=checker)
    return kind(schema())


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _explain(error) -> str:
    if error.validator == "type":
        expected = error.validator_value
        expected = " or ".join(expected) if isinstance(expected, list) else expected
        if expected in ("number", "integer"):
            expected = f"a finite {expected} of size at most {MAX_MAGNITUDE:g}"
        return f"expected {expected}, got {_short(error.instance)}"
    if error.validator == "const":
        return f"expected {error.validator_value!r}, got {_short(error.instance)}"
    if error.validator == "pattern":
        return (f"expected a plain file name beside results.json (no folder), got "
                f"{_short(error.instance)}")
    return " ".join(error.message.split())


def validate_results(results, where="results_json") -> None:
    """Refuse ``results`` (a parsed results.json) unless the schema takes it: a ValueError
    naming ``where``, the JSON path of the first problem and what was expected there."""
    import jsonschema

    error = jsonschema.exceptions.best_match(_validator().iter_errors(results))
    if error is not None:
        message = _explain(error)
        if len(message) > _MESSAGE_CHARS:
            message = message[:_MESSAGE_CHARS - 3] + "..."
        raise ValueError(f"{where}: at {error.json_path}: {message}")


def _depth(value) -> int:
    deepest, todo = 0, [(value, 1)]
    while todo:  # without recursion: the point is a document too deep to recurse on
        item, level = todo.pop()
        if isinstance(item, dict | list):
            deepest = max(deepest, level)
            if deepest > MAX_DEPTH:
                return deepest
            todo += [(v, level + 1) for v in (item.values() if isinstance(item, dict) else item)]
    return deepest


def load_results(path) -> dict:
    """The results.json at ``path``, checked (module docstring): nothing is parsed before its
    size is known, and nothing is returned that the schema does not take."""
    path = Path(path)
    where = f"results_json: {path}"
    if not path.is_file():
        raise ValueError(f"{where}: expected a results.json file, got "
                         + ("no such file" if not path.exists() else "not a regular file"))
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise ValueError(f"{where}: {size} bytes, larger than the {MAX_BYTES} a results.json "
                         f"may have")
    with path.open("rb") as fh:
        data = fh.read(MAX_BYTES + 1)  # bounded even if the file grows as it is read
    if len(data) > MAX_BYTES:
        raise ValueError(f"{where}: larger than the {MAX_BYTES} bytes a results.json may have")
    try:
        results = json.loads(data)
    except RecursionError:
        raise ValueError(f"{where}: nested deeper than {MAX_DEPTH} levels") from None
    except ValueError as exc:  # JSONDecodeError, UnicodeDecodeError, an integer of 4300 digits
        raise ValueError(f"{where}: not valid JSON ({' '.join(str(exc).split())})") from None
    if _depth(results) > MAX_DEPTH:
        raise ValueError(f"{where}: nested deeper than {MAX_DEPTH} levels")
    validate_results(results, where)
    return results
