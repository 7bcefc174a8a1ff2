"""Run docs/tutorial.md in a copy of the repository: files are written, shell blocks run, Python executed."""

import os
import re
import subprocess
import sys
from pathlib import Path

from .repo_copy import ROOT, make_copy, run_cli

BLOCK = re.compile(r"```(\w+)([^\n]*)\n(.*?)```", re.S)


def test_tutorial_runs_end_to_end(tmp_path):
    repo = make_copy(tmp_path)
    text = (ROOT / "docs" / "tutorial.md").read_text()
    ran = {"file": 0, "sh": 0, "python": 0}
    for lang, info, body in BLOCK.findall(text):
        info = info.strip()
        if lang == "python" and info.startswith("file="):
            path = repo / info.split("=", 1)[1]
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(body)
            ran["file"] += 1
        elif lang == "sh":
            for line in filter(None, (ln.strip() for ln in body.splitlines())):
                assert line.startswith("ftgc-gen "), line
                p = run_cli(repo, *line.split()[1:])
                assert p.returncode == 0, (line, p.stdout, p.stderr)
                ran["sh"] += 1
        elif lang == "python":
            p = subprocess.run([sys.executable, "-c", body], cwd=repo, capture_output=True, text=True,
                               env=dict(os.environ, PYTHONPATH=str(repo)), timeout=600)
            assert p.returncode == 0, p.stderr
            assert "alpha = 0.1" in p.stdout
            ran["python"] += 1
    assert ran == {"file": 2, "sh": 3, "python": 1}
    assert Path(repo / "out" / "check" / "tutorial_pitch" / "pitch_exact_margin.png").exists()
