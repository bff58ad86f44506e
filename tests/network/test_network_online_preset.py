"""``EMRANConfig.online()`` is the choice of its written procedure (docs/online-preset.md)."""

from pathlib import Path

import pytest

from emran import EMRANConfig
from emran.bench import datasets
from procedures import choice_of


def test_the_preset_is_the_choice_of_its_written_procedure(capsys):
    """tools/choose_online_preset.py, run on its training streams, chooses the preset's
    joint output-weight filter and q ceiling (a changed stream or grid that chooses others
    makes this fail)."""
    if not Path(datasets.abalone_path()).is_file():
        pytest.skip(f"no Abalone file at {datasets.abalone_path()} (set EMRAN_ABALONE)")
    chosen = choice_of("choose_online_preset", capsys)
    p = EMRANConfig.online()
    assert chosen.startswith(f"chosen: {{'joint_output_weights': {p.joint_output_weights}, "
                             f"'process_noise_ratio': {p.process_noise_ratio}}} on ")
