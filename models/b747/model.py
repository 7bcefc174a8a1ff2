"""Boeing 747-100/200 (CR-2144 data, seed §2.3.1): the plant, generated to C with its RK4 integrator.

The guidance and control loops of seed §4.4.2 are added here by the control-law work (issue 4).
"""

from ftgc_codegen.model import Model

from .aircraft import make_aircraft


def define() -> Model:
    return Model("b747", loops=[], plant=make_aircraft(),
                 description="Boeing 747-100/200, CR-2144 derivatives, seed reduced aero structure (eq. 2.39-2.44)")
