"""FMI hosts for the tests: a minimal FMPy host that collects the log, and the C host of tests/host/fmi_host.c (no
Python in the process) with the arguments it takes for an extracted FMU."""

import ctypes
import shutil
import subprocess
import weakref
import zipfile
from pathlib import Path

from fmpy import extract as fmpy_extract
from fmpy import read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from cvt_fmu import csources

HOST_SOURCE = Path(__file__).parent / "host" / "fmi_host.c"
CAUSALITY = {"parameter": "p", "input": "i", "output": "o", "local": "l"}


class Host:
    """A minimal FMPy host around one instance, with the log messages collected. ``folder``: the FMU already
    extracted there (kept), else it is extracted for the host and removed with it. An instance the FMU refuses raises
    RuntimeError with its log."""

    def __init__(self, path, name="cvt", start=None, initialize=True, folder=None):
        self.md = read_model_description(path)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.var.items()}
        self.messages = []
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        libc = ctypes.CDLL(None)
        libc.calloc.restype = ctypes.c_void_p
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(lambda n, s: libc.calloc(n, s))
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(lambda p: libc.free(ctypes.c_void_p(p)))
        if folder is None:
            folder = fmpy_extract(path)
            weakref.finalize(self, shutil.rmtree, folder, True)  # the extraction goes with the host (33 GB had piled up)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(folder), instanceName=name,
                             modelIdentifier=self.md.coSimulation.modelIdentifier)
        try:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=True)
        except Exception:  # noqa: BLE001 - FMPy raises a bare Exception when fmi2Instantiate returns NULL
            raise RuntimeError("; ".join(m for _, _, m in self.messages) or "no log message") from None
        self.fmu.setupExperiment(startTime=0.0)
        for key, value in (start or {}).items():
            self.set(key, value)
        if initialize:
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()
        self.t = 0.0

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def set(self, name, value):
        kind = self.var[name].type
        setter = {"Real": self.fmu.setReal, "Integer": self.fmu.setInteger, "Boolean": self.fmu.setBoolean}[kind]
        setter([self.vr[name]], [value])

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, dt, n=1):
        for _ in range(n):
            self.fmu.doStep(self.t, dt)
            self.t += dt

    def log(self, category):
        """The messages logged in ``category`` ('logStatusWarning', 'logStatusDiscard', ...)."""
        return [m for s, c, m in self.messages if c == category]

    def errors(self):
        return self.log("logStatusError")


def compile_host(target, sanitize=False):
    """The C host, compiled with the project's compiler (the system's cc, else the package index's zig cc)."""
    flags = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"] if sanitize else ["-O1", "-g"]
    subprocess.run([*csources.find_compiler(), "-std=c99", "-D_POSIX_C_SOURCE=200809L", *flags, "-Wall",
                    f"-I{csources.fmi_headers()}", "-o", str(target), str(HOST_SOURCE), "-ldl", "-lm"], check=True,
                   capture_output=True, text=True)
    return target


def extract(fmu, folder):
    shutil.rmtree(folder, ignore_errors=True)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    types = "".join(v.type[0] for v in md.modelVariables)
    causes = "".join(CAUSALITY[v.causality] for v in md.modelVariables)
    return [str(folder), md.coSimulation.modelIdentifier, md.guid, types, causes], vr
