"""The written procedures of ``tools/`` that chose a preset's numbers, run as their tests run
them: the module loaded from its file, its ``main()`` called, its last printed line (the
choice) returned."""

import importlib.util
from pathlib import Path

TOOLS = Path(__file__).parents[1] / "tools"


def choice_of(tool: str, capsys) -> str:
    """The last line ``tools/<tool>.py``'s main() prints."""
    spec = importlib.util.spec_from_file_location(tool, TOOLS / f"{tool}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    module.main()
    return capsys.readouterr().out.splitlines()[-1]
