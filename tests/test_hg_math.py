"""Tests of the C math header templates/hg_math.h (sinc, Fresnel integrals).

The header is compiled through cffi (API mode) once per module and its
functions are compared with scipy / numpy and with mpmath (high precision,
shipped with SymPy) as the ground truth.
"""

import importlib.util
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

cffi = pytest.importorskip("cffi")
scipy_special = pytest.importorskip("scipy.special")
mpmath = pytest.importorskip("mpmath")

TEMPLATES = Path(__file__).resolve().parent.parent / "templates"
HEADER = TEMPLATES / "hg_math.h"

CDEF = """
double hg_fmin(double a, double b);
double hg_fmax(double a, double b);
double hg_sinc(double z);
void hg_fresnel(double x, double *c, double *s);
double hg_fresnel_c(double x);
double hg_fresnel_s(double x);
"""

TINY = 1e-300  # guards the denominator of relative errors at x = 0


@pytest.fixture(scope="module")
def rt(tmp_path_factory):
    """(ffi, lib) of the header compiled into a throw-away extension."""
    build_dir = tmp_path_factory.mktemp("hg_math_build")
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    ffi.set_source(
        "_hg_math_test",
        '#include "hg_math.h"',
        include_dirs=[str(TEMPLATES)],
        extra_compile_args=["-std=c99", "-O2"],
    )
    so_path = ffi.compile(tmpdir=str(build_dir), verbose=False)
    spec = importlib.util.spec_from_file_location("_hg_math_test", so_path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def fresnel_vec(rt, xs):
    """hg_fresnel over an array: returns (C, S) arrays."""
    ffi, lib = rt
    c = ffi.new("double *")
    s = ffi.new("double *")
    out_c = np.empty(len(xs))
    out_s = np.empty(len(xs))
    for i, x in enumerate(xs):
        lib.hg_fresnel(float(x), c, s)
        out_c[i] = c[0]
        out_s[i] = s[0]
    return out_c, out_s


def rel_err(got, ref):
    return np.abs(got - ref) / np.maximum(np.abs(ref), TINY)


def fresnel_points():
    """~20000 points: log-spaced |x| in [1e-8, 1e6] of both signs + dense [0, 10]."""
    mags = np.logspace(-8, 6, 8000)
    dense = np.linspace(0.0, 10.0, 4001)
    return np.concatenate([mags, -mags, dense])


# --------------------------------------------------------------------------
# Fresnel integrals
# --------------------------------------------------------------------------


def test_fresnel_matches_scipy(rt):
    xs = fresnel_points()
    c, s = fresnel_vec(rt, xs)
    s_ref, c_ref = scipy_special.fresnel(xs)

    # scipy itself evaluates sin/cos(pi x^2 / 2) from a rounded argument, so
    # its absolute error grows like ~eps * |x| (about 1e-12 relative at
    # |x| = 1e4, 7e-11 at 1e6; checked against mpmath in
    # test_fresnel_matches_mpmath).  Up to |x| = 1e3 it is good to < 1e-13
    # and we demand 1e-12 relative; beyond we allow scipy's own error.
    small = np.abs(xs) <= 1e3
    assert rel_err(c[small], c_ref[small]).max() <= 1e-12
    assert rel_err(s[small], s_ref[small]).max() <= 1e-12

    big = ~small
    tol = 1e-12 * np.abs(c_ref[big]) + 2.3e-16 * np.abs(xs[big])
    assert np.all(np.abs(c[big] - c_ref[big]) <= tol)
    tol = 1e-12 * np.abs(s_ref[big]) + 2.3e-16 * np.abs(xs[big])
    assert np.all(np.abs(s[big] - s_ref[big]) <= tol)


def test_fresnel_matches_mpmath(rt):
    """High-precision reference over the whole range, incl. where scipy is off."""
    mags = np.concatenate([
        np.logspace(-8, 6, 700),
        np.logspace(6, 16.5, 60),
        np.linspace(1.55, 1.65, 41),               # around the method switch
        [1.6, np.nextafter(1.6, 0.0), 2.0, 3.0],
    ])
    xs = np.concatenate([mags, -mags[::7]])
    c, s = fresnel_vec(rt, xs)
    with mpmath.workdps(40):
        c_ref = np.array([float(mpmath.fresnelc(mpmath.mpf(float(x)))) for x in xs])
        s_ref = np.array([float(mpmath.fresnels(mpmath.mpf(float(x)))) for x in xs])
    assert rel_err(c, c_ref).max() <= 1e-13
    assert rel_err(s, s_ref).max() <= 1e-13


def test_fresnel_tiny_arguments(rt):
    """C(x) ~ x and S(x) ~ pi x^3 / 6 keep full relative accuracy."""
    xs = np.array([1e-8, 3e-10, 1e-20, 1e-50, 1e-100])
    c, s = fresnel_vec(rt, xs)
    np.testing.assert_allclose(c, xs, rtol=1e-15)
    np.testing.assert_allclose(s, math.pi * xs**3 / 6.0, rtol=1e-15)


def test_fresnel_special_values(rt):
    _, lib = rt
    c, s = fresnel_vec(rt, [0.0, -0.0])
    assert c[0] == 0.0 and s[0] == 0.0
    assert c[1] == 0.0 and s[1] == 0.0
    assert math.copysign(1.0, c[1]) == -1.0 and math.copysign(1.0, s[1]) == -1.0

    c, s = fresnel_vec(rt, [math.nan])
    assert math.isnan(c[0]) and math.isnan(s[0])

    c, s = fresnel_vec(rt, [math.inf, -math.inf, 1e300, -1e300, 1e17])
    np.testing.assert_array_equal(c, [0.5, -0.5, 0.5, -0.5, 0.5])
    np.testing.assert_array_equal(s, [0.5, -0.5, 0.5, -0.5, 0.5])

    assert lib.hg_fresnel_c(0.0) == 0.0 and lib.hg_fresnel_s(0.0) == 0.0
    assert math.isnan(lib.hg_fresnel_c(math.nan))
    assert math.isnan(lib.hg_fresnel_s(math.nan))


def test_fresnel_odd_and_wrappers(rt):
    _, lib = rt
    xs = np.concatenate([np.logspace(-8, 8, 300), np.linspace(0.0, 5.0, 101)])
    c, s = fresnel_vec(rt, xs)
    cm, sm = fresnel_vec(rt, -xs)
    np.testing.assert_array_equal(cm, -c)
    np.testing.assert_array_equal(sm, -s)
    for x, cx, sx in zip(xs, c, s):
        assert lib.hg_fresnel_c(float(x)) == cx
        assert lib.hg_fresnel_s(float(x)) == sx


# --------------------------------------------------------------------------
# sinc
# --------------------------------------------------------------------------


def sinc_vec(rt, zs):
    _, lib = rt
    return np.array([lib.hg_sinc(float(z)) for z in zs])


def test_sinc_matches_numpy(rt):
    # np.sinc(z/pi) = sin(pi*(z/pi))/(pi*(z/pi)) perturbs the argument by an
    # ulp or two, which near the zeros of sin (z ~ k pi) costs up to ~5e-11
    # relative at z ~ 1e3; it is a 1e-15 reference only for |z| <= 1.  The
    # full range is checked against mpmath below.
    mags = np.logspace(-12, 0, 10000)
    zs = np.concatenate([mags, -mags])
    got = sinc_vec(rt, zs)
    assert rel_err(got, np.sinc(zs / np.pi)).max() <= 1e-15


def test_sinc_matches_mpmath(rt):
    mags = np.logspace(-12, 3, 20000)
    zs = np.concatenate([mags, -mags[::10], [1e-4, np.nextafter(1e-4, 0.0)]])
    got = sinc_vec(rt, zs)
    with mpmath.workdps(30):
        ref = np.array([
            float(mpmath.sin(mpmath.mpf(float(z))) / mpmath.mpf(float(z))) for z in zs
        ])
    assert rel_err(got, ref).max() <= 1e-15


def test_sinc_special_values(rt):
    _, lib = rt
    assert lib.hg_sinc(0.0) == 1.0
    assert lib.hg_sinc(-0.0) == 1.0
    assert math.isnan(lib.hg_sinc(math.nan))
    assert lib.hg_sinc(math.inf) == 0.0 and lib.hg_sinc(-math.inf) == 0.0


# --------------------------------------------------------------------------
# strict C99 compile
# --------------------------------------------------------------------------

STRICT_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror"]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_header_compiles_strictly(tmp_path):
    # Included twice (include guard) and with no function used: unused
    # static inline functions must not trigger -Wunused-function.
    unused = tmp_path / "unused.c"
    unused.write_text(
        '#include "hg_math.h"\n#include "hg_math.h"\n'
        "int hg_test_dummy(void);\nint hg_test_dummy(void) { return 0; }\n"
    )
    used = tmp_path / "used.c"
    used.write_text(
        '#include "hg_math.h"\n'
        "double hg_test_use(double x);\n"
        "double hg_test_use(double x)\n{\n"
        "    double c, s;\n"
        "    hg_fresnel(x, &c, &s);\n"
        "    return c + s + hg_fresnel_c(x) + hg_fresnel_s(x) + hg_sinc(x);\n"
        "}\n"
    )
    for src in (unused, used):
        cmd = ["gcc", *STRICT_FLAGS, "-fsyntax-only", "-I", str(TEMPLATES), str(src)]
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        # a real -O2 compile too: some warnings only appear with optimisation
        obj = tmp_path / (src.stem + ".o")
        cmd = ["gcc", *STRICT_FLAGS, "-O2", "-c", "-I", str(TEMPLATES),
               str(src), "-o", str(obj)]
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr


# --------------------------------------------------------------------------
# float: the same header with HG_REAL_FLOAT (hybridgen compile --real float)
# --------------------------------------------------------------------------
FLT_EPS = float(np.finfo(np.float32).eps)


@pytest.fixture(scope="module")
def rt_float(tmp_path_factory):
    """(ffi, lib) of the header compiled in float, with -Wdouble-promotion: no double inside."""
    build_dir = tmp_path_factory.mktemp("hg_math_float_build")
    ffi = cffi.FFI()
    ffi.cdef(CDEF.replace("double", "float"))
    ffi.set_source("_hg_math_float_test", '#define HG_REAL_FLOAT 1\n#include "hg_math.h"',
                   include_dirs=[str(TEMPLATES)],
                   extra_compile_args=["-std=c99", "-O2", "-Wdouble-promotion", "-Werror"])
    so_path = ffi.compile(tmpdir=str(build_dir), verbose=False)
    spec = importlib.util.spec_from_file_location("_hg_math_float_test", so_path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.ffi, module.lib


def _float_points(lo, hi, n):
    """n float32 magnitudes log-spaced in [lo, hi], as the float64 values they are."""
    return np.logspace(np.log10(lo), np.log10(hi), n).astype(np.float32).astype(np.float64)


def test_float_fresnel_is_accurate_to_float(rt_float):
    """Against mpmath at the same (float) argument: within 8 float epsilons relative up to
    |x| = 1e3, where C and S are near 1/2; the phase pi x^2 / 2 is reduced exactly (fma) in float too."""
    ffi, lib = rt_float
    xs = np.concatenate([_float_points(1e-6, 1e3, 1500), np.linspace(1.5, 1.7, 81).astype(np.float32)])
    c, s = ffi.new("float *"), ffi.new("float *")
    got = []
    for x in xs:
        lib.hg_fresnel(float(x), c, s)
        got.append((c[0], s[0]))
    got = np.array(got)
    with mpmath.workdps(30):
        ref = np.array([(float(mpmath.fresnelc(mpmath.mpf(float(x)))), float(mpmath.fresnels(mpmath.mpf(float(x)))))
                        for x in xs])
    err = rel_err(got, ref).max(axis=0)
    print(f"float Fresnel: worst relative error C {err[0] / FLT_EPS:.2f}, S {err[1] / FLT_EPS:.2f} epsilon")
    assert err.max() <= 8 * FLT_EPS, f"worst relative error C {err[0]:.3g}, S {err[1]:.3g}"


def test_float_sinc_is_accurate_to_float(rt_float):
    _, lib = rt_float
    zs = np.concatenate([_float_points(1e-8, 1e3, 4000), [np.float32(1e-4), np.nextafter(np.float32(1e-4), 0)]])
    got = np.array([lib.hg_sinc(float(z)) for z in zs])
    with mpmath.workdps(30):
        ref = np.array([float(mpmath.sin(mpmath.mpf(float(z))) / mpmath.mpf(float(z))) for z in zs])
    assert rel_err(got, ref).max() <= 4 * FLT_EPS
    assert lib.hg_sinc(0.0) == 1.0 and lib.hg_sinc(math.inf) == 0.0


@pytest.mark.parametrize("which", ["double", "float"])
def test_fmin_fmax_are_c99s(rt, rt_float, which):
    """hg_fmin/hg_fmax (inline comparisons on the host) give what C99's fmin/fmax give, NaN included:
    a NaN argument gives the other one."""
    _, lib = rt if which == "double" else rt_float
    values = [-math.inf, -2.5, -0.0, 0.0, 2.0 ** -100, 3.0, math.inf, math.nan]  # exact in float too
    for a in values:
        for b in values:
            for got, ref in ((lib.hg_fmin(a, b), np.fmin(a, b)), (lib.hg_fmax(a, b), np.fmax(a, b))):
                assert (math.isnan(got) and math.isnan(ref)) or got == ref, (a, b, got, ref)
