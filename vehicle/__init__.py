"""The powertrain around the CVT (engine, launch clutch, vehicle, driver, ratio controller, stepped and ideal
transmissions), each an FMI 2.0 co-simulation FMU, and the co-simulation master that runs drive cycles.

Fast studies: :func:`quasi_static` (the backward model of a scenario) and :func:`optimal_ratio` (the fuel-optimal
ratio schedule, by dynamic programming on the same model).
"""

__all__ = ["quasi_static", "optimal_ratio"]


def __getattr__(name):  # lazy: importing the package loads no model
    if name == "quasi_static":
        from .quasistatic import quasi_static

        return quasi_static
    if name == "optimal_ratio":
        from .optimal import optimal_ratio

        return optimal_ratio
    raise AttributeError(f"module 'vehicle' has no attribute {name!r}")
