/*
 * test_shadow.c: shadows (vpSetShadowLookupShader, VP_SHADOW,
 * VP_SHADOW_LIGHT, VP_SHADOW_BIAS, the shadow buffer) on a scene built
 * for it: a small opaque slab in front of a thin back wall, lit nearly
 * along the view.  The slab must darken a patch of the wall displaced
 * the way the light leans, and nothing else may change.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "volpack.h"
#include "vp_internal.h"

#define XL 32
#define YL 32
#define ZL 24
#define NV (XL * YL * ZL)
#define IMG 64
#define NTAB (VP_NORM_MAX + 1)

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
    uint8_t material;
    uint8_t pad[3];
} voxel;

typedef struct {
    vpContext *vpc;
    voxel vox[NV];
    unsigned char scalars[NV];
    float dramp[256];
    /* colour and shadow tables, for up to 3 channels and 2 materials */
    float shade[NTAB * 6], shadow[NTAB * 6], sum[NTAB * 6];
    float weights[256 * 2];
    unsigned char img[IMG * IMG * 3];
    int channels, materials;
} scene;

static scene S;

/* slab: z 5..7, x 9..16, y 10..19; wall: z 17..18, everything */
static void build(scene *s, int with_slab, int channels, int materials)
{
    int x, y, z, i;
    int dx[] = { 0, 100, 255 };
    float dy[] = { 0.0f, 0.0f, 0.95f };
    vpContext *vpc;

    if (s->vpc != NULL)
        vpDestroyContext(s->vpc);
    memset(s, 0, sizeof(*s));
    s->channels = channels;
    s->materials = materials;
    s->vpc = vpc = vpCreateContext();
    assert_non_null(vpc);
    for (z = 0; z < ZL; z++)
        for (y = 0; y < YL; y++)
            for (x = 0; x < XL; x++) {
                int in_wall = z >= 17 && z <= 18;
                int in_slab = with_slab && z >= 5 && z <= 7 && x >= 9 &&
                              x <= 16 && y >= 10 && y <= 19;
                size_t q = ((size_t)z * YL + y) * XL + x;
                s->scalars[q] = (in_wall || in_slab) ? 255 : 0;
                s->vox[q].material = (uint8_t)(x * 8);
            }
    assert_int_equal(vpSetVolumeSize(vpc, XL, YL, ZL), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 4, 4, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, offsetof(voxel, normal),
                                     VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, offsetof(voxel, density),
                                     255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, offsetof(voxel, gradient),
                                     VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 3, 1, offsetof(voxel, material),
                                     255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0), VP_OK);
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 3, dx, dy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.01), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    for (i = 0; i < 256 * 2; i++)
        s->weights[i] = (i % 2) ? (float)(i / 2) / 255.0f
                                : 1.0f - (float)(i / 2) / 255.0f;
    assert_int_equal(vpSetShadowLookupShader(vpc, channels, materials, 0,
                         s->shade, NTAB * channels * materials * 4,
                         materials > 1 ? 3 : 0,
                         materials > 1 ? s->weights : NULL,
                         materials > 1 ? 256 * materials * 4 : 0,
                         s->shadow, NTAB * channels * materials * 4), VP_OK);
    for (i = 0; i < materials; i++) {
        assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0 + i, VP_AMBIENT,
                                       VP_BOTH_SIDES, 0.15, 0.1, 0.2), VP_OK);
        assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0 + i, VP_DIFFUSE,
                                       VP_BOTH_SIDES, 0.7 - 0.2 * i, 0.6,
                                       0.5), VP_OK);
    }
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, 1, 1), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_LIGHT0, 1), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_LIGHT_BOTH_SIDES, 1), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_PROJECT), VP_OK);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1.2, 1.2, -1.2, 1.2,
                              -1.2, 1.2), VP_OK);
    assert_int_equal(vpSetImage(vpc, s->img, IMG, IMG, IMG * channels,
                                channels == 3 ? VP_RGB : VP_LUMINANCE),
                     VP_OK);
}

/* the light leaning lean (x component) from the viewing direction */
static void light(scene *s, double lean)
{
    int i, split = 0;
    assert_int_equal(vpSetLight(s->vpc, VP_LIGHT0, VP_DIRECTION, lean, 0.0,
                                1.0), VP_OK);
    /* with shadows on, the shadow light's terms go to the shadow table */
    assert_int_equal(vpEnable(s->vpc, VP_SHADOW, 1), VP_OK);
    assert_int_equal(vpShadeTable(s->vpc), VP_OK);
    for (i = 0; i < NTAB * s->channels * s->materials; i++)
        split += s->shadow[i] > 1.0f;
    assert_true(split > NTAB / 4);
}

/* renders into out: shadowed, or unshadowed with one table holding the
 * colour and shadow tables' sum (the same light with nothing in its way) */
static void render(scene *s, int shadowed, unsigned char *out)
{
    const size_t n = (size_t)NTAB * s->channels * s->materials;
    size_t i;
    const int bytes = IMG * IMG * s->channels;
    if (shadowed) {
        assert_int_equal(vpEnable(s->vpc, VP_SHADOW, 1), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
    } else {
        for (i = 0; i < n; i++)
            s->sum[i] = s->shade[i] + s->shadow[i];
        assert_int_equal(vpEnable(s->vpc, VP_SHADOW, 0), VP_OK);
        assert_int_equal(vpSetLookupShader(s->vpc, s->channels,
                             s->materials, 0, s->sum, (int)(n * 4),
                             s->materials > 1 ? 3 : 0,
                             s->materials > 1 ? s->weights : NULL,
                             s->materials > 1 ? 256 * s->materials * 4 : 0),
                         VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
        assert_int_equal(vpSetShadowLookupShader(s->vpc, s->channels,
                             s->materials, 0, s->shade, (int)(n * 4),
                             s->materials > 1 ? 3 : 0,
                             s->materials > 1 ? s->weights : NULL,
                             s->materials > 1 ? 256 * s->materials * 4 : 0,
                             s->shadow, (int)(n * 4)), VP_OK);
    }
    memcpy(out, s->img, (size_t)bytes);
}

typedef struct {
    int darker, brighter, worst_brighter;
    double cx;                  /* mean column of the darkened pixels */
} diff_stats;

static diff_stats compare(const unsigned char *shadowed,
                          const unsigned char *lit, int channels)
{
    diff_stats d = { 0, 0, 0, 0.0 };
    int x, y, c;
    for (y = 0; y < IMG; y++)
        for (x = 0; x < IMG; x++) {
            int dark = 0;
            for (c = 0; c < channels; c++) {
                const int q = (y * IMG + x) * channels + c;
                const int delta = (int)shadowed[q] - (int)lit[q];
                if (delta < -10)
                    dark = 1;
                if (delta > 1)
                    d.brighter++;
                if (delta > d.worst_brighter)
                    d.worst_brighter = delta;
            }
            if (dark) {
                d.darker++;
                d.cx += x;
            }
        }
    if (d.darker > 0)
        d.cx /= d.darker;
    return d;
}

static unsigned char A[IMG * IMG * 3], B[IMG * IMG * 3], C[IMG * IMG * 3];

/* Nothing in the light's way: a thin wall, thinner than the bias, does
 * not shadow itself, so shadowed and unshadowed-with-the-sum agree. */
static void test_unoccluded_is_lit(void **state)
{
    int ch;
    (void)state;
    for (ch = 1; ch <= 3; ch += 2) {
        diff_stats d;
        build(&S, 0, ch, 1);
        light(&S, 0.4);
        render(&S, 1, A);
        render(&S, 0, B);
        d = compare(A, B, ch);
        assert_int_equal(d.darker, 0);
        assert_true(d.worst_brighter <= 1);
        /* and the wall is there, lit */
        {
            int x, bright = 0;
            for (x = 0; x < IMG * IMG * ch; x++)
                bright += A[x] > 40;
            assert_true(bright > IMG * IMG * ch / 3);
        }
    }
}

/* The slab's shadow: a patch of the wall darkens, nothing brightens, and
 * the patch moves with the light. */
static void test_slab_casts_shadow(void **state)
{
    diff_stats right, left;
    (void)state;
    build(&S, 1, 1, 1);
    light(&S, 0.45);
    render(&S, 1, A);
    render(&S, 0, B);
    right = compare(A, B, 1);
    light(&S, -0.45);
    render(&S, 1, C);
    render(&S, 0, B);
    left = compare(C, B, 1);
    print_message("# shadow patch: %d px at mean column %.1f (light +x), "
                  "%d px at %.1f (light -x)\n", right.darker, right.cx,
                  left.darker, left.cx);
    /* the light moves 0.45 voxel per slice over the 11 slices from slab
     * to wall: 5 of the slab's 8 voxels of width show beside it, by 10
     * voxels high (measured 198 and 214 pixels; 2 pixels per voxel) */
    assert_true(right.darker > 140 && left.darker > 140);
    assert_true(right.darker < 280 && left.darker < 280);
    assert_true(right.worst_brighter <= 1 && left.worst_brighter <= 1);
    /* light leaning to +x throws the shadow to +x (measured 23 pixels
     * between the patches' centres) */
    assert_true(right.cx > left.cx + 15.0);
}

/* A zero shadow table adds nothing: the image is bit-identical to the
 * unshadowed render of the colour table alone, in every kernel. */
static void test_zero_shadow_table(void **state)
{
    int ch, m;
    (void)state;
    for (ch = 1; ch <= 3; ch += 2)
        for (m = 1; m <= 2; m++) {
            build(&S, 1, ch, m);
            light(&S, 0.45);
            memset(S.shadow, 0, sizeof(S.shadow));
            assert_int_equal(vpEnable(S.vpc, VP_SHADOW, 1), VP_OK);
            assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
            memcpy(A, S.img, sizeof(A));
            assert_int_equal(vpEnable(S.vpc, VP_SHADOW, 0), VP_OK);
            assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
            assert_memory_equal(A, S.img, (size_t)IMG * IMG * ch);
        }
}

/* A bias past the last slice keeps the buffer empty: the light reaches
 * everything, as if unshadowed with the summed table. */
static void test_bias_and_buffer(void **state)
{
    int w = -1, h = -1, x, maxv = 0, zeros = 0;
    unsigned char *buf;
    (void)state;
    build(&S, 1, 1, 1);
    light(&S, 0.45);
    assert_int_equal(vpSeti(S.vpc, VP_SHADOW_BIAS, 1000), VP_OK);
    render(&S, 1, A);
    render(&S, 0, B);
    {
        diff_stats d = compare(A, B, 1);
        assert_int_equal(d.darker, 0);
    }
    /* the buffer after a render with the default bias */
    assert_int_equal(vpSeti(S.vpc, VP_SHADOW_BIAS, 4), VP_OK);
    assert_int_equal(vpEnable(S.vpc, VP_SHADOW, 1), VP_OK);
    assert_int_equal(vpGeti(S.vpc, VP_SHADOW_WIDTH, &w), VP_OK);
    assert_int_equal(vpGeti(S.vpc, VP_SHADOW_HEIGHT, &h), VP_OK);
    /* the light leans 0.45 voxel per slice over 24 slices along x */
    assert_true(w >= XL + 1 + 10 && w <= XL + 1 + 11);
    assert_int_equal(h, YL + 1);
    assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
    memcpy(C, S.img, (size_t)IMG * IMG);
    /* size hints only make the buffer's memory bigger */
    assert_int_equal(vpSeti(S.vpc, VP_SHADOW_WIDTH_HINT, 300), VP_OK);
    assert_int_equal(vpSeti(S.vpc, VP_SHADOW_HEIGHT_HINT, 200), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
    assert_memory_equal(C, S.img, (size_t)IMG * IMG);
    {
        int w2 = 0;
        assert_int_equal(vpGeti(S.vpc, VP_SHADOW_WIDTH, &w2), VP_OK);
        assert_int_equal(w2, w);
    }
    buf = malloc((size_t)w * h);
    assert_non_null(buf);
    assert_int_equal(vpGetImage(S.vpc, buf, w + 1, h, w + 1, VP_ALPHA,
                                VP_SHADOW_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(S.vpc, buf, w, h, w, VP_LUMINANCE,
                                VP_SHADOW_BUFFER), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetImage(S.vpc, buf, w, h, w - 1, VP_ALPHA,
                                VP_SHADOW_BUFFER), VPERROR_BAD_SIZE);
    (void)vpGetError(S.vpc);
    assert_int_equal(vpGetImage(S.vpc, buf, w, h, w, VP_ALPHA,
                                VP_SHADOW_BUFFER), VP_OK);
    for (x = 0; x < w * h; x++) {
        if (buf[x] > maxv) maxv = buf[x];
        zeros += buf[x] == 0;
    }
    /* the slab (and, after it, the wall) is nearly opaque to the light;
     * most of the buffer is the slab's free surround */
    assert_true(maxv >= 240);
    assert_true(zeros > 0);
    free(buf);
}

/* A light behind the slices, or a disabled light, and the table checks. */
static void test_errors(void **state)
{
    float t[NTAB];
    (void)state;
    build(&S, 1, 1, 1);
    light(&S, 0.45);
    assert_int_equal(vpEnable(S.vpc, VP_SHADOW, 1), VP_OK);
    assert_int_equal(vpSetLight(S.vpc, VP_LIGHT0, VP_DIRECTION, 0.2, 0.0,
                                -1.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(S.vpc), VPERROR_BAD_SHADOW);
    /* the context is still usable: light back in front */
    light(&S, 0.45);
    assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
    /* size checks */
    assert_int_equal(vpSetShadowLookupShader(S.vpc, 1, 1, 0, S.shade,
                         NTAB * 4, 0, NULL, 0, t, NTAB * 4 - 4),
                     VPERROR_BAD_SIZE);
    assert_int_equal(vpSetShadowLookupShader(S.vpc, 1, 1, 0, S.shade,
                         NTAB * 4, 0, NULL, 0, NULL, NTAB * 4),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetShadowLookupShader(NULL, 1, 1, 0, S.shade,
                         NTAB * 4, 0, NULL, 0, t, NTAB * 4),
                     VPERROR_BAD_VALUE);
    (void)vpGetError(S.vpc);
    /* a disabled shadow light turns shadows off, silently (as VolPack) */
    assert_int_equal(vpEnable(S.vpc, VP_LIGHT0, 0), VP_OK);
    assert_int_equal(vpEnable(S.vpc, VP_LIGHT1, 1), VP_OK);
    assert_int_equal(vpShadeTable(S.vpc), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(S.vpc), VP_OK);
    {
        int on = -1;
        assert_int_equal(vpGeti(S.vpc, VP_SHADOW, &on), VP_OK);
        assert_int_equal(on, 0);
    }
}

/* Stereo with shadows: two exact shadowed renders. */
static void test_stereo_shadowed(void **state)
{
    static unsigned char L[IMG * IMG], R[IMG * IMG];
    vpContext *vpc;
    (void)state;
    build(&S, 1, 1, 1);
    light(&S, 0.45);
    vpc = S.vpc;
    assert_int_equal(vpEnable(vpc, VP_SHADOW, 1), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 6.0), VP_OK);
    assert_int_equal(vpRenderStereo(vpc, L, R), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, 3.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_memory_equal(L, S.img, sizeof(L));
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, -3.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_memory_equal(R, S.img, sizeof(R));
}

static int teardown(void **state)
{
    (void)state;
    if (S.vpc != NULL)
        vpDestroyContext(S.vpc);
    S.vpc = NULL;
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unoccluded_is_lit),
        cmocka_unit_test(test_slab_casts_shadow),
        cmocka_unit_test(test_zero_shadow_table),
        cmocka_unit_test(test_bias_and_buffer),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_stereo_shadowed),
    };
    return cmocka_run_group_tests(tests, NULL, teardown);
}
