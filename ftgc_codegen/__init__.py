"""ftgc: symbolic SDC loops -> checks -> generated C (SDRE Riccati step) -> runtime for damaged-aircraft GNC."""

from .runtime import load_controller, load_plant

__all__ = ["load_controller", "load_plant"]
