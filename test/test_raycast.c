/*
 * test_raycast.c: vpRenderRayCast and the ray-casting stereo renderer
 * (VP_STEREO_RENDERER = VP_RENDERER_RAYCAST): options and bad input,
 * every pixel type, agreement with the shear-warp image, angle 0, the
 * exact eyes, each re-projection method against the separately ray-cast
 * right eye, the composite counts, the image edges (right pixels fed by
 * left rays outside the left image), thread independence, empty-space
 * skipping (bit-identical images with and without it).
 *
 * Most checks use a small built-in volume (32^3 smooth field with three
 * iso-shells) at 64x64; brainsmall (skipped without /work/shared) at
 * 72x72.  The bars are measured values rounded down (doc/raycast.md).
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

/* ---- the built-in volume ---- */

#define SN 32
#define SW 64
typedef struct {
    unsigned short color;
    unsigned char density;
    unsigned char pad;
} svox;

typedef struct {
    vpContext *vpc;
    svox vox[SN * SN * SN];
    float opac[256];
    float gray[256];
    float rgb[256 * 3];
    unsigned char img[SW * SW * 4];
    int rgb_ref;                /* small_ref_voxel gives RGB */
} small_vol;

static void small_set_opacity(small_vol *s, double maxop)
{
    int i, k;
    static const int centre[3] = { 70, 140, 210 };
    for (i = 0; i < 256; i++) {
        double o = 0.0;
        for (k = 0; k < 3; k++) {
            double d = fabs((double)(i - centre[k])) / 18.0;
            if (d < 1.0 && 1.0 - d > o)
                o = 1.0 - d;
        }
        s->opac[i] = (float)(maxop * o);
    }
}

static small_vol *small_create(int rgb, double maxop)
{
    small_vol *s = calloc(1, sizeof(*s));
    vpContext *vpc;
    int x, y, z, i;
    assert_non_null(s);
    vpc = s->vpc = vpCreateContext();
    assert_non_null(vpc);
    for (z = 0; z < SN; z++)
        for (y = 0; y < SN; y++)
            for (x = 0; x < SN; x++) {
                double dx = (x - 15.5) / 14.0, dy = (y - 14.0) / 13.0,
                       dz = (z - 16.5) / 15.0;
                double r = sqrt(dx * dx + dy * dy + dz * dz);
                double v = 255.0 * (1.0 - r) + 20.0 * sin(5.0 * dx + 3.0 * dy);
                svox *p = &s->vox[(z * SN + y) * SN + x];
                if (v < 0.0) v = 0.0;
                if (v > 255.0) v = 255.0;
                p->density = (unsigned char)v;
                p->color = (unsigned short)((x * 7 + y * 3 + z) & 255);
            }
    for (i = 0; i < 256; i++) {
        s->gray[i] = (float)(60.0 + 0.7 * i);
        s->rgb[3 * i] = (float)(255.0 - 0.5 * i);
        s->rgb[3 * i + 1] = (float)(40.0 + 0.8 * i);
        s->rgb[3 * i + 2] = (float)(100.0 + 0.3 * i);
    }
    small_set_opacity(s, maxop);
    assert_int_equal(vpSetVolumeSize(vpc, SN, SN, SN), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(svox), 2, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, offsetof(svox, color), 255),
                     VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, offsetof(svox, density), 255),
                     VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox), sizeof(svox),
                                    SN * sizeof(svox),
                                    SN * SN * sizeof(svox)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->opac,
                                          sizeof(s->opac)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.01), VP_OK);
    if (rgb)
        assert_int_equal(vpSetLookupShader(vpc, 3, 1, 0, s->rgb,
                                           sizeof(s->rgb), 0, NULL, 0), VP_OK);
    else
        assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->gray,
                                           sizeof(s->gray), 0, NULL, 0), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, 25.0), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, -20.0), VP_OK);
    assert_int_equal(vpSetImage(vpc, s->img, SW, SW, SW * (rgb ? 3 : 1),
                                rgb ? VP_RGB : VP_LUMINANCE), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, VP_RENDERER_RAYCAST),
                     VP_OK);
    return s;
}

static void small_free(small_vol *s)
{
    if (s == NULL)
        return;
    vpDestroyContext(s->vpc);
    free(s);
}

static int geti(vpContext *vpc, int option)
{
    int v = -1;
    assert_int_equal(vpGeti(vpc, option, &v), VP_OK);
    return v;
}

/* vpRenderStereo with the given settings into l and r (n bytes each) */
static void rc_stereo(vpContext *vpc, int mode, int method, double angle,
                      unsigned char *l, unsigned char *r, size_t n)
{
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, method), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, angle), VP_OK);
    memset(l, 0xA5, n);
    memset(r, 0x5A, n);
    assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
}

/* vpRenderRayCast with VIEW = Ry(yaw) into out (n bytes); VIEW restored */
static void rc_mono_view(vpContext *vpc, double yaw, unsigned char *image,
                         unsigned char *out, size_t n)
{
    int cur = geti(vpc, VP_CURRENT_MATRIX);
    vpMatrix4 saved;
    assert_int_equal(vpGetMatrix(vpc, VP_VIEW, saved), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, yaw), VP_OK);
    memset(image, 0x33, n);
    assert_int_equal(vpRenderRayCast(vpc), VP_OK);
    memcpy(out, image, n);
    assert_int_equal(vpSetMatrix(vpc, saved), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, cur), VP_OK);
}

static const int methods[] = { VP_RAYCAST_POINT, VP_RAYCAST_SEGMENT,
                               VP_RAYCAST_LINEAR };
static const char *const method_names[] = { "point", "segment", "linear" };

/* ---- options and bad input ---- */

static void test_options(void **state)
{
    vpContext *vpc = vpCreateContext();
    unsigned char a[16], b[16];
    double d;
    int i;
    (void)state;
    assert_non_null(vpc);
    assert_int_equal(geti(vpc, VP_STEREO_RENDERER), VP_RENDERER_SHEAR_WARP);
    assert_int_equal(geti(vpc, VP_RAYCAST_METHOD), VP_RAYCAST_SEGMENT);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP, &d), VP_OK);
    assert_true(d == 1.0);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP_MIN, &d), VP_OK);
    assert_true(d == VP_RAYCAST_STEP_LOWEST);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP_MAX, &d), VP_OK);
    assert_true(d == VP_RAYCAST_STEP_HIGHEST);

    /* every bad value is refused and leaves the option alone */
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, 0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, 7032), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, 7029), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, 7039), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, 7043), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, -1), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(geti(vpc, VP_STEREO_RENDERER), VP_RENDERER_SHEAR_WARP);
    assert_int_equal(geti(vpc, VP_RAYCAST_METHOD), VP_RAYCAST_SEGMENT);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, NAN), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, 0.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, -0.5), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, INFINITY),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, -INFINITY),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP,
                            VP_RAYCAST_STEP_HIGHEST * 1.0000001),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP,
                            VP_RAYCAST_STEP_LOWEST * 0.9999999),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP, &d), VP_OK);
    assert_true(d == 1.0);
    /* the counters and limits are read-only */
    for (i = VP_RAYCAST_LEFT_COMPOSITES; i <= VP_RAYCAST_STEP_MAX; i++)
        assert_int_equal(vpSeti(vpc, i, 1), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP_MAX, 1.0),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP_MIN, 1.0),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP, NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(vpc, VP_RAYCAST_METHOD, NULL), VPERROR_BAD_VALUE);

    /* the good values */
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, VP_RENDERER_RAYCAST),
                     VP_OK);
    for (i = 0; i < 3; i++) {
        assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, methods[i]), VP_OK);
        assert_int_equal(geti(vpc, VP_RAYCAST_METHOD), methods[i]);
    }
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, VP_RAYCAST_STEP_LOWEST),
                     VP_OK);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, VP_RAYCAST_STEP_HIGHEST),
                     VP_OK);
    assert_int_equal(vpSetd(vpc, VP_RAYCAST_STEP, 0.5), VP_OK);
    assert_int_equal(vpGetd(vpc, VP_RAYCAST_STEP, &d), VP_OK);
    assert_true(d == 0.5);

    /* NULL and nothing to render: errors, never a crash */
    assert_int_equal(vpRenderRayCast(NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpRenderStereo(vpc, NULL, b), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderStereo(vpc, a, NULL), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderStereo(vpc, a, a), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_VOXEL);
    assert_true(vpRenderStereo(vpc, a, b) != VP_OK);
    vpDestroyContext(vpc);
}

static void test_bad_setup(void **state)
{
    small_vol *s = small_create(0, 0.5);
    vpContext *vpc = s->vpc;
    unsigned char l[SW * SW], r[SW * SW];
    vpMatrix4 m;
    (void)state;
    /* no image */
    assert_int_equal(vpSetImage(vpc, NULL, SW, SW, SW, VP_LUMINANCE), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpSetImage(vpc, s->img, 0, 0, SW, VP_LUMINANCE), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderStereo(vpc, l, r), VPERROR_BAD_IMAGE);
    /* a pixel type that does not match the channels */
    assert_int_equal(vpSetImage(vpc, s->img, SW, SW, 3 * SW, VP_RGB), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetImage(vpc, s->img, SW, SW, SW, VP_LUMINANCE), VP_OK);
    /* a perspective projection */
    assert_int_equal(vpCurrentMatrix(vpc, VP_PROJECT), VP_OK);
    vpIdentity4(m);
    m[0][0] = m[1][1] = m[2][2] = 2.0;
    m[3][2] = 0.5;              /* a perspective divide */
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpRenderStereo(vpc, l, r), VPERROR_BAD_OPTION);
    /* a singular one */
    memset(m, 0, sizeof(m));
    m[3][3] = 1.0;
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_SINGULAR);
    vpIdentity4(m);
    m[0][0] = m[1][1] = m[2][2] = 2.0;
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    /* a missing classifier table, shader callback, raw volume */
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, NULL, 0), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->opac, sizeof(s->opac)),
                     VP_OK);
    /* a shade table of the wrong size */
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->gray, 16, 0, NULL, 0),
                     VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->gray, sizeof(s->gray),
                                       0, NULL, 0), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, 12, sizeof(svox),
                                    SN * sizeof(svox),
                                    SN * SN * sizeof(svox)), VP_OK);
    assert_int_equal(vpRenderRayCast(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox), sizeof(svox),
                                    SN * sizeof(svox),
                                    SN * SN * sizeof(svox)), VP_OK);
    /* and the context is still usable */
    while (vpGetError(vpc) != VP_OK)
        ;
    assert_int_equal(vpRenderRayCast(vpc), VP_OK);
    small_free(s);
}

/* ---- pixel types ---- */

static void test_pixel_types(void **state)
{
    small_vol *g = small_create(0, 0.5), *c = small_create(1, 0.5);
    static unsigned char lum[SW * SW], la[SW * SW * 2], al[SW * SW],
        rgb[SW * SW * 3], rgba[SW * SW * 4], bgr[SW * SW * 3],
        abgr[SW * SW * 4], cal[SW * SW];
    int i, nonzero = 0;
    (void)state;
#define RENDER(S, BUF, BPP, TYPE)                                            \
    do {                                                                  \
        memset(BUF, 0x77, sizeof(BUF));                                   \
        assert_int_equal(vpSetImage((S)->vpc, BUF, SW, SW, SW * (BPP),    \
                                    TYPE), VP_OK);                        \
        assert_int_equal(vpRenderRayCast((S)->vpc), VP_OK);               \
    } while (0)
    RENDER(g, lum, 1, VP_LUMINANCE);
    RENDER(g, la, 2, VP_LUMINANCEA);
    RENDER(g, al, 1, VP_ALPHA);
    RENDER(c, rgb, 3, VP_RGB);
    RENDER(c, rgba, 4, VP_RGBA);
    RENDER(c, bgr, 3, VP_BGR);
    RENDER(c, abgr, 4, VP_ABGR);
    RENDER(c, cal, 1, VP_ALPHA);
#undef RENDER
    for (i = 0; i < SW * SW; i++) {
        assert_int_equal(la[2 * i], lum[i]);
        assert_int_equal(la[2 * i + 1], al[i]);
        /* opacity does not depend on the shader */
        assert_int_equal(cal[i], al[i]);
        assert_int_equal(rgba[4 * i], rgb[3 * i]);
        assert_int_equal(rgba[4 * i + 1], rgb[3 * i + 1]);
        assert_int_equal(rgba[4 * i + 2], rgb[3 * i + 2]);
        assert_int_equal(rgba[4 * i + 3], al[i]);
        assert_int_equal(bgr[3 * i], rgb[3 * i + 2]);
        assert_int_equal(bgr[3 * i + 1], rgb[3 * i + 1]);
        assert_int_equal(bgr[3 * i + 2], rgb[3 * i]);
        assert_int_equal(abgr[4 * i], al[i]);
        assert_int_equal(abgr[4 * i + 1], rgb[3 * i + 2]);
        assert_int_equal(abgr[4 * i + 2], rgb[3 * i + 1]);
        assert_int_equal(abgr[4 * i + 3], rgb[3 * i]);
        /* red falls and green rises with the colour index */
        nonzero += al[i] != 0;
    }
    /* the volume fills a good part of the image, not all of it */
    assert_true(nonzero > SW * SW / 5);
    assert_true(nonzero < SW * SW);
    assert_int_equal(al[0], 0);
    small_free(g);
    small_free(c);
}

/* ---- agreement with the shear-warp renderer ---- */

static void test_matches_shear_warp(void **state)
{
    small_vol *s = small_create(0, 0.5);
    static unsigned char rc[SW * SW], sw[SW * SW];
    double p, ss;
    (void)state;
    memset(rc, 0, sizeof(rc));
    assert_int_equal(vpRenderRayCast(s->vpc), VP_OK);
    memcpy(rc, s->img, sizeof(rc));
    assert_int_equal(vpClassifyVolume(s->vpc), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
    memcpy(sw, s->img, sizeof(sw));
    p = tu_psnr(rc, sw, sizeof(rc));
    ss = tu_ssim(rc, sw, SW, SW);
    print_message("# built-in volume: ray cast vs shear-warp %.2f dB, SSIM "
                  "%.4f, max error %d\n", p, ss,
                  tu_max_abs_error(rc, sw, sizeof(rc)));
    /* different reconstruction filters, same scene.  Measured (the "#"
     * line of make check TESTS=test/test_raycast): 34.34 dB, SSIM 0.9658,
     * max error 35; bars 1 dB and 0.005 below */
    assert_true(p >= 33.3);
    assert_true(ss >= 0.960);
    small_free(s);
}

/* ---- against the reference ray caster of testutil ---- */

/* The built-in volume's voxels classified from its own tables */
static void small_ref_voxel(void *client, int x, int y, int z, double *o,
                            double *c)
{
    const small_vol *s = client;
    const svox *v = &s->vox[(z * SN + y) * SN + x];
    *o = s->opac[v->density];
    if (s->rgb_ref) {
        c[0] = s->rgb[3 * v->color];
        c[1] = s->rgb[3 * v->color + 1];
        c[2] = s->rgb[3 * v->color + 2];
    } else {
        c[0] = s->gray[v->color];
    }
}

/* vpRenderRayCast of vpc against tu_ref_raycast of scene: PSNR and the
 * largest byte error over the n bytes of image; returns how many bytes
 * differ */
static size_t against_ref(vpContext *vpc, const tu_ref_scene *scene,
                        unsigned char *image, size_t n, const char *what,
                        double *psnr, int *maxerr)
{
    unsigned char *ref = malloc(n), *got = malloc(n);
    size_t nd;
    assert_non_null(ref);
    assert_non_null(got);
    memset(image, 0x33, n);
    assert_int_equal(vpRenderRayCast(vpc), VP_OK);
    memcpy(got, image, n);
    assert_int_equal(tu_ref_raycast(vpc, scene, ref), VP_OK);
    *psnr = tu_psnr(got, ref, n);
    *maxerr = tu_max_abs_error(got, ref, n);
    print_message("# %s: vpRenderRayCast vs the reference ray caster %.2f "
                  "dB, max error %d, %zu of %zu bytes differ (mean %.1f)\n",
                  what, *psnr, *maxerr, tu_count_diff(got, ref, n), n,
                  tu_mean(ref, n));
    /* not a blank image */
    assert_true(tu_mean(ref, n) > 1.0);
    nd = tu_count_diff(got, ref, n);
    free(ref);
    free(got);
    return nd;
}

/*
 * The ray caster against a plain double-precision one (tu_ref_raycast:
 * trilinear samples of the same classified voxels, no empty-space
 * skipping, no float arithmetic).  Both take the same samples of the
 * same premultiplied volume, so they differ only by float rounding.
 * Cases: the view of small_create (ray cutoff 0.95, then 1.0), opacity 1
 * voxels with the cutoff 0.9, a step of 0.5 (the opacity correction),
 * depth cueing, a second view with VIEW rotated, RGB.  Measured (the "#"
 * lines of make check TESTS=test/test_raycast): every byte equal in every
 * case.  The bar is one level, not 0: float rounding can move a pixel
 * that sits on a level boundary across it (truncation), which is no
 * error of the ray caster.
 */
static void test_reference_small(void **state)
{
    small_vol *s = small_create(0, 0.5);
    tu_ref_scene scene = { SN, SN, SN, 1, small_ref_voxel, NULL };
    small_vol *c;
    double p;
    int e;
    (void)state;
    scene.client = s;
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in 0.95", &p, &e);
    assert_true(e <= 1);
    assert_int_equal(vpSetd(s->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in 1.0", &p, &e);
    assert_true(e <= 1);
    small_set_opacity(s, 1.0);
    assert_int_equal(vpSetd(s->vpc, VP_MAX_RAY_OPACITY, 0.9), VP_OK);
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in O 1.0, 0.9", &p,
                &e);
    assert_true(e <= 1);
    small_set_opacity(s, 0.5);
    assert_int_equal(vpSetd(s->vpc, VP_RAYCAST_STEP, 0.5), VP_OK);
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in step 0.5", &p,
                &e);
    assert_true(e <= 1);
    assert_int_equal(vpSetd(s->vpc, VP_RAYCAST_STEP, 1.0), VP_OK);
    assert_int_equal(vpSetDepthCueing(s->vpc, 1.2, 2.0), VP_OK);
    assert_int_equal(vpEnable(s->vpc, VP_DEPTH_CUE, 1), VP_OK);
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in depth cue", &p,
                &e);
    assert_true(e <= 1);
    assert_int_equal(vpEnable(s->vpc, VP_DEPTH_CUE, 0), VP_OK);
    assert_int_equal(vpCurrentMatrix(s->vpc, VP_VIEW), VP_OK);
    assert_int_equal(vpRotate(s->vpc, VP_Y_AXIS, 130.0), VP_OK);
    assert_int_equal(vpRotate(s->vpc, VP_X_AXIS, 35.0), VP_OK);
    against_ref(s->vpc, &scene, s->img, SW * SW, "built-in second view", &p,
                &e);
    assert_true(e <= 1);
    small_free(s);

    c = small_create(1, 0.5);
    c->rgb_ref = 1;
    scene.client = c;
    scene.channels = 3;
    against_ref(c->vpc, &scene, c->img, SW * SW * 3, "built-in RGB", &p, &e);
    assert_true(e <= 1);
    small_free(c);
}

/* ---- stereo on the built-in volume ---- */

#define NS (SW * SW)
static unsigned char L[NS], R[NS], L2[NS], R2[NS], M[NS];

static void test_angle_zero(void **state)
{
    small_vol *s = small_create(0, 0.5);
    vpContext *vpc = s->vpc;
    int mode, m;
    (void)state;
    rc_mono_view(vpc, 0.0, s->img, M, NS);
    for (mode = 0; mode < 2; mode++)
        for (m = 0; m < 3; m++) {
            rc_stereo(vpc, mode ? VP_STEREO_MIDDLE_EYE : VP_STEREO_LEFT_EYE,
                      methods[m], 0.0, L, R, NS);
            if (memcmp(L, M, NS) != 0 || memcmp(R, M, NS) != 0)
                fail_msg("mode %d %s: L %zu R %zu px differ", mode,
                         method_names[m], tu_count_diff(L, M, NS),
                         tu_count_diff(R, M, NS));
        }
    /* also with every ray terminated early */
    small_set_opacity(s, 1.0);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.5), VP_OK);
    rc_mono_view(vpc, 0.0, s->img, M, NS);
    for (m = 0; m < 3; m++) {
        rc_stereo(vpc, VP_STEREO_LEFT_EYE, methods[m], 0.0, L, R, NS);
        assert_true(geti(vpc, VP_RAYCAST_TERMINATED_RAYS) > 0);
        assert_memory_equal(L, M, NS);
        assert_memory_equal(R, M, NS);
    }
    small_free(s);
}

static void test_exact_eyes(void **state)
{
    small_vol *s = small_create(0, 0.5);
    vpContext *vpc = s->vpc;
    const double a = 3.0;
    int m;
    (void)state;
    rc_mono_view(vpc, +a / 2, s->img, L2, NS);
    rc_mono_view(vpc, -a / 2, s->img, R2, NS);
    rc_stereo(vpc, VP_STEREO_SEPARATE, VP_RAYCAST_SEGMENT, a, L, R, NS);
    assert_memory_equal(L, L2, NS);
    assert_memory_equal(R, R2, NS);
    assert_true(memcmp(L, R, NS) != 0);
    for (m = 0; m < 3; m++) {
        rc_stereo(vpc, VP_STEREO_LEFT_EYE, methods[m], a, L, R, NS);
        assert_memory_equal(L, L2, NS);
        assert_int_equal(geti(vpc, VP_STEREO_AXIS_POLICY),
                         VP_STEREO_SHARED_AXIS);
    }
    /* the left eye's counters are the mono ones */
    rc_mono_view(vpc, +a / 2, s->img, L2, NS);
    {
        int lc = geti(vpc, VP_RAYCAST_LEFT_COMPOSITES);
        int rays = geti(vpc, VP_RAYCAST_RAYS);
        rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_SEGMENT, a, L, R, NS);
        assert_int_equal(geti(vpc, VP_RAYCAST_LEFT_COMPOSITES), lc);
        assert_int_equal(geti(vpc, VP_RAYCAST_RAYS), rays);
        assert_true(rays > 0 && rays <= NS);
    }
    small_free(s);
}

/* Same images for any thread count. */
static void test_threads(void **state)
{
    small_vol *s = small_create(1, 0.5);
    vpContext *vpc = s->vpc;
    static unsigned char l3[NS * 3], r3[NS * 3], l1[NS * 3], r1[NS * 3];
    int m;
    (void)state;
    assert_int_equal(vpEnable(vpc, VP_DEPTH_CUE, 1), VP_OK);
    assert_int_equal(vpSetDepthCueing(vpc, 1.2, 0.8), VP_OK);
    for (m = 0; m < 6; m++) {
        const int mode = m < 3 ? VP_STEREO_LEFT_EYE : VP_STEREO_MIDDLE_EYE;
        assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
        rc_stereo(vpc, mode, methods[m % 3], 2.0, l1, r1, NS * 3);
        assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 3), VP_OK);
        rc_stereo(vpc, mode, methods[m % 3], 2.0, l3, r3, NS * 3);
        assert_memory_equal(l1, l3, NS * 3);
        assert_memory_equal(r1, r3, NS * 3);
    }
    small_free(s);
}

/*
 * Empty-space skipping (VP_RAYCAST_SKIP_EMPTY) changes no pixel: every
 * mode and method, grey and RGB with depth cueing, several threads, and
 * VP_MIN_VOXEL_OPACITY -1 (where zero samples count, so nothing may be
 * skipped); with it fewer samples are taken.
 */
static void test_skip_empty(void **state)
{
    small_vol *s[2] = { small_create(0, 0.5), small_create(1, 0.5) };
    static unsigned char l0[NS * 3], r0[NS * 3], l1[NS * 3], r1[NS * 3];
    static const int modes[3] = { VP_STEREO_SEPARATE, VP_STEREO_LEFT_EYE,
                                  VP_STEREO_MIDDLE_EYE };
    int c, mode, m, pass;
    (void)state;
    assert_int_equal(geti(s[0]->vpc, VP_RAYCAST_SKIP_EMPTY), 1);
    assert_int_equal(vpSeti(s[0]->vpc, VP_RAYCAST_SKIP_EMPTY, 2),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(s[0]->vpc, VP_RAYCAST_SKIP_EMPTY, -1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(geti(s[0]->vpc, VP_RAYCAST_SKIP_EMPTY), 1);
    assert_int_equal(vpEnable(s[1]->vpc, VP_DEPTH_CUE, 1), VP_OK);
    assert_int_equal(vpSetDepthCueing(s[1]->vpc, 1.2, 0.8), VP_OK);
    assert_int_equal(vpSeti(s[1]->vpc, VP_NUM_THREADS, 2), VP_OK);
    for (pass = 0; pass < 3; pass++)
        for (c = 0; c < (pass == 0 ? 2 : 1); c++) {
            vpContext *vpc = s[c]->vpc;
            const size_t n = (size_t)NS * (c ? 3 : 1);
            if (pass == 1)
                assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, -1.0),
                                 VP_OK);
            if (pass == 2) {
                /* every left ray terminated early */
                assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.01),
                                 VP_OK);
                small_set_opacity(s[c], 1.0);
                assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.5), VP_OK);
            }
            for (mode = 0; mode < 3; mode++)
                for (m = 0; m < 3; m++) {
                    int n0, n1;
                    assert_int_equal(vpSeti(vpc, VP_RAYCAST_SKIP_EMPTY, 0),
                                     VP_OK);
                    rc_stereo(vpc, modes[mode], methods[m], 2.0, l0, r0, n);
                    n0 = geti(vpc, VP_RAYCAST_SAMPLES);
                    assert_int_equal(vpSeti(vpc, VP_RAYCAST_SKIP_EMPTY, 1),
                                     VP_OK);
                    rc_stereo(vpc, modes[mode], methods[m], 2.0, l1, r1, n);
                    n1 = geti(vpc, VP_RAYCAST_SAMPLES);
                    if (memcmp(l0, l1, n) != 0 || memcmp(r0, r1, n) != 0)
                        fail_msg("pass %d %s mode %d %s: skipping changed "
                                 "%zu left, %zu right bytes", pass,
                                 c ? "rgb" : "grey", mode, method_names[m],
                                 tu_count_diff(l0, l1, n),
                                 tu_count_diff(r0, r1, n));
                    if (pass == 1)
                        assert_int_equal(n1, n0);   /* nothing skippable */
                    else
                        assert_true(n1 < n0);
                }
        }
    small_free(s[0]);
    small_free(s[1]);
}

/*
 * Accuracy of each method's right eye against the separately ray-cast
 * right eye.  The bars (PSNR/SSIM/max error) are the measured values
 * rounded to a safe margin below (doc/raycast.md); point and segment
 * assign samples to the same right pixels, so they differ only by
 * rounding and the segment's whole-segment merge at an opaque pixel.
 */
typedef struct {
    double psnr[3], ssim[3];
    int maxerr[3];
    double comp[3];             /* right-eye composites */
    double copy;                /* copying the left eye */
} quality;

static void measure(vpContext *vpc, double angle, unsigned char *l,
                    unsigned char *r, unsigned char *l2, unsigned char *r2,
                    int w, int h, quality *q, const char *what)
{
    const size_t n = (size_t)w * h;
    int m;
    rc_stereo(vpc, VP_STEREO_SEPARATE, VP_RAYCAST_SEGMENT, angle, l2, r2, n);
    q->copy = tu_psnr(l2, r2, n);
    for (m = 0; m < 3; m++) {
        rc_stereo(vpc, VP_STEREO_LEFT_EYE, methods[m], angle, l, r, n);
        assert_memory_equal(l, l2, n);
        q->psnr[m] = tu_psnr(r, r2, n);
        q->ssim[m] = tu_ssim(r, r2, w, h);
        q->maxerr[m] = tu_max_abs_error(r, r2, n);
        q->comp[m] = geti(vpc, VP_RAYCAST_RIGHT_COMPOSITES);
        print_message("# %s %.1f deg %-7s: %.2f dB SSIM %.5f max %3d, "
                      "right composites %.0f (left %d, terminated %d/%d)\n",
                      what, angle, method_names[m], q->psnr[m], q->ssim[m],
                      q->maxerr[m], q->comp[m],
                      geti(vpc, VP_RAYCAST_LEFT_COMPOSITES),
                      geti(vpc, VP_RAYCAST_TERMINATED_RAYS),
                      geti(vpc, VP_RAYCAST_RAYS));
    }
    print_message("# %s %.1f deg copy-left %.2f dB\n", what, angle, q->copy);
}

static void check_order(const quality *q)
{
    /* segment at least as accurate as point (within rounding) */
    assert_true(q->psnr[1] >= q->psnr[0] - 0.05);
    /* linear more accurate than both, and all beat copying */
    assert_true(q->psnr[2] > q->psnr[0]);
    assert_true(q->psnr[2] > q->psnr[1]);
    assert_true(q->ssim[2] >= q->ssim[1]);
    assert_true(q->psnr[0] > q->copy);
}

static void test_quality_small(void **state)
{
    small_vol *s = small_create(0, 0.5);
    quality q;
    (void)state;
    /* 1 degree: disparities under a pixel almost everywhere, the case
     * where thresholding left samples before interpolating made linear
     * worse than point (doc/raycast.md) */
    measure(s->vpc, 1.0, L, R, L2, R2, SW, SW, &q, "built-in");
    /* nearest re-projection returns the left image here (measured: point
     * = segment = copying, 45.26 dB); linear 51.14 dB, SSIM 0.99786, max
     * 9 */
    assert_true(q.psnr[0] >= q.copy - 0.01);
    assert_true(q.psnr[1] >= q.psnr[0] - 0.05);
    assert_true(q.psnr[2] >= q.psnr[0] + 5.0 && q.psnr[2] >= 50.6);
    assert_true(q.ssim[2] >= 0.9975 && q.maxerr[2] <= 12);
    measure(s->vpc, 2.0, L, R, L2, R2, SW, SW, &q, "built-in");
    check_order(&q);
    /* measured: point and segment 40.16 dB, SSIM 0.9870, max 23; linear
     * 48.34 dB, 0.9968, max 9; copying the left eye 39.81 dB */
    assert_true(q.psnr[0] >= 39.6 && q.psnr[1] >= 39.6);
    assert_true(q.ssim[0] >= 0.985 && q.ssim[1] >= 0.985);
    assert_true(q.maxerr[0] <= 28 && q.maxerr[1] <= 28);
    assert_true(q.psnr[2] >= 48.0 && q.ssim[2] >= 0.996 && q.maxerr[2] <= 12);
    small_free(s);
}

/* Composites into the right eye: segments vs points, d_ray sin(a)/d_img. */
static void test_composite_ratio(void **state)
{
    small_vol *s = small_create(0, 0.5);
    vpContext *vpc = s->vpc;
    const double a = 4.0, d_img = (double)SN / SW, d_ray = 1.0;
    int pt, sg;
    double ratio, expect = d_ray * sin(a * M_PI / 180.0) / d_img;
    (void)state;
    /* no termination: every left sample is re-projected */
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_POINT, a, L, R, NS);
    pt = geti(vpc, VP_RAYCAST_RIGHT_COMPOSITES);
    rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_SEGMENT, a, L, R, NS);
    sg = geti(vpc, VP_RAYCAST_RIGHT_COMPOSITES);
    ratio = (double)sg / pt;
    {
        /* a ray of s samples crosses s*e pixel boundaries and so makes
         * at most s*e + 1 segments: between the paper's ratio and that
         * plus one segment per ray (rays here are short, 32 voxels at
         * most; measured 0.229 between 0.140 and 0.321) */
        const int rays = geti(vpc, VP_RAYCAST_RAYS);
        const double model = expect + (double)rays / pt;
        print_message("# %.0f deg: point %d, segment %d composites: ratio "
                      "%.4f; d_ray sin(a)/d_img %.4f, + 1 per ray %.4f\n",
                      a, pt, sg, ratio, expect, model);
        assert_true(pt > 0);
        assert_true(ratio >= expect);
        assert_true(ratio <= model);
    }
    small_free(s);
}

/*
 * The image edges: zoomed in, the volume crosses every edge of the image,
 * so right pixels near the edges get samples of left rays outside the
 * left image (cast for the right eye only, and cut short behind their
 * last sample that lands on it).  Point and segment assign every sample to
 * the same pixel, so their right eyes differ only by float rounding, also
 * in the edge columns; both disparity directions (a mirrored view), with
 * and without early termination.
 */
static void test_image_edges(void **state)
{
    small_vol *s = small_create(0, 0.5);
    vpContext *vpc = s->vpc;
    static unsigned char RP[NS];
    int mirror, ert, y;
    (void)state;
    for (mirror = 0; mirror < 2; mirror++)
        for (ert = 0; ert < 2; ert++) {
            int edge = 0, maxerr, col;
            assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
            assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
            assert_int_equal(vpScale(vpc, mirror ? -1.7 : 1.7, 1.7, 1.7),
                             VP_OK);
            assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY,
                                    ert ? 0.9 : 1.0), VP_OK);
            rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_POINT, 6.0, L, RP,
                      NS);
            rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_SEGMENT, 6.0, L, R,
                      NS);
            for (y = 0; y < SW; y++)
                for (col = 0; col < SW; col += SW - 1)
                    edge += RP[y * SW + col] != 0;
            maxerr = tu_max_abs_error(RP, R, NS);
            print_message("# edges, mirror %d, ERT %s: %d edge pixels lit, "
                          "segment vs point max error %d\n", mirror,
                          ert ? "0.9" : "1.0", edge, maxerr);
            /* the volume reaches both edge columns */
            assert_true(edge > SW / 2);
            assert_true(maxerr <= 1);
        }
    small_free(s);
}

/*
 * Segment composition at the extremes.  While the left ray's opacity is
 * below 31/32 a segment is read off the left accumulator (divided by the
 * translucency at its start, never below 1/32); above it (the termination
 * threshold VP_MAX_RAY_OPACITY above 31/32) the segment accumulates sample
 * by sample.  Point re-projection composites every sample into its right
 * pixel with no segment at all, the same sum in another order, so the
 * two right eyes agree to rounding: for fully transparent volumes (every
 * segment empty), opacity-1 voxels (fully opaque entries), a mid opacity,
 * thresholds on both sides of 31/32 and at it, both disparity directions
 * and grey and RGB.
 */
static void test_segment_extremes(void **state)
{
    static const double ops[3] = { 0.0, 0.5, 1.0 };
    static const double erts[5] = { 0.5, 0.95, 0.96875, 0.99, 1.0 };
    static unsigned char LP[NS * 3], RP[NS * 3], LS[NS * 3], RS[NS * 3];
    int rgb, o, e, mirror, worst = 0;
    (void)state;
    for (rgb = 0; rgb < 2; rgb++) {
        small_vol *s = small_create(rgb, 0.5);
        vpContext *vpc = s->vpc;
        const size_t n = (size_t)NS * (rgb ? 3 : 1);
        for (o = 0; o < 3; o++) {
            small_set_opacity(s, ops[o]);
            assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->opac,
                                                  sizeof(s->opac)), VP_OK);
            for (e = 0; e < 5; e++)
                for (mirror = 0; mirror < 2; mirror++) {
                    int maxerr, pt, sg;
                    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, erts[e]),
                                     VP_OK);
                    assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
                    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
                    assert_int_equal(vpScale(vpc, mirror ? -1.0 : 1.0, 1.0,
                                             1.0), VP_OK);
                    rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_POINT, 6.0,
                              LP, RP, n);
                    pt = geti(vpc, VP_RAYCAST_RIGHT_COMPOSITES);
                    rc_stereo(vpc, VP_STEREO_LEFT_EYE, VP_RAYCAST_SEGMENT, 6.0,
                              LS, RS, n);
                    sg = geti(vpc, VP_RAYCAST_RIGHT_COMPOSITES);
                    assert_memory_equal(LP, LS, n);
                    maxerr = tu_max_abs_error(RP, RS, n);
                    if (maxerr > worst)
                        worst = maxerr;
                    if (o == 0) {
                        /* nothing to composite: both right eyes black */
                        size_t i;
                        assert_int_equal(pt, 0);
                        assert_int_equal(sg, 0);
                        for (i = 0; i < n; i++)
                            assert_int_equal(RS[i] | RP[i], 0);
                    } else {
                        assert_true(pt > 0 && sg > 0 && sg < pt);
                    }
                    assert_true(maxerr <= 1);
                }
        }
        small_free(s);
    }
    print_message("# segment vs point at the extremes: max error %d\n", worst);
}

/* ---- brainsmall ---- */

#define BW 72
#define NB (BW * BW)
static unsigned char BL[NB], BR[NB], BL2[NB], BR2[NB], BM[NB];

/* The ray caster ends rays where the shear-warp kernels do
 * (vp_ray_cutoff): VP_MAX_RAY_OPACITY 1.0 gives the image and the
 * terminated-ray count of 1 - 2^-14 (without the cut, fewer rays end at
 * 1.0), and vpGetd still reports 1.0. */
static void test_ray_cutoff(void **state)
{
    static unsigned char at1[SW * SW];
    small_vol *s = small_create(0, 1.0);
    double got = 0.0;
    int t1, tc;
    (void)state;
    assert_int_equal(vpSetd(s->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpRenderRayCast(s->vpc), VP_OK);
    memcpy(at1, s->img, sizeof(at1));
    t1 = geti(s->vpc, VP_RAYCAST_TERMINATED_RAYS);
    assert_int_equal(vpGetd(s->vpc, VP_MAX_RAY_OPACITY, &got), VP_OK);
    assert_true(got == 1.0);
    assert_int_equal(vpSetd(s->vpc, VP_MAX_RAY_OPACITY, 1.0 - 1.0 / 16384.0),
                     VP_OK);
    assert_int_equal(vpRenderRayCast(s->vpc), VP_OK);
    tc = geti(s->vpc, VP_RAYCAST_TERMINATED_RAYS);
    print_message("# terminated rays at 1.0: %d, at 1 - 2^-14: %d\n", t1, tc);
    assert_int_equal(t1, tc);
    assert_true(t1 > 0);
    assert_memory_equal(at1, s->img, sizeof(at1));
    small_free(s);
}

static tu_brain *brain_small(double opacity)
{
    tu_brain *b = NULL;
    TU_BRAIN_OR_FAIL(opacity, &b);
    assert_int_equal(vpSetImage(b->vpc, b->image, BW, BW, BW, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpSeti(b->vpc, VP_STEREO_RENDERER, VP_RENDERER_RAYCAST),
                     VP_OK);
    assert_int_equal(tu_brain_set_model(b, 30.0), VP_OK);
    return b;
}

/* brainsmall's voxels classified from its own ramps and shade table */
static void brain_ref_voxel(void *client, int x, int y, int z, double *o,
                            double *c)
{
    const tu_brain *b = client;
    const tu_voxel *v = &b->voxels[((size_t)z * TU_BRAIN_YLEN + y) *
                                   TU_BRAIN_XLEN + x];
    const int g = v->gradient > VP_GRAD_MAX ? VP_GRAD_MAX : v->gradient;
    const int nrm = v->normal > VP_NORM_MAX ? VP_NORM_MAX : v->normal;
    *o = (double)b->density_ramp[v->density] * b->gradient_ramp[g];
    c[0] = b->shade_table[nrm];
}

/*
 * brainsmall (depth cueing on, VP_MIN_VOXEL_OPACITY 0.05 O) against the
 * reference ray caster, at the cutoffs 0.95 and 1.0, O 0.5 and 1.0, yaws
 * 30 and 130.  Here a few samples lie within float rounding of
 * VP_MIN_VOXEL_OPACITY or a ray's opacity within rounding of the cutoff,
 * and the two casters decide them differently: a sample of opacity 0.05
 * more or less moves a pixel by several levels.  Measured (the "#" lines
 * of make check TESTS=test/test_raycast, test/test_raycast.log): at worst
 * 65.59 dB (O 1.0, yaw 130, 0.95), max error 8, at most 24 of 5184 pixels
 * differing.  Bars: 64.5 dB in every case, max error 8, 40 pixels.
 */
static void test_reference_brain(void **state)
{
    static const double ops[] = { 0.5, 1.0 };
    static const double yaws[] = { 30.0, 130.0 };
    static const double cutoffs[] = { 0.95, 1.0 };
    double worst = INFINITY;
    size_t maxd = 0;
    int o, y, k, maxe = 0, cases = 0;
    (void)state;
    for (o = 0; o < 2; o++) {
        tu_brain *b = brain_small(ops[o]);
        tu_ref_scene scene = { TU_BRAIN_XLEN, TU_BRAIN_YLEN, TU_BRAIN_ZLEN,
                               1, brain_ref_voxel, NULL };
        scene.client = b;
        for (y = 0; y < 2; y++)
            for (k = 0; k < 2; k++) {
                char what[80];
                double p;
                int e;
                size_t nd;
                assert_int_equal(tu_brain_set_model(b, yaws[y]), VP_OK);
                assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY,
                                        cutoffs[k]), VP_OK);
                snprintf(what, sizeof what, "brainsmall O %.1f yaw %.0f "
                         "cutoff %.2f", ops[o], yaws[y], cutoffs[k]);
                nd = against_ref(b->vpc, &scene, b->image, NB, what, &p, &e);
                if (nd > maxd) maxd = nd;
                if (p < worst) worst = p;
                if (e > maxe) maxe = e;
                cases++;
            }
        tu_brain_free(b);
    }
    print_message("# brainsmall against the reference: worst %.2f dB, max "
                  "error %d, at most %zu pixels differ, over %d views\n",
                  worst, maxe, maxd, cases);
    assert_int_equal(cases, 8);
    assert_true(worst >= 64.5);
    assert_true(maxe <= 8);
    assert_true(maxd <= 40);
}

static void test_brain(void **state)
{
    tu_brain *b = brain_small(0.5);
    quality q;
    double p;
    int m;
    (void)state;
    /* ray cast vs shear-warp */
    assert_int_equal(vpRenderRayCast(b->vpc), VP_OK);
    memcpy(BM, b->image, NB);
    assert_int_equal(vpRenderClassifiedVolume(b->vpc), VP_OK);
    p = tu_psnr(BM, b->image, NB);
    print_message("# brainsmall %dx%d: ray cast vs shear-warp %.2f dB, SSIM "
                  "%.4f, max error %d\n", BW, BW, p,
                  tu_ssim(BM, b->image, BW, BW),
                  tu_max_abs_error(BM, b->image, NB));
    /* measured (the "#" line, as above): 41.71 dB, SSIM 0.9913, max
     * error 19; bar 1 dB below */
    assert_true(p >= 40.7);
    /* at 72 pixels 1 degree moves the brain by under a pixel, which
     * nearest re-projection cannot show: 3 degrees */
    measure(b->vpc, 3.0, BL, BR, BL2, BR2, BW, BW, &q, "brainsmall");
    check_order(&q);
    /* measured: point and segment 35.16 dB, SSIM 0.9625, max 46; linear
     * 36.95 dB, 0.9716, max 38; copying the left eye 29.90 dB */
    assert_true(q.psnr[0] >= 34.6 && q.psnr[1] >= 34.6);
    assert_true(q.ssim[0] >= 0.958 && q.ssim[1] >= 0.958);
    assert_true(q.maxerr[0] <= 54 && q.maxerr[1] <= 54);
    assert_true(q.psnr[2] >= 36.4 && q.ssim[2] >= 0.968 && q.maxerr[2] <= 44);
    /* the middle eye balances the two eyes.  One of them is composited
     * back to front, so it cannot stop at VP_MAX_RAY_OPACITY: measured
     * without termination (with 0.95 the back-to-front eye loses ~1 dB) */
    assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    rc_stereo(b->vpc, VP_STEREO_SEPARATE, VP_RAYCAST_SEGMENT, 3.0, BL2, BR2,
              NB);
    {
        const double copy = tu_psnr(BL2, BR2, NB);
        double pl[3], pr[3];
        for (m = 0; m < 3; m++) {
            rc_stereo(b->vpc, VP_STEREO_MIDDLE_EYE, methods[m], 3.0, BL, BR,
                      NB);
            pl[m] = tu_psnr(BL, BL2, NB);
            pr[m] = tu_psnr(BR, BR2, NB);
            print_message("# brainsmall middle eye %-7s: left %.2f right "
                          "%.2f dB (copy %.2f)\n", method_names[m], pl[m],
                          pr[m], copy);
            /* balanced, and far better than copying */
            assert_true(fabs(pl[m] - pr[m]) <= 1.0);
            assert_true(pl[m] >= copy + 3.0 && pr[m] >= copy + 3.0);
        }
        /* the interpolation helps both eyes: measured point and segment
         * 34.47 / 33.73 dB, linear 36.08 / 36.05 dB */
        assert_true(pl[2] > pl[1] && pr[2] > pr[1]);
        assert_true(pl[2] >= 35.5 && pr[2] >= 35.5);
    }
    tu_brain_free(b);
}

/*
 * Random views of the small scene of testutil (any orientation, odd image
 * sizes, every pixel type of the channel count, three ray cutoffs, stereo
 * angles up to the maximum): vpRenderRayCast and the ray-cast stereo pair
 * by every method, each rendered again in the same context (on one, two
 * or three threads) and, every eighth view, in a fresh one, must give the
 * same bytes: nothing a render leaves in the context may change a later
 * one.
 */
#define RV_IMG 64
static void random_repeat(int channels, int nconf, unsigned seed)
{
    static tu_small d;
    static unsigned char a[RV_IMG * RV_IMG * 4], b[RV_IMG * RV_IMG * 4];
    static unsigned char a2[RV_IMG * RV_IMG * 4], b2[RV_IMG * RV_IMG * 4];
    static const int methods[] = { VP_RAYCAST_POINT, VP_RAYCAST_SEGMENT,
                                   VP_RAYCAST_LINEAR };
    vpContext *vpc;
    int c, k;
    memset(&d, 0, sizeof(d));
    vpc = tu_small_scene(&d, channels);
    assert_non_null(vpc);
    assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, VP_RENDERER_RAYCAST),
                     VP_OK);
    for (c = 0; c < nconf; c++) {
        tu_rview v;
        size_t n;
        tu_random_view(&seed, c, channels, RV_IMG, &v);
        n = (size_t)v.w * v.h * v.bpp;
        /* k = 0: vpRenderRayCast; 1-3: the pair by each method */
        for (k = 0; k < 4; k++) {
            const char *what = k ? "stereo" : "mono";
            int t;
            if (k > 0)
                assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD,
                                        methods[k - 1]), VP_OK);
            for (t = 0; t < 2; t++) {
                unsigned char *l = t ? b : a, *r = t ? b2 : a2;
                assert_int_equal(tu_rview_apply(vpc, &v, l, t ? 1 + c % 3 : 1),
                                 VP_OK);
                memset(l, t ? 0x5A : 0xA5, n);
                memset(r, t ? 0x5A : 0xA5, n);
                assert_int_equal(k ? vpRenderStereo(vpc, l, r)
                                   : vpRenderRayCast(vpc), VP_OK);
            }
            if (memcmp(a, b, n) != 0 || (k && memcmp(a2, b2, n) != 0))
                fail_msg("%s, %s %d: rendered again on %d thread(s), %zu and "
                         "%zu bytes differ", v.text, what, k, 1 + c % 3,
                         tu_count_diff(a, b, n),
                         k ? tu_count_diff(a2, b2, n) : 0);
            if (c % 8 == 0) {
                vpContext *fresh = tu_small_scene(&d, channels);
                assert_non_null(fresh);
                assert_int_equal(vpSeti(fresh, VP_STEREO_RENDERER,
                                        VP_RENDERER_RAYCAST), VP_OK);
                if (k > 0)
                    assert_int_equal(vpSeti(fresh, VP_RAYCAST_METHOD,
                                            methods[k - 1]), VP_OK);
                assert_int_equal(tu_rview_apply(fresh, &v, b, 1), VP_OK);
                assert_int_equal(k ? vpRenderStereo(fresh, b, b2)
                                   : vpRenderRayCast(fresh), VP_OK);
                if (memcmp(a, b, n) != 0 || (k && memcmp(a2, b2, n) != 0))
                    fail_msg("%s, %s %d: a fresh context differs", v.text,
                             what, k);
                vpDestroyContext(fresh);
            }
        }
    }
    vpDestroyContext(vpc);
}

static void test_random_views_repeat(void **state)
{
    (void)state;
    random_repeat(1, 48, 31337);
    random_repeat(3, 32, 2718);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_options),
        cmocka_unit_test(test_bad_setup),
        cmocka_unit_test(test_pixel_types),
        cmocka_unit_test(test_matches_shear_warp),
        cmocka_unit_test(test_angle_zero),
        cmocka_unit_test(test_exact_eyes),
        cmocka_unit_test(test_threads),
        cmocka_unit_test(test_skip_empty),
        cmocka_unit_test(test_quality_small),
        cmocka_unit_test(test_composite_ratio),
        cmocka_unit_test(test_image_edges),
        cmocka_unit_test(test_segment_extremes),
        cmocka_unit_test(test_brain),
        cmocka_unit_test(test_reference_small),
        cmocka_unit_test(test_reference_brain),
        cmocka_unit_test(test_ray_cutoff),
        cmocka_unit_test(test_random_views_repeat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
