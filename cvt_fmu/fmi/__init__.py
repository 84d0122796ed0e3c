"""The one FMI layer of every cvt-fmu FMU: the C functions of FMI 2.0 co-simulation (c/fmi2.c) with a native
(c/backend_cvt.c) or a Python (c/backend_python.c, runtime.py) backend, and the builder (build.py) that writes an
FMU from a model's declared interface."""
