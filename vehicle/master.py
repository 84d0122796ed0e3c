"""Fixed-step co-simulation master on FMPy's FMI 2 API.

Jacobi scheme, the one libcosim and FMPy's SSP runner use: at each communication point every FMU's inputs are
set from the outputs of the previous point, then every FMU steps. FMPy loads and instantiates the FMUs; the loop
itself runs in C (cvt_fmu/fmi/c/jacobi.c) on the FMUs' FMI functions with preallocated arrays, because a Python
loop of ctypes calls cost about 18 us per step, a quarter of the co-simulation; every status is checked and a
failing FMU raises :class:`CoSimulationError` with its log.
"""

import ctypes
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from cvt_fmu.cache import library

__all__ = ["Component", "System", "SimulationResult", "CoSimulationError", "simulate"]


class CoSimulationError(RuntimeError):
    """An FMU returned an error status; the message carries its log."""


@dataclass
class Component:
    """One FMU instance: its file and the start values to set before initialisation."""

    fmu: str
    start: dict = field(default_factory=dict)


@dataclass
class System:
    """Components by name and connections ``(target component, input) <- (source component, output)``."""

    components: dict
    connections: list

    def check(self):
        """Raise ValueError when a connection names an unknown component."""
        for (tc, tv), (sc, sv) in self.connections:
            for c in (tc, sc):
                if c not in self.components:
                    raise ValueError(f"connection {sc}.{sv} -> {tc}.{tv}: no component {c!r}")


@dataclass
class SimulationResult:
    """Recorded time series: ``time`` and ``values['component.variable']`` (arrays), the final outputs, and (when
    asked for) the wall time [s] spent in each component's FMI calls, by 'component: setReal + doStep' and
    'component: getReal'."""

    time: np.ndarray
    values: dict
    final: dict
    timing: dict = field(default_factory=dict)

    def __getitem__(self, key):
        return self.values[key]


class _Instance:
    def __init__(self, name, component, unpack_dir):
        self.name = name
        self.md = read_model_description(component.fmu)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages = []
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, s: libc.calloc(n, s))
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: libc.free(ctypes.c_void_p(p)))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unpack_dir, instanceName=name,
                             modelIdentifier=self.md.coSimulation.modelIdentifier)
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        except Exception:  # noqa: BLE001 - FMPy raises a bare Exception when fmi2Instantiate returns NULL
            raise self.error("instantiate") from None

    def _log(self, env, instance, status, category, message):
        self.messages.append(message.decode(errors="replace"))

    def variable(self, name):
        if name not in self.vars:
            raise ValueError(f"{self.name} ({self.md.modelName}) has no variable {name!r}")
        return self.vars[name]

    def vr(self, name):
        return self.variable(name).valueReference

    def set_start(self, name, value):
        v = self.variable(name)
        setter, kind = {"Real": (self.fmu.setReal, float), "Integer": (self.fmu.setInteger, int),
                        "Boolean": (self.fmu.setBoolean, bool), "String": (self.fmu.setString, str)}[v.type]
        try:
            setter([v.valueReference], [kind(value)])
        except FMICallException:
            raise self.error(f"setting {name} = {value!r}") from None

    def error(self, what):
        log = "; ".join(self.messages[-5:]) or "no log message"
        return CoSimulationError(f"{self.name}: {what} failed: {log}")

    def call(self, what, function, *args):
        """An FMI call of FMU2Slave; its failure raises CoSimulationError with the log."""
        try:
            return function(*args)
        except FMICallException:
            raise self.error(what) from None


class _JacobiFmu(ctypes.Structure):
    """Mirror of ``JacobiFmu`` (cvt_fmu/fmi/c/jacobi.c)."""

    _fields_ = [("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("n_inputs", ctypes.c_int), ("input_vr", ctypes.POINTER(ctypes.c_uint)),
                ("input_source", ctypes.POINTER(ctypes.c_int)), ("input_values", ctypes.POINTER(ctypes.c_double)),
                ("n_links", ctypes.c_int), ("link_vr", ctypes.POINTER(ctypes.c_uint)), ("link_offset", ctypes.c_int),
                ("n_record", ctypes.c_int), ("record_vr", ctypes.POINTER(ctypes.c_uint)),
                ("record_offset", ctypes.c_int)]


_JACOBI = None


def _jacobi():
    """The C loop (cvt_fmu/fmi/c/jacobi.c): built with the wheel, or from the present sources into the cache."""
    global _JACOBI
    if _JACOBI is None:
        lib = ctypes.CDLL(str(library("jacobi")))
        f = lib.cvtfmu_jacobi
        f.argtypes = [ctypes.POINTER(_JacobiFmu), ctypes.c_int, ctypes.POINTER(ctypes.c_double), ctypes.c_double,
                      ctypes.c_long, ctypes.c_long, ctypes.c_long, ctypes.POINTER(ctypes.c_double), ctypes.c_int,
                      ctypes.POINTER(ctypes.c_long), ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_long),
                      ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double)]
        f.restype = ctypes.c_int
        _JACOBI = f
    return _JACOBI


def _vrs(instance, names):
    return (ctypes.c_uint * max(len(names), 1))(*[instance.vr(v) for v in names])


def _pointer(dll, name):
    return ctypes.cast(getattr(dll, name), ctypes.c_void_p).value


def simulate(system, stop_time, step, record=(), record_interval=None, progress=False, timing=False):
    """Run the system from 0 to ``stop_time`` with the communication ``step``.

    Parameters
    ----------
    system : System
    stop_time, step : float
        [s]
    record : sequence of str
        'component.variable' names to record (outputs of the components).
    record_interval : float, optional
        Recording period [s] (default: every step), a multiple of the step.
    progress : bool or str
        Show a progress bar (tqdm), labelled with the text if one is given.
    timing : bool
        Measure the wall time of each component's FMI calls (``SimulationResult.timing``).

    Returns
    -------
    SimulationResult
    """
    system.check()
    n_steps = int(round(stop_time / step))
    every = max(1, int(round((record_interval or step) / step)))
    instances = {name: _Instance(name, comp, extract(comp.fmu)) for name, comp in system.components.items()}
    try:
        for name, comp in system.components.items():
            inst = instances[name]
            inst.call("setupExperiment", inst.fmu.setupExperiment, None, 0.0)
            for key, value in comp.start.items():
                inst.set_start(key, value)
        order = list(instances)
        links = {n: [] for n in order}  # outputs read every step (the connections' sources)
        for _, (sc, sv) in system.connections:
            if sv not in links[sc]:
                links[sc].append(sv)
        recorded = {n: [] for n in order}  # outputs read at the recording points only
        for key in record:
            c, v = key.split(".", 1)
            if c not in instances:
                raise ValueError(f"record {key!r}: no component {c!r}")
            instances[c].variable(v)
            if v not in links[c] and v not in recorded[c]:
                recorded[c].append(v)
        link_at, rec_at, offset = {}, {}, 0  # 'component.variable' -> column of a record row
        for n in order:
            link_at.update({(n, v): offset + k for k, v in enumerate(links[n])})
            offset += len(links[n])
        n_links, offset = offset, 0
        for n in order:
            rec_at.update({(n, v): n_links + offset + k for k, v in enumerate(recorded[n])})
            offset += len(recorded[n])
        width = n_links + offset
        inputs = {n: [] for n in order}
        for (tc, tv), (sc, sv) in system.connections:
            inputs[tc].append((tv, link_at[(sc, sv)]))
        for n in order:
            instances[n].call("enterInitializationMode", instances[n].fmu.enterInitializationMode)
            instances[n].call("exitInitializationMode", instances[n].fmu.exitInitializationMode)
        keep, fmus = [], (_JacobiFmu * len(order))()
        rec_offset = 0
        for i, n in enumerate(order):
            inst, f = instances[n], fmus[i]
            dll = inst.fmu.dll
            arrays = (_vrs(inst, [v for v, _ in inputs[n]]),
                      (ctypes.c_int * max(len(inputs[n]), 1))(*[src for _, src in inputs[n]]),
                      (ctypes.c_double * max(len(inputs[n]), 1))(), _vrs(inst, links[n]), _vrs(inst, recorded[n]))
            keep.append(arrays)
            f.component = inst.fmu.component
            f.set_real, f.do_step, f.get_real = (_pointer(dll, "fmi2SetReal"), _pointer(dll, "fmi2DoStep"),
                                                 _pointer(dll, "fmi2GetReal"))
            f.n_inputs, f.input_vr, f.input_source, f.input_values = len(inputs[n]), arrays[0], arrays[1], arrays[2]
            f.n_links, f.link_vr = len(links[n]), arrays[3]
            f.link_offset = link_at[(n, links[n][0])] if links[n] else 0
            f.n_record, f.record_vr, f.record_offset = len(recorded[n]), arrays[4], rec_offset
            rec_offset += len(recorded[n])
        rows = np.zeros((n_steps // every + 1, width))
        link_values = np.zeros(max(n_links, 1))
        for i, n in enumerate(order):  # the outputs at the start
            if links[n]:
                values = instances[n].call("getReal", instances[n].fmu.getReal, list(keep[i][3][:len(links[n])]))
                link_values[fmus[i].link_offset:fmus[i].link_offset + len(links[n])] = values
            if recorded[n]:
                values = instances[n].call("getReal", instances[n].fmu.getReal, list(keep[i][4][:len(recorded[n])]))
                rows[0, n_links + fmus[i].record_offset:n_links + fmus[i].record_offset + len(recorded[n])] = values
        rows[0, :n_links] = link_values[:n_links]
        done, failed = ctypes.c_long(1), (ctypes.c_int(), ctypes.c_long(), ctypes.c_int())
        run = _jacobi()
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", mininterval=0.5, leave=False,
                       desc=progress if isinstance(progress, str) else None)
        spent = np.zeros(2 * len(order)) if timing else None
        chunk = 2000
        for k0 in range(0, n_steps, chunk):
            k1 = min(k0 + chunk, n_steps)
            bad = run(fmus, len(order), link_values.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), step, k0, k1,
                      every, rows.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), width, ctypes.byref(done),
                      *map(ctypes.byref, failed),
                      None if spent is None else spent.ctypes.data_as(ctypes.POINTER(ctypes.c_double)))
            if bad:
                call = ("setReal", "step", "getReal")[failed[0].value]
                raise instances[order[bad - 1]].error(f"{call} at t = {failed[1].value * step:g} s")
            if bar is not None:
                bar.update(k1 - k0)
        if bar is not None:
            bar.close()
        rows = rows[:done.value]
        times = np.arange(done.value) * every * step
        column = {**{f"{n}.{v}": c for (n, v), c in link_at.items()}, **{f"{n}.{v}": c for (n, v), c in rec_at.items()}}
        values = {key: rows[:, column[key]] for key in record}
        final = {key: rows[-1, c] for key, c in column.items()}
        spent = {} if spent is None else {f"{n}: {call}": spent[2 * i + j] for i, n in enumerate(order)
                                          for j, call in enumerate(("setReal + doStep", "getReal"))}
        return SimulationResult(times, values, final, spent)
    finally:
        for inst in instances.values():
            try:
                inst.fmu.terminate()
            except Exception:  # noqa: BLE001 - an instance that failed may refuse to terminate
                pass
            inst.fmu.freeInstance()
