"""The native CVT FMU in any FMI 2.0 host: a C host without Python, valgrind and sanitizers (also on the fuzz mode of
tests/test_hostile.py), the sources compiled by FMPy, the cross-compiled binaries, the glibc it needs, and the
cross-check files."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from cvt_fmu import csources
from cvt_fmu.crosscheck import REFERENCE_OUTPUTS, TOLERANCES, write_cross_check
from cvt_fmu.fmi.build import zig_available
from cvt_fmu.fmu import build_cvt_fmu

from fmu_host import Host, compile_host, extract


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    out = tmp_path_factory.mktemp("native")
    return build_cvt_fmu(out / "ht.fmu", "half-toroidal"), out


def host_run(host, args, vr, seconds, prefix=(), env=None):
    cmd = [*prefix, str(host), "run", *args, *(str(vr[n]) for n in ("input_torque_Nm", "load_speed_rad_s",
                                                                    "ratio_command", "input_speed_rad_s",
                                                                    "energy_balance_residual_J", "energy_input_J")),
           str(seconds)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=env if env is not None else {})


def test_the_tables_are_stored_and_the_rest_deflated(native):
    """The contact tables shrink by about 10 % when deflated; every host would inflate them at each extraction."""
    from cvt_fmu.fmi.build import STORED_RESOURCE_BYTES

    with zipfile.ZipFile(native[0]) as z:
        members = z.infolist()
    tables = [m for m in members if m.filename.endswith(".cvtb") and m.file_size >= STORED_RESOURCE_BYTES]
    assert tables and all(m.compress_type == zipfile.ZIP_STORED for m in tables)
    small = [m for m in members if m.file_size < STORED_RESOURCE_BYTES and not m.is_dir()]
    assert small and all(m.compress_type == zipfile.ZIP_DEFLATED for m in small)


@pytest.mark.slow
def test_a_c_host_without_python_runs_saves_restores_and_frees(native, tmp_path):
    fmu, _ = native
    args, vr = extract(fmu, tmp_path / "x")
    r = host_run(compile_host(tmp_path / "host"), args, vr, 1800)  # an empty environment
    assert r.returncode == 0, r.stdout + r.stderr
    status, steps, per_step, speed, residual, energy = r.stdout.split()
    assert status == "ok" and int(steps) == 180_000
    assert 200.0 < float(speed) < 400.0 and abs(float(residual)) < 1e-9 * float(energy)


@pytest.mark.slow
def test_valgrind_finds_no_error_and_no_definite_leak(native, tmp_path):
    if shutil.which("valgrind") is None:
        pytest.skip("valgrind is not installed")
    fmu, _ = native
    args, vr = extract(fmu, tmp_path / "x")
    host = compile_host(tmp_path / "host")
    memcheck = ["valgrind", "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite", "-q"]
    r = host_run(host, args, vr, 20, prefix=memcheck)
    assert r.returncode == 0, r.stderr[-3000:]
    r = subprocess.run([*memcheck, str(host), "fuzz", *args], capture_output=True, text=True, timeout=1800, env={})
    assert r.returncode == 0 and r.stdout.startswith("ok"), r.stdout + r.stderr[-3000:]


@pytest.mark.slow
def test_address_and_undefined_behaviour_sanitizers(native, tmp_path):
    if shutil.which("cc") is None:
        pytest.skip("the sanitizers' runtimes come with the system's C compiler, which is not installed")
    fmu, _ = native
    args, vr = extract(fmu, tmp_path / "x")
    binary = Path(args[0]) / "binaries" / "linux64" / f"{args[1]}.so"
    csources.DECLARATION.compile("fmi-cvt", binary, ["cc", "-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-g"])
    host = compile_host(tmp_path / "host", sanitize=True)
    env = {"ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "print_stacktrace=1:halt_on_error=1"}
    r = host_run(host, args, vr, 20, env=env)
    assert r.returncode == 0 and "runtime error" not in r.stderr, r.stderr[-3000:]
    r = subprocess.run([str(host), "fuzz", *args], capture_output=True, text=True, timeout=1800, env=env)
    assert r.returncode == 0 and "runtime error" not in r.stderr and r.stdout.startswith("ok"), r.stdout + r.stderr[-3000:]


@pytest.mark.slow
def test_the_python_runtime_in_a_c_host_exits_cleanly_after_scipy(tmp_path):
    # pythonfmu finalized the interpreter at unload, which scipy does not survive (SIGSEGV); ours never finalizes.
    # A design change makes the FMU compute its tables at initialisation: scipy.interpolate is then loaded.
    fmu = build_cvt_fmu(tmp_path / "py.fmu", "planetary", runtime="python")
    args, vr = extract(fmu, tmp_path / "x")
    cfg = Path(args[0]) / "resources"
    env = {"CVT_FMU_CACHE": str(tmp_path / "cache"), "FMI_HOST_VERBOSE": "1"}
    tables = list(cfg.glob("tables-*.cvtb"))
    assert tables
    for f in tables:
        f.unlink()  # the FMU must compute them
    r = host_run(compile_host(tmp_path / "host"), args, vr, 5, env=env)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "contact tables were computed at initialisation" in r.stdout
    assert r.stdout.splitlines()[-1].startswith("ok")


def test_fmpy_compiles_the_fmu_from_its_sources(native, tmp_path):
    from fmpy.build import build_platform_binary

    fmu, _ = native
    folder = tmp_path / "src"
    args, _ = extract(fmu, folder)
    binary = folder / "binaries" / "linux64" / f"{args[1]}.so"
    binary.unlink()
    (tmp_path / "build").mkdir()
    build_platform_binary(folder, tmp_path / "build")
    assert binary.exists()
    rebuilt = tmp_path / "rebuilt.fmu"
    shutil.make_archive(str(rebuilt.with_suffix("")), "zip", folder)
    shutil.move(rebuilt.with_suffix(".zip"), rebuilt)
    start = {"initial_input_speed_rad_s": 209.4, "input_torque_Nm": 100.0, "load_speed_rad_s": 209.4}
    a = simulate_fmu(str(rebuilt), stop_time=1.0, output_interval=0.01, start_values=start, output=["efficiency"])
    b = simulate_fmu(str(fmu), stop_time=1.0, output_interval=0.01, start_values=start, output=["efficiency"])
    assert np.allclose(a["efficiency"], b["efficiency"], rtol=1e-12)


def test_the_linux_binary_needs_only_the_oldest_glibc(native, tmp_path):
    fmu, _ = native
    args, _ = extract(fmu, tmp_path / "x")
    binary = Path(args[0]) / "binaries" / "linux64" / f"{args[1]}.so"
    symbols = subprocess.run(["objdump", "-T", str(binary)], capture_output=True, text=True, check=True).stdout
    versions = {v.strip("()") for line in symbols.splitlines() for v in line.split() if v.startswith("(GLIBC_")}
    assert versions == {"GLIBC_2.2.5"}, versions
    needed = subprocess.run(["objdump", "-p", str(binary)], capture_output=True, text=True).stdout
    assert {line.split()[-1] for line in needed.splitlines() if "NEEDED" in line} <= {"libm.so.6", "libc.so.6"}


@pytest.mark.slow
@pytest.mark.skipif(not zig_available(), reason="cross-compiling needs the ziglang package")
def test_windows_and_macos_binaries_are_cross_compiled(tmp_path):
    from cvt_fmu.fmi.macho import slices

    fmu = build_cvt_fmu(tmp_path / "all.fmu", "planetary", platforms=("linux64", "win64", "darwin64"))
    with zipfile.ZipFile(fmu) as z:
        win = z.read("binaries/win64/CvtPlanetary.dll")
        z.extract("binaries/darwin64/CvtPlanetary.dylib", tmp_path)
        doc = z.read("documentation/index.html").decode()
    assert win[:2] == b"MZ"  # PE
    # macOS: one universal binary for Intel and Apple silicon, loadable from macOS 11 on (zig's default is its newest)
    assert slices(tmp_path / "binaries/darwin64/CvtPlanetary.dylib") == [("x86_64", "11.0"), ("arm64", "11.0")]
    assert "cross-compiled with zig, not run" in doc and "x86_64 and arm64, macOS 11.0 and later" in doc


def test_cross_check_files_reproduce_and_follow_the_rules(tmp_path):
    folder = write_cross_check(tmp_path, "half-toroidal")  # the default design: the FMU stays under the rules' 10 MB
    model = folder.name
    assert {p.name for p in folder.iterdir()} == {f"{model}.fmu", f"{model}_in.csv", f"{model}_ref.csv",
                                                  f"{model}_ref.opt", "README.md"}
    for name in (f"{model}_in.csv", f"{model}_ref.csv"):
        text = (folder / name).read_text()
        assert text.splitlines()[0].startswith('"time",') and len(text.encode()) < 1_000_000
    opt = dict(line.split(", ") for line in (folder / f"{model}_ref.opt").read_text().splitlines())
    inputs = np.genfromtxt(folder / f"{model}_in.csv", delimiter=",", names=True)
    ref = np.genfromtxt(folder / f"{model}_ref.csv", delimiter=",", names=True)
    assert set(inputs.dtype.names[1:]) == {v.name for v in read_model_description(str(folder / f"{model}.fmu"))
                                           .modelVariables if v.causality == "input"}
    # an importer with the stated settings gets the reference within the stated tolerance
    again = simulate_fmu(str(folder / f"{model}.fmu"), stop_time=float(opt["StopTime"]),
                         output_interval=float(opt["StepSize"]), input=inputs, output=list(REFERENCE_OUTPUTS))
    for name in REFERENCE_OUTPUTS:
        scale = max(np.max(np.abs(ref[name])), 1e-9)
        assert np.max(np.abs(np.interp(ref["time"], again["time"], again[name]) - ref[name])) <= \
            TOLERANCES["RelTol"] * scale, name
    assert np.ptp(ref["actual_ratio"]) > 1.0 and ref["output_torque_Nm"].min() < 0.0  # the trace covers the range
    # FMPy's validator of cross-check repositories
    r = subprocess.run([sys.executable, "-m", "fmpy.cross_check.validate_vendor_repo", str(tmp_path)],
                       capture_output=True, text=True)
    assert "0 problems found" in r.stdout, r.stdout + r.stderr


def test_damaged_tables_are_refused_when_the_fmu_is_instantiated(native, tmp_path):
    """The kernel no longer checks the tables' checksum at every initialization (a cold CVT's 252 MB took 0.14 s
    each time, and a host's initialization rebuilds the model several times): the FMU checks it once, when it reads
    the file, and a damaged one is refused there with one line naming the file."""
    fmu, _ = native
    folder = tmp_path / "x"
    extract(fmu, folder)
    tables = max((folder / "resources").rglob("*.cvtb"), key=lambda f: f.stat().st_size)
    data = bytearray(tables.read_bytes())
    data[len(data) // 2] ^= 1
    tables.write_bytes(bytes(data))
    with pytest.raises(RuntimeError, match=rf"contact tables {tables.name}: CVTB checksum mismatch"):
        Host(str(fmu), folder=folder)
