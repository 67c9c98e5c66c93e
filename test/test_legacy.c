/*
 * test_legacy.c: VolPack used the way the legacy applications (AMIDE,
 * AFNI, Amrvis, DeskVox, ...) use it: their voxel layouts and the calls
 * and behaviours they rely on.  Every scene here is our own; no
 * application code exists in this project.  Each test follows one
 * application's voxel layout and call sequence:
 *
 *  - AMIDE: 4-byte voxel {short normal; uchar density; uchar gradient},
 *    two classifier tables edited in place, library-default lights and
 *    window, vpShadeTable once, vpSetMatrix rotations, VP_LUMINANCE;
 *    vpRenderRawVolume without and with the min-max octree, the
 *    classified path, stereo at application level (MODEL = Ry(-+2.5) R,
 *    one buffer for both eyes), and the voxel array released before
 *    vpDestroyContext (the array is unmapped, so any access faults);
 *  - AFNI: 4-byte voxel of two 2-byte fields {colour index; alpha}, a
 *    3-channel emissive colormap of 33 024 entries (indices far above
 *    VP_NORM_MAX), one opacity table shared by two contexts and edited in
 *    place, the three precalculation modes, VP_RGB / VP_RGBA / VP_ABGR /
 *    VP_ALPHA images 200x120 with padded scanlines, and a mirrored model
 *    scale against the application-mirrored volume;
 *  - Amrvis: 1 classifier field, the "value model" (palette index in the
 *    normal field, table[i] = i on the 0..255 scale) and the "lighting"
 *    model through vpClassifyScalars; non-square 97x301 images and the
 *    aspect-corrected vpWindow;
 *  - DeskVox (Virvo): an 8-byte padded voxel, RGB, five materials with a
 *    weight field, two lights (one toggled), sticky lights (vpShadeTable
 *    under an identity MODEL), an anisotropic MODEL scale with a negative
 *    factor, and the mirror identity;
 *  - luaimg: a colour-index field at byte offset 2 of an 8-byte voxel,
 *    vpVolumeNormals with VP_SKIP_FIELD for it, table values above 255
 *    (output clamps), VP_CONCAT_LEFT, vpWindow +-0.85, vpRotate Z Y X, and
 *    the same volume stored x-fastest and z-fastest (strides).
 *
 * Measured tolerances: the fast renders are compared with
 * vpBruteForceRender of the same scene (VP_MAX_RAY_OPACITY 1, since the
 * brute-force renderer has no early termination; no depth cueing); the
 * bounds are a little below what was measured (printed with "#").  Exact
 * equalities are asserted where the arithmetic is the same: paths that
 * VolPack documents as bit-identical, renders into a reused buffer, two
 * contexts sharing one table, an in-place table edit against a fresh
 * context, the mirrored scale, channel orders.  Every scene is checked to
 * be non-blank so nothing passes vacuously.
 *
 * Volumes are 32^3-ish and images small: this runs under valgrind in CI.
 */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "volpack.h"
#include "testutil.h"

#define CHECK(call) \
    do { \
        vpResult r_ = (call); \
        if (r_ != VP_OK) \
            fail_msg("%s: %s", #call, tu_error_name(r_)); \
    } while (0)

/* ------------------------------------------------------------------ */
/* matrices (VolPack's rotation sign convention, facts 1.6)             */
/* ------------------------------------------------------------------ */

static void m_ident(vpMatrix4 m)
{
    memset(m, 0, sizeof(vpMatrix4));
    m[0][0] = m[1][1] = m[2][2] = m[3][3] = 1.0;
}

static void m_mul(vpMatrix4 out, vpMatrix4 a, vpMatrix4 b)
{
    vpMatrix4 t;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0.0;
            for (int k = 0; k < 4; k++)
                s += a[i][k] * b[k][j];
            t[i][j] = s;
        }
    memcpy(out, t, sizeof t);
}

static void m_rot(vpMatrix4 m, int axis, double deg)
{
    double c = cos(deg * M_PI / 180.0), s = sin(deg * M_PI / 180.0);
    m_ident(m);
    switch (axis) {
    case VP_X_AXIS: m[1][1] = c; m[1][2] = s; m[2][1] = -s; m[2][2] = c; break;
    case VP_Y_AXIS: m[0][0] = c; m[0][2] = -s; m[2][0] = s; m[2][2] = c; break;
    default:        m[0][0] = c; m[0][1] = s; m[1][0] = -s; m[1][1] = c; break;
    }
}

/* ------------------------------------------------------------------ */
/* scenes                                                               */
/* ------------------------------------------------------------------ */

/* An asymmetric smooth field: two blobs of different size and density
 * and a bar, in a box of nx*ny*nz voxels (x fastest), 0..255. */
static unsigned char *make_scalars(int nx, int ny, int nz)
{
    unsigned char *s = malloc((size_t)nx * ny * nz);
    assert_non_null(s);
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                double u = (x + 0.5) / nx * 2 - 1;
                double v = (y + 0.5) / ny * 2 - 1;
                double w = (z + 0.5) / nz * 2 - 1;
                double d1 = ((u + 0.3) * (u + 0.3) + (v - 0.15) * (v - 0.15) +
                             w * w) / (0.5 * 0.5);
                double d2 = ((u - 0.35) * (u - 0.35) + (v + 0.3) * (v + 0.3) +
                             (w - 0.2) * (w - 0.2)) / (0.3 * 0.3);
                double val = 0.0;
                if (d1 < 1.0)
                    val += 230.0 * (1.0 - d1);
                if (d2 < 1.0)
                    val += 160.0 * (1.0 - d2 * d2);
                if (fabs(u - 0.45) < 0.12 && fabs(v - 0.5) < 0.12 &&
                    fabs(w) < 0.7)
                    val += 120.0;
                if (val > 255.0)
                    val = 255.0;
                s[((size_t)z * ny + y) * nx + x] = (unsigned char)val;
            }
    return s;
}

/* dst = src mirrored along axis (0 x, 1 y, 2 z). */
static void mirror_scalars(const unsigned char *src, unsigned char *dst,
                           int nx, int ny, int nz, int axis)
{
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                int sx = axis == 0 ? nx - 1 - x : x;
                int sy = axis == 1 ? ny - 1 - y : y;
                int sz = axis == 2 ? nz - 1 - z : z;
                dst[((size_t)z * ny + y) * nx + x] =
                    src[((size_t)sz * ny + sy) * nx + sx];
            }
}

/* ------------------------------------------------------------------ */
/* image checks                                                         */
/* ------------------------------------------------------------------ */

/* Fast against brute force: prints the figures, asserts the bounds. */
static void compare_img(const char *what, const unsigned char *a,
                        const unsigned char *b, size_t n, double min_psnr,
                        int max_err)
{
    double p = tu_psnr(a, b, n);
    int e = tu_max_abs_error(a, b, n);
    printf("# %s: PSNR %.2f dB, max error %d, %zu of %zu bytes differ\n",
           what, p, e, tu_count_diff(a, b, n), n);
    assert_true(p >= min_psnr);
    assert_true(e <= max_err);
}

static void assert_same(const char *what, const unsigned char *a,
                        const unsigned char *b, size_t n)
{
    size_t d = tu_count_diff(a, b, n);
    if (d != 0)
        fail_msg("%s: %zu of %zu bytes differ (max error %d)", what, d, n,
                 tu_max_abs_error(a, b, n));
}

/* Largest value of channel c of an image with `step` bytes per pixel. */
static int max_channel(const unsigned char *img, size_t npix, int step,
                       int c)
{
    int m = 0;
    for (size_t i = 0; i < npix; i++)
        if (img[i * step + c] > m)
            m = img[i * step + c];
    return m;
}

static size_t count_above(const unsigned char *img, size_t n, int thr)
{
    size_t k = 0;
    for (size_t i = 0; i < n; i++)
        k += img[i] > thr;
    return k;
}

static void assert_nonblank(const char *what, const unsigned char *img,
                            size_t n, int thr, size_t min_count)
{
    size_t k = count_above(img, n, thr);
    if (k < min_count)
        fail_msg("%s: only %zu bytes > %d (want >= %zu)", what, k, thr,
                 min_count);
}

static void keep_pgm(const char *name, const unsigned char *img, int w,
                     int h)
{
    if (tu_keep_outputs()) {
        char *p = tu_out_path(name);
        tu_write_pgm(p, img, w, h);
        free(p);
    }
}

/* ------------------------------------------------------------------ */
/* AMIDE                                                                */
/* ------------------------------------------------------------------ */

typedef struct {
    int16_t normal;
    uint8_t density;
    uint8_t gradient;
} amide_voxel;

#define AX 40
#define AY 36
#define AZ 32
#define AN (AX * AY * AZ)
#define AIMG 60                 /* ceil(1.5 * max(AX, AY, AZ)) */

typedef struct {
    vpContext *vpc;
    amide_voxel *vox;           /* mmap'd, so release can unmap it */
    size_t vox_bytes;
    float density_ramp[VP_SCALAR_MAX + 1];
    float gradient_ramp[VP_GRAD_MAX + 1];
    float shade_table[VP_NORM_MAX + 1];
    unsigned char image[AIMG * AIMG];
} amide;

static void amide_ramps(amide *a)
{
    int dx[2] = {0, 255}, gx[2] = {0, VP_GRAD_MAX};
    float dy[2] = {0.0f, 1.0f}, gy[2] = {0.0f, 1.0f};
    CHECK(vpRamp(a->density_ramp, sizeof(float), 2, dx, dy));
    CHECK(vpRamp(a->gradient_ramp, sizeof(float), 2, gx, gy));
}

/* The order in which AMIDE sets up and loads a volume.  The voxels
 * are shared from `share` if it is not NULL (then not owned). */
static amide *amide_new(const unsigned char *scalars_in, amide *share)
{
    amide *a = calloc(1, sizeof *a);
    assert_non_null(a);
    amide_ramps(a);
    a->vpc = vpCreateContext();
    assert_non_null(a->vpc);
    vpContext *vpc = a->vpc;
    CHECK(vpSetVoxelSize(vpc, sizeof(amide_voxel), 3, 2, 2));
    CHECK(vpSetVoxelField(vpc, 0, 2, offsetof(amide_voxel, normal),
                          VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, offsetof(amide_voxel, density),
                          VP_SCALAR_MAX));
    CHECK(vpSetVoxelField(vpc, 2, 1, offsetof(amide_voxel, gradient),
                          VP_GRAD_MAX));
    CHECK(vpSetClassifierTable(vpc, 0, 1, a->density_ramp,
                               sizeof a->density_ramp));
    CHECK(vpSetClassifierTable(vpc, 1, 2, a->gradient_ramp,
                               sizeof a->gradient_ramp));
    CHECK(vpSetVolumeSize(vpc, AX, AY, AZ));
    a->vox_bytes = sizeof(amide_voxel) * (size_t)AN;
    if (share != NULL) {
        a->vox = share->vox;
        CHECK(vpSetRawVoxels(vpc, a->vox, (int)a->vox_bytes,
                             sizeof(amide_voxel), sizeof(amide_voxel) * AX,
                             sizeof(amide_voxel) * AX * AY));
    } else {
        void *p = mmap(NULL, a->vox_bytes, PROT_READ | PROT_WRITE,
                       MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        assert_true(p != MAP_FAILED);
        a->vox = p;
        /* AMIDE ignores this return value; we do not */
        CHECK(vpSetRawVoxels(vpc, a->vox, (int)a->vox_bytes,
                             sizeof(amide_voxel), sizeof(amide_voxel) * AX,
                             sizeof(amide_voxel) * AX * AY));
        /* the density array is freed right after the call */
        unsigned char *s = malloc(AN);
        assert_non_null(s);
        memcpy(s, scalars_in, AN);
        CHECK(vpVolumeNormals(vpc, s, AN, 1, 2, 0));
        free(s);
    }
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                        0.0, 0.0, 0.0));
    CHECK(vpSetLookupShader(vpc, 1, 1, 0, a->shade_table,
                            sizeof a->shade_table, 0, NULL, 0));
    CHECK(vpShadeTable(vpc));
    /* AMIDE: if (vpSetImage(...)) -> error, so VP_OK must be 0 */
    assert_int_equal(vpSetImage(vpc, a->image, AIMG, AIMG, AIMG,
                                VP_LUMINANCE), 0);
    return a;
}

static void amide_free(amide *a, int owns)
{
    if (owns)
        munmap(a->vox, a->vox_bytes);
    vpDestroyContext(a->vpc);
    free(a);
}

/* MODEL = rows of the object axes (a pure rotation), as AMIDE sets it. */
static void amide_view(vpContext *vpc, double yaw, double pitch,
                       double eye)
{
    vpMatrix4 r, ry, rx, e;
    m_rot(ry, VP_Y_AXIS, yaw);
    m_rot(rx, VP_X_AXIS, pitch);
    m_mul(r, rx, ry);
    m_rot(e, VP_Y_AXIS, eye);
    m_mul(r, e, r);
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpSetMatrix(vpc, r));
}

/* Measured (gcc 12, x86-64, -O2 -ffp-contract=off): raw (no octree) ==
 * raw (octree) == classified, bit for bit (as VolPack documents, facts
 * 4.8).  Fast vs brute force, 3 views: identical at the identity view
 * (no resampling), else worst PSNR 62.4 dB, max error 1.  Bounds: 4 dB
 * and 2 levels of margin. */
#define AMIDE_MIN_PSNR 58.0
#define AMIDE_MAX_ERR  3

static void test_amide_paths(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(AX, AY, AZ);
    amide *a = amide_new(sc, NULL);
    vpContext *vpc = a->vpc;
    static const double views[3][2] = {{0, 0}, {35, 20}, {120, -40}};
    unsigned char raw[AIMG * AIMG], oct[AIMG * AIMG], cls[AIMG * AIMG];
    unsigned char brute[AIMG * AIMG];

    /* "medium" quality preset */
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
    for (int v = 0; v < 3; v++) {
        char what[64];
        amide_view(vpc, views[v][0], views[v][1], 0.0);
        /* default path: raw, no octree */
        memset(a->image, 0xA5, sizeof a->image);
        CHECK(vpRenderRawVolume(vpc));
        memcpy(raw, a->image, sizeof raw);
        assert_nonblank("amide raw", raw, sizeof raw, 60, 200);
        keep_pgm("legacy_amide_raw.pgm", raw, AIMG, AIMG);
        memset(a->image, 0xA5, sizeof a->image);
        CHECK(vpBruteForceRender(vpc));
        memcpy(brute, a->image, sizeof brute);
        snprintf(what, sizeof what, "amide raw vs brute, view %d", v);
        compare_img(what, raw, brute, sizeof raw, AMIDE_MIN_PSNR,
                    AMIDE_MAX_ERR);
    }
    /* "Accelerate Rendering": octree, then classified */
    CHECK(vpMinMaxOctreeThreshold(vpc, 0, 4));
    CHECK(vpMinMaxOctreeThreshold(vpc, 1, 4));
    CHECK(vpCreateMinMaxOctree(vpc, 0, 4));
    CHECK(vpClassifyVolume(vpc));
    for (int v = 0; v < 3; v++) {
        amide_view(vpc, views[v][0], views[v][1], 0.0);
        CHECK(vpDestroyMinMaxOctree(vpc));
        memset(a->image, 0xA5, sizeof a->image);
        CHECK(vpRenderRawVolume(vpc));
        memcpy(raw, a->image, sizeof raw);
        CHECK(vpCreateMinMaxOctree(vpc, 0, 4));
        memset(a->image, 0xA5, sizeof a->image);
        CHECK(vpRenderRawVolume(vpc));
        memcpy(oct, a->image, sizeof oct);
        memset(a->image, 0xA5, sizeof a->image);
        CHECK(vpRenderClassifiedVolume(vpc));
        memcpy(cls, a->image, sizeof cls);
        assert_same("amide raw vs raw+octree", raw, oct, sizeof raw);
        assert_same("amide raw vs classified", raw, cls, sizeof raw);
    }
    amide_free(a, 1);
    free(sc);
}

/* The transfer-function dialog writes into the registered arrays and
 * calls only vpClassifyVolume: the render must equal a fresh context
 * built with the edited tables (and differ from the old one). */
static void test_amide_inplace_edit(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(AX, AY, AZ);
    amide *a = amide_new(sc, NULL);
    unsigned char before[AIMG * AIMG], after[AIMG * AIMG];
    unsigned char raw_after[AIMG * AIMG];

    amide_view(a->vpc, 30, 15, 0.0);
    CHECK(vpClassifyVolume(a->vpc));
    CHECK(vpRenderClassifiedVolume(a->vpc));
    memcpy(before, a->image, sizeof before);
    assert_nonblank("amide before edit", before, sizeof before, 60, 200);

    /* the edit: a window on density, a steeper gradient curve */
    for (int i = 0; i <= VP_SCALAR_MAX; i++)
        a->density_ramp[i] = i < 90 ? 0.0f : i < 150 ? 0.6f : 0.25f;
    for (int i = 0; i <= VP_GRAD_MAX; i++)
        a->gradient_ramp[i] = i < 3 ? 0.1f : 1.0f;
    CHECK(vpClassifyVolume(a->vpc));
    memset(a->image, 0xA5, sizeof a->image);
    CHECK(vpRenderClassifiedVolume(a->vpc));
    memcpy(after, a->image, sizeof after);
    /* the raw path reads the tables at render time */
    memset(a->image, 0xA5, sizeof a->image);
    CHECK(vpRenderRawVolume(a->vpc));
    memcpy(raw_after, a->image, sizeof raw_after);
    assert_nonblank("amide after edit", after, sizeof after, 40, 100);
    assert_true(tu_count_diff(before, after, sizeof after) > 100);
    assert_same("amide in-place edit: raw vs classified", after, raw_after,
                sizeof after);

    /* a fresh context with the edited tables (copied) */
    amide *b = amide_new(sc, NULL);
    memcpy(b->density_ramp, a->density_ramp, sizeof b->density_ramp);
    memcpy(b->gradient_ramp, a->gradient_ramp, sizeof b->gradient_ramp);
    amide_view(b->vpc, 30, 15, 0.0);
    CHECK(vpClassifyVolume(b->vpc));
    CHECK(vpRenderClassifiedVolume(b->vpc));
    assert_same("amide in-place edit vs fresh context", after, b->image,
                sizeof after);
    amide_free(b, 1);
    amide_free(a, 1);
    free(sc);
}

/* Application-level stereo: MODEL = Ry(-2.5) R, render, copy out; MODEL
 * = Ry(+2.5) R into the same buffer.  Each eye must equal a render of a
 * second context (fresh buffer, filled with a pattern), and the eyes must
 * differ. */
static void test_amide_stereo(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(AX, AY, AZ);
    amide *a = amide_new(sc, NULL);
    amide *b = amide_new(sc, a);        /* same voxels */
    unsigned char left[AIMG * AIMG], right[AIMG * AIMG];
    static const double eye[2] = {-2.5, 2.5};

    CHECK(vpSetd(a->vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(vpEnable(a->vpc, VP_DEPTH_CUE, 1));
    CHECK(vpEnable(b->vpc, VP_DEPTH_CUE, 1));
    for (int path = 0; path < 2; path++) {
        if (path == 1) {
            CHECK(vpClassifyVolume(a->vpc));
            CHECK(vpClassifyVolume(b->vpc));
        }
        for (int e = 0; e < 2; e++) {
            amide_view(a->vpc, 40, 10, eye[e]);
            if (path == 0)
                CHECK(vpRenderRawVolume(a->vpc));
            else
                CHECK(vpRenderClassifiedVolume(a->vpc));
            memcpy(e == 0 ? left : right, a->image, sizeof left);
            amide_view(a->vpc, 40, 10, 0.0);    /* "reset" */
        }
        for (int e = 0; e < 2; e++) {
            amide_view(b->vpc, 40, 10, eye[e]);
            memset(b->image, 0x5A, sizeof b->image);
            if (path == 0)
                CHECK(vpRenderRawVolume(b->vpc));
            else
                CHECK(vpRenderClassifiedVolume(b->vpc));
            assert_same("amide stereo eye vs separate render",
                        e == 0 ? left : right, b->image, sizeof left);
        }
        assert_nonblank("amide left", left, sizeof left, 60, 200);
        assert_nonblank("amide right", right, sizeof right, 60, 200);
        printf("# amide stereo (%s): eyes differ in %zu of %d pixels\n",
               path ? "classified" : "raw",
               tu_count_diff(left, right, sizeof left), AIMG * AIMG);
        assert_true(tu_count_diff(left, right, sizeof left) > 100);
    }
    keep_pgm("legacy_amide_left.pgm", left, AIMG, AIMG);
    keep_pgm("legacy_amide_right.pgm", right, AIMG, AIMG);
    amide_free(b, 0);
    amide_free(a, 1);
    free(sc);
}

/* AMIDE frees its voxel array before vpDestroyContext.  The array is
 * unmapped here, so any access by vpDestroyContext faults even without
 * valgrind.  Contexts with and without a classified volume and octree,
 * and a second context sharing the same (gone) array. */
static void test_amide_free_voxels_first(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(AX, AY, AZ);
    for (int variant = 0; variant < 3; variant++) {
        amide *a = amide_new(sc, NULL);
        amide *b = amide_new(sc, a);
        amide_view(a->vpc, 20, 10, 0.0);
        CHECK(vpRenderRawVolume(a->vpc));
        if (variant >= 1) {
            CHECK(vpMinMaxOctreeThreshold(a->vpc, 0, 4));
            CHECK(vpMinMaxOctreeThreshold(a->vpc, 1, 4));
            CHECK(vpCreateMinMaxOctree(a->vpc, 0, 4));
            CHECK(vpRenderRawVolume(a->vpc));
        }
        if (variant >= 2) {
            CHECK(vpClassifyVolume(a->vpc));
            CHECK(vpRenderClassifiedVolume(a->vpc));
            CHECK(vpClassifyVolume(b->vpc));
        }
        assert_nonblank("amide before release", a->image, sizeof a->image,
                        60, 200);
        assert_int_equal(munmap(a->vox, a->vox_bytes), 0);
        vpDestroyContext(a->vpc);
        vpDestroyContext(b->vpc);
        free(a);
        free(b);
    }
    free(sc);
}

/* ------------------------------------------------------------------ */
/* AFNI                                                                 */
/* ------------------------------------------------------------------ */

typedef struct {
    uint16_t rgb;               /* colour index, up to 33023 */
    uint16_t alpha;             /* classified field, max 255 */
} afni_voxel;

#define FX 32
#define FY 28
#define FZ 24
#define FN (FX * FY * FZ)
#define FW 200
#define FH 120
#define AFNI_NCOL 33024         /* 32768 packed 5-5-5 colours + 256 greys */
#define AFNI_GREY(g) (32768 + (g))
#define AFNI_RGB(r, g, b) (((r) << 10) | ((g) << 5) | (b))

/* the static global opacity table shared by all MREN contexts */
static float afni_opatable[256];
static float afni_cmap[AFNI_NCOL * 3];

static void afni_tables(void)
{
    for (int i = 0; i < 32768; i++) {
        afni_cmap[3 * i + 0] = (float)(((i >> 10) & 31) * 255.0 / 31.0);
        afni_cmap[3 * i + 1] = (float)(((i >> 5) & 31) * 255.0 / 31.0);
        afni_cmap[3 * i + 2] = (float)((i & 31) * 255.0 / 31.0);
    }
    for (int g = 0; g < 256; g++)
        for (int c = 0; c < 3; c++)
            afni_cmap[3 * AFNI_GREY(g) + c] = (float)g;
    for (int i = 0; i < 256; i++)
        afni_opatable[i] = i < 20 ? 0.0f : (float)(0.9 * (i - 20) / 235.0);
}

/* The voxels from a scalar field: alpha = density; colour by region: the
 * first blob grey, the second pure red (index 31744, far above
 * VP_NORM_MAX), the bar pure green (index 992). */
static void afni_voxels(afni_voxel *vox, const unsigned char *s)
{
    for (int z = 0; z < FZ; z++)
        for (int y = 0; y < FY; y++)
            for (int x = 0; x < FX; x++) {
                size_t i = ((size_t)z * FY + y) * FX + x;
                double u = (x + 0.5) / FX * 2 - 1;
                double v = (y + 0.5) / FY * 2 - 1;
                vox[i].alpha = s[i];
                if (u > 0.33 && v > 0.38)
                    vox[i].rgb = AFNI_RGB(0, 31, 0);
                else if (u > 0.0)
                    vox[i].rgb = AFNI_RGB(31, 0, 0);
                else
                    vox[i].rgb = AFNI_GREY(s[i]);
            }
}

typedef struct {
    vpContext *vpc;
    unsigned char img[FW * FH * 3];
} afni_ctx;

static void afni_setup(afni_ctx *c, afni_voxel *vox, float *opatable)
{
    vpContext *vpc = vpCreateContext();
    assert_non_null(vpc);
    c->vpc = vpc;
    /* AFNI destroys both unconditionally before (re)computing */
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    assert_int_equal(vpDestroyClassifiedVolume(vpc), VP_OK);
    CHECK(vpSetVolumeSize(vpc, FX, FY, FZ));
    CHECK(vpSetVoxelSize(vpc, sizeof(afni_voxel), 2, 1, 1));
    CHECK(vpSetVoxelField(vpc, 0, 2, offsetof(afni_voxel, rgb),
                          AFNI_NCOL - 1));
    CHECK(vpSetVoxelField(vpc, 1, 2, offsetof(afni_voxel, alpha), 255));
    CHECK(vpSetRawVoxels(vpc, vox, (int)(sizeof(afni_voxel) * FN),
                         sizeof(afni_voxel), sizeof(afni_voxel) * FX,
                         sizeof(afni_voxel) * FX * FY));
    CHECK(vpSetClassifierTable(vpc, 0, 1, opatable, 256 * sizeof(float)));
    CHECK(vpSetLookupShader(vpc, 3, 1, 0, afni_cmap, sizeof afni_cmap, 0,
                            NULL, 0));
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.8, 0.8, -0.6, 0.6, -0.8, 0.8));
    CHECK(vpSetImage(vpc, c->img, FW, FH, FW * 3, VP_RGB));
}

static void afni_view(vpContext *vpc, double yaw, double pitch)
{
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_Y_AXIS, yaw));
    CHECK(vpRotate(vpc, VP_X_AXIS, pitch));
}

/* mode 0 PMODE_LOW (brute force), 1 MEDIUM (octree + raw), 2 HIGH
 * (classified), 3 raw without octree */
static void afni_render(afni_ctx *c, int mode)
{
    vpContext *vpc = c->vpc;
    memset(c->img, 0xA5, sizeof c->img);
    switch (mode) {
    case 0:
        CHECK(vpBruteForceRender(vpc));
        break;
    case 1:
        CHECK(vpDestroyMinMaxOctree(vpc));
        CHECK(vpMinMaxOctreeThreshold(vpc, 0, 12));
        CHECK(vpCreateMinMaxOctree(vpc, 0, 4));
        CHECK(vpRenderRawVolume(vpc));
        break;
    case 2:
        CHECK(vpDestroyClassifiedVolume(vpc));
        CHECK(vpClassifyVolume(vpc));
        CHECK(vpRenderClassifiedVolume(vpc));
        break;
    default:
        CHECK(vpDestroyMinMaxOctree(vpc));
        CHECK(vpRenderRawVolume(vpc));
        break;
    }
}

/* The red region can only come from colour indices >= 31744: some pixel
 * must be clearly red. */
static void assert_red_seen(const unsigned char *img, size_t npix)
{
    size_t k = 0;
    for (size_t i = 0; i < npix; i++) {
        const unsigned char *p = img + 3 * i;
        k += p[0] > 120 && p[1] < p[0] / 8 && p[2] < p[0] / 8;
    }
    printf("# afni: %zu clearly red pixels\n", k);
    assert_true(k >= 50);
}

/* Measured: octree+raw == classified == raw, bit for bit; fast vs brute
 * force over 3 views (all RGB bytes): worst PSNR 64.1 dB, max error 4.
 * Bounds: 4 dB and 2 levels of margin. */
#define AFNI_MIN_PSNR 60.0
#define AFNI_MAX_ERR  6

static void test_afni_colormap(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(FX, FY, FZ);
    afni_voxel *vox = malloc(sizeof(afni_voxel) * FN);
    float *cmap_copy = malloc(sizeof afni_cmap);
    static afni_ctx c;
    static unsigned char fast[FW * FH * 3], other[FW * FH * 3];
    static const double views[3][2] = {{0, 0}, {50, 25}, {-100, 60}};

    assert_non_null(vox);
    assert_non_null(cmap_copy);
    afni_tables();
    afni_voxels(vox, sc);
    memcpy(cmap_copy, afni_cmap, sizeof afni_cmap);
    afni_setup(&c, vox, afni_opatable);
    for (int v = 0; v < 3; v++) {
        char what[64];
        afni_view(c.vpc, views[v][0], views[v][1]);
        afni_render(&c, 1);
        memcpy(fast, c.img, sizeof fast);
        assert_nonblank("afni", fast, sizeof fast, 80, 300);
        assert_red_seen(fast, FW * FH);
        afni_render(&c, 2);
        assert_same("afni octree+raw vs classified", fast, c.img,
                    sizeof fast);
        afni_render(&c, 3);
        assert_same("afni octree+raw vs raw", fast, c.img, sizeof fast);
        afni_render(&c, 0);
        memcpy(other, c.img, sizeof other);
        assert_red_seen(other, FW * FH);
        snprintf(what, sizeof what, "afni RGB fast vs brute, view %d", v);
        compare_img(what, fast, other, sizeof fast, AFNI_MIN_PSNR,
                    AFNI_MAX_ERR);
    }
    /* the library never writes into the colormap */
    assert_memory_equal(cmap_copy, afni_cmap, sizeof afni_cmap);
    vpDestroyContext(c.vpc);
    free(cmap_copy);
    free(vox);
    free(sc);
}

/* Two contexts share afni_opatable; both pick up an in-place edit after
 * reclassification, and equal a context built with a copy of the edited
 * table. */
static void test_afni_shared_table(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(FX, FY, FZ);
    afni_voxel *va = malloc(sizeof(afni_voxel) * FN);
    afni_voxel *vb = malloc(sizeof(afni_voxel) * FN);
    static float edited[256];
    static afni_ctx a, b, f;
    static unsigned char img_a[FW * FH * 3], before[FW * FH * 3];

    assert_non_null(va);
    assert_non_null(vb);
    afni_tables();
    afni_voxels(va, sc);
    memcpy(vb, va, sizeof(afni_voxel) * FN);
    afni_setup(&a, va, afni_opatable);
    afni_setup(&b, vb, afni_opatable);
    afni_view(a.vpc, 30, 20);
    afni_view(b.vpc, 30, 20);
    for (int mode = 1; mode <= 2; mode++) {
        afni_render(&a, mode);
        afni_render(&b, mode);
        assert_nonblank("afni shared", a.img, sizeof a.img, 80, 300);
        assert_same("afni: two contexts, one table", a.img, b.img,
                    sizeof a.img);
    }
    memcpy(before, a.img, sizeof before);
    for (int i = 0; i < 256; i++)
        afni_opatable[i] = i < 140 ? 0.0f : 1.0f;
    memcpy(edited, afni_opatable, sizeof edited);
    afni_setup(&f, va, edited);
    afni_view(f.vpc, 30, 20);
    for (int mode = 1; mode <= 2; mode++) {
        afni_render(&a, mode);          /* reclassifies (mode 2) */
        memcpy(img_a, a.img, sizeof img_a);
        afni_render(&b, mode);
        afni_render(&f, mode);
        assert_nonblank("afni edited", img_a, sizeof img_a, 80, 100);
        assert_true(tu_count_diff(before, img_a, sizeof img_a) > 300);
        assert_same("afni: edited table, context a vs b", img_a, b.img,
                    sizeof img_a);
        assert_same("afni: edited table vs fresh context", img_a, f.img,
                    sizeof img_a);
    }
    vpDestroyContext(a.vpc);
    vpDestroyContext(b.vpc);
    vpDestroyContext(f.vpc);
    afni_tables();              /* restore for other tests */
    free(va);
    free(vb);
    free(sc);
}

/* VP_RGB, VP_RGBA, VP_ABGR (a 32-bit buffer, as FreeMat's QImage),
 * VP_ALPHA of one scene, with padded scanlines: RGBA is R,G,B,A and ABGR
 * is A,B,G,R in memory, A equals the VP_ALPHA image, and the padding is
 * never written. */
#define PAD 12
static void test_pixel_formats(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(FX, FY, FZ);
    afni_voxel *vox = malloc(sizeof(afni_voxel) * FN);
    static afni_ctx c;
    static unsigned char rgb[FH][FW * 3 + PAD], rgba[FH][FW * 4 + PAD];
    static unsigned char alpha[FH][FW + PAD];
    static uint32_t abgr[FH][FW + PAD / 4];

    assert_non_null(vox);
    afni_tables();
    afni_voxels(vox, sc);
    afni_setup(&c, vox, afni_opatable);
    afni_view(c.vpc, 25, -30);
    CHECK(vpClassifyVolume(c.vpc));
    memset(rgb, 0xA5, sizeof rgb);
    memset(rgba, 0xA5, sizeof rgba);
    memset(alpha, 0xA5, sizeof alpha);
    memset(abgr, 0xA5, sizeof abgr);
    CHECK(vpSetImage(c.vpc, &rgb[0][0], FW, FH, FW * 3 + PAD, VP_RGB));
    CHECK(vpRenderClassifiedVolume(c.vpc));
    CHECK(vpSetImage(c.vpc, &rgba[0][0], FW, FH, FW * 4 + PAD, VP_RGBA));
    CHECK(vpRenderClassifiedVolume(c.vpc));
    CHECK(vpSetImage(c.vpc, &alpha[0][0], FW, FH, FW + PAD, VP_ALPHA));
    CHECK(vpRenderClassifiedVolume(c.vpc));
    CHECK(vpSetImage(c.vpc, (unsigned char *)&abgr[0][0], FW, FH,
                     (int)sizeof abgr[0], VP_ABGR));
    CHECK(vpRenderClassifiedVolume(c.vpc));

    size_t nz_alpha = 0, nz_rgb = 0;
    const uint32_t one = 1;
    const int little_endian = *(const unsigned char *)&one == 1;
    for (int y = 0; y < FH; y++) {
        const unsigned char *ab = (const unsigned char *)abgr[y];
        for (int x = 0; x < FW; x++) {
            const unsigned char *p = &rgb[y][3 * x];
            const unsigned char *q = &rgba[y][4 * x];
            unsigned a = alpha[y][x];
            uint32_t w = abgr[y][x];
            if (q[0] != p[0] || q[1] != p[1] || q[2] != p[2] || q[3] != a)
                fail_msg("RGBA at (%d,%d): %d %d %d %d, RGB %d %d %d, A %u",
                         x, y, q[0], q[1], q[2], q[3], p[0], p[1], p[2], a);
            if (ab[4 * x] != a || ab[4 * x + 1] != p[2] ||
                ab[4 * x + 2] != p[1] || ab[4 * x + 3] != p[0])
                fail_msg("ABGR at (%d,%d): %d %d %d %d, RGB %d %d %d, A %u",
                         x, y, ab[4 * x], ab[4 * x + 1], ab[4 * x + 2],
                         ab[4 * x + 3], p[0], p[1], p[2], a);
            /* as a 32-bit word on a little-endian host (FreeMat's view) */
            if (little_endian)
                assert_true(w == (a | (uint32_t)p[2] << 8 |
                                  (uint32_t)p[1] << 16 |
                                  (uint32_t)p[0] << 24));
            nz_alpha += a > 100;
            nz_rgb += p[0] > 100 || p[1] > 100 || p[2] > 100;
        }
        for (int k = 0; k < PAD; k++) {
            assert_int_equal(rgb[y][FW * 3 + k], 0xA5);
            assert_int_equal(rgba[y][FW * 4 + k], 0xA5);
            assert_int_equal(alpha[y][FW + k], 0xA5);
            assert_int_equal(((unsigned char *)&abgr[y][FW])[k], 0xA5);
        }
    }
    printf("# pixel formats: %zu pixels alpha > 100, %zu with a channel "
           "> 100\n", nz_alpha, nz_rgb);
    assert_true(nz_alpha > 300);
    assert_true(nz_rgb > 300);
    vpDestroyContext(c.vpc);
    free(vox);
    free(sc);
}

/* A mirrored model scale (VolPack puts voxel i at (i - len/2)/maxdim, so
 * a mirror also moves the volume by one voxel): rendering volume A with
 * MODEL = R T(-s e) S (S the mirror along e, s = 1/maxdim) must give the
 * image of the application-mirrored volume B with MODEL = R, when R is a
 * rotation about the mirrored axis (then the shears are the same and
 * every sample is taken at mirrored positions with mirrored weights).
 * The image size puts the mirrored axis on whole pixels (1 voxel = 1
 * pixel).  Measured: identical, for x and y mirrors, with and without
 * an anisotropic scale on the other axes. */
static void test_afni_mirror(void **state)
{
    (void)state;
    /* FX = 32 = maxdim: s = 1/32, exact */
    unsigned char *sa = make_scalars(FX, FY, FZ);
    unsigned char *sb = malloc(FN);
    afni_voxel *va = malloc(sizeof(afni_voxel) * FN);
    afni_voxel *vb = malloc(sizeof(afni_voxel) * FN);
    unsigned char *img_a = malloc(64 * 64 * 3), *img_b = malloc(64 * 64 * 3);

    assert_non_null(sb);
    assert_non_null(va);
    assert_non_null(vb);
    assert_non_null(img_a);
    assert_non_null(img_b);
    afni_tables();
    afni_voxels(va, sa);
    for (int axis = 0; axis < 2; axis++) {
        for (int aniso = 0; aniso < 2; aniso++) {
            /* B = A mirrored, voxel records and all */
            for (int z = 0; z < FZ; z++)
                for (int y = 0; y < FY; y++)
                    for (int x = 0; x < FX; x++) {
                        int mx = axis == 0 ? FX - 1 - x : x;
                        int my = axis == 1 ? FY - 1 - y : y;
                        vb[((size_t)z * FY + y) * FX + x] =
                            va[((size_t)z * FY + my) * FX + mx];
                    }
            /* the mirrored axis spans its image size in pixels: 32 */
            int w = axis == 0 ? 32 : 56, h = axis == 0 ? 48 : 32;
            vpContext *ca = vpCreateContext(), *cb = vpCreateContext();
            vpContext *cc[2] = {ca, cb};
            afni_voxel *vv[2] = {va, vb};
            unsigned char *ii[2] = {img_a, img_b};
            for (int k = 0; k < 2; k++) {
                vpContext *vpc = cc[k];
                CHECK(vpSetVolumeSize(vpc, FX, FY, FZ));
                CHECK(vpSetVoxelSize(vpc, sizeof(afni_voxel), 2, 1, 1));
                CHECK(vpSetVoxelField(vpc, 0, 2, 0, AFNI_NCOL - 1));
                CHECK(vpSetVoxelField(vpc, 1, 2, 2, 255));
                CHECK(vpSetRawVoxels(vpc, vv[k],
                                     (int)(sizeof(afni_voxel) * FN), 4,
                                     4 * FX, 4 * FX * FY));
                CHECK(vpSetClassifierTable(vpc, 0, 1, afni_opatable,
                                           sizeof afni_opatable));
                CHECK(vpSetLookupShader(vpc, 3, 1, 0, afni_cmap,
                                        sizeof afni_cmap, 0, NULL, 0));
                CHECK(vpSetImage(vpc, ii[k], w, h, 3 * w, VP_RGB));
                CHECK(vpCurrentMatrix(vpc, VP_MODEL));
                /* concat right: M = R (T S) */
                CHECK(vpRotate(vpc, axis == 0 ? VP_X_AXIS : VP_Y_AXIS,
                               axis == 0 ? 28.0 : -33.0));
                if (aniso)
                    CHECK(vpScale(vpc, axis == 0 ? 1.0 : 0.8,
                                  axis == 0 ? 0.75 : 1.0, 1.25));
                if (k == 0) {
                    double s = 1.0 / FX;
                    CHECK(vpTranslate(vpc, axis == 0 ? -s : 0.0,
                                      axis == 1 ? -s : 0.0, 0.0));
                    CHECK(vpScale(vpc, axis == 0 ? -1.0 : 1.0,
                                  axis == 1 ? -1.0 : 1.0, 1.0));
                }
                CHECK(vpClassifyVolume(vpc));
            }
            for (int path = 0; path < 2; path++) {
                char what[80];
                for (int k = 0; k < 2; k++) {
                    memset(ii[k], 0xA5, (size_t)w * h * 3);
                    if (path == 0)
                        CHECK(vpRenderClassifiedVolume(cc[k]));
                    else
                        CHECK(vpRenderRawVolume(cc[k]));
                }
                snprintf(what, sizeof what, "mirror %c%s (%s)", "xy"[axis],
                         aniso ? " + anisotropic scale" : "",
                         path ? "raw" : "classified");
                assert_nonblank(what, img_a, (size_t)w * h * 3, 80, 60);
                printf("# %s: %zu of %d bytes differ, max error %d\n", what,
                       tu_count_diff(img_a, img_b, (size_t)w * h * 3),
                       w * h * 3,
                       tu_max_abs_error(img_a, img_b, (size_t)w * h * 3));
                assert_same(what, img_a, img_b, (size_t)w * h * 3);
            }
            vpDestroyContext(ca);
            vpDestroyContext(cb);
        }
    }
    free(img_a);
    free(img_b);
    free(va);
    free(vb);
    free(sb);
    free(sa);
}

/* ------------------------------------------------------------------ */
/* Amrvis                                                               */
/* ------------------------------------------------------------------ */

typedef struct {
    int16_t normal;             /* normal, or the palette index */
    uint8_t density;
    uint8_t gradient;
} amrvis_voxel;

#define MX 36
#define MY 30
#define MZ 26
#define MN (MX * MY * MZ)
#define MW 97
#define MH 301

typedef struct {
    vpContext *vpc;
    amrvis_voxel vox[MN];
    float dens_table[256];
    float value_shade[256];
    float light_shade[VP_NORM_MAX + 1];
    unsigned char img[MW * MH];
} amrvis;

static void amrvis_common(amrvis *m, int value_model)
{
    vpContext *vpc = vpCreateContext();
    assert_non_null(vpc);
    m->vpc = vpc;
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpSetVolumeSize(vpc, MX, MY, MZ));
    CHECK(vpSetVoxelSize(vpc, sizeof(amrvis_voxel), 3, 2, 1));
    CHECK(vpSetVoxelField(vpc, 0, 2, 0, value_model ? 255 : VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, 2, 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, 3, 255));      /* not 221 */
    CHECK(vpSetRawVoxels(vpc, m->vox, sizeof m->vox, 4, 4 * MX,
                         4 * MX * MY));
    for (int i = 0; i < 256; i++) {
        m->dens_table[i] = i < 30 ? 0.0f : i < 120 ? (i - 30) / 90.0f : 1.0f;
        m->value_shade[i] = (float)i;               /* palette index */
    }
    CHECK(vpSetClassifierTable(vpc, 0, 1, m->dens_table,
                               sizeof m->dens_table));
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.02));
    if (value_model) {
        CHECK(vpSetLookupShader(vpc, 1, 1, 0, m->value_shade,
                                sizeof m->value_shade, 0, NULL, 0));
    } else {
        CHECK(vpSetLookupShader(vpc, 1, 1, 0, m->light_shade,
                                sizeof m->light_shade, 0, NULL, 0));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                            0.28, 0.28, 0.28));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                            0.35, 0.35, 0.35));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                            0.39, 0.39, 0.39));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                            10.0, 0.0, 0.0));
        CHECK(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
        CHECK(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
        CHECK(vpEnable(vpc, VP_LIGHT0, 1));
        CHECK(vpShadeTable(vpc));
    }
    /* "undo volpack's aspect ratio scaling": +-Length * aspect */
    double len = 0.6, aspect = (double)MW / MH;
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -len * aspect, len * aspect, -len, len,
                   -len, len));
    CHECK(vpSetImage(vpc, m->img, MW, MH, MW, VP_LUMINANCE));
}

static void amrvis_view(vpContext *vpc, double yaw, double pitch)
{
    vpMatrix4 r, a, b;
    m_rot(a, VP_Y_AXIS, yaw);
    m_rot(b, VP_X_AXIS, pitch);
    m_mul(r, b, a);
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpSetMatrix(vpc, r));
}

/* Value model: an opaque block of constant density 200 at the front
 * (z < 6); the centre pixel of a front view shows palette index 200.  Measured:
 * octree+classify+raw == classified; fast vs brute: worst PSNR 58.1 dB,
 * max error 3 over 3 views.  Bounds: 4 dB and 2 levels of margin.  Centre
 * pixel measured 200 on both (accepted: 197..200, truncation of a
 * composited 200 may lose a level). */
#define AMRVIS_MIN_PSNR 54.0
#define AMRVIS_MAX_ERR  5

static void test_amrvis_value_model(void **state)
{
    (void)state;
    amrvis *m = calloc(1, sizeof *m);
    unsigned char *sc = make_scalars(MX, MY, MZ);
    static unsigned char fast[MW * MH], brute[MW * MH];
    static const double views[3][2] = {{0, 0}, {40, 30}, {100, -20}};

    assert_non_null(m);
    for (int z = 0; z < MZ; z++)
        for (int y = 0; y < MY; y++)
            for (int x = 0; x < MX; x++) {
                size_t i = ((size_t)z * MY + y) * MX + x;
                int d = sc[i];
                /* in front of everything else: the first slices */
                if (abs(2 * x - MX) < 8 && abs(2 * y - MY) < 8 && z < 6)
                    d = 200;
                m->vox[i].density = (uint8_t)d;
                m->vox[i].normal = (int16_t)d;      /* palette index */
                m->vox[i].gradient = 0;
            }
    amrvis_common(m, 1);
    /* "pre-classify" off: octree, vpClassifyVolume, vpRenderRawVolume */
    CHECK(vpMinMaxOctreeThreshold(m->vpc, 0, 4));
    CHECK(vpCreateMinMaxOctree(m->vpc, 1, 4));
    CHECK(vpClassifyVolume(m->vpc));
    for (int v = 0; v < 3; v++) {
        char what[64];
        amrvis_view(m->vpc, views[v][0], views[v][1]);
        memset(m->img, 0xA5, sizeof m->img);
        CHECK(vpRenderRawVolume(m->vpc));
        memcpy(fast, m->img, sizeof fast);
        assert_nonblank("amrvis value", fast, sizeof fast, 60, 300);
        memset(m->img, 0xA5, sizeof m->img);
        CHECK(vpRenderClassifiedVolume(m->vpc));
        assert_same("amrvis raw+octree vs classified", fast, m->img,
                    sizeof fast);
        memset(m->img, 0xA5, sizeof m->img);
        CHECK(vpBruteForceRender(m->vpc));
        memcpy(brute, m->img, sizeof brute);
        if (v == 0) {
            int cf = fast[(MH / 2) * MW + MW / 2];
            int cb = brute[(MH / 2) * MW + MW / 2];
            printf("# amrvis centre pixel: fast %d, brute %d (index 200)\n",
                   cf, cb);
            assert_true(cf >= 197 && cf <= 200);
            assert_true(cb >= 197 && cb <= 200);
        }
        snprintf(what, sizeof what, "amrvis value fast vs brute, view %d",
                 v);
        compare_img(what, fast, brute, sizeof fast, AMRVIS_MIN_PSNR,
                    AMRVIS_MAX_ERR);
    }
    keep_pgm("legacy_amrvis_value.pgm", fast, MW, MH);
    vpDestroyContext(m->vpc);
    free(m);
    free(sc);
}

/* Lighting model: vpClassifyScalars straight from the scalars must give
 * the same image as vpVolumeNormals + vpClassifyVolume.  Measured: equal;
 * fast vs brute PSNR 59.2 dB, max error 2.  Bounds: 4 dB and 2 levels of
 * margin. */
#define AMRVIS_LIGHT_MIN_PSNR 55.0
#define AMRVIS_LIGHT_MAX_ERR  4

static void test_amrvis_lighting(void **state)
{
    (void)state;
    amrvis *m = calloc(1, sizeof *m);
    unsigned char *sc = make_scalars(MX, MY, MZ);
    static unsigned char a[MW * MH], b[MW * MH];

    assert_non_null(m);
    amrvis_common(m, 0);
    amrvis_view(m->vpc, 35, 25);
    CHECK(vpClassifyScalars(m->vpc, sc, MN, 1, 2, 0));
    memset(m->img, 0xA5, sizeof m->img);
    CHECK(vpRenderClassifiedVolume(m->vpc));
    memcpy(a, m->img, sizeof a);
    assert_nonblank("amrvis lighting", a, sizeof a, 60, 300);
    CHECK(vpDestroyClassifiedVolume(m->vpc));
    CHECK(vpVolumeNormals(m->vpc, sc, MN, 1, 2, 0));
    CHECK(vpClassifyVolume(m->vpc));
    memset(m->img, 0xA5, sizeof m->img);
    CHECK(vpRenderClassifiedVolume(m->vpc));
    assert_same("amrvis vpClassifyScalars vs vpVolumeNormals+Classify", a,
                m->img, sizeof a);
    memset(m->img, 0xA5, sizeof m->img);
    CHECK(vpBruteForceRender(m->vpc));
    memcpy(b, m->img, sizeof b);
    compare_img("amrvis lighting fast vs brute", a, b, sizeof a,
                AMRVIS_LIGHT_MIN_PSNR, AMRVIS_LIGHT_MAX_ERR);
    keep_pgm("legacy_amrvis_light.pgm", a, MW, MH);
    vpDestroyContext(m->vpc);
    free(m);
    free(sc);
}

/* ------------------------------------------------------------------ */
/* DeskVox (Virvo)                                                      */
/* ------------------------------------------------------------------ */

typedef struct {
    uint16_t normal;
    uint8_t scalar;
    uint8_t gradient;
    uint8_t pad[4];             /* padding after the fields */
} dv_voxel;

#define DX 32
#define DY 26
#define DZ 22
#define DN (DX * DY * DZ)
#define NMAT 5                  /* VP_MAX_MATERIAL - 1 */

typedef struct {
    vpContext *vpc;
    dv_voxel vox[DN];
    float alpha_tf[256], grad_tf[VP_GRAD_MAX + 1];
    float color[(VP_NORM_MAX + 1) * NMAT * 3];
    float weight[256 * NMAT];
    unsigned char *img;
    int w, h;
} deskvox;

static void deskvox_setup(deskvox *d, const unsigned char *sc, int w, int h)
{
    static const double mats[NMAT][3] = {
        {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0.8, 0.8, 0.8}, {1, 1, 0}
    };
    vpContext *vpc = vpCreateContext();
    assert_non_null(vpc);
    d->vpc = vpc;
    d->w = w;
    d->h = h;
    d->img = malloc((size_t)w * h * 3);
    assert_non_null(d->img);
    memset(d->vox, 0x77, sizeof d->vox);    /* padding bytes: garbage */
    CHECK(vpSetVolumeSize(vpc, DX, DY, DZ));
    CHECK(vpSetVoxelSize(vpc, sizeof(dv_voxel), 3, 2, 2));
    CHECK(vpSetVoxelField(vpc, 0, 2, offsetof(dv_voxel, normal),
                          VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, offsetof(dv_voxel, scalar), 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, offsetof(dv_voxel, gradient),
                          VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, d->vox, sizeof d->vox, sizeof(dv_voxel),
                         sizeof(dv_voxel) * DX, sizeof(dv_voxel) * DX * DY));
    CHECK(vpVolumeNormals(vpc, (unsigned char *)sc, DN, 1, 2, 0));
    for (int i = 0; i < 256; i++)
        d->alpha_tf[i] = i < 25 ? 0.0f : (float)((i - 25) / 230.0 * 0.8);
    for (int i = 0; i <= VP_GRAD_MAX; i++)
        d->grad_tf[i] = 1.0f;
    CHECK(vpSetClassifierTable(vpc, 0, 1, d->alpha_tf, sizeof d->alpha_tf));
    CHECK(vpSetClassifierTable(vpc, 1, 2, d->grad_tf, sizeof d->grad_tf));
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
    CHECK(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0));    /* brute: no ERT */
    /* weights: a partition of unity over the scalar range, tents */
    for (int s = 0; s < 256; s++) {
        double t = s / 255.0 * (NMAT - 1), sum = 0.0;
        for (int k = 0; k < NMAT; k++) {
            double wk = 1.0 - fabs(t - k);
            d->weight[s * NMAT + k] = (float)(wk > 0 ? wk : 0);
            sum += wk > 0 ? wk : 0;
        }
        assert_true(fabs(sum - 1.0) < 1e-9);
    }
    CHECK(vpSetLookupShader(vpc, 3, NMAT, 0, d->color, sizeof d->color, 1,
                            d->weight, sizeof d->weight));
    for (int k = 0; k < NMAT; k++) {
        const double *c = mats[k];
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0 + k, VP_AMBIENT, VP_BOTH_SIDES,
                            0.2 * c[0], 0.2 * c[1], 0.2 * c[2]));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0 + k, VP_DIFFUSE, VP_BOTH_SIDES,
                            0.6 * c[0], 0.6 * c[1], 0.6 * c[2]));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0 + k, VP_SPECULAR,
                            VP_BOTH_SIDES, 0.3, 0.3, 0.3));
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0 + k, VP_SHINYNESS,
                            VP_BOTH_SIDES, 8.0, 0, 0));
    }
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_RIGHT));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, -0.6, 0.6, 1.0));
    CHECK(vpSetLight(vpc, VP_LIGHT1, VP_DIRECTION, 0.6, 0.6, 1.0));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    CHECK(vpSetLight(vpc, VP_LIGHT1, VP_COLOR, 1.0, 1.0, 1.0));
    CHECK(vpEnable(vpc, VP_LIGHT0, 1));
    CHECK(vpEnable(vpc, VP_LIGHT1, 1));
    CHECK(vpSetImage(vpc, d->img, w, h, 3 * w, VP_RGB));
}

/* "Sticky lights": the shade table under MODEL = identity, MODEL kept. */
static void deskvox_shade(vpContext *vpc)
{
    vpMatrix4 saved, id;
    m_ident(id);
    CHECK(vpGetMatrix(vpc, VP_MODEL, saved));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpSetMatrix(vpc, id));
    CHECK(vpShadeTable(vpc));
    CHECK(vpSetMatrix(vpc, saved));
}

/* MODEL = rotations, vpTranslate(pos), vpScale(dx nx, -dy ny, dz nz):
 * anisotropic, mirroring Y; PROJECT from a GL ortho. */
static void deskvox_view(deskvox *d, double yaw, double pitch)
{
    vpContext *vpc = d->vpc;
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.9, 0.9, -0.75, 0.75, -1.0, 1.0));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_X_AXIS, -pitch));
    CHECK(vpRotate(vpc, VP_Y_AXIS, -yaw));
    CHECK(vpTranslate(vpc, 0.05, -0.03, 0.0));
    /* non-cubic voxels (1 : 1.1 : 1.4), y mirrored */
    CHECK(vpScale(vpc, 1.0, -1.1, 1.4));
}

/* Measured over 3 views (classified == raw, bit for bit): worst PSNR
 * 65.7 dB, max error 2 (RGB bytes).  Bounds: 4 dB and 2 levels of
 * margin. */
#define DV_MIN_PSNR 61.0
#define DV_MAX_ERR  4

static void test_deskvox(void **state)
{
    (void)state;
    deskvox *d = calloc(1, sizeof *d);
    unsigned char *sc = make_scalars(DX, DY, DZ);
    const int w = 120, h = 96;
    size_t n = (size_t)w * h * 3;
    unsigned char *fast = malloc(n), *brute = malloc(n), *one = malloc(n);
    static const double views[3][2] = {{0, 0}, {30, 20}, {-70, 45}};

    assert_non_null(d);
    assert_non_null(fast);
    assert_non_null(brute);
    assert_non_null(one);
    deskvox_setup(d, sc, w, h);
    /* the padding bytes are not touched by vpVolumeNormals */
    for (int i = 0; i < DN; i++)
        for (int k = 0; k < 4; k++)
            assert_int_equal(d->vox[i].pad[k], 0x77);
    CHECK(vpClassifyVolume(d->vpc));
    for (int v = 0; v < 3; v++) {
        char what[64];
        deskvox_view(d, views[v][0], views[v][1]);
        deskvox_shade(d->vpc);
        memset(d->img, 0xA5, n);
        CHECK(vpRenderClassifiedVolume(d->vpc));
        memcpy(fast, d->img, n);
        for (int c = 0; c < 3; c++)
            assert_true(max_channel(fast, (size_t)w * h, 3, c) > 60);
        memset(d->img, 0xA5, n);
        CHECK(vpRenderRawVolume(d->vpc));
        assert_same("deskvox classified vs raw", fast, d->img, n);
        memset(d->img, 0xA5, n);
        CHECK(vpBruteForceRender(d->vpc));
        memcpy(brute, d->img, n);
        snprintf(what, sizeof what, "deskvox RGB fast vs brute, view %d",
                 v);
        compare_img(what, fast, brute, n, DV_MIN_PSNR, DV_MAX_ERR);
    }
    /* LIGHT1 toggled off, then on again */
    CHECK(vpEnable(d->vpc, VP_LIGHT1, 0));
    deskvox_shade(d->vpc);
    CHECK(vpRenderClassifiedVolume(d->vpc));
    memcpy(one, d->img, n);
    assert_true(tu_count_diff(one, fast, n) > 200);
    assert_true(tu_mean(one, n) < tu_mean(fast, n));
    CHECK(vpEnable(d->vpc, VP_LIGHT1, 1));
    deskvox_shade(d->vpc);
    CHECK(vpRenderClassifiedVolume(d->vpc));
    assert_same("deskvox LIGHT1 off/on", fast, d->img, n);
    vpDestroyContext(d->vpc);
    free(d->img);
    free(d);
    free(fast);
    free(brute);
    free(one);
    free(sc);
}

/* The mirror identity of test_afni_mirror with Virvo's lighting: the two
 * lights (-0.6, 0.6, 1) and (0.6, 0.6, 1) are mirror images in x, so the
 * shade table of an x-mirrored normal is the same light sum in the other
 * order.  MODEL = Rx T(-s) Sx against the data mirrored in x, five
 * materials, RGB, W = 32 (1 voxel = 1 pixel in x).  Measured: identical
 * images (classified and raw). */
static void test_deskvox_mirror(void **state)
{
    (void)state;
    deskvox *a = calloc(1, sizeof *a), *b = calloc(1, sizeof *b);
    unsigned char *sa = make_scalars(DX, DY, DZ);
    unsigned char *sb = malloc(DN);
    const int w = 32, h = 40;
    size_t n = (size_t)w * h * 3;

    assert_non_null(a);
    assert_non_null(b);
    assert_non_null(sb);
    mirror_scalars(sa, sb, DX, DY, DZ, 0);
    deskvox_setup(a, sa, w, h);
    deskvox_setup(b, sb, w, h);
    deskvox *dd[2] = {a, b};
    for (int k = 0; k < 2; k++) {
        vpContext *vpc = dd[k]->vpc;
        CHECK(vpShadeTable(vpc));               /* MODEL = identity */
        CHECK(vpCurrentMatrix(vpc, VP_MODEL));
        CHECK(vpRotate(vpc, VP_X_AXIS, 24.0));
        CHECK(vpScale(vpc, 1.0, 0.9, 1.2));
        if (k == 0) {
            CHECK(vpTranslate(vpc, -1.0 / DX, 0.0, 0.0));
            CHECK(vpScale(vpc, -1.0, 1.0, 1.0));
        }
        CHECK(vpClassifyVolume(vpc));
    }
    for (int path = 0; path < 2; path++) {
        for (int k = 0; k < 2; k++) {
            memset(dd[k]->img, 0xA5, n);
            if (path == 0)
                CHECK(vpRenderClassifiedVolume(dd[k]->vpc));
            else
                CHECK(vpRenderRawVolume(dd[k]->vpc));
        }
        printf("# deskvox mirror (%s): %zu of %zu bytes differ, max error "
               "%d\n", path ? "raw" : "classified",
               tu_count_diff(a->img, b->img, n), n,
               tu_max_abs_error(a->img, b->img, n));
        assert_nonblank("deskvox mirror", a->img, n, 60, 60);
        assert_same("deskvox mirrored scale vs mirrored data", a->img,
                    b->img, n);
    }
    vpDestroyContext(a->vpc);
    vpDestroyContext(b->vpc);
    free(a->img);
    free(b->img);
    free(a);
    free(b);
    free(sb);
    free(sa);
}

/* ------------------------------------------------------------------ */
/* luaimg                                                               */
/* ------------------------------------------------------------------ */

typedef struct {
    uint8_t pad0[2];
    uint16_t rgb16;             /* 4:4:4 colour index, at offset 2 */
    uint8_t scalar;
    uint8_t gradient;
    uint8_t pad1[2];
} lua_voxel;

#define LX 30
#define LY 32
#define LZ 28
#define LN (LX * LY * LZ)
#define LW 80
#define LH 64

static float lua_cmap[(VP_NORM_MAX + 1) * 3];

/* Builds a luaimg context over vox with the given strides (in voxels). */
static vpContext *lua_setup(lua_voxel *vox, int sx, int sy, int sz,
                            const unsigned char *sc, unsigned char *img)
{
    static float opac[256];
    vpContext *vpc = vpCreateContext();
    assert_non_null(vpc);
    for (int i = 0; i < 256; i++)
        opac[i] = i < 40 ? 0.0f : 0.7f;
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpSetVolumeSize(vpc, LX, LY, LZ));
    CHECK(vpSetVoxelSize(vpc, sizeof(lua_voxel), 3, 2, 1));
    CHECK(vpSetVoxelField(vpc, 0, 2, offsetof(lua_voxel, rgb16),
                          VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, offsetof(lua_voxel, scalar), 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, offsetof(lua_voxel, gradient),
                          VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, vox, (int)(sizeof(lua_voxel) * LN),
                         (int)sizeof(lua_voxel) * sx,
                         (int)sizeof(lua_voxel) * sy,
                         (int)sizeof(lua_voxel) * sz));
    /* scalars and gradients only: the colour field is left alone */
    CHECK(vpVolumeNormals(vpc, (unsigned char *)sc, LN, 1, 2,
                          VP_SKIP_FIELD));
    CHECK(vpSetClassifierTable(vpc, 0, 1, opac, sizeof opac));
    CHECK(vpSetLookupShader(vpc, 3, 1, 0, lua_cmap, sizeof lua_cmap, 0,
                            NULL, 0));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.85, 0.85, -0.85, 0.85, -0.85,
                   0.85));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_Z_AXIS, 20.0));
    CHECK(vpRotate(vpc, VP_Y_AXIS, 35.0));
    CHECK(vpRotate(vpc, VP_X_AXIS, -25.0));
    CHECK(vpSetImage(vpc, img, LW, LH, 3 * LW, VP_RGB));
    return vpc;
}

/* Measured: x-fastest and z-fastest layouts render identically; fast vs
 * brute PSNR 63.8 dB, max error 5.  Bounds: 4 dB and 2 levels of margin.
 * The table's red entry of 400 saturates to 255 (no wrap). */
#define LUA_MIN_PSNR 59.0
#define LUA_MAX_ERR  7

static void test_luaimg(void **state)
{
    (void)state;
    unsigned char *sc = make_scalars(LX, LY, LZ);
    lua_voxel *va = malloc(sizeof(lua_voxel) * LN);
    lua_voxel *vb = malloc(sizeof(lua_voxel) * LN);
    static unsigned char ia[LW * LH * 3], ib[LW * LH * 3], br[LW * LH * 3];

    assert_non_null(va);
    assert_non_null(vb);
    /* 4:4:4 colours on the 0..240 scale, plus a hot red of 400 */
    for (int i = 0; i <= VP_NORM_MAX; i++) {
        lua_cmap[3 * i + 0] = (float)(((i >> 8) & 15) * 16);
        lua_cmap[3 * i + 1] = (float)(((i >> 4) & 15) * 16);
        lua_cmap[3 * i + 2] = (float)((i & 15) * 16);
    }
    lua_cmap[3 * 0xF00] = 400.0f;       /* index 3840: red 400 */
    /* colour index by position: x-fastest (a) and z-fastest (b) */
    for (int z = 0; z < LZ; z++)
        for (int y = 0; y < LY; y++)
            for (int x = 0; x < LX; x++) {
                int c = x < LX / 2 ? 0xF00 : (y < LY / 2 ? 0x0F0 : 0x08F);
                lua_voxel v;
                memset(&v, 0xEE, sizeof v);
                v.rgb16 = (uint16_t)c;
                va[((size_t)z * LY + y) * LX + x] = v;
                vb[((size_t)x * LY + y) * LZ + z] = v;
            }
    vpContext *ca = lua_setup(va, 1, LX, LX * LY, sc, ia);
    vpContext *cb = lua_setup(vb, LZ * LY, LZ, 1, sc, ib);
    /* VP_SKIP_FIELD: field 0 and the padding keep their values */
    for (int z = 0; z < LZ; z++)
        for (int y = 0; y < LY; y++)
            for (int x = 0; x < LX; x++) {
                const lua_voxel *p = &va[((size_t)z * LY + y) * LX + x];
                const lua_voxel *q = &vb[((size_t)x * LY + y) * LZ + z];
                int c = x < LX / 2 ? 0xF00 : (y < LY / 2 ? 0x0F0 : 0x08F);
                assert_int_equal(p->rgb16, c);
                assert_int_equal(p->pad0[0], 0xEE);
                assert_int_equal(p->pad1[1], 0xEE);
                assert_int_equal(p->scalar,
                                 sc[((size_t)z * LY + y) * LX + x]);
                assert_memory_equal(p, q, sizeof *p);
            }
    CHECK(vpRenderRawVolume(ca));
    CHECK(vpRenderRawVolume(cb));
    assert_nonblank("luaimg", ia, sizeof ia, 100, 300);
    assert_same("luaimg x-fastest vs z-fastest", ia, ib, sizeof ia);
    CHECK(vpBruteForceRender(ca));
    memcpy(br, ia, sizeof br);
    CHECK(vpRenderRawVolume(ca));
    compare_img("luaimg RGB raw vs brute", ia, br, sizeof ia, LUA_MIN_PSNR,
                LUA_MAX_ERR);
    /* the 400 saturates: some red bytes are 255 and none wraps to a small
     * value inside the red half (its pixels have no green or blue) */
    int max_r = max_channel(ia, LW * LH, 3, 0);
    printf("# luaimg: max red %d\n", max_r);
    assert_int_equal(max_r, 255);
    CHECK(vpClassifyVolume(cb));
    CHECK(vpRenderClassifiedVolume(cb));
    assert_same("luaimg raw vs classified", ia, ib, sizeof ia);
    vpDestroyContext(ca);
    vpDestroyContext(cb);
    free(va);
    free(vb);
    free(sc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_amide_paths),
        cmocka_unit_test(test_amide_inplace_edit),
        cmocka_unit_test(test_amide_stereo),
        cmocka_unit_test(test_amide_free_voxels_first),
        cmocka_unit_test(test_afni_colormap),
        cmocka_unit_test(test_afni_shared_table),
        cmocka_unit_test(test_pixel_formats),
        cmocka_unit_test(test_afni_mirror),
        cmocka_unit_test(test_amrvis_value_model),
        cmocka_unit_test(test_amrvis_lighting),
        cmocka_unit_test(test_deskvox),
        cmocka_unit_test(test_deskvox_mirror),
        cmocka_unit_test(test_luaimg),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
