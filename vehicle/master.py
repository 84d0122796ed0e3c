"""Fixed-step co-simulation master on FMPy's FMI 2 API.

Jacobi scheme, the one libcosim and FMPy's SSP runner use: at each communication point every FMU's inputs are
set from the outputs of the previous point, then every FMU steps. The FMI functions are called directly with
preallocated arrays (FMPy's ``FMU2Slave`` wrappers add a few microseconds per call); every status is checked and
a failing FMU raises :class:`CoSimulationError` with its log.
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
    """Recorded time series: ``time`` and ``values['component.variable']`` (arrays), plus the final outputs."""

    time: np.ndarray
    values: dict
    final: dict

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


class _Ports:
    """The value references and preallocated buffers of one instance, and its raw FMI calls."""

    def __init__(self, instance, links, recorded):
        self.instance = instance
        fmu = instance.fmu
        self.component, self.dll = fmu.component, fmu.dll
        self.link_vr = (ctypes.c_uint * len(links))(*[instance.vr(v) for v in links])
        self.values = (ctypes.c_double * len(links))()
        self.rec_vr = (ctypes.c_uint * len(recorded))(*[instance.vr(v) for v in recorded])
        self.rec_values = (ctypes.c_double * len(recorded))()
        self.names = {**{v: (self.values, k) for k, v in enumerate(links)},
                      **{v: (self.rec_values, k) for k, v in enumerate(recorded)}}
        self.wiring = []  # (input value reference, source buffer, source slot)
        self.in_vr = self.in_values = None
        self.links = []

    def connect(self, input_vr, source, slot):
        self.wiring.append((input_vr, source, slot))
        self.in_vr = (ctypes.c_uint * len(self.wiring))(*[w[0] for w in self.wiring])
        self.in_values = (ctypes.c_double * len(self.wiring))()
        self.links = [(k, src, slot) for k, (_, src, slot) in enumerate(self.wiring)]

    def locate(self, name):
        return self.names[name]

    def gather(self):
        if self.wiring:
            values = self.in_values
            for k, source, slot in self.links:
                values[k] = source[slot]

    def step(self, t, dt):
        if self.wiring and self.dll.fmi2SetReal(self.component, self.in_vr, len(self.wiring), self.in_values) != 0:
            raise self.instance.error(f"setReal at t = {t:g} s")
        if self.dll.fmi2DoStep(self.component, t, dt, 1) != 0:
            raise self.instance.error(f"step at t = {t:g} s")

    def read_links(self, t):
        n = len(self.link_vr)
        if n and self.dll.fmi2GetReal(self.component, self.link_vr, n, self.values) != 0:
            raise self.instance.error(f"getReal at t = {t:g} s")

    def read_recorded(self, t):
        n = len(self.rec_vr)
        if n and self.dll.fmi2GetReal(self.component, self.rec_vr, n, self.rec_values) != 0:
            raise self.instance.error(f"getReal at t = {t:g} s")


def simulate(system, stop_time, step, record=(), record_interval=None, progress=False):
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
            if v not in links[c] and v not in recorded[c]:
                recorded[c].append(v)
        ports = {n: _Ports(instances[n], links[n], recorded[n]) for n in order}
        for (tc, tv), (sc, sv) in system.connections:
            ports[tc].connect(instances[tc].vr(tv), ports[sc].values, links[sc].index(sv))
        for n in order:
            instances[n].call("enterInitializationMode", instances[n].fmu.enterInitializationMode)
            instances[n].call("exitInitializationMode", instances[n].fmu.exitInitializationMode)
        for port in ports.values():
            port.read_links(0.0)
        rec_keys = [ports[c].locate(v) for c, v in (k.split(".", 1) for k in record)]
        times, rows = [], []

        def sample(t):
            for port in ports.values():
                port.read_recorded(t)
            times.append(t)
            rows.append([array[slot] for array, slot in rec_keys])

        sample(0.0)
        bar = None
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=n_steps, unit="step", mininterval=0.5, leave=False,
                       desc=progress if isinstance(progress, str) else None)
        port_list = list(ports.values())
        for k in range(n_steps):
            t = k * step
            for port in port_list:  # Jacobi: every input from the outputs of the last point
                port.gather()
            for port in port_list:
                port.step(t, step)
            for port in port_list:
                port.read_links(t + step)
            if (k + 1) % every == 0:
                sample((k + 1) * step)
            if bar is not None and k % 1000 == 0:
                bar.update(1000 if k else 1)
        if bar is not None:
            bar.close()
        data = np.array(rows)
        values = {key: data[:, j] for j, key in enumerate(record)}
        final = {f"{n}.{v}": array[slot] for n in order for v in links[n] + recorded[n]
                 for array, slot in [ports[n].locate(v)]}
        return SimulationResult(np.array(times), values, final)
    finally:
        for inst in instances.values():
            try:
                inst.fmu.terminate()
            except Exception:  # noqa: BLE001 - an instance that failed may refuse to terminate
                pass
            inst.fmu.freeInstance()
