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
 * depth, so the order follows its sign).  Segments are composited with
 * their own accumulator, reset at each segment, merged into the right
 * pixel with "over": no division anywhere.  In the middle-eye mode one
 * target eye necessarily receives its contributions back to front; it is
 * composited "under" (the new run in front), which is exact but cannot
 * skip opaque pixels.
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

/* ---- the classified volume ---- */

typedef struct {
    int dim[3];                 /* xlen, ylen, zlen */
    int PS, CH;                 /* floats per voxel, colour channels */
    ptrdiff_t st[3];            /* float strides of the padded array */
    float *vox;                 /* (xlen+2)(ylen+2)(zlen+2)*PS */
    float minop;
    double maxop;
} RcVolume;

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
    V->maxop = vpc->max_opacity;
    n = px * py * pz;           /* at most 1026^3: no overflow in 64 bits */
    if (n > SIZE_MAX / sizeof(float) / PS)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    V->vox = vp_calloc(vpc, n * PS * sizeof(float), "ray-cast volume");
    if (V->vox == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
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
            }
        }
    return VP_OK;
}

/* Trilinear sample at voxel position (px, py, pz); c[CH] is the opacity. */
static inline void sample(const RcVolume *V, double px, double py, double pz,
                          float *c)
{
    const double u[3] = { px + 1.0, py + 1.0, pz + 1.0 };
    int i[3], a, ch;
    float f[3];
    const float *p;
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
    p = V->vox + i[2] * V->st[2] + i[1] * V->st[1] + i[0] * V->st[0];
    {
        const ptrdiff_t sx = V->st[0], sy = V->st[1], sz = V->st[2];
        for (ch = 0; ch < V->PS; ch++) {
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
    for (c = 0; c < 3; c++)
        E->step[c] = -E->ds * E->inv[c][2];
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
static inline void ray_sample(const RcEye *E, const RcVolume *V,
                              const double *b, int n, float *c)
{
    int ch;
    sample(V, b[0] + n * E->step[0], b[1] + n * E->step[1],
           b[2] + n * E->step[2], c);
    if (E->dcf != NULL)
        for (ch = 0; ch < V->CH; ch++)
            c[ch] *= E->dcf[n];
}

/* acc = acc over c: the one compositing step of every image. */
static inline void over(float *acc, const float *c, int PS)
{
    const float t = 1.0f - acc[PS - 1];
    int ch;
    for (ch = 0; ch < PS; ch++)
        acc[ch] += c[ch] * t;
}

/* acc = c over acc: a contribution in front of what acc holds. */
static inline void under(float *acc, const float *c, int PS)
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
    RcCount cnt[VP_MAX_THREADS];
    int nparts;
} RcJob;

static inline int64_t ceildiv(int64_t a, int64_t b)
{
    return a >= 0 ? (a + b - 1) / b : -((-a) / b);
}

static inline int64_t target_d0(const RcTarget *T, const RcEye *E, int x,
                                int y)
{
    double d = T->t[0][0] * x + T->t[0][1] * y + T->t[0][2] * E->s0 +
               T->t[0][3] - x;
    return (int64_t)llround(d * (double)FIX_ONE);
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

static inline void run_flush(const RcJob *J, const RcTarget *T, RcRun *r,
                             int y, RcCount *k, int e)
{
    const int PS = J->PS;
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

static inline void run_open(const RcJob *J, const RcTarget *T, RcRun *r,
                            int col, int y, RcCount *k)
{
    const int PS = J->PS;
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
static inline void run_add(const RcJob *J, const RcTarget *T, RcRun *r,
                           const float *c, int y, RcCount *k, int e)
{
    const int PS = J->PS;
    if (r->dead)
        return;
    over(r->acc, c, PS);
    if (T->fwd && r->base + r->acc[PS - 1] * (1.0f - r->base) >=
                      J->V->maxop) {
        const int col = r->col;
        run_flush(J, T, r, y, k, e);
        r->col = col;
        r->dead = 1;
    }
}

/* Point or segment re-projection (and the plain ray cast: no targets). */
static void cast_ray_reproject(RcJob *J, int x, int y, RcCount *k)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const int PS = J->PS, nt = J->ntargets;
    const int segment = J->method == VP_RAYCAST_SEGMENT;
    const int inside = x >= 0 && x < J->W && y >= 0 && y < J->H;
    double b[3];
    int nb, ne, n, e, ch;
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
        ray_sample(E, V, b, n, c);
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
                    run_flush(J, T, &run[e], y, k, e);
                    run_open(J, T, &run[e], target_col(x, d0[e], T->dx, n),
                             y, k);
                    run[e].end = next_change(d0[e], T->dx, n);
                }
                run_add(J, T, &run[e], c, y, k, e);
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
                    run_flush(J, T, &run[e], y, k, e);
                    run_open(J, T, &run[e], col, y, k);
                }
                run_add(J, T, &run[e], c, y, k, e);
            }
        }
        if (lterm) {
            if (inside)
                k->term++;
            break;
        }
    }
    for (e = 0; e < nt; e++)
        run_flush(J, &J->tg[e], &run[e], y, k, e);
    /* behind it (left-eye mode: one target, front to back): the left ray
     * goes on for the right eye only, sample by sample so that the right
     * pixel stops on its own, jumping over segments whose right pixel is
     * already opaque (or off the image) */
    if (nt == 1 && n < ne) {
        const RcTarget *T = &J->tg[0];
        float *row = T->img + (size_t)y * J->W * PS;
        n++;
        while (n < ne) {
            const int col = target_col(x, d0[0], T->dx, n);
            float *px = row + (size_t)col * PS;
            if (col < 0 || col >= J->W || px[PS - 1] >= V->maxop) {
                const int64_t m = next_change(d0[0], T->dx, n);
                if (col >= 0 && col < J->W)
                    k->skipped++;
                n = m >= ne ? ne : (int)m;
                continue;
            }
            ray_sample(E, V, b, n, c);
            k->samples++;
            if (c[PS - 1] > V->minop) {
                over(px, c, PS);
                k->tcomp[0]++;
            }
            n++;
        }
    }
    if (inside) {
        if (J->image != NULL)
            store_pixel(J->image + (size_t)y * J->scan + (size_t)x * J->bpp,
                        J->type, J->CH, acc);
    }
    (void)ch;
}

/* Linearly-interpolated re-projection of one scanline (section 4): the
 * right-eye sample n between two neighbouring rendered rays is their
 * samples n mixed by where the target pixel lies between them.  prev
 * holds the previous ray's samples (and zeros where it had none). */
static void cast_row_linear(RcJob *J, int y, float *prev, float *cur,
                            RcCount *k)
{
    const RcVolume *V = J->V;
    const RcEye *E = J->E;
    const int PS = J->PS;
    RcTarget *T = &J->tg[0];
    int pnb = 0, pne = 0, havep = 0, xp = 0, x;
    int64_t pd0 = 0;
    const int xs = J->dir > 0 ? J->x0 : J->x1 - 1;

    for (x = xs; x >= J->x0 && x < J->x1; x += J->dir) {
        const int inside = x >= 0 && x < J->W && y >= 0 && y < J->H;
        double b[3];
        int nb, ne, n, lo, hi, lterm = 0, ch;
        float acc[4] = { 0.0f, 0.0f, 0.0f, 0.0f };
        const int64_t d0 = target_d0(T, E, x, y);
        const int64_t dnext = target_d0(T, E, x + J->dir, y);
        float *row = T->img + (size_t)y * J->W * PS;
        /* both rays move by dx per sample: their distance is constant */
        const int64_t span = ((int64_t)xp - x) * FIX_ONE + pd0 - d0;
        const double inv_span = span != 0 ? 1.0 / (double)span : 0.0;

        ray_setup(E, V, x, y, b, &nb, &ne);
        if (nb < ne && inside)
            k->rays++;
        lo = nb < ne ? nb : pnb;
        hi = nb < ne ? ne : pne;
        if (havep && pnb < pne) {
            if (pnb < lo) lo = pnb;
            if (pne > hi) hi = pne;
        }
        for (n = lo; n < hi; n++) {
            float *c = cur + (size_t)n * PS;
            const float *p = prev + (size_t)n * PS;
            const int have_c = n >= nb && n < ne;
            const int have_p = havep && n >= pnb && n < pne;
            /* target positions of this and the previous ray's sample */
            const int64_t pa = (int64_t)x * FIX_ONE + d0 + n * T->dx;
            const int64_t pb = (int64_t)xp * FIX_ONE + pd0 + n * T->dx;
            int64_t qlo, qhi;
            int64_t X;
            if (have_c && lterm) {
                /* after termination: sample only if a pixel this sample
                 * feeds (with either neighbour) can still take it */
                const int64_t pc = (int64_t)(x + J->dir) * FIX_ONE + dnext +
                                   n * T->dx;
                int64_t a0 = pa < pc ? pa : pc, a1 = pa < pc ? pc : pa;
                int needed = 0;
                if (havep) {
                    if (pb < a0) a0 = pb;
                    if (pb > a1) a1 = pb;
                }
                for (X = fix_ceil(a0); X * FIX_ONE < a1; X++)
                    if (X >= 0 && X < J->W &&
                        row[(size_t)X * PS + PS - 1] < V->maxop) {
                        needed = 1;
                        break;
                    }
                if (!needed) {
                    k->skipped++;
                    for (ch = 0; ch < PS; ch++)
                        c[ch] = 0.0f;
                    continue;
                }
            }
            if (have_c) {
                ray_sample(E, V, b, n, c);
                k->samples++;
                if (!(c[PS - 1] > V->minop)) {
                    for (ch = 0; ch < PS; ch++)
                        c[ch] = 0.0f;
                } else if (!lterm) {
                    over(acc, c, PS);
                    if (inside)
                        k->lcomp++;
                    if (acc[PS - 1] >= V->maxop) {
                        lterm = 1;
                        if (inside)
                            k->term++;
                    }
                }
            } else {
                for (ch = 0; ch < PS; ch++)
                    c[ch] = 0.0f;
            }
            if (!havep || (!have_p && !have_c))
                continue;
            /* the target pixels in [min, max) of the two positions */
            qlo = pa < pb ? pa : pb;
            qhi = pa < pb ? pb : pa;
            for (X = fix_ceil(qlo); X * FIX_ONE < qhi; X++) {
                float s[4] = { 0.0f, 0.0f, 0.0f, 0.0f }, *px;
                float w;
                if (X < 0 || X >= J->W)
                    continue;
                px = row + (size_t)X * PS;
                if (px[PS - 1] >= V->maxop) {
                    k->skipped++;
                    continue;
                }
                w = (float)((double)(X * FIX_ONE - pa) * inv_span);
                for (ch = 0; ch < PS; ch++)
                    s[ch] = (have_c ? c[ch] * (1.0f - w) : 0.0f) +
                            (have_p ? p[ch] * w : 0.0f);
                if (!(s[PS - 1] > V->minop))
                    continue;
                over(px, s, PS);
                k->tcomp[0]++;
            }
        }
        if (inside && J->image != NULL)
            store_pixel(J->image + (size_t)y * J->scan + (size_t)x * J->bpp,
                        J->type, J->CH, acc);
        /* this ray becomes the previous one */
        {
            float *t = prev;
            prev = cur;
            cur = t;
        }
        pnb = nb;
        pne = ne;
        havep = 1;
        xp = x;
        pd0 = d0;
    }
}

static void cast_part(void *arg, int index, int count)
{
    RcJob *J = arg;
    RcCount *k = &J->cnt[index];
    const int y0 = (int)((long long)J->H * index / count);
    const int y1 = (int)((long long)J->H * (index + 1) / count);
    int y, x;

    memset(k, 0, sizeof(*k));
    for (y = y0; y < y1; y++) {
        if (J->ntargets == 1 && J->method == VP_RAYCAST_LINEAR) {
            float *s = J->scratch + (size_t)index * 2 * J->E->nmax * J->PS;
            cast_row_linear(J, y, s, s + (size_t)J->E->nmax * J->PS, k);
            continue;
        }
        if (J->dir > 0)
            for (x = J->x0; x < J->x1; x++)
                cast_ray_reproject(J, x, y, k);
        else
            for (x = J->x1 - 1; x >= J->x0; x--)
                cast_ray_reproject(J, x, y, k);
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
    vp_parallel(J->nparts, cast_part, J);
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
    vp_free(vpc, V.vox);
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
    if (middle && J.method == VP_RAYCAST_LINEAR)
        J.method = VP_RAYCAST_SEGMENT;      /* see vpRenderRayCast(3) */
    for (e = 0; e < 2; e++) {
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
    if (J.ntargets == 1 && J.method == VP_RAYCAST_LINEAR) {
        J.scratch = vp_alloc(vpc, (size_t)J.nparts * 2 * E.nmax * V.PS *
                                      sizeof(float), "ray-cast rays");
        if (J.scratch == NULL) {
            r = vp_error(vpc, VPERROR_NO_MEMORY);
            goto done;
        }
    }
    job_run(&J, middle ? RC_MIDDLE_EYE : RC_LEFT_EYE);
    {
        const size_t scan = (size_t)vpc->image_bytes_per_scan;
        const int bpp = vp_pixel_bytes(vpc->pixel_type);
        int x, y;
        for (e = middle ? 0 : 1; e < 2; e++) {
            unsigned char *img = e == 0 ? left_image : right_image;
            for (y = 0; y < H; y++)
                for (x = 0; x < W; x++)
                    store_pixel(img + (size_t)y * scan + (size_t)x * bpp,
                                vpc->pixel_type, V.CH,
                                fimg[e] + ((size_t)y * W + x) * V.PS);
        }
    }
done:
    vp_free(vpc, J.scratch);
    vp_free(vpc, fimg[0]);
    vp_free(vpc, fimg[1]);
    eye_free(vpc, &E);
    vp_free(vpc, V.vox);
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}
