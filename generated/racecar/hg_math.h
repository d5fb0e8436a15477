/*
 * hg_math.h -- small numerical runtime for hybridgen generated C code: sinc and Fresnel.
 *
 * The real type hg_real is double, or float where the including file defines HG_REAL_FLOAT
 * to 1 first; the functions below then compute in float throughout (hg_sin is sinf, and every
 * literal is HG_R(v), v in the real type), to float's accuracy.
 *
 * Self-contained C99: needs only <math.h> and <float.h>, allocates nothing and has no
 * mutable global state.  Every function is `static inline`, so several
 * generated translation units may include this header, and functions a model
 * does not use cause no -Wunused-function warnings.
 *
 * Provided:
 *   hg_sinc(z)            sin(z)/z, with hg_sinc(0) = 1
 *   hg_fresnel(x, &c, &s) Fresnel integrals C(x), S(x) (scipy convention)
 *   hg_fresnel_c(x)       C(x)
 *   hg_fresnel_s(x)       S(x)
 */
#ifndef HG_MATH_H
#define HG_MATH_H

#include <float.h>
#include <math.h>

/* The real type and the <math.h> functions the runtime calls, in that type (sinf for float...;
 * not <tgmath.h>: newlib's, the usual libc of a Cortex-M, does not build with -std=c99). */
#if defined(HG_REAL_FLOAT) && HG_REAL_FLOAT
typedef float hg_real;
#define HG_EPSILON FLT_EPSILON   /* the real type's machine epsilon */
#define HG_TINY 1e-30f           /* far below any value the Fresnel fraction meets, above FLT_MIN */
#define hg_sin sinf
#define hg_cos cosf
#define hg_exp expf
#define hg_sqrt sqrtf
#define hg_hypot hypotf
#define hg_fabs fabsf
#define hg_floor floorf
#define hg_ceil ceilf
#define hg_fma fmaf
#define hg_fmod fmodf
#else
typedef double hg_real;
#define HG_EPSILON DBL_EPSILON
#define HG_TINY 1e-300
#define hg_sin sin
#define hg_cos cos
#define hg_exp exp
#define hg_sqrt sqrt
#define hg_hypot hypot
#define hg_fabs fabs
#define hg_floor floor
#define hg_ceil ceil
#define hg_fma fma
#define hg_fmod fmod
#endif
#define HG_R(v) ((hg_real)(v))   /* the literal v in the real type (exact for the constants used) */

/* fmin and fmax as C99 defines them (a NaN argument gives the other one). With an Arm FPU that has
 * double precision (__ARM_FP bit 3: the Cortex-M7's FPv5, ARMv8), gcc makes the library's each one
 * instruction (VMINNM); elsewhere they are comparisons inline: the C library's own is a call each
 * time (glibc's on x86-64; newlib's fminf classifies both arguments first), and the geometry
 * takes several per wall (bench/mcu.md measures both). */
#if defined(__ARM_FP) && (__ARM_FP & 8)
#if defined(HG_REAL_FLOAT) && HG_REAL_FLOAT
#define hg_fmin fminf
#define hg_fmax fmaxf
#else
#define hg_fmin fmin
#define hg_fmax fmax
#endif
#else
static inline hg_real hg_fmin(hg_real a, hg_real b)
{
    return (b < a || a != a) ? b : a;
}

static inline hg_real hg_fmax(hg_real a, hg_real b)
{
    return (b > a || a != a) ? b : a;
}
#endif

/* Constants to 17 significant digits (M_PI is not part of C99). */
#define HG_PI      HG_R(3.1415926535897932)   /* pi   */
#define HG_PI_2    HG_R(1.5707963267948966)   /* pi/2 */

/* ------------------------------------------------------------------------ */
/* sinc                                                                      */
/* ------------------------------------------------------------------------ */

/*
 * hg_sinc(z) = sin(z) / z  (unnormalised sinc), hg_sinc(0) = 1.
 *
 * Method: for |z| < 1e-4 the Taylor series
 *     sin(z)/z = 1 - z^2/6 + z^4/120 - ...
 * truncated after the z^4 term (the next term, z^6/5040 < 2e-28, is far
 * below one ulp of the result); this avoids any 0/0 and any loss in
 * sin(z)/z for tiny z.  Otherwise sin(z)/z directly, which is accurate to
 * about one ulp because libm's sin is.  The limit 0 is returned for
 * z = +-inf, NaN for NaN.
 */
static inline hg_real hg_sinc(hg_real z)
{
    if (hg_fabs(z) < HG_R(1e-4)) {
        hg_real z2 = z * z;
        return HG_R(1.0) - (z2 / HG_R(6.0)) * (HG_R(1.0) - z2 / HG_R(20.0));
    }
    if (isinf(z))
        return HG_R(0.0);
    return hg_sin(z) / z;
}

/* ------------------------------------------------------------------------ */
/* Fresnel integrals                                                         */
/* ------------------------------------------------------------------------ */

/* Minimal complex arithmetic on pairs of reals (no <complex.h>). */
typedef struct {
    hg_real re, im;
} hg_cplx;

static inline hg_cplx hg__cplx(hg_real re, hg_real im)
{
    hg_cplx r;
    r.re = re;
    r.im = im;
    return r;
}

static inline hg_cplx hg__cmul(hg_cplx a, hg_cplx b)
{
    return hg__cplx(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}

/* a / b by Smith's algorithm (avoids overflow in |b|^2). */
static inline hg_cplx hg__cdiv(hg_cplx a, hg_cplx b)
{
    hg_real r, d;
    if (hg_fabs(b.re) >= hg_fabs(b.im)) {
        r = b.im / b.re;
        d = b.re + b.im * r;
        return hg__cplx((a.re + a.im * r) / d, (a.im - a.re * r) / d);
    }
    r = b.re / b.im;
    d = b.re * r + b.im;
    return hg__cplx((a.re * r + a.im) / d, (a.im * r - a.re) / d);
}

/*
 * Power series, used for 0 <= x < HG_FRESNEL_SERIES_MAX.
 * With t = pi x^2 / 2, integrating exp(i pi u^2/2) du term by term gives
 *
 *     C(x) + i S(x) = x * sum_{k>=0} (i t)^k / (k! (2k+1)),
 *
 * i.e. C = x sum_n (-1)^n t^(2n)  / ((2n)!   (4n+1)),
 *      S = x sum_n (-1)^n t^(2n+1)/((2n+1)! (4n+3)).
 * The terms t^k/k! are formed by recurrence; even k go to C, odd k to S,
 * with the sign of i^k.  The sum stops once the next term is below 1/16 of the type's epsilon
 * times both partial sums (the S sum is ~ t/3, so relative accuracy is kept
 * for tiny x, where S ~ pi x^3 / 6).  The threshold 1.6 bounds the
 * cancellation: the sum of the absolute values of the terms is below
 * x exp(t) < 90 there while C, S > 0.36 for x in [1.2, 1.6], so the loss
 * is under ~140 epsilon relative in the worst case (about 7 epsilon measured).
 */
#define HG_FRESNEL_SERIES_MAX HG_R(1.6)
#define HG_FRESNEL_SERIES_TERMS 100   /* hard cap; about 35 needed at 1.6 */

static inline void hg__fresnel_series(hg_real x, hg_real *c, hg_real *s)
{
    hg_real t = HG_PI_2 * x * x;
    hg_real term = HG_R(1.0);      /* t^k / k! */
    hg_real sc = HG_R(0.0), ss = HG_R(0.0);
    int k;

    for (k = 0; k < HG_FRESNEL_SERIES_TERMS; k++) {
        hg_real v = term / (hg_real)(2 * k + 1);
        switch (k & 3) {
        case 0: sc += v; break;
        case 1: ss += v; break;
        case 2: sc -= v; break;
        default: ss -= v; break;
        }
        term *= t / (hg_real)(k + 1);
        /* terms decrease once k+1 > t; stop when negligible for both sums */
        if ((hg_real)(k + 1) > t && k >= 1
            && term <= HG_EPSILON / HG_R(16.0) * hg_fabs(sc) && term <= HG_EPSILON / HG_R(16.0) * hg_fabs(ss))
            break;
    }
    *c = x * sc;
    *s = x * ss;
}

/*
 * cos(pi x^2 / 2) and sin(pi x^2 / 2) for x >= 0, accurate even when
 * pi x^2 / 2 is huge.  x^2 is split exactly as hi + lo with fma; since the
 * phase has period 4 in x^2, hi and lo are reduced modulo 4 (fmod is exact),
 * giving u = x^2 mod 4 with an absolute error of ~1e-16, then the
 * phase pi u / 2 with u in (-2, 2].
 */
static inline void hg__fresnel_phase(hg_real x, hg_real *cph, hg_real *sph)
{
    hg_real hi = x * x;
    hg_real lo = hg_fma(x, x, -hi);           /* exact: x^2 = hi + lo */
    hg_real u = hg_fmod(hi, HG_R(4.0)) + hg_fmod(lo, HG_R(4.0));
    if (u > HG_R(2.0))
        u -= HG_R(4.0);
    if (u > HG_R(2.0))
        u -= HG_R(4.0);
    if (u <= -HG_R(2.0))
        u += HG_R(4.0);
    *cph = hg_cos(HG_PI_2 * u);
    *sph = hg_sin(HG_PI_2 * u);
}

/*
 * Continued fraction, used for HG_FRESNEL_SERIES_MAX <= x < HG_FRESNEL_HUGE.
 * With z = (sqrt(pi)/2)(1 - i) x one has C(x) + i S(x) = (1+i)/2 erf(z) and
 * z^2 = -i t, t = pi x^2 / 2.  The Laplace continued fraction of erfc, in
 * its even (contracted) form,
 *
 *     erfc(z) = z exp(-z^2) / (sqrt(pi) g),
 *     g = z^2 + 1/2 - (1*2/4) / (z^2 + 5/2 - (3*4/4) / (z^2 + 9/2 - ...)),
 *
 * (partial numerators a_j = -j(2j-1)/2, denominators b_j = z^2 + 2j + 1/2,
 * convergent for Re z > 0) together with (1+i) z / (2 sqrt(pi)) = x/2 gives
 *
 *     C(x) + i S(x) = (1+i)/2 - (x/2) exp(i t) / g.
 *
 * g is evaluated with the modified Lentz algorithm in complex arithmetic;
 * about 47 iterations are needed at x = 1.6, 3 at x = 100 (hard cap 300).
 * For large x, g ~ -i t and this reduces to the familiar asymptotics
 * C ~ 1/2 + sin(t)/(pi x), S ~ 1/2 - cos(t)/(pi x).
 */
#define HG_FRESNEL_CF_TERMS 300
#define HG_FRESNEL_HUGE HG_R(1e17)   /* 1/(pi x) < 4e-18: C = S = 1/2 to either type */

static inline void hg__fresnel_cf(hg_real x, hg_real *c, hg_real *s)
{
    const hg_real tiny = HG_TINY;
    hg_real t = HG_PI_2 * x * x;
    hg_cplx f, cc, dd, q, r;
    hg_real cph, sph;
    int j;

    f = hg__cplx(HG_R(0.5), -t);                    /* b_0 = z^2 + 1/2 */
    cc = f;
    dd = hg__cplx(HG_R(0.0), HG_R(0.0));
    for (j = 1; j <= HG_FRESNEL_CF_TERMS; j++) {
        hg_real a = -HG_R(0.5) * (hg_real)j * (hg_real)(2 * j - 1);
        hg_cplx b = hg__cplx(HG_R(2.0) * (hg_real)j + HG_R(0.5), -t);
        hg_cplx delta;

        /* D_j = 1 / (b_j + a_j D_{j-1}) */
        dd = hg__cplx(b.re + a * dd.re, b.im + a * dd.im);
        if (dd.re == HG_R(0.0) && dd.im == HG_R(0.0))
            dd.re = tiny;
        dd = hg__cdiv(hg__cplx(HG_R(1.0), HG_R(0.0)), dd);
        /* C_j = b_j + a_j / C_{j-1} */
        q = hg__cdiv(hg__cplx(a, HG_R(0.0)), cc);
        cc = hg__cplx(b.re + q.re, b.im + q.im);
        if (cc.re == HG_R(0.0) && cc.im == HG_R(0.0))
            cc.re = tiny;
        delta = hg__cmul(cc, dd);
        f = hg__cmul(f, delta);
        if (hg_fabs(delta.re - HG_R(1.0)) + hg_fabs(delta.im) < HG_EPSILON)
            break;
    }

    hg__fresnel_phase(x, &cph, &sph);
    /* r = (x/2) exp(i t) / g */
    r = hg__cdiv(hg__cplx(HG_R(0.5) * x * cph, HG_R(0.5) * x * sph), f);
    *c = HG_R(0.5) - r.re;
    *s = HG_R(0.5) - r.im;
}

/*
 * hg_fresnel(x, &c, &s): Fresnel integrals, scipy.special.fresnel convention
 *
 *     C(x) = int_0^x cos(pi t^2 / 2) dt,   S(x) = int_0^x sin(pi t^2 / 2) dt,
 *
 * both odd in x, C(+-inf) = S(+-inf) = +-1/2.
 * Method: power series for |x| < 1.6, complex continued fraction for erfc
 * (modified Lentz) for 1.6 <= |x| < 1e17, the limits +-1/2 beyond
 * (including +-inf), NaN for NaN.  Relative accuracy within 8 epsilon of the type (about 1e-15 in
 * double, 6e-7 in float; tests/test_hg_math.py).
 */
static inline void hg_fresnel(hg_real x, hg_real *c, hg_real *s)
{
    hg_real ax = hg_fabs(x);
    hg_real cv, sv;

    if (isnan(x) || x == HG_R(0.0)) {  /* NaN propagates; C(+-0) = S(+-0) = +-0 */
        *c = x;
        *s = x;
        return;
    }
    if (ax < HG_FRESNEL_SERIES_MAX) {
        hg__fresnel_series(ax, &cv, &sv);
    } else if (ax < HG_FRESNEL_HUGE) {
        hg__fresnel_cf(ax, &cv, &sv);
    } else {
        cv = HG_R(0.5);
        sv = HG_R(0.5);
    }
    if (x < HG_R(0.0)) {
        cv = -cv;
        sv = -sv;
    }
    *c = cv;
    *s = sv;
}

/* hg_fresnel_c(x) = C(x) = int_0^x cos(pi t^2 / 2) dt  (see hg_fresnel). */
static inline hg_real hg_fresnel_c(hg_real x)
{
    hg_real c, s;
    hg_fresnel(x, &c, &s);
    return c;
}

/* hg_fresnel_s(x) = S(x) = int_0^x sin(pi t^2 / 2) dt  (see hg_fresnel). */
static inline hg_real hg_fresnel_s(hg_real x)
{
    hg_real c, s;
    hg_fresnel(x, &c, &s);
    return s;
}

#endif /* HG_MATH_H */
