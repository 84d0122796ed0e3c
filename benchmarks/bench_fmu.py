"""Benchmark of the CVT FMU alone (native and Python runtime), constant inputs over 1800 s simulated.

Run: python benchmarks/bench_fmu.py [--variator planetary] [--repeat 3]. For each runtime prints, for communication
steps of 10 ms and 1 ms, the wall time of a lean FMPy master (FMU2Slave, the FMI functions called directly) and the
microseconds per step (medians of the runs), then the same 10 ms run through fmpy.simulate_fmu; for the native FMU
also the C host of the tests (tests/host/fmi_host.c: no Python in the process; its run includes a state save and
two reruns of the second half, so it makes twice the steps). The FMUs are built first (not timed).
"""

import argparse
import ctypes
import statistics
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave

from cvt_fmu import csources
from cvt_fmu.fmu import build_cvt_fmu

HOST = Path(__file__).resolve().parent.parent / "tests" / "host" / "fmi_host.c"

W = 209.44
DRIVE = {"planetary": 20.0, "half-toroidal": 120.0, "full-toroidal": 120.0}


def lean_run(path, md, unzipped, dt, stop, torque, every_output=False):
    """Wall time, steps and the last input speed of a lean FMPy master: inputs, step and the coupling outputs at every
    step (``every_output``: every output, as a host that records them all at every step)."""
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.setReal([vr["initial_input_speed_rad_s"]], [W])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    inputs = [vr["input_torque_Nm"], vr["load_speed_rad_s"]]
    outputs = [vr["input_speed_rad_s"], vr["output_torque_Nm"]]
    if every_output:
        outputs += [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"
                    and v.valueReference not in outputs]
    set_real, do_step, get_real = fmu.fmi2SetReal, fmu.fmi2DoStep, fmu.fmi2GetReal
    vri = (ctypes.c_uint * 2)(*inputs)
    vro = (ctypes.c_uint * len(outputs))(*outputs)
    values = (ctypes.c_double * 2)(torque, W)
    out = (ctypes.c_double * len(outputs))()
    n = int(round(stop / dt))
    c = fmu.component
    t0 = time.perf_counter()
    for k in range(n):  # a co-simulation step of the master: inputs, step, coupling outputs
        set_real(c, vri, 2, values)
        do_step(c, k * dt, dt, 1)
        get_real(c, vro, len(outputs), out)
    wall = time.perf_counter() - t0
    fmu.terminate()
    fmu.freeInstance()
    return wall, n, out[0]


def c_host_run(path, md, tmp, stop, repeat):
    """Median wall time per step [s] of the C host's run mode (no Python in the process)."""
    host = Path(tmp) / "fmi_host"
    subprocess.run(["cc", "-std=c99", "-O2", "-D_POSIX_C_SOURCE=200809L", f"-I{csources.fmi_headers()}", "-o",
                    str(host), str(HOST), "-ldl", "-lm"], check=True)
    folder = Path(tmp) / "unzipped"
    zipfile.ZipFile(path).extractall(folder)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    types = "".join(v.type[0] for v in md.modelVariables)
    causes = "".join({"parameter": "p", "input": "i", "output": "o", "local": "l"}[v.causality]
                     for v in md.modelVariables)
    names = ("input_torque_Nm", "load_speed_rad_s", "ratio_command", "input_speed_rad_s", "energy_balance_residual_J",
             "energy_input_J")
    cmd = [str(host), "run", str(folder), md.coSimulation.modelIdentifier, md.guid, types, causes,
           *(str(vr[n]) for n in names), str(stop)]
    return statistics.median(float(subprocess.run(cmd, check=True, capture_output=True, text=True, env={})
                                   .stdout.split()[2]) for _ in range(repeat))


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--variator", default="planetary", choices=tuple(DRIVE))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--stop-time", type=float, default=1800.0)
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="a CVT parameter")
    args = parser.parse_args()
    from cvt_fmu.cli import parse_settings

    values = parse_settings(args.set)
    with tempfile.TemporaryDirectory() as tmp:
        for runtime in ("native", "python"):
            path = str(build_cvt_fmu(Path(tmp) / f"cvt-{runtime}.fmu", args.variator, values, runtime))
            md = read_model_description(path)
            unzipped = extract(path)
            print(f"CVT FMU ({args.variator}, {runtime}{', ' + ', '.join(args.set) if args.set else ''}), constant "
                  f"inputs, {args.stop_time:g} s simulated, medians of {args.repeat} runs")
            for dt in (0.01, 0.001):
                runs = [lean_run(path, md, unzipped, dt, args.stop_time, DRIVE[args.variator])
                        for _ in range(args.repeat)]
                wall = statistics.median(r[0] for r in runs)
                n = runs[0][1]
                print(f"  step {dt * 1e3:g} ms: {n} steps, wall {wall:.2f} s, {wall / n * 1e6:.1f} us per step "
                      f"(lean FMU2Slave master; input speed {runs[0][2]:.2f} rad/s)")
            t0 = time.perf_counter()
            simulate_fmu(path, stop_time=args.stop_time, output_interval=0.01,
                         start_values={"initial_input_speed_rad_s": W, "input_torque_Nm": DRIVE[args.variator],
                                       "load_speed_rad_s": W}, output=["input_speed_rad_s", "output_torque_Nm"])
            wall = time.perf_counter() - t0
            n = int(args.stop_time / 0.01)
            print(f"  step 10 ms through fmpy.simulate_fmu (recording 2 outputs): wall {wall:.2f} s, "
                  f"{wall / n * 1e6:.1f} us per step")
            if runtime == "native":
                per_step = c_host_run(path, md, tmp, args.stop_time, args.repeat)
                print(f"  step 10 ms in the C host: {per_step * 1e6:.2f} us per step, "
                      f"{per_step * args.stop_time / 0.01:.2f} s for {args.stop_time:g} s")


if __name__ == "__main__":
    main()
