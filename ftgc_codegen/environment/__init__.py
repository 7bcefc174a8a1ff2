"""Disturbances and realism for closed-loop flight simulation (pure numpy; off by default, seeded).

- wind.py: steady wind, crosswind, boundary-layer shear (MIL-F-8785C log profile, power law), linear shear layer,
  microburst (Oseguera-Bowles), 1-cosine discrete gust (MIL-F-8785C).
- turbulence.py: Dryden continuous turbulence (MIL-F-8785C form; MIL-HDBK-1797's equivalent form explained),
  u, v, w and p, q, r, exactly discretised at any step.
- sensors.py: measurement noise and bias per state channel, with a ``typical`` preset.
- actuators.py: first-order lag per actuator (exact for a held command) and a whole-step transport delay.
- perturb.py: state jumps at onset times.
- spec.py: the CLI flags (``add_arguments``, ``from_args``) and campaign tables (``from_mapping``).
- air_data.py: ``InertialSmoothing``, air data blended with the inertial velocity (what a controller may be given
  instead of raw vane alpha and pitot airspeed; closed_loop.fly(air_data=...)).
- bundle.py: ``Disturbances``, what a run steps: ``environment``, ``measure``, ``actuators``, ``perturb``, ``reset``,
  ``describe``.
"""

from .actuators import Actuators
from .air_data import InertialSmoothing
from .bundle import Disturbances
from .spec import (
    DisturbanceSpec,
    add_arguments,
    from_args,
    from_mapping,
    spec_from_args,
    spec_from_mapping,
)
from .turbulence import DrydenTurbulence, dryden_parameters
from .units import DisturbanceSpecError

__all__ = ["Actuators", "Disturbances", "DisturbanceSpec", "DisturbanceSpecError", "DrydenTurbulence",
           "InertialSmoothing", "add_arguments", "dryden_parameters", "from_args", "from_mapping", "spec_from_args",
           "spec_from_mapping"]
