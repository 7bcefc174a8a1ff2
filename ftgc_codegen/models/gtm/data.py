"""Locate, verify and load NASA's GTM aero database at run time (never vendored; see models/gtm/README.md).

The file is ``T2_polynomial_aerodatabase.mat`` of github.com/nasa/GTM_DesignSim (NOSA 1.3), at
``gtm_design/config/`` in a checkout. Licence rule (data/gtm/README.md "Using it in the project"): the project reads it
from a path the user gives and neither copies it nor embeds its numbers in code or generated files.

The path is always given (an argument here, never the environment): the CLI passes ``--gtm-data PATH`` or, when that
is absent, ``$FTGC_GTM_DATA``, read once at the edge (ftgc_codegen/commands/_data.py). PATH may be the .mat itself, a
folder holding it, or a GTM_DesignSim checkout.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from ftgc_codegen.errors import DataFileError

FILENAME = "T2_polynomial_aerodatabase.mat"
ENV_VAR = "FTGC_GTM_DATA"  # read by the CLI only (commands/_data.py); named here for the message
# data/gtm/README.md "SHA-256 of the source files" (GTM_DesignSim v1308 == HEAD 9717143).
SHA256 = "7f34845a54bcecdd788f91226b6be6b386612b3cb691a42538854b4c49466f5c"
SIZE_BYTES = 1154557
HOW_TO_GET = (
    f"get {FILENAME} from github.com/nasa/GTM_DesignSim (NASA Open Source Agreement, NOSA 1.3; file "
    f"gtm_design/config/{FILENAME}) and set {ENV_VAR}=<the .mat, its folder or the checkout> or pass --gtm-data PATH"
)
# Places inside a given folder where the file may sit (folder itself, GTM_DesignSim checkout, gtm_design folder).
_SUBPATHS = (FILENAME, f"gtm_design/config/{FILENAME}", f"config/{FILENAME}")


def resolve_path(path: str | os.PathLike[str] | None = None) -> Path:
    """The database file at ``path`` (file, folder or checkout); DataFileError when none is given or it is not
    there."""
    if path is None or not str(path):
        raise DataFileError(f"NASA GTM aero database not configured ({ENV_VAR} unset): {HOW_TO_GET}")
    p = Path(path).expanduser()
    if p.is_file():
        return p
    if p.is_dir():
        for sub in _SUBPATHS:
            if (p / sub).is_file():
                return p / sub
    raise DataFileError(f"NASA GTM aero database not found at {p}: {HOW_TO_GET}")


def find_path(path: str | os.PathLike[str] | None = None) -> Path | None:
    """Like resolve_path but None instead of an error (for optional features and test skips)."""
    try:
        return resolve_path(path)
    except DataFileError:
        return None


def _sha256(p: Path) -> str:
    h = hashlib.sha256()
    with p.open("rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def verify(p: Path) -> None:
    """Raise DataFileError naming the file and the expected SHA-256 if it is truncated or altered."""
    size = p.stat().st_size
    if size < SIZE_BYTES:
        raise DataFileError(f"{p} is truncated ({size} of {SIZE_BYTES} bytes); expected SHA-256 {SHA256}: {HOW_TO_GET}")
    digest = _sha256(p)
    if digest != SHA256:
        raise DataFileError(f"{p} has SHA-256 {digest}, expected {SHA256} (not NASA's file): {HOW_TO_GET}")


@dataclass(frozen=True)
class GTMData:
    """The database as plain float64 numpy arrays, keyed '<table>.<field>' (e.g. 'C6_bas.data', 'dC3_p.phat')."""

    path: Path
    arrays: dict[str, np.ndarray] = field(repr=False)
    version: str = ""

    def __getitem__(self, key: str) -> np.ndarray:
        return self.arrays[key]


def _flatten(obj: object, prefix: str, out: dict[str, np.ndarray]) -> None:
    names = getattr(obj, "_fieldnames", None)
    if names is not None:
        for n in names:
            _flatten(getattr(obj, n), f"{prefix}.{n}", out)
        return
    a = np.asarray(obj)
    if a.dtype.kind in "fiu":
        out[prefix] = np.array(a, dtype=np.float64)


@lru_cache(maxsize=4)
def _load_cached(p: str, mtime_ns: int, size: int) -> GTMData:
    import scipy.io

    path = Path(p)
    verify(path)
    try:
        mat = scipy.io.loadmat(str(path), squeeze_me=True, struct_as_record=False)
    except Exception as exc:  # any reader failure means a bad data file for the user
        raise DataFileError(f"{path} could not be read as a MATLAB file ({exc}); expected SHA-256 {SHA256}") from exc
    arrays: dict[str, np.ndarray] = {}
    for key, val in mat.items():
        if not key.startswith("__"):
            _flatten(val, key, arrays)
    for a in arrays.values():
        a.setflags(write=False)
    return GTMData(path=path, arrays=arrays, version=str(mat.get("ver", "")))


def load(path: str | os.PathLike[str] | None) -> GTMData:
    """Resolve, verify (SHA-256) and load the database; cached per file (path, mtime, size)."""
    p = resolve_path(path).resolve()
    st = p.stat()
    return _load_cached(str(p), st.st_mtime_ns, st.st_size)
