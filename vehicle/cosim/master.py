"""Fixed-step co-simulation master on FMPy's FMI 2 API.

Jacobi scheme, the one libcosim and FMPy's SSP runner use: at each communication point every FMU's inputs are set
from the outputs of the previous point, then every FMU steps. FMPy loads and instantiates the FMUs; the loop
itself runs in C (``jacobi.c`` beside this module) on the FMUs' FMI functions with preallocated arrays, because a
Python loop of ctypes calls cost about 18 us per step, a quarter of the co-simulation; every status is checked and
a failing FMU raises :class:`CoSimulationError` with its log.

:func:`simulate` does four things, each in its own part: the layout of the values exchanged and recorded
(:class:`_Layout`, from the system and the names to record), the FMU instances and their start values
(:class:`_Instance`), the C loop bound to them (:func:`_bind`, :func:`_run`, with the progress bar and the
optional timing) and the recorded result (:meth:`_Layout.result`).
"""

from __future__ import annotations

import atexit
import ctypes
import os
import shutil
import signal
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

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

from cvt_fmu.binaries import library
from cvt_fmu.csources import declaration_of
from cvt_fmu.executor import progress as executor_progress

__all__ = ["Component", "System", "SimulationResult", "CoSimulationError", "simulate"]

_CHUNK = 2000  # steps per call of the C loop (the progress bar moves between calls)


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

    components: dict[str, Component]
    connections: list[tuple[tuple[str, str], tuple[str, str]]]

    def check(self) -> None:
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
    values: dict[str, np.ndarray]
    final: dict[str, float]
    timing: dict[str, float] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


# ------------------------------------------------------------------------------------------------ the layout
@dataclass
class _Layout:
    """Where each exchanged and recorded value sits in a row of the record: first every component's link outputs
    (the connections' sources, read every step), then its recorded-only outputs (read at the recording points)."""

    order: list[str]
    links: dict[str, list[str]]
    recorded: dict[str, list[str]]
    inputs: dict[str, list[tuple[str, int]]]  # component -> (input, column of its source)
    record: list[str]

    @classmethod
    def of(cls, system: System, record: Sequence[str]) -> _Layout:
        order = list(system.components)
        links: dict[str, list[str]] = {n: [] for n in order}
        for _, (sc, sv) in system.connections:
            if sv not in links[sc]:
                links[sc].append(sv)
        recorded: dict[str, list[str]] = {n: [] for n in order}
        for key in record:
            c, v = key.split(".", 1)
            if c not in links:
                raise ValueError(f"record {key!r}: no component {c!r}")
            if v not in links[c] and v not in recorded[c]:
                recorded[c].append(v)
        layout = cls(order, links, recorded, {n: [] for n in order}, list(record))
        column = layout.columns()
        for (tc, tv), (sc, sv) in system.connections:
            layout.inputs[tc].append((tv, column[f"{sc}.{sv}"]))
        return layout

    @property
    def n_links(self) -> int:
        return sum(len(v) for v in self.links.values())

    @property
    def width(self) -> int:
        return self.n_links + sum(len(v) for v in self.recorded.values())

    def link_offset(self, name: str) -> int:
        return sum(len(self.links[n]) for n in self.order[:self.order.index(name)])

    def record_offset(self, name: str) -> int:
        return sum(len(self.recorded[n]) for n in self.order[:self.order.index(name)])

    def columns(self) -> dict[str, int]:
        """'component.variable' -> column of a row."""
        out = {}
        for n in self.order:
            out.update({f"{n}.{v}": self.link_offset(n) + k for k, v in enumerate(self.links[n])})
            out.update({f"{n}.{v}": self.n_links + self.record_offset(n) + k for k, v in enumerate(self.recorded[n])})
        return out

    def result(self, rows: np.ndarray, every: int, step: float, spent: dict[str, float]) -> SimulationResult:
        """The recorded result: a row every ``every`` steps of ``step`` [s]."""
        column = self.columns()
        return SimulationResult(np.arange(len(rows)) * every * step, {key: rows[:, column[key]] for key in self.record},
                                {key: rows[-1, c] for key, c in column.items()}, spent)


# ---------------------------------------------------------------------------------------------- the instances
class _Instance:
    """One FMU instantiated with FMPy, its log kept for the error messages."""

    def __init__(self, name: str, component: Component):
        self.name = name
        self.md = read_model_description(component.fmu)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list[str] = []
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, s: libc.calloc(n, s))
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: libc.free(ctypes.c_void_p(p)))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=_unzipped(component.fmu), instanceName=name,
                             modelIdentifier=self.md.coSimulation.modelIdentifier)
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        except Exception:  # noqa: BLE001 - FMPy raises a bare Exception when fmi2Instantiate returns NULL
            raise self.error("instantiate") from None

    def _log(self, env: Any, instance: Any, status: int, category: bytes, message: bytes) -> None:
        self.messages.append(message.decode(errors="replace"))

    def vr(self, name: str) -> int:
        if name not in self.vars:
            raise ValueError(f"{self.name} ({self.md.modelName}) has no variable {name!r}")
        return self.vars[name].valueReference

    def vrs(self, names: Sequence[str]) -> ctypes.Array:
        return (ctypes.c_uint * max(len(names), 1))(*[self.vr(v) for v in names])

    def set_start(self, name: str, value: Any) -> None:
        v = self.vars.get(name)
        if v is None:
            raise ValueError(f"{self.name} ({self.md.modelName}) has no variable {name!r}")
        setter, kind = {"Real": (self.fmu.setReal, float), "Integer": (self.fmu.setInteger, int),
                        "Boolean": (self.fmu.setBoolean, bool), "String": (self.fmu.setString, str)}[v.type]
        self.call(f"setting {name} = {value!r}", setter, [v.valueReference], [kind(value)])

    def error(self, what: str) -> CoSimulationError:
        log = "; ".join(self.messages[-5:]) or "no log message"
        return CoSimulationError(f"{self.name}: {what} failed: {log}")

    def call(self, what: str, function: Any, *args: Any) -> Any:
        """An FMI call of FMU2Slave; its failure raises CoSimulationError with the log."""
        try:
            return function(*args)
        except FMICallException:
            raise self.error(what) from None

    def release(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:  # noqa: BLE001 - an instance that failed may refuse to terminate
            pass
        self.fmu.freeInstance()


_UNZIPPED: dict[str, tuple[tuple[int, int, int], str, int]] = {}  # an FMU's path -> its file's state, folder, owner


def _unzipped(fmu: str) -> str:
    """The folder of an FMU's extracted files: extracted once per process while the file is unchanged (a cold
    CVT's 250 MB took half a second per run; each run's own folder was never removed), removed at exit by the
    process that extracted it (a forked worker uses its parent's)."""
    path, st = os.path.abspath(fmu), os.stat(fmu)
    state = (st.st_mtime_ns, st.st_size, st.st_ino)
    known = _UNZIPPED.get(path)
    if known is not None and known[0] == state and os.path.isdir(known[1]):
        return known[1]
    if known is not None and known[2] == os.getpid():
        shutil.rmtree(known[1], ignore_errors=True)
    _UNZIPPED[path] = (state, extract(fmu), os.getpid())
    return _UNZIPPED[path][1]


@atexit.register
def _remove_unzipped() -> None:
    for _, folder, owner in _UNZIPPED.values():
        if owner == os.getpid():
            shutil.rmtree(folder, ignore_errors=True)
    _UNZIPPED.clear()


def _initialise(instances: dict[str, _Instance], system: System, layout: _Layout) -> None:
    """Start values, then in initialization mode the connections' values passed on as many times as there are
    components (each FMU's outputs there follow the values set so far, FMI 2.0's initial unknowns), then
    initialization mode left, for every instance: what Ecos does, so that an FMU's initial state sees its connected
    inputs in every host."""
    for name, comp in system.components.items():
        inst = instances[name]
        inst.call("setupExperiment", inst.fmu.setupExperiment, None, 0.0)
        inst.call("enterInitializationMode", inst.fmu.enterInitializationMode)
        for key, value in comp.start.items():
            inst.set_start(key, value)
    for _ in range(len(instances)):
        values = {n: dict(zip(layout.links[n], instances[n].call("getReal", instances[n].fmu.getReal,
                                                                  [instances[n].vr(v) for v in layout.links[n]])))
                  for n in layout.order if layout.links[n]}
        for (tc, tv), (sc, sv) in system.connections:
            inst = instances[tc]
            inst.call(f"setting {tv}", inst.fmu.setReal, [inst.vr(tv)], [values[sc][sv]])
    for inst in instances.values():
        inst.call("exitInitializationMode", inst.fmu.exitInitializationMode)


# --------------------------------------------------------------------------------------------------- the loop
class _JacobiFmu(ctypes.Structure):
    """Mirror of ``JacobiFmu`` (jacobi.c)."""

    _fields_ = [("component", ctypes.c_void_p), ("set_real", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("get_real", ctypes.c_void_p), ("n_inputs", ctypes.c_int), ("input_vr", ctypes.POINTER(ctypes.c_uint)),
                ("input_source", ctypes.POINTER(ctypes.c_int)), ("input_values", ctypes.POINTER(ctypes.c_double)),
                ("n_links", ctypes.c_int), ("link_vr", ctypes.POINTER(ctypes.c_uint)), ("link_offset", ctypes.c_int),
                ("n_record", ctypes.c_int), ("record_vr", ctypes.POINTER(ctypes.c_uint)),
                ("record_offset", ctypes.c_int)]


_LOOP: list = []


def _jacobi() -> Any:
    """The C loop: built with the wheel, or from the present sources into the cache (loaded once per process)."""
    if not _LOOP:
        lib = ctypes.CDLL(str(library("jacobi", declaration_of(Path(__file__).with_name("csources.py")))))
        f = lib.cvtfmu_jacobi
        f.argtypes = [ctypes.POINTER(_JacobiFmu), ctypes.c_int, ctypes.POINTER(ctypes.c_double), ctypes.c_double,
                      ctypes.c_long, ctypes.c_long, ctypes.c_long, ctypes.POINTER(ctypes.c_double), ctypes.c_int,
                      ctypes.POINTER(ctypes.c_long), ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_long),
                      ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_double), ctypes.c_int,
                      ctypes.POINTER(ctypes.c_double)]
        f.restype = ctypes.c_int
        _LOOP.append(f)
    return _LOOP[0]


def _pointer(dll: Any, name: str) -> int:
    return cast(int, ctypes.cast(getattr(dll, name), ctypes.c_void_p).value)  # a symbol's address is never NULL


def _bind(instances: dict[str, _Instance], layout: _Layout) -> tuple[ctypes.Array, list]:
    """The loop's array of FMUs (their FMI functions, value references and offsets) and the ctypes arrays it
    points to (to keep alive)."""
    keep, fmus = [], (_JacobiFmu * len(layout.order))()
    for f, n in zip(fmus, layout.order):
        inst, inputs = instances[n], layout.inputs[n]
        arrays = (inst.vrs([v for v, _ in inputs]), (ctypes.c_int * max(len(inputs), 1))(*[c for _, c in inputs]),
                  (ctypes.c_double * max(len(inputs), 1))(), inst.vrs(layout.links[n]), inst.vrs(layout.recorded[n]))
        keep.append(arrays)
        dll = inst.fmu.dll
        f.component = inst.fmu.component
        f.set_real, f.do_step, f.get_real = (_pointer(dll, "fmi2SetReal"), _pointer(dll, "fmi2DoStep"),
                                             _pointer(dll, "fmi2GetReal"))
        f.n_inputs, f.input_vr, f.input_source, f.input_values = len(inputs), arrays[0], arrays[1], arrays[2]
        f.n_links, f.link_vr, f.link_offset = len(layout.links[n]), arrays[3], layout.link_offset(n)
        f.n_record, f.record_vr, f.record_offset = len(layout.recorded[n]), arrays[4], layout.record_offset(n)
    return fmus, keep


def _first_row(instances: dict[str, _Instance], layout: _Layout, row: np.ndarray) -> None:
    """The outputs at the start into the first row (its link part is the loop's first link values)."""
    for n in layout.order:
        inst = instances[n]
        if layout.links[n]:
            at = layout.link_offset(n)
            row[at:at + len(layout.links[n])] = inst.call("getReal", inst.fmu.getReal,
                                                          [inst.vr(v) for v in layout.links[n]])
        if layout.recorded[n]:
            at = layout.n_links + layout.record_offset(n)
            row[at:at + len(layout.recorded[n])] = inst.call("getReal", inst.fmu.getReal,
                                                             [inst.vr(v) for v in layout.recorded[n]])


def _run(instances: dict[str, _Instance], layout: _Layout, n_steps: int, every: int, step: float,
         progress: bool | str, timing: bool, running_sum: bool = False) -> tuple[np.ndarray, dict[str, float]]:
    """The C loop over ``n_steps`` in chunks (the progress bar moves between them); returns the recorded rows
    and the time spent per component's calls (when ``timing``)."""
    fmus, keep = _bind(instances, layout)  # keep: the arrays the loop points to, alive until it returns
    rows = np.zeros((n_steps // every + 1, layout.width))
    _first_row(instances, layout, rows[0])
    links = np.array(rows[0, :max(layout.n_links, 1)])
    done, failed = ctypes.c_long(1), (ctypes.c_int(), ctypes.c_long(), ctypes.c_int())
    spent = np.zeros(2 * len(layout.order)) if timing else None
    bar = executor_progress(n_steps, progress if isinstance(progress, str) else "co-simulation", "step") \
        if progress else None
    run = _jacobi()
    clock = ctypes.c_double(0.0)
    interrupted: list[int] = []
    # Ctrl-C while the C loop runs: noted by this handler (the Python-runtime FMUs' code must not see it) and raised
    # between chunks (0.1 s of a cycle); where it is ignored (a background job of a non-interactive shell) it stays so
    previous = signal.signal(signal.SIGINT, lambda *_: interrupted.append(1)) \
        if threading.current_thread() is threading.main_thread() \
        and signal.getsignal(signal.SIGINT) is not signal.SIG_IGN else None
    try:
        for k0 in range(0, n_steps, _CHUNK):
            if interrupted:
                raise KeyboardInterrupt
            k1 = min(k0 + _CHUNK, n_steps)
            bad = run(fmus, len(layout.order), links.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), step, k0, k1,
                      every, rows.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), layout.width, ctypes.byref(done),
                      *map(ctypes.byref, failed),
                      None if spent is None else spent.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                      int(running_sum), ctypes.byref(clock))
            if bad:
                call = ("setReal", "step", "getReal")[failed[0].value]
                raise instances[layout.order[bad - 1]].error(f"{call} at t = {failed[1].value * step:g} s")
            if bar is not None:
                bar.update(k1 - k0)
        if interrupted:
            raise KeyboardInterrupt
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        if bar is not None:
            bar.close()
    times = {} if spent is None else {f"{n}: {call}": spent[2 * i + j] for i, n in enumerate(layout.order)
                                      for j, call in enumerate(("setReal + doStep", "getReal"))}
    return rows[:done.value], times


def simulate(system: System, stop_time: float, step: float, record: Sequence[str] = (),
             record_interval: float | None = None, progress: bool | str = False,
             timing: bool = False, time_arithmetic: str = "product") -> SimulationResult:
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
        Show a progress bar (tqdm, while the ``cvt_fmu`` logger is at INFO, as the command line sets it), labelled
        with the text if one is given.
    timing : bool
        Measure the wall time of each component's FMI calls (``SimulationResult.timing``).
    time_arithmetic : str
        How the communication time is computed: ``product`` (t = k step, exact at every multiple of the step; the
        default) or ``sum`` (t += step, as Ecos and OMSimulator keep it: the results must not depend on it).

    Returns
    -------
    SimulationResult
    """
    system.check()
    if time_arithmetic not in ("product", "sum"):
        raise ValueError(f"time_arithmetic = {time_arithmetic!r} is not one of 'product', 'sum'")
    layout = _Layout.of(system, record)
    n_steps = int(round(stop_time / step))
    every = max(1, int(round((record_interval or step) / step)))
    instances: dict[str, _Instance] = {}
    try:
        for name, comp in system.components.items():
            instances[name] = _Instance(name, comp)
        for key in record:
            c, v = key.split(".", 1)
            instances[c].vr(v)
        _initialise(instances, system, layout)
        rows, spent = _run(instances, layout, n_steps, every, step, progress, timing, time_arithmetic == "sum")
        return layout.result(rows, every, step, spent)
    finally:
        for inst in instances.values():
            inst.release()
