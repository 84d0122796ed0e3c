"""Efficiency maps over ideal ratio x input torque x input speed x normal force, computed in parallel."""

import json
import os
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ._checks import check_positive
from .steady import DEFAULT_MAX_CREEP, torque_sweep
from .traction import DEFAULT_QUADRATURE, Quadrature

__all__ = ["EfficiencyMap", "efficiency_map", "MAP_QUANTITIES"]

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

    def save(self, path):
        """Write ``path``.npz (arrays), ``path``.json (axes, parameters) and ``path``.csv (long format)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        axes = {"normal_force_N": self.normal_force_N, "input_speed_rad_s": self.input_speed_rad_s,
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
    def load(cls, path):
        """Read a map written by :meth:`save`."""
        path = Path(path)
        meta = json.loads(path.with_suffix(".json").read_text())
        with np.load(path.with_suffix(".npz")) as data:
            arrays = {k: data[k] for k in data.files}
        axes = {k: arrays.pop(k) for k in ("normal_force_N", "input_speed_rad_s", "ideal_ratio", "input_torque_Nm")}
        feasible = arrays.pop("feasible")
        return cls(meta["variator"], meta["parameters"], values=arrays, feasible=feasible, **axes)

    def plot(self, path, quantity="efficiency", force_index=0):
        """Contour plots of a quantity over ratio x torque, one panel per input speed; saved as PNG."""
        from matplotlib.figure import Figure  # the object API: the host's backend is left alone

        n = len(self.input_speed_rad_s)
        fig = Figure(figsize=(4.5 * n, 4), layout="constrained")
        axs = fig.subplots(1, n, squeeze=False)
        z_all = self.values[quantity][force_index]
        finite = z_all[np.isfinite(z_all)]
        # the interesting range of a map is its upper part (losses are large only at light load)
        levels = np.linspace(np.percentile(finite, 20), finite.max(), 16) if finite.size else 10
        for ax, z, w in zip(axs[0], z_all, self.input_speed_rad_s):
            cs = ax.contourf(self.input_torque_Nm, self.ideal_ratio, z, levels=levels, cmap="viridis", extend="min")
            lines = ax.contour(self.input_torque_Nm, self.ideal_ratio, z, levels=levels[::3], colors="k", linewidths=0.5)
            ax.clabel(lines, fontsize=7, fmt="%.3g")
            ax.set_title(f"{self.variator}, {w * 30 / np.pi:.0f} rpm, F_N = {self.normal_force_N[force_index]:.0f} N")
            ax.set_xlabel("input torque [N m]")
            ax.set_ylabel("ideal speed ratio [-]")
        fig.colorbar(cs, ax=axs[0, -1], label=quantity)
        fig.savefig(path, dpi=120)


def _row(args):
    variator, fn, w, ratio, torques, max_creep, quadrature = args
    points = torque_sweep(variator, w, fn, torques, ideal_ratio=ratio, max_creep=max_creep, quadrature=quadrature)
    return [None if op is None else [f(op) for f in MAP_QUANTITIES.values()] for op in points]


def efficiency_map(variator, ideal_ratios, input_torques_Nm, input_speeds_rad_s, normal_forces_N, *,
                   max_creep=DEFAULT_MAX_CREEP, quadrature: Quadrature = DEFAULT_QUADRATURE, workers=None):
    """Compute an :class:`EfficiencyMap`; rows of torques run in parallel processes.

    Parameters
    ----------
    variator : Variator
    ideal_ratios, input_torques_Nm, input_speeds_rad_s, normal_forces_N : sequence of float
        Grid axes (speeds in rad/s, > 0; forces in N, > 0). Negative torques give reverse power flow.
    max_creep, quadrature
        As in :func:`cvt_fmu.steady.steady_state`.
    workers : int, optional
        Number of processes (default: the number of CPUs; 1 runs in this process).
    """
    forces = np.array([check_positive("normal_forces_N", f) for f in normal_forces_N], dtype=float)
    speeds = np.array([check_positive("input_speeds_rad_s", w) for w in input_speeds_rad_s], dtype=float)
    ratios = np.asarray(ideal_ratios, dtype=float)
    torques = np.asarray(input_torques_Nm, dtype=float)
    for r in ratios:
        variator.tilt_angle(r)  # validates the ratio range before any work starts
    jobs = [(variator, fn, w, r, torques.tolist(), max_creep, quadrature) for fn in forces for w in speeds for r in ratios]
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        rows = list(map(_row, jobs))
    else:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            rows = list(pool.map(_row, jobs, chunksize=max(1, len(jobs) // (4 * workers))))
    shape = (len(forces), len(speeds), len(ratios), len(torques))
    feasible = np.array([[op is not None for op in row] for row in rows]).reshape(shape)
    nan_row = [np.nan] * len(MAP_QUANTITIES)
    table = np.array([[nan_row if op is None else op for op in row] for row in rows], dtype=float).reshape(*shape, -1)
    values = {name: table[..., k] for k, name in enumerate(MAP_QUANTITIES)}
    params = dict(variator.parameters(), max_creep=max_creep, quadrature=[quadrature.n_transverse, quadrature.n_rolling])
    return EfficiencyMap(variator.name, params, forces, speeds, ratios, torques, values, feasible)
