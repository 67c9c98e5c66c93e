/*
 * test_utils.c: vpExtract, vpTranspose, vpGetImage, vpSetFilter,
 * vpResample, vpResample2D/3D and the filter generators.
 *
 *  - extract round trips against the raw array and every run-length copy;
 *  - transpose, then render: the same image, and the stride rule;
 *  - filters sum to 1 per phase; a constant stays constant; resampling by
 *    1 is the identity for box and linear; up and down sampling of a ramp;
 *  - every error code.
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
#ifdef __linux__
#include <sys/resource.h>
#endif
#include "vp_internal.h"
#include "testutil.h"

/* ------------------------------------------------------------------ */
/* a small volume with 1-, 2- and 4-byte fields                         */
/* ------------------------------------------------------------------ */

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
    uint32_t tag;               /* not a shade field */
} uvoxel;

#define UX 13
#define UY 11
#define UZ 9
#define UN (UX * UY * UZ)
#define UIMG 64

typedef struct {
    vpContext *vpc;
    uvoxel vox[UN];
    unsigned char scalars[UN];
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[VP_NORM_MAX + 1];
    unsigned char image[UIMG * UIMG];
} uvol;

#define UIDX(x, y, z) (((size_t)(z) * UY + (y)) * UX + (x))

static uvol *uvol_new(void)
{
    uvol *u = calloc(1, sizeof(*u));
    vpContext *vpc;
    int x, y, z;
    int dx[] = { 0, 60, 140, 255 };
    float dy[] = { 0.0f, 0.0f, 0.8f, 1.0f };
    int gx[] = { 0, 4, 30, VP_GRAD_MAX };
    float gy[] = { 0.4f, 0.6f, 1.0f, 1.0f };

    assert_non_null(u);
    u->vpc = vpc = vpCreateContext();
    assert_non_null(vpc);
    for (z = 0; z < UZ; z++)
        for (y = 0; y < UY; y++)
            for (x = 0; x < UX; x++) {
                double fx = (x - UX / 2.0) / 4.0, fy = (y - UY / 2.0) / 3.5;
                double fz = (z - UZ / 2.0) / 3.0;
                double v = 250.0 * exp(-(fx * fx + fy * fy + fz * fz)) +
                           30.0 * sin(x * 1.3 + y * 0.4);
                u->scalars[UIDX(x, y, z)] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
                u->vox[UIDX(x, y, z)].tag =
                    (uint32_t)(x * 1000003u + y * 7919u + z * 104729u);
            }
    assert_int_equal(vpSetVolumeSize(vpc, UX, UY, UZ), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(uvoxel), 4, 3, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 3, 4, 4, 0x7fffffff), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, u->vox, sizeof(u->vox),
                                    sizeof(uvoxel), sizeof(uvoxel) * UX,
                                    sizeof(uvoxel) * UX * UY), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, u->scalars, UN, 1, 2, 0), VP_OK);
    assert_int_equal(vpRamp(u->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(u->gramp, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, u->dramp,
                                          sizeof(u->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, u->gramp,
                                          sizeof(u->gramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, u->shade,
                                       sizeof(u->shade), 0, NULL, 0), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 0.6, 0.6, 0.6), VP_OK);
    assert_int_equal(vpSetImage(vpc, u->image, UIMG, UIMG, UIMG,
                                VP_LUMINANCE), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, 25.0), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, -20.0), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    return u;
}

static void uvol_free(uvol *u)
{
    vpDestroyContext(u->vpc);
    free(u);
}

/* The classifier's opacity of a voxel, as a float product. */
static float uopacity(const uvol *u, const uvoxel *v)
{
    unsigned g = v->gradient > VP_GRAD_MAX ? VP_GRAD_MAX : v->gradient;
    return u->dramp[v->density] * u->gramp[g];
}

static unsigned char ubyte(float op)
{
    float q = 255.0f * op;
    if (!(q > 0.0f)) return 0;
    if (q >= 255.0f) return 255;
    return (unsigned char)(int)q;
}

/* the value of field f (0..3) of a voxel, as an integer */
static uint32_t ufield(const uvoxel *v, int f)
{
    switch (f) {
    case 0: return v->normal;
    case 1: return v->density;
    case 2: return v->gradient;
    default: return v->tag;
    }
}

static const int fsize[4] = { 2, 1, 1, 4 };

static uint32_t rd(const unsigned char *p, int size)
{
    uint16_t s;
    uint32_t l;
    if (size == 1) return p[0];
    if (size == 2) { memcpy(&s, p, 2); return s; }
    memcpy(&l, p, 4);
    return l;
}

/* raw extraction of every field, whole volume and a sub-box with odd
 * strides, against the raw array */
static void test_extract_raw(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    int f, x, y, z;
    (void)state;

    for (f = 0; f < 4; f++) {
        const int s = fsize[f];
        unsigned char *buf = malloc((size_t)UN * s);
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1,
                                   UY - 1, UZ - 1, f, buf, UN * s, s,
                                   s * UX, s * UX * UY), VP_OK);
        for (z = 0; z < UZ; z++)
            for (y = 0; y < UY; y++)
                for (x = 0; x < UX; x++)
                    assert_int_equal(rd(buf + UIDX(x, y, z) * s, s),
                                     ufield(&u->vox[UIDX(x, y, z)], f));
        free(buf);
    }
    /* sub-box 2..9 x 1..6 x 3..8, stored z fastest, then x, then y */
    {
        const int nx = 8, ny = 6, nz = 6, s = 4;
        unsigned char *buf = malloc((size_t)nx * ny * nz * s);
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 2, 1, 3, 9, 6, 8, 3,
                                   buf, nx * ny * nz * s, s * nz,
                                   s * nz * nx, s), VP_OK);
        for (z = 0; z < nz; z++)
            for (y = 0; y < ny; y++)
                for (x = 0; x < nx; x++)
                    assert_int_equal(
                        rd(buf + ((size_t)y * nx * nz + x * nz + z) * s, s),
                        u->vox[UIDX(x + 2, y + 1, z + 3)].tag);
        free(buf);
    }
    /* a single voxel */
    {
        uint16_t n;
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 5, 4, 3, 5, 4, 3, 0,
                                   &n, 2, 2, 2, 2), VP_OK);
        assert_int_equal(n, u->vox[UIDX(5, 4, 3)].normal);
    }
    /* opacity: the product times 255, truncated; min_opacity ignored */
    {
        unsigned char *op = malloc(UN);
        size_t i, low = 0;
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1,
                                   UY - 1, UZ - 1, VP_OPACITY_FIELD, op, UN,
                                   1, UX, UX * UY), VP_OK);
        for (i = 0; i < UN; i++) {
            float o = uopacity(u, &u->vox[i]);
            assert_int_equal(op[i], ubyte(o));
            if (o > 0.0f && o <= 0.05f)
                low++;
        }
        /* voxels below min_opacity still report their opacity */
        assert_true(low > 0);
        free(op);
    }
    /* colour: the shade table entry, truncated */
    {
        unsigned char *c = malloc(UN);
        size_t i;
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1,
                                   UY - 1, UZ - 1, VP_COLOR_FIELD, c, UN, 1,
                                   UX, UX * UY), VP_OK);
        for (i = 0; i < UN; i++) {
            float t = u->shade[u->vox[i].normal];
            assert_int_equal(c[i], t >= 255.0f ? 255 : (int)t);
        }
        free(c);
    }
    uvol_free(u);
}

/* corrected opacity: the view's correction table, raw and classified */
static void test_extract_corrected(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    unsigned char *op = malloc(UN), *co = malloc(UN), *cc = malloc(UN);
    size_t i;
    int diff = 0, a;
    (void)state;

    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1, UY - 1,
                               UZ - 1, VP_OPACITY_FIELD, op, UN, 1, UX,
                               UX * UY), VP_OK);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1, UY - 1,
                               UZ - 1, VP_CORRECTED_OPAC_FIELD, co, UN, 1,
                               UX, UX * UY), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VIEW_AXIS, &a), VP_OK);
    for (i = 0; i < UN; i++) {
        double want = 255.0 * vpc->view.opac_correct[op[i]];
        assert_int_equal(co[i], want >= 255.0 ? 255 : (int)want);
        assert_true(co[i] + 1 >= op[i]);       /* a slanted view: thicker */
        diff += co[i] != op[i];
    }
    assert_true(diff > 0);
    /* classified: the same where kept, 0 elsewhere */
    assert_int_equal(vpExtract(vpc, VP_CLASSIFIED_VOLUME, 0, 0, 0, UX - 1,
                               UY - 1, UZ - 1, VP_CORRECTED_OPAC_FIELD, cc,
                               UN, 1, UX, UX * UY), VP_OK);
    for (i = 0; i < UN; i++) {
        int kept = uopacity(u, &u->vox[i]) > (float)0.05;
        assert_int_equal(cc[i], kept ? co[i] : 0);
    }
    free(op);
    free(co);
    free(cc);
    uvol_free(u);
}

/* classified extraction from every copy against the raw array */
static void test_extract_classified(void **state)
{
    static const int types[] = { VP_CLASSIFIED_VOLUME, VP_CLX_VOLUME,
                                 VP_CLY_VOLUME, VP_CLZ_VOLUME };
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    int t, f;
    size_t i, kept = 0;
    (void)state;

    for (t = 0; t < 4; t++) {
        for (f = -1; f < 3; f++) {
            const int field = f < 0 ? VP_OPACITY_FIELD : f;
            const int s = f < 0 ? 1 : fsize[f];
            unsigned char *buf = malloc((size_t)UN * s);
            memset(buf, 0xEE, (size_t)UN * s);
            assert_int_equal(vpExtract(vpc, types[t], 0, 0, 0, UX - 1,
                                       UY - 1, UZ - 1, field, buf, UN * s,
                                       s, s * UX, s * UX * UY), VP_OK);
            for (i = 0; i < UN; i++) {
                const uvoxel *v = &u->vox[i];
                float o = uopacity(u, v);
                int k = o > (float)0.05;
                uint32_t want = !k ? 0 : f < 0 ? ubyte(o) : ufield(v, f);
                assert_int_equal(rd(buf + i * s, s), want);
                if (t == 0 && f == 0)
                    kept += k;
            }
            free(buf);
        }
    }
    assert_true(kept > 50 && kept < UN - 50);
    /* a sub-box of the X copy */
    {
        const int nx = 5, ny = 7, nz = 4;
        uint16_t *buf = calloc((size_t)nx * ny * nz, 2);
        int x, y, z;
        assert_int_equal(vpExtract(vpc, VP_CLX_VOLUME, 4, 2, 3, 8, 8, 6, 0,
                                   buf, nx * ny * nz * 2, 2, 2 * nx,
                                   2 * nx * ny), VP_OK);
        for (z = 0; z < nz; z++)
            for (y = 0; y < ny; y++)
                for (x = 0; x < nx; x++) {
                    const uvoxel *v = &u->vox[UIDX(x + 4, y + 2, z + 3)];
                    uint16_t want = uopacity(u, v) > (float)0.05 ? v->normal
                                                                 : 0;
                    assert_int_equal(buf[((size_t)z * ny + y) * nx + x],
                                     want);
                }
        free(buf);
    }
    uvol_free(u);
}

/* the stride rule: kaxis gets the largest stride, i is contiguous */
static void check_strides(vpContext *vpc, int kaxis)
{
    int xs, ys, zs, bpv = (int)sizeof(uvoxel);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_XSTRIDE, &xs), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_YSTRIDE, &ys), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_ZSTRIDE, &zs), VP_OK);
    switch (kaxis) {
    case VP_X_AXIS:         /* i = y, j = z, k = x */
        assert_int_equal(ys, bpv);
        assert_int_equal(zs, bpv * UY);
        assert_int_equal(xs, bpv * UY * UZ);
        break;
    case VP_Y_AXIS:         /* i = z, j = x, k = y */
        assert_int_equal(zs, bpv);
        assert_int_equal(xs, bpv * UZ);
        assert_int_equal(ys, bpv * UZ * UX);
        break;
    default:
        assert_int_equal(xs, bpv);
        assert_int_equal(ys, bpv * UX);
        assert_int_equal(zs, bpv * UX * UY);
        break;
    }
}

static void test_transpose(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    uvoxel *orig = malloc(sizeof(u->vox));
    unsigned char brute0[UIMG * UIMG], fast0[UIMG * UIMG];
    uint32_t *tags0 = malloc(UN * 4), *tags = malloc(UN * 4);
    static const int order[] = { VP_X_AXIS, VP_Y_AXIS, VP_Z_AXIS, VP_Y_AXIS,
                                 VP_X_AXIS, VP_Z_AXIS };
    int o;
    (void)state;

    memcpy(orig, u->vox, sizeof(u->vox));
    assert_int_equal(vpBruteForceRender(vpc), VP_OK);
    memcpy(brute0, u->image, sizeof(brute0));
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    memcpy(fast0, u->image, sizeof(fast0));
    assert_true(tu_mean(brute0, sizeof(brute0)) > 1.0);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1, UY - 1,
                               UZ - 1, 3, tags0, UN * 4, 4, 4 * UX,
                               4 * UX * UY), VP_OK);

    for (o = 0; o < 6; o++) {
        assert_int_equal(vpTranspose(vpc, order[o]), VP_OK);
        check_strides(vpc, order[o]);
        /* the same voxels through the new strides */
        assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1,
                                   UY - 1, UZ - 1, 3, tags, UN * 4, 4,
                                   4 * UX, 4 * UX * UY), VP_OK);
        assert_memory_equal(tags, tags0, UN * 4);
        /* the same images: brute force reads the raw array; the
         * classified volume survives and a new one is the same */
        memset(u->image, 0x33, sizeof(u->image));
        assert_int_equal(vpBruteForceRender(vpc), VP_OK);
        assert_memory_equal(u->image, brute0, sizeof(brute0));
        memset(u->image, 0x33, sizeof(u->image));
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        assert_memory_equal(u->image, fast0, sizeof(fast0));
        assert_int_equal(vpClassifyVolume(vpc), VP_OK);
        memset(u->image, 0x33, sizeof(u->image));
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        assert_memory_equal(u->image, fast0, sizeof(fast0));
    }
    /* back to Z: the array is what it was, byte for byte */
    assert_memory_equal(u->vox, orig, sizeof(u->vox));
    /* transposing to the current order changes nothing */
    assert_int_equal(vpTranspose(vpc, VP_Z_AXIS), VP_OK);
    assert_memory_equal(u->vox, orig, sizeof(u->vox));
    free(orig);
    free(tags0);
    free(tags);
    uvol_free(u);
}

static void test_transpose_errors(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    (void)state;

    assert_int_equal(vpTranspose(NULL, VP_X_AXIS), VPERROR_BAD_VALUE);
    assert_int_equal(vpTranspose(vpc, 3), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpTranspose(vpc, VP_NO_AXIS), VPERROR_BAD_OPTION);
    (void)vpGetError(vpc);
    /* chkRaw */
    assert_int_equal(vpSetRawVoxels(vpc, u->vox, sizeof(u->vox) - 8,
                                    sizeof(uvoxel), sizeof(uvoxel) * UX,
                                    sizeof(uvoxel) * UX * UY), VP_OK);
    assert_int_equal(vpTranspose(vpc, VP_X_AXIS), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOLUME);
    /* strides that leave the array */
    assert_int_equal(vpSetRawVoxels(vpc, u->vox, sizeof(u->vox),
                                    sizeof(uvoxel), sizeof(uvoxel) * UX * 2,
                                    sizeof(uvoxel) * UX * UY), VP_OK);
    assert_int_equal(vpTranspose(vpc, VP_X_AXIS), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetVoxelSize(vpc, 0, 4, 3, 2), VP_OK);
    assert_int_equal(vpTranspose(vpc, VP_X_AXIS), VPERROR_BAD_VOXEL);
    uvol_free(u);
}

/* Out of memory: VPERROR_NO_MEMORY and the volume left as it was.  The
 * address-space limit makes the full-size copy fail; where the limit does
 * not bite (valgrind, sanitizers) the test is skipped. */
#if defined(__SANITIZE_ADDRESS__)
#define VP_NO_RLIMIT_TEST 1         /* ASan aborts instead of failing */
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VP_NO_RLIMIT_TEST 1
#endif
#endif

#if defined(__linux__) && !defined(VP_NO_RLIMIT_TEST)
/* through a volatile, so the compiler cannot drop a malloc/free pair and
 * assume the allocation succeeded */
static void *volatile probe_sink;
#endif

static void test_transpose_nomem(void **state)
{
#if defined(__linux__) && !defined(VP_NO_RLIMIT_TEST)
    enum { NX = 256, NY = 256, NZ = 192 };
    const size_t bytes = (size_t)NX * NY * NZ;
    unsigned char *vol = malloc(bytes), *copy;
    unsigned char scal = 0;
    vpContext *vpc = vpCreateContext();
    struct rlimit old, lim;
    unsigned long vm = 0;
    FILE *fp;
    int xs, ys, zs, ok;
    unsigned char want;
    vpResult r;
    void *probe;
    size_t i;
    (void)state;

    memset(&old, 0, sizeof(old));
    assert_non_null(vol);
    for (i = 0; i < bytes; i++)
        vol[i] = (unsigned char)(i * 2654435761u >> 24);
    copy = malloc(4096);
    memcpy(copy, vol + bytes / 2, 4096);
    want = vol[7 + (size_t)NX * 9 + (size_t)NX * NY * 11];
    assert_int_equal(vpSetVolumeSize(vpc, NX, NY, NZ), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 1, 1, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, 0, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, vol, (int)bytes, 1, NX, NX * NY),
                     VP_OK);
    fp = fopen("/proc/self/statm", "r");
    ok = fp != NULL && fscanf(fp, "%lu", &vm) == 1;
    if (fp != NULL)
        fclose(fp);
    if (!ok || getrlimit(RLIMIT_AS, &old) != 0) {
        printf("# cannot read the address space size: skipping\n");
        free(vol);
        free(copy);
        vpDestroyContext(vpc);
        skip();
    }
    lim = old;
    lim.rlim_cur = (rlim_t)vm * 4096u + bytes / 2;
    if (setrlimit(RLIMIT_AS, &lim) != 0) {
        printf("# cannot lower RLIMIT_AS: skipping\n");
        free(vol);
        free(copy);
        vpDestroyContext(vpc);
        skip();
    }
    probe_sink = malloc(bytes);
    probe = probe_sink;
    if (probe != NULL) {
        free(probe);
        setrlimit(RLIMIT_AS, &old);
        printf("# the address-space limit does not stop malloc here: "
               "skipping\n");
        free(vol);
        free(copy);
        vpDestroyContext(vpc);
        skip();
    }
    r = vpTranspose(vpc, VP_X_AXIS);
    setrlimit(RLIMIT_AS, &old);
    assert_int_equal(r, VPERROR_NO_MEMORY);
    assert_int_equal(vpGetError(vpc), VPERROR_NO_MEMORY);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_XSTRIDE, &xs), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_YSTRIDE, &ys), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VOXEL_ZSTRIDE, &zs), VP_OK);
    assert_int_equal(xs, 1);
    assert_int_equal(ys, NX);
    assert_int_equal(zs, NX * NY);
    assert_memory_equal(copy, vol + bytes / 2, 4096);
    /* and with memory it works */
    assert_int_equal(vpTranspose(vpc, VP_X_AXIS), VP_OK);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 7, 9, 11, 7, 9, 11, 0,
                               &scal, 1, 1, 1, 1), VP_OK);
    assert_int_equal(scal, want);
    assert_int_equal(vol[(size_t)7 * NY * NZ + 11 * NY + 9], want);
    free(vol);
    free(copy);
    vpDestroyContext(vpc);
#else
    (void)state;
    printf("# no address-space limit test on this build: skipping\n");
    skip();
#endif
}

static void test_extract_errors(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    unsigned char buf[UN * 4];
    vpContext *empty = vpCreateContext();
    (void)state;

#define EX(type, f, dst, size) \
    vpExtract(vpc, type, 0, 0, 0, UX - 1, UY - 1, UZ - 1, f, dst, size, \
              1, UX, UX * UY)
    assert_int_equal(vpExtract(NULL, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0, 0, buf,
                               2, 2, 2, 2), VPERROR_BAD_VALUE);
    /* volume type */
    assert_int_equal(EX(2499, 1, buf, UN), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(EX(2505, 1, buf, UN), VPERROR_BAD_OPTION);
    (void)vpGetError(vpc);
    /* box */
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, -1, 0, 0, 0, 0, 0, 1, buf,
                               2, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX, 0, 0, 1, buf,
                               UX + 1, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 3, 0, 0, 2, 0, 0, 1, buf,
                               1, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpExtract(vpc, VP_CLZ_VOLUME, 0, 0, 0, 0, 0, UZ, 1, buf,
                               UZ + 1, 1, 1, 1), VPERROR_BAD_VALUE);
    /* field */
    assert_int_equal(EX(VP_RAW_VOLUME, 4, buf, UN), VPERROR_BAD_VALUE);
    assert_int_equal(EX(VP_RAW_VOLUME, -5, buf, UN), VPERROR_BAD_VALUE);
    assert_int_equal(EX(VP_CLASSIFIED_VOLUME, 3, buf, UN * 4),
                     VPERROR_BAD_VALUE);            /* not a shade field */
    assert_int_equal(EX(VP_CLY_VOLUME, VP_COLOR_FIELD, buf, UN),
                     VPERROR_BAD_VALUE);            /* colour: raw only */
    (void)vpGetError(vpc);
    /* destination */
    assert_int_equal(EX(VP_RAW_VOLUME, 1, NULL, UN), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SIZE);
    assert_int_equal(EX(VP_RAW_VOLUME, 1, buf, UN - 1), VPERROR_BAD_SIZE);
    assert_int_equal(EX(VP_RAW_VOLUME, 0, buf, UN), VPERROR_BAD_SIZE);
    assert_int_equal(EX(VP_RAW_VOLUME, 1, buf, -1), VPERROR_BAD_SIZE);
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1, UY - 1,
                               UZ - 1, 1, buf, UN, 2, 2 * UX, 2 * UX * UY),
                     VPERROR_BAD_SIZE);     /* strides leave the buffer */
    assert_int_equal(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, UX - 1, UY - 1,
                               UZ - 1, 1, buf, UN, -1, UX, UX * UY),
                     VPERROR_BAD_SIZE);     /* negative stride from 0 */
    (void)vpGetError(vpc);
    /* classified: no volume, a disabled copy */
    assert_int_equal(vpExtract(empty, VP_CLASSIFIED_VOLUME, 0, 0, 0, 0, 0, 0,
                               0, buf, 1, 1, 1, 1), VPERROR_BAD_VOXEL);
    assert_int_equal(vpSetVoxelSize(empty, 1, 1, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(empty, 0, 1, 0, 255), VP_OK);
    assert_int_equal(vpExtract(empty, VP_CLASSIFIED_VOLUME, 0, 0, 0, 0, 0, 0,
                               0, buf, 1, 1, 1, 1), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(empty), VPERROR_BAD_VOXEL);
    assert_int_equal(vpExtract(empty, VP_RAW_VOLUME, 0, 0, 0, 0, 0, 0,
                               0, buf, 1, 1, 1, 1), VPERROR_BAD_VOLUME);
    assert_int_equal(vpEnable(vpc, VP_VIEW_X_AXIS, 0), VP_OK);
    assert_int_equal(EX(VP_CLX_VOLUME, 1, buf, UN), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(EX(VP_CLY_VOLUME, 1, buf, UN), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_VIEW_X_AXIS, 1), VP_OK);
    /* raw opacity needs the classifier, colour the shader, corrected
     * opacity the view */
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, u->gramp, 12), VP_OK);
    assert_int_equal(EX(VP_RAW_VOLUME, VP_OPACITY_FIELD, buf, UN),
                     VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(EX(VP_RAW_VOLUME, 1, buf, UN), VP_OK);
    assert_int_equal(EX(VP_CLZ_VOLUME, VP_OPACITY_FIELD, buf, UN), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, u->gramp,
                                          sizeof(u->gramp)), VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, u->shade, 40, 0, NULL,
                                       0), VP_OK);
    assert_int_equal(EX(VP_RAW_VOLUME, VP_COLOR_FIELD, buf, UN),
                     VPERROR_BAD_SHADER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpSetImage(vpc, NULL, 0, 0, 0, VP_LUMINANCE), VP_OK);
    assert_int_equal(EX(VP_RAW_VOLUME, VP_CORRECTED_OPAC_FIELD, buf, UN),
                     VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VPERROR_SINGULAR);
    assert_int_equal(EX(VP_CLX_VOLUME, VP_CORRECTED_OPAC_FIELD, buf, UN),
                     VPERROR_SINGULAR);
    (void)vpGetError(vpc);
    /* a raw volume whose strides leave the array */
    assert_int_equal(vpSetRawVoxels(vpc, u->vox, sizeof(u->vox),
                                    sizeof(uvoxel), sizeof(uvoxel) * UX,
                                    sizeof(uvoxel) * UX * UY * 2), VP_OK);
    assert_int_equal(EX(VP_RAW_VOLUME, 1, buf, UN), VPERROR_BAD_VOLUME);
#undef EX
    vpDestroyContext(empty);
    uvol_free(u);
}

/* ------------------------------------------------------------------ */
/* vpGetImage                                                           */
/* ------------------------------------------------------------------ */

static void test_get_image(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    int w, h, x, y;
    unsigned char *lum, *la, *al, tiny[4];
    vpContext *fresh = vpCreateContext();
    (void)state;

    /* nothing rendered: the intermediate image is 0 x 0 */
    assert_int_equal(vpGetImage(fresh, NULL, 0, 0, 0, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VP_OK);
    assert_int_equal(vpGetImage(fresh, tiny, 1, 1, 1, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(fresh), VPERROR_BAD_SIZE);
    vpDestroyContext(fresh);
    assert_int_equal(vpGetImage(NULL, tiny, 1, 1, 1, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_VALUE);

    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_WIDTH, &w), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_HEIGHT, &h), VP_OK);
    assert_true(w > UX && h > UY);
    lum = malloc((size_t)w * h);
    la = malloc((size_t)(w + 3) * 2 * h);
    al = malloc((size_t)w * h);
    assert_int_equal(vpGetImage(vpc, lum, w, h, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VP_OK);
    assert_int_equal(vpGetImage(vpc, la, w, h, (w + 3) * 2, VP_LUMINANCEA,
                                VP_IMAGE_BUFFER), VP_OK);
    assert_int_equal(vpGetImage(vpc, al, w, h, w, VP_ALPHA,
                                VP_IMAGE_BUFFER), VP_OK);
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            const float *p = vpc->ibuf.pix + ((size_t)y * w + x) * 2;
            int c = p[0] >= 255.0f ? 255 : p[0] > 0.0f ? (int)p[0] : 0;
            float a = p[1] * 255.0f;
            int ab = a >= 255.0f ? 255 : a > 0.0f ? (int)a : 0;
            assert_int_equal(lum[(size_t)y * w + x], c);
            assert_int_equal(la[(size_t)y * (w + 3) * 2 + 2 * x], c);
            assert_int_equal(la[(size_t)y * (w + 3) * 2 + 2 * x + 1], ab);
            assert_int_equal(al[(size_t)y * w + x], ab);
        }
    assert_true(tu_mean(lum, (size_t)w * h) > 1.0);
    /* the brute-force renderer leaves its own intermediate image, which
     * agrees closely with the fast one */
    assert_int_equal(vpBruteForceRender(vpc), VP_OK);
    assert_int_equal(vpGetImage(vpc, al, w, h, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VP_OK);
    assert_true(tu_psnr(lum, al, (size_t)w * h) > 40.0);

    /* errors */
    assert_int_equal(vpGetImage(vpc, lum, w - 1, h, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(vpc, lum, w, h + 1, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(vpc, lum, w, h, w - 1, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(vpc, la, w, h, w * 2 - 1, VP_LUMINANCEA,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(vpc, NULL, w, h, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_SIZE);
    (void)vpGetError(vpc);
    assert_int_equal(vpGetImage(vpc, lum, w, h, w * 3, VP_RGB,
                                VP_IMAGE_BUFFER), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetImage(vpc, lum, w, h, w, 4999, VP_IMAGE_BUFFER),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetImage(vpc, lum, w, h, w, VP_LUMINANCE, 4002),
                     VPERROR_BAD_OPTION);
    /* no shadow buffer: 0 x 0, ALPHA only */
    assert_int_equal(vpGetImage(vpc, NULL, 0, 0, 0, VP_ALPHA,
                                VP_SHADOW_BUFFER), VP_OK);
    assert_int_equal(vpGetImage(vpc, lum, 4, 4, 4, VP_ALPHA,
                                VP_SHADOW_BUFFER), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetImage(vpc, lum, 0, 0, 0, VP_LUMINANCE,
                                VP_SHADOW_BUFFER), VPERROR_BAD_OPTION);
    free(lum);
    free(la);
    free(al);
    uvol_free(u);
}

/* RGB: every colour format of vpGetImage from the same pixels */
static void test_get_image_rgb(void **state)
{
    uvol *u = uvol_new();
    vpContext *vpc = u->vpc;
    float *ctab = calloc((size_t)(VP_NORM_MAX + 1) * 3, sizeof(float));
    unsigned char *img = malloc(UIMG * UIMG * 3), *a, *b;
    int w, h, i;
    (void)state;

    assert_int_equal(vpSetLookupShader(vpc, 3, 1, 0, ctab,
                                       (VP_NORM_MAX + 1) * 3 * 4, 0, NULL, 0),
                     VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 0.8, 0.4, 0.2), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_int_equal(vpSetImage(vpc, img, UIMG, UIMG, UIMG * 3, VP_RGB),
                     VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_WIDTH, &w), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_INTERMEDIATE_HEIGHT, &h), VP_OK);
    a = malloc((size_t)w * h * 4);
    b = malloc((size_t)w * h * 4);
    assert_int_equal(vpGetImage(vpc, a, w, h, w * 4, VP_RGBA,
                                VP_IMAGE_BUFFER), VP_OK);
    assert_int_equal(vpGetImage(vpc, b, w, h, w * 4, VP_ABGR,
                                VP_IMAGE_BUFFER), VP_OK);
    for (i = 0; i < w * h; i++) {
        assert_int_equal(a[4 * i], b[4 * i + 3]);
        assert_int_equal(a[4 * i + 1], b[4 * i + 2]);
        assert_int_equal(a[4 * i + 2], b[4 * i + 1]);
        assert_int_equal(a[4 * i + 3], b[4 * i]);
    }
    assert_int_equal(vpGetImage(vpc, b, w, h, w * 3, VP_BGR,
                                VP_IMAGE_BUFFER), VP_OK);
    for (i = 0; i < w * h; i++) {
        assert_int_equal(a[4 * i], b[3 * i + 2]);
        assert_int_equal(a[4 * i + 2], b[3 * i]);
    }
    assert_int_equal(vpGetImage(vpc, b, w, h, w, VP_ALPHA,
                                VP_IMAGE_BUFFER), VP_OK);
    for (i = 0; i < w * h; i++)
        assert_int_equal(a[4 * i + 3], b[i]);
    assert_int_equal(vpGetImage(vpc, b, w, h, w, VP_LUMINANCE,
                                VP_IMAGE_BUFFER), VPERROR_BAD_OPTION);
    free(a);
    free(b);
    free(img);
    free(ctab);
    uvol_free(u);
}

/* ------------------------------------------------------------------ */
/* filters                                                              */
/* ------------------------------------------------------------------ */

typedef vpResult (*gen_fn)(int taps, int phases, float *w, int bytes);
static vpResult gen_gauss(int t, int p, float *w, int b)
{
    return vpGaussianFilter(VP_GAUSSIAN_SIGMA, t, p, w, b);
}
static vpResult gen_mitchell(int t, int p, float *w, int b)
{
    return vpBicubicFilter(1.0 / 3.0, 1.0 / 3.0, t, p, w, b);
}
static vpResult gen_bspline(int t, int p, float *w, int b)
{
    return vpBicubicFilter(1.0, 0.0, t, p, w, b);
}
static vpResult gen_catmull(int t, int p, float *w, int b)
{
    return vpBicubicFilter(0.0, 0.5, t, p, w, b);
}

static const struct { const char *name; gen_fn fn; } gens[] = {
    { "box", vpBoxFilter }, { "linear", vpLinearFilter },
    { "gaussian", gen_gauss }, { "mitchell", gen_mitchell },
    { "bspline", gen_bspline }, { "catmull-rom", gen_catmull },
};
#define NGENS ((int)(sizeof(gens) / sizeof(gens[0])))

static void test_filters_sum(void **state)
{
    static const int taps[] = { 1, 2, 3, 4, 5, 8, 13 };
    static const int phases[] = { 1, 2, 4, 64, 1024 };
    int g, t, p, ph, k;
    (void)state;

    for (g = 0; g < NGENS; g++)
        for (t = 0; t < 7; t++)
            for (p = 0; p < 5; p++) {
                const int T = taps[t], P = phases[p];
                float *w = malloc((size_t)T * P * sizeof(float));
                assert_int_equal(gens[g].fn(T, P, w, T * P * 4), VP_OK);
                for (ph = 0; ph < P; ph++) {
                    double s = 0.0;
                    for (k = 0; k < T; k++) {
                        assert_true(isfinite(w[ph * T + k]));
                        s += w[ph * T + k];
                    }
                    if (fabs(s - 1.0) > 1e-5)
                        fail_msg("%s taps %d phases %d phase %d: sum %.9f",
                                 gens[g].name, T, P, ph, s);
                    /* symmetric kernels: phase p mirrors phase P-p */
                    if (T % 2 == 0 && ph > 0)
                        for (k = 0; k < T; k++)
                            assert_float_equal(w[ph * T + k],
                                               w[(P - ph) * T + T - 1 - k],
                                               1e-6);
                }
                free(w);
            }
    /* box: every tap 1/taps */
    {
        float w[5 * 8];
        assert_int_equal(vpBoxFilter(5, 8, w, sizeof(w)), VP_OK);
        for (k = 0; k < 40; k++)
            assert_float_equal(w[k], 0.2f, 1e-7);
    }
    /* linear, 2 taps: phase 0 is the identity, phase P/2 the midpoint */
    {
        float w[2 * 16];
        assert_int_equal(vpLinearFilter(2, 16, w, sizeof(w)), VP_OK);
        assert_float_equal(w[0], 1.0f, 0);
        assert_float_equal(w[1], 0.0f, 0);
        assert_float_equal(w[16], 0.5f, 1e-7);
        assert_float_equal(w[17], 0.5f, 1e-7);
        assert_float_equal(w[2 * 4], 0.75f, 1e-7);
        assert_float_equal(w[2 * 4 + 1], 0.25f, 1e-7);
    }
}

static void test_filter_errors(void **state)
{
    float w[64];
    vpContext *vpc = vpCreateContext();
    int g;
    (void)state;

    for (g = 0; g < NGENS; g++) {
        assert_int_equal(gens[g].fn(2, 4, w, 31), VPERROR_BAD_SIZE);
        assert_int_equal(gens[g].fn(2, 4, NULL, 32), VPERROR_BAD_SIZE);
        assert_int_equal(gens[g].fn(2, 4, w, -32), VPERROR_BAD_SIZE);
        assert_int_equal(gens[g].fn(2, 3, w, 24), VPERROR_BAD_VALUE);
        assert_int_equal(gens[g].fn(2, 6, w, 48), VPERROR_BAD_VALUE);
        assert_int_equal(gens[g].fn(0, 4, w, 0), VPERROR_BAD_VALUE);
        assert_int_equal(gens[g].fn(-2, -4, w, 32), VPERROR_BAD_VALUE);
        assert_int_equal(gens[g].fn(2, 0, w, 0), VPERROR_BAD_VALUE);
        /* one phase is accepted (VolPack 1.0 rejects it) */
        assert_int_equal(gens[g].fn(4, 1, w, 16), VP_OK);
        /* a huge product does not wrap onto a small size */
        assert_int_equal(gens[g].fn(1 << 16, 1 << 16, w, 0),
                         VPERROR_BAD_SIZE);
    }
    assert_int_equal(vpGaussianFilter(0.0, 2, 2, w, 16), VPERROR_BAD_VALUE);
    assert_int_equal(vpGaussianFilter(-1.0, 2, 2, w, 16), VPERROR_BAD_VALUE);
    assert_int_equal(vpGaussianFilter(NAN, 2, 2, w, 16), VPERROR_BAD_VALUE);
    assert_int_equal(vpGaussianFilter(INFINITY, 2, 2, w, 16),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpBicubicFilter(NAN, 0.5, 4, 2, w, 32),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpBicubicFilter(0.0, INFINITY, 4, 2, w, 32),
                     VPERROR_BAD_VALUE);

    /* vpSetFilter */
    assert_int_equal(vpSetFilter(NULL, 2, 2, w), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetFilter(vpc, 0, 2, w), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetFilter(vpc, 2, 3, w), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetFilter(vpc, 2, 0, w), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetFilter(vpc, 2, -4, w), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetFilter(vpc, 2, 1, w), VP_OK);
    assert_int_equal(vpSetFilter(vpc, 2, 32, w), VP_OK);
    (void)vpGetError(vpc);

    /* vpResample */
    {
        unsigned char in[8] = { 0 }, out[4];
        int sd[1] = { 8 }, dd[1] = { 4 }, ss[1] = { 1 }, ds[1] = { 1 };
        int sd2[2] = { 8, 1 }, dd2[2] = { 4, 2 }, ss2[2] = { 1, 8 },
            ds2[2] = { 1, 4 };
        vpContext *nof = vpCreateContext();
        assert_int_equal(vpResample(NULL, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(nof, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_SIZE);
        assert_int_equal(vpGetError(nof), VPERROR_BAD_SIZE);
        vpDestroyContext(nof);
        assert_int_equal(vpBoxFilter(2, 32, w, 2 * 32 * 4), VP_OK);
        assert_int_equal(vpSetFilter(vpc, 2, 32, w), VP_OK);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, 1199, in, out),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_FLOAT + 1, in,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 0, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 1, NULL, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_UCHAR, NULL,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    NULL), VPERROR_BAD_VALUE);
        dd[0] = 0;
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_VALUE);
        dd[0] = 4;
        /* the other dimensions must agree */
        assert_int_equal(vpResample(vpc, 2, sd2, dd2, ss2, ds2, VP_UCHAR, in,
                                    out), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VP_OK);
        /* NULL weights remove the filter */
        assert_int_equal(vpSetFilter(vpc, 2, 32, NULL), VP_OK);
        assert_int_equal(vpResample(vpc, 1, sd, dd, ss, ds, VP_UCHAR, in,
                                    out), VPERROR_BAD_SIZE);
    }
    /* vpResample2D / 3D */
    {
        unsigned char in[16] = { 0 }, out[16];
        assert_int_equal(vpResample2D(in, 4, 4, out, 2, 2, VP_UCHAR, 1299),
                         VPERROR_BAD_OPTION);
        assert_int_equal(vpResample2D(in, 4, 4, out, 2, 2, VP_UCHAR,
                                      VP_MITCHELL_FILTER + 1),
                         VPERROR_BAD_OPTION);
        assert_int_equal(vpResample2D(in, 4, 4, out, 2, 2, 1203,
                                      VP_BOX_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample2D(in, 0, 4, out, 2, 2, VP_UCHAR,
                                      VP_BOX_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample2D(in, 4, 4, out, 2, -2, VP_UCHAR,
                                      VP_BOX_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample2D(NULL, 4, 4, out, 2, 2, VP_UCHAR,
                                      VP_BOX_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample2D(in, 4, 4, NULL, 2, 2, VP_UCHAR,
                                      VP_BOX_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample3D(in, 2, 2, 4, out, 2, 2, 2, VP_UCHAR,
                                      1299), VPERROR_BAD_OPTION);
        assert_int_equal(vpResample3D(in, 2, 2, 4, out, 2, 2, 2, 0,
                                      VP_LINEAR_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample3D(in, 2, 2, 4, out, 2, 0, 2, VP_UCHAR,
                                      VP_LINEAR_FILTER), VPERROR_BAD_VALUE);
        assert_int_equal(vpResample3D(in, 2, 2, 4, out, 2, 2, 2, VP_UCHAR,
                                      VP_LINEAR_FILTER), VP_OK);
        /* sizes whose intermediate arrays cannot exist */
        assert_int_equal(vpResample3D(in, 1, 1, 1, out, 1 << 30, 1 << 30,
                                      1 << 30, VP_FLOAT, VP_BOX_FILTER),
                         VPERROR_LIMIT_EXCEEDED);
    }
    vpDestroyContext(vpc);
}

/* ------------------------------------------------------------------ */
/* resampling                                                           */
/* ------------------------------------------------------------------ */

static const int filter_types[] = { VP_BOX_FILTER, VP_LINEAR_FILTER,
                                    VP_GAUSSIAN_FILTER, VP_BSPLINE_FILTER,
                                    VP_MITCHELL_FILTER };
static const int elem_types[] = { VP_UCHAR, VP_USHORT, VP_FLOAT };

static size_t esz(int t)
{
    return t == VP_UCHAR ? 1 : t == VP_USHORT ? 2 : 4;
}

static double get(const void *a, int t, size_t i)
{
    if (t == VP_UCHAR) return ((const unsigned char *)a)[i];
    if (t == VP_USHORT) return ((const uint16_t *)a)[i];
    return ((const float *)a)[i];
}

static void put(void *a, int t, size_t i, double v)
{
    if (t == VP_UCHAR) ((unsigned char *)a)[i] = (unsigned char)v;
    else if (t == VP_USHORT) ((uint16_t *)a)[i] = (uint16_t)v;
    else ((float *)a)[i] = (float)v;
}

/* Output samples whose taps all lie inside the input: away from the edge
 * by the filter's reach, in output samples. */
static int margin(int in, int out, int filter)
{
    double support = filter == VP_BOX_FILTER ? 1 : filter == VP_LINEAR_FILTER
                         ? 2 : filter == VP_GAUSSIAN_FILTER ? 3 : 4;
    double reach = out >= in ? support : support * in / out;
    return (int)ceil(reach * out / in) + 2;
}

static void test_resample_constant(void **state)
{
    static const int sizes[][4] = {     /* in_x in_y out_x out_y */
        { 20, 17, 20, 17 }, { 20, 17, 47, 40 }, { 60, 45, 23, 14 },
        { 33, 12, 9, 50 }, { 200, 30, 7, 30 },
    };
    int f, e, s, x, y;
    (void)state;

    for (f = 0; f < 5; f++)
        for (e = 0; e < 3; e++)
            for (s = 0; s < 5; s++) {
                const int ix = sizes[s][0], iy = sizes[s][1];
                const int ox = sizes[s][2], oy = sizes[s][3];
                const int t = elem_types[e];
                const double c = t == VP_UCHAR ? 173 : t == VP_USHORT
                                     ? 40000 : 0.625;
                void *in = malloc((size_t)ix * iy * esz(t));
                void *out = malloc((size_t)ox * oy * esz(t));
                const int mx = margin(ix, ox, filter_types[f]);
                const int my = margin(iy, oy, filter_types[f]);
                size_t i;
                for (i = 0; i < (size_t)ix * iy; i++)
                    put(in, t, i, c);
                assert_int_equal(vpResample2D(in, ix, iy, out, ox, oy, t,
                                              filter_types[f]), VP_OK);
                for (y = my; y < oy - my; y++)
                    for (x = mx; x < ox - mx; x++) {
                        double v = get(out, t, (size_t)y * ox + x);
                        if (t == VP_FLOAT ? fabs(v - c) > 1e-5 : v != c)
                            fail_msg("filter %d type %d %dx%d->%dx%d at "
                                     "(%d,%d): %g, not %g", filter_types[f],
                                     t, ix, iy, ox, oy, x, y, v, c);
                    }
                free(in);
                free(out);
            }
    /* 3-D too */
    for (f = 0; f < 5; f++) {
        const int ix = 9, iy = 10, iz = 11, ox = 14, oy = 5, oz = 22;
        unsigned char *in = malloc((size_t)ix * iy * iz);
        unsigned char *out = malloc((size_t)ox * oy * oz);
        const int mx = margin(ix, ox, filter_types[f]);
        const int my = margin(iy, oy, filter_types[f]);
        const int mz = margin(iz, oz, filter_types[f]);
        int z;
        memset(in, 91, (size_t)ix * iy * iz);
        assert_int_equal(vpResample3D(in, ix, iy, iz, out, ox, oy, oz,
                                      VP_UCHAR, filter_types[f]), VP_OK);
        for (z = mz; z < oz - mz; z++)
            for (y = my; y < oy - my; y++)
                for (x = mx; x < ox - mx; x++)
                    assert_int_equal(out[((size_t)z * oy + y) * ox + x], 91);
        free(in);
        free(out);
    }
    /* at the edge, taps outside the input are dropped without
     * renormalizing: linear upsampling by 2 puts sample 0 at -0.25 */
    {
        unsigned char in[4] = { 100, 100, 100, 100 }, out[8];
        assert_int_equal(vpResample2D(in, 4, 1, out, 8, 1, VP_UCHAR,
                                      VP_LINEAR_FILTER), VP_OK);
        assert_int_equal(out[0], 75);
        assert_int_equal(out[1], 100);
        assert_int_equal(out[6], 100);
        assert_int_equal(out[7], 75);
    }
}

static void test_resample_identity(void **state)
{
    int f, e, i;
    (void)state;
    for (f = 0; f < 2; f++)
        for (e = 0; e < 3; e++) {
            const int t = elem_types[e], ix = 23, iy = 17, iz = 6;
            const size_t n = (size_t)ix * iy * iz;
            void *in = malloc(n * esz(t)), *out = malloc(n * esz(t));
            for (i = 0; i < (int)n; i++)
                put(in, t, (size_t)i, t == VP_FLOAT ? sin(i * 0.37) * 1e3
                                      : (double)((i * 2654435761u) >>
                                                 (t == VP_UCHAR ? 24 : 16)));
            memset(out, 0, n * esz(t));
            assert_int_equal(vpResample2D(in, ix, iy * iz, out, ix, iy * iz,
                                          t, filter_types[f]), VP_OK);
            assert_memory_equal(in, out, n * esz(t));
            memset(out, 0, n * esz(t));
            assert_int_equal(vpResample3D(in, ix, iy, iz, out, ix, iy, iz, t,
                                          filter_types[f]), VP_OK);
            assert_memory_equal(in, out, n * esz(t));
            free(in);
            free(out);
        }
    /* vpResample with a 1-tap, 1-phase box filter and odd strides:
     * dimension 0 is y of a 2-D array stored x fastest */
    {
        vpContext *vpc = vpCreateContext();
        float w[1];
        uint16_t in[5 * 7], out[5 * 7];
        int sd[2] = { 7, 5 }, dd[2] = { 7, 5 };
        int ss[2] = { 2 * 5, 2 }, ds[2] = { 2 * 5, 2 };
        for (i = 0; i < 35; i++)
            in[i] = (uint16_t)(i * 1777);
        assert_int_equal(vpBoxFilter(1, 1, w, 4), VP_OK);
        assert_int_equal(vpSetFilter(vpc, 1, 1, w), VP_OK);
        assert_int_equal(vpResample(vpc, 2, sd, dd, ss, ds, VP_USHORT, in,
                                    out), VP_OK);
        assert_memory_equal(in, out, sizeof(in));
        vpDestroyContext(vpc);
    }
}

static void test_resample_ramp(void **state)
{
    int i, y;
    (void)state;
    /* upsampling a ramp with the linear filter: exact at every interior
     * sample up to the 1/1024 phase step */
    {
        enum { IN = 40, OUT = 103 };
        float in[IN * 2], out[OUT * 2];
        for (y = 0; y < 2; y++)
            for (i = 0; i < IN; i++)
                in[y * IN + i] = (float)(3.0 * i + 1.0);
        assert_int_equal(vpResample2D(in, IN, 2, out, OUT, 2, VP_FLOAT,
                                      VP_LINEAR_FILTER), VP_OK);
        for (y = 0; y < 2; y++)
            for (i = 3; i < OUT - 3; i++) {
                double c = (i + 0.5) * IN / OUT - 0.5;
                assert_float_equal(out[y * OUT + i], 3.0 * c + 1.0,
                                   3.0 / 1024 + 1e-4);
            }
    }
    /* downsampling a ramp by 2: box averages pairs, linear and the cubics
     * are symmetric, so the ramp is kept at the sample centres */
    {
        /* 9 equal rows: the wide filters drop taps in y near the first
         * and last rows, so only the middle row is checked */
        enum { IN = 64, OUT = 32, NR = 9 };
        static const int fl[] = { VP_BOX_FILTER, VP_LINEAR_FILTER,
                                  VP_GAUSSIAN_FILTER, VP_BSPLINE_FILTER,
                                  VP_MITCHELL_FILTER };
        float in[IN * NR], out[OUT * NR];
        int f;
        for (y = 0; y < NR; y++)
            for (i = 0; i < IN; i++)
                in[y * IN + i] = (float)(0.5 * i);
        for (f = 0; f < 5; f++) {
            const int m = margin(IN, OUT, fl[f]);
            assert_int_equal(vpResample2D(in, IN, NR, out, OUT, NR, VP_FLOAT,
                                          fl[f]), VP_OK);
            for (i = m; i < OUT - m; i++)
                assert_float_equal(out[NR / 2 * OUT + i],
                                   0.5 * (2 * i + 0.5), 1e-4);
        }
        /* box downsampling by 2 of an integer ramp: the mean of each pair,
         * rounded */
        {
            unsigned char a[IN], b[OUT];
            for (i = 0; i < IN; i++)
                a[i] = (unsigned char)(4 * i);
            assert_int_equal(vpResample2D(a, IN, 1, b, OUT, 1, VP_UCHAR,
                                          VP_BOX_FILTER), VP_OK);
            for (i = 0; i < OUT; i++)
                assert_int_equal(b[i], 8 * i + 2);
        }
    }
    /* a ramp along z of a 3-D volume, upsampled and downsampled */
    {
        enum { NX = 3, NY = 2, IZ = 16, UZ2 = 37, DZ = 5 };
        float in[NX * NY * IZ], up[NX * NY * UZ2], dn[NX * NY * DZ];
        int z, x;
        for (z = 0; z < IZ; z++)
            for (i = 0; i < NX * NY; i++)
                in[z * NX * NY + i] = (float)(10.0 - 0.25 * z);
        assert_int_equal(vpResample3D(in, NX, NY, IZ, up, NX, NY, UZ2,
                                      VP_FLOAT, VP_LINEAR_FILTER), VP_OK);
        for (z = 3; z < UZ2 - 3; z++) {
            double c = (z + 0.5) * IZ / UZ2 - 0.5;
            for (x = 0; x < NX * NY; x++)
                assert_float_equal(up[z * NX * NY + x], 10.0 - 0.25 * c,
                                   0.25 / 1024 + 1e-4);
        }
        assert_int_equal(vpResample3D(in, NX, NY, IZ, dn, NX, NY, DZ,
                                      VP_FLOAT, VP_LINEAR_FILTER), VP_OK);
        for (z = 2; z < DZ - 2; z++) {
            double c = (z + 0.5) * IZ / DZ - 0.5;
            for (x = 0; x < NX * NY; x++)
                assert_float_equal(dn[z * NX * NY + x], 10.0 - 0.25 * c,
                                   0.25 * 16.0 / 512 + 1e-4);
        }
    }
    /* extreme downsampling reaches the 1-phase filter (VolPack 1.0
     * fails there) */
    {
        enum { IN = 5000 };
        unsigned char *a = malloc(IN), b[2];
        for (i = 0; i < IN; i++)
            a[i] = 200;
        assert_int_equal(vpResample2D(a, IN, 1, b, 2, 1, VP_UCHAR,
                                      VP_BOX_FILTER), VP_OK);
        assert_int_equal(b[0], 200);
        assert_int_equal(b[1], 200);
        free(a);
    }
    /* clamping to the element range */
    {
        unsigned char a[8] = { 0, 0, 0, 255, 255, 0, 0, 0 }, b[16];
        uint16_t c[8] = { 0, 0, 0, 65535, 65535, 0, 0, 0 }, d[16];
        int lo = 255, hi = 0;
        assert_int_equal(vpResample2D(a, 8, 1, b, 16, 1, VP_UCHAR,
                                      VP_MITCHELL_FILTER), VP_OK);
        assert_int_equal(vpResample2D(c, 8, 1, d, 16, 1, VP_USHORT,
                                      VP_MITCHELL_FILTER), VP_OK);
        for (i = 0; i < 16; i++) {
            if (b[i] < lo) lo = b[i];
            if (b[i] > hi) hi = b[i];
        }
        assert_int_equal(lo, 0);        /* the negative lobes clamp */
        assert_true(hi >= 200);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_extract_raw),
        cmocka_unit_test(test_extract_corrected),
        cmocka_unit_test(test_extract_classified),
        cmocka_unit_test(test_extract_errors),
        cmocka_unit_test(test_transpose),
        cmocka_unit_test(test_transpose_errors),
        cmocka_unit_test(test_transpose_nomem),
        cmocka_unit_test(test_get_image),
        cmocka_unit_test(test_get_image_rgb),
        cmocka_unit_test(test_filters_sum),
        cmocka_unit_test(test_filter_errors),
        cmocka_unit_test(test_resample_constant),
        cmocka_unit_test(test_resample_identity),
        cmocka_unit_test(test_resample_ramp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
