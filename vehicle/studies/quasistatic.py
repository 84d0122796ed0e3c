"""Quasi-static (backward) drive-cycle model of a scenario: the fast path to a cycle's fuel.

The trace gives the wheels' speed; the same road load, inertias and final drive as the chassis model give the
power the wheels need; the transmission is at its steady operating point at the ratio the strategy asks for, and
the engine at its BSFC map. Interval by interval (the trace's own 1 s, or ``substeps`` parts of it):

* wheels: E = m_eff (v1^2 - v0^2) / 2 + F_roll s + F_grade s + rho Cd A dt (v0 + v1)(v0^2 + v1^2) / 8, the exact
  integrals over a linear speed of the chassis's road load (vehicle/components/laws.py); the final drive's
  efficiency on the power's way;
* CVT: the output disc's inertia added to the torque at the output, then the operating map of the design under
  its own clamping law (:class:`cvt_fmu.maps.OperatingMap`, the steady solver) gives the input torque, the actual
  ratio and the losses at the ideal ratio of the strategy: the controller's (vehicle/design/control.py) optimal
  operating line of the engine's power, in the speed band, behind the same first-order target filter (its mean
  over the interval), the ratio
  within the command range and the tilt's rate limit (the controller's feed-forward holds the target: the engine
  runs at it unless the ratio saturates; a co-simulation's engine follows its target within 0.05 s). Demands
  beyond the traction capacity are counted and run at the capacity;
* ideal CVT: the same strategy, lossless; six-speed: the shift schedule of the transmission (the same law,
  vehicle/components/laws.py) on the engine speed and the throttle, at least ``min_gear_time_s`` in a gear (the
  gear an interval's middle runs in: :func:`_shift_schedule`); a shift falls at the start of the interval whose
  speeds select it, and its change of the engine's speed is the inertia torque of the intervals the forward model's
  ratio ramp covers (``shift_time_s`` = 0.4 s: :func:`_rate`);
* launch clutch: locked above its full engagement speed; below it, it slips where its capacity (the engine speed's
  engagement of vehicle/components/clutch.py) cannot carry the torque, the transmission's input torque plus the inertia
  torque of the disc and the transmission's input (on a schedule, one ratio per interval), the engine at the speed
  where it can; open (the engine idling, the brakes doing the work) when the disc turns below the engagement start and the
  torque is negative (the engagement law of the forward model's clutch, inverted);
* engine: brake torque = the transmission's input torque + the inertia torques of the engine, flywheel, clutch disc
  and CVT input (J alpha, alpha the forward difference of the interval speeds, a shift's over its ramp), the fuel at
  that torque (:func:`engine_fuel`); closed throttle limits the engine braking, an inertia torque's too (the brakes
  take the rest: a flywheel slowing faster than the engine's drag allows pushes the car off the trace), fuel cut-off above
  ``fuel_cut_speed_rpm`` at closed throttle, idle at rest. A demand beyond full load is counted and fuelled at
  the full-load BSFC (a co-simulated car falls behind there and makes the work up later).

:func:`interval_points` is the per-interval model at any ratio schedule; :func:`quasi_static` runs the strategy's
schedule and :mod:`vehicle.optimal` searches the best one with the same function. Left out: the roller inertias
(their kinetic energy is a fraction of a per cent of the input disc's), the torsional dampers' losses (dynamic
only), the driver's trace-following errors.
"""

from __future__ import annotations

import functools
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from cvt_fmu.constants import RPM
from cvt_fmu.executor import Executor
from cvt_fmu.maps import OPERATING_QUANTITIES, OperatingMap, OperatingMaps, operating_map
from cvt_fmu.warmup import NODES, TEMPERATURE_NODES_C, WarmUpResult

from ..components.chassis import road_load
from ..components.controller import RatioController
from ..components.engine import EngineMap
from ..components.laws import GEARS, engagement_speed, into_stage, next_gear, through_stage
from ..design.resolved import VARIANTS, Design, resolve
from ..design.scenario import Scenario
from .summary import Run, Summary, summarise, warm_up_account

if TYPE_CHECKING:
    from cvt_fmu.variators import Variator

__all__ = ["quasi_static", "QuasiStaticResult", "cvt_operating_map", "cvt_operating_maps", "warm_up", "Trace", "trace",
           "interval_points",
           "strategy_ratio", "evaluate_schedule", "MAP_SPEEDS_RPM"]

MAP_SPEEDS_RPM = (400.0, 800.0, 1200.0, 1600.0, 2000.0, 2500.0, 3000.0, 3600.0, 4500.0, 6000.0)
MAP_RATIOS, MAP_TORQUES = 13, 26  # nodes over the ratio range and over the torque range
WARM_UP_TOLERANCE_K, WARM_UP_ITERATIONS = 0.05, 10  # the warm-up's fixed point: largest change of the bulk temperature


@dataclass
class Trace:
    """The scenario's cycle as intervals, with everything that does not depend on the transmission's ratio."""

    design: Design
    variant: str
    dt: np.ndarray            # [s] per interval
    time: np.ndarray          # [s] interval starts
    v0: np.ndarray            # [m/s] speeds at the interval ends
    v1: np.ndarray
    params: dict              # resolved parameters of the components (component -> name -> value), and the CVT's
    engine_map: EngineMap
    wheel_energy: dict        # [J] per interval: kinetic, aero, rolling, grade
    output_speed: np.ndarray  # [rad/s] final-drive input (transmission output) mean speed per interval
    output_torque: np.ndarray  # [N m] at the transmission output (its output disc's inertia torque included)
    moving: np.ndarray        # bool: the car moves in the interval
    output_inertia: np.ndarray  # [N m] the part of output_torque that accelerates the CVT's output disc
    opmap: OperatingMaps | None = None  # the CVT's operating maps over its bulk temperature (the traction CVT only)
    temperature_C: np.ndarray | None = None  # [degC] the CVT's bulk temperature per interval (the traction CVT only)

    @property
    def wheel_power(self) -> np.ndarray:
        return sum(self.wheel_energy.values()) / self.dt

    @property
    def inertias(self) -> tuple[float, float]:
        """[kg m^2] at the engine speed (engine and flywheel) and at the transmission's input speed (clutch disc and
        the transmission's input: the CVT's input disc with its lumped inertia, or the baseline's input)."""
        cl = self.params["clutch"]
        j_in = self.params["cvt_inertias"]["input"] if self.variant == "cvt" else \
            self.params["transmission"]["input_inertia_kg_m2"]
        return cl["engine_inertia_kg_m2"], cl["disc_inertia_kg_m2"] + j_in


def trace(design: Design, variant: str = "cvt", substeps: int = 1, opmap: OperatingMap | None = None,
          executor: Executor | None = None) -> Trace:
    """The ratio-independent part of the backward model: the intervals of the cycle, the power the wheels and the
    final drive need, and for the traction CVT its operating maps (:func:`cvt_operating_maps`; ``opmap``: the map
    of a CVT held at its fluid's temperature, given) and its bulk temperature, the fluid's (a warm-up changes it:
    :func:`quasi_static`)."""
    if not (isinstance(substeps, int) and 1 <= substeps <= 100):
        raise ValueError(f"substeps = {substeps!r} is outside the allowed range [1, 100]")
    resolved = design.parameters[variant]  # the same parameters as the co-simulation's FMUs
    params = {name: dict(resolved[name]) for name in ("chassis", "engine", "clutch")}
    params["controller"] = dict(resolved["controller"]) if variant != "stepped" else {}
    if variant != "cvt":
        params["transmission"] = dict(resolved["transmission"])
    cycle = design.cycle
    t_end = design.stop_time_s
    nodes = np.array(cycle.times, float)
    nodes = nodes[nodes < t_end]
    nodes = np.append(nodes, t_end)
    fine = np.append((nodes[:-1, None] + np.diff(nodes)[:, None] * np.arange(substeps) / substeps).ravel(), nodes[-1])
    # the trace the co-simulated driver follows (its smoothing window), at the intervals' ends: kept with the design
    window = resolved["driver"]["trace_smoothing_s"]
    key = ("trace speeds", substeps, window)
    derived = _derived(design)
    if key not in derived:
        derived[key] = np.array([cycle.smoothed(float(t), window)[0] for t in fine])
    speeds = derived[key]
    v0, v1, dt = speeds[:-1], speeds[1:], np.diff(fine)
    c = params["chassis"]
    m_eff = c["mass_kg"] + c["wheel_inertia_kg_m2"] / c["wheel_radius_m"] ** 2
    energy = {"kinetic": 0.5 * m_eff * (v1**2 - v0**2), **road_load(c).interval_energies_J(v0, v1, dt)}
    p_wheel = sum(energy.values()) / dt
    eta = c["final_drive_efficiency"]
    p_fd = into_stage(p_wheel, p_wheel >= 0.0, eta)
    w_out = _final_drive_speed(c, 0.5 * (v0 + v1))
    moving = w_out > 1e-6
    t_out = np.divide(p_fd, w_out, out=np.zeros_like(p_fd), where=moving)
    inertia_out = np.zeros_like(t_out)
    if variant == "cvt":  # the CVT's output disc turns with the final drive
        cvt = design.cvt
        params["cvt_inertias"] = dict(cvt.inertias_kg_m2)
        params["tilt_rate"] = {**_tilt_table(cvt.variator), "rate_rad_s": cvt.dynamic.actuator_rate_limit_rad_s}
        inertia_out = params["cvt_inertias"]["output"] * _final_drive_speed(c, v1 - v0) / dt
        t_out = t_out + inertia_out
        if opmap is not None and design.warm_up is not None:
            raise ValueError("an operating map given for a CVT that warms up: its maps are over the temperature "
                             "(cvt_operating_maps)")
        maps = (cvt_operating_maps(design, executor) if opmap is None else
                OperatingMaps([cvt.variator.fluid.temperature_C], lambda _: opmap))
        temperature = np.full(len(v0), cvt.variator.fluid.temperature_C)
        return Trace(design, variant, dt, fine[:-1], v0, v1, params, design.engine_map, energy, w_out, t_out,
                     moving, inertia_out, maps, temperature)
    return Trace(design, variant, dt, fine[:-1], v0, v1, params, design.engine_map, energy, w_out, t_out,
                 moving, inertia_out)


def _final_drive_speed(chassis: dict, v: np.ndarray) -> np.ndarray:
    """Speed [rad/s] of the final drive's input (the transmission's output) at the car's speed v [m/s]."""
    return v / chassis["wheel_radius_m"] * chassis["final_drive_ratio"]


@functools.lru_cache(maxsize=32)
def _tilt_table(variator: Variator) -> dict:
    """The ideal ratio at 400 tilts over the range (a variator is immutable: computed once)."""
    tilts = np.linspace(*variator.tilt_range_rad, 400)
    return {"tilts": tilts, "ratios": np.array([variator.ideal_ratio(x) for x in tilts])}


def cvt_operating_map(design: Design, executor: Executor | None = None,
                      temperature_C: float | None = None) -> OperatingMap:
    """The operating map of the scenario's CVT under its clamping law (cached per design; computed with the steady
    solver on ``executor``, default a local process pool): speeds :data:`MAP_SPEEDS_RPM`, the ratio range in
    :data:`MAP_RATIOS` nodes, input torques from 1.3 times the closed-throttle torque at the top of the engine
    speed band to 1.3 times the engine's largest full-load torque in :data:`MAP_TORQUES` nodes; at the fluid's
    bulk ``temperature_C`` (default the scenario's). Kept with the design while it lives: a run's key and
    look-up cost more than the quasi-static run's arithmetic."""
    derived = _derived(design)
    if ("operating map", temperature_C) not in derived:
        derived["operating map", temperature_C] = _cvt_operating_map(design, executor, temperature_C)
    return derived["operating map", temperature_C]


def _cvt_operating_map(design: Design, executor: Executor | None, temperature_C: float | None) -> OperatingMap:
    variator, parameters = design.cvt.variator, design.cvt.dynamic
    if temperature_C is not None:
        variator = variator.at_fluid_temperature(temperature_C)
    engine = design.engine_map
    t_lo = 1.3 * engine.closed_throttle_torque(design.speed_band_rad_s[1])
    t_hi = 1.3 * float(np.max(engine.full_load_torques))
    return operating_map(variator, parameters, np.array(MAP_SPEEDS_RPM) * RPM,
                         np.linspace(*variator.ratio_range, MAP_RATIOS), np.linspace(t_lo, t_hi, MAP_TORQUES),
                         executor=executor)


_DERIVED: dict[int, tuple[weakref.ref, dict]] = {}


def _derived(design: Design) -> dict:
    """What the studies derive from a resolved design (immutable), kept while it lives."""
    k = id(design)
    entry = _DERIVED.get(k)
    if entry is None or entry[0]() is not design:
        entry = (weakref.ref(design, functools.partial(_forget, k)), {})
        _DERIVED[k] = entry
    return entry[1]


def _forget(k: int, _: weakref.ref) -> None:
    _DERIVED.pop(k, None)


def cvt_operating_maps(design: Design, executor: Executor | None = None) -> OperatingMaps:
    """The CVT's operating maps over its bulk temperature: one node, the fluid's temperature, for a CVT held there;
    :data:`cvt_fmu.warmup.TEMPERATURE_NODES_C` for one that warms up (each node's map made when the warm-up first
    reaches it)."""
    if design.warm_up is None:
        return OperatingMaps([design.cvt.variator.fluid.temperature_C], lambda t: cvt_operating_map(design, executor))
    return OperatingMaps(TEMPERATURE_NODES_C, lambda t: cvt_operating_map(design, executor, t))


# ---------------------------------------------------------------------------------------- per-interval model
def _clutch_speed(p: dict, torque: np.ndarray) -> np.ndarray:
    """Engine speed [rad/s] at which the launch clutch's capacity equals ``torque``."""
    return engagement_speed(torque / p["max_torque_Nm"], p["engage_start_rpm"], p["engage_full_rpm"])


def interval_points(tr: Trace, ratio: np.ndarray, actual_ratio: np.ndarray | None = None, full: bool = True) -> dict:
    """The drivetrain of every interval at the ideal ``ratio`` (shape (intervals,) or (intervals, candidates);
    the stepped car's gear ratio as output over input speed): engine speed and torque without the inertia
    torques, the fuel rate there and its slope in the torque, the transmission's point and the wheel power the
    drivetrain carries (the demand, or with the engine at closed throttle or the clutch open, what reaches the
    wheels; the brakes take the rest). Arrays of ``ratio``'s shape, and the schedule's ``shifts`` (:func:`_shifts`).
    The traction CVT's input speed follows from its actual ratio, found by iterating from ``actual_ratio`` (default:
    the ideal one; one step when given).
    ``full=False`` leaves out the CVT's losses and what the drivetrain carries where the engine limits it (the
    engine's point is complete): the strategy's and the optimiser's fast path."""
    ratio = np.asarray(ratio, float)
    shape = ratio.shape
    col = (lambda a: a[:, None]) if ratio.ndim == 2 else (lambda a: a)
    w_out, t_out = np.broadcast_to(col(tr.output_speed), shape), np.broadcast_to(col(tr.output_torque), shape)
    moving = np.broadcast_to(col(tr.moving), shape)
    demand = np.broadcast_to(col(tr.wheel_power), shape)
    op: dict[str, np.ndarray] = {}
    if tr.variant == "cvt":
        assert tr.opmap is not None  # the traction CVT's trace carries its map
        quantities = OPERATING_QUANTITIES if full else ("actual_ratio",)
        guess = None
        assert tr.temperature_C is not None
        temp = np.broadcast_to(col(tr.temperature_C), shape)
        if actual_ratio is None:
            first = tr.opmap.at_output_torque(temp, np.where(moving, w_out / ratio, 0.0), ratio, t_out,
                                              ("actual_ratio",))
            actual_ratio, guess = first["actual_ratio"], first["input_torque_Nm"]
        op = tr.opmap.at_output_torque(temp, np.where(moving, w_out / actual_ratio.reshape(shape), 0.0), ratio, t_out,
                                       quantities, guess)
        op = {k: v.reshape(shape) for k, v in op.items()}
        t_in, actual = op["input_torque_Nm"], op["actual_ratio"]
    else:
        t_in, actual = _gear_input_torque(tr, t_out, ratio), ratio
    w_in = np.where(moving, w_out / actual, 0.0)
    t_in = np.where(moving, t_in, 0.0)
    # launch clutch and engine
    cl, en, m = tr.params["clutch"], tr.params["engine"], tr.engine_map
    w_idle, w_full, w_start = en["idle_speed_rpm"] * RPM, cl["engage_full_rpm"] * RPM, cl["engage_start_rpm"] * RPM
    # a slipping clutch carries the disc's and the transmission input's inertia torque too (known on a schedule,
    # one ratio per interval; the optimiser's candidates leave it out)
    shifts = _shifts(tr, ratio)
    disc_torque = tr.inertias[1] * _rate(w_in, tr.dt, shifts) if ratio.ndim == 1 else np.zeros(shape)
    slipping = (w_in < w_full) & (t_in > 0.0)
    w_e = np.where(slipping, np.maximum(w_in, _clutch_speed(cl, t_in + disc_torque)), w_in)
    open_ = moving & (t_in <= 0.0) & (w_in < w_start)  # the disc too slow to drag the engine: the clutch is open
    w_e = np.where(open_ | ~moving, w_idle, np.maximum(w_e, w_idle * (t_in > 0.0)))
    slip_speed = np.where((t_in > 0.0) & (w_e > w_in), w_e - w_in, 0.0)
    t_ct = m.closed_throttle_torque(w_e)
    braking = moving & ~open_ & (t_in < t_ct)  # the engine cannot absorb that much: closed throttle
    limited = braking | open_
    t_c = np.where(open_ | ~moving, 0.0, np.maximum(t_in, t_ct))
    # what the drivetrain carries where the engine limits it: the transmission forward from the clutch's torque
    carried_out = t_out
    if full and np.any(limited):
        if tr.variant == "cvt":
            assert tr.opmap is not None
            back = tr.opmap.at_input_torque(temp[limited], w_in[limited], ratio[limited], t_c[limited])
            op = {k: v.copy() for k, v in op.items()}
            for k, v in op.items():
                v[limited] = back[k]
            carried_out = np.where(limited, op["output_torque_Nm"], t_out)
        else:
            carried_out = np.where(limited, _gear_output_torque(tr, t_c, ratio), t_out)
    eta = tr.params["chassis"]["final_drive_efficiency"]
    fd_torque = carried_out - np.broadcast_to(col(tr.output_inertia), shape)  # at the final drive's input
    carried = np.where(limited, through_stage(fd_torque * w_out, False, eta), demand)  # the wheels drive it back
    p_in, p_out = t_c * w_in, carried_out * w_out
    t_e = t_c
    fuel = engine_fuel(tr, w_e, t_e)
    losses = (op["loss_slip_W"] + op["loss_spin_W"] + op["loss_bearing_W"]) if op and full else np.abs(p_in - p_out)
    return {"ratio": ratio, "input_speed": w_in, "input_torque": t_c, "output_torque": carried_out,
            "final_drive_torque": fd_torque,
            "engine_speed": w_e, "engine_torque": t_e, "fuel_rate": fuel, "braking": braking,
            "slip_speed": slip_speed, "disc_torque": disc_torque,
            "clutch_open": open_, "fuel_cut": fuel == 0.0, "cvt": op, "transmission_loss": np.where(moving, losses, 0.0),
            "carried_wheel_power": carried, "moving": moving, "shifts": shifts,
            "traction_limited": op.get("limited", np.zeros(shape, bool)) & moving & ~limited}


def engine_fuel(tr: Trace, speed: np.ndarray, torque: np.ndarray,
                rows: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Fuel rate [g/s] of the engine at ``speed`` [rad/s] and brake ``torque`` [N m] (arrays): the map
    (:meth:`vehicle.engine.EngineMap.fuel_rate_and_slope`); closed throttle at or below its torque, with the fuel
    cut off above ``fuel_cut_speed_rpm`` and above ``max_speed_rpm``; beyond full load the full-load BSFC (the car
    of a co-simulation falls behind there and makes the work up later). ``rows``: the map at a 1-D ``speed``
    (:meth:`~vehicle.engine.EngineMap.at_speed`) for a ``torque`` of shape (speeds, any)."""
    en, m = tr.params["engine"], tr.engine_map
    speed, torque = np.asarray(speed, float), np.asarray(torque, float)
    if rows is None:
        speed, torque = np.broadcast_arrays(speed, torque)
        shape = speed.shape
        speed, torque = speed.ravel(), torque.reshape(-1, 1)
        rows = m.at_speed(speed)
    else:
        shape = torque.shape
    t_ct, t_wot = rows[1][:, None], rows[2][:, None]
    torque = np.maximum(torque, t_ct)
    fuel = m.on_rows(rows, torque)[0]
    fuel = np.where(torque > t_wot, fuel * torque / np.maximum(t_wot, 1e-9), fuel)
    w = speed[:, None]
    cut = ((torque <= t_ct) & (w > en["fuel_cut_speed_rpm"] * RPM)) | (w > en["max_speed_rpm"] * RPM)
    return np.where(cut, 0.0, fuel).reshape(shape)


def _gear_input_torque(tr: Trace, t_out: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    """Input torque of the ideal CVT (lossless) or of a gear (its efficiency on the power's way)."""
    if tr.variant == "ideal_cvt":
        return t_out * ratio
    return into_stage(t_out * ratio, t_out >= 0.0, tr.params["transmission"]["gear_efficiency"])


def _gear_output_torque(tr: Trace, t_in: np.ndarray, ratio: np.ndarray) -> np.ndarray:
    if tr.variant == "ideal_cvt":
        return t_in / ratio
    return through_stage(t_in / ratio, t_in >= 0.0, tr.params["transmission"]["gear_efficiency"])


def inertia_torque(tr: Trace, engine_speed: np.ndarray, input_speed: np.ndarray,
                   shifts: _Shifts | None = None) -> np.ndarray:
    """Inertia torque [N m] at the engine over each interval: the engine and flywheel at the engine speed, the
    clutch disc and the transmission's input at the input speed (the differences of :func:`_rate`; ``shifts``: of
    :func:`_shifts`)."""
    j_e, j_in = tr.inertias
    return j_e * _rate(engine_speed, tr.dt, shifts) + j_in * _rate(input_speed, tr.dt, shifts)


@dataclass(frozen=True)
class _Shifts:
    """The six-speed's shifts over the intervals: the change between the interval speeds across a shift (at
    ``source``, the last interval in the old gear) goes to the intervals its ratio ramp covers (``target``, each
    with its ``share`` of the ramp's ``shift_time_s``; the next interval alone at 1 s)."""

    source: np.ndarray  # per pair
    target: np.ndarray
    share: np.ndarray


def _shifts(tr: Trace, ratio: np.ndarray) -> _Shifts | None:
    """The shifts of a schedule (one ratio per interval); None for the continuously variable cars and for
    candidate ratios (2-D)."""
    if tr.variant != "stepped" or ratio.ndim != 1:
        return None
    ramp = tr.params["transmission"]["shift_time_s"]
    begin, n = tr.time, len(tr.time)
    end = begin + tr.dt
    source, target, share = [], [], []
    for s in np.nonzero(np.diff(ratio) != 0.0)[0].tolist():
        t0, j = float(begin[s + 1]), s + 1
        while True:  # the intervals from the shift's to the ramp's end
            covered = 1.0 if ramp <= 0.0 else (min(float(end[j]), t0 + ramp) - max(float(begin[j]), t0)) / ramp
            source.append(s)
            target.append(j)
            share.append(covered)
            j += 1
            if ramp <= 0.0 or j == n or begin[j] >= t0 + ramp - 1e-9:
                break
    share_a = np.array(share, float)
    if len(share_a):  # the ramp cut short by the trace's end: what it covers is all of it
        totals = np.bincount(source, share_a)[source]
        share_a = share_a / totals
    return _Shifts(np.array(source, int), np.array(target, int), share_a)


def _to_shift(x: np.ndarray, shifts: _Shifts | None) -> np.ndarray:
    """Per-interval differences with those across a shift moved to the intervals its ramp covers."""
    if shifts is None:
        return x
    out = np.array(x, float)
    first = np.unique(shifts.source)
    out[first] -= x[first]
    np.add.at(out, shifts.target, x[shifts.source] * shifts.share)
    return out


def _rate(w, dt, shifts=None):
    """Forward difference of the interval speeds [rad/s^2]; across a shift (``shifts``, :func:`_shifts`) the
    difference goes to the intervals its ratio ramp covers (``shift_time_s``, 0.4 s: the next interval alone at 1 s).
    The forward difference would put the change of speed into the interval before the shift: an upshift's flywheel
    energy into the last interval of the lower gear, where the co-simulated engine still pulls, a downshift's spin-up
    into a deceleration before the pedal comes back, where the car's kinetic energy would give it while the
    co-simulated engine pays for it after the shift."""
    return _to_shift(np.diff(w, append=w[-1:]), shifts) / dt


def _inertia_power(tr, w_e, w_in, shifts=None):
    """Power [W] of the inertia torques at the mid-interval speeds (the differences of :func:`_rate`): their work is
    exactly the change of the kinetic energy."""
    j_e, j_in = tr.inertias
    work = lambda w: _to_shift(np.diff(w, append=w[-1:]) * 0.5 * (w + np.append(w[1:], w[-1])), shifts)  # noqa: E731
    return (j_e * work(w_e) + j_in * work(w_in)) / tr.dt


# ------------------------------------------------------------------------------------------- the strategy
def strategy_ratio(tr: Trace, iterations: int = 2) -> np.ndarray:
    """The ideal ratio of every interval under the controller's strategy: the optimal operating line's speed for
    the engine's power, in the speed band, behind the target filter (the engine follows the target at once: the
    controller's feed-forward ratio sets it, its PI only trims the creep), the ratio within the command range and,
    for the traction CVT, changing no faster than the tilt actuator's rate limit allows. The stepped car: its shift
    schedule."""
    if tr.variant == "stepped":
        return _shift_schedule(tr)
    ctl = tr.params["controller"]
    derived = _derived(tr.design)
    if ("controller", tr.variant) not in derived:  # the controller's operating line, made once per design
        controller = RatioController(tr.engine_map, **ctl)
        controller.start({"accelerator_pedal": 0.0, "engine_speed_rad_s": 0.0, "output_speed_rad_s": 0.0})
        derived["controller", tr.variant] = controller
    controller = derived["controller", tr.variant]
    lo, hi = ctl["ratio_min"], ctl["ratio_max"]
    power = np.maximum(tr.output_torque * tr.output_speed, 0.0) / 0.9
    ratio, speed_efficiency, actual = np.full_like(tr.dt, lo), 1.0, None
    for k in range(iterations):
        w_opt = np.interp(power, controller.powers, controller.opt_speeds)
        target = _lag(w_opt, tr.dt, ctl["target_filter_time_s"], controller.w_min)
        ratio = np.clip(tr.output_speed / (target * speed_efficiency), lo, hi)
        if tr.variant == "cvt":
            ratio = _rate_limited(ratio, tr.dt, tr.params["tilt_rate"])
            actual = ratio * speed_efficiency
        if k == iterations - 1:
            break  # the schedule's own points are the evaluation's (evaluate_schedule)
        pts = interval_points(tr, ratio, actual, full=False)
        power = np.maximum(pts["engine_torque"] * pts["engine_speed"], 0.0)
        if tr.variant == "cvt":
            speed_efficiency = pts["cvt"]["actual_ratio"] / ratio
    return ratio


def _lag(x, dt, tau, start):
    """First-order lag of time constant ``tau`` [s] over the intervals, starting at ``start``: its mean over each
    interval, exact for an input held per interval (the end value would run ahead of the engine: at 1 s intervals
    and a 0.5 s filter it has covered 86 % of a step of the input, the interval's mean 57 %)."""
    if tau <= 0.0:
        return np.array(x, float)
    x = np.asarray(x, float)
    decay = np.minimum(np.asarray(dt, float) / tau, 40.0)  # beyond, 1 - exp(-decay) is 1 in double precision
    alpha = -np.expm1(-decay)
    # the value at each interval's start, y+ = y + a (v - y), in closed form y_k = C_k (y_b + sum_j a_j v_j / C_j+1)
    # with C_k = exp(-(L_k - L_b)) (L the cumulative decay) over blocks b in which L - L_b stays below _LAG_BLOCK, so
    # that 1 / C cannot overflow; numpy per block instead of a float loop per interval (3 times faster)
    cumulative = np.concatenate(([0.0], np.cumsum(decay)))
    begin = np.empty(len(x) + 1)
    begin[0], b = start, 0
    while b < len(x):
        e = min(int(np.searchsorted(cumulative, cumulative[b] + _LAG_BLOCK, side="right")), len(x) + 1)
        grow = np.exp(cumulative[b + 1:e] - cumulative[b])
        begin[b + 1:e] = (begin[b] + np.cumsum(alpha[b:e - 1] * x[b:e - 1] * grow)) / grow
        b = e - 1
    return x + (begin[:-1] - x) * alpha * tau / dt  # the mean over the interval of y(t) = v + (y0 - v) exp(-t / tau)


_LAG_BLOCK = 600.0  # the decay [time constants] a block of _lag spans at most (exp(600) = 4e260)


def _rate_limited(ratio, dt, table):
    """The ratio schedule with its tilt changing by at most the actuator's rate limit times the interval."""
    tilt = np.interp(ratio, table["ratios"], table["tilts"])
    steps = table["rate_rad_s"] * dt
    if np.all(np.abs(np.diff(tilt)) <= steps[1:]):
        return ratio  # the limit does not bind
    out, y = np.empty(len(tilt)), tilt[0]
    for k, (x, d) in enumerate(zip(tilt.tolist(), steps.tolist())):
        y = min(max(x, y - d), y + d)
        out[k] = y
    return np.interp(out, table["tilts"], table["ratios"])


def _shift_schedule(tr: Trace) -> np.ndarray:
    """Gear of every interval by the six-speed's schedule (upshift above up0 + up1 throttle, downshift below
    down0 + down1 throttle, ``min_gear_time_s`` in a gear), as its ratio output over input speed. The forward
    model's schedule reads its speed at every step and its shift takes ``shift_time_s`` (0.4 s); an interval takes the
    gear that its middle runs in, a shift counting from its ramp's middle: the tests read the speed (linear over the
    interval) at the fraction 1/2 - shift_time_s / (2 dt) of it (0.3 at 1 s, its start in parts shorter than the
    ramp), the upshift's test the start's where it is higher (in a deceleration the pedal drops at the trace's point
    and the speed is highest there: the co-simulated car upshifts at once, and brakes in the higher gear)."""
    p = tr.params["transmission"]
    gears = [p[f"gear_{k}"] for k in range(1, GEARS + 1)]
    # the throttle and the engine speed of every interval in every gear
    table = interval_points(tr, np.repeat(1.0 / np.array(gears)[None, :], len(tr.dt), axis=0))
    m = tr.engine_map
    w = table["engine_speed"]
    t_wot = np.interp(w, m.full_load_speeds, m.full_load_torques)
    t_ct = m.closed_throttle_torque(w)
    throttle = np.clip((table["engine_torque"] - t_ct) / np.maximum(t_wot - t_ct, 1e-9), 0.0, 1.0)
    throttle = np.where(table["fuel_cut"], 0.0, throttle).tolist()
    c, per_gear = tr.params["chassis"], np.array(gears)[None, :]
    fraction = np.maximum(0.5 - 0.5 * p["shift_time_s"] / tr.dt, 0.0)
    start = _final_drive_speed(c, tr.v0)[:, None] * per_gear
    read = np.where(table["moving"], _final_drive_speed(c, tr.v0 + fraction * (tr.v1 - tr.v0))[:, None] * per_gear, 0.0)
    speed, up_speed = read.tolist(), np.maximum(start, read).tolist()
    gear, since, out = 0, 1e9, np.empty(len(tr.dt))
    for k, dt in enumerate(tr.dt.tolist()):
        since += dt
        chosen = next_gear(gear + 1, since, speed[k][gear], throttle[k][gear], p, up_speed[k][gear]) - 1  # 0-based
        if chosen != gear:
            gear, since = chosen, 0.0
        out[k] = 1.0 / gears[gear]
    return out


# --------------------------------------------------------------------------------------------- the result
@dataclass
class QuasiStaticResult:
    """A quasi-static run: its ``summary`` (:class:`~vehicle.studies.summary.Summary`, the co-simulation's with the
    ``quasi_static`` section) and the interval ``series`` (arrays by name)."""

    summary: Summary
    series: dict = field(repr=False)

    @property
    def fuel_L_per_100km(self) -> float:
        return self.summary.fuel_L_per_100km

    @property
    def energy_kJ(self) -> dict:
        """The energy breakdown [kJ], the co-simulation's items."""
        return self.summary.energy_kJ


def evaluate_schedule(tr: Trace, ratio: np.ndarray) -> QuasiStaticResult:
    """Fuel, energies and the summary of the trace driven at a ratio schedule (one ideal ratio per interval), at
    the trace's bulk temperatures of the CVT."""
    run, series = _schedule_run(tr, ratio)
    return QuasiStaticResult(summarise(tr.design, tr.variant, run), series)


def _schedule_run(tr: Trace, ratio: np.ndarray) -> tuple[Run, dict]:
    """The run (totals, CVT series, checks) and the time series of :func:`evaluate_schedule`, not summarised."""
    pts = interval_points(tr, ratio)
    dt = tr.dt
    w_e, w_in = pts["engine_speed"], pts["input_speed"]
    shifts = pts["shifts"]
    inertia = inertia_torque(tr, w_e, w_in, shifts)
    t_e = pts["engine_torque"] + np.where(pts["braking"], 0.0, inertia)
    # an inertia torque that would take the engine below closed throttle (a flywheel slowing faster than the engine's
    # drag can take, as in an upshift at light load) pushes the car: the trace is kept by the brakes
    held = np.where(tr.moving & ~pts["braking"], np.maximum(t_e, tr.engine_map.closed_throttle_torque(w_e)), t_e)
    pushed = (held - t_e) * w_e  # [W]
    t_e = held
    fuel_rate = engine_fuel(tr, w_e, t_e)
    # the engine supplies the inertia power except at closed throttle, where the brakes absorb the difference
    inertia_power = _inertia_power(tr, w_e, w_in, shifts)
    en = tr.params["engine"]
    fuel_g = float(np.sum(fuel_rate * dt))
    # the disc's inertia torque through a slipping clutch: the engine supplies it at its own speed, the slip takes
    # the difference
    slip_speed, disc_torque = pts["slip_speed"], pts["disc_torque"]
    slip = (pts["input_torque"] + disc_torque) * slip_speed * dt
    work = float(np.sum((pts["engine_torque"] * w_e + np.where(pts["braking"], 0.0, inertia_power) + pushed
                         + disc_torque * slip_speed) * dt))
    wheel_power = tr.wheel_power
    carried = pts["carried_wheel_power"]
    released = np.where(pts["braking"], inertia_power, 0.0)
    brakes = (np.where(tr.moving, np.maximum(carried - wheel_power - released, 0.0), 0.0) + pushed) * dt
    eta = tr.params["chassis"]["final_drive_efficiency"]
    p_fd = pts["final_drive_torque"] * tr.output_speed
    fd = np.abs(np.where(p_fd >= 0.0, p_fd * (1.0 - eta), carried * (1.0 - eta))) * dt
    fuel_energy = fuel_g * 1e-3 * en["fuel_lhv_J_per_kg"]
    j_e, j_in = tr.inertias
    # the totals of the forward models' declared energy outputs that the backward model has (the ports' energies
    # and the dampers' losses are the co-simulation's: left out)
    totals = {"engine.fuel_energy_J": fuel_energy, "engine.engine_work_J": work,
              "engine.engine_loss_J": fuel_energy - work, "clutch.energy_slip_J": float(np.sum(slip)),
              "clutch.energy_damping_J": 0.0, "transmission.energy_shaft_damping_J": 0.0,
              "clutch.energy_kinetic_J": 0.5 * (j_e * (w_e[-1] ** 2 - w_e[0] ** 2) + j_in * (w_in[-1] ** 2 - w_in[0] ** 2)),
              "chassis.energy_kinetic_J": float(np.sum(tr.wheel_energy["kinetic"])),
              "chassis.energy_final_drive_J": float(np.sum(fd)),
              "chassis.energy_aero_J": float(np.sum(tr.wheel_energy["aero"])),
              "chassis.energy_rolling_J": float(np.sum(tr.wheel_energy["rolling"])),
              "chassis.energy_grade_J": float(np.sum(tr.wheel_energy["grade"])),
              "chassis.energy_brake_J": float(np.sum(brakes)),
              "engine.fuel_mass_g": fuel_g, "chassis.distance_m": float(np.sum(0.5 * (tr.v0 + tr.v1) * dt)),
              "chassis.energy_tractive_positive_J": float(np.sum(np.maximum(wheel_power, 0.0) * dt))}
    op = pts["cvt"]
    cvt = None
    if tr.variant == "cvt":
        for name in ("slip", "spin", "bearing"):
            totals[f"transmission.energy_{name}_J"] = float(np.sum(np.where(tr.moving, op[f"loss_{name}_W"], 0.0) * dt))
        loss = np.where(tr.moving, op["loss_slip_W"] + op["loss_spin_W"] + op["loss_bearing_W"], 0.0)
        cvt = {"input_power_W": pts["input_torque"] * w_in, "output_power_W": pts["output_torque"] * tr.output_speed,
               "loss_W": loss, "traction_safety_factor": op["traction_safety_factor"]}
    else:
        totals["transmission.energy_loss_J"] = float(np.sum(np.where(tr.moving, pts["transmission_loss"], 0.0) * dt))
    limited = pts["traction_limited"]
    m = tr.engine_map  # beyond full load: the engine's torque with its inertia torque (the series' torque)
    full = (t_e > np.interp(w_e, m.full_load_speeds, m.full_load_torques) * (1 + 1e-9)) & tr.moving & ~pts["braking"]
    section = {"intervals": len(dt), "traction_limited": {"count": int(limited.sum()), "time_s": float(np.sum(dt[limited]))},
               "engine_full_load": {"count": int(full.sum()), "time_s": float(np.sum(dt[full]))}}
    if tr.opmap is not None:
        setups = tr.opmap.setups
        section["map"] = setups[0] if len(tr.opmap.temperatures_C) == 1 else \
            {"temperatures_C": [s["design"]["variator"]["fluid.temperature_C"] for s in setups], "maps": setups}
    speed = 1.8 * (tr.v0 + tr.v1)  # the trace itself: the backward model drives it exactly
    series = {"time_s": tr.time, "speed_kmh": speed, "ratio": np.asarray(ratio, float),
              "engine_speed_rpm": w_e / RPM, "engine_torque_Nm": t_e, "fuel_rate_g_per_s": fuel_rate,
              "input_torque_Nm": pts["input_torque"], "brake_power_W": brakes / dt}
    if tr.variant == "cvt":
        series["cvt_contact_loss_W"] = np.where(tr.moving, op["loss_slip_W"] + op["loss_spin_W"], 0.0)
        series["cvt_bearing_loss_W"] = np.where(tr.moving, op["loss_bearing_W"], 0.0)
    return Run(totals, tr.time, speed, speed, np.ones(len(dt), bool), dt, cvt, None, section), series


def _warm_up_section(tr: Trace, heat: WarmUpResult, iterations: int, converged: bool) -> dict:
    """The summary's account of a quasi-static warm-up (:func:`~vehicle.studies.summary.warm_up_account`) with the
    fixed point's iterations and whether it was reached."""
    assert tr.opmap is not None and tr.temperature_C is not None
    lo, hi = tr.opmap.temperatures_C[0], tr.opmap.temperatures_C[-1]
    outside = float(np.sum(tr.dt[(tr.temperature_C < lo) | (tr.temperature_C > hi)]))
    return warm_up_account(tr.design, heat.temperatures_C, heat.heat_in_J, heat.heat_rejected_J, heat.heat_stored_J,
                           outside, iterations=iterations, converged=converged)


def quasi_static(scenario: Design | Scenario | str, variant: str = "cvt", *, opmap: OperatingMap | None = None,
                 substeps: int | None = None, executor: Executor | None = None) -> QuasiStaticResult:
    """The quasi-static run of a scenario (a resolved Design, a Scenario, a file or a bundled name) and variant
    ('cvt', 'ideal_cvt', 'stepped'): the strategy's ratio schedule driven backward over the cycle. ``opmap``: the
    CVT's operating map (default :func:`cvt_operating_map`, cached per design); ``substeps``: parts of each of the
    trace's intervals (default the scenario's ``[simulation] quasi_static_substeps``, 1)."""
    design = scenario if isinstance(scenario, Design) else resolve(scenario)
    if variant not in VARIANTS:
        raise ValueError(f"variant = {variant!r} is not one of {', '.join(VARIANTS)}")
    parts = design.scenario.quasi_static_substeps if substeps is None else substeps
    tr = trace(design, variant, parts, opmap, executor)
    if variant != "cvt" or design.warm_up is None:
        return evaluate_schedule(tr, strategy_ratio(tr))
    return warm_up(tr, strategy_ratio)


def warm_up(tr: Trace, schedule: Callable[[Trace], np.ndarray]) -> QuasiStaticResult:
    """The traction CVT's run with its warm-up (cvt_fmu/warmup.py): from the soak (every node at the fluid's
    temperature_C) the network integrated along the trace at the losses of the ratio ``schedule`` (a function of
    the trace, evaluated at the trace's bulk temperatures), the bulk temperature (the rolling elements') fed back
    into the operating maps, to a fixed point (:data:`WARM_UP_TOLERANCE_K`, at most :data:`WARM_UP_ITERATIONS`;
    the summary says when it was not reached). ``tr`` ends at the fixed point's temperatures."""
    assert tr.design.warm_up is not None and tr.temperature_C is not None
    for iteration in range(1, WARM_UP_ITERATIONS + 1):
        run, series = _schedule_run(tr, schedule(tr))
        heat = tr.design.warm_up.integrate(tr.dt, series["cvt_contact_loss_W"], series["cvt_bearing_loss_W"])
        bulk = heat.interval_mean_C[:, 0]
        converged = float(np.max(np.abs(bulk - tr.temperature_C))) < WARM_UP_TOLERANCE_K
        if converged or iteration == WARM_UP_ITERATIONS:
            break
        tr.temperature_C = bulk
    # the run at the trace's temperatures, whose losses give them back within the tolerance
    result = QuasiStaticResult(summarise(tr.design, tr.variant, run), series)
    result.summary.cvt_warm_up = _warm_up_section(tr, heat, iteration, converged)
    result.series.update({f"cvt_{node}_temperature_C": heat.interval_mean_C[:, n] for n, node in enumerate(NODES)})
    return result
