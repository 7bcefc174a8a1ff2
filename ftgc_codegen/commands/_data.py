"""External data read at the edge and passed down explicitly: NASA's GTM tables (--gtm-data PATH, else
$FTGC_GTM_DATA). This is the one place the environment is read for it: a command-line default, like $CC for the
compiler, so CI and a shell session need not repeat the flag. Everything below the commands (scenarios, campaigns,
the report, the GTM model's loader) takes the path as an argument and fails with a one-line error without one."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import DataFileError

GTM_ENV = "FTGC_GTM_DATA"


def gtm_data(given: str | os.PathLike[str] | None) -> Path | None:
    """--gtm-data PATH if given (checked now, with the GTM model's own resolver, so a wrong path fails before any
    work), else $FTGC_GTM_DATA, else None (a scenario that needs it says how to get it)."""
    if given is not None:
        from ..registry import model_module

        data = model_module("gtm", "data")
        if data.find_path(given) is None:
            raise DataFileError(f"--gtm-data {given}: no {data.FILENAME} there; give the file, a folder holding it, "
                                "or a GTM_DesignSim checkout (github.com/nasa/GTM_DesignSim)")
        return Path(given)
    env = os.environ.get(GTM_ENV)
    return Path(env) if env else None
