"""External data read at the edge and passed down explicitly: NASA's GTM tables (--gtm-data PATH, else
$FTGC_GTM_DATA, read here once). The toolchain below the commands takes the path as an argument."""

from __future__ import annotations

import os
from pathlib import Path

GTM_ENV = "FTGC_GTM_DATA"


def gtm_data(given: str | os.PathLike[str] | None) -> Path | None:
    """--gtm-data PATH if given, else $FTGC_GTM_DATA, else None (a scenario that needs it says how to get it)."""
    if given is not None:
        return Path(given)
    env = os.environ.get(GTM_ENV)
    return Path(env) if env else None
