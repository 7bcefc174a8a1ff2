"""docs/tutorial.md runs end to end in a project folder outside the checkout, with this environment's ftgc."""

import sys

from .tutorial_runner import run_tutorial


def test_tutorial_runs_end_to_end(tmp_path):
    ran = run_tutorial(tmp_path / "pitch_project", [sys.executable, "-m", "ftgc_codegen.cli"], sys.executable)
    assert ran == {"file": 2, "sh": 3, "python": 1}
    # the user's model went to the project folder, nothing into the shipped tree
    from ftgc_codegen import paths

    assert not (paths.SHIPPED_GENERATED / "tutorial_pitch").exists()
