"""ftgc: symbolic SDC loops -> checks -> generated C (SDRE Riccati step) -> runtime for damaged-aircraft GNC."""

from __future__ import annotations

from typing import Any

__all__ = ["load_controller", "load_plant"]


def __getattr__(name: str) -> Any:
    # imported on first use, so that `import ftgc_codegen` (every ftgc-gen command) does not load numpy and the build
    if name in __all__:
        from . import runtime

        return getattr(runtime, name)
    raise AttributeError(f"module 'ftgc_codegen' has no attribute {name!r}")
