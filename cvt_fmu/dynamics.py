"""Dynamic CVT: disc, roller (ball) and sun inertias, tilt actuator, clamping law and a compliant output shaft.

The equations (docs/dynamics.md) are the steady-state force and torque balances of :mod:`cvt_fmu.steady` with
the inertia terms added; the contact forces come from the EHL tables of :mod:`cvt_fmu.tables`; the stiff
system is integrated by the compiled kernel (:mod:`cvt_fmu.kernel`) with backward Euler substeps and an exact
discrete energy audit.

Ports: input torque in, input speed out (the input disc carries the inertia); load-side speed in, output
torque out through the compliant shaft; the ideal-ratio command and, with external clamping, the normal force.
The inputs and outputs are declared once here (:data:`INPUTS`, :data:`OUTPUTS`); the kernel declares the same
names in C (cvt_kernel.h) and :func:`cvt_fmu.kernel.load_kernel` checks them against these.
"""

from __future__ import annotations

import ctypes
import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from enum import IntEnum
from typing import cast

import numpy as np
import numpy.typing as npt

from ._checks import StepRejected, check_range
from .kernel import load_kernel
from .schema import Input, Output, check_fields, field
from .tables import DEFAULT_GRID, GRID_NAMES, TableGrid, variator_tables
from .variators import PlanetaryVariator, Variator
from .warmup import TEMPERATURE_NODES_C, warm_up_properties

__all__ = ["Clamping", "DynamicParameters", "DynamicCVT", "DynamicsError", "INPUTS", "OUTPUTS",
           "clamping_table", "default_normal_force_N", "design_scalars", "kernel_parameters", "resolve_parameters"]


class Clamping(IntEnum):
    """Clamping law of the input contact's normal force (FMU parameter ``clamping_mode``)."""

    CONSTANT = 0  #: ``normal_force_N``
    CAM = 1  #: ``cam_preload_N`` + ``cam_gain_N_per_Nm`` |input torque|
    EXTERNAL = 2  #: the input ``normal_force_command_N``
    SAFETY = 3  #: the force that holds ``clamping_safety_factor`` at the present tilt and torque (cvt_fmu.clamping)


INPUTS = (
    Input("input_torque_Nm", 0.0, "N.m", "Torque applied to the input shaft (positive driving; negative: reverse "
          "power flow)", min=-1e5, max=1e5),
    Input("load_speed_rad_s", 0.0, "rad/s", "Speed of the load side of the output shaft, positive in the output's "
          "direction", min=-1e4, max=1e4),
    Input("ratio_command", 1.0, "1", "Commanded ideal speed ratio (saturated to the admissible range)", min=0.0,
          max=1e3),
    Input("normal_force_command_N", 0.0, "N", "Normal force of the input contact, used with external clamping "
          "(clamping_mode 2; limited to the tables' range)", min=0.0, max=1e7),
    Input("ambient_temperature_C", 23.0, "degC", "Temperature of the ambient (or the coolant) the housing rejects "
          "its heat to (warm_up = 1; a host may couple its cooling circuit)", min=-60.0, max=200.0),
)
_NO_SUN = " and without a sun"
OUTPUTS = (
    Output("input_speed_rad_s", "rad/s", "Speed of the input disc (and of the input-side inertia lumped on it)"),
    Output("output_torque_Nm", "N.m", "Torque of the compliant output shaft on the load (positive when the CVT drives)"),
    Output("output_speed_rad_s", "rad/s", "Speed of the output disc, positive in the load's direction"),
    Output("roller_speed_rad_s", "rad/s", "Spin speed of each roller (ball) about its own axis"),
    Output("idler_speed_rad_s", "rad/s", "Speed of the sun (planetary only; 0 otherwise)"),
    Output("actual_ratio", "1", "Output over input disc speed"),
    Output("ideal_ratio", "1", "Ideal (no-creep) speed ratio at the present tilt"),
    Output("tilt_angle_rad", "rad", "Tilt angle of the rollers"),
    Output("efficiency", "1", "Efficiency of the variator: power the contacts deliver to the output disc over the "
           "power they take from the input disc (inertia excluded; falls with the power ratio in gross slip)"),
    Output("speed_efficiency", "1", "Speed part of the efficiency (actual over ideal ratio, forward power flow)"),
    Output("torque_efficiency", "1", "Torque part of the efficiency (efficiency over speed efficiency)"),
    Output("loss_slip_W", "W", "Creep (slip) loss power of all contacts"),
    Output("loss_spin_W", "W", "Spin loss power of all contacts"),
    Output("loss_bearing_W", "W", "Bearing loss power (rollers and sun)"),
    Output("creep_input", "1", "Creep coefficient of the input contact (Carbone eq 3, planetary eq 10)"),
    Output("creep_idler", "1", "Creep coefficient of the sun contact (planetary eq 11; 0 otherwise)"),
    Output("creep_output", "1", "Creep coefficient of the output contact (Carbone eq 3, planetary eq 12)"),
    Output("max_pressure_Pa", "Pa", "Largest Hertz pressure of all contacts"),
    Output("traction_safety_factor", "1", "Smallest ratio of a contact's traction at the creep limit to its present "
           "traction (below 1: gross slip)"),
    Output("traction_reserve", "1", "1 - 1 / traction safety factor"),
    Output("contact_normal_force_N", "N", "Normal force of the input contact (from the clamping law)"),
    Output("clamping_force_N", "N", "Axial clamping force on the input disc"),
    Output("ratio_command_saturated", "1", "1 when the ratio command lies outside the admissible range and was "
           "saturated"),
    Output("energy_input_J", "J", "Cumulative energy received at the input", "received"),
    Output("energy_output_J", "J", "Cumulative energy delivered to the load through the shaft", "delivered"),
    Output("energy_slip_J", "J", "Cumulative creep (slip) loss", "loss:cvt_slip"),
    Output("energy_spin_J", "J", "Cumulative spin loss", "loss:cvt_spin"),
    Output("energy_bearing_J", "J", "Cumulative bearing loss", "loss:cvt_bearing"),
    Output("energy_shaft_damping_J", "J", "Cumulative loss in the output shaft's damper",
           "loss:transmission_shaft_damping"),
    Output("energy_kinetic_J", "J", "Kinetic energy of the discs, rollers and sun", "stored"),
    Output("energy_elastic_J", "J", "Elastic energy of the output shaft", "stored"),
    Output("energy_balance_residual_J", "J", "Input - output - losses - change of stored energy (round-off only)"),
    Output("input_power_W", "W", "Input torque times input speed"),
    Output("output_power_W", "W", "Output torque times load speed"),
    Output("gross_slip", "1", "1 while a rolling contact (above 0.5 m/s) works beyond the creep limit (traction safety "
           "factor below 1): the demand exceeds the traction capacity and the variator slides"),
    Output("normal_force_limited", "1", "1 when the clamping law's or the command's normal force was limited to the "
           "range of the contact tables"),
    *(Output(f"film_temperature_{contact}_{kind}_C", "degC",
             f"The film's {what} temperature in the {contact} contact (bulk temperature plus the heating of the "
             f"thermal traction model; the bulk temperature in the isothermal one{_NO_SUN if contact == 'idler' else ''})")
      for contact in ("input", "output", "idler") for kind, what in (("max", "largest mid-plane"),
                                                                     ("mean", "area-mean"))),
    Output("rolling_elements_temperature_C", "degC", "Temperature of the rolling elements: the contacts' bulk "
           "temperature (warm_up = 1; else held at the fluid's temperature_C)"),
    Output("oil_temperature_C", "degC", "Temperature of the oil (warm_up = 1; else held at the fluid's "
           "temperature_C)"),
    Output("housing_temperature_C", "degC", "Temperature of the housing (warm_up = 1; else held at the fluid's "
           "temperature_C)"),
    Output("heat_to_ambient_W", "W", "Heat flow from the housing to the ambient (held: every loss, at once)"),
    Output("energy_heat_rejected_J", "J", "Cumulative heat rejected to the ambient"),
    Output("heat_stored_J", "J", "Heat stored in the rolling elements, the oil and the housing since the soak"),
    Output("heat_balance_residual_J", "J", "Cumulative losses - heat rejected - heat stored (round-off only)"),
    Output("bulk_temperature_clamped", "1", "1 while the bulk temperature lies outside the contact tables' "
           "temperatures (the tables are read at their edge)"),
)
INPUT_NAMES = tuple(v.name for v in INPUTS)
OUTPUT_NAMES = tuple(v.name for v in OUTPUTS)
_INDEX = {name: k for k, name in enumerate(OUTPUT_NAMES)}
_DP = ctypes.POINTER(ctypes.c_double)


class DynamicsError(StepRejected):
    """The kernel could not advance (bad input or a failed implicit solve); the state is unchanged."""


def default_normal_force_N(variator: Variator) -> float:
    """The papers' normal force: 1.5 kN for the planetary CVT, the one of load parameter R = 24 for the toroidal."""
    return 1500.0 if variator.name == "planetary" else variator.normal_force_from_load_parameter(24.0)


def resolve_parameters(variator: Variator, p: DynamicParameters) -> DynamicParameters:
    """``p`` with its constant normal force resolved (None: :func:`default_normal_force_N`)."""
    return p if p.normal_force_N is not None else replace(p, normal_force_N=default_normal_force_N(variator))


def _inertia(description):
    return field(None, unit="kg.m2", min=0.0, max=100.0, min_open=True, optional=True,
                 description=description + " (default: from the geometry and the density)")


@dataclass(frozen=True)
class DynamicParameters:
    """Parameters of the dynamic model (the variator's own parameters live in the Variator).

    Every field is declared with its unit, description and allowed range (:mod:`cvt_fmu.schema`). The inertias
    and the constant normal force may be None: the inertias then come from the geometry and the density
    (:meth:`Variator.inertias_kg_m2`), the force is :func:`default_normal_force_N`. The clamping law, its force
    and its range shape the contact tables (structural); the rest only the integration.
    """

    input_disc_inertia_kg_m2: float | None = _inertia("Inertia of the input disc(s)")
    roller_inertia_kg_m2: float | None = _inertia("Inertia of one roller (ball) about its own axis")
    idler_inertia_kg_m2: float | None = field(None, unit="kg.m2", min=0.0, max=100.0, optional=True,
                                              description="Inertia of the sun (planetary; default: from the "
                                                          "geometry and the density)")
    output_disc_inertia_kg_m2: float | None = _inertia("Inertia of the output disc(s)")
    lumped_input_inertia_kg_m2: float = field(0.0, unit="kg.m2", min=0.0, max=100.0,
                                              description="Input-side inertia lumped onto the input disc")
    shaft_stiffness_Nm_per_rad: float = field(5000.0, unit="N.m/rad", min=0.0, max=1e8, min_open=True,
                                              description="Torsional stiffness of the compliant output shaft")
    shaft_damping_Nms_per_rad: float = field(50.0, unit="N.m.s/rad", min=0.0, max=1e6,
                                             description="Torsional damping of the compliant output shaft")
    actuator_time_constant_s: float = field(0.05, unit="s", min=0.0, max=10.0,
                                            description="Time constant of the tilt actuator's first-order lag")
    actuator_rate_limit_rad_s: float = field(1.0, unit="rad/s", min=0.0, max=100.0, min_open=True,
                                             description="Rate limit of the tilt actuator")
    clamping_mode: int = field(Clamping.CONSTANT, choices=tuple(int(c) for c in Clamping), structural=True,
                               type="Integer",
                               description="Clamping law: 0 constant normal force, 1 cam (preload + gain |input "
                                           "torque|), 2 external input, 3 the force that holds the traction safety "
                                           "factor clamping_safety_factor at every ratio and torque")
    normal_force_N: float | None = field(None, unit="N", min=0.0, max=1e6, min_open=True, optional=True,
                                         structural=True, description="Normal force of the input contact under "
                                                                      "constant clamping (default: the papers')")
    clamping_safety_factor: float = field(1.3, min=1.0, max=20.0, structural=True,
                                          description="Clamping mode 3: the traction safety factor the normal force "
                                                      "holds (capacity at the creep limit over the demand)")
    cam_preload_N: float = field(2000.0, unit="N", min=0.0, max=1e6, description="Cam loading law: preload")
    cam_gain_N_per_Nm: float = field(60.0, unit="N/(N.m)", min=0.0, max=1e4,
                                     description="Cam loading law: normal force per N m of input torque")
    normal_force_min_N: float = field(1000.0, unit="N", min=0.0, max=1e6, min_open=True, structural=True,
                                      description="Smallest normal force of the tables (cam and external "
                                                  "clamping)")
    normal_force_max_N: float = field(30000.0, unit="N", min=0.0, max=1e6, min_open=True, structural=True,
                                      description="Largest normal force of the tables (cam and external clamping)")
    min_film_thickness_m: float = field(20e-9, unit="m", min=0.0, max=1e-5, min_open=True,
                                        description="Floor of the film thickness at low rolling speed (mixed "
                                                    "lubrication is not modelled)")
    max_internal_step_s: float = field(2e-3, unit="s", min=1e-6, max=0.1,
                                       description="Largest internal integration step; communication steps are "
                                                   "split into equal substeps")
    max_creep: float = field(0.1, min=0.0, max=0.5, min_open=True,
                             description="Creep coefficient at which a contact's traction defines its capacity "
                                         "(traction safety factor)")
    bearing_smoothing_speed_rad_s: float = field(0.1, unit="rad/s", min=0.0, max=100.0, min_open=True,
                                                 description="Bearing friction is smoothed to zero below about this "
                                                             "speed (no stick-slip at rest)")
    # the warm-up (cvt_fmu/warmup.py; defaults and sources: docs/powertrain.md, "Warm-up")
    warm_up: int = field(0, choices=(0, 1), structural=True, type="Integer",
                         description="1: the lumped thermal network (rolling elements, oil, housing) warms up from "
                                     "the soak (the fluid's temperature_C) and the contact tables have the bulk "
                                     "temperature as an axis; 0: the CVT is held at the fluid's temperature_C")
    warm_up_max_temperature_C: float = field(110.0, unit="degC", min=-30.0, max=150.0, structural=True,
                                             description="Warm-up: the highest bulk temperature of the contact "
                                                         "tables (above: held at the tables' edge, with a warning)")
    oil_volume_L: float = field(7.0, unit="L", min=0.05, max=100.0,
                                description="Warm-up: oil volume (sump, lines and what wets the parts)")
    steel_mass_kg: float = field(26.0, unit="kg", min=0.05, max=1000.0,
                                 description="Warm-up: steel mass of the rolling elements (discs and rollers, or balls, "
                                             "rings and sun) with the shafts that turn with them")
    housing_heat_capacity_J_K: float = field(22000.0, unit="J/K", min=1.0, max=1e7,
                                             description="Warm-up: heat capacity of the housing (25 kg of aluminium)")
    element_oil_conductance_W_K: float = field(150.0, unit="W/K", min=0.01, max=1e6,
                                               description="Warm-up: conductance between the rolling elements and "
                                                           "the oil")
    oil_housing_conductance_W_K: float = field(150.0, unit="W/K", min=0.01, max=1e6,
                                               description="Warm-up: conductance between the oil and the housing")
    housing_ambient_conductance_W_K: float = field(20.0, unit="W/K", min=0.0, max=1e6,
                                                   description="Warm-up: conductance from the housing to the ambient "
                                                               "or the coolant (0: adiabatic)")

    def __post_init__(self):
        check_fields(self)
        object.__setattr__(self, "clamping_mode", Clamping(self.clamping_mode))
        check_range("normal_force_max_N", self.normal_force_max_N, self.normal_force_min_N, 1e6, lo_open=True)

    def inertias_kg_m2(self, variator: Variator) -> dict[str, float]:
        """The inertias [kg m^2] of a variator under these parameters: input disc (with the lumped input inertia),
        one roller, idler, output disc; None takes the geometry's."""
        j = variator.inertias_kg_m2()
        value = {"input": self.input_disc_inertia_kg_m2, "roller": self.roller_inertia_kg_m2,
                 "idler": self.idler_inertia_kg_m2, "output": self.output_disc_inertia_kg_m2}
        out = {k: j[k] if v is None else v for k, v in value.items()}
        out["input"] += self.lumped_input_inertia_kg_m2
        return out

    def normal_force(self, input_torque_Nm: npt.ArrayLike, tilt_angle_rad: npt.ArrayLike | None = None,
                     variator: Variator | None = None) -> np.ndarray:
        """Normal force [N] of the input contact under the clamping law, as the kernel applies it (normal_force()
        in cvt_fmu/_kernel/dynamics.c): the constant force, the cam's preload + gain |input torque|, or the force
        that holds the safety factor at the tilt [rad] of ``variator`` (:func:`cvt_fmu.clamping.safety_force`),
        limited to the tables' range. Vectorised over the torque [N m] (and the tilt). External clamping has no
        law of its own: ValueError."""
        t = np.abs(np.asarray(input_torque_Nm, dtype=float))
        if self.clamping_mode == Clamping.CONSTANT:
            if self.normal_force_N is None:
                raise ValueError("normal_force_N = None: the constant force is not resolved yet (resolve_parameters "
                                 "gives the variator's default)")
            return np.full_like(t, self.normal_force_N)
        if self.clamping_mode == Clamping.CAM:
            return np.clip(self.cam_preload_N + self.cam_gain_N_per_Nm * t, self.normal_force_min_N,
                           self.normal_force_max_N)
        if self.clamping_mode == Clamping.SAFETY:
            if variator is None or tilt_angle_rad is None:
                raise ValueError("clamping_mode = 3 needs the variator and the tilt angle to give its force")
            from .clamping import capacity_table, safety_force

            table = capacity_table(variator, self.table_forces_N, self.max_creep)
            return safety_force(table, tilt_angle_rad, input_torque_Nm, self.clamping_safety_factor,
                                self.normal_force_min_N, self.normal_force_max_N)[0]
        raise ValueError(f"clamping_mode = {int(self.clamping_mode)} (external) takes its normal force from the "
                         "host: no clamping law to evaluate")

    def table_temperatures_C(self, variator: Variator) -> np.ndarray:
        """Bulk temperatures of the contact tables [degC]: the fluid's own, or for a CVT that warms up the nodes of
        :data:`cvt_fmu.warmup.TEMPERATURE_NODES_C` from the one at or below the soak to the one at or above
        ``warm_up_max_temperature_C`` (at least two)."""
        soak = variator.fluid.temperature_C
        if not self.warm_up:
            return np.array([soak])
        law = variator.fluid.law
        if not law.has_temperature_law:
            raise ValueError(f"warm_up = 1: fluid {law.name!r} has no temperature law, so nothing warms up; choose a "
                             "fluid with one, e.g. fluid = 'santotrac50'")
        nodes = np.array(TEMPERATURE_NODES_C)
        lo = max(int(np.searchsorted(nodes, soak, side="right")) - 1, 0)  # the node at or below the soak
        hi = min(int(np.searchsorted(nodes, max(self.warm_up_max_temperature_C, soak))), len(nodes) - 1)
        if hi == lo:
            lo, hi = (lo, lo + 1) if lo + 1 < len(nodes) else (lo - 1, lo)
        return nodes[lo:hi + 1]

    @property
    def table_forces_N(self) -> np.ndarray:
        """Normal-force nodes of the contact tables: the constant force, or 5 log-spaced ones over the range."""
        if self.clamping_mode == Clamping.CONSTANT:
            return np.array([self.normal_force_N])
        return np.geomspace(self.normal_force_min_N, self.normal_force_max_N, DEFAULT_GRID.load_nodes)


def design_scalars(variator: Variator, p: DynamicParameters) -> dict[str, float]:
    """The kernel's design scalars (cvt_kernel.h, CVT_DESIGN) of a variator under the clamping law of ``p``
    (with its normal force resolved)."""
    c0 = variator.contacts(0.0) if variator.tilt_range_rad[0] <= 0.0 <= variator.tilt_range_rad[1] else \
        variator.contacts(variator.tilt_range_rad[0])
    w_roller = c0[0].body_radius_m / c0[0].roller_arm_m
    nu = variator.fluid.kinematic_viscosity_mm2_s
    if hasattr(variator, "thrust_bearing"):
        bearing = {"roller_bearing_kind": 0, "rb_c0": variator.thrust_bearing.coefficient,
                   "rb_x": variator.thrust_bearing.exponent, "rb_b": 0.0, "rb_c1": 0.0, "ib_c0": 0.0, "ib_x": 0.0,
                   "ib_b": 0.0}
    else:
        rb = cast(PlanetaryVariator, variator).ball_bearing.coefficients(nu)  # no thrust bearing: the planetary's
        ib = cast(PlanetaryVariator, variator).sun_bearing.coefficients(nu)
        bearing = {"roller_bearing_kind": 1, "rb_c0": rb[0], "rb_x": rb[1], "rb_b": rb[2], "rb_c1": rb[3],
                   "ib_c0": ib[0], "ib_x": ib[1], "ib_b": ib[2]}
    j = variator.inertias_kg_m2()
    return {"n_rollers": variator.n_rollers, "out_sign": math.copysign(1.0, w_roller * c0[-1].roller_arm_m /
                                                                       c0[-1].body_radius_m),
            **bearing, "j_input_geometry": j["input"], "j_roller_geometry": j["roller"],
            "j_idler_geometry": j["idler"], "j_output_geometry": j["output"], "clamp_mode": int(p.clamping_mode),
            "normal_force_N": p.normal_force_N, "normal_force_min_N": p.normal_force_min_N,
            "normal_force_max_N": p.normal_force_max_N, "clamp_safety_factor": p.clamping_safety_factor,
            "fluid_temperature_C": variator.fluid.temperature_C, "warm_up": int(p.warm_up),
            **warm_up_properties(variator)}


def clamping_table(variator: Variator, p: DynamicParameters, workers: int | None = None) -> np.ndarray:
    """The kernel's capacity table of clamping mode 3 (:func:`cvt_fmu.clamping.flat`), computed on ``workers``
    processes when it is not cached (default: all CPUs); empty for the other laws."""
    if p.clamping_mode != Clamping.SAFETY:
        return np.zeros(0)
    from .clamping import capacity_table, flat
    from .executor import Executor

    return flat(capacity_table(variator, p.table_forces_N, p.max_creep, Executor(workers=workers)))


def kernel_parameters(variator: Variator, p: DynamicParameters) -> dict[str, float]:
    """The kernel's settable parameters (cvt_kernel.h, CVT_PARAMETERS) of ``p``, the inertias resolved (None: the
    geometry's)."""
    j = variator.inertias_kg_m2()
    # the structural fields are design scalars (design_scalars)
    out = {f.name: getattr(p, f.name) for f in dataclasses.fields(p) if not f.metadata["schema"].get("structural")}
    for body, name in (("input", "input_disc_inertia_kg_m2"), ("roller", "roller_inertia_kg_m2"),
                       ("idler", "idler_inertia_kg_m2"), ("output", "output_disc_inertia_kg_m2")):
        out[name] = j[body] if out[name] is None else out[name]
    return out | {"inertias_from_geometry": 0.0}


class DynamicCVT:
    """The dynamic CVT model: holds the parameters, the tables and the state, and advances in time.

    Parameters
    ----------
    variator : Variator
    parameters : DynamicParameters
    grid : TableGrid
        Resolution of the contact tables.
    table_dirs : sequence of path
        Extra places to look for precomputed tables (an FMU's resources).
    table_workers : int, optional
        Processes for computing missing tables (default: all CPUs; an FMU uses 1, never forking its host).

    Examples
    --------
    >>> cvt = DynamicCVT(make_variator("planetary"))                                # doctest: +SKIP
    >>> cvt.reset(input_speed_rad_s=209.4, ideal_ratio=1.0)                          # doctest: +SKIP
    >>> cvt.step(0.01, {"input_torque_Nm": 20.0, "load_speed_rad_s": 209.4})["efficiency"]   # doctest: +SKIP
    """

    build_note: str  # set (a format string of the seconds) by cvt_fmu.fmu.fmu_model when tables were computed

    def __init__(self, variator: Variator, parameters: DynamicParameters = DynamicParameters(),
                 grid: TableGrid | None = None, table_dirs: Sequence[os.PathLike | str] = (),
                 table_workers: int | None = None):
        if not isinstance(variator, Variator):
            raise TypeError(f"variator must be a Variator, not {type(variator).__name__}")
        p = resolve_parameters(variator, parameters)
        self.variator, self.parameters = variator, p
        self._lib = load_kernel({"input": INPUT_NAMES, "output": OUTPUT_NAMES, "grid": GRID_NAMES})
        layout = self._lib.layout
        self.tables, data = variator_tables(variator, p.table_forces_N, grid, workers=table_workers,
                                               search_dirs=table_dirs, temperatures_C=p.table_temperatures_C(variator))
        self._buffers = (_aligned(data), _array(design_scalars(variator, p), layout["design"], "design scalar"),
                         _array(kernel_parameters(variator, p), layout["parameter"], "kernel parameter"),
                         clamping_table(variator, p, table_workers))
        self._model = ctypes.create_string_buffer(self._lib.lib.cvt_model_size())
        self._msg = ctypes.create_string_buffer(256)
        tables, d, k, c = self._buffers
        rc = self._lib.lib.cvt_model_init(self._model, tables.ctypes.data, tables.size, d.ctypes.data_as(_DP),
                                          k.ctypes.data_as(_DP), c.ctypes.data_as(_DP), c.size, self._msg, 256)
        if rc != 0:
            raise ValueError(f"the dynamics kernel refused the model: {self.message}")
        self.state = np.zeros(len(layout["state"]))
        self.inputs = np.array([v.start for v in INPUTS])
        self.out = np.zeros(len(OUTPUT_NAMES))
        self._before = np.zeros(len(OUTPUT_NAMES))  # the outputs before the last step, for the notices
        self.notices: list[str] = []  # what a host should hear (gross slip, force limited), as it began
        self._ptrs = tuple(a.ctypes.data_as(_DP) for a in (self.state, self.inputs, self.out, self._before))
        self.reset()

    @property
    def inertias_kg_m2(self) -> dict[str, float]:
        """The inertias in use: input (with the lumped one), roller (one), idler, output [kg m^2]."""
        return self.parameters.inertias_kg_m2(self.variator)

    def reset(self, input_speed_rad_s: float = 0.0, ideal_ratio: float = 1.0) -> None:
        """Rolling without creep at the input speed and the ideal ratio (saturated to the range); energies zero;
        outputs updated."""
        check_range("input_speed_rad_s", input_speed_rad_s, -1e4, 1e4)
        check_range("ideal_ratio", ideal_ratio, 0.0, 1e3)
        self._lib.lib.cvt_initial_state(self._model, self._ptrs[0], float(input_speed_rad_s), float(ideal_ratio))
        self.inputs[:] = (0.0, float(input_speed_rad_s) * ideal_ratio, ideal_ratio, self.parameters.normal_force_N,
                          self.inputs[_INPUT_INDEX["ambient_temperature_C"]])
        if self.advance(0.0) != 0:
            raise DynamicsError(self.message)

    def advance(self, dt: float) -> int:
        """Advance by dt seconds with the present ``inputs`` array (in the order of :data:`INPUTS`).

        Returns 0, or the kernel's error code; on an error the state is unchanged and ``message`` says why. When
        gross slip or the normal-force limit begins, the kernel's message joins ``notices``.
        """
        state, inputs, out, before = self._ptrs
        self._before[:] = self.out
        rc = self._lib.lib.cvt_step(self._model, state, inputs, dt, out, None, self._msg, 256)
        if rc == 0 and self._lib.lib.cvt_notice(before, out, inputs, self._msg, 256):
            self.notices.append(self.message)
        return rc

    @property
    def message(self) -> str:
        """The kernel's last message (why a step failed, or the last notice)."""
        return self._msg.value.decode(errors="replace")

    def start(self, inputs: Mapping[str, float]) -> dict[str, float]:
        """Set the named inputs without advancing (as a host does in initialization mode); returns the outputs."""
        return self.step(0.0, inputs)

    def step(self, dt: float, inputs: Mapping[str, float]) -> dict[str, float]:
        """Set the named inputs (the others keep their values), advance by ``dt`` seconds and return the outputs.

        Raises ValueError for an unknown input or a value outside its range, DynamicsError (state unchanged) when
        the kernel cannot advance.
        """
        for name, value in inputs.items():
            if name not in _INPUT_INDEX:
                raise ValueError(f"unknown input {name!r}; inputs are {', '.join(INPUT_NAMES)}")
            self.inputs[_INPUT_INDEX[name]] = INPUTS[_INPUT_INDEX[name]].check(value)
        if self.advance(dt) != 0:
            raise DynamicsError(self.message)
        return self.outputs

    def output(self, name: str) -> float:
        """One output by name (see :data:`OUTPUTS`)."""
        return float(self.out[_INDEX[name]])

    @property
    def outputs(self) -> dict[str, float]:
        """All outputs by name."""
        return dict(zip(OUTPUT_NAMES, self.out.tolist()))

    def get_state(self) -> bytes:
        """The complete internal state (bytes): kernel state, inputs and outputs."""
        return np.concatenate([self.state, self.inputs, self.out]).tobytes()

    def set_state(self, blob: bytes) -> None:
        """Restore a state from :meth:`get_state`; raises ValueError when it does not fit this model."""
        n = len(self.state) + len(self.inputs) + len(self.out)
        if len(blob) != 8 * n:
            raise ValueError(f"state of {len(blob)} bytes does not fit this model ({8 * n} bytes)")
        data = np.frombuffer(blob, dtype=float)
        if not np.all(np.isfinite(data)):
            raise ValueError("state holds non-finite values")
        n1, n2 = len(self.state), len(self.state) + len(self.inputs)
        self.state[:] = data[:n1]
        self.inputs[:] = data[n1:n2]
        self.out[:] = data[n2:]


_INPUT_INDEX = {name: k for k, name in enumerate(INPUT_NAMES)}


def _aligned(data: bytes) -> np.ndarray:
    """``data`` in an 8-byte aligned buffer (numpy allocations are)."""
    return np.frombuffer(data, dtype=np.uint8).copy()


def _array(values: dict, names, what) -> np.ndarray:
    """``values`` in the kernel's order ``names``; raises RuntimeError when the two sets of names differ."""
    if set(values) != set(names):
        raise RuntimeError(f"{what}s written {sorted(set(values) ^ set(names))} differ from the kernel's layout")
    return np.array([float(values[n]) for n in names])
