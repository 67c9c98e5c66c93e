/*
 * test_scale.c: large-volume size arithmetic, progress reports and
 * threaded classification (src/volume.c, src/classify.c, src/rle.c,
 * src/normals.c).
 *
 * A volume whose voxel count or byte size passes 2^31 is far too slow for
 * this suite (and vpSetRawVoxels takes an int size), so the sizes are
 * tested two ways: the size helpers with values that overflow int, and the
 * largest cheap shapes, 1024 voxels along two axes and 1 along the third,
 * which reach every offset computation at full length.  512^3 runs in the
 * benchmark (examples/bench_scale.c).
 *
 * Threads: every classification path (the one- and two-parameter fast
 * loops, the general loop, padded records, vpClassifyScalars) must give
 * the same run-length copy, byte for byte, with 1, 2 and 3 threads, and
 * the same as vpClassifyScanline, which never uses threads.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "volpack.h"
#include "vp_internal.h"
#include "testutil.h"

static uint32_t rng_next(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return *s = x;
}

/* ---------------------------------------------------------------------
 * Size helpers.
 * ------------------------------------------------------------------- */

static void test_size_helpers(void **state)
{
    (void)state;
    assert_int_equal(vp_size_mul(0, SIZE_MAX), 0);
    assert_int_equal(vp_size_mul(SIZE_MAX, 0), 0);
    assert_int_equal(vp_size_mul(SIZE_MAX, 1), SIZE_MAX);
    assert_int_equal(vp_size_mul(SIZE_MAX / 2 + 1, 2), SIZE_MAX);
    assert_int_equal(vp_size_mul(SIZE_MAX / 3, 3), SIZE_MAX / 3 * 3);
    assert_int_equal(vp_size_mul(SIZE_MAX / 3 + 1, 3), SIZE_MAX);
    /* 2^20 * 2^20: wraps an int (and a 32-bit size_t, which saturates) */
    if (SIZE_MAX > 0xffffffffu)
        assert_true(vp_size_mul((size_t)1 << 20, (size_t)1 << 20) ==
                    (size_t)1 << 40);
    else
        assert_int_equal(vp_size_mul((size_t)1 << 20, (size_t)1 << 20),
                         SIZE_MAX);
    assert_int_equal(vp_size_add(SIZE_MAX - 1, 1), SIZE_MAX);
    assert_int_equal(vp_size_add(SIZE_MAX - 1, 5), SIZE_MAX);
    assert_int_equal(vp_size_add(SIZE_MAX, SIZE_MAX), SIZE_MAX);
    assert_int_equal(vp_size_add(3, 4), 7);

    /* the largest legal volume: 2^30 voxels, 2^32 bytes of 4-byte voxels,
     * which an int product gets wrong */
    assert_int_equal(vp_voxel_count(1024, 1024, 1024), (size_t)1 << 30);
    assert_true(vp_voxel_count(1024, 1024, 1024) > (size_t)INT_MAX / 4);
    if (SIZE_MAX > 0xffffffffu)
        assert_true(vp_size_mul(vp_voxel_count(1024, 1024, 1024), 4) ==
                    (size_t)1 << 32);
    assert_int_equal(vp_voxel_count(1024, 1024, 1), 1 << 20);
    assert_int_equal(vp_voxel_count(1, 1, 1), 1);
    assert_int_equal(vp_voxel_count(0, 5, 5), 0);
    assert_int_equal(vp_voxel_count(5, -1, 5), 0);
    assert_int_equal(vp_voxel_count(5, 5, INT_MIN), 0);
    if (SIZE_MAX > 0xffffffffu) {
        size_t m = (size_t)INT_MAX;
        /* (2^31-1)^2 fits 64 bits, its cube does not */
        assert_true(vp_size_mul(m, m) == m * m);
        assert_int_equal(vp_voxel_count(INT_MAX, INT_MAX, INT_MAX),
                         SIZE_MAX);
    }
}

/* ---------------------------------------------------------------------
 * Progress.
 * ------------------------------------------------------------------- */

#define MAX_REPORTS 1000
typedef struct {
    int n;
    double f[MAX_REPORTS];
    int other_thread;           /* a report came from another thread */
    pthread_t caller;
} Reports;

static void record_status(double fraction, void *client)
{
    Reports *r = client;
    if (!pthread_equal(pthread_self(), r->caller))
        r->other_thread = 1;
    if (r->n < MAX_REPORTS)
        r->f[r->n] = fraction;
    r->n++;
}

static void reports_reset(Reports *r)
{
    r->n = 0;
    r->other_thread = 0;
    r->caller = pthread_self();
}

/* 0.0 first, strictly increasing, exactly 1.0 last, at most 101 calls,
 * all on the calling thread. */
static void check_reports(const Reports *r, int min_calls)
{
    if (r->n < min_calls)
        print_error("%d reports, want at least %d\n", r->n, min_calls);
    assert_true(r->n >= min_calls);
    assert_true(r->n <= 101);
    assert_false(r->other_thread);
    assert_true(r->f[0] == 0.0);
    assert_true(r->f[r->n - 1] == 1.0);
    for (int i = 1; i < r->n; i++) {
        if (!(r->f[i] > r->f[i - 1]))
            print_error("report %d: %g after %g\n", i, r->f[i], r->f[i - 1]);
        assert_true(r->f[i] > r->f[i - 1]);
    }
}

static void test_progress_helper(void **state)
{
    static const size_t totals[] = { 0, 1, 2, 3, 7, 100, 101, 999, 1000000 };
    vpContext *vpc = vpCreateContext();
    Reports r;

    (void)state;
    assert_int_equal(vpSetClientData(vpc, &r), VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_STATUS_FUNC, (void *)record_status),
                     VP_OK);
    for (size_t t = 0; t < sizeof totals / sizeof totals[0]; t++) {
        vpProgress pg;
        size_t total = totals[t];
        reports_reset(&r);
        vp_progress_begin(vpc, &pg, total);
        for (size_t d = 0; d <= total; d++)
            vp_progress_update(&pg, d);
        vp_progress_update(&pg, total + 5);     /* past the end: ignored */
        vp_progress_end(&pg);
        check_reports(&r, 2);
        /* a report for each whole percent crossed before the end */
        if (total == 0)
            assert_int_equal(r.n, 2);
        else if (total >= 100)
            assert_int_equal(r.n, 101);
        else
            assert_int_equal(r.n, (int)total + 1);
    }
    /* no callback: nothing to call, nothing breaks */
    assert_int_equal(vpSetCallback(vpc, VP_STATUS_FUNC, NULL), VP_OK);
    {
        vpProgress pg;
        vp_progress_begin(vpc, &pg, 10);
        vp_progress_update(&pg, 5);
        vp_progress_end(&pg);
    }
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * Volumes for the classification tests.
 * ------------------------------------------------------------------- */

/*
 * layout 0: 4-byte voxels {u16 normal; u8 density; u8 gradient}, 1 shade
 *           field, 2 one-byte parameters (the fast loop, 4-byte records);
 * layout 1: the same with 1 parameter (density);
 * layout 2: 6-byte voxels {u8 a; u8 pad; u16 b (max 1000); u8 c; u8 d},
 *           3 shade fields, parameters b and c (the general loop, a
 *           two-byte parameter, padded records).
 */
typedef struct {
    vpContext *vpc;
    int n[3], bpv, layout;
    unsigned char *raw;
    size_t bytes;
    float t0[1001], t1[256];
} Vol;

static void vol_layout(Vol *v)
{
    vpContext *vpc = v->vpc;
    int nx = v->n[0], ny = v->n[1];

    if (v->layout < 2) {
        int np = v->layout == 0 ? 2 : 1;
        v->bpv = 4;
        assert_int_equal(vpSetVoxelSize(vpc, 4, 3, 1, np), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, v->t0,
                                              256 * sizeof(float)), VP_OK);
        if (np == 2)
            assert_int_equal(vpSetClassifierTable(vpc, 1, 2, v->t1,
                             (VP_GRAD_MAX + 1) * sizeof(float)), VP_OK);
    } else {
        v->bpv = 6;
        assert_int_equal(vpSetVoxelSize(vpc, 6, 4, 3, 2), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 1, 0, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 2, 2, 1000), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 4, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 3, 1, 5, 255), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, v->t0,
                                              1001 * sizeof(float)), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 2, v->t1,
                                              256 * sizeof(float)), VP_OK);
    }
    v->bytes = vp_voxel_count(nx, ny, v->n[2]) * (size_t)v->bpv;
    assert_int_equal(vpSetRawVoxels(vpc, v->raw, (int)v->bytes, v->bpv,
                                    v->bpv * nx, v->bpv * nx * ny), VP_OK);
}

/* Random voxels and tables (a share of zeros, so runs of both kinds). */
static void vol_random(Vol *v, int nx, int ny, int nz, int layout,
                       uint32_t seed)
{
    memset(v, 0, sizeof *v);
    v->vpc = vpCreateContext();
    v->n[0] = nx;
    v->n[1] = ny;
    v->n[2] = nz;
    v->layout = layout;
    assert_int_equal(vpSetVolumeSize(v->vpc, nx, ny, nz), VP_OK);
    for (int i = 0; i <= 1000; i++)
        v->t0[i] = rng_next(&seed) % 3 == 0 ? 0.0f :
                   (float)(rng_next(&seed) % 1000) / 999.0f;
    for (int i = 0; i < 256; i++)
        v->t1[i] = rng_next(&seed) % 4 == 0 ? 0.0f :
                   (float)(rng_next(&seed) % 1000) / 999.0f;
    v->raw = malloc(vp_voxel_count(nx, ny, nz) * 6);
    assert_non_null(v->raw);
    vol_layout(v);
    for (size_t i = 0; i < v->bytes; i++)
        v->raw[i] = (unsigned char)rng_next(&seed);
    if (layout == 2)    /* keep b within its maximum most of the time */
        for (size_t i = 0; i < v->bytes; i += 6)
            v->raw[i + 3] &= 3;
    assert_int_equal(vpSetd(v->vpc, VP_MIN_VOXEL_OPACITY, 0.1), VP_OK);
}

static void vol_free(Vol *v)
{
    vpDestroyContext(v->vpc);
    free(v->raw);
}

/* A deep copy of a run-length copy, to compare against later. */
static vpRLE *rle_clone(const vpRLE *a, int bpv)
{
    vpRLE *b = calloc(1, sizeof *b);
    size_t scans = (size_t)a->jlen * a->klen + 1;

    assert_non_null(b);
    *b = *a;
    b->runs = malloc(a->num_runs + 1);
    b->data = malloc(a->num_voxels * (size_t)bpv + 1);
    b->scan_run = malloc(scans * sizeof(size_t));
    b->scan_data = malloc(scans * sizeof(size_t));
    assert_true(b->runs && b->data && b->scan_run && b->scan_data);
    memcpy(b->runs, a->runs, a->num_runs);
    memcpy(b->data, a->data, a->num_voxels * (size_t)bpv);
    memcpy(b->scan_run, a->scan_run, scans * sizeof(size_t));
    memcpy(b->scan_data, a->scan_data, scans * sizeof(size_t));
    return b;
}

static void rle_clone_free(vpRLE *b)
{
    if (b == NULL)
        return;
    free(b->runs);
    free(b->data);
    free(b->scan_run);
    free(b->scan_data);
    free(b);
}

static void assert_rle_equal(const vpRLE *a, const vpRLE *b, int bpv)
{
    size_t scans = (size_t)a->jlen * a->klen + 1;

    assert_int_equal(a->ilen, b->ilen);
    assert_int_equal(a->jlen, b->jlen);
    assert_int_equal(a->klen, b->klen);
    assert_int_equal(a->num_runs, b->num_runs);
    assert_int_equal(a->num_voxels, b->num_voxels);
    assert_memory_equal(a->runs, b->runs, a->num_runs);
    if (a->num_voxels != 0)
        assert_memory_equal(a->data, b->data, a->num_voxels * (size_t)bpv);
    assert_memory_equal(a->scan_run, b->scan_run, scans * sizeof(size_t));
    assert_memory_equal(a->scan_data, b->scan_data, scans * sizeof(size_t));
}

static const vpRLE *zcopy(vpContext *vpc)
{
    assert_non_null(vpc->cv);
    assert_non_null(vpc->cv->axis[VP_Z_AXIS]);
    return vpc->cv->axis[VP_Z_AXIS];
}

/* ---------------------------------------------------------------------
 * Threads give the same volume.
 * ------------------------------------------------------------------- */

static void check_threads_identical(int nx, int ny, int nz, int layout,
                                    uint32_t seed)
{
    Vol v;
    vpRLE *ref;
    int bpv;

    vol_random(&v, nx, ny, nz, layout, seed);
    /* the reference: scanline by scanline, never threaded */
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            assert_int_equal(vpClassifyScanline(v.vpc, v.raw +
                ((size_t)z * ny + y) * (size_t)nx * (size_t)v.bpv), VP_OK);
    bpv = v.vpc->cv->rle_bpv;
    ref = rle_clone(zcopy(v.vpc), bpv);
    for (int t = 1; t <= 3; t++) {
        assert_int_equal(vpSeti(v.vpc, VP_NUM_THREADS, t), VP_OK);
        assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
        assert_int_equal(v.vpc->cv->rle_bpv, bpv);
        assert_rle_equal(zcopy(v.vpc), ref, bpv);
    }
    rle_clone_free(ref);
    vol_free(&v);
}

static void test_threads_identical(void **state)
{
    (void)state;
    check_threads_identical(37, 29, 23, 0, 1u);    /* 2 params, rec4 */
    check_threads_identical(41, 17, 30, 1, 2u);    /* 1 param */
    check_threads_identical(23, 31, 19, 2, 3u);    /* general, padded */
    /* fewer chunks than threads, one slice, one scanline */
    check_threads_identical(300, 2, 1, 0, 4u);
    check_threads_identical(5, 1, 1, 0, 5u);
    /* several chunks within a slice (thin volumes split by scanlines) */
    check_threads_identical(20, 1000, 1, 2, 6u);
}

/* vpClassifyScalars with threads = vpVolumeNormals + vpClassifyVolume:
 * its faster normals kernel must make the same voxels. */
static void check_scalars(const unsigned char *scalars, int nx, int ny,
                          int nz, int min_calls)
{
    Vol v;
    vpRLE *ref;
    Reports rep;
    size_t n = vp_voxel_count(nx, ny, nz);

    vol_random(&v, nx, ny, nz, 0, 9u);
    /* density and gradient kept in ranges that matter */
    for (int i = 0; i < 256; i++)
        v.t0[i] = i < 30 ? 0.0f : (float)i / 255.0f;
    for (int i = 0; i <= VP_GRAD_MAX; i++)
        v.t1[i] = i < 3 ? 0.0f : 1.0f;
    assert_int_equal(vpSetClientData(v.vpc, &rep), VP_OK);
    assert_int_equal(vpSetCallback(v.vpc, VP_STATUS_FUNC,
                                   (void *)record_status), VP_OK);
    reports_reset(&rep);
    assert_int_equal(vpVolumeNormals(v.vpc, (unsigned char *)scalars, (int)n,
                                     1, 2, 0), VP_OK);
    check_reports(&rep, min_calls);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    ref = rle_clone(zcopy(v.vpc), v.vpc->cv->rle_bpv);
    for (int t = 1; t <= 3; t++) {
        assert_int_equal(vpSeti(v.vpc, VP_NUM_THREADS, t), VP_OK);
        /* On one thread a report per chunk.  With more, the calling
         * thread reports the chunks done whenever it gets to run, which
         * the scheduler decides: only the bounds are certain. */
        int want = t == 1 ? min_calls : 2;
        reports_reset(&rep);
        assert_int_equal(vpClassifyScalars(v.vpc, (unsigned char *)scalars,
                                           (int)n, 1, 2, 0), VP_OK);
        check_reports(&rep, want);
        assert_rle_equal(zcopy(v.vpc), ref, v.vpc->cv->rle_bpv);
        reports_reset(&rep);
        assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
        check_reports(&rep, want);
        assert_rle_equal(zcopy(v.vpc), ref, v.vpc->cv->rle_bpv);
    }
    rle_clone_free(ref);
    vol_free(&v);
}

static void test_scalars_threads(void **state)
{
    int nx = 45, ny = 38, nz = 31;
    unsigned char *s = malloc((size_t)nx * ny * nz);
    uint32_t seed = 77u;

    (void)state;
    assert_non_null(s);
    /* smooth parts (small gradients, the table path) and noise (large
     * gradients and rounding ties) */
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++) {
                size_t i = ((size_t)z * ny + y) * nx + x;
                s[i] = (unsigned char)(x < nx / 2 ? (uint32_t)(3 * x + 2 * y + z) :
                                       rng_next(&seed));
            }
    check_scalars(s, nx, ny, nz, 10);
    free(s);
}

static void test_brainsmall_threads(void **state)
{
    tu_brain *b = NULL;
    vpRLE *ref;
    int bpv;

    (void)state;
    TU_BRAIN_OR_FAIL(1.0, &b);
    bpv = b->vpc->cv->rle_bpv;
    ref = rle_clone(zcopy(b->vpc), bpv);
    for (int t = 1; t <= 3; t++) {
        assert_int_equal(vpSeti(b->vpc, VP_NUM_THREADS, t), VP_OK);
        assert_int_equal(vpClassifyVolume(b->vpc), VP_OK);
        assert_rle_equal(zcopy(b->vpc), ref, bpv);
        assert_int_equal(vpClassifyScalars(b->vpc, b->scalars,
                                           TU_BRAIN_XLEN * TU_BRAIN_YLEN *
                                           TU_BRAIN_ZLEN, 1, 2, 0), VP_OK);
        assert_rle_equal(zcopy(b->vpc), ref, bpv);
    }
    rle_clone_free(ref);
    tu_brain_free(b);
}

/* ---------------------------------------------------------------------
 * The largest cheap shapes: 1024 x 1024 x 1 and its two rotations.
 * ------------------------------------------------------------------- */

/* Non-transparent where one of a few boxes covers the voxel: the corners
 * (the largest offsets) and a block in the middle. */
static int in_boxes(const int *n, int x, int y, int z)
{
    const int c[3] = { x, y, z };
    int corner = 1, middle = 1;

    for (int d = 0; d < 3; d++) {
        if (n[d] == 1)
            continue;
        corner &= c[d] < 40 || c[d] >= n[d] - 40;
        middle &= c[d] >= n[d] / 2 - 20 && c[d] < n[d] / 2 + 20;
    }
    return corner || middle;
}

static const int axis_perm[3][3] = { { 1, 2, 0 }, { 2, 0, 1 }, { 0, 1, 2 } };

/* Decodes a copy voxel by voxel: the kept set must be the boxes and
 * every record the voxel's raw bytes plus its opacity byte. */
static void check_copy(const Vol *v, const vpRLE *c, int axis)
{
    const int *p = axis_perm[axis];
    const size_t bpv = (size_t)v->vpc->cv->rle_bpv;
    size_t kept = 0;

    assert_int_equal(c->ilen, v->n[p[0]]);
    assert_int_equal(c->jlen, v->n[p[1]]);
    assert_int_equal(c->klen, v->n[p[2]]);
    for (int k = 0; k < c->klen; k++)
        for (int j = 0; j < c->jlen; j++) {
            size_t s = (size_t)k * c->jlen + j;
            const unsigned char *r = c->runs + c->scan_run[s];
            const unsigned char *e = c->runs + c->scan_run[s + 1];
            const unsigned char *d = c->data + c->scan_data[s] * bpv;
            int i = 0, opaque = 0;
            assert_true(c->scan_data[s] == kept);
            for (; r < e; r++, opaque ^= 1)
                for (int m = 0; m < *r; m++, i++) {
                    int xyz[3];
                    xyz[p[0]] = i;
                    xyz[p[1]] = j;
                    xyz[p[2]] = k;
                    if (in_boxes(v->n, xyz[0], xyz[1], xyz[2]) != opaque)
                        print_error("axis %d voxel %d,%d,%d\n", axis, xyz[0],
                                    xyz[1], xyz[2]);
                    assert_int_equal(in_boxes(v->n, xyz[0], xyz[1], xyz[2]),
                                     opaque);
                    if (opaque) {
                        size_t idx = ((size_t)xyz[2] * v->n[1] + xyz[1]) *
                                     v->n[0] + xyz[0];
                        assert_memory_equal(d, v->raw + idx * 4, 3);
                        assert_int_equal(d[3], 204);  /* 255 * 0.8 */
                        d += bpv;
                        kept++;
                    }
                }
            assert_int_equal(i, c->ilen);
        }
    assert_int_equal(kept, c->num_voxels);
}

static void check_thin(int nx, int ny, int nz)
{
    Vol v;
    vpRLE *ref = NULL;
    size_t count = vp_voxel_count(nx, ny, nz), want = 0;
    static float shade[VP_NORM_MAX + 1];
    static unsigned char image[96 * 96];
    vpResult err;

    memset(&v, 0, sizeof v);
    v.vpc = vpCreateContext();
    v.n[0] = nx;
    v.n[1] = ny;
    v.n[2] = nz;
    v.layout = 1;
    assert_int_equal(vpSetVolumeSize(v.vpc, nx, ny, nz), VP_OK);
    v.raw = calloc(count, 4);
    assert_non_null(v.raw);
    for (int i = 0; i < 256; i++)
        v.t0[i] = i == 200 ? 0.8f : 0.0f;
    vol_layout(&v);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    for (int z = 0; z < nz; z++)
        for (int y = 0; y < ny; y++)
            for (int x = 0; x < nx; x++)
                if (in_boxes(v.n, x, y, z)) {
                    unsigned char *p = v.raw +
                        (((size_t)z * ny + y) * nx + x) * 4;
                    uint16_t nrm = (uint16_t)(2 + (x + y + z) % 7000);
                    memcpy(p, &nrm, 2);
                    p[2] = 200;
                    want++;
                }
    for (int t = 1; t <= 3; t++) {
        assert_int_equal(vpSeti(v.vpc, VP_NUM_THREADS, t), VP_OK);
        assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
        assert_int_equal(zcopy(v.vpc)->num_voxels, want);
        if (ref == NULL)
            ref = rle_clone(zcopy(v.vpc), v.vpc->cv->rle_bpv);
        else
            assert_rle_equal(zcopy(v.vpc), ref, v.vpc->cv->rle_bpv);
    }
    rle_clone_free(ref);
    /* all three copies, through the lazy transposes */
    check_copy(&v, zcopy(v.vpc), VP_Z_AXIS);
    for (int a = VP_X_AXIS; a <= VP_Y_AXIS; a++) {
        const vpRLE *c = vp_rle_axis(v.vpc, a, &err);
        assert_int_equal(err, VP_OK);
        assert_non_null(c);
        check_copy(&v, c, a);
    }

    /* render along each axis: something must show */
    for (int i = 0; i <= VP_NORM_MAX; i++)
        shade[i] = 200.0f;
    assert_int_equal(vpSetLookupShader(v.vpc, 1, 1, 0, shade, sizeof shade,
                                       0, NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(v.vpc, image, 96, 96, 96, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpSeti(v.vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    for (int a = VP_X_AXIS; a <= VP_Z_AXIS; a++) {
        size_t lit = 0;
        /* the thin axis seen edge-on gives a line; other axes a picture */
        assert_int_equal(vpCurrentMatrix(v.vpc, VP_MODEL), VP_OK);
        assert_int_equal(vpIdentityMatrix(v.vpc), VP_OK);
        /* tilted at least 20 degrees from every axis, so no sheet is
         * seen edge-on */
        if (a == VP_X_AXIS) {
            assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, 65.0), VP_OK);
            assert_int_equal(vpRotate(v.vpc, VP_X_AXIS, 20.0), VP_OK);
        } else if (a == VP_Y_AXIS) {
            assert_int_equal(vpRotate(v.vpc, VP_X_AXIS, 65.0), VP_OK);
            assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, 20.0), VP_OK);
        } else {
            assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, 25.0), VP_OK);
            assert_int_equal(vpRotate(v.vpc, VP_X_AXIS, 25.0), VP_OK);
        }
        memset(image, 0, sizeof image);
        assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
        {
            int got = -1;
            assert_int_equal(vpGeti(v.vpc, VP_VIEW_AXIS, &got), VP_OK);
            assert_int_equal(got, a);
        }
        for (size_t i = 0; i < sizeof image; i++)
            lit += image[i] != 0;
        assert_true(lit > 0);
    }
    vol_free(&v);
}

static void test_thin_xy(void **state)
{
    (void)state;
    check_thin(1024, 1024, 1);
}

static void test_thin_xz(void **state)
{
    (void)state;
    check_thin(1024, 1, 1024);
}

static void test_thin_yz(void **state)
{
    (void)state;
    check_thin(1, 1024, 1024);
}

/* Sizes past VolPack's limit are refused; the limit itself is accepted. */
static void test_dimension_limit(void **state)
{
    vpContext *vpc = vpCreateContext();

    (void)state;
    assert_int_equal(vpSetVolumeSize(vpc, 1024, 1024, 1024), VP_OK);
    assert_int_equal(vpSetVolumeSize(vpc, 1025, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVolumeSize(vpc, 1, 1025, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVolumeSize(vpc, 1, 1, 1025), VPERROR_BAD_VALUE);
    /* the refused calls left the size alone */
    {
        int x = 0, y = 0, z = 0;
        assert_int_equal(vpGeti(vpc, VP_XLEN, &x), VP_OK);
        assert_int_equal(vpGeti(vpc, VP_YLEN, &y), VP_OK);
        assert_int_equal(vpGeti(vpc, VP_ZLEN, &z), VP_OK);
        assert_int_equal(x, 1024);
        assert_int_equal(y, 1024);
        assert_int_equal(z, 1024);
    }
    /* 1024^3 scalars are 2^30 bytes, which an int length still holds;
     * the mismatch is caught before anything is read */
    assert_int_equal(vpSetVoxelSize(vpc, 4, 3, 1, 1), VP_OK);
    assert_int_equal(vpClassifyScalars(vpc, (unsigned char *)"", 1 << 29,
                                       0, 1, 2), VPERROR_BAD_SIZE);
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * Memory: a one-axis scene keeps one copy.
 * ------------------------------------------------------------------- */

static void test_one_copy_per_axis(void **state)
{
    Vol v;
    static float shade[VP_NORM_MAX + 1];
    static unsigned char image[64 * 64];

    (void)state;
    vol_random(&v, 30, 26, 22, 0, 21u);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(vpSetLookupShader(v.vpc, 1, 1, 0, shade, sizeof shade,
                                       0, NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(v.vpc, image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpCurrentMatrix(v.vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, 20.0), VP_OK);
    for (int i = 0; i < 3; i++)
        assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_non_null(v.vpc->cv->axis[VP_Z_AXIS]);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    assert_null(v.vpc->cv->axis[VP_Y_AXIS]);
    assert_int_equal(vpRotate(v.vpc, VP_Y_AXIS, 60.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(v.vpc), VP_OK);
    assert_non_null(v.vpc->cv->axis[VP_X_AXIS]);
    assert_null(v.vpc->cv->axis[VP_Y_AXIS]);
    vol_free(&v);
}

/* The run-length copies' live bytes, from the allocation callbacks. */
typedef struct {
    void *p;
    size_t n;
} Alloc;
static Alloc rle_allocs[64];
static size_t rle_nallocs;
static long long rle_live;

static int rle_use(const char *use)
{
    static const char *const uses[] = { "vpRLE", "scan_run", "scan_data",
                                        "RLE runs", "RLE data" };
    for (size_t i = 0; i < sizeof uses / sizeof uses[0]; i++)
        if (strcmp(use, uses[i]) == 0)
            return 1;
    return 0;
}

static void rle_log_alloc(void *p, int size, char *use, int line,
                          char *file, void *client)
{
    (void)line;
    (void)file;
    (void)client;
    if (!rle_use(use))
        return;
    assert_true(rle_nallocs < sizeof rle_allocs / sizeof rle_allocs[0]);
    rle_allocs[rle_nallocs].p = p;
    rle_allocs[rle_nallocs++].n = (size_t)size;
    rle_live += size;
}

static void rle_log_free(void *p, void *client)
{
    (void)client;
    for (size_t i = 0; i < rle_nallocs; i++)
        if (rle_allocs[i].p == p) {
            rle_live -= (long long)rle_allocs[i].n;
            rle_allocs[i] = rle_allocs[--rle_nallocs];
            return;
        }
}

static void render_yaw(vpContext *vpc, double yaw, unsigned char *image,
                       int want_axis)
{
    int axis;
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, yaw), VP_OK);
    assert_int_equal(vpSetImage(vpc, image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VIEW_AXIS, &axis), VP_OK);
    assert_int_equal(axis, want_axis);
}

static void copy_sizes(vpContext *vpc, int s[3])
{
    assert_int_equal(vpGeti(vpc, VP_VIEW_X_SIZE, &s[0]), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VIEW_Y_SIZE, &s[1]), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VIEW_Z_SIZE, &s[2]), VP_OK);
}

/* The whole .cv file the context writes (malloc'd, *n bytes). */
static unsigned char *store_cv(vpContext *vpc, long *n)
{
    FILE *f = tmpfile();
    unsigned char *buf;

    assert_non_null(f);
    assert_int_equal(vpStoreClassifiedVolume(vpc, fileno(f)), VP_OK);
    *n = lseek(fileno(f), 0, SEEK_END);
    assert_true(*n > 0);
    buf = malloc((size_t)*n);
    assert_non_null(buf);
    assert_int_equal(pread(fileno(f), buf, (size_t)*n, 0), *n);
    fclose(f);
    return buf;
}

/* Seen only along X, a classified volume holds the X copy alone: the
 * unused Z copy classification made is freed once X has been made from
 * it.  Turning back to Z rebuilds it byte for byte, and every image and
 * the stored file are those of a context that kept both copies. */
static void test_x_only_one_copy(void **state)
{
    Vol a, b, c;
    static float shade[VP_NORM_MAX + 1];
    static unsigned char ax[64 * 64], az[64 * 64], bx[64 * 64],
        bz[64 * 64];
    int sa[3], sb[3];
    vpRLE *zref;
    unsigned char *fb, *fc;
    long nb, nc;

    (void)state;
    for (int i = 0; i <= VP_NORM_MAX; i++)
        shade[i] = (float)(i % 251);
    vol_random(&a, 30, 26, 22, 0, 33u);
    vol_random(&b, 30, 26, 22, 0, 33u);
    vol_random(&c, 30, 26, 22, 0, 33u);
    rle_nallocs = 0;
    rle_live = 0;
    assert_int_equal(vpSetCallback(a.vpc, VP_LOG_ALLOC_FUNC,
                                   (void *)rle_log_alloc), VP_OK);
    assert_int_equal(vpSetCallback(a.vpc, VP_LOG_FREE_FUNC,
                                   (void *)rle_log_free), VP_OK);
    for (Vol *v = &a; v != NULL; v = v == &a ? &b : v == &b ? &c : NULL) {
        assert_int_equal(vpClassifyVolume(v->vpc), VP_OK);
        assert_int_equal(vpSetLookupShader(v->vpc, 1, 1, 0, shade,
                                           sizeof shade, 0, NULL, 0), VP_OK);
    }
    zref = rle_clone(zcopy(b.vpc), 4);

    /* b: along Z, then X; both copies stay */
    render_yaw(b.vpc, 20.0, bz, VP_Z_AXIS);
    render_yaw(b.vpc, 80.0, bx, VP_X_AXIS);
    copy_sizes(b.vpc, sb);
    assert_true(sb[0] > 0 && sb[1] == 0 && sb[2] > 0);

    /* a: along X only; one copy, and nothing else of the kind lives */
    for (int r = 0; r < 2; r++) {
        render_yaw(a.vpc, 80.0, ax, VP_X_AXIS);
        copy_sizes(a.vpc, sa);
        assert_int_equal(sa[0], sb[0]);
        assert_int_equal(sa[1], 0);
        assert_int_equal(sa[2], 0);
        assert_null(a.vpc->cv->axis[VP_Z_AXIS]);
        assert_int_equal(rle_live, sa[0]);
        assert_memory_equal(ax, bx, sizeof ax);
    }
    /* back to Z: the same copy, the same image; now both are in use */
    render_yaw(a.vpc, 20.0, az, VP_Z_AXIS);
    assert_memory_equal(az, bz, sizeof az);
    assert_rle_equal(zcopy(a.vpc), zref, 4);
    copy_sizes(a.vpc, sa);
    assert_int_equal(sa[2], sb[2]);
    assert_int_equal(rle_live, (long long)sa[0] + sa[2]);
    render_yaw(a.vpc, 80.0, ax, VP_X_AXIS);
    assert_memory_equal(ax, bx, sizeof ax);
    assert_int_equal(rle_live, (long long)sa[0] + sa[2]);

    /* c, never rendered, stores the file b (both copies used) stores */
    fb = store_cv(b.vpc, &nb);
    fc = store_cv(c.vpc, &nc);
    assert_int_equal(nb, nc);
    assert_memory_equal(fb, fc, (size_t)nb);
    free(fb);
    free(fc);
    /* with Z disabled the Z copy goes the same way, and comes back when
     * Z is enabled again */
    assert_int_equal(vpEnable(c.vpc, VP_VIEW_Z_AXIS, 0), VP_OK);
    assert_int_equal(vpClassifyVolume(c.vpc), VP_OK);
    render_yaw(c.vpc, 80.0, ax, VP_X_AXIS);
    assert_memory_equal(ax, bx, sizeof ax);
    copy_sizes(c.vpc, sa);
    assert_true(sa[0] > 0 && sa[1] == 0 && sa[2] == 0);
    assert_int_equal(vpIdentityMatrix(c.vpc), VP_OK);
    assert_int_equal(vpRotate(c.vpc, VP_Y_AXIS, 20.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(c.vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpEnable(c.vpc, VP_VIEW_Z_AXIS, 1), VP_OK);
    render_yaw(c.vpc, 20.0, az, VP_Z_AXIS);
    assert_memory_equal(az, bz, sizeof az);

    rle_clone_free(zref);
    vol_free(&a);
    vol_free(&b);
    vol_free(&c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_helpers),
        cmocka_unit_test(test_progress_helper),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_scalars_threads),
        cmocka_unit_test(test_brainsmall_threads),
        cmocka_unit_test(test_thin_xy),
        cmocka_unit_test(test_thin_xz),
        cmocka_unit_test(test_thin_yz),
        cmocka_unit_test(test_dimension_limit),
        cmocka_unit_test(test_one_copy_per_axis),
        cmocka_unit_test(test_x_only_one_copy),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
