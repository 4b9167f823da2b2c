"""clshade/opencl/cl/lanes_math.h's inline elementary functions (single precision) against numpy's float64:
exp within 1 ulp and log within 2 ulp wherever the result is a normal float, the IEEE special
values kept, and (1 - t)^e as the lighting evaluates it; at every vector width."""
import numpy as np
import pyopencl as cl
import pytest

from clshade.opencl.programs import kernel_dir

SOURCE = """
#include "defs.h"
#include "lanes.h"
kernel void probe(global const float *x, global const float *t, global const float *e,
                  global float *exp_out, global float *log_out, global float *pow_out)
{
    int i = get_global_id(0) * LANES;
    union { floatv v; float s[LANES]; } a, tt, ee, r0, r1, r2;
    for (int k = 0; k < LANES; ++k) { a.s[k] = x[i + k]; tt.s[k] = t[i + k]; ee.s[k] = e[i + k]; }
    r0.v = exp_lanes(a.v);
    r1.v = log_lanes(a.v);
    r2.v = pow_one_minus(tt.v, ee.v);
    for (int k = 0; k < LANES; ++k) { exp_out[i + k] = r0.s[k]; log_out[i + k] = r1.s[k]; pow_out[i + k] = r2.s[k]; }
}
"""
SPECIAL = [0.0, -0.0, np.inf, -np.inf, np.nan, 1.0, 2.0, 0.5, 1e-45, 1e-40, 1.1754944e-38, 88.7, 88.73,
           -87.3, -103.0, -104.5, 3.4e38, -1.0]


def _inputs(n=64_000):
    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(-120, 100, n), np.exp(rng.uniform(-100, 88, n)), SPECIAL]).astype(np.float32)
    t = np.concatenate([10 ** rng.uniform(-12, 0.3, 2 * n), np.full(len(SPECIAL), 0.5)]).astype(np.float32)
    e = np.concatenate([10 ** rng.uniform(-3, 7, 2 * n), np.full(len(SPECIAL), 2.0)]).astype(np.float32)
    t[:6], e[:6] = [0, 0, 1, 1, 2, 1e-30], [0, 1, 0, 1, 5, 1e6]
    m = -(-len(x) // 16) * 16
    return (np.resize(a, m) for a in (x, t, e))


def _ulps(got, want):
    normal = np.isfinite(want) & (np.abs(want) >= 1.2e-38) & (np.abs(want) < 3.4e38)
    spacing = np.spacing(np.abs(want[normal]).astype(np.float32)).astype(np.float64)
    return np.abs(got[normal] - want[normal]) / spacing


@pytest.mark.parametrize("lanes", [1, 4, 8])
def test_inline_exp_log_and_power(renderer, lanes):
    ctx, q = renderer.context, renderer.queue
    prog = cl.Program(ctx, SOURCE).build(options=[f"-I{kernel_dir()}", f"-DLANES={lanes}"])
    x, t, e = _inputs()
    mf = cl.mem_flags
    ins = [cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=a) for a in (x, t, e)]
    outs = [cl.Buffer(ctx, mf.WRITE_ONLY, x.nbytes) for _ in range(3)]
    prog.probe(q, (len(x) // lanes,), (16 // lanes,), *ins, *outs)
    got = [np.empty_like(x) for _ in range(3)]
    for host, dev in zip(got, outs):
        cl.enqueue_copy(q, host, dev)
    with np.errstate(all="ignore"):
        want_exp, want_log = np.exp(x.astype(np.float64)), np.log(x.astype(np.float64))
        td = t.astype(np.float64)
        want_pow = np.where(e == 0, 1.0, np.where(td >= 1, 0.0, np.exp(e * np.log1p(-td))))
    assert _ulps(got[0], want_exp).max() <= 1.0
    assert _ulps(got[1], want_log).max() <= 2.0
    for name, g, w in (("exp", got[0], want_exp), ("log", got[1], want_log)):
        special = ~np.isfinite(w) | (np.abs(w) < 1.2e-38)       # Inf, NaN, 0 and below the normals
        same = (np.isnan(g) & np.isnan(w)) | (g == w) | ((np.abs(w) < 1.2e-38) & (np.abs(g) < 1.2e-38))
        assert same[special].all(), f"{name} of {x[special & ~same][:5]}"
    assert not np.isnan(got[2]).any()
    assert np.abs(got[2] - want_pow).max() < 2e-7                # under a thousandth of an 8-bit step


INT_SOURCE = """
#include "defs.h"
#include "lanes.h"
kernel void power(global const float *t, global const float *e, global float *out, global uint *ints)
{
    int i = get_global_id(0) * LANES;
    union { floatv v; float s[LANES]; } tt, r;
    for (int k = 0; k < LANES; ++k) tt.s[k] = t[i + k];
    uint n = int_exponent(e[0]);
    r.v = n ? pow_one_minus_int(tt.v, n) : pow_one_minus(tt.v, (floatv)(e[0]));
    for (int k = 0; k < LANES; ++k) out[i + k] = r.s[k];
    if (i == 0) ints[0] = n;
}
"""


@pytest.mark.parametrize("lanes", [1, 8])
@pytest.mark.parametrize("e", [1.0, 2.0, 3.0, 7.0, 64.0, 127.0, 128.0, 129.0, 1000.0, 55.999996, 0.5])
def test_integer_powers(renderer, lanes, e):
    """(1 - t)^e by repeated squaring where e is an integer in [1, 128] (int_exponent says so),
    within 2e float steps relative as lanes_math.h says; exp and log elsewhere."""
    ctx, q = renderer.context, renderer.queue
    prog = cl.Program(ctx, INT_SOURCE).build(options=[f"-I{kernel_dir()}", f"-DLANES={lanes}"])
    rng = np.random.default_rng(5)
    t = np.concatenate([10 ** rng.uniform(-9, 0.3, 4096), [0.0, 1.0, 2.0, 0.5, 1e-30, 0.999]]).astype(np.float32)
    t = np.resize(t, -(-len(t) // 16) * 16)
    mf = cl.mem_flags
    tb = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=t)
    eb = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=np.array([e], np.float32))
    ob, ib = cl.Buffer(ctx, mf.WRITE_ONLY, t.nbytes), cl.Buffer(ctx, mf.WRITE_ONLY, 4)
    prog.power(q, (len(t) // lanes,), (16 // lanes,), tb, eb, ob, ib)
    got, n = np.empty_like(t), np.zeros(1, np.uint32)
    cl.enqueue_copy(q, got, ob)
    cl.enqueue_copy(q, n, ib)
    e32 = float(np.float32(e))
    assert n[0] == (int(e32) if e32 == int(e32) and 1 <= e32 <= 128 else 0)
    td = t.astype(np.float64)
    want = np.where(td >= 1, 0.0, np.abs(1 - td) ** e32)
    if n[0]:
        assert (np.abs(got - want) <= want * (2 * e32 + 2) * 2.0 ** -24 + 1e-37).all()
    assert np.abs(got - want).max() < 1.5e-5                  # under half a percent of an 8-bit step
    assert not np.isnan(got).any()


CONST_SOURCE = """
#include "defs.h"
#include "lanes.h"
kernel void power(global const float *t, global float *out, const uint n)
{
    int i = get_global_id(0) * LANES;
    union { floatv v; float s[LANES]; } tt, r, c;
    for (int k = 0; k < LANES; ++k) tt.s[k] = t[i + k];
    r.v = pow_one_minus_int(tt.v, n);            /* the exponent at run time */
    c.v = pow_one_minus_int(tt.v, E_CONST);      /* the same, folded at compile time */
    for (int k = 0; k < LANES; ++k) out[2 * (i + k)] = r.s[k], out[2 * (i + k) + 1] = c.s[k];
}
"""


@pytest.mark.parametrize("e", [1, 2, 10, 64, 127, 128])
def test_a_compile_time_exponent_gives_the_run_time_products(renderer, e):
    """pow_int with a constant exponent (SHININESS_INT, SPOT_EXPONENT_INT) is the same products
    in the same order: bit for bit the run-time result."""
    ctx, q = renderer.context, renderer.queue
    prog = cl.Program(ctx, CONST_SOURCE).build(options=[f"-I{kernel_dir()}", "-DLANES=8", f"-DE_CONST={e}u"])
    t = np.random.default_rng(e).uniform(0, 1.2, 4096).astype(np.float32)
    mf = cl.mem_flags
    tb = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=t)
    ob = cl.Buffer(ctx, mf.WRITE_ONLY, 2 * t.nbytes)
    prog.power(q, (len(t) // 8,), (8,), tb, ob, np.uint32(e))
    got = np.empty(2 * len(t), np.float32)
    cl.enqueue_copy(q, got, ob)
    run_time, folded = got[0::2], got[1::2]
    assert np.array_equal(run_time.view(np.uint32), folded.view(np.uint32))
    want = np.where(t >= 1, 0.0, np.abs(1 - t.astype(np.float64)) ** e)
    assert np.abs(folded - want).max() < 1.5e-5


MASK_SOURCE = """
#include "defs.h"
#include "lanes.h"
kernel void masks(global const uint *pattern, global int *out)
{
    int i = get_global_id(0);
    uint p = pattern[i];
    intv bit = (intv)(1) << (intv)LANE_IOTA;
    intv m = ((intv)(p) & bit) != 0;            /* lane k true where bit k of p is set */
    longv ml = CONVERT(long, (intv)(p) & bit) != 0;
    out[5 * i] = ANY(m);
    out[5 * i + 1] = ALL(m);
    out[5 * i + 2] = (int)LANE_BITS(m);
    out[5 * i + 3] = ANY(ml);
    out[5 * i + 4] = ALL(ml);
}
"""


@pytest.mark.parametrize("lanes", [1, 2, 4, 8, 16])
def test_any_all_and_lane_bits_read_every_lane(renderer, lanes):
    """ANY, ALL and LANE_BITS (lanes.h: one instruction where the target has one, else a fold
    of the lanes) against the bits they were made from, for 32- and 64-bit masks."""
    if lanes > renderer.lanes():
        pytest.skip(f"the probe picked width {renderer.lanes()} on this device")
    ctx, q = renderer.context, renderer.queue
    prog = cl.Program(ctx, MASK_SOURCE).build(options=[f"-I{kernel_dir()}", f"-DLANES={lanes}"])
    full = (1 << lanes) - 1
    rng = np.random.default_rng(5)
    pattern = np.unique(np.concatenate([np.arange(min(full + 1, 4096)), [full, full - 1, 1 << (lanes - 1)],
                                        rng.integers(0, full + 1, 512)])).astype(np.uint32)
    mf = cl.mem_flags
    src = cl.Buffer(ctx, mf.READ_ONLY | mf.COPY_HOST_PTR, hostbuf=pattern)
    dst = cl.Buffer(ctx, mf.WRITE_ONLY, 20 * len(pattern))
    prog.masks(q, (len(pattern),), (1,), src, dst)
    got = np.empty(5 * len(pattern), np.int32)
    cl.enqueue_copy(q, got, dst)
    got = got.reshape(-1, 5)
    any_, all_ = (pattern != 0).astype(int), (pattern == full).astype(int)
    assert np.array_equal(got[:, 0] != 0, any_ != 0) and np.array_equal(got[:, 3] != 0, any_ != 0)
    assert np.array_equal(got[:, 1] != 0, all_ != 0) and np.array_equal(got[:, 4] != 0, all_ != 0)
    assert np.array_equal(got[:, 2].astype(np.uint32), pattern)
