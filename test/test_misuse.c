/*
 * test_misuse.c: the misuse matrix.  Every public function is
 * called with a NULL context, NULL buffers, zero, negative and huge sizes
 * (products that overflow int and size_t among them), out-of-range fields,
 * unknown options, wrong table sizes, NaN and infinity in every double
 * argument, table and matrix, singular matrices, and in the wrong order.
 *
 * Each case must return the documented code (doc/vp*.3), record it in the
 * context (vpGetError) unless the page says it is only returned, and leave
 * the context usable: after every case a correct render must still give,
 * byte for byte, the image rendered before any misuse.
 *
 * Tables handed to the library sit at the end of a page followed by an
 * inaccessible page, so a read or write past a table's end faults even
 * without a sanitizer.
 *
 * Every case expects the one documented code: VPERROR_NOT_IMPLEMENTED
 * (1014) is never accepted, as the library implements every call.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "volpack.h"

/* ------------------------------------------------------------------ */
/* Guarded memory: [p, p+n) ends where an inaccessible page begins.     */
/* ------------------------------------------------------------------ */

static size_t page_size(void)
{
    long p = sysconf(_SC_PAGESIZE);
    return p > 0 ? (size_t)p : 4096;
}

static void *guarded_alloc(size_t n)
{
    size_t ps = page_size();
    size_t data = (n + ps - 1) / ps * ps;
    unsigned char *base;

    if (data == 0)
        data = ps;
    base = mmap(NULL, data + ps, PROT_READ | PROT_WRITE,
                MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    assert_true(base != MAP_FAILED);
    assert_int_equal(mprotect(base + data, ps, PROT_NONE), 0);
    return base + data - n;
}

static void guarded_free(void *p, size_t n)
{
    size_t ps = page_size();
    size_t data = (n + ps - 1) / ps * ps;
    if (p == NULL)
        return;
    if (data == 0)
        data = ps;
    munmap((unsigned char *)p + n - data, data + ps);
}

/* ------------------------------------------------------------------ */
/* The scene: a 12x10x8 blob, brainsmall's voxel layout.                */
/* ------------------------------------------------------------------ */

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
} voxel;

#define XL 12
#define YL 10
#define ZL 8
#define NV (XL * YL * ZL)
#define IW 32
#define IH 32
#define NSHADE (VP_NORM_MAX + 1)

typedef struct {
    vpContext *vpc;
    voxel *vox;                 /* guarded */
    unsigned char *scalars;     /* guarded */
    float *dramp, *gramp;       /* guarded classifier tables */
    float *shade;               /* guarded colour table */
    unsigned char img[IW * IH], ref[IW * IH];
    unsigned char left[IW * IH], right[IW * IH];
    unsigned char refl[IW * IH], refr[IW * IH];
    int cases, failures;
} scene;

static int total_cases;

static void fill_scalars(unsigned char *s)
{
    int x, y, z;
    for (z = 0; z < ZL; z++)
        for (y = 0; y < YL; y++)
            for (x = 0; x < XL; x++) {
                double fx = (x - XL / 2.0) / 4.0, fy = (y - YL / 2.0) / 3.5;
                double fz = (z - ZL / 2.0) / 3.0;
                double r2 = fx * fx + fy * fy + fz * fz;
                double v = 250.0 * exp(-r2) + 20.0 * sin(x + 2.0 * y);
                s[(z * YL + y) * XL + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
}

static void fill_ramps(scene *s)
{
    int dx[] = { 0, 60, 160, 255 };
    float dy[] = { 0.0f, 0.0f, 0.9f, 1.0f };
    int gx[] = { 0, 10, VP_GRAD_MAX };
    float gy[] = { 0.3f, 1.0f, 1.0f };
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(s->gramp, sizeof(float), 3, gx, gy), VP_OK);
}

/* The build steps, in the documented order. */
static vpResult step_layout(vpContext *vpc)
{
    vpResult r;
    if ((r = vpSetVolumeSize(vpc, XL, YL, ZL)) != VP_OK ||
        (r = vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2)) != VP_OK ||
        (r = vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX)) != VP_OK ||
        (r = vpSetVoxelField(vpc, 1, 1, 2, 255)) != VP_OK ||
        (r = vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX)) != VP_OK)
        return r;
    return VP_OK;
}

static vpResult step_voxels(vpContext *vpc, scene *s)
{
    vpResult r;
    if ((r = vpSetRawVoxels(vpc, s->vox, NV * sizeof(voxel), sizeof(voxel),
                            XL * sizeof(voxel), XL * YL * sizeof(voxel))) !=
        VP_OK)
        return r;
    return vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0);
}

static vpResult step_tables(vpContext *vpc, scene *s)
{
    vpResult r;
    if ((r = vpSetClassifierTable(vpc, 0, 1, s->dramp, 256 * sizeof(float))) !=
        VP_OK)
        return r;
    if ((r = vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                  (VP_GRAD_MAX + 1) * sizeof(float))) != VP_OK)
        return r;
    return vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05);
}

static vpResult step_shader(vpContext *vpc, scene *s)
{
    vpResult r;
    if ((r = vpSetLookupShader(vpc, 1, 1, 0, s->shade, NSHADE * sizeof(float),
                               0, NULL, 0)) != VP_OK ||
        (r = vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                           0.18, 0.18, 0.18)) != VP_OK ||
        (r = vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                           0.4, 0.4, 0.4)) != VP_OK ||
        (r = vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0)) !=
            VP_OK)
        return r;
    return VP_OK;
}

static vpResult step_view(vpContext *vpc)
{
    vpResult r;
    if ((r = vpCurrentMatrix(vpc, VP_MODEL)) != VP_OK ||
        (r = vpIdentityMatrix(vpc)) != VP_OK ||
        (r = vpRotate(vpc, VP_Y_AXIS, 25.0)) != VP_OK ||
        (r = vpRotate(vpc, VP_X_AXIS, 15.0)) != VP_OK)
        return r;
    return VP_OK;
}

static vpResult step_image(vpContext *vpc, scene *s)
{
    return vpSetImage(vpc, s->img, IW, IH, IW, VP_LUMINANCE);
}

static vpResult build_all(vpContext *vpc, scene *s)
{
    vpResult r;
    if ((r = step_layout(vpc)) != VP_OK || (r = step_voxels(vpc, s)) != VP_OK ||
        (r = step_tables(vpc, s)) != VP_OK ||
        (r = vpClassifyVolume(vpc)) != VP_OK ||
        (r = step_shader(vpc, s)) != VP_OK || (r = step_view(vpc)) != VP_OK ||
        (r = vpShadeTable(vpc)) != VP_OK || (r = step_image(vpc, s)) != VP_OK)
        return r;
    return VP_OK;
}

static int nonzero(const unsigned char *p, size_t n)
{
    size_t i, c = 0;
    for (i = 0; i < n; i++)
        c += p[i] != 0;
    return (int)c;
}

static int setup(void **state)
{
    scene *s = calloc(1, sizeof(*s));
    assert_non_null(s);
    s->vox = guarded_alloc(NV * sizeof(voxel));
    s->scalars = guarded_alloc(NV);
    s->dramp = guarded_alloc(256 * sizeof(float));
    s->gramp = guarded_alloc((VP_GRAD_MAX + 1) * sizeof(float));
    s->shade = guarded_alloc(NSHADE * sizeof(float));
    memset(s->vox, 0, NV * sizeof(voxel));
    fill_scalars(s->scalars);
    fill_ramps(s);
    s->vpc = vpCreateContext();
    assert_non_null(s->vpc);
    assert_int_equal(build_all(s->vpc, s), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
    memcpy(s->ref, s->img, sizeof(s->ref));
    /* a vacuous image would make every comparison pass */
    assert_true(nonzero(s->ref, sizeof(s->ref)) > 50);
    assert_int_equal(vpRenderStereo(s->vpc, s->refl, s->refr), VP_OK);
    assert_true(nonzero(s->refl, sizeof(s->refl)) > 50);
    assert_int_equal(vpGetError(s->vpc), VP_OK);
    *state = s;
    return 0;
}

static int teardown(void **state)
{
    scene *s = *state;
    vpDestroyContext(s->vpc);
    guarded_free(s->vox, NV * sizeof(voxel));
    guarded_free(s->scalars, NV);
    guarded_free(s->dramp, 256 * sizeof(float));
    guarded_free(s->gramp, (VP_GRAD_MAX + 1) * sizeof(float));
    guarded_free(s->shade, NSHADE * sizeof(float));
    total_cases += s->cases;
    free(s);
    return 0;
}

/* ------------------------------------------------------------------ */
/* The checks.                                                          */
/* ------------------------------------------------------------------ */

#define REC     1u      /* the code must be recorded in the context */
#define NOREC   2u      /* the code must not be recorded */
#define NOCTX   4u      /* no context involved */
#define ANYERR  16u     /* any VolPack error code (1000..1014) will do */
#define NOUSE   32u     /* the context is in a test state: no render check */

static int is_error(vpResult r)
{
    return r >= VPERROR_FIRST && r <= VPERROR_NOT_IMPLEMENTED;
}

/* The context still renders the reference image. */
static void check_usable(scene *s, const char *what)
{
    vpResult r;
    memset(s->img, 0x5A, sizeof(s->img));
    r = vpRenderClassifiedVolume(s->vpc);
    if (r != VP_OK || memcmp(s->img, s->ref, sizeof(s->ref)) != 0) {
        print_error("after %s: render gives %u and %s image\n", what, r,
                    r == VP_OK ? "a different" : "no");
        s->failures++;
    }
    r = vpGetError(s->vpc);
    if (r != VP_OK) {
        print_error("after %s: the render recorded %u\n", what, r);
        s->failures++;
    }
}

static void check_stereo(scene *s, const char *what)
{
    vpResult r = vpRenderStereo(s->vpc, s->left, s->right);
    if (r != VP_OK || memcmp(s->left, s->refl, sizeof(s->refl)) != 0 ||
        memcmp(s->right, s->refr, sizeof(s->refr)) != 0) {
        print_error("after %s: stereo render gives %u and other images\n",
                    what, r);
        s->failures++;
    }
    (void)vpGetError(s->vpc);
}

static void expect_(scene *s, const char *what, vpResult got, vpResult want,
                    unsigned flags)
{
    int ok;
    s->cases++;
    if (flags & ANYERR)
        ok = is_error(got);
    else
        ok = got == want;
    if (!ok) {
        print_error("%s: returned %u, expected %u\n", what, got, want);
        s->failures++;
    }
    if (s->vpc != NULL && !(flags & NOCTX)) {
        vpResult e = vpGetError(s->vpc);
        vpResult e2 = vpGetError(s->vpc);
        if ((flags & NOREC) ? e != VP_OK : (got != VP_OK && e != got)) {
            print_error("%s: vpGetError gives %u after %u (%s)\n", what, e,
                        got, (flags & NOREC) ? "must not be recorded"
                                             : "must be recorded");
            s->failures++;
        }
        if (e2 != VP_OK) {
            print_error("%s: vpGetError did not clear the error\n", what);
            s->failures++;
        }
        /* a call that succeeded may have changed the context on purpose */
        if (!(flags & NOUSE) && got != VP_OK)
            check_usable(s, what);
    }
}

#define EXPECT(call, want)       expect_(s, #call, (call), (want), REC)
#define EXPECT_NOREC(call, want) expect_(s, #call, (call), (want), NOREC)
#define EXPECT_NOCTX(call, want) expect_(s, #call, (call), (want), NOCTX)
#define EXPECT_ANY(call)         expect_(s, #call, (call), 0, REC | ANYERR)
#define EXPECT_ANY_NOCTX(call)   expect_(s, #call, (call), 0, NOCTX | ANYERR)
#define EXPECT_OK(call)          expect_(s, #call, (call), VP_OK, REC)

static void finish(scene *s, const char *group)
{
    check_stereo(s, group);
    print_message("# %s: %d cases\n", group, s->cases);
    assert_int_equal(s->failures, 0);
}

/* ------------------------------------------------------------------ */
/* NULL context.                                                        */
/* ------------------------------------------------------------------ */

static void test_null_context(void **state)
{
    scene *s = *state;
    vpContext *keep = s->vpc;
    vpMatrix4 m;
    vpVector3 v3 = { 0, 0, 1 }, up = { 0, 1, 0 }, prp = { 0, 0, 1 };
    int i;
    double d;
    void *p;
    float f[16];
    unsigned char b[16];

    /* vpDestroyContext(NULL) is a no-op */
    vpDestroyContext(NULL);
    vpIdentity4(m);
    s->vpc = NULL;      /* expect_ must not touch a context */
#define N(call) expect_(s, #call, (call), VPERROR_BAD_VALUE, NOCTX)
    N(vpSetVolumeSize(NULL, 4, 4, 4));
    N(vpSetVoxelSize(NULL, 4, 3, 2, 2));
    N(vpSetVoxelField(NULL, 0, 2, 0, 10));
    N(vpSetRawVoxels(NULL, b, 16, 1, 1, 1));
    N(vpSetClassifierTable(NULL, 0, 0, f, 16));
    N(vpClassifyScalars(NULL, b, 16, 0, 1, 2));
    N(vpClassifyVolume(NULL));
    N(vpClassifyScanline(NULL, b));
    N(vpDestroyClassifiedVolume(NULL));
    N(vpMinMaxOctreeThreshold(NULL, 0, 1));
    N(vpCreateMinMaxOctree(NULL, 0, 4));
    N(vpDestroyMinMaxOctree(NULL));
    N(vpOctreeMask(NULL, b, 16, 1));
    N(vpSetLookupShader(NULL, 1, 1, 0, f, 16, 0, NULL, 0));
    N(vpSetShadowLookupShader(NULL, 1, 1, 0, f, 16, 0, NULL, 0, f, 16));
    N(vpSetMaterial(NULL, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, 1, 1, 1));
    N(vpGetMaterial(NULL, VP_MATERIAL0, VP_AMBIENT, VP_EXTERIOR, &d, &d, &d));
    N(vpSetLight(NULL, VP_LIGHT0, VP_COLOR, 1, 1, 1));
    N(vpGetLight(NULL, VP_LIGHT0, VP_COLOR, &d, &d, &d));
    N(vpSetDepthCueing(NULL, 1, 1));
    N(vpScanlineNormals(NULL, 4, b, NULL, NULL, NULL, NULL, b, 0, 1, 2));
    N(vpVolumeNormals(NULL, b, 16, 0, 1, 2));
    N(vpShadeTable(NULL));
    N(vpCurrentMatrix(NULL, VP_MODEL));
    N(vpIdentityMatrix(NULL));
    N(vpSetMatrix(NULL, m));
    N(vpGetMatrix(NULL, VP_MODEL, m));
    N(vpMultMatrix(NULL, m));
    N(vpTranslate(NULL, 1, 2, 3));
    N(vpRotate(NULL, VP_X_AXIS, 10));
    N(vpScale(NULL, 1, 2, 3));
    N(vpWindow(NULL, VP_PARALLEL, -1, 1, -1, 1, -1, 1));
    N(vpWindowPHIGS(NULL, v3, v3, up, prp, -1, 1, -1, 1, 1, -1,
                    VP_PARALLEL));
    N(vpSetImage(NULL, b, 4, 4, 4, VP_LUMINANCE));
    N(vpGetImage(NULL, b, 4, 4, 4, VP_LUMINANCE, VP_IMAGE_BUFFER));
    N(vpEnable(NULL, VP_LIGHT0, 1));
    N(vpSeti(NULL, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    N(vpSetd(NULL, VP_MAX_RAY_OPACITY, 0.5));
    N(vpSetCallback(NULL, VP_STATUS_FUNC, NULL));
    N(vpSetClientData(NULL, NULL));
    N(vpGeti(NULL, VP_XLEN, &i));
    N(vpGetd(NULL, VP_MAX_RAY_OPACITY, &d));
    N(vpGetp(NULL, VP_IMAGE, &p));
    N(vpGetTimer(NULL, VPTIMER_RENDER, &i));
    N(vpClearTimer(NULL, VPTIMER_RENDER));
    N(vpRenderClassifiedVolume(NULL));
    N(vpRenderRawVolume(NULL));
    N(vpBruteForceRender(NULL));
    N(vpRenderStereo(NULL, b, b + 8));
    N(vpLoadRawVolume(NULL, 0));
    N(vpStoreRawVolume(NULL, 1));
    N(vpLoadClassifiedVolume(NULL, 0));
    N(vpStoreClassifiedVolume(NULL, 1));
    N(vpLoadMinMaxOctree(NULL, 0));
    N(vpStoreMinMaxOctree(NULL, 1));
    N(vpLoadContext(NULL, 0));
    N(vpStoreContext(NULL, 1));
    N(vpExtract(NULL, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0, 0, b, 1, 1, 1, 1));
    N(vpTranspose(NULL, VP_X_AXIS));
    N(vpSetFilter(NULL, 2, 2, f));
    {
        int dims[2] = { 4, 4 }, strides[2] = { 1, 4 };
        N(vpResample(NULL, 2, dims, dims, strides, strides, VP_UCHAR, b,
                        b));
    }
    N(vpGetError(NULL));
    N(vpSetDebug(NULL, VPDEBUG_VIEW, 1));
    N(vpTracePixel(NULL, 1, 1));
#undef N
    s->vpc = keep;
    /* the void helpers accept NULL */
    vpIdentity3(NULL);
    vpIdentity4(NULL);
    vpMatrixVectorMult4(NULL, m, NULL);
    vpMatrixMult4(NULL, m, m);
    vpMatrixMult4(m, NULL, m);
    vpCrossProduct(NULL, v3, up);
    vpCrossProduct(v3, NULL, up);
    check_usable(s, "the NULL-context calls");
    finish(s, "NULL context");
}

/* ------------------------------------------------------------------ */
/* NULL buffers and pointers in a valid context.                        */
/* ------------------------------------------------------------------ */

static void test_null_buffers(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    vpVector3 v3 = { 0, 0, 1 }, up = { 0, 1, 0 }, prp = { 0, 0, 1 };
    double d, w[16];
    int ramp_x[2] = { 0, 3 }, dims[2] = { 4, 4 }, strides[2] = { 1, 4 };
    float ramp_y[2] = { 0, 1 };
    unsigned char b[64];

    EXPECT(vpGeti(vpc, VP_XLEN, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpGetd(vpc, VP_MAX_RAY_OPACITY, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpGetp(vpc, VP_IMAGE, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpGetTimer(vpc, VPTIMER_RENDER, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpGetMatrix(vpc, VP_MODEL, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpSetMatrix(vpc, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpMultMatrix(vpc, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpGetLight(vpc, VP_LIGHT0, VP_COLOR, NULL, &d, &d),
           VPERROR_BAD_VALUE);
    EXPECT(vpGetLight(vpc, VP_LIGHT0, VP_DIRECTION, &d, NULL, &d),
           VPERROR_BAD_VALUE);
    EXPECT(vpGetLight(vpc, VP_LIGHT0, VP_DIRECTION, &d, &d, NULL),
           VPERROR_BAD_VALUE);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_EXTERIOR, NULL, &d,
                         &d), VPERROR_BAD_VALUE);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_EXTERIOR, &d, NULL,
                         &d), VPERROR_BAD_VALUE);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_INTERIOR, NULL,
                         &d, &d), VPERROR_BAD_VALUE);
    /* shininess needs only r */
    EXPECT_OK(vpGetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_INTERIOR, &d,
                            NULL, NULL));
    EXPECT(vpWindowPHIGS(vpc, NULL, v3, up, prp, -1, 1, -1, 1, 1, -1,
                         VP_PARALLEL), VPERROR_BAD_VALUE);
    EXPECT(vpWindowPHIGS(vpc, v3, NULL, up, prp, -1, 1, -1, 1, 1, -1,
                         VP_PARALLEL), VPERROR_BAD_VALUE);
    EXPECT(vpWindowPHIGS(vpc, v3, v3, NULL, prp, -1, 1, -1, 1, 1, -1,
                         VP_PARALLEL), VPERROR_BAD_VALUE);
    EXPECT(vpWindowPHIGS(vpc, v3, v3, up, NULL, -1, 1, -1, 1, 1, -1,
                         VP_PARALLEL), VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 1, 0, NULL, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 2, 0, s->shade, NSHADE * 4, 1, NULL,
                             256 * 8), VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScalars(vpc, NULL, NV, 1, 2, 0), VPERROR_BAD_SIZE);
    EXPECT(vpVolumeNormals(vpc, NULL, NV, 1, 2, 0), VPERROR_BAD_VALUE);
    EXPECT(vpScanlineNormals(vpc, XL, NULL, NULL, NULL, NULL, NULL, b, 1, 2,
                             0), VPERROR_BAD_VALUE);
    EXPECT(vpScanlineNormals(vpc, XL, b, NULL, NULL, NULL, NULL, NULL, 1, 2,
                             0), VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScanline(vpc, NULL), VPERROR_BAD_VALUE);
    EXPECT(vpRenderStereo(vpc, NULL, s->right), VPERROR_BAD_IMAGE);
    EXPECT(vpRenderStereo(vpc, s->left, NULL), VPERROR_BAD_IMAGE);
    EXPECT(vpRenderStereo(vpc, s->left, s->left), VPERROR_BAD_IMAGE);
    EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, NULL, 8, 1,
                        2, 4), VPERROR_BAD_SIZE);
    EXPECT(vpExtract(vpc, VP_CLASSIFIED_VOLUME, 0, 0, 0, 1, 1, 1, 1, NULL,
                        8, 1, 2, 4), VPERROR_BAD_SIZE);
    EXPECT(vpOctreeMask(vpc, NULL, NV, 2), VPERROR_BAD_SIZE);
    /* undocumented NULLs: any error, no crash */
    /* a NULL filter table removes the filter: vpResample then has none */
    EXPECT_OK(vpSetFilter(vpc, 2, 2, NULL));
    EXPECT(vpResample(vpc, 2, dims, dims, strides, strides, VP_UCHAR, b,
                         b), VPERROR_BAD_SIZE);
    EXPECT_ANY(vpResample(vpc, 2, NULL, dims, strides, strides, VP_UCHAR, b,
                          b));
    EXPECT_ANY(vpResample(vpc, 2, dims, dims, strides, strides, VP_UCHAR,
                          NULL, b));
    EXPECT_ANY(vpGetImage(vpc, NULL, IW, IH, IW, VP_LUMINANCE,
                          VP_IMAGE_BUFFER));
    /* no context: only returned */
    EXPECT_NOCTX(vpRamp(NULL, 4, 2, ramp_x, ramp_y), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpRamp((float *)w, 4, 2, NULL, ramp_y), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpRamp((float *)w, 4, 2, ramp_x, NULL), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormal(100, NULL, &d, &d), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormal(100, &d, NULL, &d), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormal(100, &d, &d, NULL), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormalize3(NULL), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpSolveSystem4(NULL, NULL, 0), VPERROR_BAD_VALUE);
    {
        vpMatrix4 a;
        double *rows[2] = { w, NULL };
        vpIdentity4(a);
        EXPECT_NOCTX(vpSolveSystem4(a, NULL, 1), VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpSolveSystem4(a, rows, 2), VPERROR_BAD_VALUE);
    }
    EXPECT_ANY_NOCTX(vpBoxFilter(2, 2, NULL, 16));
    EXPECT_ANY_NOCTX(vpLinearFilter(2, 2, NULL, 16));
    EXPECT_ANY_NOCTX(vpBicubicFilter(1.0 / 3, 1.0 / 3, 4, 2, NULL, 32));
    EXPECT_ANY_NOCTX(vpGaussianFilter(0.4, 2, 2, NULL, 16));
    EXPECT_ANY_NOCTX(vpResample2D(NULL, 4, 4, b, 2, 2, VP_UCHAR,
                                  VP_BOX_FILTER));
    EXPECT_ANY_NOCTX(vpResample2D(b, 4, 4, NULL, 2, 2, VP_UCHAR,
                                  VP_BOX_FILTER));
    EXPECT_ANY_NOCTX(vpResample3D(NULL, 2, 2, 2, b, 2, 2, 2, VP_UCHAR,
                                  VP_LINEAR_FILTER));
    EXPECT_ANY_NOCTX(vpResample3D(b, 2, 2, 2, NULL, 2, 2, 2, VP_UCHAR,
                                  VP_LINEAR_FILTER));
    /* a NULL image is accepted by vpSetImage and refused by the render */
    EXPECT_OK(vpSetImage(vpc, NULL, IW, IH, IW, VP_LUMINANCE));
    expect_(s, "render with a NULL image",
            vpRenderClassifiedVolume(vpc), VPERROR_BAD_IMAGE, REC | NOUSE);
    (void)vpGetError(vpc);
    assert_int_equal(step_image(vpc, s), VP_OK);
    check_usable(s, "the NULL image");
    /* the string of an unknown code is NULL, of a known one is not */
    assert_null(vpGetErrorString(999));
    assert_null(vpGetErrorString(VPERROR_NOT_IMPLEMENTED + 1));
    assert_null(vpGetErrorString(UINT_MAX));
    assert_non_null(vpGetErrorString(VP_OK));
    for (vpResult c = VPERROR_FIRST; c <= VPERROR_NOT_IMPLEMENTED; c++)
        assert_non_null(vpGetErrorString(c));
    s->cases += 5 + (VPERROR_NOT_IMPLEMENTED - VPERROR_FIRST + 1);
    finish(s, "NULL buffers");
}

/* ------------------------------------------------------------------ */
/* Sizes: zero, negative, huge, overflowing.                            */
/* ------------------------------------------------------------------ */

static void test_sizes(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    unsigned char b[64];
    const int bad_dims[][3] = {
        { -1, 4, 4 }, { 4, -1, 4 }, { 4, 4, -1 }, { INT_MIN, 4, 4 },
        { 1025, 4, 4 }, { 4, 1025, 4 }, { 4, 4, 1025 }, { INT_MAX, 4, 4 },
        { INT_MAX, INT_MAX, INT_MAX },
    };
    size_t i;

    for (i = 0; i < sizeof(bad_dims) / sizeof(bad_dims[0]); i++)
        EXPECT(vpSetVolumeSize(vpc, bad_dims[i][0], bad_dims[i][1],
                               bad_dims[i][2]), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelSize(vpc, 4, VP_MAX_FIELDS, 2, 2),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetVoxelSize(vpc, 4, INT_MAX, 2, 2), VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetVoxelSize(vpc, 4, 3, -1, 2), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelSize(vpc, 4, 3, 2, -1), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelSize(vpc, 4, 3, 4, 2), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelSize(vpc, 4, 3, 2, 4), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelSize(vpc, 4, 3, INT_MIN, 2), VPERROR_BAD_VALUE);
    EXPECT(vpSetImage(vpc, s->img, -1, IH, IW, VP_LUMINANCE),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetImage(vpc, s->img, IW, -1, IW, VP_LUMINANCE),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetImage(vpc, s->img, 32768, IH, 32768, VP_LUMINANCE),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetImage(vpc, s->img, IW, INT_MAX, IW, VP_LUMINANCE),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetImage(vpc, s->img, IW, IH, IW - 1, VP_LUMINANCE),
           VPERROR_BAD_SIZE);
    EXPECT(vpSetImage(vpc, s->img, IW, IH, IW * 4 - 1, VP_RGBA),
           VPERROR_BAD_SIZE);
    EXPECT(vpSetImage(vpc, s->img, IW, IH, INT_MIN, VP_LUMINANCE),
           VPERROR_BAD_SIZE);
    EXPECT(vpSetImage(vpc, s->img, 32767, 32767, 32767 * 4 - 1, VP_ABGR),
           VPERROR_BAD_SIZE);
    /* a zero-sized image is accepted, and refused by the render */
    EXPECT_OK(vpSetImage(vpc, s->img, 0, 0, 0, VP_LUMINANCE));
    expect_(s, "render into a 0x0 image", vpRenderClassifiedVolume(vpc),
            VPERROR_BAD_IMAGE, REC | NOUSE);
    expect_(s, "stereo into a 0x0 image", vpRenderStereo(vpc, s->left,
            s->right), VPERROR_BAD_IMAGE, REC | NOUSE);
    (void)vpGetError(vpc);
    assert_int_equal(step_image(vpc, s), VP_OK);
    check_usable(s, "the 0x0 image");
    EXPECT(vpSeti(vpc, VP_INT_WIDTH_HINT, -1), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_INT_HEIGHT_HINT, 32768), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_SHADOW_WIDTH_HINT, INT_MIN), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_SHADOW_HEIGHT_HINT, INT_MAX), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_DEPTH_CUE_SIZE_HINT, -1), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_SHADOW_BIAS, -1), VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, NV - 1, 1, 2, 0),
           VPERROR_BAD_SIZE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, -NV, 1, 2, 0),
           VPERROR_BAD_SIZE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, INT_MIN, 1, 2, 0),
           VPERROR_BAD_SIZE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, INT_MAX, 1, 2, 0),
           VPERROR_BAD_SIZE);
    EXPECT(vpVolumeNormals(vpc, s->scalars, NV + 1, 1, 2, 0),
           VPERROR_BAD_SIZE);
    EXPECT(vpVolumeNormals(vpc, s->scalars, -1, 1, 2, 0), VPERROR_BAD_SIZE);
    EXPECT(vpScanlineNormals(vpc, -1, b, NULL, NULL, NULL, NULL, b, 1, 2, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 1, 0, s->shade, 0, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 1, 0, s->shade, -4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 2, 0, s->shade, NSHADE * 4, 1, s->dramp,
                             0), VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 0, 0, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLookupShader(vpc, 1, -1, 0, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLookupShader(vpc, 1, VP_MAX_MATERIAL, 0, s->shade, NSHADE * 4,
                             0, NULL, 0), VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLookupShader(vpc, 1, INT_MAX, 0, s->shade, NSHADE * 4, 0,
                             NULL, 0), VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpMinMaxOctreeThreshold(vpc, 0, -1), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 0), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 3), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, -4), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 1024), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, INT_MIN), VPERROR_BAD_VALUE);
    EXPECT(vpOctreeMask(vpc, b, NV, 1), VPERROR_BAD_SIZE);
    {
        /* box sizes and strides */
        unsigned char *dst = guarded_alloc(8);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 7,
                            1, 2, 4), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, -8,
                            1, 2, 4), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst,
                            INT_MAX, 1, 2, 4), VPERROR_BAD_SIZE);
        /* the right size, but strides that leave the buffer: must not
         * write past dst[7] (the next page faults) */
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 8,
                            1, 2, 1 << 20), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 8,
                            1, INT_MAX, 4), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 8,
                            -1, 2, 4), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_CLASSIFIED_VOLUME, 0, 0, 0, 1, 1, 1, 1,
                            dst, 8, INT_MIN, 2, 4), VPERROR_BAD_SIZE);
        EXPECT(vpExtract(vpc, VP_CLZ_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 8,
                            1, 2, 5), VPERROR_BAD_SIZE);
        /* overlapping strides inside the buffer are the caller's
         * business: accepted */
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 1, 1, 1, 1, dst, 8,
                            0, 0, 0), VP_OK);
        guarded_free(dst, 8);
    }
    {
        /* int products: 8*(2^29+1) wraps to 8 in 32 bits */
        float *w = guarded_alloc(8);
        int taps = (1 << 29) + 1;
        EXPECT_NOCTX(vpBoxFilter(taps, 2, w, 8), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpLinearFilter(taps, 2, w, 8), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBicubicFilter(0.3, 0.3, taps, 2, w, 8),
                        VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpGaussianFilter(0.4, taps, 2, w, 8),
                        VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(2, 1 << 30, w, 0), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(INT_MAX, INT_MAX, w, 4),
                        VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(-2, 2, w, -16), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(2, 2, w, 15), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(1, 3, w, 12), VPERROR_BAD_VALUE);
        /* one phase is accepted: the downsampling path of vpResample2D
         * asks for it at extreme ratios (VolPack's generators refused it) */
        EXPECT_NOCTX(vpBoxFilter(2, 1, w, 8), VP_OK);
        EXPECT_ANY_NOCTX(vpBoxFilter(0, 2, w, 0));
        EXPECT_ANY_NOCTX(vpBoxFilter(2, 0, w, 0));
        EXPECT(vpSetFilter(vpc, 0, 2, w), VPERROR_BAD_VALUE);
        EXPECT(vpSetFilter(vpc, -1, 2, w), VPERROR_BAD_VALUE);
        EXPECT(vpSetFilter(vpc, 1, 3, w), VPERROR_BAD_VALUE);
        EXPECT(vpSetFilter(vpc, 1, 0, w), VPERROR_BAD_VALUE);
        EXPECT(vpSetFilter(vpc, 1, -2, w), VPERROR_BAD_VALUE);
        EXPECT(vpSetFilter(vpc, 1, INT_MIN, w), VPERROR_BAD_VALUE);
        guarded_free(w, 8);
    }
    {
        /* sizes whose products overflow size_t: refused, never
         * allocated short and written past */
        EXPECT_ANY_NOCTX(vpResample2D(b, INT_MAX, INT_MAX, b, INT_MAX,
                                      INT_MAX, VP_FLOAT, VP_BOX_FILTER));
        EXPECT_ANY_NOCTX(vpResample3D(b, INT_MAX, INT_MAX, INT_MAX, b,
                                      INT_MAX, INT_MAX, INT_MAX, VP_USHORT,
                                      VP_LINEAR_FILTER));
        EXPECT_ANY_NOCTX(vpResample2D(b, 0, 4, b, 4, 4, VP_UCHAR,
                                      VP_BOX_FILTER));
        EXPECT_ANY_NOCTX(vpResample2D(b, 4, 4, b, -4, 4, VP_UCHAR,
                                      VP_BOX_FILTER));
        EXPECT_ANY_NOCTX(vpResample3D(b, 2, 2, 2, b, 2, 0, 2, VP_UCHAR,
                                      VP_BOX_FILTER));
        EXPECT_ANY_NOCTX(vpResample3D(b, 2, 2, -2, b, 2, 2, 2, VP_UCHAR,
                                      VP_BOX_FILTER));
    }
    finish(s, "sizes");
}

/* Volume layouts whose byte counts overflow int, in a context of their
 * own: the checks must compute in 64 bits, never read the small array. */
static void test_size_overflow(void **state)
{
    scene *s = *state;
    vpContext *vpc = vpCreateContext(), *keep = s->vpc;
    unsigned char *small = guarded_alloc(64);
    unsigned char *dst = guarded_alloc(64);
    float *tab4 = guarded_alloc(4);

    assert_non_null(vpc);
    s->vpc = vpc;
    /* 5 * 1024^3 = 2^32 + 2^30: 2^30 in 32-bit arithmetic */
    assert_int_equal(vpSetVolumeSize(vpc, 1024, 1024, 1024), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 5, 2, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, small, 1 << 30, 5, 5 * 1024,
                                    5 * 1024 * 1024), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp, 1024), VP_OK);
#define O(call, want) expect_(s, #call, (call), (want), REC | NOUSE)
    O(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);
    O(vpVolumeNormals(vpc, small, 1 << 30, 1, VP_SKIP_FIELD, 0),
      VPERROR_BAD_VOLUME);
    O(vpStoreRawVolume(vpc, -1), VPERROR_BAD_VOLUME);
    O(vpCreateMinMaxOctree(vpc, 0, 4), VPERROR_BAD_VOLUME);
    O(vpTranspose(vpc, VP_X_AXIS), VPERROR_BAD_VOLUME);
    O(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0, 1, dst, 1, 1, 1, 1),
         VPERROR_BAD_VOLUME);
    /* 4 * 1024^3 = 2^32: 0 in 32-bit arithmetic */
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 2, 1), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, small, 64, 4, 4096, 4 << 20), VP_OK);
    O(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);
    /* a scalar count of 2^30 but a much larger volume: BAD_SIZE */
    O(vpClassifyScalars(vpc, small, 0, 1, VP_SKIP_FIELD, 0),
      VPERROR_BAD_SIZE);
    /* a field maximum of 2^30: its table is (2^30+1)*4 bytes, which is 4
     * in 32 bits; a 4-byte table must be refused, not written past */
    assert_int_equal(vpSetVolumeSize(vpc, 2, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, 1 << 30), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 1 << 30), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, small, 32, 4, 8, 16), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, tab4, 4), VP_OK);
    O(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, tab4, 4, 0, NULL, 0),
                     VP_OK);
    O(vpShadeTable(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpSetLookupShader(vpc, 1, 2, 0, tab4, 4, 1, tab4, 4),
                     VP_OK);
    O(vpShadeTable(vpc), VPERROR_BAD_SHADER);
#undef O
    (void)vpGetError(vpc);
    s->vpc = keep;
    vpDestroyContext(vpc);
    guarded_free(small, 64);
    guarded_free(dst, 64);
    guarded_free(tab4, 4);
    finish(s, "size overflow");
}


/* Strides that leave the raw array although its size is right: every
 * function that walks the voxels must refuse them (BAD_VOLUME) instead of
 * reading or writing outside the array (the loader already refuses such
 * files). */
static void test_raw_strides(void **state)
{
    scene *s = *state;
    vpContext *vpc = vpCreateContext(), *keep = s->vpc;
    unsigned char *small = guarded_alloc(64);

    assert_non_null(vpc);
    s->vpc = vpc;
    assert_int_equal(vpSetVolumeSize(vpc, 2, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 2, 1), VP_OK);
#define O(call, want) expect_(s, #call, (call), (want), REC | NOUSE)
    /* strides that leave the raw array (its size is right): BAD_VOLUME,
     * never a read or write outside it */
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp, 1024), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, small + 32, 32, 4, 8, 1 << 20),
                     VP_OK);
    O(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);
    O(vpVolumeNormals(vpc, small, 8, 1, VP_SKIP_FIELD, 0),
      VPERROR_BAD_VOLUME);
    O(vpStoreRawVolume(vpc, -1), VPERROR_BAD_VOLUME);
    O(vpCreateMinMaxOctree(vpc, 0, 2), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, small + 32, 32, -4, 8, 16), VP_OK);
    O(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);
    O(vpTranspose(vpc, VP_Y_AXIS), VPERROR_BAD_VOLUME);
    /* in-bounds strides of a transposed layout are fine */
    assert_int_equal(vpSetRawVoxels(vpc, small + 32, 32, 16, 8, 4), VP_OK);
    O(vpClassifyVolume(vpc), VP_OK);
#undef O
    (void)vpGetError(vpc);
    s->vpc = keep;
    vpDestroyContext(vpc);
    guarded_free(small, 64);
    finish(s, "raw strides");
}

/* ------------------------------------------------------------------ */
/* Field numbers, options and enumerated values out of range.           */
/* ------------------------------------------------------------------ */

static void test_fields_options(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    int iv[8], i;
    double d;
    void *p;
    const int junk[] = { -1, INT_MIN, INT_MAX, 0, 999, 1082, 1499, 1510,
                         2006, 2099, 7000 };
    unsigned char b[64];

    EXPECT(vpSetVoxelField(vpc, -1, 2, 0, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 3, 1, 3, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, VP_MAX_FIELDS, 1, 0, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, INT_MAX, 1, 0, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 3, 2, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 0, 2, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, -1, 2, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 8, 2, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 1, -1, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 1, 4, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetVoxelField(vpc, 1, 1, INT_MAX, 10), VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, -1, 1, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, 2, 1, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, INT_MAX, 1, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, 0, -1, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, 0, 3, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetClassifierTable(vpc, 0, INT_MIN, s->dramp, 1024),
           VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, NV, 3, 2, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, NV, 1, -7, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpClassifyScalars(vpc, s->scalars, NV, 0, 2, 1),
           VPERROR_BAD_VALUE);        /* wrong field sizes */
    EXPECT(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 1), VPERROR_BAD_VALUE);
    EXPECT(vpVolumeNormals(vpc, s->scalars, NV, 0, 2, 0), VPERROR_BAD_VALUE);
    EXPECT(vpVolumeNormals(vpc, s->scalars, NV, 1, INT_MAX, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpScanlineNormals(vpc, XL, s->scalars, NULL, NULL, NULL, NULL, b,
                             1, 2, 5), VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 2, 1, 0, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 0, 1, 0, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, -3, 1, 0, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 1, -1, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 1, 3, s->shade, NSHADE * 4, 0, NULL, 0),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 2, 0, s->shade, NSHADE * 4, 7, s->dramp,
                             2048), VPERROR_BAD_VALUE);
    EXPECT(vpSetLookupShader(vpc, 1, 2, 0, s->shade, NSHADE * 4, -1,
                             s->dramp, 2048), VPERROR_BAD_VALUE);
    EXPECT(vpMinMaxOctreeThreshold(vpc, -1, 4), VPERROR_BAD_VALUE);
    EXPECT(vpMinMaxOctreeThreshold(vpc, 2, 4), VPERROR_BAD_VALUE);
    EXPECT(vpMinMaxOctreeThreshold(vpc, INT_MIN, 4), VPERROR_BAD_VALUE);
    /* materials, properties, sides */
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0 - 1, VP_AMBIENT, VP_BOTH_SIDES, 1,
                         1, 1), VPERROR_BAD_VALUE);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL1, VP_AMBIENT, VP_BOTH_SIDES, 1, 1,
                         1), VPERROR_BAD_VALUE);   /* one material only */
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL5 + 1, VP_AMBIENT, VP_BOTH_SIDES, 1,
                         1, 1), VPERROR_BAD_VALUE);
    EXPECT(vpSetMaterial(vpc, INT_MIN, VP_AMBIENT, VP_BOTH_SIDES, 1, 1, 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, 0, 1, 1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, 4, 1, 1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, -1, 1, 1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS + 1, VP_BOTH_SIDES,
                         1, 1, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_COLOR, VP_BOTH_SIDES, 1, 1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, -0.1,
                         1, 1), VPERROR_BAD_VALUE);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_EXTERIOR, 1, -1,
                         1), VPERROR_BAD_VALUE);
    EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_INTERIOR, 1, 1,
                         -DBL_MIN), VPERROR_BAD_VALUE);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL1, VP_AMBIENT, VP_EXTERIOR, &d, &d,
                         &d), VPERROR_BAD_VALUE);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, &d, &d,
                         &d), VPERROR_BAD_OPTION);
    EXPECT(vpGetMaterial(vpc, VP_MATERIAL0, 0, VP_EXTERIOR, &d, &d, &d),
           VPERROR_BAD_OPTION);
    /* lights */
    EXPECT(vpSetLight(vpc, VP_LIGHT0 - 1, VP_COLOR, 1, 1, 1),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLight(vpc, VP_LIGHT5 + 1, VP_COLOR, 1, 1, 1),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLight(vpc, INT_MAX, VP_COLOR, 1, 1, 1),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpSetLight(vpc, INT_MIN, VP_COLOR, 1, 1, 1),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpGetLight(vpc, INT_MIN, VP_COLOR, &d, &d, &d),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpGetMaterial(vpc, INT_MIN, VP_AMBIENT, VP_EXTERIOR, &d, &d, &d),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_AMBIENT, 1, 1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0000001, 1, 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, -1e-300, 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 0),
           VPERROR_SINGULAR);
    EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 1e-200, 0, 0),
           VPERROR_SINGULAR);
    EXPECT(vpGetLight(vpc, VP_LIGHT0 - 1, VP_COLOR, &d, &d, &d),
           VPERROR_LIMIT_EXCEEDED);
    EXPECT(vpGetLight(vpc, VP_LIGHT0, VP_SPECULAR, &d, &d, &d),
           VPERROR_BAD_OPTION);
    /* matrices and windows */
    EXPECT(vpCurrentMatrix(vpc, 3), VPERROR_BAD_OPTION);
    EXPECT(vpCurrentMatrix(vpc, -1), VPERROR_BAD_OPTION);
    EXPECT(vpCurrentMatrix(vpc, VP_SCREEN), VPERROR_BAD_OPTION);
    {
        vpMatrix4 m;
        EXPECT(vpGetMatrix(vpc, 3, m), VPERROR_BAD_OPTION);
        EXPECT(vpGetMatrix(vpc, -1, m), VPERROR_BAD_OPTION);
        EXPECT(vpGetMatrix(vpc, INT_MAX, m), VPERROR_BAD_OPTION);
    }
    EXPECT(vpRotate(vpc, 3, 10), VPERROR_BAD_OPTION);
    EXPECT(vpRotate(vpc, VP_NO_AXIS, 10), VPERROR_BAD_OPTION);
    EXPECT(vpWindow(vpc, VP_PERSPECTIVE, -1, 1, -1, 1, -1, 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpWindow(vpc, 0, -1, 1, -1, 1, -1, 1), VPERROR_BAD_OPTION);
    EXPECT(vpWindow(vpc, VP_PARALLEL, 1, 1, -1, 1, -1, 1), VPERROR_BAD_VALUE);
    EXPECT(vpWindow(vpc, VP_PARALLEL, -1, 1, 2, 1, -1, 1), VPERROR_BAD_VALUE);
    EXPECT(vpWindow(vpc, VP_PARALLEL, -1, 1, -1, 1, 1, -1),
           VPERROR_BAD_VALUE);
    {
        vpVector3 vrp = { 0, 0, 0 }, vpn = { 0, 0, 1 }, vup = { 0, 1, 0 };
        vpVector3 prp = { 0, 0, 1 }, zero = { 0, 0, 0 };
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1, 1, -1,
                             VP_PERSPECTIVE), VPERROR_BAD_OPTION);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, 1, -1, -1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_BAD_VALUE);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, 1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_BAD_VALUE);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1, -1, 1,
                             VP_PARALLEL), VPERROR_BAD_VALUE);
        EXPECT(vpWindowPHIGS(vpc, vrp, zero, vup, prp, -1, 1, -1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_SINGULAR);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vpn, prp, -1, 1, -1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_SINGULAR);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, zero, prp, -1, 1, -1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_SINGULAR);
        EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, zero, -1, 1, -1, 1, 1, -1,
                             VP_PARALLEL), VPERROR_SINGULAR);
    }
    /* images */
    EXPECT(vpSetImage(vpc, s->img, IW, IH, IW, 0), VPERROR_BAD_OPTION);
    EXPECT(vpSetImage(vpc, s->img, IW, IH, IW, VP_ALPHA - 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSetImage(vpc, s->img, IW, IH, IW, VP_ABGR + 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpGetImage(vpc, b, 1, 1, 1, VP_LUMINANCE, VP_IMAGE_BUFFER),
              VPERROR_BAD_SIZE);
    {
        int w = 0, h = 0;
        unsigned char *ib;
        assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_WIDTH, &w), VP_OK);
        assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_HEIGHT, &h), VP_OK);
        ib = guarded_alloc((size_t)w * h * 4);
        EXPECT(vpGetImage(vpc, ib, w, h, w * 4, VP_RGBA, VP_IMAGE_BUFFER),
                  VPERROR_BAD_OPTION);
        EXPECT(vpGetImage(vpc, ib, w, h, w, VP_LUMINANCE, 4002),
                  VPERROR_BAD_OPTION);
        EXPECT(vpGetImage(vpc, ib, w, h, w - 1, VP_LUMINANCE,
                             VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
        EXPECT(vpGetImage(vpc, ib, w + 1, h, w + 1, VP_LUMINANCE,
                             VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
        EXPECT(vpGetImage(vpc, ib, w, h, w, 0, VP_IMAGE_BUFFER),
                  VPERROR_BAD_OPTION);
        EXPECT(vpGetImage(vpc, ib, w, h, w, VP_LUMINANCE,
                             VP_SHADOW_BUFFER), VPERROR_BAD_OPTION);
        EXPECT(vpGetImage(vpc, ib, w, h, w, VP_ALPHA, VP_SHADOW_BUFFER),
                  VPERROR_BAD_SIZE);
        /* and the right call does not write past w*h bytes */
        EXPECT(vpGetImage(vpc, ib + (size_t)w * h * 3, w, h, w,
                             VP_LUMINANCE, VP_IMAGE_BUFFER), VP_OK);
        guarded_free(ib, (size_t)w * h * 4);
    }
    /* options */
    for (i = 0; i < (int)(sizeof(junk) / sizeof(junk[0])); i++) {
        EXPECT(vpEnable(vpc, junk[i], 1), VPERROR_BAD_VALUE);
        EXPECT(vpSeti(vpc, junk[i], 1), VPERROR_BAD_OPTION);
        EXPECT(vpSetd(vpc, junk[i], 0.5), VPERROR_BAD_OPTION);
        EXPECT(vpGeti(vpc, junk[i], iv), VPERROR_BAD_OPTION);
        EXPECT(vpGetd(vpc, junk[i], &d), VPERROR_BAD_OPTION);
        EXPECT(vpGetp(vpc, junk[i], &p), VPERROR_BAD_OPTION);
        EXPECT(vpSetCallback(vpc, junk[i], NULL), VPERROR_BAD_OPTION);
    }
    EXPECT(vpSeti(vpc, VP_VIEW_X_AXIS, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_VIEW_Y_AXIS, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_VIEW_Z_AXIS, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_MAX_RAY_OPACITY, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSetd(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VPERROR_BAD_OPTION);
    EXPECT(vpSetd(vpc, VP_STEREO_MAX_ANGLE, 10), VPERROR_BAD_OPTION);
    EXPECT(vpEnable(vpc, VP_CONCAT_MODE, 1), VPERROR_BAD_VALUE);
    EXPECT(vpSetCallback(vpc, VP_SHADE_FUNC, NULL), VPERROR_BAD_OPTION);
    EXPECT(vpSetCallback(vpc, VP_CLIENT_FUNC, NULL), VPERROR_BAD_OPTION);
    EXPECT(vpSetCallback(vpc, VP_CLIENT_DATA, NULL), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_CONCAT_MODE, 0), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT + 1),
           VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT5 + 1), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_SHADOW_LIGHT, 0), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_AXIS_OVERRIDE, 3), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_AXIS_OVERRIDE, -2), VPERROR_BAD_OPTION);
    EXPECT(vpSeti(vpc, VP_STEREO_MODE, 0), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_MIDDLE_EYE + 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_STEREO_REPROJECTION, VP_REPROJECT_NEAREST - 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_STEREO_REPROJECTION, VP_REPROJECT_SUBPIXEL + 1),
           VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_STEREO_REPROJECTION, INT_MAX), VPERROR_BAD_VALUE);
    EXPECT(vpSeti(vpc, VP_STEREO_AXIS_POLICY, VP_STEREO_FELL_BACK),
           VPERROR_BAD_OPTION);       /* read-only */
    EXPECT(vpGetTimer(vpc, -1, iv), VPERROR_BAD_OPTION);
    EXPECT(vpGetTimer(vpc, VPTIMER_COUNT, iv), VPERROR_BAD_OPTION);
    EXPECT(vpClearTimer(vpc, -1), VPERROR_BAD_OPTION);
    EXPECT(vpClearTimer(vpc, VPTIMER_COUNT), VPERROR_BAD_OPTION);
    EXPECT(vpSetDebug(vpc, -1, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSetDebug(vpc, VPDEBUG_COUNT, 1), VPERROR_BAD_OPTION);
    EXPECT(vpSetDebug(vpc, INT_MIN, 1), VPERROR_BAD_OPTION);
    EXPECT_OK(vpTracePixel(vpc, -1, INT_MAX));
    EXPECT(vpSetd(vpc, VP_MAX_RAY_OPACITY, -1e-12), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0 + 1e-12), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, -0.5), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, -1.0000001), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 1.5), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 0.0), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 1.0), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, -0.5), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_STEREO_ANGLE, -1e-300), VPERROR_BAD_VALUE);
    EXPECT(vpSetd(vpc, VP_STEREO_ANGLE, nextafter(VP_STEREO_ANGLE_MAX, 99)),
           VPERROR_BAD_VALUE);
    EXPECT(vpSetDepthCueing(vpc, 0.0, 1.0), VPERROR_BAD_VALUE);
    EXPECT(vpSetDepthCueing(vpc, -1.0, 1.0), VPERROR_BAD_VALUE);
    EXPECT(vpTranspose(vpc, 3), VPERROR_BAD_OPTION);
    EXPECT(vpTranspose(vpc, VP_NO_AXIS), VPERROR_BAD_OPTION);
    {
        unsigned char *dst = guarded_alloc(64);
        EXPECT(vpExtract(vpc, 0, 0, 0, 0, 0, 0, 0, 1, dst, 1, 1, 1, 1),
                  VPERROR_BAD_OPTION);
        EXPECT(vpExtract(vpc, VP_CLZ_VOLUME + 1, 0, 0, 0, 0, 0, 0, 1, dst,
                            1, 1, 1, 1), VPERROR_BAD_OPTION);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, -1, 0, 0, 0, 0, 0, 1, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, XL, 0, 0, 1, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 1, 0, 0, 0, 0, 0, 1, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, ZL, 0, 0, ZL, 1, dst,
                            1, 1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, INT_MAX, INT_MAX,
                            INT_MAX, 1, dst, 1, 1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0, 3, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0, -5, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpExtract(vpc, VP_CLZ_VOLUME, 0, 0, 0, 0, 0, 0, 2, dst, 1,
                            1, 1, 1), VPERROR_BAD_VALUE);   /* not shaded */
        EXPECT(vpExtract(vpc, VP_CLX_VOLUME, 0, 0, 0, 0, 0, 0,
                            VP_COLOR_FIELD, dst, 1, 1, 1, 1),
                  VPERROR_BAD_VALUE);
        guarded_free(dst, 64);
    }
    {
        int dims[2] = { 4, 4 }, strides[2] = { 1, 4 };
        float w[4] = { 0.25f, 0.25f, 0.25f, 0.25f };
        unsigned char out[16];
        /* no filter yet */
        EXPECT(vpResample(vpc, 2, dims, dims, strides, strides, VP_UCHAR,
                             b, out), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpResample2D(b, 4, 4, out, 4, 4, VP_UCHAR, 0),
                        VPERROR_BAD_OPTION);
        EXPECT_NOCTX(vpResample2D(b, 4, 4, out, 4, 4, VP_UCHAR,
                                     VP_MITCHELL_FILTER + 1),
                        VPERROR_BAD_OPTION);
        EXPECT_NOCTX(vpResample2D(b, 4, 4, out, 4, 4, 0, VP_BOX_FILTER),
                        VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpResample3D(b, 2, 2, 2, out, 2, 2, 2, VP_FLOAT + 1,
                                     VP_BOX_FILTER), VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpResample3D(b, 2, 2, 2, out, 2, 2, 2, VP_UCHAR,
                                     -1), VPERROR_BAD_OPTION);
        /* with a filter: the element type and dimensions */
        EXPECT(vpSetFilter(vpc, 2, 2, w), VP_OK);
        EXPECT(vpResample(vpc, 2, dims, dims, strides, strides, 0, b, out),
                  VPERROR_BAD_VALUE);
        EXPECT_ANY(vpResample(vpc, 0, dims, dims, strides, strides, VP_UCHAR,
                              b, out));
        EXPECT_ANY(vpResample(vpc, -1, dims, dims, strides, strides, VP_UCHAR,
                              b, out));
        {
            int neg[2] = { -4, 4 };
            EXPECT_ANY(vpResample(vpc, 2, neg, dims, strides, strides,
                                  VP_UCHAR, b, out));
            EXPECT_ANY(vpResample(vpc, 2, dims, neg, strides, strides,
                                  VP_UCHAR, b, out));
        }
    }
    EXPECT_NOCTX(vpNormal(-1, &d, &d, &d), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormal(VP_NORM_MAX + 1, &d, &d, &d), VPERROR_BAD_VALUE);
    EXPECT_NOCTX(vpNormal(INT_MIN, &d, &d, &d), VPERROR_BAD_VALUE);
    {
        float r[8];
        int x_bad[3] = { 0, 3, 3 }, x_dec[3] = { 4, 2, 6 };
        float y[3] = { 0, 1, 2 };
        EXPECT_NOCTX(vpRamp(r, 4, 0, x_bad, y), VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpRamp(r, 4, -1, x_bad, y), VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpRamp(r, 4, 3, x_bad, y), VPERROR_BAD_VALUE);
        EXPECT_NOCTX(vpRamp(r, 4, 3, x_dec, y), VPERROR_BAD_VALUE);
    }
    finish(s, "fields and options");
}

/* ------------------------------------------------------------------ */
/* Wrong table sizes: accepted when set, refused when used.              */
/* ------------------------------------------------------------------ */

static void restore_tables(scene *s)
{
    assert_int_equal(step_tables(s->vpc, s), VP_OK);
    assert_int_equal(vpSetLookupShader(s->vpc, 1, 1, 0, s->shade,
                                       NSHADE * sizeof(float), 0, NULL, 0),
                     VP_OK);
    assert_int_equal(vpGetError(s->vpc), VP_OK);
}

static void test_table_sizes(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    const int bad_c[] = { 0, -4, 4, 1023, 1025, 2048, INT_MAX, INT_MIN };
    const int bad_s[] = { 4, NSHADE * 4 - 4, NSHADE * 4 + 4, NSHADE * 8,
                          INT_MAX };
    size_t i;
    int iv;

#define USE(call, want) expect_(s, #call, (call), (want), REC | NOUSE)
    for (i = 0; i < sizeof(bad_c) / sizeof(bad_c[0]); i++) {
        EXPECT_OK(vpSetClassifierTable(vpc, 0, 1, s->dramp, bad_c[i]));
        USE(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);
        USE(vpClassifyScalars(vpc, s->scalars, NV, 1, 2, 0),
            VPERROR_BAD_CLASSIFIER);
        {
            voxel line[XL];
            memcpy(line, s->vox, sizeof(line));
            USE(vpClassifyScanline(vpc, line), VPERROR_BAD_CLASSIFIER);
        }
        USE(vpRenderRawVolume(vpc), VPERROR_BAD_CLASSIFIER);
        USE(vpBruteForceRender(vpc), VPERROR_BAD_CLASSIFIER);
        /* the classified volume is untouched */
        restore_tables(s);
        check_usable(s, "a wrong classifier table size");
    }
    /* a NULL classifier table */
    EXPECT_OK(vpSetClassifierTable(vpc, 1, 2, NULL, 0));
    USE(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);
    restore_tables(s);
    /* parameter fields out of order */
    EXPECT_OK(vpSetClassifierTable(vpc, 0, 2, s->gramp,
                                   (VP_GRAD_MAX + 1) * 4));
    EXPECT_OK(vpSetClassifierTable(vpc, 1, 1, s->dramp, 1024));
    USE(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);
    EXPECT_OK(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                   (VP_GRAD_MAX + 1) * 4));
    USE(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);  /* repeated */
    restore_tables(s);
    check_usable(s, "unordered classifier fields");

    for (i = 0; i < sizeof(bad_s) / sizeof(bad_s[0]); i++) {
        EXPECT_OK(vpSetLookupShader(vpc, 1, 1, 0, s->shade, bad_s[i], 0, NULL,
                                    0));
        USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);
        USE(vpRenderClassifiedVolume(vpc), VPERROR_BAD_SHADER);
        USE(vpRenderStereo(vpc, s->left, s->right), VPERROR_BAD_SHADER);
        USE(vpRenderRawVolume(vpc), VPERROR_BAD_SHADER);
        USE(vpBruteForceRender(vpc), VPERROR_BAD_SHADER);
        restore_tables(s);
        check_usable(s, "a wrong colour table size");
    }
    /* three channels against a one-channel table and image */
    EXPECT_OK(vpSetLookupShader(vpc, 3, 1, 0, s->shade, NSHADE * 4, 0, NULL,
                                0));
    USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);
    USE(vpRenderClassifiedVolume(vpc), VPERROR_BAD_SHADER);
    restore_tables(s);
    /* the right size for 3 channels, but a one-channel image */
    {
        float *rgb = guarded_alloc(NSHADE * 12);
        EXPECT_OK(vpSetLookupShader(vpc, 3, 1, 0, rgb, NSHADE * 12, 0, NULL,
                                    0));
        USE(vpShadeTable(vpc), VP_OK);
        USE(vpRenderClassifiedVolume(vpc), VPERROR_BAD_OPTION);
        USE(vpRenderStereo(vpc, s->left, s->right), VPERROR_BAD_OPTION);
        restore_tables(s);
        guarded_free(rgb, NSHADE * 12);
    }
    /* the colour field must be 2 bytes */
    EXPECT_OK(vpSetLookupShader(vpc, 1, 1, 1, s->dramp, 1024, 0, NULL, 0));
    USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);
    USE(vpRenderClassifiedVolume(vpc), VPERROR_BAD_SHADER);
    restore_tables(s);
    /* two materials: weight tables of the wrong size or field */
    {
        float *two = guarded_alloc(NSHADE * 8), *wt = guarded_alloc(256 * 8);
        EXPECT_OK(vpSetLookupShader(vpc, 1, 2, 0, two, NSHADE * 8, 1, wt,
                                    256 * 8 - 4));
        USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);
        USE(vpRenderClassifiedVolume(vpc), VPERROR_BAD_SHADER);
        EXPECT_OK(vpSetLookupShader(vpc, 1, 2, 0, two, NSHADE * 8, 0, wt,
                                    256 * 8));
        USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);   /* 2-byte weight */
        EXPECT_OK(vpSetLookupShader(vpc, 1, 2, 0, two, NSHADE * 4, 1, wt,
                                    256 * 8));
        USE(vpShadeTable(vpc), VPERROR_BAD_SHADER);
        /* materials set for two, then the shader goes back to one */
        EXPECT_OK(vpSetLookupShader(vpc, 1, 2, 0, two, NSHADE * 8, 1, wt,
                                    256 * 8));
        EXPECT_OK(vpSetMaterial(vpc, VP_MATERIAL1, VP_DIFFUSE, VP_BOTH_SIDES,
                                0.2, 0.2, 0.2));
        restore_tables(s);
        EXPECT(vpSetMaterial(vpc, VP_MATERIAL1, VP_DIFFUSE, VP_BOTH_SIDES,
                             0.2, 0.2, 0.2), VPERROR_BAD_VALUE);
        guarded_free(two, NSHADE * 8);
        guarded_free(wt, 256 * 8);
    }
    /* shadows on: a missing shadow table (shadows are then refused) */
    EXPECT_OK(vpEnable(vpc, VP_SHADOW, 1));
    USE(vpShadeTable(vpc), VPERROR_BAD_SIZE);
    {
        vpResult r = vpRenderClassifiedVolume(vpc);
        s->cases++;
        if (r != VPERROR_BAD_SIZE && r != VP_OK) {
            print_error("render with shadows and no shadow table: %u\n", r);
            s->failures++;
        }
        (void)vpGetError(vpc);
    }
    EXPECT_OK(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT3));   /* disabled */
    USE(vpShadeTable(vpc), VP_OK);          /* shadows silently off */
    assert_int_equal(vpGeti(vpc, VP_SHADOW, &iv), VP_OK);
    assert_int_equal(iv, 0);
    EXPECT_OK(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT0));
    EXPECT_OK(vpShadeTable(vpc));
    /* filter tables */
    {
        float *w = guarded_alloc(16);
        EXPECT_NOCTX(vpLinearFilter(2, 2, w, 20), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpGaussianFilter(0.4, 2, 2, w, 12), VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBicubicFilter(0.3, 0.3, 2, 2, w, 0),
                        VPERROR_BAD_SIZE);
        EXPECT_NOCTX(vpBoxFilter(2, 2, w, 16), VP_OK);
        guarded_free(w, 16);
    }
#undef USE
    finish(s, "table sizes");
}

/* ------------------------------------------------------------------ */
/* NaN and infinity in every double argument, table and matrix.          */
/* ------------------------------------------------------------------ */

static void test_nonfinite(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    const double bad[3] = { NAN, INFINITY, -INFINITY };
    int k, i, j;

    for (k = 0; k < 3; k++) {
        const double x = bad[k];
        vpMatrix4 m;
        vpVector3 vrp = { 0, 0, 0 }, vpn = { 0, 0, 1 }, vup = { 0, 1, 0 };
        vpVector3 prp = { 0, 0, 1 };
        double dd[6];

        EXPECT(vpTranslate(vpc, x, 0, 0), VPERROR_BAD_VALUE);
        EXPECT(vpTranslate(vpc, 0, x, 0), VPERROR_BAD_VALUE);
        EXPECT(vpTranslate(vpc, 0, 0, x), VPERROR_BAD_VALUE);
        EXPECT(vpScale(vpc, x, 1, 1), VPERROR_BAD_VALUE);
        EXPECT(vpScale(vpc, 1, x, 1), VPERROR_BAD_VALUE);
        EXPECT(vpScale(vpc, 1, 1, x), VPERROR_BAD_VALUE);
        EXPECT(vpRotate(vpc, VP_X_AXIS, x), VPERROR_BAD_VALUE);
        EXPECT(vpRotate(vpc, VP_Z_AXIS, x), VPERROR_BAD_VALUE);
        for (i = 0; i < 6; i++) {
            for (j = 0; j < 6; j++)
                dd[j] = (j & 1) ? 1.0 : -1.0;
            dd[i] = x;
            EXPECT(vpWindow(vpc, VP_PARALLEL, dd[0], dd[1], dd[2], dd[3],
                            dd[4], dd[5]), VPERROR_BAD_VALUE);
        }
        for (i = 0; i < 6; i++) {
            const double u[6] = { -1, 1, -1, 1, 1, -1 };
            for (j = 0; j < 6; j++)
                dd[j] = u[j];
            dd[i] = x;
            EXPECT(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, dd[0], dd[1], dd[2],
                                 dd[3], dd[4], dd[5], VP_PARALLEL),
                   VPERROR_BAD_VALUE);
        }
        for (i = 0; i < 12; i++) {
            vpVector3 v[4] = { { 0, 0, 0 }, { 0, 0, 1 }, { 0, 1, 0 },
                               { 0, 0, 1 } };
            v[i / 3][i % 3] = x;
            EXPECT(vpWindowPHIGS(vpc, v[0], v[1], v[2], v[3], -1, 1, -1, 1, 1,
                                 -1, VP_PARALLEL), VPERROR_BAD_VALUE);
        }
        for (i = 0; i < 16; i++) {
            vpIdentity4(m);
            m[i / 4][i % 4] = x;
            EXPECT(vpSetMatrix(vpc, m), VPERROR_BAD_VALUE);
            EXPECT(vpMultMatrix(vpc, m), VPERROR_BAD_VALUE);
        }
        for (i = 0; i < 3; i++) {
            double c[3] = { 0.5, 0.5, 0.5 };
            c[i] = x;
            EXPECT(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, c[0], c[1], c[2]),
                   VPERROR_BAD_VALUE);
            EXPECT(vpSetLight(vpc, VP_LIGHT1, VP_DIRECTION, c[0], c[1], c[2]),
                   VPERROR_BAD_VALUE);
            EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                                 c[0], c[1], c[2]), VPERROR_BAD_VALUE);
            EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_EXTERIOR,
                                 c[0], c[1], c[2]), VPERROR_BAD_VALUE);
        }
        EXPECT(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                             x, 0, 0), VPERROR_BAD_VALUE);
        EXPECT(vpSetDepthCueing(vpc, x, 1.0), VPERROR_BAD_VALUE);
        EXPECT(vpSetDepthCueing(vpc, 1.0, x), VPERROR_BAD_VALUE);
        EXPECT(vpSetd(vpc, VP_MAX_RAY_OPACITY, x), VPERROR_BAD_VALUE);
        EXPECT(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, x), VPERROR_BAD_VALUE);
        EXPECT(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, x), VPERROR_BAD_VALUE);
        EXPECT(vpSetd(vpc, VP_STEREO_ANGLE, x), VPERROR_BAD_VALUE);
        {
            float w[8];
            EXPECT_ANY_NOCTX(vpBicubicFilter(x, 0.3, 2, 2, w, 16));
            EXPECT_ANY_NOCTX(vpBicubicFilter(0.3, x, 2, 2, w, 16));
            EXPECT_ANY_NOCTX(vpGaussianFilter(x, 2, 2, w, 16));
        }
        {
            vpVector3 v = { 1, 0, 0 };
            vpMatrix4 a;
            double rhs[4] = { 1, 2, 3, 4 }, *rows[1] = { rhs };
            v[k % 3] = x;
            EXPECT_NOCTX(vpNormalize3(v), VPERROR_BAD_VALUE);
            vpIdentity4(a);
            a[k][3 - k] = x;
            EXPECT_NOCTX(vpSolveSystem4(a, rows, 1), VPERROR_BAD_VALUE);
        }
        /* vpNormalIndex has no error code: any valid index will do */
        for (i = 0; i < 3; i++) {
            double c[3] = { 0.3, 0.4, 0.5 };
            int n;
            c[i] = x;
            n = vpNormalIndex(c[0], c[1], c[2]);
            s->cases++;
            if (n < 0 || n > VP_NORM_MAX) {
                print_error("vpNormalIndex with %g gave %d\n", x, n);
                s->failures++;
            }
        }
    }
    /* a shininess call uses only r: NaN in g and b is fine */
    {
        double r0, g0, b0;
        assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                       VP_EXTERIOR, &r0, &g0, &b0), VP_OK);
        EXPECT_OK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                VP_BOTH_SIDES, r0, NAN, INFINITY));
    }
    /* vpGetErrorString is not a double API; vpNormal of edge codes */
    {
        double nx, ny, nz;
        EXPECT_NOCTX(vpNormal(0, &nx, &ny, &nz), VP_OK);
        EXPECT_NOCTX(vpNormal(VP_NORM_MAX, &nx, &ny, &nz), VP_OK);
        s->cases++;
        if (!isfinite(nx) || !isfinite(ny) || !isfinite(nz))
            s->failures++;
    }
    /* tables holding NaN, infinities, negatives and values above 1: the
     * library computes with them without faulting; fixing the table
     * restores the image */
    {
        const float vals[] = { NAN, INFINITY, -INFINITY, -1.0f, 2.0f,
                               FLT_MAX, -FLT_MAX, FLT_MIN };
        for (k = 0; k < (int)(sizeof(vals) / sizeof(vals[0])); k++) {
            float saved_d[256], saved_s[NSHADE];
            memcpy(saved_d, s->dramp, sizeof(saved_d));
            memcpy(saved_s, s->shade, sizeof(saved_s));
            for (i = 0; i < 256; i += 3)
                s->dramp[i] = vals[k];
            expect_(s, "classify with odd classifier values",
                    vpClassifyVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "render after odd classifier values",
                    vpRenderClassifiedVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "stereo after odd classifier values",
                    vpRenderStereo(vpc, s->left, s->right), VP_OK,
                    REC | NOUSE);
            expect_(s, "raw render with odd classifier values",
                    vpRenderRawVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "brute render with odd classifier values",
                    vpBruteForceRender(vpc), VP_OK, REC | NOUSE);
            memcpy(s->dramp, saved_d, sizeof(saved_d));
            assert_int_equal(vpClassifyVolume(vpc), VP_OK);
            for (i = 0; i < NSHADE; i += 5)
                s->shade[i] = vals[k];
            expect_(s, "render with odd shade values",
                    vpRenderClassifiedVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "stereo with odd shade values",
                    vpRenderStereo(vpc, s->left, s->right), VP_OK,
                    REC | NOUSE);
            expect_(s, "raw render with odd shade values",
                    vpRenderRawVolume(vpc), VP_OK, REC | NOUSE);
            memcpy(s->shade, saved_s, sizeof(saved_s));
            check_usable(s, "odd table values");
        }
    }
    finish(s, "NaN and infinity");
}


/* Legal but extreme depth cueing: huge densities, a tiny quantization
 * step (the depth-cue index must be clamped before it is converted to
 * int). */
static void test_depth_cue_extremes(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    int k;

    /* legal but extreme depth cueing: huge densities, tiny quantization */
    {
        const double dens[] = { 1e300, -1e300, 0.0, -50.0 };
        for (k = 0; k < 4; k++) {
            EXPECT_OK(vpSetDepthCueing(vpc, 1e300, dens[k]));
            EXPECT_OK(vpEnable(vpc, VP_DEPTH_CUE, 1));
            expect_(s, "render with extreme depth cueing",
                    vpRenderClassifiedVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "stereo with extreme depth cueing",
                    vpRenderStereo(vpc, s->left, s->right), VP_OK,
                    REC | NOUSE);
            EXPECT_OK(vpEnable(vpc, VP_DEPTH_CUE, 0));
        }
        EXPECT_OK(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 1e-300));
        EXPECT_OK(vpEnable(vpc, VP_DEPTH_CUE, 1));
        expect_(s, "render with a 1e-300 depth-cue step",
                vpRenderClassifiedVolume(vpc), VP_OK, REC | NOUSE);
        {
            /* depths far behind the viewer: depth/q is about -5e305,
             * which must be clamped before any conversion to int */
            vpMatrix4 proj;
            assert_int_equal(vpGetMatrix(vpc, VP_PROJECT, proj), VP_OK);
            EXPECT_OK(vpCurrentMatrix(vpc, VP_PROJECT));
            EXPECT_OK(vpTranslate(vpc, 0.0, 0.0, 1e6));
            expect_(s, "render with depths of -5e305 depth-cue steps",
                    vpRenderClassifiedVolume(vpc), VP_OK, REC | NOUSE);
            expect_(s, "stereo with depths of -5e305 depth-cue steps",
                    vpRenderStereo(vpc, s->left, s->right), VP_OK,
                    REC | NOUSE);
            EXPECT_OK(vpSetMatrix(vpc, proj));
            EXPECT_OK(vpCurrentMatrix(vpc, VP_MODEL));
        }
        EXPECT_OK(vpEnable(vpc, VP_DEPTH_CUE, 0));
        EXPECT_OK(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 1.0 / 255.0));
        EXPECT_OK(vpSetDepthCueing(vpc, 1.0, 1.0));
    }
    check_usable(s, "extreme depth cueing");
    finish(s, "depth-cue extremes");
}

/* ------------------------------------------------------------------ */
/* Singular and non-affine matrices.                                     */
/* ------------------------------------------------------------------ */

static void test_singular(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    vpMatrix4 saved[3], m;
    int i, w;
    const int which[3] = { VP_MODEL, VP_VIEW, VP_PROJECT };

    for (i = 0; i < 3; i++)
        assert_int_equal(vpGetMatrix(vpc, which[i], saved[i]), VP_OK);
    for (i = 0; i < 3; i++) {
        int kind;
        for (kind = 0; kind < 4; kind++) {
            memset(m, 0, sizeof(m));
            if (kind == 0) {
                m[3][3] = 1;                       /* all zero */
            } else if (kind == 1) {
                vpIdentity4(m);                    /* a flat z */
                m[2][2] = 0;
                m[0][0] = 0;
            } else if (kind == 2) {
                vpIdentity4(m);                    /* rank 2 in x,y */
                m[1][0] = 1;
                m[1][1] = 0;
            } else {
                vpIdentity4(m);                    /* tiny */
                m[0][0] = m[1][1] = m[2][2] = 1e-200;
            }
            assert_int_equal(vpCurrentMatrix(vpc, which[i]), VP_OK);
            EXPECT_OK(vpSetMatrix(vpc, m));
            if (which[i] == VP_MODEL && kind != 3)
                expect_(s, "vpShadeTable with a singular MODEL",
                        vpShadeTable(vpc), VPERROR_SINGULAR, NOREC | NOUSE);
            if (which[i] == VP_VIEW && kind == 2) {
                /* the eyes' rotation about y restores the rank */
                vpResult r = vpRenderStereo(vpc, s->left, s->right);
                s->cases++;
                if (r != VP_OK && r != VPERROR_SINGULAR)
                    s->failures++;
                (void)vpGetError(vpc);
                expect_(s, "render with a rank-2 VIEW",
                        vpRenderClassifiedVolume(vpc), VPERROR_SINGULAR,
                        REC | NOUSE);
            } else if (kind == 3 && which[i] == VP_MODEL) {
                /* 1e-200 is invertible (scaled pivoting); the projected
                 * area is not */
                expect_(s, "render with a 1e-200 MODEL",
                        vpRenderClassifiedVolume(vpc), VPERROR_SINGULAR,
                        REC | NOUSE);
            } else if (kind != 1 || which[i] == VP_PROJECT) {
                expect_(s, "render with a singular matrix",
                        vpRenderClassifiedVolume(vpc), VPERROR_SINGULAR,
                        REC | NOUSE);
                expect_(s, "stereo with a singular matrix",
                        vpRenderStereo(vpc, s->left, s->right),
                        VPERROR_SINGULAR, REC | NOUSE);
                expect_(s, "raw render with a singular matrix",
                        vpRenderRawVolume(vpc), VPERROR_SINGULAR,
                        REC | NOUSE);
                expect_(s, "brute render with a singular matrix",
                        vpBruteForceRender(vpc), VPERROR_SINGULAR,
                        REC | NOUSE);
                expect_(s, "VP_VIEW_AXIS with a singular matrix",
                        vpGeti(vpc, VP_VIEW_AXIS, &w), VPERROR_SINGULAR,
                        REC | NOUSE);
            } else {
                /* a view flattened in one direction may still factor */
                vpResult r = vpRenderClassifiedVolume(vpc);
                s->cases++;
                if (r != VP_OK && r != VPERROR_SINGULAR)
                    s->failures++;
                (void)vpGetError(vpc);
            }
            EXPECT_OK(vpSetMatrix(vpc, saved[i]));
            if (which[i] == VP_MODEL)
                assert_int_equal(vpShadeTable(vpc), VP_OK);
            check_usable(s, "a singular matrix");
        }
        /* a perspective row */
        vpIdentity4(m);
        m[3][2] = 0.5;
        EXPECT_OK(vpSetMatrix(vpc, m));
        expect_(s, "render with a perspective matrix",
                vpRenderClassifiedVolume(vpc), VPERROR_BAD_OPTION,
                REC | NOUSE);
        expect_(s, "stereo with a perspective matrix",
                vpRenderStereo(vpc, s->left, s->right), VPERROR_BAD_OPTION,
                REC | NOUSE);
        expect_(s, "raw render with a perspective matrix",
                vpRenderRawVolume(vpc), VPERROR_BAD_OPTION, REC | NOUSE);
        EXPECT_OK(vpSetMatrix(vpc, saved[i]));
        /* huge but finite entries whose products overflow to infinity */
        vpIdentity4(m);
        m[0][0] = m[1][1] = m[2][2] = 1e300;
        EXPECT_OK(vpSetMatrix(vpc, m));
        EXPECT_OK(vpMultMatrix(vpc, m));
        {
            vpResult r = vpRenderClassifiedVolume(vpc);
            s->cases++;
            if (!is_error(r) && r != VP_OK)
                s->failures++;
            (void)vpGetError(vpc);
        }
        EXPECT_OK(vpSetMatrix(vpc, saved[i]));
    }
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    /* a forced axis perpendicular to the view: the view is along z */
    {
        vpMatrix4 id;
        vpIdentity4(id);
        EXPECT_OK(vpSetMatrix(vpc, id));
        EXPECT_OK(vpSeti(vpc, VP_AXIS_OVERRIDE, VP_X_AXIS));
        expect_(s, "render with a perpendicular forced axis",
                vpRenderClassifiedVolume(vpc), VPERROR_SINGULAR, REC | NOUSE);
        {
            /* the eyes are 2 degrees off z: X is no longer perpendicular */
            vpResult r = vpRenderStereo(vpc, s->left, s->right);
            s->cases++;
            if (r != VP_OK && r != VPERROR_SINGULAR)
                s->failures++;
            (void)vpGetError(vpc);
        }
        EXPECT_OK(vpSeti(vpc, VP_AXIS_OVERRIDE, VP_NO_AXIS));
        EXPECT_OK(vpSetMatrix(vpc, saved[0]));
    }
    /* vpSolveSystem4 on singular systems */
    {
        vpMatrix4 a;
        double rhs[4] = { 1, 1, 1, 1 }, *rows[1] = { rhs };
        memset(a, 0, sizeof(a));
        EXPECT_NOCTX(vpSolveSystem4(a, rows, 1), VPERROR_SINGULAR);
        vpIdentity4(a);
        a[3][0] = 1; a[3][1] = 1; a[3][2] = 1; a[3][3] = 1;
        a[2][0] = 1; a[2][1] = 1; a[2][2] = 1; a[2][3] = 1;
        EXPECT_NOCTX(vpSolveSystem4(a, rows, 1), VPERROR_SINGULAR);
        vpIdentity4(a);
        EXPECT_NOCTX(vpSolveSystem4(a, rows, 0), VP_OK);
    }
    {
        vpVector3 z = { 0, 0, 0 }, t = { 1e-6, 0, 0 };
        EXPECT_NOCTX(vpNormalize3(z), VPERROR_SINGULAR);
        EXPECT_NOCTX(vpNormalize3(t), VPERROR_SINGULAR);
    }
    /* the matrices are back: nothing changed */
    for (i = 0; i < 3; i++) {
        assert_int_equal(vpGetMatrix(vpc, which[i], m), VP_OK);
        assert_memory_equal(m, saved[i], sizeof(m));
    }
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    finish(s, "singular matrices");
}

/* ------------------------------------------------------------------ */
/* Calls in the wrong order, on fresh contexts.                          */
/* ------------------------------------------------------------------ */

static void test_wrong_order(void **state)
{
    scene *s = *state;
    vpContext *keep = s->vpc, *vpc;
    voxel line[XL];
    int j;

#define W(call, want) expect_(s, #call, (call), (want), REC | NOUSE)
    /* 1: everything before anything */
    vpc = vpCreateContext();
    assert_non_null(vpc);
    s->vpc = vpc;
    W(vpRenderClassifiedVolume(vpc), VPERROR_BAD_SHADER);
    W(vpRenderStereo(vpc, s->left, s->right), VPERROR_BAD_SHADER);
    W(vpShadeTable(vpc), VPERROR_BAD_SHADER);       /* shade before shader */
    W(vpClassifyVolume(vpc), VPERROR_BAD_VOXEL);
    W(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0), VPERROR_BAD_VOXEL);
    W(vpClassifyScalars(vpc, s->scalars, NV, 1, 2, 0), VPERROR_BAD_VOLUME);
    W(vpClassifyScanline(vpc, line), VPERROR_BAD_VOXEL);
    W(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VPERROR_BAD_VALUE);
    W(vpSetClassifierTable(vpc, 0, 1, s->dramp, 1024), VPERROR_BAD_VALUE);
    W(vpSetLookupShader(vpc, 1, 1, 0, s->shade, NSHADE * 4, 0, NULL, 0),
      VPERROR_BAD_VALUE);           /* no fields yet */
    W(vpStoreRawVolume(vpc, -1), VPERROR_BAD_VOXEL);
    W(vpStoreClassifiedVolume(vpc, -1), VPERROR_BAD_VOXEL);
    W(vpStoreMinMaxOctree(vpc, -1), VPERROR_BAD_SIZE);
    W(vpCreateMinMaxOctree(vpc, 0, 4), VPERROR_BAD_VOXEL);
    W(vpRenderRawVolume(vpc), VPERROR_BAD_VOXEL);
    W(vpBruteForceRender(vpc), VPERROR_BAD_VOXEL);
    W(vpTranspose(vpc, VP_Z_AXIS), VPERROR_BAD_VOXEL);
    W(vpMinMaxOctreeThreshold(vpc, 0, 4), VPERROR_BAD_VALUE);
    W(vpOctreeMask(vpc, (unsigned char *)line, NV, 2), VPERROR_BAD_SIZE);
    /* VP_VIEW_AXIS needs an image size to factor the view */
    {
        int a;
        vpResult r = vpGeti(vpc, VP_VIEW_AXIS, &a);
        s->cases++;
        if (!is_error(r))
            s->failures++;
        (void)vpGetError(vpc);
    }
    {
        unsigned char *dst = guarded_alloc(8);
        W(vpExtract(vpc, VP_CLASSIFIED_VOLUME, 0, 0, 0, 0, 0, 0, 0, dst, 2,
                       1, 1, 1), VPERROR_BAD_VOXEL);
        guarded_free(dst, 8);
    }
    /* 2: layout, then render before classify */
    assert_int_equal(step_layout(vpc), VP_OK);
    W(vpSetMaterial(vpc, VP_MATERIAL1, VP_AMBIENT, VP_BOTH_SIDES, 1, 1, 1),
      VPERROR_BAD_VALUE);
    W(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);   /* no voxels */
    W(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0), VPERROR_BAD_VOLUME);
    W(vpStoreRawVolume(vpc, -1), VPERROR_BAD_VOLUME);
    W(vpStoreClassifiedVolume(vpc, -1), VPERROR_BAD_VOLUME);
    assert_int_equal(step_voxels(vpc, s), VP_OK);
    W(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);  /* no tables */
    W(vpRenderRawVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(step_tables(vpc, s), VP_OK);
    assert_int_equal(step_shader(vpc, s), VP_OK);
    assert_int_equal(step_image(vpc, s), VP_OK);
    W(vpRenderClassifiedVolume(vpc), VPERROR_BAD_VOLUME);
    W(vpRenderStereo(vpc, s->left, s->right), VPERROR_BAD_VOLUME);
    /* 3: half a volume through vpClassifyScanline, then render */
    for (j = 0; j < 3; j++) {
        memcpy(line, s->vox + j * XL, sizeof(line));
        W(vpClassifyScanline(vpc, line), VP_OK);
    }
    W(vpRenderClassifiedVolume(vpc), VPERROR_BAD_VOLUME);
    W(vpStoreClassifiedVolume(vpc, -1), VPERROR_BAD_VOLUME);
    W(vpDestroyClassifiedVolume(vpc), VP_OK);
    W(vpDestroyClassifiedVolume(vpc), VP_OK);       /* twice is fine */
    W(vpDestroyMinMaxOctree(vpc), VP_OK);
    /* 4: a classified volume, then the size changes under it */
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    W(vpSetVolumeSize(vpc, XL, YL, ZL - 1), VP_OK);
    W(vpRenderClassifiedVolume(vpc), VPERROR_BAD_VOLUME);
    W(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);   /* size mismatch */
    /* 5: only now the right order; the image must be the scene's */
    assert_int_equal(build_all(vpc, s), VP_OK);
    memset(s->img, 0, sizeof(s->img));
    W(vpRenderClassifiedVolume(vpc), VP_OK);
    s->cases++;
    if (memcmp(s->img, s->ref, sizeof(s->ref)) != 0) {
        print_error("the rebuilt context renders another image\n");
        s->failures++;
    }
    W(vpRenderStereo(vpc, s->left, s->right), VP_OK);
    s->cases++;
    if (memcmp(s->left, s->refl, sizeof(s->refl)) != 0 ||
        memcmp(s->right, s->refr, sizeof(s->refr)) != 0) {
        print_error("the rebuilt context renders another stereo pair\n");
        s->failures++;
    }
    /* 6: a view axis switched off */
    {
        int axis;
        assert_int_equal(vpGeti(vpc, VP_VIEW_AXIS, &axis), VP_OK);
        W(vpEnable(vpc, VP_VIEW_X_AXIS + axis, 0), VP_OK);
        W(vpRenderClassifiedVolume(vpc), VPERROR_BAD_VOLUME);
        W(vpEnable(vpc, VP_VIEW_X_AXIS + axis, 1), VP_OK);
        W(vpRenderClassifiedVolume(vpc), VP_OK);
        s->cases++;
        if (memcmp(s->img, s->ref, sizeof(s->ref)) != 0)
            s->failures++;
    }
    /* 7: the first error is kept until read */
    s->cases++;
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 2.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, 12345, 0), VPERROR_BAD_OPTION);
    assert_int_equal(vpCurrentMatrix(vpc, 77), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VP_OK);
#undef W
    s->vpc = keep;
    vpDestroyContext(vpc);
    finish(s, "wrong order");
}

/* ------------------------------------------------------------------ */
/* Files and I/O callbacks that misbehave.                               */
/* ------------------------------------------------------------------ */

static int read_fail(int fd, void *buf, unsigned n)
{
    (void)fd; (void)buf; (void)n;
    errno = EIO;
    return -1;
}

static int read_eof(int fd, void *buf, unsigned n)
{
    (void)fd; (void)buf; (void)n;
    return 0;
}

static int read_too_much(int fd, void *buf, unsigned n)
{
    int r = (int)read(fd, buf, n);
    return r > 0 ? r + 1000 : r;
}

static int read_byte_at_a_time(int fd, void *buf, unsigned n)
{
    return (int)read(fd, buf, n > 0 ? 1 : 0);
}

static int write_fail(int fd, void *buf, unsigned n)
{
    (void)fd; (void)buf; (void)n;
    return -1;
}

static int write_short(int fd, void *buf, unsigned n)
{
    (void)fd; (void)buf;
    return n > 1 ? (int)(n / 2) : 0;
}

static int write_too_much(int fd, void *buf, unsigned n)
{
    (void)fd; (void)buf;
    return (int)n + 1;
}

static int temp_file(const void *data, size_t n)
{
    char path[] = "/tmp/vp-misuse-XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    unlink(path);
    if (n > 0)
        assert_int_equal(write(fd, data, n), (ssize_t)n);
    assert_int_equal(lseek(fd, 0, SEEK_SET), 0);
    return fd;
}

/* The loader of a kind: 0 .rv, 1 .cv, 2 .vpc, 3 .oct */
static vpResult load(vpContext *vpc, int kind, int fd)
{
    switch (kind) {
    case 0: return vpLoadRawVolume(vpc, fd);
    case 1: return vpLoadClassifiedVolume(vpc, fd);
    case 2: return vpLoadContext(vpc, fd);
    default: return vpLoadMinMaxOctree(vpc, fd);
    }
}

static vpResult store(vpContext *vpc, int kind, int fd)
{
    switch (kind) {
    case 0: return vpStoreRawVolume(vpc, fd);
    case 1: return vpStoreClassifiedVolume(vpc, fd);
    case 2: return vpStoreContext(vpc, fd);
    default: return vpStoreMinMaxOctree(vpc, fd);
    }
}

static void test_files(void **state)
{
    scene *s = *state;
    vpContext *vpc = s->vpc;
    unsigned char junk[4096];
    int kind, fd;
    const char *names[4] = { ".rv", ".cv", ".vpc", ".oct" };

    memset(junk, 0xFF, sizeof(junk));
    for (kind = 0; kind < 4; kind++) {
        unsigned flags = REC | NOUSE;
        char what[128];
        /* bad descriptors */
        snprintf(what, sizeof(what), "load %s from fd -1", names[kind]);
        expect_(s, what, load(vpc, kind, -1), VPERROR_IO, flags);
        snprintf(what, sizeof(what), "load %s from fd 9999", names[kind]);
        expect_(s, what, load(vpc, kind, 9999), VPERROR_IO, flags);
        if (kind != 3) {
            snprintf(what, sizeof(what), "store %s to fd -1", names[kind]);
            expect_(s, what, store(vpc, kind, -1), VPERROR_IO, flags);
        }
        /* an empty file, junk, a zero-filled file */
        fd = temp_file(NULL, 0);
        snprintf(what, sizeof(what), "load an empty %s", names[kind]);
        expect_(s, what, load(vpc, kind, fd), VPERROR_IO, flags);
        close(fd);
        fd = temp_file(junk, sizeof(junk));
        snprintf(what, sizeof(what), "load a junk %s", names[kind]);
        expect_(s, what, load(vpc, kind, fd), VPERROR_BAD_FILE, flags);
        close(fd);
        memset(junk, 0, sizeof(junk));
        fd = temp_file(junk, sizeof(junk));
        snprintf(what, sizeof(what), "load a zero %s", names[kind]);
        expect_(s, what, load(vpc, kind, fd), VPERROR_BAD_FILE, flags);
        close(fd);
        memset(junk, 0xFF, sizeof(junk));
        (void)vpGetError(vpc);
        check_usable(s, what);
    }
    /* store each kind, then load truncated copies: every truncation is
     * VPERROR_IO and the context is unchanged */
    for (kind = 0; kind < 3; kind++) {
        char path[] = "/tmp/vp-misuse-XXXXXX";
        unsigned char *data;
        off_t len, cut;
        int n = 0;
        fd = mkstemp(path);
        assert_true(fd >= 0);
        unlink(path);
        assert_int_equal(store(vpc, kind, fd), VP_OK);
        len = lseek(fd, 0, SEEK_END);
        assert_true(len > 64);
        data = malloc((size_t)len);
        assert_non_null(data);
        assert_int_equal(pread(fd, data, (size_t)len, 0), len);
        close(fd);
        for (cut = 0; cut < len; cut += (cut < 256 ? 1 : len / 97 + 1)) {
            vpResult r;
            fd = temp_file(data, (size_t)cut);
            r = load(vpc, kind, fd);
            close(fd);
            s->cases++;
            n++;
            if (r != VPERROR_IO && r != VPERROR_BAD_FILE) {
                print_error("load %s cut at %ld: %u\n", names[kind],
                            (long)cut, r);
                s->failures++;
            }
            if (vpGetError(vpc) != r)
                s->failures++;
        }
        check_usable(s, "truncated files");
        /* the whole file through a reader that moves one byte a time */
        if (kind == 1) {
            fd = temp_file(data, (size_t)len);
            EXPECT_OK(vpSetCallback(vpc, VP_READ_FUNC,
                                    (void *)read_byte_at_a_time));
            EXPECT_OK(vpLoadClassifiedVolume(vpc, fd));
            close(fd);
            EXPECT_OK(vpSetCallback(vpc, VP_READ_FUNC, NULL));
        }
        /* misbehaving readers */
        {
            void *readers[3] = { (void *)read_fail, (void *)read_eof,
                                 (void *)read_too_much };
            int q;
            for (q = 0; q < 3; q++) {
                fd = temp_file(data, (size_t)len);
                EXPECT_OK(vpSetCallback(vpc, VP_READ_FUNC, readers[q]));
                expect_(s, "load through a bad reader", load(vpc, kind, fd),
                        VPERROR_IO, REC);
                close(fd);
            }
            EXPECT_OK(vpSetCallback(vpc, VP_READ_FUNC, NULL));
        }
        /* misbehaving writers */
        {
            void *writers[3] = { (void *)write_fail, (void *)write_short,
                                 (void *)write_too_much };
            int q;
            for (q = 0; q < 3; q++) {
                int r;
                EXPECT_OK(vpSetCallback(vpc, VP_WRITE_FUNC, writers[q]));
                r = store(vpc, kind, 1);
                /* a short writer is retried; it ends at VPERROR_IO */
                expect_(s, "store through a bad writer", r, VPERROR_IO, REC);
            }
            EXPECT_OK(vpSetCallback(vpc, VP_WRITE_FUNC, NULL));
        }
        free(data);
    }
    check_usable(s, "the I/O callbacks");
    finish(s, "files");
}

/* ------------------------------------------------------------------ */
/* Voxel values above their field's declared maximum: the application   */
/* breaks its promise; the library must not read past its tables.        */
/* ------------------------------------------------------------------ */

static void test_values_above_max(void **state)
{
    scene *s = *state;
    vpContext *vpc = vpCreateContext(), *keep = s->vpc;
    voxel *v = guarded_alloc(NV * sizeof(voxel));
    float *shade = guarded_alloc(NSHADE * sizeof(float));
    float *shade2 = guarded_alloc(NSHADE * 2 * sizeof(float));
    float *w4 = guarded_alloc(4 * 2 * sizeof(float));
    unsigned char *img = guarded_alloc(IW * IH);
    unsigned char *img2 = guarded_alloc(IW * IH);
    int i;

    assert_non_null(vpc);
    s->vpc = vpc;
    assert_int_equal(step_layout(vpc), VP_OK);
    memcpy(v, s->vox, NV * sizeof(voxel));
    for (i = 0; i < NV; i++) {
        v[i].normal = (uint16_t)(i % 3 == 0 ? 0xFFFF : VP_NORM_MAX + 1 + i);
        v[i].density = 200;
        v[i].gradient = 255;                 /* above VP_GRAD_MAX */
    }
    assert_int_equal(vpSetRawVoxels(vpc, v, NV * sizeof(voxel), sizeof(voxel),
                                    XL * sizeof(voxel),
                                    XL * YL * sizeof(voxel)), VP_OK);
    assert_int_equal(step_tables(vpc, s), VP_OK);
    for (i = 0; i < NSHADE; i++)
        shade[i] = 100.0f;
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, shade, NSHADE * 4, 0,
                                       NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(vpc, img, IW, IH, IW, VP_LUMINANCE), VP_OK);
#define A(call, flags) expect_(s, #call, (call), VP_OK, REC | NOUSE | (flags))
    A(vpClassifyVolume(vpc), 0);
    A(vpRenderClassifiedVolume(vpc), 0);
    A(vpRenderStereo(vpc, img, img2), 0);
    A(vpRenderRawVolume(vpc), 0);
    A(vpBruteForceRender(vpc), 0);
    A(vpCreateMinMaxOctree(vpc, 0, 2), 0);
    A(vpRenderRawVolume(vpc), 0);
    {
        unsigned char *dst = guarded_alloc(NV);
        A(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, XL - 1, YL - 1, ZL - 1,
                    VP_COLOR_FIELD, dst, NV, 1, XL, XL * YL), 0);
        A(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, XL - 1, YL - 1, ZL - 1,
                    VP_OPACITY_FIELD, dst, NV, 1, XL, XL * YL), 0);
        guarded_free(dst, NV);
    }
    /* two materials: a weight field whose maximum is 3 */
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 3), VP_OK);
    {
        float *d4 = guarded_alloc(4 * sizeof(float));
        for (i = 0; i < 4; i++)
            d4[i] = 0.5f;
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, d4, 16), VP_OK);
        for (i = 0; i < 8; i++)
            w4[i] = 0.5f;
        for (i = 0; i < NSHADE * 2; i++)
            shade2[i] = 90.0f;
        assert_int_equal(vpSetLookupShader(vpc, 1, 2, 0, shade2, NSHADE * 8,
                                           1, w4, 4 * 2 * 4), VP_OK);
        A(vpClassifyVolume(vpc), 0);
        A(vpRenderClassifiedVolume(vpc), 0);
        A(vpRenderStereo(vpc, img, img2), 0);
        A(vpRenderRawVolume(vpc), 0);
        A(vpBruteForceRender(vpc), 0);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp, 1024),
                         VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        guarded_free(d4, 4 * sizeof(float));
    }
#undef A
    (void)vpGetError(vpc);
    s->vpc = keep;
    vpDestroyContext(vpc);
    guarded_free(v, NV * sizeof(voxel));
    guarded_free(shade, NSHADE * sizeof(float));
    guarded_free(shade2, NSHADE * 2 * sizeof(float));
    guarded_free(w4, 8 * sizeof(float));
    guarded_free(img, IW * IH);
    guarded_free(img2, IW * IH);
    finish(s, "values above the field maximum");
}

/* Prints the total at the very end (the last test's teardown ran). */
static int group_teardown(void **state)
{
    (void)state;
    print_message("# misuse matrix: %d cases in total\n", total_cases);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_null_context, setup, teardown),
        cmocka_unit_test_setup_teardown(test_null_buffers, setup, teardown),
        cmocka_unit_test_setup_teardown(test_sizes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_size_overflow, setup, teardown),
        cmocka_unit_test_setup_teardown(test_raw_strides, setup, teardown),
        cmocka_unit_test_setup_teardown(test_fields_options, setup, teardown),
        cmocka_unit_test_setup_teardown(test_table_sizes, setup, teardown),
        cmocka_unit_test_setup_teardown(test_nonfinite, setup, teardown),
        cmocka_unit_test_setup_teardown(test_depth_cue_extremes, setup,
                                        teardown),
        cmocka_unit_test_setup_teardown(test_singular, setup, teardown),
        cmocka_unit_test_setup_teardown(test_wrong_order, setup, teardown),
        cmocka_unit_test_setup_teardown(test_files, setup, teardown),
        cmocka_unit_test_setup_teardown(test_values_above_max, setup,
                                        teardown),
    };
    return cmocka_run_group_tests(tests, NULL, group_teardown);
}
