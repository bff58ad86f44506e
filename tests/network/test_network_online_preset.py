"""``EMRANConfig.online()`` is the choice of its written procedure (docs/online-preset.md)."""

import importlib.util
from pathlib import Path

import pytest

from emran import EMRANConfig
from emran.bench import datasets

TOOL = Path(__file__).parents[2] / "tools" / "choose_online_preset.py"


def test_the_preset_is_the_choice_of_its_written_procedure(capsys):
    """tools/choose_online_preset.py, run on its training streams, chooses the preset's
    joint output-weight filter and q ceiling (a changed stream or grid that chooses others
    makes this fail)."""
    if not Path(datasets.abalone_path()).is_file():
        pytest.skip(f"no Abalone file at {datasets.abalone_path()} (set EMRAN_ABALONE)")
    spec = importlib.util.spec_from_file_location("choose_online_preset", TOOL)
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    tool.main()
    chosen = capsys.readouterr().out.splitlines()[-1]
    p = EMRANConfig.online()
    assert chosen.startswith(f"chosen: {{'joint_output_weights': {p.joint_output_weights}, "
                             f"'process_noise_ratio': {p.process_noise_ratio}}} on ")
