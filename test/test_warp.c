/*
 * test_warp.c: the fast warp (vp_warp) against the straightforward one it
 * must reproduce (vp_warp_reference), byte for byte, on random and real
 * intermediate images, random and real warp matrices, every pixel type,
 * padded scanlines (whose padding must stay untouched), degenerate sizes
 * and every thread count.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "vp_internal.h"

static uint64_t rng = 0x9e3779b97f4a7c15ull;

static uint32_t rnd(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 11);
}

static double urand(void)    /* [0, 1) */
{
    return rnd() / 2097152.0 / 1024.0;
}

static int irand(int lo, int hi)    /* [lo, hi] */
{
    return lo + (int)(rnd() % (uint32_t)(hi - lo + 1));
}

/* The (channels, pixel type) pairs vp_check_image accepts. */
static const struct { int ch, type; } formats[] = {
    { 1, VP_ALPHA }, { 1, VP_LUMINANCE }, { 1, VP_LUMINANCEA },
    { 3, VP_ALPHA }, { 3, VP_RGB }, { 3, VP_RGBA }, { 3, VP_BGR },
    { 3, VP_ABGR },
};
#define NFORMATS ((int)(sizeof(formats) / sizeof(formats[0])))

/* One pixel's channels: colour first, opacity last. */
static void random_pixel(float *px, int CH)
{
    int c, k = irand(0, 9);
    for (c = 0; c <= CH; c++) {
        switch (k) {
        case 0: case 1: case 2: px[c] = 0.0f; break;
        case 3: px[c] = c == CH ? 1.0f : 255.0f; break;          /* opaque */
        case 4: px[c] = c == CH ? 0.0f : (float)(urand() * 300); /* alpha 0 */
            break;
        case 5: px[c] = c == CH ? 1.0f : (float)irand(0, 1); break;
        case 6: px[c] = -0.0f; break;
        case 7: px[c] = c == CH ? (float)urand() : (float)(urand() * 400);
            break;     /* above 255: clamps */
        default: px[c] = c == CH ? (float)urand() : (float)(urand() * 255);
        }
    }
}

/* kind 0: noise; 1: a blob (ellipse, random inside, with holes) on a
 * zero background; 2: all zero; 3: all opaque white; 4: one pixel;
 * 5: plateaus of integer colours and opacities k/4: there the four
 * products sum to within an ulp or two of an integer, so truncation
 * exposes any change in the order or rounding of the operations. */
static void fill_image(vpIntImage *ib, int W, int H, int CH, int kind)
{
    const int PS = CH + 1;
    const double cu = urand() * W, cv = urand() * H;
    const double ru = 0.5 + urand() * W * 0.6, rv = 0.5 + urand() * H * 0.6;
    const int one_u = irand(0, W - 1), one_v = irand(0, H - 1);
    const unsigned seed = rnd();
    int u, v, c;

    ib->width = W;
    ib->height = H;
    ib->channels = CH;
    ib->cap = (size_t)W * H;
    ib->pix = malloc((size_t)W * H * PS * sizeof(float));
    ib->lnk = NULL;
    assert_non_null(ib->pix);
    for (v = 0; v < H; v++)
        for (u = 0; u < W; u++) {
            float *px = ib->pix + ((size_t)v * W + u) * PS;
            const double du = (u - cu) / ru, dv = (v - cv) / rv;
            switch (kind) {
            case 0:
                random_pixel(px, CH);
                break;
            case 1:
                if (du * du + dv * dv <= 1.0 && irand(0, 15) != 0)
                    random_pixel(px, CH);
                else
                    for (c = 0; c < PS; c++) px[c] = 0.0f;
                break;
            case 2:
                for (c = 0; c < PS; c++) px[c] = 0.0f;
                break;
            case 3:
                for (c = 0; c < PS; c++) px[c] = c == CH ? 1.0f : 255.0f;
                break;
            case 5: {
                /* 3x3 blocks, a hash of the block for the value */
                const unsigned h = (unsigned)((u / 3) * 73856093u ^
                                              (v / 3) * 19349663u ^ seed);
                for (c = 0; c < CH; c++)
                    px[c] = (float)((h >> (c * 7)) % 256);
                px[CH] = (float)((h >> 25) % 5) / 4.0f;
                if (h % 7 == 0)
                    for (c = 0; c < PS; c++) px[c] = 0.0f;
                break;
            }
            default:
                for (c = 0; c < PS; c++) px[c] = 0.0f;
                if (u == one_u && v == one_v)
                    for (c = 0; c < PS; c++) px[c] = c == CH ? 0.5f : 77.0f;
            }
        }
}

/* A random affine warp: scales 0.3..3 (independent: non-square pixels),
 * any rotation, flips, a little shear, the image placed anywhere from
 * well off the left/top to well off the right/bottom. */
static void random_warp(vpView *v, int W, int H, int ow, int oh)
{
    const double sx = 0.3 * pow(10.0, urand()), sy = 0.3 * pow(10.0, urand());
    const double th = urand() * 2 * M_PI, sh = (urand() - 0.5) * 0.4;
    const double fx = irand(0, 1) ? -1 : 1, fy = irand(0, 1) ? -1 : 1;
    const double a = sx * fx, b = sh * sy * fy, d = 0, e = sy * fy;
    const double cx = (urand() * 2.0 - 0.5) * ow;
    const double cy = (urand() * 2.0 - 0.5) * oh;
    int axis_aligned = irand(0, 4) == 0;

    memset(v, 0, sizeof(*v));
    if (axis_aligned) {
        /* exact fractions: positions on pixel centres and edges */
        v->warp[0][0] = irand(0, 1) ? 1.0 : 2.0;
        v->warp[1][1] = irand(0, 1) ? 1.0 : 0.5;
        if (irand(0, 1)) v->warp[0][0] = -v->warp[0][0];
        v->warp[0][2] = irand(-W, ow);
        v->warp[1][2] = irand(-H, oh) + (irand(0, 1) ? 0.5 : 0.0);
    } else {
        v->warp[0][0] = cos(th) * a - sin(th) * d;
        v->warp[0][1] = cos(th) * b - sin(th) * e;
        v->warp[1][0] = sin(th) * a + cos(th) * d;
        v->warp[1][1] = sin(th) * b + cos(th) * e;
        v->warp[0][2] = cx - (v->warp[0][0] * W + v->warp[0][1] * H) / 2;
        v->warp[1][2] = cy - (v->warp[1][0] * W + v->warp[1][1] * H) / 2;
    }
    v->warp[2][2] = 1.0;
}

/* Warps ib with both functions into buffers of the given padding (the
 * same background pattern) and checks them equal, padding included. */
static void compare_once(vpContext *vpc, const vpView *v, const vpIntImage *ib,
                         int ow, int oh, int type, int pad)
{
    const int bpp = vp_pixel_bytes(type);
    const int scan = ow * bpp + pad;
    const size_t size = (size_t)scan * oh + 16;
    unsigned char *ref = malloc(size), *out = malloc(size);
    size_t i;
    int x, y;

    assert_non_null(ref);
    assert_non_null(out);
    for (i = 0; i < size; i++)
        ref[i] = out[i] = (unsigned char)(i * 7 + 3);
    assert_int_equal(vpSetImage(vpc, out, ow, oh, scan, type), VP_OK);
    vp_warp_reference(vpc, v, ib, ref);
    vp_warp(vpc, v, ib, out);
    if (memcmp(ref, out, size) != 0) {
        for (i = 0; i < size && ref[i] == out[i]; i++)
            ;
        fail_msg("warp differs at byte %zu (row %zu): %d vs reference %d; "
                 "type %d, %d channels, %dx%d -> %dx%d, warp "
                 "%.17g %.17g %.17g / %.17g %.17g %.17g",
                 i, i / scan, out[i], ref[i], type, ib->channels,
                 ib->width, ib->height, ow, oh, v->warp[0][0], v->warp[0][1],
                 v->warp[0][2], v->warp[1][0], v->warp[1][1], v->warp[1][2]);
    }
    /* neither writes the padding nor past the last row */
    for (y = 0; y < oh; y++)
        for (x = ow * bpp; x < scan; x++) {
            i = (size_t)y * scan + x;
            assert_int_equal(out[i], (unsigned char)(i * 7 + 3));
        }
    for (i = (size_t)scan * oh; i < size; i++)
        assert_int_equal(out[i], (unsigned char)(i * 7 + 3));
    free(ref);
    free(out);
}

static void test_random_images(void **state)
{
    vpContext *vpc = vpCreateContext();
    int n, f;
    (void)state;
    assert_non_null(vpc);
    for (n = 0; n < 48; n++) {
        const int W = n < 2 ? 1 : irand(1, 40), H = n < 2 ? 1 : irand(1, 40);
        const int ow = n == 2 ? 1 : irand(1, 48);
        const int oh = n == 3 ? 1 : irand(1, 48);
        const int kind = n < 6 ? n : irand(0, 5);
        vpIntImage ib[2];
        vpView v;
        fill_image(&ib[0], W, H, 1, kind);
        fill_image(&ib[1], W, H, 3, kind);
        random_warp(&v, W, H, ow, oh);
        for (f = 0; f < NFORMATS; f++)
            compare_once(vpc, &v, &ib[formats[f].ch == 3], ow, oh,
                         formats[f].type, irand(0, 5));
        free(ib[0].pix);
        free(ib[1].pix);
    }
    vpDestroyContext(vpc);
}

/* Matrices at the edges: identity, exact half-pixel shifts, 90 degree
 * turns, flips, images larger than the output and far smaller, a nearly
 * singular and a singular matrix (the positions clamp). */
static void test_special_warps(void **state)
{
    static const double m[][6] = {
        { 1, 0, 0, 0, 1, 0 },
        { 1, 0, 0.5, 0, 1, -0.5 },
        { 0, 1, 0, -1, 0, 30 },
        { 0, -1, 30, 1, 0, 0 },
        { -1, 0, 29, 0, -1, 29 },
        { 3, 0, -40, 0, 3, -40 },
        { 0.3, 0, 20, 0, 0.3, 20 },
        { 2, 0, -1, 0, 1.5, -1 },
        { 1e-7, 0, 10, 0, 1e-7, 10 },
        { 1, 2, 3, 2, 4, 5 },                    /* det = 0 */
        { 1, 0, -1e9, 0, 1, 1e9 },               /* far off screen */
        { 0.7071, -0.7071, 15, 0.7071, 0.7071, -5 },
    };
    vpContext *vpc = vpCreateContext();
    int i, f, k;
    (void)state;
    assert_non_null(vpc);
    for (i = 0; i < (int)(sizeof(m) / sizeof(m[0])); i++) {
        for (k = 0; k < 3; k++) {
            vpIntImage ib[2];
            vpView v;
            const int W = k == 2 ? 1 : 30, H = k == 2 ? 1 : 29;
            const int kind = k == 1 ? 1 : 5;
            fill_image(&ib[0], W, H, 1, kind);
            fill_image(&ib[1], W, H, 3, kind);
            memset(&v, 0, sizeof(v));
            v.warp[0][0] = m[i][0]; v.warp[0][1] = m[i][1];
            v.warp[0][2] = m[i][2]; v.warp[1][0] = m[i][3];
            v.warp[1][1] = m[i][4]; v.warp[1][2] = m[i][5];
            v.warp[2][2] = 1;
            for (f = 0; f < NFORMATS; f++)
                compare_once(vpc, &v, &ib[formats[f].ch == 3], 33, 31,
                             formats[f].type, f & 3);
            free(ib[0].pix);
            free(ib[1].pix);
        }
    }
    vpDestroyContext(vpc);
}

/* Position steps just above 1/64 pixel in both directions: consecutive
 * pixels walk through every one of the 64 x 64 weight pairs, so each
 * entry of the weight table is checked against the reference's. */
static void test_every_weight(void **state)
{
    vpContext *vpc = vpCreateContext();
    vpIntImage ib[2];
    vpView v;
    int f;
    (void)state;
    assert_non_null(vpc);
    fill_image(&ib[0], 4, 4, 1, 0);
    fill_image(&ib[1], 4, 4, 3, 0);
    /* constant taps: each sum is within an ulp or two of the constant,
     * so a weight that differs in its last bit changes the truncation */
    {
        int i;
        for (i = 0; i < 16; i++) {
            ib[0].pix[i * 2] = 201.0f;
            ib[0].pix[i * 2 + 1] = 1.0f;
            ib[1].pix[i * 4] = 201.0f;
            ib[1].pix[i * 4 + 1] = 97.0f;
            ib[1].pix[i * 4 + 2] = 3.0f;
            ib[1].pix[i * 4 + 3] = 1.0f;
        }
    }
    memset(&v, 0, sizeof(v));
    v.warp[0][0] = 64.0 / 1.0005;
    v.warp[1][1] = 64.0 / 1.0007;
    v.warp[0][2] = -64.0 * 0.9;     /* u from 0.9: interior taps */
    v.warp[1][2] = -64.0 * 0.93;
    v.warp[2][2] = 1;
    for (f = 0; f < NFORMATS; f++)
        compare_once(vpc, &v, &ib[formats[f].ch == 3], 66, 66,
                     formats[f].type, 1);
    free(ib[0].pix);
    free(ib[1].pix);
    vpDestroyContext(vpc);
}

/* ---- real views of a small volume ---- */

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
} voxel;

#define XL 20
#define YL 17
#define ZL 13
#define NV (XL * YL * ZL)

typedef struct {
    vpContext *vpc;
    voxel vox[NV];
    unsigned char scalars[NV];
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[(VP_NORM_MAX + 1) * 3];
    unsigned char image[96 * 80 * 4 + 16];
} scene;

static void make_scene(scene *s, int channels)
{
    int x, y, z;
    int dx[] = { 0, 40, 120, 255 };
    float dy[] = { 0.0f, 0.0f, 0.8f, 1.0f };
    int gx[] = { 0, 3, 40, VP_GRAD_MAX };
    float gy[] = { 0.2f, 0.5f, 1.0f, 1.0f };
    vpContext *vpc = vpCreateContext();

    memset(s, 0, sizeof(*s));
    s->vpc = vpc;
    for (z = 0; z < ZL; z++)
        for (y = 0; y < YL; y++)
            for (x = 0; x < XL; x++) {
                double fx = (x - XL / 2.0) / 7.0, fy = (y - YL / 2.0) / 6.0;
                double fz = (z - ZL / 2.0) / 5.0;
                double r = sqrt(fx * fx + fy * fy + fz * fz);
                double val = 255.0 * exp(-r * r * 1.5) +
                             40.0 * sin(x * 0.9) * cos(y * 0.7);
                s->scalars[(z * YL + y) * XL + x] =
                    (unsigned char)(val < 0 ? 0 : val > 255 ? 255 : val);
            }
    assert_int_equal(vpSetVolumeSize(vpc, XL, YL, ZL), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0), VP_OK);
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(s->gramp, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, channels, 1, 0, s->shade,
                         (VP_NORM_MAX + 1) * channels * 4, 0, NULL, 0),
                     VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 0.6, 0.5, 0.4), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT,
                                   VP_BOTH_SIDES, 0.2, 0.2, 0.2), VP_OK);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, .3, .3, 1),
                     VP_OK);
    assert_int_equal(vpEnable(vpc, VP_LIGHT0, 1), VP_OK);
    assert_int_equal(vpSetDepthCueing(vpc, 1.4, 1.5), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_DEPTH_CUE, 1), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
}

/* Renders views (yaw, pitch, zoom, image sizes larger and smaller than
 * the intermediate image, non-square) and warps each real intermediate
 * image with both functions; the render's own image is vp_warp's too. */
static void test_real_views(void **state)
{
    static const struct { double yaw, pitch, zoom; int w, h; } views[] = {
        { 30, -15, 1.0, 64, 64 }, { 130, 20, 1.0, 96, 80 },
        { 200, 40, 2.5, 33, 47 }, { 300, -70, 0.4, 96, 80 },
        { 45, 0, 1.0, 17, 60 }, { 0, 0, 1.7, 80, 21 },
    };
    static scene s;
    int ch, i, f;
    (void)state;
    for (ch = 1; ch <= 3; ch += 2) {
        make_scene(&s, ch);
        for (i = 0; i < (int)(sizeof(views) / sizeof(views[0])); i++) {
            const double z = views[i].zoom;
            const int type = ch == 1 ? VP_LUMINANCE : VP_RGB;
            const int bpp = vp_pixel_bytes(type);
            unsigned char *mine;
            assert_int_equal(vpCurrentMatrix(s.vpc, VP_PROJECT), VP_OK);
            assert_int_equal(vpIdentityMatrix(s.vpc), VP_OK);
            assert_int_equal(vpWindow(s.vpc, VP_PARALLEL, -z, z, -z, z,
                                      -z, z), VP_OK);
            assert_int_equal(vpCurrentMatrix(s.vpc, VP_MODEL), VP_OK);
            assert_int_equal(vpIdentityMatrix(s.vpc), VP_OK);
            assert_int_equal(vpScale(s.vpc, 1.0 / XL, 1.0 / XL, 1.0 / XL),
                             VP_OK);
            assert_int_equal(vpRotate(s.vpc, VP_Y_AXIS, views[i].yaw), VP_OK);
            assert_int_equal(vpRotate(s.vpc, VP_X_AXIS, views[i].pitch),
                             VP_OK);
            assert_int_equal(vpSetImage(s.vpc, s.image, views[i].w,
                                        views[i].h, views[i].w * bpp + 3,
                                        type), VP_OK);
            assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
            /* the render's image is the fast warp's */
            mine = malloc(sizeof(s.image));
            assert_non_null(mine);
            memcpy(mine, s.image, sizeof(s.image));
            vp_warp(s.vpc, &s.vpc->view, &s.vpc->ibuf, mine);
            assert_memory_equal(mine, s.image, sizeof(s.image));
            free(mine);
            for (f = 0; f < NFORMATS; f++)
                if (formats[f].ch == ch)
                    compare_once(s.vpc, &s.vpc->view, &s.vpc->ibuf,
                                 views[i].w, views[i].h, formats[f].type,
                                 f);
        }
        vpDestroyContext(s.vpc);
    }
}

/* Bands of rows on 1, 2, 3 and 7 threads: the same bytes (images large
 * enough to be split in 7: bands have at least 64K pixels). */
static void test_threads(void **state)
{
    static const int counts[] = { 2, 3, 7 };
    vpContext *vpc = vpCreateContext();
    const int ow = 700, oh = 660;
    const size_t size = (size_t)(ow * 4 + 5) * oh;
    unsigned char *one = malloc(size), *many = malloc(size);
    vpIntImage ib;
    vpView v;
    int i, r;
    (void)state;
    assert_non_null(vpc);
    assert_non_null(one);
    assert_non_null(many);
    for (r = 0; r < 3; r++) {
        const int ch = r == 2 ? 1 : 3;
        const int type = ch == 1 ? VP_LUMINANCEA : VP_RGBA;
        const int scan = ow * vp_pixel_bytes(type) + 5;
        fill_image(&ib, 150, 140, ch, r == 0 ? 5 : 1);
        random_warp(&v, 150, 140, ow, oh);
        if (r == 0) {   /* covering the whole image */
            memset(&v, 0, sizeof(v));
            v.warp[0][0] = 4.3; v.warp[0][1] = 0.3; v.warp[0][2] = -20;
            v.warp[1][0] = -0.4; v.warp[1][1] = 4.5; v.warp[1][2] = 10;
            v.warp[2][2] = 1;
        }
        memset(one, 0x5a, size);
        assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
        assert_int_equal(vpSetImage(vpc, one, ow, oh, scan, type), VP_OK);
        vp_warp(vpc, &v, &ib, one);
        if (r == 0) {
            unsigned char *ref = malloc(size);
            assert_non_null(ref);
            memset(ref, 0x5a, size);
            vp_warp_reference(vpc, &v, &ib, ref);
            assert_memory_equal(one, ref, size);
            free(ref);
        }
        for (i = 0; i < 3; i++) {
            memset(many, 0x5a, size);
            assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, counts[i]), VP_OK);
            vp_warp(vpc, &v, &ib, many);
            assert_memory_equal(one, many, size);
        }
        free(ib.pix);
    }
    free(one);
    free(many);
    vpDestroyContext(vpc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_random_images),
        cmocka_unit_test(test_special_warps),
        cmocka_unit_test(test_every_weight),
        cmocka_unit_test(test_real_views),
        cmocka_unit_test(test_threads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
