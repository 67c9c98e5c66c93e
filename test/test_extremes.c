/*
 * test_extremes.c: numerical extremes, with asserted results.
 *
 * Volumes of 1x1x1, 1xNx1 and long thin ones (runs over 255 voxels), the
 * largest dimension the format allows (VP_MAX_VOLUME_DIM) and one past it;
 * images of 1x1 and very wide or tall; opacity tables all 0 and all 1;
 * VP_MAX_RAY_OPACITY 0 and 1; VP_MIN_VOXEL_OPACITY at -1, 0 and 1; views
 * exactly along each axis and exactly between two axes (exact ties);
 * scales of 1e-6 and 1e6; stereo angles 0, 1e-6, the maximum and one past.
 *
 * The scenes shade every voxel with the constant 200, so an opaque
 * uniform volume must come out at 200 wherever it covers a pixel fully.
 */
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "vp_internal.h"

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
} voxel;

#define SHADE 200.0f
#define NSHADE (VP_NORM_MAX + 1)

typedef struct {
    vpContext *vpc;
    int xl, yl, zl;
    voxel *vox;
    float opac[256];
    float shade[NSHADE];
    unsigned char *img;
    int iw, ih, bpp;
} vol;

static int extremes;            /* asserted configurations */

/* A uniform volume: every voxel has density d; opacity table t(d). */
static void vol_make(vol *v, int xl, int yl, int zl, int density,
                     float opacity, double min_opacity)
{
    size_t n = (size_t)xl * yl * zl, i;
    memset(v, 0, sizeof(*v));
    v->xl = xl;
    v->yl = yl;
    v->zl = zl;
    v->vox = calloc(n, sizeof(voxel));
    assert_non_null(v->vox);
    for (i = 0; i < n; i++) {
        v->vox[i].normal = (uint16_t)(i % NSHADE);
        v->vox[i].density = (uint8_t)density;
    }
    for (i = 0; i < 256; i++)
        v->opac[i] = opacity;
    for (i = 0; i < NSHADE; i++)
        v->shade[i] = SHADE;
    v->vpc = vpCreateContext();
    assert_non_null(v->vpc);
    assert_int_equal(vpSetVolumeSize(v->vpc, xl, yl, zl), VP_OK);
    assert_int_equal(vpSetVoxelSize(v->vpc, sizeof(voxel), 3, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 2, 1, 3, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(v->vpc, v->vox, (int)(n * sizeof(voxel)),
                                    sizeof(voxel), xl * (int)sizeof(voxel),
                                    xl * yl * (int)sizeof(voxel)), VP_OK);
    assert_int_equal(vpSetClassifierTable(v->vpc, 0, 1, v->opac,
                                          sizeof(v->opac)), VP_OK);
    assert_int_equal(vpSetd(v->vpc, VP_MIN_VOXEL_OPACITY, min_opacity),
                     VP_OK);
    assert_int_equal(vpClassifyVolume(v->vpc), VP_OK);
    assert_int_equal(vpSetLookupShader(v->vpc, 1, 1, 0, v->shade,
                                       sizeof(v->shade), 0, NULL, 0), VP_OK);
}

static void vol_image(vol *v, int w, int h, int type)
{
    free(v->img);
    v->bpp = vp_pixel_bytes(type);
    v->iw = w;
    v->ih = h;
    v->img = calloc((size_t)w * h, (size_t)v->bpp);
    assert_non_null(v->img);
    assert_int_equal(vpSetImage(v->vpc, v->img, w, h, w * v->bpp, type),
                     VP_OK);
}

static void vol_free(vol *v)
{
    vpDestroyContext(v->vpc);
    free(v->vox);
    free(v->img);
}

static size_t kept(const vol *v)
{
    const vpRLE *z = v->vpc->cv->axis[VP_Z_AXIS];
    assert_non_null(z);
    return z->num_voxels;
}

static int max_byte(const unsigned char *p, size_t n)
{
    int m = 0;
    size_t i;
    for (i = 0; i < n; i++)
        if (p[i] > m)
            m = p[i];
    return m;
}

static size_t count_nonzero(const unsigned char *p, size_t n)
{
    size_t i, c = 0;
    for (i = 0; i < n; i++)
        c += p[i] != 0;
    return c;
}

static size_t img_bytes(const vol *v)
{
    return (size_t)v->iw * v->ih * v->bpp;
}

static void set_model(vpContext *vpc, int axis, double degrees)
{
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    if (axis >= 0)
        assert_int_equal(vpRotate(vpc, axis, degrees), VP_OK);
}

/* ------------------------------------------------------------------ */

/* Tiny and thin volumes, opaque and transparent. */
static void test_thin_volumes(void **state)
{
    static const int dims[][3] = {
        { 1, 1, 1 }, { 1, 9, 1 }, { 9, 1, 1 }, { 1, 1, 9 }, { 2, 2, 2 },
        { 300, 2, 2 }, { 2, 300, 2 }, { 2, 2, 300 }, { 600, 1, 3 },
        { 1, 517, 1 },
    };
    size_t d;
    (void)state;

    for (d = 0; d < sizeof(dims) / sizeof(dims[0]); d++) {
        int pass;
        for (pass = 0; pass < 2; pass++) {
            vol v;
            const int x = dims[d][0], y = dims[d][1], z = dims[d][2];
            const size_t n = (size_t)x * y * z;
            unsigned char *l, *r;
            int a;
            vol_make(&v, x, y, z, 255, pass ? 1.0f : 0.0f, 0.0);
            assert_int_equal(kept(&v), pass ? n : 0);
            vol_image(&v, 64, 64, VP_LUMINANCE);
            l = calloc(64 * 64, 1);
            r = calloc(64 * 64, 1);
            for (a = -1; a < 3; a++) {
                set_model(v.vpc, a, a == VP_Z_AXIS ? 30.0 : 90.0);
                memset(v.img, 0xA5, img_bytes(&v));
                assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
                if (!pass) {
                    assert_int_equal(count_nonzero(v.img, img_bytes(&v)), 0);
                } else {
                    /* something is seen and nothing exceeds the shade */
                    assert_true(max_byte(v.img, img_bytes(&v)) <= 200);
                    assert_true(count_nonzero(v.img, img_bytes(&v)) > 0);
                }
                assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
                assert_int_equal(count_nonzero(l, 64 * 64) > 0, pass);
                assert_int_equal(count_nonzero(r, 64 * 64) > 0, pass);
                extremes++;
            }
            /* a store/load round trip keeps the runs (splits over 255) */
            {
                char path[] = "/tmp/vp-extremes-XXXXXX";
                int fd = mkstemp(path);
                unsigned char *before = malloc(img_bytes(&v));
                assert_true(fd >= 0);
                unlink(path);
                memcpy(before, v.img, img_bytes(&v));
                assert_int_equal(vpStoreClassifiedVolume(v.vpc, fd), VP_OK);
                assert_int_equal(lseek(fd, 0, SEEK_SET), 0);
                assert_int_equal(vpLoadClassifiedVolume(v.vpc, fd), VP_OK);
                close(fd);
                assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
                assert_memory_equal(before, v.img, img_bytes(&v));
                free(before);
            }
            free(l);
            free(r);
            vol_free(&v);
        }
    }
}

/* VP_MAX_VOLUME_DIM along each axis is accepted and renders; one more is
 * refused. */
static void test_largest_dims(void **state)
{
    static const int dims[][3] = {
        { VP_MAX_VOLUME_DIM, 1, 1 }, { 1, VP_MAX_VOLUME_DIM, 1 },
        { 1, 1, VP_MAX_VOLUME_DIM }, { VP_MAX_VOLUME_DIM, 3, 2 },
    };
    size_t d;
    (void)state;

    for (d = 0; d < sizeof(dims) / sizeof(dims[0]); d++) {
        vol v;
        int a, w;
        vol_make(&v, dims[d][0], dims[d][1], dims[d][2], 255, 1.0f, 0.0);
        assert_int_equal(kept(&v), (size_t)dims[d][0] * dims[d][1] *
                                       dims[d][2]);
        vol_image(&v, 128, 128, VP_LUMINANCE);
        for (a = -1; a < 3; a++) {
            set_model(v.vpc, a, 90.0);
            assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
            assert_int_equal(vpGeti(v.vpc, VP_INTERMEDIATE_WIDTH, &w), VP_OK);
            assert_true(w >= 2 && w <= VP_MAX_VOLUME_DIM + 2);
            assert_true(max_byte(v.img, img_bytes(&v)) <= 200);
            extremes++;
        }
        assert_int_equal(vpSetVolumeSize(v.vpc, VP_MAX_VOLUME_DIM + 1, 1, 1),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpGetError(v.vpc), VPERROR_BAD_VALUE);
        /* unchanged: it still renders */
        assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
        vol_free(&v);
    }
}

/* vpRenderStereo into l and r (n bytes each) pre-filled with fl and fr */
static void stereo_into(vpContext *vpc, int mode, int reproj,
                        unsigned char *l, unsigned char *r, size_t n, int fl,
                        int fr)
{
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, reproj), VP_OK);
    memset(l, fl, n);
    memset(r, fr, n);
    assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
}

/* The stereo pair of an image shape against separate renders (angle 4,
 * the model turned 20 degrees about y so that the eyes differ): LINEAR
 * in both modes is SEPARATE's pair byte for byte, the left eye of
 * VP_STEREO_LEFT_EYE is a mono render of VIEW = Ry(+2) by every method,
 * and the nearest and sub-pixel eyes write every pixel (the same images
 * whatever the buffers held). */
static void shape_stereo(vol *v)
{
    static const int reprojs[] = { VP_REPROJECT_NEAREST, VP_REPROJECT_LINEAR,
                                   VP_REPROJECT_SUBPIXEL };
    const size_t n = img_bytes(v);
    unsigned char *sl = malloc(n), *sr = malloc(n), *l = malloc(n),
                  *r = malloc(n), *l2 = malloc(n), *r2 = malloc(n),
                  *mono = malloc(n);
    int k, m;
    assert_true(sl && sr && l && r && l2 && r2 && mono);
    set_model(v->vpc, VP_Y_AXIS, 20);
    assert_int_equal(vpSetd(v->vpc, VP_STEREO_ANGLE, 4.0), VP_OK);
    assert_int_equal(vpCurrentMatrix(v->vpc, VP_VIEW), VP_OK);
    assert_int_equal(vpIdentityMatrix(v->vpc), VP_OK);
    assert_int_equal(vpRotate(v->vpc, VP_Y_AXIS, 2.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v->vpc), VP_OK);
    memcpy(mono, v->img, n);
    assert_int_equal(vpIdentityMatrix(v->vpc), VP_OK);
    assert_int_equal(vpCurrentMatrix(v->vpc, VP_MODEL), VP_OK);
    stereo_into(v->vpc, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, sl, sr, n,
                0xA5, 0x5A);
    assert_memory_equal(sl, mono, n);
    for (m = 0; m < 2; m++) {
        const int mode = m ? VP_STEREO_MIDDLE_EYE : VP_STEREO_LEFT_EYE;
        for (k = 0; k < 3; k++) {
            stereo_into(v->vpc, mode, reprojs[k], l, r, n, 0xA5, 0x5A);
            if (reprojs[k] == VP_REPROJECT_LINEAR) {
                assert_memory_equal(l, sl, n);
                assert_memory_equal(r, sr, n);
            }
            if (mode == VP_STEREO_LEFT_EYE)
                assert_memory_equal(l, mono, n);
            stereo_into(v->vpc, mode, reprojs[k], l2, r2, n, 0x00, 0xFF);
            if (memcmp(l, l2, n) != 0 || memcmp(r, r2, n) != 0)
                fail_msg("%dx%d mode %d reproj %d: pixels not written",
                         v->iw, v->ih, mode, reprojs[k]);
        }
    }
    free(sl); free(sr); free(l); free(r); free(l2); free(r2); free(mono);
}

/* 1x1 images, very wide and very tall ones (up to the largest accepted,
 * 32767), odd sizes, every grey pixel type; the stereo pair of each
 * against separate renders (shape_stereo). */
static void test_image_shapes(void **state)
{
    static const int shapes[][2] = {
        { 1, 1 }, { 2, 1 }, { 1, 2 }, { 4096, 1 }, { 1, 4096 }, { 32767, 1 },
        { 1, 32767 }, { 3000, 7 }, { 17, 33 }, { 255, 1 }, { 1, 255 },
    };
    static const int types[] = { VP_ALPHA, VP_LUMINANCE, VP_LUMINANCEA };
    vol v;
    size_t s, t;
    (void)state;

    vol_make(&v, 16, 16, 16, 255, 1.0f, 0.0);
    for (s = 0; s < sizeof(shapes) / sizeof(shapes[0]); s++)
        for (t = 0; t < sizeof(types) / sizeof(types[0]); t++) {
            const int w = shapes[s][0], h = shapes[s][1];
            unsigned char *l, *r;
            vol_image(&v, w, h, types[t]);
            set_model(v.vpc, -1, 0);
            assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
            /* the image centre sees the middle of the opaque cube */
            {
                const unsigned char *c = v.img +
                    ((size_t)(h / 2) * w + (size_t)(w / 2)) * v.bpp;
                if (w > 2 && h > 2) {
                    if (types[t] == VP_ALPHA)
                        assert_int_equal(c[0], 255);
                    else
                        assert_in_range(c[0], 199, 200);
                }
                if (w == 1 && h == 1)
                    assert_true(c[0] > 0);
            }
            l = calloc((size_t)w * h, (size_t)v.bpp);
            r = calloc((size_t)w * h, (size_t)v.bpp);
            assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
            free(l);
            free(r);
            shape_stereo(&v);
            extremes++;
        }
    vol_free(&v);
}

/* Opacity tables all 0 and all 1, VP_MAX_RAY_OPACITY at 0 and 1. */
static void test_opacity_ends(void **state)
{
    vol v;
    unsigned char a0, a1, ah;
    (void)state;

    /* all 1: the covered pixels are exactly the shade */
    vol_make(&v, 16, 16, 16, 255, 1.0f, 0.0);
    vol_image(&v, 64, 64, VP_LUMINANCE);
    set_model(v.vpc, -1, 0);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_in_range(v.img[32 * 64 + 32], 199, 200);
    assert_true(max_byte(v.img, img_bytes(&v)) <= 200);
    extremes++;
    vol_free(&v);

    /* all 0: nothing is kept and nothing is drawn */
    vol_make(&v, 16, 16, 16, 255, 0.0f, 0.0);
    vol_image(&v, 64, 64, VP_LUMINANCEA);
    assert_int_equal(kept(&v), 0);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(count_nonzero(v.img, img_bytes(&v)), 0);
    extremes++;
    vol_free(&v);

    /* VP_MAX_RAY_OPACITY: 0 stops every ray after its first sample, 1
     * lets it run through the 32 slices of 0.25 */
    vol_make(&v, 16, 16, 32, 255, 0.25f, 0.0);
    vol_image(&v, 64, 64, VP_ALPHA);
    assert_int_equal(vpSetd(v.vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    a1 = v.img[32 * 64 + 32];
    assert_int_equal(vpSetd(v.vpc, VP_MAX_RAY_OPACITY, 0.5), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    ah = v.img[32 * 64 + 32];
    assert_int_equal(vpSetd(v.vpc, VP_MAX_RAY_OPACITY, 0.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    a0 = v.img[32 * 64 + 32];
    /* 1-(0.75)^32 > 0.9999 */
    assert_true(a1 >= 254);
    /* stops at the first sample with alpha >= 0.5: 0.25, 0.4375, 0.578 */
    assert_in_range(ah, 127, 160);
    /* one sample: 0.25 (the opacity correction is 1 along z) */
    assert_in_range(a0, 60, 70);
    {
        unsigned char *l = calloc(64 * 64, 1), *r = calloc(64 * 64, 1);
        assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
        assert_true(max_byte(l, 64 * 64) <= a1);
        free(l);
        free(r);
    }
    extremes += 3;
    vol_free(&v);
}

/* VP_MIN_VOXEL_OPACITY at -1 (keep everything), 0, 1 (keep nothing) and
 * exactly at a table value (kept only if strictly above). */
static void test_min_opacity_ends(void **state)
{
    vol v;
    const size_t n = 10 * 9 * 8;
    (void)state;

    vol_make(&v, 10, 9, 8, 255, 0.0f, -1.0);
    assert_int_equal(kept(&v), n);      /* even transparent voxels */
    vol_image(&v, 32, 32, VP_LUMINANCE);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(count_nonzero(v.img, img_bytes(&v)), 0);
    vol_free(&v);

    vol_make(&v, 10, 9, 8, 255, 1.0f, 1.0);
    assert_int_equal(kept(&v), 0);      /* nothing is above 1 */
    vol_image(&v, 32, 32, VP_LUMINANCE);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(count_nonzero(v.img, img_bytes(&v)), 0);
    vol_free(&v);

    vol_make(&v, 10, 9, 8, 255, 0.5f, 0.5);
    assert_int_equal(kept(&v), 0);      /* 0.5 is not above 0.5 */
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, 0.0), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(kept(&v), n);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY,
                            nextafter(0.5, 0.0)), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    /* compared in float, as VolPack: 0.5-ulp(double) rounds to 0.5f */
    assert_int_equal(kept(&v), 0);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, 0.4999), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(kept(&v), n);
    vol_free(&v);
    extremes += 6;
}

/* Views exactly along each axis give the expected principal axis; a cube
 * looks the same from all six sides. */
static void test_axis_views(void **state)
{
    static const struct { int axis; double deg; int expect; } views[] = {
        { -1, 0, VP_Z_AXIS }, { VP_Y_AXIS, 180, VP_Z_AXIS },
        { VP_Y_AXIS, 90, VP_X_AXIS }, { VP_Y_AXIS, -90, VP_X_AXIS },
        { VP_X_AXIS, 90, VP_Y_AXIS }, { VP_X_AXIS, -90, VP_Y_AXIS },
        { VP_Z_AXIS, 90, VP_Z_AXIS },
    };
    vol v;
    unsigned char ref[48 * 48];
    size_t i;
    (void)state;

    vol_make(&v, 12, 12, 12, 255, 0.3f, 0.0);
    vol_image(&v, 48, 48, VP_LUMINANCE);
    for (i = 0; i < sizeof(views) / sizeof(views[0]); i++) {
        int axis;
        long sum = 0, sum_ref = 0;
        size_t cov;
        int k;
        set_model(v.vpc, views[i].axis, views[i].deg);
        assert_int_equal(vpScale(v.vpc, 0.5, 0.5, 0.5), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
        assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
        assert_int_equal(axis, views[i].expect);
        if (i == 0) {
            memcpy(ref, v.img, sizeof(ref));
            assert_true(count_nonzero(ref, sizeof(ref)) > 100);
        }
        /* The same square from every side.  Voxel i sits at i/N - 1/2,
         * so seen from behind the square moves by one voxel; and cos 90
         * is 6e-17, not 0: allow one level and one row or column. */
        cov = count_nonzero(v.img, sizeof(ref));
        assert_true(cov + 48 >= count_nonzero(ref, sizeof(ref)) &&
                    cov <= count_nonzero(ref, sizeof(ref)) + 48);
        assert_true(abs((int)v.img[24 * 48 + 24] - (int)ref[24 * 48 + 24]) <=
                    1);
        for (k = 0; k < 48 * 48; k++) {
            sum += v.img[k];
            sum_ref += ref[k];
        }
        assert_true(labs(sum - sum_ref) * 20 <= sum_ref);
        extremes++;
    }
    vol_free(&v);
}

/* Exact ties between axes: X beats Y and Z, Y beats Z; the tie renders
 * close to views a hair to either side. */
static void test_between_axes(void **state)
{
    const double h = sqrt(0.5), t = 1.0 / sqrt(3.0);
    vpMatrix4 m;
    vol v;
    int axis;
    unsigned char tie[48 * 48];
    (void)state;

    vol_make(&v, 12, 12, 12, 255, 0.3f, 0.0);
    vol_image(&v, 48, 48, VP_LUMINANCE);
    assert_int_equal(vpCurrentMatrix(v.vpc, VP_MODEL), VP_OK);

    /* x and z tie: a rotation about y by exactly 45 degrees */
    vpIdentity4(m);
    m[0][0] = h;  m[0][2] = -h;
    m[2][0] = h;  m[2][2] = h;
    assert_int_equal(vpSetMatrix(v.vpc, m), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
    assert_int_equal(axis, VP_X_AXIS);
    memcpy(tie, v.img, sizeof(tie));
    {
        /* a hair toward z: the other axis, nearly the same picture */
        int k;
        double sum = 0;
        assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, -1e-9), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
        assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
        for (k = 0; k < 48 * 48; k++)
            sum += abs((int)tie[k] - (int)v.img[k]);
        print_message("# 45-degree tie: axis %d a hair off, mean |diff| "
                      "%.3f\n", axis, sum / (48 * 48));
        assert_true(sum / (48 * 48) < 3.0);
    }
    /* y and z tie: about x by 45 degrees */
    vpIdentity4(m);
    m[1][1] = h;  m[1][2] = h;
    m[2][1] = -h; m[2][2] = h;
    assert_int_equal(vpSetMatrix(v.vpc, m), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
    assert_int_equal(axis, VP_Y_AXIS);
    /* x and y tie about z (the view is still along z) */
    vpIdentity4(m);
    m[0][0] = h;  m[0][1] = h;
    m[1][0] = -h; m[1][1] = h;
    assert_int_equal(vpSetMatrix(v.vpc, m), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
    assert_int_equal(axis, VP_Z_AXIS);
    /* all three tie: the viewing direction is the cube diagonal.  The
     * rows of an orthonormal matrix with third row (t, t, t). */
    vpIdentity4(m);
    m[0][0] = h;  m[0][1] = -h; m[0][2] = 0;
    m[1][0] = 1 / sqrt(6.0); m[1][1] = 1 / sqrt(6.0);
    m[1][2] = -2 / sqrt(6.0);
    m[2][0] = t;  m[2][1] = t;  m[2][2] = t;
    assert_int_equal(vpSetMatrix(v.vpc, m), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &axis), VP_OK);
    assert_int_equal(axis, VP_X_AXIS);
    assert_true(count_nonzero(v.img, img_bytes(&v)) > 100);
    {
        unsigned char *l = calloc(48 * 48, 1), *r = calloc(48 * 48, 1);
        assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
        free(l);
        free(r);
    }
    extremes += 5;
    vol_free(&v);
}

/* Scales of 1e-6 and 1e6. */
static void test_scales(void **state)
{
    vol v;
    vpResult r;
    (void)state;

    vol_make(&v, 16, 16, 16, 255, 1.0f, 0.0);
    vol_image(&v, 32, 32, VP_LUMINANCE);

    /* 1e-6: the cube is far below a pixel.  Its projected area is below
     * VP_EPS (SINGULAR), or it renders to (almost) nothing. */
    set_model(v.vpc, VP_Y_AXIS, 20);
    assert_int_equal(vpScale(v.vpc, 1e-6, 1e-6, 1e-6), VP_OK);
    r = vpRenderClassifiedVolume(v.vpc);
    assert_true(r == VPERROR_SINGULAR || r == VP_OK);
    if (r == VP_OK)
        assert_true(count_nonzero(v.img, img_bytes(&v)) <= 4);
    (void)vpGetError(v.vpc);
    /* flattened along one axis only: still a valid view */
    set_model(v.vpc, VP_Y_AXIS, 20);
    assert_int_equal(vpScale(v.vpc, 1.0, 1.0, 1e-6), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);

    /* 1e6: the image is deep inside the opaque cube: uniform */
    set_model(v.vpc, VP_Y_AXIS, 20);
    assert_int_equal(vpScale(v.vpc, 1e6, 1e6, 1e6), VP_OK);
    memset(v.img, 0, img_bytes(&v));
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    {
        size_t k;
        for (k = 0; k < img_bytes(&v); k++)
            assert_in_range(v.img[k], 199, 200);
    }
    {
        unsigned char *l = calloc(32 * 32, 1), *rr = calloc(32 * 32, 1);
        size_t k;
        assert_int_equal(vpRenderStereo(v.vpc, l, rr), VP_OK);
        for (k = 0; k < 32 * 32; k++) {
            assert_in_range(l[k], 199, 200);
            assert_in_range(rr[k], 199, 200);
        }
        free(l);
        free(rr);
    }
    /* nearly degenerate (x and y almost parallel) with a 32767-pixel
     * row: one output pixel steps over ~1e5 intermediate pixels, and the
     * warp's fixed-point positions must not overflow */
    {
        static const double eps[] = { 1e-3, 1e-5, 1e-7 };
        unsigned char *wide = calloc(32767 * 2, 1);
        size_t k;
        for (k = 0; k < 3; k++) {
            vpMatrix4 m;
            vpIdentity4(m);
            m[0][1] = 1.0;
            m[1][0] = 1.0;
            m[1][1] = 1.0 + eps[k];
            assert_int_equal(vpCurrentMatrix(v.vpc, VP_MODEL), VP_OK);
            assert_int_equal(vpSetMatrix(v.vpc, m), VP_OK);
            assert_int_equal(vpSetImage(v.vpc, wide, 32767, 2, 32767,
                                        VP_LUMINANCE), VP_OK);
            r = vpRenderClassifiedVolume(v.vpc);
            assert_true(r == VP_OK || r == VPERROR_SINGULAR);
            assert_int_equal(vpSetImage(v.vpc, wide, 2, 32767, 2,
                                        VP_LUMINANCE), VP_OK);
            r = vpRenderClassifiedVolume(v.vpc);
            assert_true(r == VP_OK || r == VPERROR_SINGULAR);
            (void)vpGetError(v.vpc);
            extremes++;
        }
        free(wide);
        assert_int_equal(vpSetImage(v.vpc, v.img, 32, 32, 32, VP_LUMINANCE),
                         VP_OK);
    }
    /* 1e6 on one axis: a thin slab seen edge-on stretched across */
    set_model(v.vpc, -1, 0);
    assert_int_equal(vpScale(v.vpc, 1e6, 1.0, 1.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    extremes += 4;
    vol_free(&v);
}

static int max_diff(const unsigned char *a, const unsigned char *b, size_t n)
{
    size_t i;
    int m = 0;
    for (i = 0; i < n; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > m)
            m = d;
    }
    return m;
}

/* Stereo angles 0, 1e-6, VP_STEREO_ANGLE_MAX and just past it. */
static void test_stereo_angles(void **state)
{
    static const int modes[] = { VP_STEREO_SEPARATE, VP_STEREO_LEFT_EYE,
                                 VP_STEREO_MIDDLE_EYE };
    vol v;
    unsigned char mono[48 * 48], l[48 * 48], r[48 * 48], eye[48 * 48];
    size_t m;
    double a;
    int q;
    (void)state;

    vol_make(&v, 14, 12, 10, 255, 0.2f, 0.0);
    for (q = 0; q < 14 * 12 * 10; q++)
        v.vox[q].density = (uint8_t)(q * 7);
    for (q = 0; q < 256; q++)
        v.opac[q] = q / 255.0f;
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    vol_image(&v, 48, 48, VP_LUMINANCE);
    set_model(v.vpc, VP_Y_AXIS, 20);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    memcpy(mono, v.img, sizeof(mono));
    assert_int_equal(vpGetd(v.vpc, VP_STEREO_MAX_ANGLE, &a), VP_OK);
    assert_true(a == VP_STEREO_ANGLE_MAX);

    for (m = 0; m < sizeof(modes) / sizeof(modes[0]); m++) {
        assert_int_equal(vpSeti(v.vpc, VP_STEREO_MODE, modes[m]), VP_OK);
        /* 0: both eyes are the mono view, exactly */
        assert_int_equal(vpSetd(v.vpc, VP_STEREO_ANGLE, 0.0), VP_OK);
        assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
        assert_memory_equal(l, mono, sizeof(mono));
        assert_memory_equal(r, mono, sizeof(mono));
        /* 1e-6 degrees: indistinguishable from mono */
        assert_int_equal(vpSetd(v.vpc, VP_STEREO_ANGLE, 1e-6), VP_OK);
        assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
        assert_true(max_diff(l, mono, sizeof(mono)) <= 1);
        assert_true(max_diff(r, mono, sizeof(mono)) <= 1);
        /* the maximum: accepted, the eyes differ */
        assert_int_equal(vpSetd(v.vpc, VP_STEREO_ANGLE, VP_STEREO_ANGLE_MAX),
                         VP_OK);
        assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
        assert_true(max_diff(l, r, sizeof(l)) > 0);
        if (modes[m] == VP_STEREO_SEPARATE) {
            /* exactly a mono render of VIEW' = Ry(+a/2) VIEW */
            assert_int_equal(vpCurrentMatrix(v.vpc, VP_VIEW), VP_OK);
            assert_int_equal(vpSeti(v.vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT),
                             VP_OK);
            assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS,
                                      VP_STEREO_ANGLE_MAX / 2), VP_OK);
            assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
            memcpy(eye, v.img, sizeof(eye));
            assert_memory_equal(eye, l, sizeof(eye));
            assert_int_equal(vpIdentityMatrix(v.vpc), VP_OK);
            assert_int_equal(vpSeti(v.vpc, VP_CONCAT_MODE, VP_CONCAT_RIGHT),
                             VP_OK);
            assert_int_equal(vpCurrentMatrix(v.vpc, VP_MODEL), VP_OK);
        }
        {
            int pol;
            assert_int_equal(vpGeti(v.vpc, VP_STEREO_AXIS_POLICY, &pol),
                             VP_OK);
            assert_true(pol == VP_STEREO_SHARED_AXIS ||
                        pol == VP_STEREO_FELL_BACK);
        }
        /* one past: refused, the angle stays */
        assert_int_equal(vpSetd(v.vpc, VP_STEREO_ANGLE,
                                nextafter(VP_STEREO_ANGLE_MAX, 1e9)),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpGetError(v.vpc), VPERROR_BAD_VALUE);
        assert_int_equal(vpGetd(v.vpc, VP_STEREO_ANGLE, &a), VP_OK);
        assert_true(a == VP_STEREO_ANGLE_MAX);
        assert_int_equal(vpSetd(v.vpc, VP_STEREO_ANGLE,
                                VP_STEREO_ANGLE_MAX + 1.0),
                         VPERROR_BAD_VALUE);
        (void)vpGetError(v.vpc);
        extremes += 4;
    }
    /* the maximum angle right at a 45-degree view: the eyes fall on
     * different axes and the pair falls back to two exact renders */
    set_model(v.vpc, VP_Y_AXIS, 45);
    assert_int_equal(vpSeti(v.vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE),
                     VP_OK);
    assert_int_equal(vpRenderStereo(v.vpc, l, r), VP_OK);
    assert_int_equal(vpGeti(v.vpc, VP_STEREO_AXIS_POLICY, &q), VP_OK);
    assert_int_equal(q, VP_STEREO_FELL_BACK);
    /* and the images are SEPARATE's, in every mode and re-projection */
    {
        static const int reprojs[] = { VP_REPROJECT_NEAREST,
                                       VP_REPROJECT_LINEAR,
                                       VP_REPROJECT_SUBPIXEL };
        static unsigned char sl[48 * 48], sr[48 * 48];
        size_t k;
        stereo_into(v.vpc, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, sl, sr,
                    sizeof(sl), 0xA5, 0x5A);
        assert_true(count_nonzero(sl, sizeof(sl)) > 100);
        for (m = 1; m < 3; m++)
            for (k = 0; k < 3; k++) {
                stereo_into(v.vpc, modes[m], reprojs[k], l, r, sizeof(l),
                            0x00, 0xFF);
                assert_int_equal(vpGeti(v.vpc, VP_STEREO_AXIS_POLICY, &q),
                                 VP_OK);
                assert_int_equal(q, VP_STEREO_FELL_BACK);
                assert_memory_equal(l, sl, sizeof(l));
                assert_memory_equal(r, sr, sizeof(r));
            }
    }
    extremes++;
    vol_free(&v);
}

static int group_teardown(void **state)
{
    (void)state;
    print_message("# extremes: %d asserted configurations\n", extremes);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_thin_volumes),
        cmocka_unit_test(test_largest_dims),
        cmocka_unit_test(test_image_shapes),
        cmocka_unit_test(test_opacity_ends),
        cmocka_unit_test(test_min_opacity_ends),
        cmocka_unit_test(test_axis_views),
        cmocka_unit_test(test_between_axes),
        cmocka_unit_test(test_scales),
        cmocka_unit_test(test_stereo_angles),
    };
    return cmocka_run_group_tests(tests, NULL, group_teardown);
}
