"""The CVT FMUs, native and Python-runtime: complete modelDescription, FMPy and libcosimpy runs, the two runtimes
alike, parameters, state (also into a fresh instance), instances, and what a host may get wrong."""

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from cvt_fmu.fmu import build_cvt_fmu
from cvt_fmu.interface import cvt_interface

from conftest import VARIATORS
from fmu_host import Host

W = 2000 * math.pi / 30


@pytest.mark.parametrize("name", VARIATORS)
@pytest.mark.parametrize("runtime", ("native", "python"))
def test_model_description_is_complete_and_valid(fmus, name, runtime):
    path = fmus[(name, runtime)]
    assert validate_fmu(path) == []
    md = read_model_description(path)
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert float(md.defaultExperiment.stepSize) == 0.01
    units = {u.name for u in md.unitDefinitions}
    interface = cvt_interface(name)
    declared = {v.name: v for v in interface.variables}
    assert [v.name for v in md.modelVariables] == [v.name for v in interface.variables]  # one schema
    for v in md.modelVariables:
        assert v.description and v.description.startswith(declared[v.name].description), v.name
        if v.type == "Real":
            assert v.unit in units and v.unit == declared[v.name].unit, v.name
        if declared[v.name].causality == "parameter":
            structural = declared[v.name].structural
            constant = runtime == "native" and structural
            assert (v.causality, v.variability) == (("local", "constant") if constant else ("parameter", "fixed"))
            assert v.start is not None, v.name
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert len(root.find("ModelStructure/InitialUnknowns")) == len(outputs) == len(interface.outputs)
    with zipfile.ZipFile(path) as z:
        html = z.read("documentation/index.html").decode()
        files = z.namelist()
    assert all(v.name in html for v in interface.variables)
    if runtime == "native":
        assert "no Python" in html or "needs only the C library" in html
        sources = [f.get("name") for f in root.find("CoSimulation/SourceFiles")]
        assert sources and all(f"sources/{s}" in files for s in sources)
        assert not any("/_cvtfmu" in f for f in files)  # no Python inside
    else:
        assert "numpy" in html


def run_both(fmus, name, schedule, start):
    """The two runtimes through the same schedule of (seconds, inputs); returns their recorded outputs."""
    out = {}
    names = ["input_speed_rad_s", "output_torque_Nm", "efficiency", "tilt_angle_rad", "energy_slip_J",
             "energy_balance_residual_J", "actual_ratio"]
    for runtime in ("native", "python"):
        host = Host(fmus[(name, runtime)], name=runtime, start=start)
        rows = []
        for seconds, inputs in schedule:
            for key, value in inputs.items():
                host.set(key, value)
            for _ in range(int(round(seconds / 0.01))):
                host.step(0.01)
                rows.append(host.get(*names))
        out[runtime] = np.array(rows)
    return out


@pytest.mark.parametrize("name", ["planetary", "half-toroidal"])
def test_native_equals_the_python_runtime(fmus, name):
    # a torque step, a ratio ramp, reverse power flow, from rest
    schedule = [(0.5, {"input_torque_Nm": 0.0, "load_speed_rad_s": 0.0}),
                (0.5, {"input_torque_Nm": 20.0 if name == "planetary" else 100.0}),
                *[(0.05, {"ratio_command": 1.0 + 0.05 * k, "load_speed_rad_s": 5.0 * k}) for k in range(10)],
                (0.5, {"input_torque_Nm": -10.0 if name == "planetary" else -50.0}), (0.5, {"ratio_command": 0.8})]
    r = run_both(fmus, name, schedule, {"initial_input_speed_rad_s": 0.0})
    scale = np.maximum(np.abs(r["python"]).max(axis=0), 1e-9)
    assert np.max(np.abs(r["native"] - r["python"]) / scale) < 1e-9
    assert np.ptp(r["native"][:, 3]) > 0.05  # the ratio moved


def test_outputs_left_until_read_equal_the_ones_read_at_every_step(fmus):
    # the native FMU leaves its costly outputs (the safety factor's peak scan, the film temperatures) until a host
    # reads them: read late, after a rejected step and after a saved and restored state, they are what the Python
    # runtime (the same kernel, every output at every step) gives
    from cvt_fmu.kernel import load_kernel

    deferred = load_kernel().layout["deferred"]
    start = {"initial_input_speed_rad_s": 200.0}
    every = Host(fmus[("half-toroidal", "python")], name="every", start=start)
    late = Host(fmus[("half-toroidal", "native")], name="late", start=start)
    names = [v.name for v in every.md.modelVariables if v.causality == "output"]
    assert "traction_safety_factor" in deferred and set(deferred) < set(names)
    pick = [names.index(n) for n in deferred]
    seen, saved = [], None
    for k in range(161):
        inputs = {"input_torque_Nm": 40.0 + 0.5 * k, "load_speed_rad_s": 200.0, "ratio_command": 1.0 + 0.002 * k}
        for host in (every, late):
            for key, value in inputs.items():
                host.set(key, value)
            host.step(0.01)
        seen.append(every.get(*names))
        late.get("input_speed_rad_s", "output_torque_Nm")  # the coupling outputs only
        if k == 60:
            saved = late.fmu.getFMUstate()
        if k % 40 == 39:
            assert late.get(*deferred) == [seen[-1][i] for i in pick]
    assert len({row[names.index("traction_safety_factor")] for row in seen}) > 100  # it moved
    # the last step's deferred outputs not read yet: a step whose substeps run and are then rejected leaves them
    late.set("input_torque_Nm", 1e5)  # the speeds run away within the step: rejected, the state kept
    with pytest.raises(FMICallException):
        late.fmu.doStep(late.t, 1.0)
    assert late.get(*names) == seen[-1]
    late.fmu.setFMUstate(saved)
    assert late.get(*deferred) == [seen[60][i] for i in pick]


def test_fmpy_simulation_settles_like_the_python_model(fmus):
    from cvt_fmu.dynamics import DynamicCVT
    from cvt_fmu.variators import PlanetaryVariator

    r = simulate_fmu(fmus[("planetary", "native")], stop_time=3.0, output_interval=0.01,
                     start_values={"initial_input_speed_rad_s": W, "input_torque_Nm": 20.0, "load_speed_rad_s": W},
                     output=["input_speed_rad_s", "efficiency", "energy_balance_residual_J", "energy_input_J"])
    model = DynamicCVT(PlanetaryVariator())
    model.reset(W, 1.0)
    for _ in range(300):
        model.step(0.01, {"input_torque_Nm": 20.0, "load_speed_rad_s": W})
    assert r["input_speed_rad_s"][-1] == pytest.approx(model.output("input_speed_rad_s"), rel=1e-12)
    assert r["efficiency"][-1] == pytest.approx(model.output("efficiency"), rel=1e-12)
    assert abs(r["energy_balance_residual_J"][-1]) < 1e-6 * r["energy_input_J"][-1]


def test_start_values_change_the_behaviour(fmus, tmp_path, monkeypatch):
    start = {"initial_input_speed_rad_s": W, "input_torque_Nm": 15.0, "load_speed_rad_s": W}
    base = Host(fmus[("planetary", "native")], start=start)
    stiff = Host(fmus[("planetary", "native")], name="stiff", start={**start, "shaft_stiffness_Nm_per_rad": 20000.0,
                                                                     "max_internal_step_s": 5e-4})
    base.step(0.01, 10)
    stiff.step(0.01, 10)
    assert base.get("energy_elastic_J")[0] > 2.0 * stiff.get("energy_elastic_J")[0]  # E = T^2 / (2 k)
    # a design change: a native FMU is built for it; the Python-runtime FMU computes its tables (and says so)
    other = build_cvt_fmu(tmp_path / "other.fmu", "planetary", {"normal_force_N": 2500.0, "n_balls": 3})
    changed = Host(str(other), name="other", start=start)
    changed.step(0.01, 10)
    (p0,), (p1,) = base.get("max_pressure_Pa"), changed.get("max_pressure_Pa")
    assert p1 / p0 == pytest.approx((2500.0 / 1500.0) ** (1 / 3), rel=1e-6)  # Hertz: p_max ~ F_N^(1/3)
    (c0,), (c1,) = base.get("clamping_force_N"), changed.get("clamping_force_N")
    assert c1 / c0 == pytest.approx(3 * 2500.0 / (4 * 1500.0))  # n F_N sin(theta0)
    monkeypatch.setenv("CVT_FMU_CACHE", str(tmp_path / "cache"))  # tables of this design are nowhere yet
    py = Host(fmus[("planetary", "python")], name="py", start={**start, "normal_force_N": 2600.0, "n_balls": 3})
    py.step(0.01, 10)
    assert py.get("max_pressure_Pa")[0] / p0 == pytest.approx((2600.0 / 1500.0) ** (1 / 3), rel=1e-6)
    assert any("contact tables were computed at initialisation in" in m for m in py.log("logStatusWarning"))


@pytest.mark.parametrize("runtime", ("native", "python"))
def test_state_rollback_serialisation_and_a_fresh_instance(fmus, runtime):
    path = fmus[("half-toroidal", runtime)]
    host = Host(path, start={"initial_input_speed_rad_s": W, "load_speed_rad_s": W})
    host.set("input_torque_Nm", 150.0)
    host.step(0.01, 20)
    names = ["input_speed_rad_s", "output_torque_Nm", "efficiency", "energy_slip_J", "tilt_angle_rad"]
    state = host.fmu.getFMUstate()
    blob = host.fmu.serializeFMUstate(state)
    host.set("ratio_command", 1.5)
    host.step(0.005, 30)
    first = host.get(*names)
    host.fmu.setFMUstate(state)  # the state includes the inputs: the master sets its new inputs again
    assert host.get("ratio_command") == [1.0]
    host.set("ratio_command", 1.5)
    host.step(0.005, 30)
    assert host.get(*names) == first
    host.fmu.setFMUstate(host.fmu.deSerializeFMUstate(blob))
    host.set("ratio_command", 1.5)
    host.step(0.005, 30)
    assert host.get(*names) == first
    # FMI 2.0 allows restoring a serialized state into a freshly instantiated FMU
    fresh = Host(path, name="fresh", initialize=False)
    fresh.fmu.setFMUstate(fresh.fmu.deSerializeFMUstate(blob))
    fresh.t = host.t - 30 * 0.005
    fresh.set("ratio_command", 1.5)
    fresh.step(0.005, 30)
    assert fresh.get(*names) == first


def test_a_bad_state_blob_is_an_error_not_a_crash(fmus):
    host = Host(fmus[("planetary", "native")], start={"initial_input_speed_rad_s": W})
    blob = bytearray(host.fmu.serializeFMUstate(host.fmu.getFMUstate()))
    for broken in (blob[:10], blob[:-1], bytes(len(blob)), blob[:40] + b"\xff" + blob[41:]):
        with pytest.raises(FMICallException):
            host.fmu.deSerializeFMUstate(bytes(broken))
    other = Host(fmus[("full-toroidal", "native")], name="other", start={})
    with pytest.raises(FMICallException):
        other.fmu.deSerializeFMUstate(bytes(blob))
    assert any("another FMU" in m for m in other.errors())
    host.step(0.01, 3)  # both carry on
    other.step(0.01, 3)


@pytest.mark.parametrize("runtime", ("native", "python"))
def test_instances_are_independent(fmus, runtime):
    path = fmus[("full-toroidal", runtime)]
    start = {"initial_input_speed_rad_s": W, "load_speed_rad_s": W}
    a, b = Host(path, name="a", start=start), Host(path, name="b", start=start)
    a.set("input_torque_Nm", 100.0)
    b.set("input_torque_Nm", -50.0)
    for _ in range(50):
        a.step(0.01)
        b.step(0.01)
    solo = Host(path, name="solo", start=start)
    solo.set("input_torque_Nm", 100.0)
    solo.step(0.01, 50)
    assert a.get("input_speed_rad_s", "efficiency") == solo.get("input_speed_rad_s", "efficiency")
    assert b.get("output_torque_Nm")[0] < 0.0 < a.get("output_torque_Nm")[0]


def test_variable_communication_steps(fmus):
    host = Host(fmus[("planetary", "native")], start={"initial_input_speed_rad_s": W, "load_speed_rad_s": W})
    host.set("input_torque_Nm", 25.0)
    rng = np.random.default_rng(2)
    while host.t < 2.0:
        host.step(float(rng.uniform(1e-4, 2e-2)))
    (res, e_in), = [host.get("energy_balance_residual_J", "energy_input_J")]
    assert abs(res) < 1e-6 * e_in


@pytest.mark.parametrize("runtime", ("native", "python"))
@pytest.mark.parametrize("bad", [math.nan, math.inf, 1e30])
def test_bad_input_is_refused_with_its_range_and_the_host_survives(fmus, runtime, bad):
    host = Host(fmus[("planetary", runtime)], start={"initial_input_speed_rad_s": W, "load_speed_rad_s": W})
    host.step(0.01, 5)
    with pytest.raises(FMICallException):
        host.set("input_torque_Nm", bad)
    assert "input_torque_Nm" in host.errors()[-1] and "allowed range [-100000, 100000]" in host.errors()[-1]
    assert host.get("input_torque_Nm") == [0.0]  # not changed
    host.set("input_torque_Nm", 10.0)  # the instance carries on with good input
    host.step(0.01, 5)
    assert math.isfinite(host.get("input_speed_rad_s")[0])


def test_structural_parameters_are_fixed_in_the_native_fmu(fmus):
    host = Host(fmus[("planetary", "native")], initialize=False)
    with pytest.raises(FMICallException):
        host.set("n_balls", 3)
    assert "n_balls" in host.errors()[-1] and "fixed when the FMU was built" in host.errors()[-1]
    with pytest.raises(FMICallException):
        host.set("normal_force_N", 2500.0)
    host.set("shaft_stiffness_Nm_per_rad", 8000.0)  # not structural: settable


def test_impossible_parameters_and_external_clamping(fmus, tmp_path):
    py = Host(fmus[("planetary", "python")], initialize=False)
    with pytest.raises(FMICallException):
        py.set("n_balls", 99)
    assert "n_balls = 99 is outside the allowed range [2, 64]" in py.errors()[-1]
    py.set("n_balls", 9)  # within the declared range, but more balls than fit around the sun
    py.fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        py.fmu.exitInitializationMode()
    assert "n_balls = 9 is outside the allowed range [2, 4]" in py.errors()[-1]
    with pytest.raises(FMICallException):
        py.fmu.doStep(0.0, 0.01)
    assert "was not initialised" in py.errors()[-1]
    ext_fmu = build_cvt_fmu(tmp_path / "ext.fmu", "planetary", {"clamping_mode": 2, "normal_force_min_N": 500.0,
                                                                "normal_force_max_N": 4000.0})
    ext = Host(str(ext_fmu), name="ext", start={"initial_input_speed_rad_s": W, "load_speed_rad_s": W,
                                                "normal_force_command_N": 2000.0})
    ext.step(0.01, 3)
    ext.set("normal_force_command_N", 0.0)
    with pytest.raises(FMICallException):  # fmi2Discard: the step is rejected, the state kept
        ext.step(0.01)
    assert any("must be positive" in m for m in ext.log("logStatusDiscard"))
    ext.set("normal_force_command_N", 2000.0)  # (beyond the tables: tests/test_hostile.py)
    ext.step(0.01)


def test_libcosimpy_runs_the_fmu_like_fmpy(fmus):
    pytest.importorskip("libcosimpy")  # installed by the test extra
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    path = fmus[("planetary", "native")]
    ex = CosimExecution.from_step_size(step_size=int(0.01 * 1e9))
    idx = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=path, instance_name="cvt"))
    ref = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
    for name, value in (("initial_input_speed_rad_s", W), ("input_torque_Nm", 20.0), ("load_speed_rad_s", W)):
        ex.real_initial_value(idx, ref[name], value)
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    ex.simulate_until(target_time=int(2e9))
    speed, eff = obs.last_real_values(idx, [ref["input_speed_rad_s"], ref["efficiency"]])
    r = simulate_fmu(path, stop_time=2.0, output_interval=0.01,
                     start_values={"initial_input_speed_rad_s": W, "input_torque_Nm": 20.0, "load_speed_rad_s": W},
                     output=["input_speed_rad_s", "efficiency"])
    assert speed == pytest.approx(r["input_speed_rad_s"][-1], rel=1e-9)
    assert eff == pytest.approx(r["efficiency"][-1], rel=1e-9)


@pytest.mark.parametrize("runtime", ("native", "python"))
def test_fmu_runs_without_the_project_installed(fmus, runtime):
    # the FMU carries what it needs: a host that cannot import cvt_fmu (nor, for the native FMU, numpy) runs it
    blocked = ("cvt_fmu", "vehicle") + (("numpy", "scipy") if runtime == "native" else ())
    code = f"""
import sys, importlib.abc
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name.split(".")[0] in {blocked!r}:
            raise ImportError("blocked: " + name)
sys.meta_path.insert(0, Block())
from fmpy import simulate_fmu
r = simulate_fmu({fmus[('half-toroidal', runtime)]!r}, stop_time=0.5, output_interval=0.01,
                 start_values={{"initial_input_speed_rad_s": 200.0, "load_speed_rad_s": 200.0, "input_torque_Nm": 80.0}},
                 output=["efficiency"])
assert not any(m.split(".")[0] in ("cvt_fmu", "vehicle") for m in sys.modules)
print(float(r["efficiency"][-1]))
"""
    if runtime == "native":  # FMPy itself imports numpy: block it only after FMPy is loaded
        code = code.replace("sys.meta_path.insert(0, Block())\nfrom fmpy import simulate_fmu",
                            "from fmpy import simulate_fmu\nsys.meta_path.insert(0, Block())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert 0.5 < float(out.stdout.split()[-1]) < 1.0
