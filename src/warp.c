/*
 * warp.c: the output image (vpSetImage, pixel formats) and the 2-D affine
 * warp from the intermediate image to it.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "vp_internal.h"

int vp_pixel_bytes(int pixel_type)
{
    switch (pixel_type) {
    case VP_ALPHA: return 1;
    case VP_LUMINANCE: return 1;
    case VP_LUMINANCEA: return 2;
    case VP_RGB: return 3;
    case VP_RGBA: return 4;
    case VP_BGR: return 3;
    case VP_ABGR: return 4;
    default: return 0;
    }
}

vpResult vpSetImage(vpContext *vpc, unsigned char *image, int width,
                    int height, int bytes_per_scan, int pixel_type)
{
    int bpp;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    bpp = vp_pixel_bytes(pixel_type);
    if (bpp == 0)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    /* VolPack checks the sizes at render time; refusing absurd ones here
     * keeps later size arithmetic in range. */
    if (width < 0 || height < 0 || width > 32767 || height > 32767)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (bytes_per_scan < width * bpp)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    if (width != vpc->image_width || height != vpc->image_height)
        vp_invalidate_view(vpc);
    vpc->image = image;
    vpc->image_width = width;
    vpc->image_height = height;
    vpc->image_bytes_per_scan = bytes_per_scan;
    vpc->pixel_type = pixel_type;
    return VP_OK;
}

/* Output conversion: truncation, as VolPack, clamped to 0..255. */
static inline unsigned char to_byte(float x)
{
    if (!(x > 0.0f)) return 0;          /* also maps NaN to 0 */
    if (x >= 255.0f) return 255;
    return (unsigned char)(int)x;
}

/* Positions are fixed point with 31 fractional bits, and the bilinear
 * weights are quantized to the top 6 bits of the fraction, entry q
 * standing for q/63, as in VolPack: this reproduces its images. */
#define FRAC_BITS 31
#define FRAC_ONE ((int64_t)1 << FRAC_BITS)

typedef struct {
    float w[64][64][4];
} bilirp_table;

static void bilirp_init(bilirp_table *t)
{
    int i, j;
    for (j = 0; j < 64; j++)
        for (i = 0; i < 64; i++) {
            const float xf = i / 63.0f, yf = j / 63.0f;
            const float w0 = (1.0f - xf) * (1.0f - yf);
            const float w1 = xf * (1.0f - yf);
            const float w2 = (1.0f - xf) * yf;
            t->w[j][i][0] = w0;
            t->w[j][i][1] = w1;
            t->w[j][i][2] = w2;
            t->w[j][i][3] = 1.0f - w0 - w1 - w2;
        }
}

/* One output pixel from the four intermediate pixels around (U,V). */
#define SAMPLE(CH)                                                         \
    do {                                                                   \
        const int64_t iu = U >> FRAC_BITS, iv = V >> FRAC_BITS;            \
        const float *w = wt->w[(V >> (FRAC_BITS - 6)) & 63]                \
                              [(U >> (FRAC_BITS - 6)) & 63];               \
        int c_;                                                            \
        for (c_ = 0; c_ <= (CH); c_++) acc[c_] = 0.0f;                     \
        if (iu >= 0 && iu < W - 1 && iv >= 0 && iv < H - 1) {              \
            const float *p0 = pix + ((size_t)iv * W + (size_t)iu) * ((CH) + 1); \
            const float *p1 = p0 + (size_t)W * ((CH) + 1);                 \
            /* colour is premultiplied: no opacity means nothing at all */ \
            if (p0[CH] != 0.0f || p0[2 * (CH) + 1] != 0.0f ||               \
                p1[CH] != 0.0f || p1[2 * (CH) + 1] != 0.0f)                 \
                for (c_ = 0; c_ <= (CH); c_++)                             \
                    acc[c_] = w[0] * p0[c_] + w[1] * p0[c_ + (CH) + 1] +    \
                              w[2] * p1[c_] + w[3] * p1[c_ + (CH) + 1];     \
        } else if (iu >= -1 && iu < W && iv >= -1 && iv < H) {             \
            int n_;                                                        \
            for (n_ = 0; n_ < 4; n_++) {                                   \
                const int64_t pu = iu + (n_ & 1), pv = iv + (n_ >> 1);      \
                const float *px;                                           \
                if (pu < 0 || pu >= W || pv < 0 || pv >= H)                \
                    continue;   /* outside counts as transparent */        \
                px = pix + ((size_t)pv * W + (size_t)pu) * ((CH) + 1);     \
                for (c_ = 0; c_ <= (CH); c_++)                             \
                    acc[c_] += w[n_] * px[c_];                             \
            }                                                              \
        }                                                                  \
    } while (0)

/* The interior sample: all four pixels inside, no bounds tests. */
#define SAMPLE_IN(CH)                                                      \
    do {                                                                   \
        const int64_t iu = U >> FRAC_BITS, iv = V >> FRAC_BITS;            \
        const float *w = wt->w[(V >> (FRAC_BITS - 6)) & 63]                \
                              [(U >> (FRAC_BITS - 6)) & 63];               \
        const float *p0 = pix + ((size_t)iv * W + (size_t)iu) * ((CH) + 1); \
        const float *p1 = p0 + (size_t)W * ((CH) + 1);                     \
        int c_;                                                            \
        for (c_ = 0; c_ <= (CH); c_++)                                     \
            acc[c_] = w[0] * p0[c_] + w[1] * p0[c_ + (CH) + 1] +            \
                      w[2] * p1[c_] + w[3] * p1[c_ + (CH) + 1];             \
    } while (0)

/* Whether output pixel x of the row samples four pixels inside. */
#define INSIDE(x)                                                          \
    (((U0r + (int64_t)(x) * dUx) >> FRAC_BITS) >= 0 &&                     \
     ((U0r + (int64_t)(x) * dUx) >> FRAC_BITS) < W - 1 &&                  \
     ((V0r + (int64_t)(x) * dVx) >> FRAC_BITS) >= 0 &&                     \
     ((V0r + (int64_t)(x) * dVx) >> FRAC_BITS) < H - 1)

/* The row loop, written once per pixel format: the interior span of the
 * row (found from the linear position, then checked at its ends) runs
 * without bounds tests; the rest takes the general sample. */
#define WARP_ROWS(CH, STORE)                                               \
    for (y = 0; y < oh; y++) {                                             \
        unsigned char *out = image + (size_t)y * scan;                     \
        const int64_t U0r = U0 + (int64_t)y * dUy;                         \
        const int64_t V0r = V0 + (int64_t)y * dVy;                         \
        int64_t U = U0r, V = V0r;                                          \
        int xa, xb;                                                        \
        interior_span(U0r, V0r, dUx, dVx, W, H, ow, &xa, &xb);             \
        while (xa <= xb && !INSIDE(xa)) xa++;                              \
        while (xb >= xa && !INSIDE(xb)) xb--;                              \
        for (x = 0; x < ow; x++, U += dUx, V += dVx, out += bpp) {         \
            float acc[4];                                                  \
            if (x >= xa && x <= xb)                                        \
                SAMPLE_IN(CH);                                             \
            else                                                           \
                SAMPLE(CH);                                                \
            STORE;                                                         \
        }                                                                  \
    }

/* The x range (inclusive) where u(x) in [0, W-1) and v(x) in [0, H-1),
 * from the linear maps; the caller trims the ends exactly. */
static void interior_span(int64_t u0, int64_t v0, int64_t du, int64_t dv,
                          int W, int H, int ow, int *xa, int *xb)
{
    double lo = 0.0, hi = ow - 1.0;
    const double one = (double)FRAC_ONE;
    const double u = u0 / one, v = v0 / one, a = du / one, b = dv / one;
    /* 0 <= u + a x < W - 1 and likewise for v, solved for x */
    if (a > 0) { lo = fmax(lo, (0 - u) / a); hi = fmin(hi, (W - 1 - u) / a); }
    else if (a < 0) { lo = fmax(lo, (W - 1 - u) / a); hi = fmin(hi, (0 - u) / a); }
    else if (!(u >= 0 && u < W - 1)) { lo = 1; hi = 0; }
    if (b > 0) { lo = fmax(lo, (0 - v) / b); hi = fmin(hi, (H - 1 - v) / b); }
    else if (b < 0) { lo = fmax(lo, (H - 1 - v) / b); hi = fmin(hi, (0 - v) / b); }
    else if (!(v >= 0 && v < H - 1)) { lo = 1; hi = 0; }
    if (!(lo <= hi)) { *xa = 1; *xb = 0; return; }
    *xa = (int)floor(lo) - 1;
    *xb = (int)ceil(hi) + 1;
    if (*xa < 0) *xa = 0;
    if (*xb > ow - 1) *xb = ow - 1;
}

/* Positions and steps are clamped so that start + 32767 * (row step +
 * column step) stays far inside int64 (|x| <= 2^20 and |d| <= 2^14 in
 * pixels, with 31 fraction bits): only nearly degenerate views reach the
 * clamps, and there every clamped position is far outside the image. */
static int64_t fixed_clamped(double x, double lim)
{
    if (!(x <= lim)) x = x != x ? 0.0 : lim;   /* NaN -> 0 */
    if (x < -lim) x = -lim;
    return (int64_t)llround(x * (double)FRAC_ONE);
}
#define fixed(x) fixed_clamped((x), 1048576.0)
#define fixed_step(x) fixed_clamped((x), 16384.0)

/* The straightforward warp, kept as the definition the fast one below must
 * reproduce byte for byte (test/test_warp.c compares them). */
void vp_warp_reference(const vpContext *vpc, const vpView *v,
                       const vpIntImage *ib, unsigned char *image)
{
    const int W = ib->width, H = ib->height, CH = ib->channels;
    const float *pix = ib->pix;
    const int ow = vpc->image_width, oh = vpc->image_height;
    const int type = vpc->pixel_type, bpp = vp_pixel_bytes(type);
    const size_t scan = (size_t)vpc->image_bytes_per_scan;
    const double a = v->warp[0][0], b = v->warp[0][1], c = v->warp[0][2];
    const double d = v->warp[1][0], e = v->warp[1][1], f = v->warp[1][2];
    const double det = a * e - b * d;
    /* inverse map: (x,y) -> (u,v) */
    const int64_t dUx = fixed_step(e / det), dUy = fixed_step(-b / det);
    const int64_t dVx = fixed_step(-d / det), dVy = fixed_step(a / det);
    const int64_t U0 = fixed((e * (0 - c) - b * (0 - f)) / det);
    const int64_t V0 = fixed((-d * (0 - c) + a * (0 - f)) / det);
    bilirp_table *wt = vp_alloc(NULL, sizeof(*wt), "warp weights");
    int x, y;

    if (wt == NULL) {
        /* cannot happen in practice (64 KiB); leave a defined image */
        for (y = 0; y < oh; y++)
            memset(image + (size_t)y * scan, 0, (size_t)ow * bpp);
        return;
    }
    bilirp_init(wt);
    if (CH == 1) {
        switch (type) {
        case VP_ALPHA:
            WARP_ROWS(1, out[0] = to_byte(acc[1] * 255.0f)) break;
        case VP_LUMINANCE:
            WARP_ROWS(1, out[0] = to_byte(acc[0])) break;
        default: /* VP_LUMINANCEA */
            WARP_ROWS(1, (out[0] = to_byte(acc[0]),
                          out[1] = to_byte(acc[1] * 255.0f))) break;
        }
    } else {
        switch (type) {
        case VP_ALPHA:
            WARP_ROWS(3, out[0] = to_byte(acc[3] * 255.0f)) break;
        case VP_RGB:
            WARP_ROWS(3, (out[0] = to_byte(acc[0]), out[1] = to_byte(acc[1]),
                          out[2] = to_byte(acc[2]))) break;
        case VP_RGBA:
            WARP_ROWS(3, (out[0] = to_byte(acc[0]), out[1] = to_byte(acc[1]),
                          out[2] = to_byte(acc[2]),
                          out[3] = to_byte(acc[3] * 255.0f))) break;
        case VP_BGR:
            WARP_ROWS(3, (out[0] = to_byte(acc[2]), out[1] = to_byte(acc[1]),
                          out[2] = to_byte(acc[0]))) break;
        default: /* VP_ABGR */
            WARP_ROWS(3, (out[0] = to_byte(acc[3] * 255.0f),
                          out[1] = to_byte(acc[2]), out[2] = to_byte(acc[1]),
                          out[3] = to_byte(acc[0]))) break;
        }
    }
    vp_free(NULL, wt);
}

/* ----------------------------------------------------------------------
 * The fast warp: per pixel the same arithmetic as vp_warp_reference, so
 * the same bytes, with the work that cannot change a byte left out.
 *
 *  - A pixel whose four taps are all zero (every channel 0.0 or -0.0) is
 *    0 in every format and on every path (products and sums of zeros are
 *    zeros, and to_byte maps both zeros to 0), so it is written as 0 with
 *    no interpolation.  A scan of the intermediate image finds, per row,
 *    the first and last pixel with a nonzero channel; per output row the
 *    span whose footprint can reach them follows exactly from the linear
 *    positions (the bounding box), and its ends are then trimmed against
 *    those per-row extents, by blocks of 8 pixels, then pixel by pixel.
 *    Much of a shear-warp image is background: about 60% of brainsmall's
 *    256x256 views.
 *  - The rest takes the reference's path choice (its interior span,
 *    computed by the same function): the interior loop steps the fixed
 *    point positions, needs no bounds tests and computes only the
 *    channels the pixel format stores (in SSE2 vectors where the compiler
 *    targets them, see FAST1_SSE); the few edge pixels use the
 *    reference's general sample.
 *  - The weights are constant data rather than a table built per call.
 *  - Bands of output rows run on vpc->num_threads threads; every pixel is
 *    computed the same way whatever the split, so the image is too.
 */

/* bilirp_init's table as constant data: the compiler folds the very same
 * float operations (IEEE, one rounding each), so every weight has the
 * same bits; the tests compare the two warps on every fraction pair. */
#define WT_F(i) ((i) / 63.0f)
#define WT_W0(i, j) ((1.0f - WT_F(i)) * (1.0f - WT_F(j)))
#define WT_W1(i, j) (WT_F(i) * (1.0f - WT_F(j)))
#define WT_W2(i, j) ((1.0f - WT_F(i)) * WT_F(j))
#define WT_E(j, i) { WT_W0(i, j), WT_W1(i, j), WT_W2(i, j),                \
                     1.0f - WT_W0(i, j) - WT_W1(i, j) - WT_W2(i, j) },
#define WT_C2(j, i) WT_E(j, i) WT_E(j, (i) + 1)
#define WT_C4(j, i) WT_C2(j, i) WT_C2(j, (i) + 2)
#define WT_C8(j, i) WT_C4(j, i) WT_C4(j, (i) + 4)
#define WT_C16(j, i) WT_C8(j, i) WT_C8(j, (i) + 8)
#define WT_C32(j, i) WT_C16(j, i) WT_C16(j, (i) + 16)
#define WT_R1(j) { WT_C32(j, 0) WT_C32(j, 32) },
#define WT_R2(j) WT_R1(j) WT_R1((j) + 1)
#define WT_R4(j) WT_R2(j) WT_R2((j) + 2)
#define WT_R8(j) WT_R4(j) WT_R4((j) + 4)
#define WT_R16(j) WT_R8(j) WT_R8((j) + 8)
#define WT_R32(j) WT_R16(j) WT_R16((j) + 16)
/* aligned: the vector loops load an entry as one vector */
static _Alignas(16) const bilirp_table warp_weights = {
    { WT_R32(0) WT_R32(32) }
};

/* to_byte without branches where the instructions exist (maxss returns
 * its second operand for NaN, minss likewise: NaN -> 0, as to_byte);
 * compilers turn the portable form back into branches. */
#if defined(__SSE2__)
#include <emmintrin.h>
static inline unsigned char to_byte_fast(float x)
{
    const __m128 v = _mm_min_ss(_mm_max_ss(_mm_set_ss(x), _mm_setzero_ps()),
                                _mm_set_ss(255.0f));
    return (unsigned char)_mm_cvttss_si32(v);
}
#else
#define to_byte_fast to_byte
#endif

typedef struct {
    const float *pix;
    int W, H, CH, type, bpp, ow, oh;
    size_t scan;
    unsigned char *image;
    int64_t U0, V0, dUx, dUy, dVx, dVy;
    /* Where output pixels can be nonzero: taps row iv in [vlo, vhi] and
     * column iu in [lft, rgt][iv - vlo] (NULL: anywhere in the box
     * [ulo, uhi]); live == 0: the intermediate image is all zeros. */
    int live;
    int64_t ulo, uhi, vlo, vhi;
    const int *lft, *rgt;
    int bands;
} warp_job;

/* floor(a / b) and ceil(a / b) for b > 0 */
static int64_t floor_div(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}
static int64_t ceil_div(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return (a % b != 0 && a > 0) ? q + 1 : q;
}

/* Narrows [*xa, *xb] to the x with A <= P + x * D <= B (exact). */
static void clip_linear(int64_t P, int64_t D, int64_t A, int64_t B,
                        int64_t *xa, int64_t *xb)
{
    int64_t lo, hi;
    if (D > 0) {
        lo = ceil_div(A - P, D);
        hi = floor_div(B - P, D);
    } else if (D < 0) {
        lo = ceil_div(P - B, -D);
        hi = floor_div(P - A, -D);
    } else {
        if (P < A || P > B)
            *xb = *xa - 1;
        return;
    }
    if (lo > *xa) *xa = lo;
    if (hi < *xb) *xb = hi;
}

/* Whether the pixel at fixed point (U, V), inside the box, has a tap
 * that is not zero (lft, rgt: the job's, indexed by iv). */
#define LIVE_AT(U, V)                                                      \
    (((U) >> FRAC_BITS) >= lft[(V) >> FRAC_BITS] &&                        \
     ((U) >> FRAC_BITS) <= rgt[(V) >> FRAC_BITS])

/* Whether all 8 pixels from (U, V) are 0 (a sufficient test: the rows
 * and columns their taps span do not meet). */
static inline int block_dead(const int *lft, const int *rgt, int64_t U,
                             int64_t V, int64_t dUx, int64_t dVx)
{
    int64_t u0 = U >> FRAC_BITS, u1 = (U + 7 * dUx) >> FRAC_BITS;
    int64_t v0 = V >> FRAC_BITS, v1 = (V + 7 * dVx) >> FRAC_BITS, t;
    if (u0 > u1) { t = u0; u0 = u1; u1 = t; }
    if (v0 > v1) { t = v0; v0 = v1; v1 = t; }
    for (; v0 <= v1; v0++)
        if (u1 >= lft[v0] && u0 <= rgt[v0])
            return 0;
    return 1;
}

/* The x range [*xl, *xr] of output row (U0r, V0r) outside which every
 * pixel is 0; its ends are live pixels.  Empty: *xl > *xr. */
static void live_span(const warp_job *j, int64_t U0r, int64_t V0r,
                      int *xl, int *xr)
{
    const int64_t dUx = j->dUx, dVx = j->dVx;
    int64_t a = 0, b = (int64_t)j->ow - 1, U, V;

    *xl = 0;
    *xr = -1;
    if (!j->live)
        return;
    clip_linear(U0r, dUx, j->ulo * FRAC_ONE, (j->uhi + 1) * FRAC_ONE - 1,
                &a, &b);
    clip_linear(V0r, dVx, j->vlo * FRAC_ONE, (j->vhi + 1) * FRAC_ONE - 1,
                &a, &b);
    if (a > b)
        return;
    if (j->lft != NULL) {
        /* clip_linear is exact: every pixel of [a, b] is in the box, so
         * its taps rows are in [vlo, vhi] */
        const int *const lft = j->lft, *const rgt = j->rgt;
        /* blocks of 8 first: dead if no row they cross has its extent
         * meeting the columns they cross */
        while (a + 7 <= b && block_dead(lft, rgt, U0r + a * dUx,
                                        V0r + a * dVx, dUx, dVx))
            a += 8;
        while (b - 7 >= a && block_dead(lft, rgt, U0r + (b - 7) * dUx,
                                        V0r + (b - 7) * dVx, dUx, dVx))
            b -= 8;
        U = U0r + a * dUx;
        V = V0r + a * dVx;
        while (a <= b && !LIVE_AT(U, V)) {
            a++;
            U += dUx;
            V += dVx;
        }
        U = U0r + b * dUx;
        V = V0r + b * dVx;
        while (b >= a && !LIVE_AT(U, V)) {
            b--;
            U -= dUx;
            V -= dVx;
        }
    }
    if (a <= b) {
        *xl = (int)a;
        *xr = (int)b;
    }
}

/* Channel c of the interior sample, the reference's expression. */
#define BIL(c) (w[0] * p0[c] + w[1] * p0[(c) + PS] +                        \
                w[2] * p1[c] + w[3] * p1[(c) + PS])
#define ACC(c) acc[c]

/* The stores per format, from VAL(channel). */
#define PUT_A1(VAL) out[0] = to_byte_fast(VAL(1) * 255.0f)
#define PUT_L(VAL) out[0] = to_byte_fast(VAL(0))
#define PUT_LA(VAL) (out[0] = to_byte_fast(VAL(0)),                        \
                     out[1] = to_byte_fast(VAL(1) * 255.0f))
#define PUT_A3(VAL) out[0] = to_byte_fast(VAL(3) * 255.0f)
#define PUT_RGB(VAL) (out[0] = to_byte_fast(VAL(0)),                       \
                      out[1] = to_byte_fast(VAL(1)),                       \
                      out[2] = to_byte_fast(VAL(2)))
#define PUT_RGBA(VAL) (PUT_RGB(VAL), out[3] = to_byte_fast(VAL(3) * 255.0f))
#define PUT_BGR(VAL) (out[0] = to_byte_fast(VAL(2)),                       \
                      out[1] = to_byte_fast(VAL(1)),                       \
                      out[2] = to_byte_fast(VAL(0)))
#define PUT_ABGR(VAL) (out[0] = to_byte_fast(VAL(3) * 255.0f),             \
                       out[1] = to_byte_fast(VAL(2)),                      \
                       out[2] = to_byte_fast(VAL(1)),                      \
                       out[3] = to_byte_fast(VAL(0)))

/* Pixels XA..XB of the row through the reference's general sample. */
#define GENERAL(CH, PUT, XA, XB)                                           \
    for (x = (XA); x <= (XB); x++) {                                       \
        const int64_t U = U0r + (int64_t)x * dUx, V = V0r + (int64_t)x * dVx; \
        unsigned char *out = row + (size_t)x * bpp;                        \
        float acc[4];                                                      \
        SAMPLE(CH);                                                        \
        PUT(ACC);                                                          \
    }

/* Pixels XA..XB of the row, all four taps inside. */
#define FAST(CH, PUT, XA, XB)                                              \
    do {                                                                   \
        const int PS = (CH) + 1;                                           \
        const size_t rowfl = (size_t)W * PS;                               \
        int64_t U = U0r + (int64_t)(XA) * dUx, V = V0r + (int64_t)(XA) * dVx; \
        unsigned char *out = row + (size_t)(XA) * bpp;                     \
        for (x = (XA); x <= (XB); x++, U += dUx, V += dVx, out += bpp) {   \
            const int64_t t = U >> (FRAC_BITS - 6), s = V >> (FRAC_BITS - 6); \
            const float *w = wt->w[s & 63][t & 63];                        \
            const float *p0 = pix + (size_t)(s >> 6) * rowfl +             \
                              (size_t)(t >> 6) * PS;                       \
            const float *p1 = p0 + rowfl;                                  \
            PUT(BIL);                                                      \
        }                                                                  \
    } while (0)

/* The rows y0..y1-1 in one format. */
#define FAST_ROWS(CH, PUT, SPAN)                                           \
    for (y = y0; y < y1; y++) {                                            \
        unsigned char *const row = j->image + (size_t)y * j->scan;         \
        const int64_t U0r = j->U0 + (int64_t)y * j->dUy;                   \
        const int64_t V0r = j->V0 + (int64_t)y * j->dVy;                   \
        int xl, xr, xa, xb, fa, fb;                                        \
        live_span(j, U0r, V0r, &xl, &xr);                                  \
        if (xl > xr) {                                                     \
            memset(row, 0, (size_t)ow * bpp);                              \
            continue;                                                      \
        }                                                                  \
        memset(row, 0, (size_t)xl * bpp);                                  \
        memset(row + (size_t)(xr + 1) * bpp, 0, (size_t)(ow - 1 - xr) * bpp); \
        /* the reference's split between interior and general samples */ \
        interior_span(U0r, V0r, dUx, dVx, W, H, ow, &xa, &xb);             \
        while (xa <= xb && !INSIDE(xa)) xa++;                              \
        while (xb >= xa && !INSIDE(xb)) xb--;                              \
        fa = xa > xl ? xa : xl;                                            \
        fb = xb < xr ? xb : xr;                                            \
        if (fa > fb) {                                                     \
            GENERAL(CH, PUT, xl, xr)                                       \
        } else {                                                           \
            GENERAL(CH, PUT, xl, fa - 1)                                   \
            SPAN(fa, fb);                                                  \
            GENERAL(CH, PUT, fb + 1, xr)                                   \
        }                                                                  \
    }

/* One function per format: each inner loop gets the registers to itself. */
#define DEFINE_BAND(NAME, CH, PUT, SPAN)                                   \
    static void NAME(const warp_job *j, int y0, int y1)                    \
    {                                                                      \
        const int W = j->W, H = j->H, ow = j->ow, bpp = j->bpp;            \
        const int64_t dUx = j->dUx, dVx = j->dVx;                          \
        const float *pix = j->pix;                                         \
        const bilirp_table *wt = &warp_weights;                            \
        int x, y;                                                          \
        FAST_ROWS(CH, PUT, SPAN)                                           \
    }
#if defined(__SSE2__)
/*
 * The interior loops in SSE2 vectors, same operations in the same order:
 *
 * one colour channel: per pixel the four products w[n] * tap[n] of a
 * channel form one vector (the two taps of a row are one unaligned load,
 * a shuffle picks the channel); a 4x4 transpose over four pixels then
 * gives the reference's ((p0 + p1) + p2) + p3 lane-wise, four pixels at
 * once, and the clamp, conversion and byte packing work on all four;
 *
 * three colour channels: the taps are (r, g, b, a) vectors, so the sum
 * of the four broadcast-weight products is every channel of one pixel in
 * the reference's order; the opacity lane is multiplied by 255, the
 * colour lanes by 1 (exact).
 *
 * Clamp: maxps returns its second operand (0) for NaN, as to_byte.
 */
#define SSE_BYTES(X)                                                       \
    _mm_packus_epi16(_mm_packs_epi32(_mm_cvttps_epi32(_mm_min_ps(          \
        _mm_max_ps((X), _mm_setzero_ps()), _mm_set1_ps(255.0f))),          \
        _mm_setzero_si128()), _mm_setzero_si128())

/* The products of pixel K of four (at U, V; steps to the next). */
#define FAST1_TAPS(WHAT, K)                                                \
    do {                                                                   \
        const int64_t t = U >> (FRAC_BITS - 6), s = V >> (FRAC_BITS - 6);  \
        const __m128 w_ = _mm_load_ps(wt->w[s & 63][t & 63]);              \
        const float *p0 = pix + (size_t)(s >> 6) * rowfl +                 \
                          (size_t)(t >> 6) * 2;                            \
        const __m128 r0_ = _mm_loadu_ps(p0), r1_ = _mm_loadu_ps(p0 + rowfl); \
        if ((WHAT) != 1)                                                   \
            c_[K] = _mm_mul_ps(w_, _mm_shuffle_ps(r0_, r1_,                \
                                                  _MM_SHUFFLE(2, 0, 2, 0))); \
        if ((WHAT) != 0)                                                   \
            a_[K] = _mm_mul_ps(w_, _mm_shuffle_ps(r0_, r1_,                \
                                                  _MM_SHUFFLE(3, 1, 3, 1))); \
        U += dUx;                                                          \
        V += dVx;                                                          \
    } while (0)

/* WHAT: 0 the colour, 1 the opacity, 2 both (interleaved) */
#define FAST1_SSE(WHAT, PUT, XA, XB)                                       \
    do {                                                                   \
        const size_t rowfl = (size_t)W * 2;                                \
        int64_t U = U0r + (int64_t)(XA) * dUx, V = V0r + (int64_t)(XA) * dVx; \
        unsigned char *out = row + (size_t)(XA) * bpp;                     \
        int n_ = (XB) - (XA) + 1;                                          \
        for (; n_ >= 4; n_ -= 4) {                                         \
            __m128 c_[4], a_[4];                                           \
            __m128i bc_ = _mm_setzero_si128(), ba_ = _mm_setzero_si128();  \
            /* unrolled: the products stay in registers */                 \
            FAST1_TAPS(WHAT, 0);                                           \
            FAST1_TAPS(WHAT, 1);                                           \
            FAST1_TAPS(WHAT, 2);                                           \
            FAST1_TAPS(WHAT, 3);                                           \
            if ((WHAT) != 1) {                                             \
                _MM_TRANSPOSE4_PS(c_[0], c_[1], c_[2], c_[3]);             \
                bc_ = SSE_BYTES(_mm_add_ps(_mm_add_ps(_mm_add_ps(c_[0],    \
                                           c_[1]), c_[2]), c_[3]));        \
            }                                                              \
            if ((WHAT) != 0) {                                             \
                _MM_TRANSPOSE4_PS(a_[0], a_[1], a_[2], a_[3]);             \
                ba_ = SSE_BYTES(_mm_mul_ps(_mm_add_ps(_mm_add_ps(          \
                          _mm_add_ps(a_[0], a_[1]), a_[2]), a_[3]),        \
                          _mm_set1_ps(255.0f)));                           \
            }                                                              \
            if ((WHAT) == 2) {                                             \
                _mm_storel_epi64((__m128i *)(void *)out,                   \
                                 _mm_unpacklo_epi8(bc_, ba_));             \
                out += 8;                                                  \
            } else {                                                       \
                const int v4_ = _mm_cvtsi128_si32((WHAT) ? ba_ : bc_);     \
                memcpy(out, &v4_, 4);                                      \
                out += 4;                                                  \
            }                                                              \
        }                                                                  \
        for (; n_ > 0; n_--, U += dUx, V += dVx, out += bpp) {             \
            const int PS = 2;                                              \
            const int64_t t = U >> (FRAC_BITS - 6), s = V >> (FRAC_BITS - 6); \
            const float *w = wt->w[s & 63][t & 63];                        \
            const float *p0 = pix + (size_t)(s >> 6) * rowfl +             \
                              (size_t)(t >> 6) * PS;                       \
            const float *p1 = p0 + rowfl;                                  \
            PUT(BIL);                                                      \
        }                                                                  \
    } while (0)

/* BYTES: the stores from b_[0..3] = (r, g, b, a) */
#define FAST3_SSE(BYTES, XA, XB)                                           \
    do {                                                                   \
        const size_t rowfl = (size_t)W * 4;                                \
        const __m128 scale_ = _mm_set_ps(255.0f, 1.0f, 1.0f, 1.0f);        \
        int64_t U = U0r + (int64_t)(XA) * dUx, V = V0r + (int64_t)(XA) * dVx; \
        unsigned char *out = row + (size_t)(XA) * bpp;                     \
        for (x = (XA); x <= (XB); x++, U += dUx, V += dVx, out += bpp) {   \
            const int64_t t = U >> (FRAC_BITS - 6), s = V >> (FRAC_BITS - 6); \
            const __m128 w_ = _mm_load_ps(wt->w[s & 63][t & 63]);          \
            const float *p0 = pix + (size_t)(s >> 6) * rowfl +             \
                              (size_t)(t >> 6) * 4;                        \
            const float *p1 = p0 + rowfl;                                  \
            __m128 acc_ = _mm_mul_ps(_mm_shuffle_ps(w_, w_, 0x00),         \
                                     _mm_loadu_ps(p0));                    \
            unsigned char b_[4];                                           \
            int v4_;                                                       \
            acc_ = _mm_add_ps(acc_, _mm_mul_ps(_mm_shuffle_ps(w_, w_, 0x55), \
                                               _mm_loadu_ps(p0 + 4)));     \
            acc_ = _mm_add_ps(acc_, _mm_mul_ps(_mm_shuffle_ps(w_, w_, 0xaa), \
                                               _mm_loadu_ps(p1)));         \
            acc_ = _mm_add_ps(acc_, _mm_mul_ps(_mm_shuffle_ps(w_, w_, 0xff), \
                                               _mm_loadu_ps(p1 + 4)));     \
            v4_ = _mm_cvtsi128_si32(SSE_BYTES(_mm_mul_ps(acc_, scale_)));  \
            memcpy(b_, &v4_, 4);                                           \
            BYTES;                                                         \
        }                                                                  \
    } while (0)

#define B_A3 (out[0] = b_[3])
#define B_RGB (out[0] = b_[0], out[1] = b_[1], out[2] = b_[2])
#define B_RGBA memcpy(out, b_, 4)
#define B_BGR (out[0] = b_[2], out[1] = b_[1], out[2] = b_[0])
#define B_ABGR (out[0] = b_[3], out[1] = b_[2], out[2] = b_[1], out[3] = b_[0])

#define SPAN_A1(A, B) FAST1_SSE(1, PUT_A1, A, B)
#define SPAN_L(A, B) FAST1_SSE(0, PUT_L, A, B)
#define SPAN_LA(A, B) FAST1_SSE(2, PUT_LA, A, B)
#define SPAN_A3(A, B) FAST3_SSE(B_A3, A, B)
#define SPAN_RGB(A, B) FAST3_SSE(B_RGB, A, B)
#define SPAN_RGBA(A, B) FAST3_SSE(B_RGBA, A, B)
#define SPAN_BGR(A, B) FAST3_SSE(B_BGR, A, B)
#define SPAN_ABGR(A, B) FAST3_SSE(B_ABGR, A, B)
#else
#define SPAN_A1(A, B) FAST(1, PUT_A1, A, B)
#define SPAN_L(A, B) FAST(1, PUT_L, A, B)
#define SPAN_LA(A, B) FAST(1, PUT_LA, A, B)
#define SPAN_A3(A, B) FAST(3, PUT_A3, A, B)
#define SPAN_RGB(A, B) FAST(3, PUT_RGB, A, B)
#define SPAN_RGBA(A, B) FAST(3, PUT_RGBA, A, B)
#define SPAN_BGR(A, B) FAST(3, PUT_BGR, A, B)
#define SPAN_ABGR(A, B) FAST(3, PUT_ABGR, A, B)
#endif

DEFINE_BAND(band_a1, 1, PUT_A1, SPAN_A1)
DEFINE_BAND(band_l, 1, PUT_L, SPAN_L)
DEFINE_BAND(band_la, 1, PUT_LA, SPAN_LA)
DEFINE_BAND(band_a3, 3, PUT_A3, SPAN_A3)
DEFINE_BAND(band_rgb, 3, PUT_RGB, SPAN_RGB)
DEFINE_BAND(band_rgba, 3, PUT_RGBA, SPAN_RGBA)
DEFINE_BAND(band_bgr, 3, PUT_BGR, SPAN_BGR)
DEFINE_BAND(band_abgr, 3, PUT_ABGR, SPAN_ABGR)

static void warp_band(void *arg, int index, int count)
{
    const warp_job *j = arg;
    const int y0 = (int)((int64_t)j->oh * index / count);
    const int y1 = (int)((int64_t)j->oh * (index + 1) / count);

    if (j->CH == 1) {
        switch (j->type) {
        case VP_ALPHA: band_a1(j, y0, y1); break;
        case VP_LUMINANCE: band_l(j, y0, y1); break;
        default: /* VP_LUMINANCEA */ band_la(j, y0, y1); break;
        }
    } else {
        switch (j->type) {
        case VP_ALPHA: band_a3(j, y0, y1); break;
        case VP_RGB: band_rgb(j, y0, y1); break;
        case VP_RGBA: band_rgba(j, y0, y1); break;
        case VP_BGR: band_bgr(j, y0, y1); break;
        default: /* VP_ABGR */ band_abgr(j, y0, y1); break;
        }
    }
}

/* Whether any of the 16 floats at p is nonzero (not 0.0 or -0.0): on
 * the bits, so the loop is all integer ORs (NaN counts as nonzero, as
 * for != 0.0f). */
static inline int any16(const float *p)
{
    uint64_t w[8], m;
    memcpy(w, p, sizeof(w));
    m = ((w[0] | w[1]) | (w[2] | w[3])) | ((w[4] | w[5]) | (w[6] | w[7]));
    return (m & UINT64_C(0x7fffffff7fffffff)) != 0;
}

/* Index of the first value != 0 in p[0..n-1], or n. */
static size_t first_nonzero(const float *p, size_t n)
{
    size_t k = 0;
    while (k + 16 <= n && !any16(p + k))
        k += 16;
    while (k < n && p[k] == 0.0f)
        k++;
    return k;
}

/* One past the last value != 0 in p[0..n-1], or 0. */
static size_t end_nonzero(const float *p, size_t n)
{
    size_t k = n;
    while (k >= 16 && !any16(p + k - 16))
        k -= 16;
    while (k > 0 && p[k - 1] == 0.0f)
        k--;
    return k;
}

/* The pixels of intermediate row r (width W, PS floats a pixel) that can
 * hold anything: [*lo, *hi], or *lo = W, *hi = -2 for an empty row. */
void vp_row_extent(const float *r, int W, int PS, int *lo, int *hi)
{
    const size_t n = (size_t)W * PS;
    const size_t a = first_nonzero(r, n);
    if (a == n) {
        *lo = W;
        *hi = -2;
        return;
    }
    *lo = (int)(a / PS);
    *hi = (int)((end_nonzero(r, n) - 1) / PS);
}

/* Fills j's live region from a scan of the intermediate image; *buf is
 * the allocation to free (NULL if it failed: then the box is the whole
 * image, correct but slower). */
static void find_live(warp_job *j, int **buf)
{
    const int W = j->W, H = j->H, PS = j->CH + 1;
    const size_t n = (size_t)W * PS;
    int *lo, *hi, *lft, *rgt;
    int v, vmin = -1, vmax = -1, umin = W, umax = -1;

    *buf = NULL;
    j->live = 0;
    j->lft = j->rgt = NULL;
    if (W <= 0 || H <= 0 || j->pix == NULL)
        return;
    *buf = vp_alloc(NULL, (size_t)4 * ((size_t)H + 1) * sizeof(int),
                    "warp row extents");
    if (*buf == NULL) {
        j->live = 1;
        j->ulo = -1;
        j->uhi = W - 1;
        j->vlo = -1;
        j->vhi = H - 1;
        return;
    }
    lo = *buf;
    hi = lo + H;
    lft = hi + H;
    rgt = lft + H + 1;
    for (v = 0; v < H; v++) {
        vp_row_extent(j->pix + (size_t)v * n, W, PS, &lo[v], &hi[v]);
        if (lo[v] == W)
            continue;       /* empty: no column qualifies */
        if (vmin < 0)
            vmin = v;
        vmax = v;
        if (lo[v] < umin) umin = lo[v];
        if (hi[v] > umax) umax = hi[v];
    }
    if (vmin < 0)
        return;
    j->live = 1;
    j->ulo = umin - 1;
    j->uhi = umax;
    j->vlo = vmin - 1;
    j->vhi = vmax;
    /* taps rows iv and iv+1, columns iu and iu+1; entry iv + 1 for iv in
     * -1 .. H-1, so the arrays are indexed by iv from lft + 1 */
    for (v = -1; v < H; v++) {
        int l = W, r = -2;
        if (v >= 0) { l = lo[v]; r = hi[v]; }
        if (v + 1 < H) {
            if (lo[v + 1] < l) l = lo[v + 1];
            if (hi[v + 1] > r) r = hi[v + 1];
        }
        lft[v + 1] = l - 1;
        rgt[v + 1] = r;
    }
    j->lft = lft + 1;
    j->rgt = rgt + 1;
}

/* A thread's band must pay for waking it (some 5-15 microseconds) and
 * for reading intermediate rows that the other threads composited into
 * their own caches: at 256 x 256 (64K pixels) two threads warped in
 * 0.095-0.103 ms against 0.070-0.072 on one, at 512 x 512 in 0.15-0.19
 * against 0.21 (bench_warp), so a band is at least 64K output pixels. */
int vp_warp_threads(const vpContext *vpc)
{
    const int64_t px = (int64_t)vpc->image_width * vpc->image_height;
    int n = vpc->num_threads;
    if ((int64_t)n * 65536 > px)
        n = (int)(px / 65536);
    if (n > vpc->image_height)
        n = vpc->image_height;
    if (n < 1)
        n = 1;
    return n;
}

void vp_warp(vpContext *vpc, const vpView *v, const vpIntImage *ib,
             unsigned char *image)
{
    vp_warp_n(vpc, v, ib, image, vp_warp_threads(vpc));
}

void vp_warp_n(vpContext *vpc, const vpView *v, const vpIntImage *ib,
               unsigned char *image, int n)
{
    /* the reference's positions and steps, the same expressions */
    const double a = v->warp[0][0], b = v->warp[0][1], c = v->warp[0][2];
    const double d = v->warp[1][0], e = v->warp[1][1], f = v->warp[1][2];
    const double det = a * e - b * d;
    warp_job j;
    int *buf;

    j.pix = ib->pix;
    j.W = ib->width;
    j.H = ib->height;
    j.CH = ib->channels;
    j.type = vpc->pixel_type;
    j.bpp = vp_pixel_bytes(j.type);
    j.ow = vpc->image_width;
    j.oh = vpc->image_height;
    j.scan = (size_t)vpc->image_bytes_per_scan;
    j.image = image;
    j.dUx = fixed_step(e / det);
    j.dUy = fixed_step(-b / det);
    j.dVx = fixed_step(-d / det);
    j.dVy = fixed_step(a / det);
    j.U0 = fixed((e * (0 - c) - b * (0 - f)) / det);
    j.V0 = fixed((-d * (0 - c) + a * (0 - f)) / det);
    if (j.ow <= 0 || j.oh <= 0)
        return;
    find_live(&j, &buf);
    if (n > 1)
        vp_parallel_pool(vpc, n, warp_band, &j);
    else
        warp_band(&j, 0, 1);
    vp_free(NULL, buf);
}
