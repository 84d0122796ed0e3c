"""Benchmark of the warm-up (issue 15): the cold start against the hot default and the isothermal law, same run.

Run: python benchmarks/bench_warm_up.py [--repeat 5] [--skip-cycle] [--reference-fmu PATH]. Prints, as medians of the
repeats, alternated so that every variant sees the same machine:

* the native CVT FMU per 10 ms step of the midsize car's CVT (600 s simulated at 120 N m, a lean FMPy master that
  reads the coupling outputs at every step, the same reading every output, and the C host of the tests), for the
  cold start (warm_up = 1, 23 degC soak: the thermal nodes and the temperature axis), the hot default (held at 90
  degC) and the same car under the papers' isothermal law; with ``--reference-fmu``, also an FMU of that car built by
  another version (an earlier kernel against today's), and each FMU's time over the reference's per round (the
  median and quartiles of the rounds' ratios: the machine's load moves whole rounds);
* the WLTC 3b co-simulation of the CVT car, cold and hot (FMUs built and tables cached beforehand);
* the quasi-static WLTC 3b, cold and hot, beside FASTSim's 2012 Ford Fusion on UDDS in the same process.
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_fmu import c_host_run, lean_run  # noqa: E402

from cvt_fmu.fmu import build_cvt_fmu  # noqa: E402
from vehicle import quasi_static  # noqa: E402
from vehicle.design.resolved import resolve  # noqa: E402
from vehicle.design.scenario import load_scenario  # noqa: E402
from vehicle.studies.cycle import run_variant  # noqa: E402

SCENARIOS = {"cold start": ("midsize_wltc3b_cold", {}), "hot": ("midsize_wltc3b", {}),
             "isothermal, hot": ("midsize_wltc3b", {"cvt.traction_model": "isothermal"})}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--skip-cycle", action="store_true", help="no co-simulation of WLTC 3b")
    parser.add_argument("--reference-fmu", type=Path, help="an FMU of the same CVT built by another version")
    args = parser.parse_args()
    designs = {label: resolve(load_scenario(name, overrides)) for label, (name, overrides) in SCENARIOS.items()}
    print(f"the warm-up's cost, medians of {args.repeat} alternated runs")
    with tempfile.TemporaryDirectory() as tmp:
        fmus = {}
        for label, d in designs.items():
            path = str(build_cvt_fmu(Path(tmp) / f"cvt-{len(fmus)}.fmu", d.cvt.variator_name,
                                     {k: v for k, v in d.cvt.values.items() if k not in ("variator", "runtime")}))
            fmus[label] = (path, read_model_description(path), extract(path))
        if args.reference_fmu is not None:
            path = str(args.reference_fmu)
            fmus["reference"] = (path, read_model_description(path), extract(path))
        lean = {(label, every): [] for label in fmus for every in (False, True)}
        for _ in range(args.repeat):
            for (label, every), times in lean.items():
                path, md, unzipped = fmus[label]
                wall, n, _ = lean_run(path, md, unzipped, 0.01, 600.0, 120.0, every)
                times.append(wall / n)
        host = {label: [] for label in fmus}
        for _ in range(args.repeat):
            for label, (path, md, _) in fmus.items():
                host[label].append(c_host_run(path, md, tmp, 600.0, 1))
        for label in fmus:
            print(f"  native CVT FMU, {label:16s}: {statistics.median(lean[label, False]) * 1e6:.2f} us per step through "
                  f"FMPy ({statistics.median(lean[label, True]) * 1e6:.2f} reading every output), "
                  f"{statistics.median(host[label]) * 1e6:.2f} us in a C host" + _against(label, lean, host))
    if not args.skip_cycle:
        runs = {label: [] for label in ("cold start", "hot")}
        for label in runs:
            run_variant(designs[label], "cvt")  # FMUs built, tables cached
        for _ in range(max(1, args.repeat // 2)):
            for label in runs:
                t0 = time.perf_counter()
                run_variant(designs[label], "cvt")
                runs[label].append(time.perf_counter() - t0)
        print("  WLTC 3b co-simulation of the CVT car: " + ", ".join(
            f"{label} {statistics.median(t):.2f} s" for label, t in runs.items()) + f" (medians of {len(runs['hot'])})")
    try:
        import fastsim as fs

        veh, cyc = fs.Vehicle.from_resource("2012_Ford_Fusion.yaml"), fs.Cycle.from_resource("udds.csv")
        fastsim = lambda: fs.SimDrive(veh, cyc).run()  # noqa: E731
    except ImportError:
        fastsim = None
    qs = {label: [] for label in ("cold start", "hot")}
    fsim = []
    for label in qs:
        quasi_static(designs[label])  # the maps into the cache and this process
    for _ in range(args.repeat):
        for label in qs:
            t0 = time.perf_counter()
            quasi_static(designs[label])
            qs[label].append(time.perf_counter() - t0)
        if fastsim is not None:
            t0 = time.perf_counter()
            fastsim()
            fsim.append(time.perf_counter() - t0)
    line = "  quasi-static WLTC 3b: " + ", ".join(f"{label} {statistics.median(t) * 1e3:.1f} ms" for label, t in qs.items())
    line += (f"; FASTSim 2012 Ford Fusion on UDDS {statistics.median(fsim) * 1e3:.1f} ms" if fsim
             else "; FASTSim not installed")
    print(line)


def _against(label, lean, host):
    """The FMU's time over the reference FMU's, per round: median (quartiles)."""
    if label == "reference" or "reference" not in host:
        return ""

    def ratio(mine, theirs):
        r = [a / b for a, b in zip(mine, theirs)]
        q = statistics.quantiles(r, n=4) if len(r) > 1 else (r[0], r[0], r[0])
        return f"{statistics.median(r):.3f} ({q[0]:.2f}-{q[2]:.2f})"

    return (f"; over the reference, per round: {ratio(lean[label, False], lean['reference', False])} through FMPy, "
            f"{ratio(lean[label, True], lean['reference', True])} reading every output, "
            f"{ratio(host[label], host['reference'])} in a C host")


if __name__ == "__main__":
    main()
