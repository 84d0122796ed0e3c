"""The FMUs of the powertrain: each component (a plain class of vehicle/) as a Python-runtime FMU and the CVT
(native by default), built by the one FMU builder (cvt_fmu.fmi.build) and kept in a cache keyed on the content of
the code and of the data they carry."""

from __future__ import annotations

import dataclasses
import hashlib
import html
import json
import logging
import os
import sys
from pathlib import Path

from cvt_fmu import csources
from cvt_fmu.cache import cache_dir
from cvt_fmu.fmi.build import FmuSpec, build_fmu
from cvt_fmu.fmu import cvt_fmu_spec
from cvt_fmu.schema import Interface

from .chassis import Chassis
from .clutch import Clutch
from .controller import RatioController
from .driver import Driver
from .engine import ENGINE_MAP_FILES, Engine
from .transmission import Transmission

__all__ = ["COMPONENTS", "component_spec", "fmu_path", "code_hash"]

# kind -> (class, model identifier)
COMPONENTS = {
    "engine": (Engine, "CvtfmuEngine"),
    "clutch": (Clutch, "CvtfmuClutch"),
    "chassis": (Chassis, "CvtfmuChassis"),
    "driver": (Driver, "CvtfmuDriver"),
    "controller": (RatioController, "CvtfmuRatioController"),
    "transmission": (Transmission, "CvtfmuTransmission"),
}
log = logging.getLogger("cvt_fmu")
_HOST = ("<p>A Python 3.11 interpreter with numpy: the host's, when it runs in Python (FMPy, libcosimpy), or the one "
         "the FMU was built with, which its binary loads when the host has none (a C host; $CVT_FMU_LIBPYTHON "
         "overrides the path). Linux x86-64. Everything else is in resources/.</p>")


def component_spec(kind: str, engine_map: tuple = (), cycles: tuple = (), values: dict | None = None,
                   about: str = "") -> FmuSpec:
    """The FMU of a powertrain component; ``engine_map`` (BSFC and full-load CSV) for the engine and the controller,
    ``cycles`` (CSV files) for the driver; ``values``: parameter start values it carries (checked against their
    ranges), ``about``: HTML its documentation page adds."""
    if kind not in COMPONENTS:
        raise ValueError(f"component = {kind!r} is not one of {', '.join(COMPONENTS)}")
    cls, identifier = COMPONENTS[kind]
    interface = cls.interface
    if values:
        interface.resolve(values)  # names and ranges
        interface = Interface(parameters=tuple(dataclasses.replace(v, start=values.get(v.name, v.start))
                                               for v in interface.parameters),
                              inputs=interface.inputs, outputs=interface.outputs)
    resources = {}
    if kind in ("engine", "controller"):
        resources.update({f"engine_map/{name}": Path(f) for name, f in zip(ENGINE_MAP_FILES, engine_map)})
    if kind == "driver":
        resources.update({f"cycles/{Path(f).name}": Path(f) for f in cycles})
    about = about + f"<pre>{html.escape(sys.modules[cls.__module__].__doc__ or '')}</pre>"
    return FmuSpec(model_name=f"cvt-fmu {kind}", model_identifier=identifier, description=cls.description,
                   interface=interface, runtime="python",
                   config={"py.factory": f"{cls.__module__}:{cls.__name__}.from_fmu"}, resources=resources,
                   packages=("cvt_fmu", "vehicle"), documentation={"about": about, "host": _HOST})


def code_hash() -> str:
    """Hash of everything an FMU is built from in this project: Python, C and templates."""
    root = csources.ROOT.parent
    h = hashlib.sha256()
    for pattern in ("cvt_fmu/**/*.py", "cvt_fmu/**/*.c", "cvt_fmu/**/*.h", "cvt_fmu/fmi/templates/*", "vehicle/*.py"):
        for f in sorted(root.glob(pattern)):
            h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


def fmu_path(kind: str, **design) -> Path:
    """The built FMU in the cache, built if missing: a component kind (``engine_map``, ``cycles`` as for
    :func:`component_spec`) or 'cvt' (``variator``, ``values``, ``runtime`` as for
    :func:`cvt_fmu.fmu.cvt_fmu_spec`)."""
    data = {k: [Path(f).read_bytes().hex() if isinstance(f, (str, Path)) and Path(f).is_file() else f
                for f in v] if isinstance(v, (list, tuple)) else v for k, v in design.items()}
    key = hashlib.sha256(json.dumps([kind, code_hash(), data], sort_keys=True, default=str).encode()).hexdigest()[:16]
    path = cache_dir() / "fmus" / f"{kind}-{key}.fmu"
    if not path.exists():
        log.info("building the %s FMU (cached in %s)", kind, path.parent)
        tmp = path.with_name(f"{path.stem}.{os.getpid()}.fmu")
        spec = cvt_fmu_spec(design["variator"], design.get("values"), design.get("runtime", "native")) \
            if kind == "cvt" else component_spec(kind, **design)
        build_fmu(spec, tmp)
        os.replace(tmp, path)
    return path
