"""Compile the C library shipped in ``emran/export/c`` with the system's C compiler.

The sources are package data (declared in pyproject.toml), so an installed ``emran`` can build
them: :func:`source_dir` finds them, :func:`compile_shared` turns them (plus any extra C file, e.g.
a generated header's wrapper) into a shared object for ctypes.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from importlib import resources
from pathlib import Path

__all__ = ["C_FLAGS", "MAX_JOINTS", "SOURCES", "compile_shared", "find_compiler", "source_dir"]

SOURCES = ("emran_net.c", "emran_smc.c")
HEADER = "emran.h"
MAX_JOINTS = 8
"""EMRAN_MAX_JOINTS the Python bindings are compiled with (the structs' array sizes)."""

C_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-pedantic", "-ffp-contract=off")
"""Flags of every build: ISO C99, optimised, and no fused multiply-add contraction (the Python's
kernels round every product and sum, so the C must too to match them to the last bit)."""


def source_dir() -> Path:
    """The folder holding ``emran.h``, ``emran_net.c`` and ``emran_smc.c``."""
    return Path(str(resources.files("emran.export") / "c"))


def find_compiler(cc: str | None = None) -> str:
    """``cc``, else $CC, else the first of cc, gcc, clang on PATH; RuntimeError if none."""
    for name in (cc, os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return name
    raise RuntimeError("no C compiler found (set CC or install gcc)")


def compile_shared(out_dir, extra_sources=(), include_dirs=(), cc: str | None = None,
                   name: str = "libemran.so") -> Path:
    """Build the library (and ``extra_sources``) into ``out_dir/name``; returns its path.

    Raises RuntimeError with the compiler's message when the build fails.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    src = source_dir()
    target = out_dir / name
    command = [find_compiler(cc), *C_FLAGS, "-fPIC", "-shared", f"-DEMRAN_MAX_JOINTS={MAX_JOINTS}",
               f"-I{src}", *(f"-I{d}" for d in include_dirs),
               *(str(src / s) for s in SOURCES), *(str(s) for s in extra_sources),
               "-o", str(target), "-lm"]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"C build failed ({' '.join(command)}):\n{done.stderr}")
    return target
