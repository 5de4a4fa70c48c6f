"""Three-dimensional trailer liftoff model of Li (2001), solved fast and exactly.

References
----------
[Li2001] J. Li, "Three-Dimensional Rigid Body Trailer Liftoff Model", MSc thesis,
    University of Tennessee, Knoxville, August 2001.
"""

__version__ = "0.1.0"
#: Version of the equations and solver; a saved table records it and is refused on mismatch.
MODEL_VERSION = "li2001-newton/1"

from .config import DEFAULT_PRESET, PRESETS, ConfigError, load_trailer  # noqa: E402
from .extended import (  # noqa: E402
    ExtendedLiftoff,
    ExtendedSteady,
    solve_liftoff_extended,
    solve_steady_extended,
)
from .liquid import Tank  # noqa: E402
from .road import Road, parse_angle  # noqa: E402
from .solve import (  # noqa: E402
    CargoSwing,
    LiftoffPoint,
    LiftoffSolution,
    Status,
    SteadyState,
    liftoff,
    solve_liftoff,
    solve_steady,
    steady_roll,
)
from .table import LiftoffLookup, LiftoffTable, build_table, load_table  # noqa: E402
from .trailer import HungCargo, Trailer  # noqa: E402

__all__ = [
    "DEFAULT_PRESET",
    "MODEL_VERSION",
    "PRESETS",
    "CargoSwing",
    "ConfigError",
    "ExtendedLiftoff",
    "ExtendedSteady",
    "HungCargo",
    "LiftoffLookup",
    "LiftoffPoint",
    "LiftoffSolution",
    "LiftoffTable",
    "Road",
    "Status",
    "SteadyState",
    "Tank",
    "Trailer",
    "__version__",
    "build_table",
    "liftoff",
    "load_table",
    "load_trailer",
    "parse_angle",
    "solve_liftoff",
    "solve_liftoff_extended",
    "solve_steady",
    "solve_steady_extended",
    "steady_roll",
]
