"""The CVTB container: what Python writes the C kernel reads, and a damaged file is refused, never misread."""

import ctypes

import numpy as np
import pytest

from cvt_fmu import container
from cvt_fmu.kernel import load_kernel


def test_round_trip_of_every_block_type():
    blocks = {"a": np.arange(5.0), "b": np.array([1, -2, 3], dtype=np.int32), "c": b"\x00bytes", "d": "text"}
    back = container.read(container.pack(blocks))
    assert np.array_equal(back["a"], blocks["a"]) and np.array_equal(back["b"], blocks["b"])
    assert back["c"] == b"\x00bytes" and back["d"] == b"text"


@pytest.mark.parametrize("damage, message", [
    (lambda d: d[:-1], "truncated"), (lambda d: b"XXXX" + d[4:], "not a CVTB container"),
    (lambda d: d[:40] + bytes([d[40] ^ 1]) + d[41:], "checksum mismatch"),
    (lambda d: d[:8] + b"\x02" + d[9:], "format version 2"),
])
def test_a_damaged_file_is_refused_in_python_and_in_c(damage, message):
    data = damage(container.pack({"x": np.ones(10)}))
    with pytest.raises(ValueError, match=message):
        container.read(data)
    lib = load_kernel().lib
    buf = np.frombuffer(data, dtype=np.uint8).copy()
    msg = ctypes.create_string_buffer(256)
    # the C reader (cvtb_open with its checksum, as the native FMU reads its tables once)
    open_ = lib.cvtb_open
    open_.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_int, ctypes.c_char_p, ctypes.c_size_t]
    opened = ctypes.create_string_buffer(64)  # a CvtbFile
    assert open_(opened, buf.ctypes.data, buf.size, 1, msg, 256) == 1 and msg.value
    if message == "checksum mismatch":
        assert b"checksum mismatch" in msg.value
        return  # the kernel's initialization leaves the checksum to its caller (cvt_kernel.h)
    model = ctypes.create_string_buffer(lib.cvt_model_size())
    zeros = (ctypes.c_double * 64)()
    assert lib.cvt_model_init(model, buf.ctypes.data, buf.size, zeros, zeros, None, 0, msg, 256) == 1
    assert msg.value.startswith(b"contact tables:")


def test_long_block_names_are_refused():
    with pytest.raises(ValueError, match="longer than 39 bytes"):
        container.pack({"x" * 40: np.zeros(1)})
