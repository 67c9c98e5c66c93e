/*
 * raycast.c: vpRenderRayCast, an image-order ray caster for the raw
 * volume, and the ray-casting side of vpRenderStereo (He and Kaufman
 * 1996, sections 3 and 4; Adelson and Hansen 1994).
 *
 * Geometry.  vp_screen_matrix maps voxel indices to image pixels and a
 * depth s (1 near .. 0 far), exactly the mapping the shear-warp renderer's
 * warp realises, so pixel (x, y) of a ray cast and of a shear-warp render
 * look at the same line.  Every ray of a view takes its samples on one
 * depth grid s_n = s0 - n ds (ds gives d_ray voxels between samples), so
 * sample n of neighbouring rays lies in one plane: the linear
 * re-projection pairs them, and there is no wood-grain from entry points.
 *
 * Classification.  Voxels are classified (classifier tables, product of
 * the lookups, VP_MIN_VOXEL_OPACITY), opacity-corrected for the step
 * (a' = 1-(1-a)^d_ray: the tables give opacity per voxel of path), shaded
 * (lookup tables or callback) and premultiplied once per render into a
 * float volume with a one-voxel transparent border; samples interpolate
 * that trilinearly.  Classify-then-interpolate because the shading fields
 * (a normal index) cannot be interpolated, it is the shear-warp's own
 * order (the images are comparable), interpolating premultiplied colour
 * does not bleed colour from transparent voxels, and shading costs once
 * per voxel instead of once per sample.
 *
 * Stereo.  Re-projection keeps right-eye positions of left samples in
 * fixed point (VP_FIX fractional bits), so pixel assignment, segment ends
 * and interpolation weights are exact integer arithmetic: at angle 0 the
 * disparity is exactly 0 and every method reproduces the left image bit
 * for bit.  Left rays of a scanline run in the order that delivers each
 * right pixel's contributions front to back (the disparity grows with
 * depth, so the order follows its sign).  Segments are merged into the
 * right pixel with "over"; left-eye segment composition reads a segment
 * off the left ray's accumulator while that ray's translucency is at
 * least 1/32 (the one division, by a value that cannot approach 0), and
 * otherwise gives it an accumulator of its own, reset at each segment
 * (cast_ray_segment).  In the middle-eye mode one
 * target eye necessarily receives its contributions back to front; it is
 * composited "under" (the new run in front), which is exact but cannot
 * skip opaque pixels.
 *
 * Empty space.  A grid of EMPTY_B^3 blocks marks the blocks whose samples
 * read only zero voxels (built with the classified volume, so it follows
 * every change of tables or volume); rays jump over them.  Such samples
 * are exactly 0 and every method ignores a 0 sample, so the images are
 * the same bit for bit with and without it (VP_RAYCAST_SKIP_EMPTY).
 */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "vp_internal.h"

#define VP_FIX 24
#define FIX_ONE ((int64_t)1 << VP_FIX)
#define FIX_HALF ((int64_t)1 << (VP_FIX - 1))
/* the largest disparity (pixels) re-projection handles; beyond it the
 * eyes are rendered separately */
#define MAX_DISPARITY 4096.0
/* samples per ray at most (a 1024^3 volume at the smallest step) */
#define MAX_SAMPLES (1 << 22)
/* the per-sample functions are specialised for the two sample sizes
 * (PS = 2: luminance, 4: RGB) by inlining them with a constant PS */
/* empty-space skipping: one flag per EMPTY_B^3 block of padded voxel
 * indices, set when every voxel the block's samples can read (the block
 * and its +1 neighbours) is exactly zero */
#define EMPTY_SHIFT 3
#define EMPTY_B (1 << EMPTY_SHIFT)

/* ---- the classified volume ---- */

typedef struct {
    int dim[3];                 /* xlen, ylen, zlen */
    int PS, CH;                 /* floats per voxel, colour channels */
    ptrdiff_t st[3];            /* float strides of the padded array */
    float *vox;                 /* (xlen+2)(ylen+2)(zlen+2)*PS */
    float minop;
    double maxop;
    float maxop_f;              /* a float is >= maxop iff it is >= this */
    /* empty-space skipping: one byte per cell, 1 = every sample whose
     * trilinear support starts in the cell is exactly zero; NULL: off */
    unsigned char *empty;
    double ulim[3];             /* dim + 1: padded indices below it */
    int edim[3];
    ptrdiff_t est[3];
} RcVolume;

static void volume_free(vpContext *vpc, RcVolume *V)
{
    vp_free(vpc, V->vox);
    vp_free(vpc, V->empty);
    V->vox = NULL;
    V->empty = NULL;
}

/* A non-zero voxel at padded index (x, y, z) is read by the samples
 * whose support starts at index - 1 or index: mark those cells. */
static void mark_cells(RcVolume *V, int x, int y, int z)
{
    const int v[3] = { x, y, z };
    int lo[3], a, cx, cy, cz;
    for (a = 0; a < 3; a++) {
        lo[a] = v[a] > 0 ? (v[a] - 1) >> EMPTY_SHIFT : 0;
    }
    for (cz = lo[2]; cz <= z >> EMPTY_SHIFT && cz < V->edim[2]; cz++)
        for (cy = lo[1]; cy <= y >> EMPTY_SHIFT && cy < V->edim[1]; cy++)
            for (cx = lo[0]; cx <= x >> EMPTY_SHIFT && cx < V->edim[0];
                 cx++)
                V->empty[cz * V->est[2] + cy * V->est[1] + cx] = 0;
}

static vpResult build_volume(vpContext *vpc, double step, RcVolume *V)
{
    const int CH = vpc->color_channels, PS = CH + 1;
    const size_t px = (size_t)vpc->xlen + 2, py = (size_t)vpc->ylen + 2,
                 pz = (size_t)vpc->zlen + 2;
    const unsigned char *raw = vpc->raw_voxels;
    const float thr = (float)vpc->min_opacity;
    int x, y, z, c;
    size_t n;

    memset(V, 0, sizeof(*V));
    V->dim[0] = vpc->xlen;
    V->dim[1] = vpc->ylen;
    V->dim[2] = vpc->zlen;
    V->PS = PS;
    V->CH = CH;
    V->st[0] = PS;
    V->st[1] = (ptrdiff_t)(px * PS);
    V->st[2] = (ptrdiff_t)(px * py * PS);
    V->minop = (float)vpc->min_opacity;
    V->maxop = vp_ray_cutoff(vpc->max_opacity);
    /* the smallest float not below maxop: float opacities compare with it
     * exactly as with maxop, without a conversion per compare */
    V->maxop_f = vp_float_at_least(V->maxop);
    n = px * py * pz;           /* at most 1026^3: no overflow in 64 bits */
    if (n > SIZE_MAX / sizeof(float) / PS)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    V->vox = vp_calloc(vpc, n * PS * sizeof(float), "ray-cast volume");
    if (V->vox == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    /* a zero sample is skipped by every method only when the opacity
     * threshold is not negative (VP_MIN_VOXEL_OPACITY may be -1): only
     * then is skipping it invisible */
    if (vpc->raycast_skip_empty && V->minop >= 0.0f) {
        size_t ne;
        for (c = 0; c < 3; c++) {
            V->edim[c] = (V->dim[c] >> EMPTY_SHIFT) + 1;
            V->ulim[c] = V->dim[c] + 1.0;
        }
        V->est[0] = 1;
        V->est[1] = V->edim[0];
        V->est[2] = (ptrdiff_t)V->edim[0] * V->edim[1];
        ne = (size_t)V->est[2] * V->edim[2];
        V->empty = vp_alloc(vpc, ne, "ray-cast empty cells");
        if (V->empty == NULL) {
            volume_free(vpc, V);
            return vp_error(vpc, VPERROR_NO_MEMORY);
        }
        memset(V->empty, 1, ne);
    }
    for (z = 0; z < vpc->zlen; z++)
        for (y = 0; y < vpc->ylen; y++) {
            const unsigned char *p = raw + (ptrdiff_t)z * vpc->zstride +
                                     (ptrdiff_t)y * vpc->ystride;
            float *o = V->vox + (size_t)(z + 1) * V->st[2] +
                       (size_t)(y + 1) * V->st[1] + PS;
            for (x = 0; x < vpc->xlen; x++, p += vpc->xstride, o += PS) {
                float op = (float)vp_voxel_opacity(vpc, p), sh[3];
                double a;
                if (!(op > thr) || !(op > 0.0f))
                    continue;   /* transparent (also NaN tables) */
                if (op > 1.0f)
                    op = 1.0f;
                a = step == 1.0 ? op : 1.0 - pow(1.0 - op, step);
                vp_shade_raw_voxel(vpc, p, sh);
                for (c = 0; c < CH; c++)
                    o[c] = (float)(sh[c] * a);
                o[CH] = (float)a;
                if (V->empty != NULL) {
                    int nz = 0;
                    for (c = 0; c < PS; c++)
                        nz |= !(o[c] == 0.0f);  /* NaN counts */
                    if (nz)
                        mark_cells(V, x + 1, y + 1, z + 1);
                }
            }
        }
    return VP_OK;
}

/* The padded voxel index and fractions of voxel position (px, py, pz);
 * sample() and the empty-space test both use it, so they agree on which
 * voxels a sample reads. */
static inline void sample_index(const RcVolume *V, double px, double py,
                                double pz, int *i, float *f)
{
    const double u[3] = { px + 1.0, py + 1.0, pz + 1.0 };
    int a;
    /* clamped into the padded array: rounding at the box faces must not
     * reach outside it (the border is transparent, so this is exact) */
    for (a = 0; a < 3; a++) {
        double v = u[a], hi = V->dim[a] + 1.0;
        if (!(v >= 0.0)) v = 0.0;
        if (v > hi) v = hi;
        i[a] = (int)v;
        if (i[a] > V->dim[a]) i[a] = V->dim[a];
        f[a] = (float)(v - i[a]);
    }
}

/* Trilinear sample at voxel position (px, py, pz); c[CH] is the opacity. */
static FORCE_INLINE void sample(const RcVolume *V, double px, double py,
                                double pz, float *c, const int PS)
{
    int i[3], ch;
    float f[3];
    const float *p;
    sample_index(V, px, py, pz, i, f);
    p = V->vox + i[2] * V->st[2] + i[1] * V->st[1] + i[0] * V->st[0];
    {
        const ptrdiff_t sx = V->st[0], sy = V->st[1], sz = V->st[2];
        for (ch = 0; ch < PS; ch++) {
            const float *q = p + ch;
            float c00 = q[0] + f[0] * (q[sx] - q[0]);
            float c10 = q[sy] + f[0] * (q[sy + sx] - q[sy]);
            float c01 = q[sz] + f[0] * (q[sz + sx] - q[sz]);
            float c11 = q[sz + sy] + f[0] * (q[sz + sy + sx] - q[sz + sy]);
            float c0 = c00 + f[1] * (c10 - c00);
            float c1 = c01 + f[1] * (c11 - c01);
            c[ch] = c0 + f[2] * (c1 - c0);
        }
    }
}

/* ---- one view's rays ---- */

typedef struct {
    vpMatrix4 vm, inv;          /* voxel -> (x, y, s) and back */
    double s0, ds;              /* sample n at depth s0 - n ds */
    double step[3];             /* voxel-space move per sample */
    double istep[3];            /* 1/|step|, 0 for a 0 step */
    int nmax;                   /* samples on the depth grid */
    float *dcf;                 /* nmax depth-cue factors, or NULL */
} RcEye;

static vpResult eye_setup(vpContext *vpc, const vpMatrix4 vm, double step,
                          RcEye *E)
{
    double s_lo = INFINITY, s_hi = -INFINITY, len;
    const double dims[3] = { vpc->xlen, vpc->ylen, vpc->zlen };
    int c, r, q;

    memset(E, 0, sizeof(*E));
    for (r = 0; r < 4; r++)
        for (c = 0; c < 4; c++)
            if (!isfinite(vm[r][c]))
                return vp_error(vpc, VPERROR_SINGULAR);
    if (fabs(vm[3][0]) > VP_EPS || fabs(vm[3][1]) > VP_EPS ||
        fabs(vm[3][2]) > VP_EPS || fabs(vm[3][3] - 1.0) > VP_EPS)
        return vp_error(vpc, VPERROR_BAD_OPTION);  /* perspective */
    vp_matrix_copy(E->vm, vm);
    if (vp_matrix_invert(E->inv, vm) != VP_OK)
        return vp_error(vpc, VPERROR_SINGULAR);
    /* the depth range of the padded box, where samples can be non-zero */
    for (q = 0; q < 8; q++) {
        double p[3], s = vm[2][3];
        for (c = 0; c < 3; c++) {
            p[c] = (q >> c) & 1 ? dims[c] : -1.0;
            s += vm[2][c] * p[c];
        }
        if (s < s_lo) s_lo = s;
        if (s > s_hi) s_hi = s;
    }
    len = sqrt(E->inv[0][2] * E->inv[0][2] + E->inv[1][2] * E->inv[1][2] +
               E->inv[2][2] * E->inv[2][2]);
    if (!(len > 0.0) || !isfinite(len))
        return vp_error(vpc, VPERROR_SINGULAR);
    E->ds = step / len;
    E->s0 = s_hi;
    for (c = 0; c < 3; c++) {
        E->step[c] = -E->ds * E->inv[c][2];
        E->istep[c] = E->step[c] != 0.0 ? 1.0 / fabs(E->step[c]) : 0.0;
    }
    {
        double n = (s_hi - s_lo) / E->ds + 2.0;
        if (!(n <= MAX_SAMPLES))
            return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
        E->nmax = (int)n;
    }
    if (vpc->dc_enable) {
        int n;
        E->dcf = vp_alloc(vpc, (size_t)E->nmax * sizeof(float),
                          "ray-cast depth cue");
        if (E->dcf == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        /* as the brute-force renderer: the fog of the sample's depth,
         * depths beyond the far plane counting as the far plane */
        for (n = 0; n < E->nmax; n++) {
            double s = E->s0 - n * E->ds;
            if (s < 0.0)
                s = 0.0;
            E->dcf[n] = (float)(vpc->dc_front_factor *
                                exp(-vpc->dc_density * (1.0 - s)));
        }
    }
    return VP_OK;
}

static void eye_free(vpContext *vpc, RcEye *E)
{
    vp_free(vpc, E->dcf);
    E->dcf = NULL;
}

/* Start (voxel position of sample 0) and the sample range [*nb, *ne) of
 * the ray through pixel (x, y) that lies inside the padded box. */
static void ray_setup(const RcEye *E, const RcVolume *V, int x, int y,
                      double *b, int *nb, int *ne)
{
    double lo = 0.0, hi = E->nmax;
    int a;
    for (a = 0; a < 3; a++) {
        const double d = E->step[a];
        b[a] = E->inv[a][0] * x + E->inv[a][1] * y + E->inv[a][2] * E->s0 +
               E->inv[a][3];
        if (d == 0.0) {
            if (!(b[a] > -1.0 && b[a] < V->dim[a]))
                hi = -1.0;
        } else {
            double t0 = (-1.0 - b[a]) / d, t1 = (V->dim[a] - b[a]) / d;
            if (t0 > t1) { double t = t0; t0 = t1; t1 = t; }
            if (t0 > lo) lo = t0;
            if (t1 < hi) hi = t1;
        }
    }
    if (!(lo < hi)) {           /* also NaN */
        *nb = *ne = 0;
        return;
    }
    *nb = (int)ceil(lo);
    *ne = (int)floor(hi) + 1;
    if (*ne > E->nmax) *ne = E->nmax;
    if (*nb > *ne) *nb = *ne;
}

/* The sample n of a ray: premultiplied, depth-cued colour and opacity. */
static FORCE_INLINE void ray_sample(const RcEye *E, const RcVolume *V,
                                    const double *b, int n, float *c,
                                    const int PS)
{
    int ch;
    sample(V, b[0] + n * E->step[0], b[1] + n * E->step[1],
           b[2] + n * E->step[2], c, PS);
    if (E->dcf != NULL)
        for (ch = 0; ch < V->CH; ch++)
            c[ch] *= E->dcf[n];
}

/* The empty-space cell of sample n of a ray, or -1 if it is not empty.
 * The index is sample_index()'s (the same expressions) without its
 * clamps: a sample whose index would be clamped is reported non-empty,
 * and so is simply taken. */
static inline ptrdiff_t empty_cell(const RcEye *E, const RcVolume *V,
                                   const double *b, int n)
{
    ptrdiff_t cell = 0;
    int a;
    for (a = 0; a < 3; a++) {
        const double u = (b[a] + n * E->step[a]) + 1.0;
        int i;
        if (!(u >= 0.0 && u < V->ulim[a]))
            return -1;
        i = (int)u;
        cell += (ptrdiff_t)(i >> EMPTY_SHIFT) * V->est[a];
    }
    return V->empty[cell] ? cell : -1;
}

/* The first sample m >= n (m <= ne) that may be non-zero: samples n..m-1
 * read only zero voxels, so each is exactly 0 and every method skips it
 * (nothing else changes: skipping them is invisible).  *check is set to a
 * sample after m before which the test need not be repeated (m's cell
 * reaches at least that far, or m's cell is not empty: either way only
 * samples that will be taken follow).  A cell's far end is estimated and,
 * for skipping, checked with the sampling's own index arithmetic: the
 * index is monotonic in n along each axis, so two samples in one cell
 * enclose only samples in that cell. */
static int empty_until(const RcEye *E, const RcVolume *V, const double *b,
                       int n, int ne, int *check)
{
    while (n < ne) {
        const ptrdiff_t cell = empty_cell(E, V, b, n);
        double last = (double)ne;
        int a, m;
        for (a = 0; a < 3; a++) {
            const double d = E->step[a];
            const double u = b[a] + n * d + 1.0;
            double lo, t;
            if (!(u >= 0.0 && u < V->ulim[a])) {
                last = 0.0;     /* outside (rounding): no estimate */
                break;
            }
            lo = (double)(((int)u >> EMPTY_SHIFT) * EMPTY_B);
            if (d > 0.0)
                t = (lo + EMPTY_B - u) * E->istep[a];
            else if (d < 0.0)
                t = (u - lo) * E->istep[a];
            else
                continue;
            if (t < last)
                last = t;
        }
        /* the last sample before the estimated exit (floor(last) unless
         * last is a whole number, when the check below steps back one) */
        m = last < (double)(ne - n) ? n + (int)last : ne - 1;
        if (cell < 0) {
            /* not empty: no test is needed before the cell's end */
            *check = m > n ? m : n + 1;
            return n;
        }
        if (m > n && empty_cell(E, V, b, m) != cell)
            m--;                /* rounding at the exit */
        if (m > n && empty_cell(E, V, b, m) == cell)
            n = m + 1;
        else
            n++;
    }
    *check = ne;
    return ne;
}

/* acc = acc over c: the one compositing step of every image. */
static FORCE_INLINE void over(float *acc, const float *c, const int PS)
{
    const float t = 1.0f - acc[PS - 1];
    int ch;
    for (ch = 0; ch < PS; ch++)
        acc[ch] += c[ch] * t;
}

/* acc = c over acc: a contribution in front of what acc holds. */
static FORCE_INLINE void under(float *acc, const float *c, const int PS)
{
    const float t = 1.0f - c[PS - 1];
    int ch;
    for (ch = 0; ch < PS; ch++)
        acc[ch] = c[ch] + acc[ch] * t;
}

/* Output conversion as the warp's: truncation, clamped to 0..255. */
static inline unsigned char to_byte(float x)
{
    if (!(x > 0.0f)) return 0;
    if (x >= 255.0f) return 255;
    return (unsigned char)(int)x;
}

static void store_pixel(unsigned char *out, int type, int CH, const float *p)
{
    const float a = p[CH] * 255.0f;
    switch (type) {
    case VP_ALPHA: out[0] = to_byte(a); break;
    case VP_LUMINANCE: out[0] = to_byte(p[0]); break;
    case VP_LUMINANCEA: out[0] = to_byte(p[0]); out[1] = to_byte(a); break;
    case VP_RGB:
        out[0] = to_byte(p[0]); out[1] = to_byte(p[1]); out[2] = to_byte(p[2]);
        break;
    case VP_RGBA:
        out[0] = to_byte(p[0]); out[1] = to_byte(p[1]); out[2] = to_byte(p[2]);
        out[3] = to_byte(a);
        break;
    case VP_BGR:
        out[0] = to_byte(p[2]); out[1] = to_byte(p[1]); out[2] = to_byte(p[0]);
        break;
    default: /* VP_ABGR */
        out[0] = to_byte(a); out[1] = to_byte(p[2]); out[2] = to_byte(p[1]);
        out[3] = to_byte(p[0]);
        break;
    }
}

/* A row of accumulators (PS floats each) into pixels: store_pixel, with
 * the common types' loops specialised (the target eyes' final pass) */
static void store_row(unsigned char *out, int bpp, int type, int CH,
                      const float *p, int PS, int n)
{
    int i;
    if (type == VP_LUMINANCE && bpp == 1) {
        for (i = 0; i < n; i++)
            out[i] = to_byte(p[(size_t)i * PS]);
    } else if (type == VP_RGB && bpp == 3 && CH == 3) {
        for (i = 0; i < n; i++, out += 3, p += PS) {
            out[0] = to_byte(p[0]);
            out[1] = to_byte(p[1]);
            out[2] = to_byte(p[2]);
        }
    } else {
        for (i = 0; i < n; i++)
            store_pixel(out + (size_t)i * bpp, type, CH, p + (size_t)i * PS);
    }
}

/* ---- a whole render: one rendered eye, up to two re-projected ones ---- */

typedef struct {
    long long lcomp;            /* samples into the rendered eye */
    long long tcomp[2];         /* composites into each target */
    long long rays, term, samples, skipped;
} RcCount;

/* A re-projection target: an eye that receives the rendered rays'
 * samples.  Its pixel for sample n of the ray at column x is
 * x + floor((d0(x, y) + n dx + 1/2)), in VP_FIX fixed point. */
typedef struct {
    double t[2][4];             /* rendered (x, y, s) -> target (x, y) */
    int64_t dx;                 /* disparity change per sample */
    int fwd;                    /* contributions arrive front to back */
    float *img;                 /* W*H*PS accumulators */
} RcTarget;

typedef struct {
    vpContext *vpc;
    const RcVolume *V;
    const RcEye *E;             /* the rendered view */
    int method, ntargets;
    RcTarget tg[2];
    int W, H, PS, CH;
    int x0, x1, dir;            /* columns cast, scan direction */
    /* direct output of the rendered eye: bytes or accumulators */
    unsigned char *image;
    size_t scan;
    int bpp, type;
    int direct;                 /* the rendered view is an output eye */
    /* per part */
    float *scratch;             /* linear: 2 * nmax * PS floats per part */
    int *ivs;                   /* linear: 2 * (nmax + 4) ints per part:
                                   at most (nmax + 1) / 2 runs of taken
                                   samples, and the one behind the
                                   termination point */
    RcCount cnt[VP_MAX_THREADS];
    int nparts;
} RcJob;

static inline int64_t ceildiv(int64_t a, int64_t b)
{
    return a >= 0 ? (a + b - 1) / b : -((-a) / b);
}

/* llround(d) (halves away from zero), without the libm call that cost
 * as much as the rest of a right ray's setup: d - trunc(d) is exact */
static inline int64_t round_fix(double d)
{
    int64_t t;
    double r;
    if (!(fabs(d) < 0x1p62))
        return (int64_t)llround(d);
    t = (int64_t)d;
    r = d - (double)t;
    if (r >= 0.5)
        t++;
    else if (r <= -0.5)
        t--;
    return t;
}

static inline int64_t target_d0(const RcTarget *T, const RcEye *E, int x,
                                int y)
{
    double d = T->t[0][0] * x + T->t[0][1] * y + T->t[0][2] * E->s0 +
               T->t[0][3] - x;
    return round_fix(d * (double)FIX_ONE);
}

/* floor(a / 2^VP_FIX), floor(a / 2^VP_FIX) rounded up: shifts, as every
 * compiler this library supports shifts signed values arithmetically
 * (ceildiv above is for the general divisors) */
static inline int64_t fix_floor(int64_t a)
{
    return a >> VP_FIX;
}

static inline int64_t fix_ceil(int64_t a)
{
    return (a + FIX_ONE - 1) >> VP_FIX;
}

static inline int target_col(int x, int64_t d0, int64_t dx, int n)
{
    return x + (int)fix_floor(d0 + n * dx + FIX_HALF);
}

/* First sample after n whose target column differs from n's. */
static inline int64_t next_change(int64_t d0, int64_t dx, int n)
{
    const int64_t c = fix_floor(d0 + n * dx + FIX_HALF);
    if (dx > 0)
        return ceildiv((c + 1) * FIX_ONE - (d0 + FIX_HALF), dx);
    if (dx < 0)
        return ceildiv(d0 + FIX_HALF - c * FIX_ONE + 1, -dx);
    return INT64_MAX;
}

/* An open run of one ray's samples on one target pixel. */
typedef struct {
    int col;                    /* INT_MIN: none */
    int dead;                   /* front to back: the pixel is (or would
                                   be) opaque, or off the image */
    float base;                 /* front to back: the pixel's opacity */
    int64_t end;                /* segment: first sample of the next */
    float acc[4];
} RcRun;

static FORCE_INLINE void run_flush(const RcJob *J, const RcTarget *T,
                                   RcRun *r, int y, RcCount *k, int e,
                                   const int PS)
{
    if (r->col != INT_MIN && !r->dead && r->col >= 0 && r->col < J->W &&
        r->acc[PS - 1] > 0.0f) {
        float *px = T->img + ((size_t)y * J->W + r->col) * PS;
        if (!T->fwd) {
            under(px, r->acc, PS);
            k->tcomp[e]++;
        } else if (px[PS - 1] < J->V->maxop) {
            over(px, r->acc, PS);
            k->tcomp[e]++;
        } else {
            k->skipped++;
        }
    }
    r->col = INT_MIN;
}

static FORCE_INLINE void run_open(const RcJob *J, const RcTarget *T,
                                  RcRun *r, int col, int y, RcCount *k,
                                  const int PS)
{
    int ch;
    r->col = col;
    r->dead = 0;
    r->base = 0.0f;
    for (ch = 0; ch < PS; ch++)
        r->acc[ch] = 0.0f;
    if (T->fwd) {
        if (col < 0 || col >= J->W) {
            r->dead = 1;
        } else {
            r->base = T->img[((size_t)y * J->W + col) * PS + PS - 1];
            if (r->base >= J->V->maxop) {
                r->dead = 1;
                k->skipped++;
            }
        }
    }
}

/* Adds a sample to a run.  Front to back, a run whose merge would make
 * its pixel opaque is merged at once and the rest of its samples are
 * dropped, as the right ray itself would stop there (the test is the
 * merge's own arithmetic, so an exact eye stops where it would). */
static FORCE_INLINE void run_add(const RcJob *J, const RcTarget *T,
                                 RcRun *r, const float *c, int y, RcCount *k,
                                 int e, const int PS)
{
    if (r->dead)
        return;
    over(r->acc, c, PS);
    if (T->fwd && r->base + r->acc[PS - 1] * (1.0f - r->base) >=
                      J->V->maxop) {
        const int col = r->col;
        run_flush(J, T, r, y, k, e, PS);
        r->col = col;
        r->dead = 1;
    }
}

/* Behind the left ray's termination point (left-eye mode, one target
 * composited front to back), from sample n of row y's ray x: the ray
 * goes on for the right eye only, sample by sample into the right pixel
 * so that it stops on its own; the right pixel is found once per stretch
 * of samples that land on it, and stretches whose pixel is opaque or off
 * the image (where row + col would already be undefined: fuzz_render
 * found it, test/corpus/render-raycast-offrow.rnd) are jumped over. */
static FORCE_INLINE void feed_behind(const RcJob *J, const double *b, int x,
                                     int y, int64_t d0, int n, int ne,
                                     int check,
                                     const int PS, long long *samples,
                                     long long *tcomp, long long *skipped)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const int64_t dx = J->tg[0].dx;
    const int W = J->W;
    const float minop = V->minop, maxop = V->maxop_f;
    float *const row = J->tg[0].img + (size_t)y * W * PS;
    float c[4];
    while (n < ne) {
        const int col = target_col(x, d0, dx, n);
        const int64_t m64 = next_change(d0, dx, n);
        const int m = m64 >= ne ? ne : (int)m64;
        float *const q = col >= 0 && col < W ? row + (size_t)col * PS : NULL;
        if (q == NULL) {
            n = m;
            continue;
        }
        while (n < m) {
            if (q[PS - 1] >= maxop) {
                (*skipped)++;
                n = m;
                break;
            }
            if (V->empty != NULL && n >= check) {
                const int e = empty_until(E, V, b, n, ne, &check);
                if (e > n) {
                    n = e;
                    continue;
                }
            }
            ray_sample(E, V, b, n, c, PS);
            (*samples)++;
            if (c[PS - 1] > minop) {
                over(q, c, PS);
                (*tcomp)++;
            }
            n++;
        }
    }
}

/* Point or segment re-projection (and the plain ray cast: no targets);
 * inlined with a constant nt, so that the plain ray cast carries no
 * stereo code (left-eye segment composition has its own loop below). */
static FORCE_INLINE void cast_ray_reproject(RcJob *J, int x, int y,
                                            RcCount *k, const int PS,
                                            const int nt)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const int segment = J->method == VP_RAYCAST_SEGMENT;
    const int inside = x >= 0 && x < J->W && y >= 0 && y < J->H;
    double b[3];
    int nb, ne, n, e, ch, check = INT_MIN;
    float acc[4] = { 0.0f, 0.0f, 0.0f, 0.0f }, c[4];
    int64_t d0[2] = { 0, 0 };
    RcRun run[2];

    ray_setup(E, V, x, y, b, &nb, &ne);
    if (nb < ne && inside)
        k->rays++;
    for (e = 0; e < nt; e++) {
        d0[e] = target_d0(&J->tg[e], E, x, y);
        run[e].col = INT_MIN;
        run[e].end = INT64_MIN;
    }
    /* in front of the termination point (the middle eye has no image of
     * its own: its rays never stop) */
    for (n = nb; n < ne; n++) {
        int lterm = 0;
        if (V->empty != NULL && n >= check) {
            const int m = empty_until(E, V, b, n, ne, &check);
            if (m > n) {
                n = m - 1;
                continue;
            }
        }
        ray_sample(E, V, b, n, c, PS);
        k->samples++;
        if (!(c[PS - 1] > V->minop))
            continue;
        if (J->direct) {
            over(acc, c, PS);
            if (inside)
                k->lcomp++;
            lterm = acc[PS - 1] >= V->maxop;
        }
        for (e = 0; e < nt; e++) {
            RcTarget *T = &J->tg[e];
            if (segment) {
                if (n >= run[e].end) {
                    run_flush(J, T, &run[e], y, k, e, PS);
                    run_open(J, T, &run[e], target_col(x, d0[e], T->dx, n),
                             y, k, PS);
                    run[e].end = next_change(d0[e], T->dx, n);
                }
                run_add(J, T, &run[e], c, y, k, e, PS);
            } else if (T->fwd) {
                const int col = target_col(x, d0[e], T->dx, n);
                float *px;
                if (col < 0 || col >= J->W)
                    continue;
                px = T->img + ((size_t)y * J->W + col) * PS;
                if (px[PS - 1] >= V->maxop) {
                    k->skipped++;
                    continue;
                }
                over(px, c, PS);
                k->tcomp[e]++;
            } else {
                /* back to front: one run per pixel, merged "under" */
                const int col = target_col(x, d0[e], T->dx, n);
                if (col != run[e].col) {
                    run_flush(J, T, &run[e], y, k, e, PS);
                    run_open(J, T, &run[e], col, y, k, PS);
                }
                run_add(J, T, &run[e], c, y, k, e, PS);
            }
        }
        if (lterm) {
            if (inside)
                k->term++;
            break;
        }
    }
    for (e = 0; e < nt; e++)
        run_flush(J, &J->tg[e], &run[e], y, k, e, PS);
    /* behind it (left-eye mode: one target, front to back): the left ray
     * goes on for the right eye only, sample by sample so that the right
     * pixel stops on its own, jumping over segments whose right pixel is
     * already opaque (or off the image) */
    if (nt == 1 && n < ne) {
        long long samples = 0, tcomp = 0, skipped = 0;
        feed_behind(J, b, x, y, d0[0], n + 1, ne, check, PS, &samples, &tcomp,
                    &skipped);
        k->samples += samples;
        k->tcomp[0] += tcomp;
        k->skipped += skipped;
    }
    if (inside) {
        if (J->image != NULL)
            store_pixel(J->image + (size_t)y * J->scan + (size_t)x * J->bpp,
                        J->type, J->CH, acc);
    }
    (void)ch;
}

/* Left-eye segment composition (VP_RAYCAST_SEGMENT, one target composited
 * front to back).  A left sample's right pixel is a step function of its
 * index, so the ray is cut into stretches of samples that share a right
 * pixel; a stretch's composited samples are that pixel's segment.
 *
 * While the left ray's opacity is below SEG_DIFF_MAX the per-sample loop
 * is the mono cast's own, with no second accumulator: a segment is read
 * off the left accumulator when it is merged, C_seg = (C_end - C_start) /
 * (1 - A_start) and A_seg likewise (the left ray composites exactly the
 * samples the segment holds).  That divides by the left ray's
 * translucency at the segment's start, which is at least 1 - SEG_DIFF_MAX
 * here, never by a t_in that can approach 0 as the paper's eq. 7-8 do;
 * the difference's rounding is then at most about m eps / (1 -
 * SEG_DIFF_MAX) of full scale after m samples, under 1e-3 of an 8-bit
 * level for the longest rays.  The test that a merge would make the right
 * pixel opaque folds into the left ray's own termination test: the
 * segment's merge reaches maxop exactly when the left opacity reaches
 * A_start + (maxop - base) / (1 - base) (1 - A_start).  A ray that goes on
 * past SEG_DIFF_MAX (VP_MAX_RAY_OPACITY above it) accumulates its
 * remaining segments sample by sample.  Behind the termination point the
 * right pixel is found once per stretch, the samples still composited one
 * by one (feed_behind). */
#define SEG_DIFF_MAX (1.0f - 1.0f / 32.0f)

/* Merges the segment read off the left accumulator (acc now, acc0 at the
 * segment's start, when its opacity was below SEG_DIFF_MAX) into px. */
static FORCE_INLINE void seg_diff_merge(float *px, const float *acc,
                                        const float *acc0, long long *tcomp,
                                        const int PS)
{
    const float inv0 = 1.0f / (1.0f - acc0[PS - 1]);
    float s[4];
    int ch;
    for (ch = 0; ch < PS; ch++)
        s[ch] = (acc[ch] - acc0[ch]) * inv0;
    if (s[PS - 1] > 0.0f) {
        over(px, s, PS);
        (*tcomp)++;
    }
}

/* The pixel of column col of a right-image row that a segment opening
 * there can feed: NULL if col is off the image or the pixel is opaque
 * (counted in *skipped); *base is its opacity (0 off the image). */
static FORCE_INLINE float *seg_pixel(float *row, int col, int W, float maxop,
                                     float *base, long long *skipped,
                                     const int PS)
{
    float *q;
    *base = 0.0f;
    if (col < 0 || col >= W)
        return NULL;
    q = row + (size_t)col * PS;
    *base = q[PS - 1];
    if (*base >= maxop) {
        (*skipped)++;
        return NULL;
    }
    return q;
}

/* The head of cast_ray_segment's two sample loops: sample n of the left
 * ray composited into acc, or the loop continued over empty space or a
 * transparent sample.  A macro, not a function: the inlined function
 * (n, check and the counters through pointers) cost 0.9 M more
 * instructions per pair on the field (callgrind). */
#define LEFT_SAMPLE()                                                      \
    if (V->empty != NULL && n >= check) {                                  \
        const int m_ = empty_until(E, V, b, n, ne, &check);                \
        if (m_ > n) {                                                      \
            n = m_ - 1;                                                    \
            continue;                                                      \
        }                                                                  \
    }                                                                      \
    ray_sample(E, V, b, n, c, PS);                                         \
    samples++;                                                             \
    if (!(c[PS - 1] > minop))                                              \
        continue;                                                          \
    over(acc, c, PS);                                                      \
    lcomp++

static FORCE_INLINE void cast_ray_segment(RcJob *J, int x, int y, RcCount *k,
                                          const int PS)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const RcTarget *T = &J->tg[0];
    const int inside = x >= 0 && x < J->W && y >= 0 && y < J->H;
    const float minop = V->minop, maxop = V->maxop_f;
    /* the left opacity at which the per-sample loop stops without a
     * segment to merge: termination, or the end of the difference part */
    const float thr_left = maxop < SEG_DIFF_MAX ? maxop : SEG_DIFF_MAX;
    const int64_t dx = T->dx;
    const int W = J->W;
    float *const row = T->img + (size_t)y * W * PS;
    double b[3];
    int nb, ne, n, ch, check = INT_MIN, lterm = 0, slow = 0;
    float acc[4] = { 0.0f, 0.0f, 0.0f, 0.0f }, c[4];
    /* the open segment: its pixel (NULL: none, or it takes nothing), the
     * pixel's opacity when it opened; in the difference part the left
     * accumulator at its start and the left opacity that makes its merge
     * opaque; in the per-sample part the segment's own accumulator */
    float *px = NULL, base = 0.0f, omb = 1.0f;
    float acc0[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
    float thr_seg = INFINITY, thr = -INFINITY;
    float sacc[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
    int seg_end = INT_MIN, pending = 1, lim;
    long long lcomp = 0, tcomp = 0, skipped = 0, samples = 0;
    int64_t d0;

    ray_setup(E, V, x, y, b, &nb, &ne);
    if (nb < ne && inside)
        k->rays++;
    d0 = target_d0(T, E, x, y);
    if (!inside && nb < ne) {
        /* a ray outside the left image feeds only the right one: samples
         * behind the last that lands on it change nothing (the right
         * column is monotonic in n, so they are all behind one bound) */
        const int cz = target_col(x, d0, dx, ne - 1);
        if (cz < 0 || cz >= W) {
            const int low = cz < 0;
            const int ca = target_col(x, d0, dx, nb);
            int lo = nb, hi = ne - 1;   /* the first one off that side */
            if (low ? ca < 0 : ca >= W)
                return;
            while (hi - lo > 1) {
                const int mid = lo + (hi - lo) / 2;
                const int cm = target_col(x, d0, dx, mid);
                if (low ? cm < 0 : cm >= W)
                    hi = mid;
                else
                    lo = mid;
            }
            ne = hi;
        }
    }
    /* the difference part: lim is the open segment's end, or the ray's
     * while none is open (the first composited sample then opens one:
     * thr is below every opacity, and acc0 is still acc before it) */
    lim = ne;
    n = nb;
    while (n < ne) {
        for (; n < lim; n++) {
            LEFT_SAMPLE();
            if (acc[PS - 1] >= thr)
                break;
        }
        if (n >= lim) {
            /* the segment's end (or the ray's) */
            if (px != NULL)
                seg_diff_merge(px, acc, acc0, &tcomp, PS);
            px = NULL;
            pending = 1;
            lim = ne;
            thr = -INFINITY;
            for (ch = 0; ch < PS; ch++)
                acc0[ch] = acc[ch];
            continue;
        }
        if (pending) {
            /* sample n opens the segment of its right pixel */
            const int col = target_col(x, d0, dx, n);
            const int64_t m = next_change(d0, dx, n);
            pending = 0;
            lim = m >= ne ? ne : (int)m;
            thr = thr_left;
            thr_seg = INFINITY;
            px = seg_pixel(row, col, W, maxop, &base, &skipped, PS);
            if (px != NULL) {
                thr_seg = acc0[PS - 1] + (maxop - base) / (1.0f - base) *
                                             (1.0f - acc0[PS - 1]);
                if (thr_seg < thr)
                    thr = thr_seg;
            }
        }
        /* sample n reached a threshold */
        if (px != NULL && acc[PS - 1] >= thr_seg) {
            /* this merge makes the pixel opaque: the right ray would stop
             * here, so the segment's other samples are dropped */
            seg_diff_merge(px, acc, acc0, &tcomp, PS);
            px = NULL;
            thr = thr_left;
        }
        if (acc[PS - 1] >= maxop) {
            lterm = 1;
            break;
        }
        n++;
        if (acc[PS - 1] >= SEG_DIFF_MAX) {
            /* on sample by sample, from the open segment's state */
            const float inv0 = 1.0f / (1.0f - acc0[PS - 1]);
            slow = 1;
            seg_end = pending ? INT_MIN : lim;
            if (px != NULL)
                for (ch = 0; ch < PS; ch++)
                    sacc[ch] = (acc[ch] - acc0[ch]) * inv0;
            omb = 1.0f - base;
            break;
        }
    }
    if (!slow) {
        if (px != NULL)
            seg_diff_merge(px, acc, acc0, &tcomp, PS);
    } else {
        for (; n < ne; n++) {
            LEFT_SAMPLE();
            lterm = acc[PS - 1] >= maxop;
            if (n >= seg_end) {
                const int col = target_col(x, d0, dx, n);
                const int64_t m = next_change(d0, dx, n);
                if (px != NULL && sacc[PS - 1] > 0.0f) {
                    over(px, sacc, PS);
                    tcomp++;
                }
                px = seg_pixel(row, col, W, maxop, &base, &skipped, PS);
                omb = 1.0f - base;
                for (ch = 0; ch < PS; ch++)
                    sacc[ch] = 0.0f;
                seg_end = m >= ne ? ne : (int)m;
            }
            if (px != NULL) {
                over(sacc, c, PS);
                if (base + sacc[PS - 1] * omb >= maxop) {
                    if (sacc[PS - 1] > 0.0f) {
                        over(px, sacc, PS);
                        tcomp++;
                    }
                    px = NULL;
                }
            }
            if (lterm)
                break;
        }
        if (px != NULL && sacc[PS - 1] > 0.0f) {
            over(px, sacc, PS);
            tcomp++;
        }
    }
    if (lterm) {
        if (inside)
            k->term++;
        feed_behind(J, b, x, y, d0, n + 1, ne, check, PS, &samples, &tcomp,
                    &skipped);
    }
    k->samples += samples;
    k->tcomp[0] += tcomp;
    k->skipped += skipped;
    if (inside) {
        k->lcomp += lcomp;
        if (J->image != NULL)
            store_pixel(J->image + (size_t)y * J->scan + (size_t)x * J->bpp,
                        J->type, J->CH, acc);
    }
}
#undef LEFT_SAMPLE

/* First sample after n whose fix_ceil(p0 + m dx) differs from n's. */
static inline int64_t next_ceil_change(int64_t p0, int64_t dx, int n)
{
    const int64_t c = fix_ceil(p0 + n * dx);
    if (dx > 0)                 /* once p0 + m dx > c ONE */
        return (c * FIX_ONE - p0) / dx + 1;
    if (dx < 0)                 /* once p0 + m dx <= (c - 1) ONE */
        return ceildiv(p0 - (c - 1) * FIX_ONE, -dx);
    return INT64_MAX;
}

/* The run of target pixel X among a ray pair's two open runs; a run whose
 * pixel the pair no longer covers ([Xlo, Xhi)) is merged and reused.  A
 * pixel's samples from one pair are consecutive (the pair's interval
 * moves monotonically with depth), so each pixel gets one run per pair. */
static FORCE_INLINE RcRun *lin_run(const RcJob *J, const RcTarget *T,
                                   RcRun *run, int X, int Xlo, int Xhi, int y,
                                   RcCount *k, int e, const int PS)
{
    int i;
    if (run[0].col == X)
        return &run[0];
    if (run[1].col == X)
        return &run[1];
    i = run[0].col >= Xlo && run[0].col < Xhi;
    run_flush(J, T, &run[i], y, k, e, PS);
    run_open(J, T, &run[i], X, y, k, PS);
    return &run[i];
}

/* A ray pair's depth n: the mixes of this ray's sample c and the previous
 * ray's p for the target pixels between them, into their runs. */
static FORCE_INLINE void lin_pair(const RcJob *J, int y, int x, int n,
                                  const float *c, const float *p,
                                  const int64_t *d0, const int64_t *span,
                                  const double *inv_span, RcRun (*run)[2],
                                  RcCount *k, const int PS, const int nt)
{
    const float minop = J->V->minop;
    int e, ch;
    for (e = 0; e < nt; e++) {
        const RcTarget *T = &J->tg[e];
        const int64_t pa = (int64_t)x * FIX_ONE + d0[e] + n * T->dx;
        const int64_t pb = pa + span[e];
        const int Xlo = (int)fix_ceil(pa < pb ? pa : pb);
        const int Xhi = (int)fix_ceil(pa < pb ? pb : pa);
        int X;
        for (X = Xlo; X < Xhi; X++) {
            RcRun *r = lin_run(J, T, run[e], X, Xlo, Xhi, y, k, e, PS);
            float s[4], w;
            if (r->dead)
                continue;
            w = (float)((double)((int64_t)X * FIX_ONE - pa) * inv_span[e]);
            for (ch = 0; ch < PS; ch++)
                s[ch] = c[ch] * (1.0f - w) + p[ch] * w;
            if (!(s[PS - 1] > minop))
                continue;
            run_add(J, T, r, s, y, k, e, PS);
        }
    }
}

/* lin_pair over the depths [m, s1) of a ray pair with one front-to-back
 * target (left-eye mode).  The pair's pixel set changes only every
 * d_img/(d_ray sin(angle)) samples: it is found once per stretch, and a
 * stretch with one pixel (the usual case) is accumulated with the run in
 * locals.  Runs open at the first depth whose samples are not both 0, as
 * in lin_pair, so the counts are the same too. */
static FORCE_INLINE void lin_span(const RcJob *J, int y, int x, int m, int s1,
                                  const float *cur, const float *prev,
                                  int64_t d0, int64_t span, double inv_span,
                                  RcRun *run, RcCount *k, const int PS,
                                  const int zero_skips)
{
    const RcTarget *T = &J->tg[0];
    const float minop = J->V->minop, maxop = J->V->maxop_f;
    const int64_t dx = T->dx, p0 = (int64_t)x * FIX_ONE + d0;
    int ch;
    while (m < s1) {
        const int64_t pa = p0 + m * dx, pb = pa + span;
        const int Xlo = (int)fix_ceil(pa < pb ? pa : pb);
        const int Xhi = (int)fix_ceil(pa < pb ? pb : pa);
        const int64_t e0 = next_ceil_change(p0, dx, m);
        const int64_t e1 = next_ceil_change(p0 + span, dx, m);
        const int64_t e = e0 < e1 ? e0 : e1;
        const int mend = e < s1 ? (int)e : s1;
        if (Xhi - Xlo != 1) {
            for (; m < mend; m++) {
                const float *c = cur + (size_t)m * PS;
                const float *p = prev + (size_t)m * PS;
                if (zero_skips && c[PS - 1] == 0.0f && p[PS - 1] == 0.0f)
                    continue;
                lin_pair(J, y, x, m, c, p, &d0, &span, &inv_span,
                         (RcRun (*)[2])run, k, PS, 1);
            }
            continue;
        }
        {
            const int64_t XF = (int64_t)Xlo * FIX_ONE;
            RcRun *r = NULL;
            float acc[4] = { 0.0f, 0.0f, 0.0f, 0.0f }, base = 0.0f,
                  omb = 1.0f;
            for (; m < mend; m++) {
                const float *c = cur + (size_t)m * PS;
                const float *p = prev + (size_t)m * PS;
                float sm[4], w;
                if (zero_skips && c[PS - 1] == 0.0f && p[PS - 1] == 0.0f)
                    continue;
                if (r == NULL) {
                    r = lin_run(J, T, run, Xlo, Xlo, Xhi, y, k, 0, PS);
                    if (r->dead) {
                        r = NULL;
                        m = mend;
                        break;
                    }
                    for (ch = 0; ch < PS; ch++)
                        acc[ch] = r->acc[ch];
                    base = r->base;
                    omb = 1.0f - base;
                }
                w = (float)((double)(XF - (p0 + m * dx)) * inv_span);
                for (ch = 0; ch < PS; ch++)
                    sm[ch] = c[ch] * (1.0f - w) + p[ch] * w;
                if (!(sm[PS - 1] > minop))
                    continue;
                over(acc, sm, PS);
                if (base + acc[PS - 1] * omb >= maxop) {
                    /* as run_add: merged at once, the rest dropped */
                    for (ch = 0; ch < PS; ch++)
                        r->acc[ch] = acc[ch];
                    run_flush(J, T, r, y, k, 0, PS);
                    r->col = Xlo;
                    r->dead = 1;
                    r = NULL;
                    m = mend;
                    break;
                }
            }
            if (r != NULL)
                for (ch = 0; ch < PS; ch++)
                    r->acc[ch] = acc[ch];
        }
    }
}

/* Clears samples lo .. hi-1 (PS floats each) of a ray array; none if
 * hi <= lo. */
static inline void zero_samples(float *a, int lo, int hi, const int PS)
{
    if (lo < hi)
        memset(a + (size_t)lo * PS, 0, (size_t)(hi - lo) * PS * sizeof(float));
}

/* Linearly-interpolated re-projection of one scanline (section 4).  Rays
 * run in the scan order (right to left when the disparity grows with
 * depth), and prev, the 1-D array of the paper, keeps the previous ray's
 * samples.  Target pixel X between the positions pa (this ray's sample n)
 * and pb (the previous ray's) gets their mix with the weight of X's place
 * between them: the sample a right ray would take where it crosses the
 * depth plane n, as a linear function of the two neighbours.  The left
 * samples are kept as sampled (not zeroed below VP_MIN_VOXEL_OPACITY):
 * the threshold is applied to the interpolated sample, as the target
 * eye's own ray applies it to its own; thresholding before interpolating
 * dims every shell edge.  Within one pair the covered pixel changes only
 * every d_img/(d_ray sin(angle)) samples, and its samples are
 * accumulated in a run merged once (as segment composition).  After the
 * rendered ray terminates, a sample is taken only if one of the pixels
 * it feeds (in this pair or the next) is not opaque, a test made once
 * per segment.
 *
 * In front of the termination point a ray's samples do not depend on the
 * target image, so a ray is first sampled up to it in a loop like the
 * plain ray cast's (empty space cleared at once), recording the runs of
 * samples taken (iv: start, end pairs; elsewhere the array is 0); the
 * pair is then mixed over the union of this ray's and the previous
 * ray's runs only, in depth order; behind the termination point the two
 * go on interleaved, as the test whether a sample is needed must see the
 * pair's merges in front of it. */
static FORCE_INLINE void cast_row_linear(RcJob *J, int y, float *prev,
                                         float *cur, int *piv, int *civ,
                                         RcCount *k, const int PS,
                                         const int nt)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const int zero_skips = V->minop >= 0.0f;
    const float minop = V->minop, maxop = V->maxop_f;
    const int direct = J->direct;
    int pnb = 0, pne = 0, havep = 0, xp = 0, x, e;
    /* the arrays are 0 outside the samples the ray that filled them
     * wrote, [dlo, dhi) (cleared when reused): a missing sample reads as
     * 0, which mixes exactly as the missing term (w is in [0, 1]) */
    int cdlo = 0, cdhi = 0, pdlo = 0, pdhi = 0;
    int pniv = 0;                 /* piv's pairs */
    int64_t pd0[2] = { 0, 0 };
    const int xs = J->dir > 0 ? J->x0 : J->x1 - 1;

    for (x = xs; x >= J->x0 && x < J->x1; x += J->dir) {
        const int inside = x >= 0 && x < J->W && y >= 0 && y < J->H;
        double b[3];
        int nb, ne, n, lo, hi, lterm = 0, ch, i, niv, nterm;
        int zero_end = INT_MIN;   /* samples below it are known 0 */
        int check = INT_MIN;      /* the next empty-space test */
        int64_t skip_end = INT64_MIN; /* after termination: not needed */
        float acc[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
        int64_t d0[2] = { 0, 0 }, span[2] = { 0, 0 }, nspan = 0;
        double inv_span[2] = { 0.0, 0.0 };
        RcRun run[2][2];

        for (e = 0; e < nt; e++) {
            const RcTarget *T = &J->tg[e];
            d0[e] = target_d0(T, E, x, y);
            /* both rays move by dx per sample: their distance is fixed */
            span[e] = ((int64_t)xp - x) * FIX_ONE + pd0[e] - d0[e];
            inv_span[e] = span[e] != 0 ? 1.0 / (double)span[e] : 0.0;
            run[e][0].col = run[e][1].col = INT_MIN;
        }
        if (J->direct)
            nspan = (int64_t)J->dir * FIX_ONE +
                    target_d0(&J->tg[0], E, x + J->dir, y) - d0[0];

        ray_setup(E, V, x, y, b, &nb, &ne);
        if (nb < ne && inside)
            k->rays++;
        /* what cur still holds from two rays ago, outside [nb, ne) (inside,
         * every sample is written below) */
        if (nb >= ne) {
            zero_samples(cur, cdlo, cdhi, PS);
        } else {
            zero_samples(cur, cdlo, cdhi < nb ? cdhi : nb, PS);
            zero_samples(cur, cdlo > ne ? cdlo : ne, cdhi, PS);
        }
        cdlo = nb;
        cdhi = nb < ne ? ne : nb;
        lo = nb < ne ? nb : pnb;
        hi = nb < ne ? ne : pne;
        if (havep && pnb < pne) {
            if (pnb < lo) lo = pnb;
            if (pne > hi) hi = pne;
        }
        /* in front of the termination point: the samples */
        niv = 0;
        n = nb;
        {
            int run_s = -1;     /* the open run of taken samples */
            float cl[4];
            long long taken = 0, lc = 0;
            while (n < ne) {
                float *const c = cur + (size_t)n * PS;
                if (V->empty != NULL && n >= check) {
                    const int m = empty_until(E, V, b, n, ne, &check);
                    if (m > n) {
                        if (run_s >= 0) {
                            civ[2 * niv] = run_s;
                            civ[2 * niv + 1] = n;
                            niv++;
                            run_s = -1;
                        }
                        memset(c, 0, (size_t)(m - n) * PS * sizeof(float));
                        n = m;
                        continue;
                    }
                }
                if (run_s < 0)
                    run_s = n;
                /* sampled into registers: through the pointer, every
                 * store into the array could alias the volume's floats */
                ray_sample(E, V, b, n, cl, PS);
                for (ch = 0; ch < PS; ch++)
                    c[ch] = cl[ch];
                taken++;
                n++;
                if (direct && cl[PS - 1] > minop) {
                    over(acc, cl, PS);
                    lc++;
                    if (acc[PS - 1] >= maxop) {
                        lterm = 1;
                        if (inside)
                            k->term++;
                        break;
                    }
                }
            }
            if (run_s >= 0) {
                civ[2 * niv] = run_s;
                civ[2 * niv + 1] = n;
                niv++;
            }
            k->samples += taken;
            if (inside)
                k->lcomp += lc;
        }
        nterm = nb < ne ? n : lo;
        /* ... and the pair's mixes there, over the union of the two rays'
         * runs of samples (both are 0 elsewhere) */
        if (havep) {
            int i = 0, j = 0;
            while (i < niv || j < pniv) {
                int s0, s1, m;
                if (j >= pniv || (i < niv && civ[2 * i] <= piv[2 * j])) {
                    s0 = civ[2 * i];
                    s1 = civ[2 * i + 1];
                    i++;
                } else {
                    s0 = piv[2 * j];
                    s1 = piv[2 * j + 1];
                    j++;
                }
                for (;;) {
                    if (i < niv && civ[2 * i] <= s1) {
                        if (civ[2 * i + 1] > s1) s1 = civ[2 * i + 1];
                        i++;
                    } else if (j < pniv && piv[2 * j] <= s1) {
                        if (piv[2 * j + 1] > s1) s1 = piv[2 * j + 1];
                        j++;
                    } else {
                        break;
                    }
                }
                if (s1 > nterm)
                    s1 = nterm;
                if (nt == 1 && J->tg[0].fwd) {
                    lin_span(J, y, x, s0, s1, cur, prev, d0[0], span[0],
                             inv_span[0], run[0], k, PS, zero_skips);
                    s0 = s1;
                }
                for (m = s0; m < s1; m++) {
                    const float *c = cur + (size_t)m * PS;
                    const float *p = prev + (size_t)m * PS;
                    /* positions that are not in a run are skipped only
                     * when zero samples are (else both runs cover every
                     * sample of their rays) */
                    if (zero_skips && c[PS - 1] == 0.0f && p[PS - 1] == 0.0f)
                        continue;
                    lin_pair(J, y, x, m, c, p, d0, span, inv_span, run, k,
                             PS, nt);
                }
                if (s1 >= nterm)
                    break;
            }
        }
        /* behind it: both, interleaved */
        if (nterm < ne) {
            civ[2 * niv] = nterm;
            civ[2 * niv + 1] = ne;
            niv++;
        }
        for (n = nterm; n < hi; n++) {
            float *c = cur + (size_t)n * PS;
            const float *p = prev + (size_t)n * PS;
            const int have_c = n >= nb && n < ne;
            if (lterm && have_c && n < skip_end) {
                /* a stretch of samples that are not needed: 0, and the
                 * pair's pixels there are opaque (their runs dead), so
                 * only the runs' opening is left, where prev is not 0
                 * (the loop below, sample by sample, does the same) */
                const int m = skip_end < ne ? (int)skip_end : ne;
                memset(c, 0, (size_t)(m - n) * PS * sizeof(float));
                if (havep)
                    for (; n < m; n++) {
                        const float *q = prev + (size_t)n * PS;
                        if (zero_skips && q[PS - 1] == 0.0f)
                            continue;
                        lin_pair(J, y, x, n, cur + (size_t)n * PS, q, d0,
                                 span, inv_span, run, k, PS, nt);
                    }
                n = m - 1;
                continue;
            }
            if (zero_skips && have_c && n < zero_end) {
                /* in empty space on this ray: where the previous ray's
                 * samples are 0 too there is nothing to do (as below, in
                 * a tight loop; prev is 0 where it has no sample) */
                int m = n;
                while (m < zero_end && prev[(size_t)m * PS + PS - 1] == 0.0f)
                    m++;
                if (m > n) {
                    memset(c, 0, (size_t)(m - n) * PS * sizeof(float));
                    n = m - 1;
                    continue;
                }
            }
            if (have_c) {
                /* a sample known not to be needed is not even looked up
                 * in the empty-space grid (the grid's answers do not
                 * depend on where it is asked, so nothing else changes) */
                int take = n >= zero_end && !(lterm && n < skip_end);
                if (take && V->empty != NULL && n >= check) {
                    zero_end = empty_until(E, V, b, n, ne, &check);
                    take = zero_end <= n;
                }
                if (take && lterm) {
                    /* the pixels this sample feeds: [min, max) of its
                     * position and the two neighbours' */
                    const RcTarget *T = &J->tg[0];
                    const int64_t p0 = (int64_t)x * FIX_ONE + d0[0];
                    const int64_t pa = p0 + n * T->dx;
                    int64_t a0 = pa, a1 = pa, o0 = 0, o1 = 0, X;
                    int needed = 0;
                    if (havep) {
                        if (span[0] < 0) o0 = span[0]; else o1 = span[0];
                    }
                    if (nspan < o0) o0 = nspan;
                    if (nspan > o1) o1 = nspan;
                    a0 += o0;
                    a1 += o1;
                    if (n < skip_end) {
                        take = 0;
                    } else {
                        for (X = fix_ceil(a0); X * FIX_ONE < a1; X++)
                            if (X >= 0 && X < J->W &&
                                T->img[((size_t)y * J->W + X) * PS + PS - 1] <
                                    maxop) {
                                needed = 1;
                                break;
                            }
                        if (!needed) {
                            /* until the pixel set changes */
                            const int64_t m0 = next_ceil_change(p0 + o0,
                                                                T->dx, n);
                            const int64_t m1 = next_ceil_change(p0 + o1,
                                                                T->dx, n);
                            skip_end = m0 < m1 ? m0 : m1;
                            k->skipped++;
                            take = 0;
                        }
                    }
                }
                if (take) {
                    float cl[4];
                    ray_sample(E, V, b, n, cl, PS);
                    for (ch = 0; ch < PS; ch++)
                        c[ch] = cl[ch];
                    k->samples++;
                    if (J->direct && !lterm && c[PS - 1] > minop) {
                        over(acc, c, PS);
                        if (inside)
                            k->lcomp++;
                        if (acc[PS - 1] >= maxop) {
                            lterm = 1;
                            if (inside)
                                k->term++;
                        }
                    }
                } else {
                    for (ch = 0; ch < PS; ch++)
                        c[ch] = 0.0f;
                }
            }
            if (!havep)
                continue;
            if (zero_skips) {
                /* two transparent samples mix to one that is skipped: the
                 * pair's runs need not even be looked at (a run's merge
                 * may come later, but into its own pixel, in the same
                 * order) */
                if (c[PS - 1] == 0.0f && p[PS - 1] == 0.0f)
                    continue;
            } else if (!have_c && !(n >= pnb && n < pne)) {
                continue;
            }
            lin_pair(J, y, x, n, c, p, d0, span, inv_span, run, k, PS, nt);
        }
        for (e = 0; e < nt; e++)
            for (i = 0; i < 2; i++)
                run_flush(J, &J->tg[e], &run[e][i], y, k, e, PS);
        if (inside && J->image != NULL)
            store_pixel(J->image + (size_t)y * J->scan + (size_t)x * J->bpp,
                        J->type, J->CH, acc);
        /* this ray becomes the previous one */
        {
            float *t = prev;
            int *ti = piv;
            int t0 = pdlo, t1 = pdhi;
            prev = cur;
            cur = t;
            piv = civ;
            civ = ti;
            pniv = niv;
            pdlo = cdlo;
            pdhi = cdhi;
            cdlo = t0;
            cdhi = t1;
        }
        pnb = nb;
        pne = ne;
        havep = 1;
        xp = x;
        for (e = 0; e < nt; e++)
            pd0[e] = d0[e];
    }
    /* both arrays 0 again for the next row */
    zero_samples(cur, cdlo, cdhi, PS);
    zero_samples(prev, pdlo, pdhi, PS);
}

/* One row of a job with a constant sample size PS. */
static FORCE_INLINE void cast_row(RcJob *J, int y, int index, RcCount *k,
                                  const int PS)
{
    int x;
    if (J->ntargets >= 1 && J->method == VP_RAYCAST_LINEAR) {
        float *s = J->scratch + (size_t)index * 2 * J->E->nmax * PS;
        int *iv = J->ivs + (size_t)index * 2 * (J->E->nmax + 4);
        if (J->ntargets == 1)
            cast_row_linear(J, y, s, s + (size_t)J->E->nmax * PS, iv,
                            iv + J->E->nmax + 4, k, PS, 1);
        else
            cast_row_linear(J, y, s, s + (size_t)J->E->nmax * PS, iv,
                            iv + J->E->nmax + 4, k, PS, 2);
    } else if (J->ntargets == 0) {
        for (x = J->x0; x < J->x1; x++)
            cast_ray_reproject(J, x, y, k, PS, 0);
    } else if (J->ntargets == 1 && J->method == VP_RAYCAST_SEGMENT) {
        /* left-eye mode: the target is composited front to back */
        if (J->dir > 0)
            for (x = J->x0; x < J->x1; x++)
                cast_ray_segment(J, x, y, k, PS);
        else
            for (x = J->x1 - 1; x >= J->x0; x--)
                cast_ray_segment(J, x, y, k, PS);
    } else if (J->dir > 0) {
        for (x = J->x0; x < J->x1; x++)
            cast_ray_reproject(J, x, y, k, PS, J->ntargets);
    } else {
        for (x = J->x1 - 1; x >= J->x0; x--)
            cast_ray_reproject(J, x, y, k, PS, J->ntargets);
    }
}

static void cast_row_2(RcJob *J, int y, int index, RcCount *k)
{
    cast_row(J, y, index, k, 2);
}

static void cast_row_4(RcJob *J, int y, int index, RcCount *k)
{
    cast_row(J, y, index, k, 4);
}

static void cast_part(void *arg, int index, int count)
{
    RcJob *J = arg;
    RcCount *k = &J->cnt[index];
    const int y0 = (int)((long long)J->H * index / count);
    const int y1 = (int)((long long)J->H * (index + 1) / count);
    int y;

    memset(k, 0, sizeof(*k));
    for (y = y0; y < y1; y++) {
        if (J->PS == 2)
            cast_row_2(J, y, index, k);
        else
            cast_row_4(J, y, index, k);
    }
}

/* ---- checks, setup and the entry points ---- */

static vpResult raycast_precheck(vpContext *vpc)
{
    vpResult r;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK ||
        (r = vp_check_classifier(vpc)) != VP_OK ||
        (r = vp_check_shader(vpc)) != VP_OK)
        return r;
    if (vpc->shading_mode == VP_SHADE_CALLBACK &&
        (vpc->color_channels == 1 ? vpc->gray_shade_func == NULL
                                  : vpc->rgb_shade_func == NULL))
        return vp_error(vpc, VPERROR_BAD_SHADER);
    if (vpc->image_width <= 0 || vpc->image_height <= 0)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    switch (vpc->pixel_type) {
    case VP_ALPHA:
        break;
    case VP_LUMINANCE:
    case VP_LUMINANCEA:
        if (vpc->color_channels != 1)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        break;
    case VP_RGB: case VP_BGR: case VP_RGBA: case VP_ABGR:
        if (vpc->color_channels != 3)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

static void counts_reset(vpContext *vpc)
{
    vpc->rc_left_composites = vpc->rc_right_composites = 0;
    vpc->rc_rays = vpc->rc_terminated = vpc->rc_samples = 0;
    vpc->rc_skipped = 0;
}

static void job_init(RcJob *J, vpContext *vpc, const RcVolume *V,
                     const RcEye *E)
{
    memset(J, 0, sizeof(*J));
    J->vpc = vpc;
    J->V = V;
    J->E = E;
    J->method = vpc->raycast_method;
    J->W = vpc->image_width;
    J->H = vpc->image_height;
    J->PS = V->PS;
    J->CH = V->CH;
    J->x0 = 0;
    J->x1 = J->W;
    J->dir = 1;
    J->scan = (size_t)vpc->image_bytes_per_scan;
    J->type = vpc->pixel_type;
    J->bpp = vp_pixel_bytes(vpc->pixel_type);
    J->direct = 1;
    J->nparts = vpc->num_threads < 1 ? 1 : vpc->num_threads;
    if (J->nparts > J->H)
        J->nparts = J->H;
    if (J->nparts > VP_MAX_THREADS)
        J->nparts = VP_MAX_THREADS;
}

/* What the counters mean for a job */
enum { RC_MONO_LEFT, RC_MONO_RIGHT, RC_LEFT_EYE, RC_MIDDLE_EYE };

static void job_run(RcJob *J, int what)
{
    vpContext *vpc = J->vpc;
    int i;
    vp_parallel_pool(vpc, J->nparts, cast_part, J);
    for (i = 0; i < J->nparts; i++) {
        const RcCount *k = &J->cnt[i];
        switch (what) {
        case RC_MONO_RIGHT:
            vpc->rc_right_composites += k->lcomp;
            break;
        case RC_MIDDLE_EYE:
            vpc->rc_left_composites += k->tcomp[0];
            vpc->rc_right_composites += k->tcomp[1];
            vpc->rc_rays += k->rays;
            break;
        default:
            vpc->rc_left_composites += k->lcomp;
            vpc->rc_right_composites += k->tcomp[0];
            vpc->rc_rays += k->rays;
            vpc->rc_terminated += k->term;
            break;
        }
        vpc->rc_samples += k->samples;
        vpc->rc_skipped += k->skipped;
    }
}

/* One plain ray cast of view matrix vm into image. */
static vpResult cast_mono(vpContext *vpc, const RcVolume *V,
                          const vpMatrix4 vm, unsigned char *image,
                          int what)
{
    RcEye E;
    RcJob J;
    vpResult r = eye_setup(vpc, vm, vpc->raycast_step, &E);
    if (r == VP_OK) {
        job_init(&J, vpc, V, &E);
        J.image = image;
        job_run(&J, what);
    }
    eye_free(vpc, &E);
    return r;
}

vpResult vpRenderRayCast(vpContext *vpc)
{
    vpMatrix4 vm;
    RcVolume V;
    vpResult r;
    long long t0;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    t0 = vp_now_us();
    if ((r = raycast_precheck(vpc)) != VP_OK)
        return r;
    if (vpc->image == NULL)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    counts_reset(vpc);
    vp_screen_matrix(vpc, vpc->transforms[VP_VIEW], vm);
    if ((r = build_volume(vpc, vpc->raycast_step, &V)) != VP_OK)
        return r;
    r = cast_mono(vpc, &V, vm, vpc->image, RC_MONO_LEFT);
    volume_free(vpc, &V);
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}

static void eye_matrix(const vpContext *vpc, double degrees, vpMatrix4 vm)
{
    vpMatrix4 ry, view;
    vp_rotation_matrix(ry, VP_Y_AXIS, degrees);
    vpMatrixMult4(view, ry, (double (*)[4])vpc->transforms[VP_VIEW]);
    vp_screen_matrix(vpc, view, vm);
}

/* Target t of rendered eye E for target view vmt; returns 0 when the
 * re-projection cannot be used (vertical disparity, or too large). */
static int target_setup(const RcEye *E, const vpMatrix4 vmt,
                        const RcVolume *V, RcTarget *T, double *maxdx)
{
    vpMatrix4 m;
    double dmax = 0.0, vmax = 0.0, dx;
    int q, r, c;

    vpMatrixMult4(m, (double (*)[4])vmt, (double (*)[4])E->inv);
    for (r = 0; r < 2; r++)
        for (c = 0; c < 4; c++)
            T->t[r][c] = m[r][c];
    /* disparity is affine in the voxel position: its extremes over the
     * padded box are at the corners */
    for (q = 0; q < 8; q++) {
        double p[3], rend[2], tgt[2];
        for (c = 0; c < 3; c++)
            p[c] = (q >> c) & 1 ? V->dim[c] : -1.0;
        for (r = 0; r < 2; r++) {
            rend[r] = E->vm[r][3];
            tgt[r] = vmt[r][3];
            for (c = 0; c < 3; c++) {
                rend[r] += E->vm[r][c] * p[c];
                tgt[r] += vmt[r][c] * p[c];
            }
        }
        if (fabs(tgt[0] - rend[0]) > dmax) dmax = fabs(tgt[0] - rend[0]);
        if (fabs(tgt[1] - rend[1]) > vmax) vmax = fabs(tgt[1] - rend[1]);
    }
    /* rows must map onto themselves (a parallel projection that keeps
     * the image's y axis vertical, as vpWindow makes): every sample then
     * lands in its own row, and rows can be processed independently */
    if (!(vmax < 0.25) || !(dmax < MAX_DISPARITY))
        return 0;
    dx = -T->t[0][2] * E->ds;
    T->dx = (int64_t)llround(dx * (double)FIX_ONE);
    *maxdx = dmax;
    return 1;
}

vpResult vp_raycast_stereo(vpContext *vpc, unsigned char *left_image,
                           unsigned char *right_image)
{
    vpMatrix4 vml, vmr, vmc;
    RcVolume V;
    RcEye E;
    RcJob J;
    vpResult r;
    long long t0 = vp_now_us();
    const int middle = vpc->stereo_mode == VP_STEREO_MIDDLE_EYE;
    const int W = vpc->image_width, H = vpc->image_height;
    double margin = 0.0;
    float *fimg[2] = { NULL, NULL };
    int e, ok = 1;

    memset(&J, 0, sizeof(J));
    if ((r = raycast_precheck(vpc)) != VP_OK)
        return r;
    counts_reset(vpc);
    eye_matrix(vpc, +0.5 * vpc->stereo_angle, vml);
    eye_matrix(vpc, -0.5 * vpc->stereo_angle, vmr);
    if ((r = build_volume(vpc, vpc->raycast_step, &V)) != VP_OK)
        return r;
    memset(&E, 0, sizeof(E));
    if (vpc->stereo_mode != VP_STEREO_SEPARATE) {
        if (middle) {
            vp_screen_matrix(vpc, vpc->transforms[VP_VIEW], vmc);
            r = eye_setup(vpc, vmc, vpc->raycast_step, &E);
        } else {
            r = eye_setup(vpc, vml, vpc->raycast_step, &E);
        }
        if (r == VP_OK) {
            job_init(&J, vpc, &V, &E);
            J.ntargets = middle ? 2 : 1;
            for (e = 0; e < J.ntargets && ok; e++) {
                double m = 0.0;
                const double (*vt)[4] =
                    (const double (*)[4])(middle && e == 0 ? vml : vmr);
                ok = target_setup(&E, vt, &V, &J.tg[e], &m);
                if (m > margin)
                    margin = m;
            }
        }
    }
    if (r == VP_OK && (vpc->stereo_mode == VP_STEREO_SEPARATE || !ok)) {
        /* two exact ray casts: the reference, and the fallback */
        vpc->stereo_axis_policy =
            ok ? VP_STEREO_SHARED_AXIS : VP_STEREO_FELL_BACK;
        r = cast_mono(vpc, &V, vml, left_image, RC_MONO_LEFT);
        if (r == VP_OK)
            r = cast_mono(vpc, &V, vmr, right_image, RC_MONO_RIGHT);
        goto done;
    }
    if (r != VP_OK)
        goto done;
    vpc->stereo_axis_policy = VP_STEREO_SHARED_AXIS;

    /* right pixels near the edges see left rays outside the left image:
     * cast those too (they feed only the target eyes) */
    J.x0 = -(int)ceil(margin) - 2;
    J.x1 = W + (int)ceil(margin) + 2;
    if (middle) {
        /* the right eye is composited front to back, the left back to
         * front (its disparity runs the other way) */
        J.dir = J.tg[1].dx > 0 ? -1 : 1;
        J.direct = 0;
    } else {
        J.dir = J.tg[0].dx > 0 ? -1 : 1;
    }
    for (e = 0; e < J.ntargets; e++) {
        RcTarget *T = &J.tg[e];
        T->fwd = T->dx == 0 || (T->dx > 0) == (J.dir < 0);
    }
    for (e = middle ? 0 : 1; e < 2; e++) {
        fimg[e] = vp_calloc(vpc, (size_t)W * H * V.PS * sizeof(float),
                            "ray-cast eye");
        if (fimg[e] == NULL) {
            r = vp_error(vpc, VPERROR_NO_MEMORY);
            goto done;
        }
    }
    if (middle) {
        J.tg[0].img = fimg[0];
        J.tg[1].img = fimg[1];
    } else {
        J.tg[0].img = fimg[1];
        J.image = left_image;
    }
    if (J.method == VP_RAYCAST_LINEAR) {
        /* zeroed: cast_row_linear keeps it 0 outside the samples it holds */
        J.scratch = vp_calloc(vpc, (size_t)J.nparts * 2 * E.nmax * V.PS *
                                       sizeof(float), "ray-cast rays");
        J.ivs = vp_alloc(vpc, (size_t)J.nparts * 2 * (E.nmax + 4) *
                                  sizeof(int), "ray-cast sample runs");
        if (J.scratch == NULL || J.ivs == NULL) {
            r = vp_error(vpc, VPERROR_NO_MEMORY);
            goto done;
        }
    }
    job_run(&J, middle ? RC_MIDDLE_EYE : RC_LEFT_EYE);
    {
        const size_t scan = (size_t)vpc->image_bytes_per_scan;
        const int bpp = vp_pixel_bytes(vpc->pixel_type);
        int y;
        for (e = middle ? 0 : 1; e < 2; e++) {
            unsigned char *img = e == 0 ? left_image : right_image;
            for (y = 0; y < H; y++)
                store_row(img + (size_t)y * scan, bpp, vpc->pixel_type,
                          V.CH, fimg[e] + (size_t)y * W * V.PS, V.PS, W);
        }
    }
done:
    vp_free(vpc, J.scratch);
    vp_free(vpc, J.ivs);
    vp_free(vpc, fimg[0]);
    vp_free(vpc, fimg[1]);
    eye_free(vpc, &E);
    volume_free(vpc, &V);
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}
