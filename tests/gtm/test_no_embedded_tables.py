"""Licence rule (data/gtm/README.md, SPEC §6): no file of the project and no generated code embeds NASA's table values.

Two checks: (a) 20 distinctive values of the .mat, in the usual print formats, appear in no text file under models/,
ftgc_codegen/, generated/, templates/; (b) every float literal with >= 8 significant digits in those files and in C
generated from the GTM aero function is compared against every table value of the .mat (rounded to the literal's
precision).
"""

from __future__ import annotations

import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from gtm_skip import GTM_PATH, needs_gtm

from ftgc_codegen.models.gtm import data

pytestmark = needs_gtm
ROOT = Path(__file__).resolve().parents[2]
SCAN_DIRS = ("ftgc_codegen",)  # the shipped models, generated code and templates live inside it
SKIP_PARTS = {"__pycache__", ".venv", "build", ".git"}
FLOAT = re.compile(r"(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")
MIN_SIG_EXACT = 7  # a literal that is exactly a table value (e.g. the 7-digit damage increments)
MIN_SIG = 8  # a literal that is a table value rounded to the literal's precision


def _table_values() -> np.ndarray:
    d = data.load(GTM_PATH)
    vals = [v.ravel() for k, v in d.arrays.items() if k.endswith(".data") or k.startswith("flaps.")]
    v = np.concatenate(vals)
    v = v[v != 0]
    # distinctive: not representable with 5 significant digits
    return np.unique(np.abs(v[np.array([float(f"{x:.5g}") != x for x in v])]))


@pytest.fixture(scope="module")
def values() -> np.ndarray:
    return _table_values()


def _text_files(extra: list[Path] | None = None) -> list[Path]:
    files = []
    for d in SCAN_DIRS:
        base = ROOT / d
        if base.is_dir():
            for p in base.rglob("*"):
                if p.is_file() and not SKIP_PARTS & set(p.relative_to(ROOT).parts) and p.stat().st_size < 50_000_000:
                    files.append(p)
    return files + (extra or [])


def _read_text(p: Path) -> str | None:
    raw = p.read_bytes()
    if b"\0" in raw[:8192]:
        return None
    return raw.decode("utf-8", errors="replace")


def _sig_digits(lit: str) -> int:
    mant = re.split(r"[eE]", lit.lstrip("+-"))[0].replace(".", "").lstrip("0")
    return len(mant)


class _Matcher:
    def __init__(self, vals: np.ndarray) -> None:
        self.vals = vals
        self.exact = {repr(float(x)) for x in vals}
        self.keys: dict[int, set[str]] = {}

    def hit(self, lit: str) -> bool:
        k = min(_sig_digits(lit), 17)
        if k >= MIN_SIG_EXACT and repr(abs(float(lit))) in self.exact:
            return True
        if k < MIN_SIG:
            return False
        if k not in self.keys:
            self.keys[k] = {f"{x:.{k - 1}e}" for x in self.vals}
        return f"{abs(float(lit)):.{k - 1}e}" in self.keys[k]


def _generated_gtm_c(tmp_path: Path) -> Path:
    from ftgc_codegen.models.gtm import aero

    f = aero.aero_function()
    out = tmp_path / "gtm_aero_codegen.c"
    cg = ca.CodeGenerator(out.name, {"with_header": False})
    cg.add(f)
    cg.add(f.jacobian())
    try:  # the whole plant f(x, u, p, tables) when the shared rigid-body equations are there
        from ftgc_codegen.models.gtm.aircraft import make_aircraft

        cg.add(make_aircraft(np.zeros(aero.N_TABLES)).plant_function())
    except ImportError:
        pass
    cg.generate(str(tmp_path) + "/")
    return out


def test_twenty_distinctive_values_not_in_repo(values: np.ndarray) -> None:
    rng = np.random.default_rng(7)
    pick = rng.choice(values, 20, replace=False)
    forms = {
        s
        for v in pick
        for x in (v, -v)
        for s in (repr(float(x)), f"{x:.16e}", f"{x:.15g}", f"{x:.10g}", f"{x:.8g}", f"{x:.6g}")
    }
    assert len(forms) >= 20 * 6
    offenders = []
    for p in _text_files():
        text = _read_text(p)
        if text is not None:
            offenders += [(str(p.relative_to(ROOT)), s) for s in forms if s in text]
    assert not offenders, offenders


def test_no_table_literal_in_repo_or_generated_c(values: np.ndarray, tmp_path: Path) -> None:
    gen = _generated_gtm_c(tmp_path)
    assert gen.stat().st_size > 1000 and "casadi_interpn" in gen.read_text()
    m = _Matcher(values)
    offenders = []
    n_lits = 0
    for p in _text_files([gen]):
        text = _read_text(p)
        if text is None:
            continue
        for lit in FLOAT.findall(text):
            n_lits += 1
            if m.hit(lit):
                offenders.append((p.name, lit))
    assert n_lits > 100
    assert not offenders, offenders[:20]


def test_matcher_catches_an_embedded_value(values: np.ndarray, tmp_path: Path) -> None:
    """The scan is not vacuous: a planted NASA value (full precision and 8 digits) is found."""
    m = _Matcher(values)
    long = [float(x) for x in values if _sig_digits(repr(float(x))) >= 15]
    short = [float(x) for x in values if _sig_digits(repr(float(x))) == 7]
    assert long and short
    v = long[len(long) // 2]
    assert m.hit(repr(v)) and m.hit(f"{-v:.7e}") and m.hit(f"{v:.16e}") and m.hit(f"{v:.10g}")
    assert m.hit(repr(short[0])) and m.hit(repr(-short[-1]))
    assert not m.hit("1.2345678901234567e-01") or 0.12345678901234567 in values
