"""Locating and verifying NASA's database: missing, wrong-hash and truncated files give one-line DataFileErrors.

These run without NASA's file (they write stand-ins to tmp_path); the byte-flipped copy needs the real file.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from gtm_skip import GTM_PATH, skip_no_gtm

from ftgc_codegen.errors import DataFileError, FtgcError
from ftgc_codegen.models.gtm import data

EXPECTED = "7f34845a54bcecdd788f91226b6be6b386612b3cb691a42538854b4c49466f5c"


def _one_line(exc: BaseException) -> str:
    msg = str(exc)
    assert "\n" not in msg
    return msg


def test_sha_constant_is_readme_value() -> None:
    assert data.SHA256 == EXPECTED
    assert issubclass(DataFileError, FtgcError)


def test_no_path_given(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The loader takes its path as an argument and never reads the environment (only the CLI does, at the edge:
    commands/_data.py): with $FTGC_GTM_DATA pointing at a real database, no path is still no database."""
    if GTM_PATH is not None:
        monkeypatch.setenv("FTGC_GTM_DATA", str(GTM_PATH))
    with pytest.raises(DataFileError) as ei:
        data.load(None)
    msg = _one_line(ei.value)
    for part in ("github.com/nasa/GTM_DesignSim", "NOSA 1.3", "FTGC_GTM_DATA", "--gtm-data"):
        assert part in msg
    assert data.find_path() is None


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(DataFileError) as ei:
        data.load(tmp_path / "nowhere")
    msg = _one_line(ei.value)
    assert "not found" in msg and str(tmp_path / "nowhere") in msg and "github.com/nasa/GTM_DesignSim" in msg
    with pytest.raises(DataFileError, match="not found"):
        data.load(tmp_path)  # an empty folder (explicit path, as --gtm-data gives it)


def test_wrong_hash(tmp_path: Path) -> None:
    bad = tmp_path / data.FILENAME
    bad.write_bytes(b"\0" * data.SIZE_BYTES)
    with pytest.raises(DataFileError) as ei:
        data.load(bad)
    msg = _one_line(ei.value)
    assert str(bad) in msg and EXPECTED in msg and "expected" in msg


def test_truncated(tmp_path: Path) -> None:
    bad = tmp_path / data.FILENAME
    bad.write_bytes(b"MATLAB 5.0 MAT-file" + b"\0" * 1000)
    with pytest.raises(DataFileError) as ei:
        data.load(tmp_path)  # folder holding the file
    msg = _one_line(ei.value)
    assert "truncated" in msg and str(bad) in msg and EXPECTED in msg


@skip_no_gtm
def test_corrupted_copy_of_real_file(tmp_path: Path) -> None:
    bad = tmp_path / data.FILENAME
    raw = bytearray(Path(GTM_PATH).read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    bad.write_bytes(bytes(raw))
    with pytest.raises(DataFileError, match=EXPECTED):
        data.load(bad)
    short = tmp_path / "short" / data.FILENAME
    short.parent.mkdir()
    short.write_bytes(bytes(raw[: len(raw) // 3]))
    with pytest.raises(DataFileError, match="truncated"):
        data.load(short)


@skip_no_gtm
def test_resolution_forms(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The file itself, a folder holding it, and a GTM_DesignSim checkout (gtm_design/config/...)."""
    checkout = tmp_path / "GTM_DesignSim"
    cfg = checkout / "gtm_design" / "config"
    cfg.mkdir(parents=True)
    target = cfg / data.FILENAME
    try:
        target.symlink_to(Path(GTM_PATH).resolve())
    except OSError:
        shutil.copy(GTM_PATH, target)
    assert data.resolve_path(checkout) == target
    assert data.resolve_path(cfg) == target
    assert data.resolve_path(target) == target
    loaded = data.load(checkout)
    assert loaded["C6_bas.data"].shape == (32, 27, 6)
    assert "Polynominal Fit Aero database" in loaded.version
    assert data.load(target) is loaded  # cached per file, whichever form named it


@pytest.mark.parametrize("where", ["missing", "unset", "other_model"])
def test_cli_trim_gtm_data_errors_are_one_line(tmp_path: Path, where: str) -> None:
    """ftgc-gen trim gtm --gtm-data PATH: a missing file is a one-line DataFileError, exit non-zero, no
    traceback (needs no data)."""
    env = {k: v for k, v in os.environ.items() if k != data.ENV_VAR}
    args = ["gtm", "--alt", "800", "--alt-unit", "ft", "--speed", "100", "--speed-unit", "kt"]
    if where == "missing":
        args += ["--gtm-data", str(tmp_path / "nope.mat")]
        want = f"--gtm-data {tmp_path / 'nope.mat'}: no {data.FILENAME} there"  # checked at the CLI edge
    elif where == "unset":
        want = "NASA GTM aero database not configured"
    else:
        args = ["b747", "--alt", "3000", "--speed", "150", "--gtm-data", str(tmp_path)]
        want = "--gtm-data applies to the gtm model only"
    cp = subprocess.run([sys.executable, "-m", "ftgc_codegen.cli", "trim", *args], capture_output=True, text=True,
                        cwd=Path(__file__).resolve().parents[2], env=env, timeout=120)
    assert cp.returncode != 0 and "Traceback" not in cp.stderr
    assert want in cp.stderr and len(cp.stderr.strip().splitlines()) == 1
