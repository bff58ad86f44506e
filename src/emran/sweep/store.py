"""The sweep's results on disk: one Parquet file per finished chunk of runs, keyed by hashes.

``DIR/rows/part-<key>.parquet`` holds the rows of a chunk (``<key>``: the first 16 hex digits
of the SHA-256 of its runs' sorted spec hashes); each is written under a hidden temporary name
in the same folder and renamed, so a file that exists is complete. ``DIR/rows`` reads as one
dataset with pyarrow, pandas (``pd.read_parquet``), polars or DuckDB
(``'DIR/rows/*.parquet'``). ``DIR/sweep.json`` records the spec the rows came from.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from emran.study.run import row_columns

__all__ = ["ResultStore", "row_schema"]

FORMAT = "emran-sweep/1"
_STRINGS = {"spec_hash", "controller", "settings", "robot", "plant", "scenario",
            "design_scenario", "truth", "reference", "reason"}
_INTEGERS = {"reference_seed", "seed", "draw", "draw_seed", "n_joints", "neurons_final",
             "neurons_max"}
_BOOLEANS = {"finite", "diverged"}
OLD_REASON = "not recorded (a row written before emran recorded why a run diverged)"
"""The ``reason`` a diverged row of an older sweep (no ``diverged`` column) reads with."""


def row_schema(n_joints: int = 2) -> pa.Schema:
    """The Arrow schema of a row (:func:`emran.study.run.row_columns`)."""
    def kind(name):
        if name in _STRINGS or name.endswith("_version"):
            return pa.string()
        if name in _INTEGERS:
            return pa.int64()
        return pa.bool_() if name in _BOOLEANS else pa.float64()

    return pa.schema([(name, kind(name)) for name in row_columns(n_joints)])


def _write_whole(path: Path, write) -> None:
    tmp = path.with_name(f".{path.name}.tmp")
    write(tmp)
    os.replace(tmp, path)


class ResultStore:
    """The folder of a sweep's results (see the module docstring)."""

    def __init__(self, folder):
        self.folder = Path(folder)
        self.rows_dir = self.folder / "rows"

    def create(self, manifest: dict) -> None:
        """Make the folders and record ``manifest``; a folder that holds another spec's rows
        or rows made with other settings (the manifests' ``provenance``) is refused
        (ValueError), so results of two different sweeps never mix."""
        self.rows_dir.mkdir(parents=True, exist_ok=True)
        path = self.folder / "sweep.json"
        manifest = {"format": FORMAT, **manifest}
        if path.exists():
            old = json.loads(path.read_text())
            if old.get("spec", {}).get("source") != manifest.get("spec", {}).get("source") \
                    and any(self.rows_dir.glob("part-*.parquet")):
                raise ValueError(f"out: {self.folder} holds the results of another spec; "
                                 f"choose another folder")
            made = [(m.get("provenance") or {}).get("settings_sha256") for m in (old, manifest)]
            if made[0] != made[1] and any(self.rows_dir.glob("part-*.parquet")):
                raise ValueError(f"out: {self.folder} holds rows made with other settings "
                                 f"(settings sha256 {made[0]}, now {made[1]}); choose another "
                                 "folder")
        _write_whole(path, lambda p: p.write_text(json.dumps(manifest, indent=1)))

    def manifest(self) -> dict:
        return json.loads((self.folder / "sweep.json").read_text())

    def parts(self) -> list[Path]:
        return sorted(self.rows_dir.glob("part-*.parquet"))

    def finished(self) -> set[str]:
        """The spec hashes of every row on disk."""
        done = set()
        for part in self.parts():
            done.update(pq.read_table(part, columns=["spec_hash"]).column(0).to_pylist())
        return done

    def write(self, rows: list[dict]) -> Path:
        """Write ``rows`` as one chunk file (whole, then renamed); returns its path."""
        key = hashlib.sha256(",".join(sorted(r["spec_hash"] for r in rows)).encode())
        path = self.rows_dir / f"part-{key.hexdigest()[:16]}.parquet"
        # the widest robot's columns: a chunk may mix robots (a 2-link row has no iae_3)
        table = pa.Table.from_pylist(rows, schema=row_schema(max(r["n_joints"] for r in rows)))
        _write_whole(path, lambda p: pq.write_table(table, p))
        return path

    def read(self):
        """Every row as a pandas DataFrame, one per spec hash, sorted by it."""
        import pandas as pd

        parts = self.parts()
        if not parts:
            return pd.DataFrame(columns=row_schema().names)
        frame = pd.concat([_with_divergence(pq.read_table(p).to_pandas()) for p in parts],
                          ignore_index=True)
        return (frame.drop_duplicates("spec_hash").sort_values("spec_hash")
                .reset_index(drop=True))


def _with_divergence(frame):
    """A part's rows with the ``diverged``, ``reason`` and ``design_scenario`` columns: a part
    written before they existed marked a diverged run by ``finite`` False alone, and its
    scenario was its design scenario, so its rows are kept, not lost."""
    if "design_scenario" not in frame:
        frame = frame.assign(design_scenario=frame["scenario"])
    if "diverged" not in frame:
        diverged = ~frame["finite"].astype(bool)
        frame = frame.assign(diverged=diverged,
                             reason=diverged.map({True: OLD_REASON, False: ""}))
    return frame
