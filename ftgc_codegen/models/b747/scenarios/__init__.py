"""The B747 scenarios (registered on import): doublets and the hold (flights.py), approach and landing (landing.py),
the asymmetric failures of issue 14 flown to a landing (failures.py)."""

from . import failures, flights, landing  # noqa: F401
