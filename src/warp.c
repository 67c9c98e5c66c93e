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

void vp_warp(const vpContext *vpc, const vpView *v, const vpIntImage *ib,
             unsigned char *image)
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
