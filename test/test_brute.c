/*
 * test_brute.c: the fast shear-warp renderer (vpRenderClassifiedVolume,
 * VP_MAX_RAY_OPACITY 1.0) against the brute-force reference renderer
 * (vpBruteForceRender), on a synthetic volume and on brainsmall, for many
 * views on all three principal axes, grey and RGB, one and several
 * materials, a shade callback, depth cueing on and off.
 *
 * The two renderers differ by design in three places: the fast warp
 * quantizes its bilinear weights to 1/63 steps (the brute-force warp is
 * exact), the fast depth cue is a per-pixel table lookup times a per-slice
 * factor (brute force: the exact factor per voxel), and the fast path
 * uses its run-length copy (the same voxels).  VolPack 1.0 itself: 7 961
 * pixels differ, by at most 8 grey levels, on brainsmall.  The
 * tolerances below come from the measured figures (printed with "#"),
 * with a margin.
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
#include "volpack.h"
#include "testutil.h"

/* Tolerances, set from the measurements (see the printed table). */
/* Measured (gcc 12, x86-64, -O2 -ffp-contract=off): synthetic worst PSNR
 * 57.2 dB, max error 3; brainsmall worst PSNR 57.4 dB, max error 3, at
 * most 7 551 of 65 536 grey pixels differ (VolPack 1.0: 7 961, by up to
 * 8).  The bounds leave about 5 dB and a factor 2 of margin. */
#define SYN_MIN_PSNR   52.0     /* dB, worst synthetic case */
#define SYN_MAX_ERR    6        /* levels, worst synthetic case */
#define BRAIN_MIN_PSNR 52.0     /* dB, worst brainsmall case */
#define BRAIN_MAX_ERR  6        /* levels, worst brainsmall case */
#define MAX_DIFF_FRAC  0.2      /* of the bytes may differ at all */

/* ------------------------------------------------------------------ */
/* the synthetic volume                                                 */
/* ------------------------------------------------------------------ */

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
    uint8_t material;
    uint8_t pad[3];
} svoxel;

#define SX 37
#define SY 31
#define SZ 26
#define SN (SX * SY * SZ)
#define SIMG 112

typedef struct {
    vpContext *vpc;
    svoxel vox[SN];
    unsigned char scalars[SN];
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[(VP_NORM_MAX + 1) * 3 * 3];
    float weights[256 * 3];
    unsigned char fast[SIMG * SIMG * 4], brute[SIMG * SIMG * 4];
} syn;

static void gray_callback(void *voxel, float *i, void *client)
{
    uint16_t n;
    (void)client;
    memcpy(&n, voxel, 2);
    *i = (float)(40.0 + 200.0 * (n % 97) / 96.0);
}

static void rgb_callback(void *voxel, float *r, float *g, float *b,
                         void *client)
{
    uint16_t n;
    (void)client;
    memcpy(&n, voxel, 2);
    *r = (float)(30 + n % 200);
    *g = (float)(60 + (n / 7) % 180);
    *b = (float)(250 - n % 150);
}

static void syn_build(syn *s)
{
    int x, y, z;
    int dx[] = { 0, 50, 130, 255 };
    float dy[] = { 0.0f, 0.0f, 0.7f, 0.9f };
    int gx[] = { 0, 4, 40, VP_GRAD_MAX };
    float gy[] = { 0.3f, 0.5f, 1.0f, 1.0f };
    vpContext *vpc = vpCreateContext();

    assert_non_null(vpc);
    s->vpc = vpc;
    for (z = 0; z < SZ; z++)
        for (y = 0; y < SY; y++)
            for (x = 0; x < SX; x++) {
                double fx = (x - SX / 2.0) / 11.0, fy = (y - SY / 2.0) / 9.0;
                double fz = (z - SZ / 2.0) / 8.0;
                double r = sqrt(fx * fx + fy * fy + fz * fz);
                double v = 240.0 * exp(-r * r * 1.2) +
                           45.0 * sin(x * 0.7 + z * 0.3) * cos(y * 0.55);
                size_t i = ((size_t)z * SY + y) * SX + x;
                s->scalars[i] = (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
                s->vox[i].material = (uint8_t)((x * 37 + y * 11 + z * 5) & 255);
            }
    assert_int_equal(vpSetVolumeSize(vpc, SX, SY, SZ), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(svoxel), 4, 4, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 3, 1, 4, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(svoxel), sizeof(svoxel) * SX,
                                    sizeof(svoxel) * SX * SY), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, s->scalars, SN, 1, 2, 0), VP_OK);
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(s->gramp, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.02), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    for (x = 0; x < 256 * 3; x++)
        s->weights[x] = (float)((x * 7 % 11) / 10.0);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.5, 1.0),
                     VP_OK);
    assert_int_equal(vpSetDepthCueing(vpc, 1.3, 1.2), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
}

/* shader: 0 lookup, 1 callback */
static void syn_shader(syn *s, int channels, int materials, int callback)
{
    vpContext *vpc = s->vpc;
    int m;
    if (callback) {
        assert_int_equal(vpSetCallback(vpc, channels == 1 ?
                                       VP_GRAY_SHADE_FUNC : VP_RGB_SHADE_FUNC,
                                       channels == 1 ? (void *)gray_callback
                                                     : (void *)rgb_callback),
                         VP_OK);
        return;
    }
    assert_int_equal(vpSetCallback(vpc, VP_GRAY_SHADE_FUNC, NULL), VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, channels, materials, 0, s->shade,
                         (VP_NORM_MAX + 1) * channels * materials * 4,
                         materials > 1 ? 3 : 0,
                         materials > 1 ? s->weights : NULL,
                         materials > 1 ? 256 * materials * 4 : 0), VP_OK);
    for (m = 0; m < materials; m++) {
        assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0 + m, VP_DIFFUSE,
                                       VP_BOTH_SIDES, 0.45 + 0.1 * m,
                                       0.35 + 0.05 * m, 0.6 - 0.1 * m),
                         VP_OK);
        assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0 + m, VP_SPECULAR,
                                       VP_BOTH_SIDES, 0.3, 0.3, 0.3), VP_OK);
    }
}

typedef struct { double yaw, pitch; } view_case;
static const view_case views[] = {
    { 0, 0 }, { 20, -15 }, { 45, 0 }, { 60, 10 }, { 90, 0 }, { 130, -15 },
    { 200, 25 }, { 300, -40 }, { 10, 80 }, { 0, -90 }, { 45, 35.26 },
    { 170, 60 }, { 250, -70 }, { 33, 12 },
};
#define NVIEWS ((int)(sizeof(views) / sizeof(views[0])))

static void set_model(vpContext *vpc, double yaw, double pitch)
{
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, yaw), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, pitch), VP_OK);
}

typedef struct {
    double min_psnr, sum_psnr;
    int max_err, n;
    size_t max_diff;
    int axes[3];
} stats;

static void stats_add(stats *st, const unsigned char *a,
                      const unsigned char *b, size_t n, int axis)
{
    double p = tu_psnr(a, b, n);
    int e = tu_max_abs_error(a, b, n);
    size_t d = tu_count_diff(a, b, n);
    if (st->n == 0 || p < st->min_psnr)
        st->min_psnr = p;
    st->sum_psnr += isinf(p) ? 99.0 : p;
    if (e > st->max_err)
        st->max_err = e;
    if (d > st->max_diff)
        st->max_diff = d;
    st->axes[axis]++;
    st->n++;
}

static void syn_config(void **state, int channels, int materials,
                       int callback, int dc)
{
    syn *s = calloc(1, sizeof(*s));
    stats st;
    int v, axis;
    const int fmt = channels == 1 ? VP_LUMINANCE : VP_RGB;
    const size_t n = (size_t)SIMG * SIMG * channels;

    (void)state;
    assert_non_null(s);
    memset(&st, 0, sizeof(st));
    syn_build(s);
    syn_shader(s, channels, materials, callback);
    assert_int_equal(vpEnable(s->vpc, VP_DEPTH_CUE, dc), VP_OK);
    for (v = 0; v < NVIEWS; v++) {
        set_model(s->vpc, views[v].yaw, views[v].pitch);
        if (!callback)
            assert_int_equal(vpShadeTable(s->vpc), VP_OK);
        assert_int_equal(vpSetImage(s->vpc, s->fast, SIMG, SIMG,
                                    SIMG * channels, fmt), VP_OK);
        memset(s->fast, 0xA5, sizeof(s->fast));
        assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
        assert_int_equal(vpSetImage(s->vpc, s->brute, SIMG, SIMG,
                                    SIMG * channels, fmt), VP_OK);
        memset(s->brute, 0x5A, sizeof(s->brute));
        assert_int_equal(vpBruteForceRender(s->vpc), VP_OK);
        assert_int_equal(vpGeti(s->vpc, VP_VIEW_AXIS, &axis), VP_OK);
        stats_add(&st, s->fast, s->brute, n, axis);
        /* the image is not blank */
        assert_true(tu_mean(s->brute, n) > 1.0);
    }
    printf("# synthetic %s, %d material%s%s, depth cue %s: %d views "
           "(X %d, Y %d, Z %d): PSNR min %.2f mean %.2f dB, max err %d, "
           "differing bytes <= %zu of %zu\n",
           channels == 1 ? "grey" : "RGB", materials,
           materials > 1 ? "s" : "", callback ? " (callback)" : "",
           dc ? "on" : "off", st.n, st.axes[0], st.axes[1], st.axes[2],
           st.min_psnr, st.sum_psnr / st.n, st.max_err, st.max_diff, n);
    assert_true(st.axes[0] > 0 && st.axes[1] > 0 && st.axes[2] > 0);
    assert_true(st.min_psnr >= SYN_MIN_PSNR);
    assert_true(st.max_err <= SYN_MAX_ERR);
    assert_true((double)st.max_diff <= MAX_DIFF_FRAC * (double)n);
    vpDestroyContext(s->vpc);
    free(s);
}

static void test_syn_gray1(void **state) { syn_config(state, 1, 1, 0, 0); }
static void test_syn_gray1_dc(void **state) { syn_config(state, 1, 1, 0, 1); }
static void test_syn_gray3_dc(void **state) { syn_config(state, 1, 3, 0, 1); }
static void test_syn_gray2(void **state) { syn_config(state, 1, 2, 0, 0); }
static void test_syn_rgb1(void **state) { syn_config(state, 3, 1, 0, 0); }
static void test_syn_rgb1_dc(void **state) { syn_config(state, 3, 1, 0, 1); }
static void test_syn_rgb3(void **state) { syn_config(state, 3, 3, 0, 0); }
static void test_syn_rgb3_dc(void **state) { syn_config(state, 3, 3, 0, 1); }
static void test_syn_gray_cb(void **state) { syn_config(state, 1, 1, 1, 1); }
static void test_syn_rgb_cb(void **state) { syn_config(state, 3, 1, 1, 0); }

/* Every pixel format of the brute-force warp agrees with LUMINANCE / RGB
 * and the fast renderer's alpha. */
static void test_syn_formats(void **state)
{
    syn *s = calloc(1, sizeof(*s));
    static const int g_fmt[] = { VP_ALPHA, VP_LUMINANCEA };
    static const int c_fmt[] = { VP_ALPHA, VP_RGBA, VP_BGR, VP_ABGR };
    unsigned char *base = malloc(SIMG * SIMG * 4);
    unsigned char *alpha = malloc(SIMG * SIMG);
    unsigned char *falpha = malloc(SIMG * SIMG);
    int ch, f, i;

    (void)state;
    assert_non_null(s);
    assert_non_null(base);
    syn_build(s);
    for (ch = 1; ch <= 3; ch += 2) {
        const int *fm = ch == 1 ? g_fmt : c_fmt;
        const int nf = ch == 1 ? 2 : 4;
        syn_shader(s, ch, 1, 0);
        set_model(s->vpc, 20, -15);
        assert_int_equal(vpShadeTable(s->vpc), VP_OK);
        /* the base format and alpha */
        assert_int_equal(vpSetImage(s->vpc, base, SIMG, SIMG, SIMG * ch,
                                    ch == 1 ? VP_LUMINANCE : VP_RGB), VP_OK);
        assert_int_equal(vpBruteForceRender(s->vpc), VP_OK);
        assert_int_equal(vpSetImage(s->vpc, alpha, SIMG, SIMG, SIMG,
                                    VP_ALPHA), VP_OK);
        assert_int_equal(vpBruteForceRender(s->vpc), VP_OK);
        assert_int_equal(vpSetImage(s->vpc, falpha, SIMG, SIMG, SIMG,
                                    VP_ALPHA), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
        assert_true(tu_mean(alpha, SIMG * SIMG) > 1.0);
        assert_true(tu_max_abs_error(alpha, falpha, SIMG * SIMG) <=
                    SYN_MAX_ERR);
        for (f = 1; f < nf; f++) {
            const int bpp = fm[f] == VP_LUMINANCEA ? 2 : fm[f] == VP_BGR ? 3
                                                                          : 4;
            assert_int_equal(vpSetImage(s->vpc, s->brute, SIMG, SIMG,
                                        SIMG * bpp, fm[f]), VP_OK);
            assert_int_equal(vpBruteForceRender(s->vpc), VP_OK);
            for (i = 0; i < SIMG * SIMG; i++) {
                const unsigned char *p = s->brute + (size_t)i * bpp;
                const unsigned char *q = base + (size_t)i * ch;
                switch (fm[f]) {
                case VP_LUMINANCEA:
                    assert_int_equal(p[0], q[0]);
                    assert_int_equal(p[1], alpha[i]);
                    break;
                case VP_RGBA:
                    assert_memory_equal(p, q, 3);
                    assert_int_equal(p[3], alpha[i]);
                    break;
                case VP_BGR:
                    assert_int_equal(p[0], q[2]);
                    assert_int_equal(p[1], q[1]);
                    assert_int_equal(p[2], q[0]);
                    break;
                default:
                    assert_int_equal(p[0], alpha[i]);
                    assert_int_equal(p[1], q[2]);
                    assert_int_equal(p[2], q[1]);
                    assert_int_equal(p[3], q[0]);
                    break;
                }
            }
        }
    }
    free(base);
    free(alpha);
    free(falpha);
    vpDestroyContext(s->vpc);
    free(s);
}

/* Padding bytes of a scanline are never written. */
static void test_syn_padding(void **state)
{
    syn *s = calloc(1, sizeof(*s));
    const int scan = SIMG + 7;
    unsigned char *img = malloc((size_t)scan * SIMG);
    int y, x;

    (void)state;
    assert_non_null(s);
    syn_build(s);
    syn_shader(s, 1, 1, 0);
    set_model(s->vpc, 30, 10);
    assert_int_equal(vpShadeTable(s->vpc), VP_OK);
    memset(img, 0x77, (size_t)scan * SIMG);
    assert_int_equal(vpSetImage(s->vpc, img, SIMG, SIMG, scan, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpBruteForceRender(s->vpc), VP_OK);
    for (y = 0; y < SIMG; y++)
        for (x = SIMG; x < scan; x++)
            assert_int_equal(img[(size_t)y * scan + x], 0x77);
    free(img);
    vpDestroyContext(s->vpc);
    free(s);
}

/* The errors of facts 1.8: chkRaw, chkCl, chkSh, chkImg, factor. */
static void test_brute_errors(void **state)
{
    syn *s = calloc(1, sizeof(*s));
    vpContext *vpc;
    vpMatrix4 m;
    unsigned char rgb[SIMG * SIMG * 3];

    (void)state;
    assert_int_equal(vpBruteForceRender(NULL), VPERROR_BAD_VALUE);
    assert_non_null(s);
    syn_build(s);
    vpc = s->vpc;
    syn_shader(s, 1, 1, 0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);

    /* no image yet */
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpSetImage(vpc, s->brute, SIMG, SIMG, SIMG,
                                VP_LUMINANCE), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VP_OK);

    /* pixel type that does not match the channels */
    assert_int_equal(vpSetImage(vpc, rgb, SIMG, SIMG, SIMG * 3, VP_RGB),
                     VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetImage(vpc, s->brute, SIMG, SIMG, SIMG,
                                VP_LUMINANCE), VP_OK);

    /* raw volume: wrong size, no voxels, strides outside the array */
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox) - 1,
                                    sizeof(svoxel), sizeof(svoxel) * SX,
                                    sizeof(svoxel) * SX * SY), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, NULL, sizeof(s->vox),
                                    sizeof(svoxel), sizeof(svoxel) * SX,
                                    sizeof(svoxel) * SX * SY), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(svoxel), sizeof(svoxel) * SX,
                                    sizeof(svoxel) * SX * SY * 2), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(svoxel), sizeof(svoxel) * SX,
                                    sizeof(svoxel) * SX * SY), VP_OK);
    (void)vpGetError(vpc);

    /* classifier: a table of the wrong size */
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp, 16), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);

    /* shader: a colour table of the wrong size */
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->shade, 64, 0, NULL,
                                       0), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SHADER);
    syn_shader(s, 1, 1, 0);

    /* a perspective view */
    assert_int_equal(vpCurrentMatrix(vpc, VP_PROJECT), VP_OK);
    vpIdentity4(m);
    m[3][2] = 0.5;
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    /* a singular one */
    vpIdentity4(m);
    m[0][0] = m[0][1] = m[0][2] = 0.0;
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5,
                              0.5), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5,
                              0.5), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VP_OK);

    /* no classified volume is needed: brute force reads the raw voxels */
    assert_int_equal(vpDestroyClassifiedVolume(vpc), VP_OK);
    assert_int_equal(vpBruteForceRender(vpc), VP_OK);
    assert_true(tu_mean(s->brute, SIMG * SIMG) > 1.0);
    vpDestroyContext(vpc);
    free(s);
}

/* ------------------------------------------------------------------ */
/* brainsmall                                                           */
/* ------------------------------------------------------------------ */

#define BIMG TU_IMAGE_SIZE
#define BNPIX (BIMG * BIMG)

typedef struct {
    double opacity;
    int channels, materials, dc;
    const char *name;
} brain_case;

static const brain_case brain_cases[] = {
    { 1.0, 1, 1, 1, "O=1.0 grey, 1 material, depth cue" },
    { 1.0, 1, 1, 0, "O=1.0 grey, 1 material, no depth cue" },
    { 0.2, 1, 1, 1, "O=0.2 grey, 1 material, depth cue" },
    { 1.0, 3, 2, 1, "O=1.0 RGB, 2 materials, depth cue" },
    { 0.2, 3, 3, 0, "O=0.2 RGB, 3 materials, no depth cue" },
    { 1.0, 1, 2, 0, "O=1.0 grey, 2 materials, no depth cue" },
};
#define NBRAIN ((int)(sizeof(brain_cases) / sizeof(brain_cases[0])))

static const view_case brain_views[] = {
    { 0, 0 }, { 30, -15 }, { 45, -15 }, { 90, -15 }, { 130, -15 },
    { 200, -15 }, { 300, -15 }, { 10, 80 }, { 60, -85 }, { 45, 35.26 },
};
#define NBVIEWS ((int)(sizeof(brain_views) / sizeof(brain_views[0])))

static void test_brain(void **state)
{
    const brain_case *c = *state;
    tu_brain *b = NULL;
    int v, axis, m;
    float *ctab = NULL, *wtab = NULL;
    unsigned char *fast, *brute;
    const size_t n = (size_t)BNPIX * c->channels;
    stats st;
    int worst_view = 0;
    double worst = INFINITY;

    TU_BRAIN_OR_FAIL(c->opacity, &b);
    fast = malloc(n);
    brute = malloc(n);
    assert_non_null(fast);
    assert_non_null(brute);
    memset(&st, 0, sizeof(st));
    assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpEnable(b->vpc, VP_DEPTH_CUE, c->dc), VP_OK);
    if (c->channels != 1 || c->materials != 1) {
        /* colour and materials: the density field weighs the materials */
        const size_t nc = (size_t)(VP_NORM_MAX + 1) * c->channels *
                          c->materials;
        ctab = calloc(nc, sizeof(float));
        wtab = calloc((size_t)256 * c->materials, sizeof(float));
        assert_non_null(ctab);
        assert_non_null(wtab);
        for (v = 0; v < 256; v++)
            for (m = 0; m < c->materials; m++) {
                double t = v / 255.0;
                wtab[v * c->materials + m] = (float)(c->materials == 1 ? 1.0 :
                    m == 0 ? 1.0 - t : m == 1 ? t : 0.5 * t * (1.0 - t));
            }
        assert_int_equal(vpSetLookupShader(b->vpc, c->channels, c->materials,
                             0, ctab, (int)(nc * sizeof(float)),
                             c->materials > 1 ? 1 : 0,
                             c->materials > 1 ? wtab : NULL,
                             c->materials > 1 ? 256 * c->materials * 4 : 0),
                         VP_OK);
        for (m = 0; m < c->materials; m++) {
            assert_int_equal(vpSetMaterial(b->vpc, VP_MATERIAL0 + m,
                                           VP_AMBIENT, VP_BOTH_SIDES,
                                           0.18, 0.15 + 0.05 * m, 0.1),
                             VP_OK);
            assert_int_equal(vpSetMaterial(b->vpc, VP_MATERIAL0 + m,
                                           VP_DIFFUSE, VP_BOTH_SIDES,
                                           0.35 + 0.1 * m, 0.3, 0.45 - 0.1 * m),
                             VP_OK);
            assert_int_equal(vpSetMaterial(b->vpc, VP_MATERIAL0 + m,
                                           VP_SPECULAR, VP_BOTH_SIDES,
                                           0.39, 0.39, 0.39), VP_OK);
        }
    }
    for (v = 0; v < NBVIEWS; v++) {
        double p;
        set_model(b->vpc, brain_views[v].yaw, brain_views[v].pitch);
        assert_int_equal(vpShadeTable(b->vpc), VP_OK);
        assert_int_equal(vpSetImage(b->vpc, fast, BIMG, BIMG,
                                    BIMG * c->channels,
                                    c->channels == 1 ? VP_LUMINANCE : VP_RGB),
                         VP_OK);
        memset(fast, 0xA5, n);
        assert_int_equal(vpRenderClassifiedVolume(b->vpc), VP_OK);
        assert_int_equal(vpSetImage(b->vpc, brute, BIMG, BIMG,
                                    BIMG * c->channels,
                                    c->channels == 1 ? VP_LUMINANCE : VP_RGB),
                         VP_OK);
        memset(brute, 0x5A, n);
        assert_int_equal(vpBruteForceRender(b->vpc), VP_OK);
        assert_int_equal(vpGeti(b->vpc, VP_VIEW_AXIS, &axis), VP_OK);
        stats_add(&st, fast, brute, n, axis);
        assert_true(tu_mean(brute, n) > 5.0);
        p = tu_psnr(fast, brute, n);
        if (p < worst) {
            worst = p;
            worst_view = v;
        }
        if (tu_keep_outputs() && c->channels == 1 && v == 0) {
            char name[64], *path;
            snprintf(name, sizeof(name), "brute_O%.1f_dc%d.pgm", c->opacity,
                     c->dc);
            path = tu_out_path(name);
            tu_write_pgm(path, brute, BIMG, BIMG);
            free(path);
        }
    }
    printf("# brainsmall %s: %d views (X %d, Y %d, Z %d): PSNR min %.2f "
           "(yaw %g pitch %g) mean %.2f dB, max err %d, differing bytes "
           "<= %zu of %zu\n",
           c->name, st.n, st.axes[0], st.axes[1], st.axes[2], st.min_psnr,
           brain_views[worst_view].yaw, brain_views[worst_view].pitch,
           st.sum_psnr / st.n, st.max_err, st.max_diff, n);
    assert_true(st.axes[0] > 0 && st.axes[1] > 0 && st.axes[2] > 0);
    assert_true(st.min_psnr >= BRAIN_MIN_PSNR);
    assert_true(st.max_err <= BRAIN_MAX_ERR);
    assert_true((double)st.max_diff <= MAX_DIFF_FRAC * (double)n);
    free(fast);
    free(brute);
    free(ctab);
    free(wtab);
    tu_brain_free(b);
}

int main(void)
{
    struct CMUnitTest tests[13 + NBRAIN];
    int n = 0, i;
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_brute_errors);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_formats);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_padding);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_gray1);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_gray1_dc);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_gray2);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_gray3_dc);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_rgb1);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_rgb1_dc);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_rgb3);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_rgb3_dc);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_gray_cb);
    tests[n++] = (struct CMUnitTest)cmocka_unit_test(test_syn_rgb_cb);
    for (i = 0; i < NBRAIN; i++) {
        struct CMUnitTest t = cmocka_unit_test_prestate(test_brain,
                                                        (void *)&brain_cases[i]);
        t.name = brain_cases[i].name;
        tests[n++] = t;
    }
    (void)n;
    return cmocka_run_group_tests(tests, NULL, NULL);
}
