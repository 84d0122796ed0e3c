"""Benchmark of the physics core: contact integrals, steady-state operating points, efficiency maps.

Run: python benchmarks/bench_steady.py [--repeat N]. Prints medians over N runs.
"""

import argparse
import math
import os
import statistics
import time

import numpy as np

from cvt_fmu import Quadrature, Solid, TractionFluid, efficiency_map, hertz_contact, make_variator, steady_state
from cvt_fmu.traction import contact_traction

RPM = math.pi / 30


def median_time(fn, repeat, number=1):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        for _ in range(number):
            fn()
        times.append((time.perf_counter() - t) / number)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    print(f"cvt-fmu physics benchmark, {os.cpu_count()} CPUs, medians of {args.repeat} runs")

    fluid = TractionFluid()
    hc = hertz_contact(36.1, 6.25, 13985.0, Solid().reduced_modulus_Pa)  # HT input contact, R = 24
    q = Quadrature()
    single = median_time(lambda: contact_traction(hc, 2.75e-7, fluid, 0.05, 45.3, q), args.repeat, 200)
    creeps = np.linspace(-0.1, 0.1, 1000)
    batch = median_time(lambda: contact_traction(hc, 2.75e-7, fluid, creeps, 45.3, q), args.repeat, 2)
    print(f"contact traction + spin moment ({2 * q.n_transverse * q.n_rolling} nodes): "
          f"single {single * 1e6:.1f} us; batch of 1000 {batch * 1e3:.1f} ms = {batch * 1e3:.2f} us per contact")

    w = 2000 * RPM
    for name, fn, torques in (("half-toroidal", None, (50.0, 150.0, 230.0)), ("full-toroidal", None, (50.0, 200.0, 380.0)),
                              ("planetary", 1500.0, (5.0, 20.0, 50.0))):
        v = make_variator(name)
        fn = fn or v.normal_force_from_load_parameter(24.0)
        cases = [(r, t) for r in (0.6, 1.0, 1.7) for t in torques]
        per_point = []
        for r, t in cases:
            try:
                solve = lambda v=v, fn=fn, r=r, t=t: steady_state(v, w, fn, ideal_ratio=r, input_torque_Nm=t)
                per_point.append(median_time(solve, args.repeat))
            except ValueError:
                pass  # beyond capacity at this ratio
        print(f"steady-state operating point, {name:13s}: median {statistics.median(per_point) * 1e3:.2f} ms, "
              f"max {max(per_point) * 1e3:.2f} ms over {len(per_point)} points")

    v = make_variator("half-toroidal")
    fn = v.normal_force_from_load_parameter(24.0)
    ratios, torques, speeds = np.geomspace(0.5, 2.0, 20), np.linspace(8.0, 240.0, 30), np.array([1000, 2000, 4000]) * RPM
    t_map = median_time(lambda: efficiency_map(v, ratios, torques, speeds, [fn]), max(3, args.repeat // 2))
    print(f"efficiency map 20 ratios x 30 torques x 3 speeds (half-toroidal, {os.cpu_count()} processes): {t_map:.2f} s")


if __name__ == "__main__":
    main()
