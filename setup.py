"""Build hook: compile the project's C binaries (the dynamics kernel and the FMI layers) into the package, so that
an installed cvt-fmu needs no C compiler. What is compiled, and how, is declared in cvt_fmu/csources.py."""

import importlib.util
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).parent


def _csources():
    spec = importlib.util.spec_from_file_location("_cvtfmu_csources", HERE / "cvt_fmu" / "csources.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


class BuildWithBinaries(build_py):
    """build_py, then the binaries into the built package (or into the source tree for an editable install)."""

    def run(self):
        super().run()
        sources = _csources()
        root = sources.ROOT if getattr(self, "editable_mode", False) else Path(self.build_lib) / "cvt_fmu"
        for name, spec in sources.BINARIES.items():
            if name == "fmi-python" and sys.platform != "linux":
                continue  # the Python-runtime FMUs are built for Linux only
            sources.compile_binary(name, root / sources.library_file(spec["library"]))


setup(cmdclass={"build_py": BuildWithBinaries})
