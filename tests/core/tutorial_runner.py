"""Run docs/tutorial.md in a project folder: files are written, shell blocks run with a given ftgc-gen, Python
executed with a given interpreter. Used against the checkout (test_tutorial.py) and an installed wheel
(test_wheel.py)."""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
BLOCK = re.compile(r"```(\w+)([^\n]*)\n(.*?)```", re.S)


def run_tutorial(project: Path, ftgc_gen: list[str], python: str, env: dict[str, str] | None = None) -> dict:
    """Run every block of the tutorial in ``project``; returns how many of each kind ran."""
    text = (ROOT / "docs" / "tutorial.md").read_text()
    env = dict(os.environ if env is None else env)
    env.pop("PYTHONPATH", None)  # nothing of the checkout on the path: only what is installed
    ran = {"file": 0, "sh": 0, "python": 0}
    project.mkdir(parents=True, exist_ok=True)
    for lang, info, body in BLOCK.findall(text):
        info = info.strip()
        if info.startswith("file="):
            path = project / info.split("=", 1)[1]
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(body)
            ran["file"] += 1
        elif lang == "sh":
            for line in filter(None, (ln.strip() for ln in body.splitlines())):
                assert line.startswith("ftgc-gen "), line
                p = subprocess.run([*ftgc_gen, *line.split()[1:]], cwd=project, env=env, capture_output=True,
                                   text=True, timeout=900)
                assert p.returncode == 0, (line, p.stdout, p.stderr)
                ran["sh"] += 1
        elif lang == "python":
            p = subprocess.run([python, "-c", body], cwd=project, capture_output=True, text=True, env=env,
                               timeout=600)
            assert p.returncode == 0, p.stderr
            assert "alpha = 0.1" in p.stdout
            ran["python"] += 1
    assert (project / "out" / "check" / "tutorial_pitch" / "pitch_exact_margin.png").exists()
    assert (project / "generated" / "tutorial_pitch" / "manifest.json").exists()
    assert list((project / "build" / "tutorial_pitch").glob("libtutorial_pitch-*.so"))
    return ran
