"""MkDocs hook: the committed figures of the result files become part of the site.

``BENCHMARKS.md`` (read by the Results page) shows ``benchmarks/*.png``; those files live at the
repository's top, outside ``docs/``, so they are added to the build as they are, under
``assets/benchmarks/``, never copied into ``docs/``.
"""

from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
FIGURE_FOLDERS = ("benchmarks",)


def on_files(files, config):
    for folder in FIGURE_FOLDERS:
        for path in sorted((ROOT / folder).glob("*.png")):
            files.append(File.generated(config, f"assets/{folder}/{path.name}",
                                        abs_src_path=str(path)))
    return files
