"""The B747 scenarios (registered on import): doublets and the hold (flights.py), approach and landing (landing.py)."""

from . import flights, landing  # noqa: F401
