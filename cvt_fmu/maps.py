"""Efficiency maps over ideal ratio x input torque x input speed x normal force, computed in parallel; and the
operating map of one design under its own clamping law (the quasi-static mode's CVT), cached."""

from __future__ import annotations

import ctypes
import functools
import json
import os
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from ._checks import check_positive
from .binaries import library
from .cache import cached, code_hash, key
from .executor import Executor
from .steady import DEFAULT_MAX_CREEP, torque_sweep
from .traction import Quadrature, default_quadrature

if TYPE_CHECKING:
    from .variators import Variator

__all__ = ["EfficiencyMap", "efficiency_map", "MAP_QUANTITIES", "OperatingMap", "OperatingMaps", "operating_map",
           "OPERATING_QUANTITIES"]

# quantity name -> function of an OperatingPoint
MAP_QUANTITIES = {
    "efficiency": lambda op: op.efficiency,
    "speed_efficiency": lambda op: op.speed_efficiency,
    "torque_efficiency": lambda op: op.torque_efficiency,
    "output_torque_Nm": lambda op: op.output_torque_Nm,
    "actual_ratio": lambda op: op.actual_ratio,
    "loss_slip_W": lambda op: op.power_loss.slip,
    "loss_spin_W": lambda op: op.power_loss.spin,
    "loss_bearing_W": lambda op: op.power_loss.bearing,
    "traction_safety_factor": lambda op: op.traction_safety_factor,
    "max_pressure_Pa": lambda op: op.max_pressure_Pa,
    "t_in": lambda op: op.t_in,
}


@dataclass
class EfficiencyMap:
    """Steady-state quantities on a grid (normal force, input speed, ideal ratio, input torque).

    Attributes
    ----------
    variator : str
    parameters : dict
        All variator parameters (flat), the creep limit and the quadrature.
    normal_force_N, input_speed_rad_s, ideal_ratio, input_torque_Nm : ndarray
        Grid axes, in this order.
    values : dict of ndarray
        One array per name in MAP_QUANTITIES, shape (forces, speeds, ratios, torques). Points beyond the
        traction capacity hold NaN and are marked False in ``feasible``.
    feasible : ndarray of bool
    """

    variator: str
    parameters: dict
    normal_force_N: np.ndarray
    input_speed_rad_s: np.ndarray
    ideal_ratio: np.ndarray
    input_torque_Nm: np.ndarray
    values: dict = field(repr=False)
    feasible: np.ndarray = field(repr=False)

    def save(self, path: str | os.PathLike) -> None:
        """Write ``path``.npz (arrays), ``path``.json (axes, parameters) and ``path``.csv (long format)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        axes: dict[str, Any] = {"normal_force_N": self.normal_force_N, "input_speed_rad_s": self.input_speed_rad_s,
                                "ideal_ratio": self.ideal_ratio, "input_torque_Nm": self.input_torque_Nm}
        np.savez_compressed(path.with_suffix(".npz"), feasible=self.feasible, **axes, **self.values)
        meta = {"variator": self.variator, "parameters": self.parameters,
                "axes": {k: v.tolist() for k, v in axes.items()}, "quantities": list(self.values),
                "shape": list(self.feasible.shape),
                "note": "infeasible points (demand above the traction capacity) hold NaN; see 'feasible'"}
        path.with_suffix(".json").write_text(json.dumps(meta, indent=2, default=str))
        grids = np.meshgrid(*axes.values(), indexing="ij")
        cols = list(axes) + ["feasible"] + list(self.values)
        data = np.column_stack([g.ravel() for g in grids] + [self.feasible.ravel().astype(float)]
                               + [v.ravel() for v in self.values.values()])
        np.savetxt(path.with_suffix(".csv"), data, delimiter=",", header=",".join(cols), comments="", fmt="%.9g")

    @classmethod
    def load(cls, path: str | os.PathLike) -> EfficiencyMap:
        """Read a map written by :meth:`save`."""
        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        with np.load(path.with_suffix(".npz")) as data:
            arrays = {k: data[k] for k in data.files}
        axes = {k: arrays.pop(k) for k in ("normal_force_N", "input_speed_rad_s", "ideal_ratio", "input_torque_Nm")}
        feasible = arrays.pop("feasible")
        return cls(meta["variator"], meta["parameters"], values=arrays, feasible=feasible, **axes)

    def plot(self, path: str | os.PathLike, quantity: str = "efficiency", force_index: int = 0) -> None:
        """Contour plots of a quantity over ratio x torque, one panel per input speed; saved as PNG."""
        from matplotlib.figure import Figure  # the object API: the host's backend is left alone

        n = len(self.input_speed_rad_s)
        fig = Figure(figsize=(4.5 * n, 4.4), layout="constrained")
        axs = fig.subplots(1, n, squeeze=False)
        z_all = self.values[quantity][force_index]
        finite = z_all[np.isfinite(z_all)]
        # round levels over the map's upper part (losses are large only at light load): steps of 1, 2 or 5 units
        # of the quantity's order, about 12 of them
        lo, hi = (np.percentile(finite, 20), finite.max()) if finite.size else (0.0, 1.0)
        step = next(s * 10.0 ** np.floor(np.log10(max(hi - lo, 1e-12) / 12)) for s in (1, 2, 5, 10)
                    if s * 10.0 ** np.floor(np.log10(max(hi - lo, 1e-12) / 12)) * 12 >= hi - lo)
        levels = np.arange(np.floor(lo / step) * step, hi + step, step)
        for ax, z, w in zip(axs[0], z_all, self.input_speed_rad_s):
            cs = ax.contourf(self.input_torque_Nm, self.ideal_ratio, z, levels=levels, cmap="viridis", extend="min")
            lines = ax.contour(self.input_torque_Nm, self.ideal_ratio, z, levels=levels[::2], colors="k", linewidths=0.5)
            ax.clabel(lines, fontsize=7, fmt="%.4g")
            beyond = ~np.isfinite(z)  # the demand exceeds the traction capacity (a creep beyond the limit)
            if beyond.any():
                ax.contourf(self.input_torque_Nm, self.ideal_ratio, beyond.astype(float), levels=[0.5, 1.5],
                            colors="none", hatches=["////"])
            ax.set_title(f"{self.variator}, {w * 30 / np.pi:.0f} rpm, F_N = {self.normal_force_N[force_index]:.0f} N",
                         fontsize=9)
            ax.set_xlabel("input torque [N m]")
            ax.set_ylabel("ideal speed ratio [-]")
        fig.colorbar(cs, ax=axs[0, -1], label=quantity)
        if not np.isfinite(z_all).all():
            fig.suptitle("hatched: beyond the traction capacity (no creep within the limit carries the torque)",
                         fontsize=9)
        fig.savefig(path, dpi=120)


def _row(args):
    variator, fn, w, ratio, torques, max_creep, quadrature = args
    points = torque_sweep(variator, w, fn, torques, ideal_ratio=ratio, max_creep=max_creep, quadrature=quadrature)
    return [None if op is None else [f(op) for f in MAP_QUANTITIES.values()] for op in points]


def efficiency_map(variator: Variator, ideal_ratios: npt.ArrayLike, input_torques_Nm: npt.ArrayLike,
                   input_speeds_rad_s: Iterable[float], normal_forces_N: Iterable[float], *,
                   max_creep: float = DEFAULT_MAX_CREEP, quadrature: Quadrature | None = None,
                   workers: int | None = None, executor: Executor | None = None) -> EfficiencyMap:
    """Compute an :class:`EfficiencyMap`; rows of torques run in parallel processes.

    Parameters
    ----------
    variator : Variator
    ideal_ratios, input_torques_Nm, input_speeds_rad_s, normal_forces_N : sequence of float
        Grid axes (speeds in rad/s, > 0; forces in N, > 0). Negative torques give reverse power flow.
    max_creep, quadrature
        As in :func:`cvt_fmu.steady.steady_state`.
    workers : int, optional
        Number of processes of the local executor (default: the number of CPUs; 1 runs in this process).
    executor : Executor, optional
        Where the rows run (default: a local process pool of ``workers``).
    """
    forces = np.array([check_positive("normal_forces_N", f) for f in normal_forces_N], dtype=float)
    speeds = np.array([check_positive("input_speeds_rad_s", w) for w in input_speeds_rad_s], dtype=float)
    ratios = np.asarray(ideal_ratios, dtype=float)
    torques = np.asarray(input_torques_Nm, dtype=float)
    for r in ratios:
        variator.tilt_angle(r)  # validates the ratio range before any work starts
    jobs = [(variator, fn, w, r, torques.tolist(), max_creep, quadrature) for fn in forces for w in speeds for r in ratios]
    rows = (executor or Executor(workers=workers)).map(_row, jobs, f"efficiency map of the {variator.name} variator")
    shape = (len(forces), len(speeds), len(ratios), len(torques))
    feasible = np.array([[op is not None for op in row] for row in rows]).reshape(shape)
    nan_row = [np.nan] * len(MAP_QUANTITIES)
    table = np.array([[nan_row if op is None else op for op in row] for row in rows], dtype=float).reshape(*shape, -1)
    values = {name: table[..., k] for k, name in enumerate(MAP_QUANTITIES)}
    q = quadrature or default_quadrature(variator.traction_model)
    params = dict(variator.parameters(), max_creep=max_creep, quadrature=[q.n_transverse, q.n_rolling])
    return EfficiencyMap(variator.name, params, forces, speeds, ratios, torques, values, feasible)


# ------------------------------------------------------------------------------------- operating map of a design
OPERATING_QUANTITIES = ("output_torque_Nm", "actual_ratio", "loss_slip_W", "loss_spin_W", "loss_bearing_W",
                        "traction_safety_factor", "normal_force_N")
# stored and interpolated as the output torque referred to the input (times the ideal ratio) and the speed
# efficiency (actual over ideal ratio): nearly linear over the ratio, where the torque and speed ratio are not
_REFERRED = {"output_torque_Nm": 1.0, "actual_ratio": -1.0}  # exponent of the ideal ratio
# the rows of a map's values as the C lookups read them: the quantities and the feasibility
_COLUMNS = {name: n for n, name in enumerate((*OPERATING_QUANTITIES, "feasible"))}


class _OpMap(ctypes.Structure):
    """CvtOpMap of cvt_fmu/_kernel/opmap.h."""

    _fields_ = [("n_speeds", ctypes.c_int), ("n_ratios", ctypes.c_int), ("n_torques", ctypes.c_int),
                ("n_columns", ctypes.c_int), ("speeds", ctypes.c_void_p),
                ("ratios", ctypes.c_void_p), ("torques", ctypes.c_void_p), ("first", ctypes.c_void_p),
                ("last", ctypes.c_void_p), ("values", ctypes.c_void_p), ("exponents", ctypes.c_void_p),
                ("output_torque_column", ctypes.c_int), ("feasible_column", ctypes.c_int)]


@functools.cache
def _lookups() -> Any:
    """cvt_opmap_lookup of binary ``maps``."""
    function = ctypes.CDLL(str(library("maps"))).cvt_opmap_lookup
    p = ctypes.c_void_p
    function.argtypes = [p, ctypes.c_int, p, p, ctypes.c_int, ctypes.c_int, p, p, p, p, ctypes.c_int, p, p, p, p]
    function.restype = ctypes.c_int
    return function


class _ClampingLaw(Protocol):
    """What an operating map reads of a design's clamping law: a :class:`cvt_fmu.dynamics.DynamicParameters` (a
    layer above this one)."""

    @property
    def clamping_mode(self) -> int: ...

    @property
    def max_creep(self) -> float: ...

    def normal_force(self, input_torque_Nm: npt.ArrayLike, tilt_angle_rad: npt.ArrayLike | None = None,
                     variator: Variator | None = None) -> np.ndarray: ...


@dataclass
class OperatingMap:
    """Steady operating points of one CVT design under its own clamping law, on a grid input speed x ideal ratio x
    input torque: the CVT of the quasi-static mode (vehicle/studies/quasistatic.py).

    Attributes
    ----------
    variator : str
    setup : dict
        The design (variator and dynamic parameters), the axes and the cache key.
    input_speed_rad_s, ideal_ratio, input_torque_Nm : ndarray
        Grid axes (increasing).
    values : dict of ndarray
        :data:`OPERATING_QUANTITIES`, each of shape (speeds, ratios, torques) (the output torque times the ideal
        ratio and the actual over the ideal ratio, the quantities interpolated). A demand beyond the traction
        capacity has no steady state: such nodes hold the values of the largest transmissible torque of their row
        (so that interpolation stays monotonic) and are False in ``feasible``.
    feasible : ndarray of bool
    """

    variator: str
    setup: dict
    input_speed_rad_s: np.ndarray
    ideal_ratio: np.ndarray
    input_torque_Nm: np.ndarray
    values: dict = field(repr=False)
    feasible: np.ndarray = field(repr=False)

    def save(self, path: str | os.PathLike) -> None:
        """Write the map to ``path`` (.npz, the set-up as JSON inside)."""
        np.savez_compressed(path, setup=json.dumps(self.setup), input_speed_rad_s=self.input_speed_rad_s,
                            ideal_ratio=self.ideal_ratio, input_torque_Nm=self.input_torque_Nm,
                            feasible=self.feasible, **self.values)

    @classmethod
    def load(cls, path: str | os.PathLike) -> OperatingMap:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        setup = json.loads(str(arrays.pop("setup")))
        return cls(setup["variator"], setup, arrays.pop("input_speed_rad_s"), arrays.pop("ideal_ratio"),
                   arrays.pop("input_torque_Nm"), feasible=arrays.pop("feasible"),
                   values={k: arrays[k] for k in OPERATING_QUANTITIES})

    def __post_init__(self):
        # the map as the C lookups read it (cvt_fmu/_kernel/opmap.h): a row per node (speed-major) of the
        # quantities and the feasibility; the transmissible torques of every (speed, ratio) node, its feasible nodes
        # first .. last (contiguous about 0)
        names = tuple(_COLUMNS)
        self._values = np.ascontiguousarray(np.stack([np.asarray(self.values[name], float).ravel()
                                                      for name in OPERATING_QUANTITIES]
                                                     + [self.feasible.astype(float).ravel()], axis=1))
        self._exponents = np.array([_REFERRED.get(name, 0.0) for name in names])
        self._axes = [np.ascontiguousarray(a, dtype=float)
                      for a in (self.input_speed_rad_s, self.ideal_ratio, self.input_torque_Nm)]
        n_t = len(self.input_torque_Nm)
        feasible = self.feasible.reshape(-1, n_t)
        self._first = np.argmax(feasible, axis=1).astype(np.intc)
        self._last = (n_t - 1 - np.argmax(feasible[:, ::-1], axis=1)).astype(np.intc)
        p = ctypes.c_void_p
        self._c = _OpMap(len(self.input_speed_rad_s), len(self.ideal_ratio), n_t, len(names),
                         *(p(a.ctypes.data) for a in self._axes), p(self._first.ctypes.data),
                         p(self._last.ctypes.data), p(self._values.ctypes.data), p(self._exponents.ctypes.data),
                         _COLUMNS["output_torque_Nm"], _COLUMNS["feasible"])

    def __getstate__(self) -> dict:
        # the fields only: the C view holds pointers, which do not pickle (a map sent to a sweep's workers), and is
        # made again where the map is unpickled
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.__post_init__()

    def at_output_torque(self, speed: npt.ArrayLike, ratio: npt.ArrayLike, output_torque: npt.ArrayLike,
                         quantities: Iterable[str] = OPERATING_QUANTITIES,
                         input_torque_guess: npt.ArrayLike | None = None) -> dict[str, np.ndarray]:
        """The operating points that deliver ``output_torque`` [N m] at input ``speed`` [rad/s] and ideal
        ``ratio`` (arrays): dict of the ``quantities`` (default :data:`OPERATING_QUANTITIES`) plus
        ``input_torque_Nm`` and ``limited`` (True where the demand exceeds the traction capacity: the point is the
        capacity's). ``input_torque_guess`` (an earlier answer) only shortens the search."""
        speed, ratio, t_out = _flat(speed, ratio, output_torque)
        guess = None if input_torque_guess is None else np.broadcast_to(np.asarray(input_torque_guess, float), t_out.shape)
        return _lookup([self], None, None, True, (speed, ratio, t_out), tuple(quantities), guess)

    def at_input_torque(self, speed: npt.ArrayLike, ratio: npt.ArrayLike, input_torque: npt.ArrayLike,
                        quantities: Iterable[str] = OPERATING_QUANTITIES) -> dict[str, np.ndarray]:
        """The operating points at input ``speed`` [rad/s], ideal ``ratio`` and ``input_torque`` [N m]; as
        :meth:`at_output_torque` (``limited``: beyond the capacity or the torque axis)."""
        return _lookup([self], None, None, False, tuple(_flat(speed, ratio, input_torque)), tuple(quantities), None)


class OperatingMaps:
    """The :class:`OperatingMap` of one design at several bulk temperatures of its fluid (the warm-up's axis,
    docs/powertrain.md "Warm-up"): every quantity linear in the temperature between two nodes, held beyond the
    first and the last. A node's map is made when a point first needs it (``build(temperature_C)``, cached on
    disk like every operating map). With one node the temperature is not used (a transmission held at it)."""

    def __init__(self, temperatures_C: Iterable[float], build: Callable[[float], OperatingMap]):
        self.temperatures_C = np.array(list(temperatures_C), dtype=float)
        if len(self.temperatures_C) == 0 or np.any(np.diff(self.temperatures_C) <= 0):
            raise ValueError("the temperatures of the operating maps must be one or more increasing values")
        self._build = build
        self._maps: dict[int, OperatingMap] = {}

    def map(self, node: int) -> OperatingMap:
        """The operating map at node ``node`` of :attr:`temperatures_C` (made on first use)."""
        if node not in self._maps:
            self._maps[node] = self._build(float(self.temperatures_C[node]))
        return self._maps[node]

    @property
    def setups(self) -> list[dict]:
        """The set-ups of the node maps made so far."""
        return [self._maps[k].setup for k in sorted(self._maps)]

    def at_output_torque(self, temperature_C: npt.ArrayLike, speed: npt.ArrayLike, ratio: npt.ArrayLike,
                         output_torque: npt.ArrayLike, quantities: Iterable[str] = OPERATING_QUANTITIES,
                         input_torque_guess: npt.ArrayLike | None = None) -> dict[str, np.ndarray]:
        """:meth:`OperatingMap.at_output_torque` at the bulk ``temperature_C`` [degC] of each point."""
        guess = None if input_torque_guess is None else np.asarray(input_torque_guess, float).ravel()
        return self._blend(True, temperature_C, (speed, ratio, output_torque), tuple(quantities), guess)

    def at_input_torque(self, temperature_C: npt.ArrayLike, speed: npt.ArrayLike, ratio: npt.ArrayLike,
                        input_torque: npt.ArrayLike, quantities: Iterable[str] = OPERATING_QUANTITIES
                        ) -> dict[str, np.ndarray]:
        """:meth:`OperatingMap.at_input_torque` at the bulk ``temperature_C`` [degC] of each point."""
        return self._blend(False, temperature_C, (speed, ratio, input_torque), tuple(quantities), None)

    def _blend(self, at_output, temperature_C, points, quantities, guess):
        *flat, temp = _flat(*points, temperature_C)
        guess = None if guess is None else np.broadcast_to(guess, temp.shape)
        if len(self.temperatures_C) == 1:
            return _lookup([self.map(0)], None, None, at_output, tuple(flat), quantities, guess)
        k, frac = _locate(self.temperatures_C, temp)
        cells = np.flatnonzero(np.bincount(k, minlength=len(self.temperatures_C) - 1))
        used = set(cells.tolist()) | set((cells + 1).tolist())
        maps = [self.map(n) if n in used else None for n in range(len(self.temperatures_C))]
        return _lookup(maps, k, frac, at_output, tuple(flat), quantities, guess)


def _lookup(maps, node, weight, at_output, points, quantities, guess):
    """The C lookup (cvt_fmu/_kernel/opmap.c) at flat arrays of points (speed, ratio, torque): in one map (node
    None), or between the maps at node and node + 1 of each point, linear with ``weight`` (None where unused)."""
    unknown = [q for q in quantities if q not in OPERATING_QUANTITIES]
    if unknown:
        raise ValueError(f"quantities {unknown} are not among the operating map's {', '.join(OPERATING_QUANTITIES)}")
    speed, ratio, torque = (np.ascontiguousarray(a, dtype=float) for a in points)
    n = len(speed)
    columns = np.array([_COLUMNS[q] for q in quantities], dtype=np.intc)
    out, t_in, limited = np.empty((len(columns), n)), np.empty(n), np.empty(n, dtype=np.uint8)
    keep = [np.ascontiguousarray(a, dtype=t) if a is not None else None  # alive during the call
            for a, t in ((node, np.intc), (weight, float), (guess, float))]
    data = lambda a: None if a is None else a.ctypes.data  # noqa: E731
    table = (ctypes.c_void_p * len(maps))(*(None if m is None else ctypes.addressof(m._c) for m in maps))
    rc = _lookups()(ctypes.addressof(table), len(maps), data(keep[0]), data(keep[1]), int(at_output), n, data(speed), data(ratio),
                    data(torque), data(keep[2]), len(columns), data(columns), data(out), data(t_in), data(limited))
    if rc:
        raise RuntimeError(f"the operating maps' lookup failed (code {rc})")
    result = {name: out[c] for c, name in enumerate(quantities)}
    result.update(input_torque_Nm=t_in, limited=limited.astype(bool))
    return result


def _flat(*arrays):
    return (a.ravel() for a in np.broadcast_arrays(*(np.atleast_1d(np.asarray(x, float)) for x in arrays)))


def _locate(axis, x):
    """Index k and fraction of ``x`` in the increasing ``axis`` (clamped to its ends)."""
    x = np.clip(np.asarray(x, float), axis[0], axis[-1])
    k = np.clip(np.searchsorted(axis, x, side="right") - 1, 0, len(axis) - 2)
    return k, (x - axis[k]) / (axis[k + 1] - axis[k])


def _operating_row(args):
    """One row of an operating map: the steady points at one input speed and ratio over the torques."""
    from .steady import TractionLimitError, steady_state

    variator, parameters, speed, ratio, torques = args
    forces = parameters.normal_force(torques, variator.tilt_angle(ratio), variator)
    row = []
    for t, fn in zip(torques, forces):
        try:
            op = steady_state(variator, speed, float(fn), ideal_ratio=ratio, input_torque_Nm=float(t),
                              max_creep=parameters.max_creep, capacity=False)
        except TractionLimitError:
            row.append(None)
            continue
        row.append((op.output_torque_Nm, op.actual_ratio, op.power_loss.slip, op.power_loss.spin,
                    op.power_loss.bearing, min(op.traction_safety_factor, 1e6), float(fn)))
    return row


def operating_map(variator: Variator, parameters: _ClampingLaw, input_speeds_rad_s: Iterable[float],
                  ideal_ratios: npt.ArrayLike, input_torques_Nm: npt.ArrayLike, executor: Executor | None = None,
                  cache: bool = True) -> OperatingMap:
    """The :class:`OperatingMap` of a design (a Variator and the :class:`cvt_fmu.dynamics.DynamicParameters` of
    its clamping law and creep limit) on the given axes: from the cache when it holds it (keyed on the design, the
    axes and the content of the physics sources), else computed with the steady solver, rows in parallel on
    ``executor`` (default: a local process pool), and cached."""

    speeds = np.array([check_positive("input_speeds_rad_s", w) for w in input_speeds_rad_s], dtype=float)
    ratios = np.asarray(ideal_ratios, dtype=float)
    torques = np.asarray(input_torques_Nm, dtype=float)
    for name, axis in (("input_speeds_rad_s", speeds), ("ideal_ratios", ratios), ("input_torques_Nm", torques)):
        if len(axis) < 2 or np.any(np.diff(axis) <= 0):
            raise ValueError(f"{name} must have at least two increasing values")
    for r in ratios:
        variator.tilt_angle(r)  # validates the ratio range before any work starts
    parameters.normal_force(0.0, variator.tilt_range_rad[0], variator)  # a clamping law to evaluate
    design = _design(variator, parameters)
    axes = {"input_speed_rad_s": speeds.tolist(), "ideal_ratio": ratios.tolist(), "input_torque_Nm": torques.tolist()}
    name = map_file(variator, parameters, speeds, ratios, torques)

    def compute() -> OperatingMap:
        code = code_hash(__name__, variator, parameters)  # the steady physics, the variator's and the clamping law's
        return _compute(variator, parameters, speeds, ratios, torques, design, axes, name, code, executor)

    if not cache:
        return compute()
    return cached(name, compute, OperatingMap.load, lambda value, tmp: value.save(tmp))


def _design(variator, parameters) -> dict:
    """What an operating map depends on of a design: the variator's values and the clamping law's."""
    return {"variator": variator.parameters(), "clamping_mode": int(parameters.clamping_mode),
            **{k: getattr(parameters, k) for k in ("normal_force_N", "cam_preload_N", "cam_gain_N_per_Nm",
                                                   "normal_force_min_N", "normal_force_max_N", "max_creep",
                                                   "clamping_safety_factor")}}


def map_file(variator: Variator, parameters: _ClampingLaw, input_speeds_rad_s: npt.ArrayLike,
             ideal_ratios: npt.ArrayLike, input_torques_Nm: npt.ArrayLike) -> str:
    """The cache entry of an operating map: keyed on the design, the axes and the content of the code that
    computes it (this module's, the variator's and the clamping law's, with everything they import)."""
    axes = [np.asarray(a, float).tolist() for a in (input_speeds_rad_s, ideal_ratios, input_torques_Nm)]
    return f"maps/operating-{key('operating-map', [_design(variator, parameters), axes], __name__, variator, parameters)}.npz"


def _compute(variator, parameters, speeds, ratios, torques, design, axes, entry, code, executor) -> OperatingMap:
    """The operating map computed with the steady solver, rows in parallel on ``executor``."""
    jobs = [(variator, parameters, w, r, torques) for w in speeds for r in ratios]
    began = time.perf_counter()
    rows = (executor or Executor()).map(_operating_row, jobs, f"operating map of the {variator.name} CVT")
    shape = (len(speeds), len(ratios), len(torques))
    feasible = np.array([[p is not None for p in row] for row in rows]).reshape(shape)
    table = np.full((*shape, len(OPERATING_QUANTITIES)), np.nan)
    for n, row in enumerate(rows):
        i, j = divmod(n, len(ratios))
        ok = [k for k, p in enumerate(row) if p is not None]
        if not ok:
            raise ValueError(f"no transmissible torque at {speeds[i]:g} rad/s and ratio {ratios[j]:g}: the design "
                             "carries no load there")
        for k in range(len(torques)):  # beyond the capacity: the largest transmissible torque's point
            source = row[k] if row[k] is not None else row[min(ok, key=lambda q: abs(q - k))]
            table[i, j, k] = source
    setup = {"variator": variator.name, "design": design, "axes": axes, "key": entry, "code": code,
             "seconds": time.perf_counter() - began, "points": int(np.prod(shape)), "feasible": int(feasible.sum())}
    values = {name: table[..., q] * ratios[None, :, None] ** _REFERRED.get(name, 0.0)
              for q, name in enumerate(OPERATING_QUANTITIES)}
    return OperatingMap(variator.name, setup, speeds, ratios, torques, values, feasible)
