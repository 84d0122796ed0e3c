"""cvt-fmu: physics-based traction-drive CVT models (EHL contacts), steady state and dynamics, as FMI 2.0 FMUs.

The public names below are imported on first use, so that importing the package (an FMU's runtime does) costs
nothing and pulls in neither scipy nor matplotlib.
"""

import importlib

__version__ = "0.1.0"

_EXPORTS = {
    "HertzContact": "hertz", "hertz_contact": "hertz", "EfficiencyMap": "maps", "efficiency_map": "maps",
    "Solid": "materials", "TractionFluid": "materials", "ContactPoint": "steady", "OperatingPoint": "steady",
    "PowerLoss": "steady", "TractionLimitError": "steady", "max_input_torque": "steady", "steady_state": "steady",
    "torque_sweep": "steady", "Quadrature": "traction", "contact_traction": "traction",
    "limiting_traction": "traction", "FullToroidalVariator": "variators", "HalfToroidalVariator": "variators",
    "PlanetaryVariator": "variators", "ToroidalVariator": "variators", "Variator": "variators",
    "make_variator": "variators", "DynamicCVT": "dynamics", "DynamicParameters": "dynamics", "Clamping": "dynamics",
    "build_cvt_fmu": "fmu",
}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *_EXPORTS])
