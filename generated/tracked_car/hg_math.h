/*
 * hg_math.h -- small numerical runtime for hybridgen generated C code: sinc and Fresnel.
 *
 * Self-contained C99: needs only <math.h>, allocates nothing and has no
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

#include <math.h>

/* Constants to 17 significant digits (M_PI is not part of C99). */
#define HG_PI      3.1415926535897932   /* pi   */
#define HG_PI_2    1.5707963267948966   /* pi/2 */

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
static inline double hg_sinc(double z)
{
    if (fabs(z) < 1e-4) {
        double z2 = z * z;
        return 1.0 - (z2 / 6.0) * (1.0 - z2 / 20.0);
    }
    if (isinf(z))
        return 0.0;
    return sin(z) / z;
}

/* ------------------------------------------------------------------------ */
/* Fresnel integrals                                                         */
/* ------------------------------------------------------------------------ */

/* Minimal complex arithmetic on pairs of doubles (no <complex.h>). */
typedef struct {
    double re, im;
} hg_cplx;

static inline hg_cplx hg__cplx(double re, double im)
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
    double r, d;
    if (fabs(b.re) >= fabs(b.im)) {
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
 * with the sign of i^k.  The sum stops once the next term is below 1e-17
 * of both partial sums (the S sum is ~ t/3, so relative accuracy is kept
 * for tiny x, where S ~ pi x^3 / 6).  The threshold 1.6 bounds the
 * cancellation: the sum of the absolute values of the terms is below
 * x exp(t) < 90 there while C, S > 0.36 for x in [1.2, 1.6], so the loss
 * is under ~3e-14 relative in the worst case (about 1.4e-15 measured).
 */
#define HG_FRESNEL_SERIES_MAX 1.6
#define HG_FRESNEL_SERIES_TERMS 100   /* hard cap; about 35 needed at 1.6 */

static inline void hg__fresnel_series(double x, double *c, double *s)
{
    double t = HG_PI_2 * x * x;
    double term = 1.0;      /* t^k / k! */
    double sc = 0.0, ss = 0.0;
    int k;

    for (k = 0; k < HG_FRESNEL_SERIES_TERMS; k++) {
        double v = term / (double)(2 * k + 1);
        switch (k & 3) {
        case 0: sc += v; break;
        case 1: ss += v; break;
        case 2: sc -= v; break;
        default: ss -= v; break;
        }
        term *= t / (double)(k + 1);
        /* terms decrease once k+1 > t; stop when negligible for both sums */
        if ((double)(k + 1) > t && k >= 1
            && term <= 1e-17 * fabs(sc) && term <= 1e-17 * fabs(ss))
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
static inline void hg__fresnel_phase(double x, double *cph, double *sph)
{
    double hi = x * x;
    double lo = fma(x, x, -hi);           /* exact: x^2 = hi + lo */
    double u = fmod(hi, 4.0) + fmod(lo, 4.0);
    if (u > 2.0)
        u -= 4.0;
    if (u > 2.0)
        u -= 4.0;
    if (u <= -2.0)
        u += 4.0;
    *cph = cos(HG_PI_2 * u);
    *sph = sin(HG_PI_2 * u);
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
#define HG_FRESNEL_HUGE 1e17   /* 1/(pi x) < 4e-18: C = S = 1/2 to double */

static inline void hg__fresnel_cf(double x, double *c, double *s)
{
    const double tiny = 1e-300;
    double t = HG_PI_2 * x * x;
    hg_cplx f, cc, dd, q, r;
    double cph, sph;
    int j;

    f = hg__cplx(0.5, -t);                    /* b_0 = z^2 + 1/2 */
    cc = f;
    dd = hg__cplx(0.0, 0.0);
    for (j = 1; j <= HG_FRESNEL_CF_TERMS; j++) {
        double a = -0.5 * (double)j * (double)(2 * j - 1);
        hg_cplx b = hg__cplx(2.0 * (double)j + 0.5, -t);
        hg_cplx delta;

        /* D_j = 1 / (b_j + a_j D_{j-1}) */
        dd = hg__cplx(b.re + a * dd.re, b.im + a * dd.im);
        if (dd.re == 0.0 && dd.im == 0.0)
            dd.re = tiny;
        dd = hg__cdiv(hg__cplx(1.0, 0.0), dd);
        /* C_j = b_j + a_j / C_{j-1} */
        q = hg__cdiv(hg__cplx(a, 0.0), cc);
        cc = hg__cplx(b.re + q.re, b.im + q.im);
        if (cc.re == 0.0 && cc.im == 0.0)
            cc.re = tiny;
        delta = hg__cmul(cc, dd);
        f = hg__cmul(f, delta);
        if (fabs(delta.re - 1.0) + fabs(delta.im) < 2.2e-16)
            break;
    }

    hg__fresnel_phase(x, &cph, &sph);
    /* r = (x/2) exp(i t) / g */
    r = hg__cdiv(hg__cplx(0.5 * x * cph, 0.5 * x * sph), f);
    *c = 0.5 - r.re;
    *s = 0.5 - r.im;
}

/*
 * hg_fresnel(x, &c, &s): Fresnel integrals, scipy.special.fresnel convention
 *
 *     C(x) = int_0^x cos(pi t^2 / 2) dt,   S(x) = int_0^x sin(pi t^2 / 2) dt,
 *
 * both odd in x, C(+-inf) = S(+-inf) = +-1/2.
 * Method: power series for |x| < 1.6, complex continued fraction for erfc
 * (modified Lentz) for 1.6 <= |x| < 1e17, the limits +-1/2 beyond
 * (including +-inf), NaN for NaN.  Relative accuracy about 2e-15.
 */
static inline void hg_fresnel(double x, double *c, double *s)
{
    double ax = fabs(x);
    double cv, sv;

    if (isnan(x) || x == 0.0) {  /* NaN propagates; C(+-0) = S(+-0) = +-0 */
        *c = x;
        *s = x;
        return;
    }
    if (ax < HG_FRESNEL_SERIES_MAX) {
        hg__fresnel_series(ax, &cv, &sv);
    } else if (ax < HG_FRESNEL_HUGE) {
        hg__fresnel_cf(ax, &cv, &sv);
    } else {
        cv = 0.5;
        sv = 0.5;
    }
    if (x < 0.0) {
        cv = -cv;
        sv = -sv;
    }
    *c = cv;
    *s = sv;
}

/* hg_fresnel_c(x) = C(x) = int_0^x cos(pi t^2 / 2) dt  (see hg_fresnel). */
static inline double hg_fresnel_c(double x)
{
    double c, s;
    hg_fresnel(x, &c, &s);
    return c;
}

/* hg_fresnel_s(x) = S(x) = int_0^x sin(pi t^2 / 2) dt  (see hg_fresnel). */
static inline double hg_fresnel_s(double x)
{
    double c, s;
    hg_fresnel(x, &c, &s);
    return s;
}

#endif /* HG_MATH_H */
