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
            for (c_ = 0; c_ <= (CH); c_++)                                 \
                acc[c_] = w[0] * p0[c_] + w[1] * p0[c_ + (CH) + 1] +        \
                          w[2] * p1[c_] + w[3] * p1[c_ + (CH) + 1];         \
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

/* The row loop, written once per pixel format. */
#define WARP_ROWS(CH, STORE)                                               \
    for (y = 0; y < oh; y++) {                                             \
        unsigned char *out = image + (size_t)y * scan;                     \
        int64_t U = U0 + (int64_t)y * dUy, V = V0 + (int64_t)y * dVy;      \
        for (x = 0; x < ow; x++, U += dUx, V += dVx, out += bpp) {         \
            float acc[4];                                                  \
            SAMPLE(CH);                                                    \
            STORE;                                                         \
        }                                                                  \
    }

static int64_t fixed(double x)
{
    /* positions far outside the image all behave alike: clamp them */
    if (x > 1e9) x = 1e9;
    if (x < -1e9) x = -1e9;
    return (int64_t)llround(x * (double)FRAC_ONE);
}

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
    const int64_t dUx = fixed(e / det), dUy = fixed(-b / det);
    const int64_t dVx = fixed(-d / det), dVy = fixed(a / det);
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
