"""PoCL on a CPU its LLVM does not know (clshade/opencl/pocl_cpu.py): the CPU named for the features."""
import ctypes

import pyopencl as cl

from clshade.opencl import pocl_cpu, probe
from clshade.opencl.devices import all_devices


def test_known_cpu_follows_the_features():
    avx512 = {"avx512f", "avx512bw", "avx512vl", "avx512dq", "avx2", "fma", "f16c", "avx", "sse4_1", "ssse3"}
    assert pocl_cpu.known_cpu(avx512) == "skylake-avx512"
    assert pocl_cpu.known_cpu(avx512 - {"avx512bw"}) == "haswell"
    assert pocl_cpu.known_cpu({"avx", "sse4_1"}) == "sandybridge"
    assert pocl_cpu.known_cpu({"sse4_1", "ssse3"}) == "penryn"
    assert pocl_cpu.known_cpu(set()) == "x86-64"


def test_the_first_pointer_to_the_name_is_replaced_only():
    """A record with the name's pointer at word 3 and a second one beyond the scan: only the first
    is found (the heap past the record can hold other such pointers)."""
    name = ctypes.create_string_buffer(b"generic")
    record = (ctypes.c_uint64 * (pocl_cpu.SCAN_WORDS + 8))()
    record[3] = ctypes.addressof(name)
    record[pocl_cpu.SCAN_WORDS + 2] = ctypes.addressof(name)
    found = pocl_cpu._pointers_to(ctypes.addressof(record), b"generic\0")
    assert found == [ctypes.addressof(record) + 8 * 3]


def test_no_pocl_device_keeps_a_target_its_compiler_refuses():
    for info, d in all_devices():
        if d.type & cl.device_type.CPU and "HSTR:" in d.version:
            assert not probe.target(d).endswith("-generic"), (info, d.version)
            if pocl_cpu.retargeted(d):
                assert d.version.rstrip().endswith("-generic")       # only where PoCL named none
