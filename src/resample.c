/*
 * resample.c: the polyphase resampling filters of VolPack 1.0 --
 * vpSetFilter, vpResample (one dimension), vpResample2D/3D (separable,
 * built-in filters) and the four table generators.
 *
 * A filter table is weights[phase][tap].  Output sample x of a line of
 * out_len samples resampled from in_len samples is centred at input
 * position c = (x + 0.5) * in_len / out_len - 0.5 (input sample n at n)
 * for an even number of taps, with the taps at floor(c) - taps/2 + 1 ..
 * floor(c) + taps/2; for an odd number of taps c is taken without the
 * -0.5 and the taps are floor(c) - (taps-1)/2 .. floor(c) + (taps-1)/2.
 * The phase is the fraction of c quantized to num_phases steps.  Taps that
 * fall outside the input are dropped without renormalizing (as VolPack),
 * so a line's first and last samples may come out darker.
 *
 * Integer results are rounded to nearest and clamped to the type's range
 * (so a constant resampled with weights that sum to 1 in float stays that
 * constant); VP_FLOAT results are not clamped.  vpResample2D/3D keep the
 * passes between dimensions in float, and use no context (VolPack 1.0
 * leaked one per call).
 */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "vp_internal.h"

typedef struct {
    int taps, phases;
    const float *w;             /* [phases][taps] */
} Filter;

static int is_pow2(int n)
{
    return n >= 1 && (n & (n - 1)) == 0;
}

static int elem_size(int type)
{
    switch (type) {
    case VP_UCHAR: return 1;
    case VP_USHORT: return 2;
    case VP_FLOAT: return 4;
    default: return 0;
    }
}

static inline double load(const unsigned char *p, int type)
{
    switch (type) {
    case VP_UCHAR:
        return p[0];
    case VP_USHORT: {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
    default: {
        float v;
        memcpy(&v, p, 4);
        return v;
    }
    }
}

static inline void store(unsigned char *p, int type, double x)
{
    switch (type) {
    case VP_UCHAR:
        p[0] = !(x > 0.0) ? 0 : x >= 254.5 ? 255
                                           : (unsigned char)(x + 0.5);
        break;
    case VP_USHORT: {
        uint16_t v = !(x > 0.0) ? 0 : x >= 65534.5 ? 65535
                                                   : (uint16_t)(x + 0.5);
        memcpy(p, &v, 2);
        break;
    }
    default: {
        float v = (float)x;
        memcpy(p, &v, 4);
        break;
    }
    }
}

/*
 * Resamples dimension 0 of an nd-dimensional array: src and dst have the
 * same extent in every other dimension.  Strides are in bytes.
 */
static vpResult resample_dim(vpContext *vpc, const Filter *f, int nd,
                             const int *sd, const int *dd,
                             const ptrdiff_t *ss, const ptrdiff_t *ds,
                             int tin, int tout, const unsigned char *in,
                             unsigned char *out)
{
    const int T = f->taps, P = f->phases;
    const int in_len = sd[0], out_len = dd[0];
    const double scale = (double)in_len / (double)out_len;
    long long *first;
    int *phase;
    int *ctr;
    int x, d;
    size_t lines = 1, l;

    first = vp_alloc(vpc, (size_t)out_len * sizeof(*first), "resample taps");
    phase = vp_alloc(vpc, (size_t)out_len * sizeof(*phase), "resample phases");
    ctr = vp_calloc(vpc, (size_t)nd * sizeof(*ctr), "resample counters");
    if (first == NULL || phase == NULL || ctr == NULL) {
        vp_free(vpc, first);
        vp_free(vpc, phase);
        vp_free(vpc, ctr);
        return vp_error(vpc, VPERROR_NO_MEMORY);
    }
    for (x = 0; x < out_len; x++) {
        double c = (x + 0.5) * scale - ((T & 1) ? 0.0 : 0.5);
        double ip = floor(c);
        int ph = (int)((c - ip) * P);
        if (ph < 0) ph = 0;
        if (ph >= P) ph = P - 1;
        phase[x] = ph;
        first[x] = (long long)ip - ((T & 1) ? (T - 1) / 2 : T / 2 - 1);
    }
    for (d = 1; d < nd; d++)
        lines *= (size_t)dd[d];

    for (l = 0; l < lines; l++) {
        const unsigned char *src = in;
        unsigned char *dst = out;
        for (d = 1; d < nd; d++) {
            src += (ptrdiff_t)ctr[d] * ss[d];
            dst += (ptrdiff_t)ctr[d] * ds[d];
        }
        for (x = 0; x < out_len; x++) {
            const float *w = f->w + (size_t)phase[x] * (size_t)T;
            long long n0 = first[x];
            int t0 = 0, t1 = T, t;
            double acc = 0.0;
            /* taps outside the input are dropped */
            if (n0 < 0)
                t0 = n0 < -(long long)T ? T : (int)-n0;
            if (n0 + T > in_len)
                t1 = n0 >= in_len ? 0 : (int)(in_len - n0);
            for (t = t0; t < t1; t++)
                acc += (double)w[t] *
                       load(src + (ptrdiff_t)(n0 + t) * ss[0], tin);
            store(dst + (ptrdiff_t)x * ds[0], tout, acc);
        }
        /* next line: odometer over dimensions 1 .. nd-1 */
        for (d = 1; d < nd; d++) {
            if (++ctr[d] < dd[d])
                break;
            ctr[d] = 0;
        }
    }
    vp_free(vpc, first);
    vp_free(vpc, phase);
    vp_free(vpc, ctr);
    return VP_OK;
}

vpResult vpSetFilter(vpContext *vpc, int num_taps, int num_phases,
                     float *weights)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (num_taps < 1 || !is_pow2(num_phases))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* The table stays the application's (read at every vpResample);
     * NULL removes the filter. */
    vpc->filter_weights = weights;
    vpc->filter_taps = num_taps;
    vpc->filter_phases = num_phases;
    return VP_OK;
}

vpResult vpResample(vpContext *vpc, int num_dimens, int *src_dimens,
                    int *dst_dimens, int *src_strides, int *dst_strides,
                    int element_type, void *in_array, void *out_array)
{
    Filter f;
    ptrdiff_t *ss, *ds;
    int d;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (vpc->filter_weights == NULL || vpc->filter_taps < 1 ||
        !is_pow2(vpc->filter_phases))
        return vp_error(vpc, VPERROR_BAD_SIZE);
    if (elem_size(element_type) == 0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (num_dimens < 1 || src_dimens == NULL || dst_dimens == NULL ||
        src_strides == NULL || dst_strides == NULL || in_array == NULL ||
        out_array == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    for (d = 0; d < num_dimens; d++)
        if (src_dimens[d] < 1 || dst_dimens[d] < 1 ||
            (d > 0 && src_dimens[d] != dst_dimens[d]))
            return vp_error(vpc, VPERROR_BAD_VALUE);
    f.taps = vpc->filter_taps;
    f.phases = vpc->filter_phases;
    f.w = vpc->filter_weights;
    ss = vp_alloc(vpc, (size_t)num_dimens * sizeof(*ss), "resample strides");
    ds = vp_alloc(vpc, (size_t)num_dimens * sizeof(*ds), "resample strides");
    if (ss == NULL || ds == NULL) {
        vp_free(vpc, ss);
        vp_free(vpc, ds);
        return vp_error(vpc, VPERROR_NO_MEMORY);
    }
    for (d = 0; d < num_dimens; d++) {
        ss[d] = src_strides[d];
        ds[d] = dst_strides[d];
    }
    r = resample_dim(vpc, &f, num_dimens, src_dimens, dst_dimens, ss, ds,
                     element_type, element_type, in_array, out_array);
    vp_free(vpc, ss);
    vp_free(vpc, ds);
    return r;
}

/* ---------------------------------------------------------------------
 * Filter generators.  num_taps taps span the kernel's support (box 1,
 * linear 2, Gaussian 2, bicubic 4), so more taps stretch the kernel, as
 * downsampling needs.  Phase p stands for the fraction p/num_phases.
 * Each phase is normalized to sum to 1.  num_phases must be a power of
 * two; unlike VolPack 1.0 (which rejects every odd count) 1 is accepted,
 * because the downsampling path asks for it at extreme ratios.
 * ------------------------------------------------------------------- */

typedef double (*kernel_fn)(double x, const double *prm);

static double k_box(double x, const double *prm)
{
    (void)x; (void)prm;
    return 1.0;
}

static double k_linear(double x, const double *prm)
{
    (void)prm;
    x = fabs(x);
    return x < 1.0 ? 1.0 - x : 0.0;
}

static double k_gauss(double x, const double *prm)
{
    if (fabs(x) > 1.0)
        return 0.0;
    return exp(-x * x / (2.0 * prm[0] * prm[0]));
}

/* Mitchell and Netravali's (B, C) cubic. */
static double k_cubic(double x, const double *prm)
{
    const double B = prm[0], C = prm[1];
    x = fabs(x);
    if (x < 1.0)
        return ((12.0 - 9.0 * B - 6.0 * C) * x * x * x +
                (-18.0 + 12.0 * B + 6.0 * C) * x * x + (6.0 - 2.0 * B)) /
               6.0;
    if (x < 2.0)
        return ((-B - 6.0 * C) * x * x * x + (6.0 * B + 30.0 * C) * x * x +
                (-12.0 * B - 48.0 * C) * x + (8.0 * B + 24.0 * C)) /
               6.0;
    return 0.0;
}

/* The generators' argument checks: BAD_SIZE for the table, then
 * BAD_VALUE for the counts. */
static vpResult check_table(int num_taps, int num_phases,
                            const float *weights, int weights_bytes)
{
    /* in double: exact for every product an int size could match, and
     * no overflow for absurd counts */
    double want = (double)num_taps * (double)num_phases * 4.0;
    if (weights == NULL || weights_bytes < 0 ||
        want != (double)weights_bytes)
        return VPERROR_BAD_SIZE;
    if (num_taps < 1 || !is_pow2(num_phases))
        return VPERROR_BAD_VALUE;
    return VP_OK;
}

static void make_table(kernel_fn k, const double *prm, double support,
                       int num_taps, int num_phases, float *weights)
{
    int p, t;

    for (p = 0; p < num_phases; p++) {
        const double frac = (double)p / num_phases;
        float *w = weights + (size_t)p * (size_t)num_taps;
        double sum = 0.0, bestd = HUGE_VAL;
        for (t = 0; t < num_taps; t++) {
            /* signed distance from the output position to tap t, in input
             * samples, then scaled onto the kernel's support */
            double dist = (num_taps & 1)
                              ? t - (num_taps - 1) / 2 + 0.5 - frac
                              : t - num_taps / 2 + 1 - frac;
            double v = k(dist * support / num_taps, prm);
            if (fabs(dist) < bestd)
                bestd = fabs(dist);
            w[t] = (float)v;
            sum += v;
        }
        if (sum > 0.0 && isfinite(sum)) {
            for (t = 0; t < num_taps; t++)
                w[t] = (float)(w[t] / sum);
        } else {
            /* the kernel misses every tap: take the nearest sample (both,
             * halved, when two are equally near, to stay symmetric) */
            int ties = 0;
            for (t = 0; t < num_taps; t++) {
                double dist = (num_taps & 1)
                                  ? t - (num_taps - 1) / 2 + 0.5 - frac
                                  : t - num_taps / 2 + 1 - frac;
                w[t] = fabs(dist) <= bestd + 1e-12 ? 1.0f : 0.0f;
                ties += w[t] != 0.0f;
            }
            for (t = 0; t < num_taps; t++)
                w[t] /= (float)ties;
        }
    }
}

vpResult vpBoxFilter(int num_taps, int num_phases, float *weights,
                     int weights_bytes)
{
    vpResult r = check_table(num_taps, num_phases, weights, weights_bytes);
    if (r == VP_OK)
        make_table(k_box, NULL, 1.0, num_taps, num_phases, weights);
    return r;
}

vpResult vpLinearFilter(int num_taps, int num_phases, float *weights,
                        int weights_bytes)
{
    vpResult r = check_table(num_taps, num_phases, weights, weights_bytes);
    if (r == VP_OK)
        make_table(k_linear, NULL, 2.0, num_taps, num_phases, weights);
    return r;
}

vpResult vpBicubicFilter(double b_value, double c_value, int num_taps,
                         int num_phases, float *weights, int weights_bytes)
{
    double prm[2];
    vpResult r = check_table(num_taps, num_phases, weights, weights_bytes);
    if (r != VP_OK)
        return r;
    if (!isfinite(b_value) || !isfinite(c_value))
        return VPERROR_BAD_VALUE;
    prm[0] = b_value;
    prm[1] = c_value;
    make_table(k_cubic, prm, 4.0, num_taps, num_phases, weights);
    return VP_OK;
}

vpResult vpGaussianFilter(double sigma, int num_taps, int num_phases,
                          float *weights, int weights_bytes)
{
    double prm[1];
    vpResult r = check_table(num_taps, num_phases, weights, weights_bytes);
    if (r != VP_OK)
        return r;
    if (!(sigma > 0.0) || !isfinite(sigma))
        return VPERROR_BAD_VALUE;
    prm[0] = sigma;
    make_table(k_gauss, prm, 2.0, num_taps, num_phases, weights);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * vpResample2D / vpResample3D: separable, X then Y (then Z), with a
 * built-in filter chosen per dimension from the size ratio.
 * ------------------------------------------------------------------- */

typedef struct {
    float *w;
    Filter f;
} OwnedFilter;

static vpResult builtin_filter(int filter_type, int in_len, int out_len,
                               OwnedFilter *of)
{
    double support;
    int taps, phases = 1024, limit = 4;
    size_t bytes;
    vpResult r;
    static const double bspline[2] = { 1.0, 0.0 };
    static const double mitchell[2] = { 1.0 / 3.0, 1.0 / 3.0 };

    of->w = NULL;
    switch (filter_type) {
    case VP_BOX_FILTER: support = 1.0; break;
    case VP_LINEAR_FILTER: support = 2.0; break;
    case VP_GAUSSIAN_FILTER: support = 3.0; break;
    case VP_BSPLINE_FILTER: support = 4.0; break;
    case VP_MITCHELL_FILTER: support = 4.0; break;
    default: return VPERROR_BAD_OPTION;
    }
    if (out_len >= in_len) {
        taps = (int)support;            /* upsampling (or 1:1) */
    } else {
        double t = ceil(support * (double)in_len / (double)out_len - 1e-9);
        if (t > (double)(1 << 24))
            return VPERROR_LIMIT_EXCEEDED;
        taps = (int)t;
        /* phases halve each time the tap count passes a doubled limit;
         * at extreme ratios this reaches 1 phase */
        while (taps > limit && phases > 1) {
            phases /= 2;
            limit *= 2;
        }
    }
    bytes = (size_t)taps * (size_t)phases * sizeof(float);
    if (bytes > INT_MAX)
        return VPERROR_LIMIT_EXCEEDED;
    of->w = vp_alloc(NULL, bytes, "resample filter");
    if (of->w == NULL)
        return VPERROR_NO_MEMORY;
    switch (filter_type) {
    case VP_BOX_FILTER:
        r = vpBoxFilter(taps, phases, of->w, (int)bytes);
        break;
    case VP_LINEAR_FILTER:
        r = vpLinearFilter(taps, phases, of->w, (int)bytes);
        break;
    case VP_GAUSSIAN_FILTER:
        r = vpGaussianFilter(VP_GAUSSIAN_SIGMA, taps, phases, of->w,
                             (int)bytes);
        break;
    case VP_BSPLINE_FILTER:
        r = vpBicubicFilter(bspline[0], bspline[1], taps, phases, of->w,
                            (int)bytes);
        break;
    default:
        r = vpBicubicFilter(mitchell[0], mitchell[1], taps, phases, of->w,
                            (int)bytes);
        break;
    }
    if (r != VP_OK) {
        vp_free(NULL, of->w);
        of->w = NULL;
        return r;
    }
    of->f.taps = taps;
    of->f.phases = phases;
    of->f.w = of->w;
    return VP_OK;
}

/* One separable pass along dimension `dim` of a packed 3-D array (x
 * fastest) of size len[]; the result has olen in that dimension. */
static vpResult pass3(int filter_type, int dim, const int len[3], int olen,
                      int tin, const void *in, int tout, void *out)
{
    const int ein = elem_size(tin), eout = elem_size(tout);
    int sd[3], dd[3], o[3], a, n = 0;
    ptrdiff_t ss[3], ds[3], sst[3], dst[3];
    OwnedFilter of;
    vpResult r;

    r = builtin_filter(filter_type, len[dim], olen, &of);
    if (r != VP_OK)
        return r;
    /* packed strides of the input and the output */
    sst[0] = ein;
    sst[1] = (ptrdiff_t)ein * len[0];
    sst[2] = (ptrdiff_t)ein * len[0] * len[1];
    for (a = 0; a < 3; a++)
        o[a] = a == dim ? olen : len[a];
    dst[0] = eout;
    dst[1] = (ptrdiff_t)eout * o[0];
    dst[2] = (ptrdiff_t)eout * o[0] * o[1];
    /* the resampled dimension goes first */
    sd[n] = len[dim]; dd[n] = olen; ss[n] = sst[dim]; ds[n] = dst[dim]; n++;
    for (a = 0; a < 3; a++) {
        if (a == dim)
            continue;
        sd[n] = dd[n] = len[a];
        ss[n] = sst[a];
        ds[n] = dst[a];
        n++;
    }
    r = resample_dim(NULL, &of.f, 3, sd, dd, ss, ds, tin, tout, in, out);
    vp_free(NULL, of.w);
    return r;
}

static vpResult resample_nd(void *in, const int *ilen, void *out,
                            const int *olen, int nd, int element_type,
                            int filter_type)
{
    int len[3] = { 1, 1, 1 }, d, last;
    void *tmp[2] = { NULL, NULL };
    const void *src = in;
    int tsrc = element_type;
    vpResult r = VP_OK;

    if (elem_size(element_type) == 0)
        return VPERROR_BAD_VALUE;
    switch (filter_type) {
    case VP_BOX_FILTER: case VP_LINEAR_FILTER: case VP_GAUSSIAN_FILTER:
    case VP_BSPLINE_FILTER: case VP_MITCHELL_FILTER:
        break;
    default:
        return VPERROR_BAD_OPTION;
    }
    if (in == NULL || out == NULL)
        return VPERROR_BAD_VALUE;
    for (d = 0; d < nd; d++) {
        if (ilen[d] < 1 || olen[d] < 1)
            return VPERROR_BAD_VALUE;
        len[d] = ilen[d];
    }
    /* every intermediate array must be addressable */
    {
        double worst = 1.0;
        for (d = 0; d < nd; d++)
            worst *= (double)(ilen[d] > olen[d] ? ilen[d] : olen[d]);
        if (worst * 4.0 > (double)PTRDIFF_MAX / 2)
            return VPERROR_LIMIT_EXCEEDED;
    }
    last = nd - 1;
    for (d = 0; d < nd; d++) {
        void *dstp;
        int tdst;
        if (d == last) {
            dstp = out;
            tdst = element_type;
        } else {
            size_t n = 1;
            int a;
            for (a = 0; a < 3; a++)
                n *= (size_t)(a == d ? olen[d] : len[a]);
            dstp = tmp[d & 1] = vp_alloc(NULL, n * sizeof(float),
                                         "resample pass");
            if (dstp == NULL) {
                r = VPERROR_NO_MEMORY;
                break;
            }
            tdst = VP_FLOAT;
        }
        r = pass3(filter_type, d, len, olen[d], tsrc, src, tdst, dstp);
        if (src != in) {
            vp_free(NULL, (void *)src);
            tmp[(d - 1) & 1] = NULL;
        }
        if (r != VP_OK)
            break;
        len[d] = olen[d];
        src = dstp;
        tsrc = tdst;
    }
    vp_free(NULL, tmp[0]);
    vp_free(NULL, tmp[1]);
    return r;
}

vpResult vpResample2D(void *in_array, int in_x, int in_y, void *out_array,
                      int out_x, int out_y, int element_type,
                      int filter_type)
{
    int ilen[2] = { in_x, in_y }, olen[2] = { out_x, out_y };
    return resample_nd(in_array, ilen, out_array, olen, 2, element_type,
                       filter_type);
}

vpResult vpResample3D(void *in_array, int in_x, int in_y, int in_z,
                      void *out_array, int out_x, int out_y, int out_z,
                      int element_type, int filter_type)
{
    int ilen[3] = { in_x, in_y, in_z }, olen[3] = { out_x, out_y, out_z };
    return resample_nd(in_array, ilen, out_array, olen, 3, element_type,
                       filter_type);
}
