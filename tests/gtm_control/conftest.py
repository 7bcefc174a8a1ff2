"""GTM control tests: point FTGC_GTM_DATA at the CI copy of NASA's database (<repo>/../shared/data/gtm) when unset."""

from __future__ import annotations

import os
from pathlib import Path

_DEFAULT = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "gtm"
if "FTGC_GTM_DATA" not in os.environ and _DEFAULT.is_dir():
    os.environ["FTGC_GTM_DATA"] = str(_DEFAULT)
