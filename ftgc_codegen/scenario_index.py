"""The names of the registered scenarios, without importing them (ftgc-gen list answers at once).

ftgc_codegen.scenarios registers them on import (numpy, CasADi, SciPy, the aircraft); a test keeps this tuple equal to
that registry, so a new scenario that is not listed here fails the suite instead of going missing from `list`.
"""

NAMES = ("b747-approach", "b747-fpa-doublet", "b747-hold", "b747-landing", "b747-rate-doublets", "gtm-aoa-doublet",
         "gtm-stabilize", "gtm-trim", "ref-servo-step", "uav-glideslope", "uav-thrust-loss",
         "uav-thrust-loss-uncertain")
