/*
 * test_classify.c: volume layout and checks (src/volume.c), classification
 * (src/classify.c) and the run-length copies (src/rle.c).
 *
 * The reference for every classified volume is a brute-force
 * classification of the raw voxels by VolPack 1.0's rule: a voxel
 * is kept when the float product of its table lookups exceeds the float
 * threshold, and its record is the first rle_bpv-1 raw bytes plus
 * (int)(255*opacity).  Each axis copy is decoded voxel by voxel and
 * compared with it.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "volpack.h"
#include "vp_internal.h"
#include "testutil.h"

/* ---------------------------------------------------------------------
 * Helpers.
 * ------------------------------------------------------------------- */

static uint32_t rng_next(uint32_t *s)
{
    /* xorshift32: reproducible on every platform, unlike rand() */
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return *s = x;
}

/* A test volume: the context, its raw voxels and its tables. */
typedef struct {
    vpContext *vpc;
    int xlen, ylen, zlen, bpv;
    unsigned char *raw;
    size_t raw_size;
    int xstride, ystride, zstride;
    float *table[VP_MAX_FIELDS];
    int table_len[VP_MAX_FIELDS];
} Vol;

/*
 * The layout most tests use: 4-byte voxels {u16 a (max 1000); u8 b;
 * u8 c (max 200)}, nsf shading fields, two classifier parameters on the
 * given fields.  Raw voxels are random; tables are random with a share
 * of exact zeros so that runs of both kinds appear.
 */
static void vol_init(Vol *v, int xlen, int ylen, int zlen, int nsf,
                     int field0, int field1, uint32_t seed, int permuted)
{
    static const int maxes[3] = { 1000, 255, 200 };
    const int fields[2] = { field0, field1 };

    memset(v, 0, sizeof *v);
    v->vpc = vpCreateContext();
    assert_non_null(v->vpc);
    v->xlen = xlen;
    v->ylen = ylen;
    v->zlen = zlen;
    v->bpv = 4;
    v->raw_size = (size_t)xlen * ylen * zlen * 4;
    v->raw = malloc(v->raw_size);
    assert_non_null(v->raw);
    for (size_t i = 0; i < v->raw_size; i += 4) {
        uint16_t a = (uint16_t)(rng_next(&seed) % 1001);
        memcpy(v->raw + i, &a, 2);
        v->raw[i + 2] = (unsigned char)rng_next(&seed);
        v->raw[i + 3] = (unsigned char)(rng_next(&seed) % 201);
    }
    if (permuted) {
        /* x slowest, then z, then y fastest: classification must follow
         * the strides, not assume x is contiguous */
        v->ystride = 4;
        v->zstride = 4 * ylen;
        v->xstride = 4 * ylen * zlen;
    } else {
        v->xstride = 4;
        v->ystride = 4 * xlen;
        v->zstride = 4 * xlen * ylen;
    }
    assert_int_equal(vpSetVolumeSize(v->vpc, xlen, ylen, zlen), VP_OK);
    assert_int_equal(vpSetVoxelSize(v->vpc, 4, 3, nsf, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 0, 2, 0, 1000), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 2, 1, 3, 200), VP_OK);
    assert_int_equal(vpSetRawVoxels(v->vpc, v->raw, (int)v->raw_size,
                                    v->xstride, v->ystride, v->zstride),
                     VP_OK);
    for (int p = 0; p < 2; p++) {
        int n = maxes[fields[p]] + 1;
        v->table[p] = malloc((size_t)n * sizeof(float));
        assert_non_null(v->table[p]);
        v->table_len[p] = n;
        for (int i = 0; i < n; i++) {
            uint32_t r = rng_next(&seed);
            v->table[p][i] = r % 3 == 0 ? 0.0f :
                             (float)(r >> 8) / (float)(1u << 24);
        }
        assert_int_equal(vpSetClassifierTable(v->vpc, p, fields[p],
                                              v->table[p],
                                              n * (int)sizeof(float)),
                         VP_OK);
    }
}

static void vol_free(Vol *v)
{
    vpDestroyContext(v->vpc);
    free(v->raw);
    for (int p = 0; p < VP_MAX_FIELDS; p++)
        free(v->table[p]);
}

static const unsigned char *vol_voxel(const Vol *v, int x, int y, int z)
{
    return v->raw + (size_t)x * v->xstride + (size_t)y * v->ystride +
           (size_t)z * v->zstride;
}

/* The fact-sheet classification of one voxel; returns 1 if kept and fills
 * the expected record. */
static int brute_record(const vpContext *vpc, const unsigned char *voxel,
                        int rle_bpv, unsigned char *rec)
{
    float opacity = 1.0f;
    int copy;

    for (int p = 0; p < vpc->num_clsfy_params; p++) {
        int f = vpc->param_field[p];
        unsigned val = 0;
        if (vpc->field_size[f] == 1) {
            val = voxel[vpc->field_offset[f]];
        } else {
            uint16_t s;
            memcpy(&s, voxel + vpc->field_offset[f], 2);
            val = s;
        }
        opacity *= vpc->clsfy_table[p][val];
    }
    if (!(opacity > (float)vpc->min_opacity))
        return 0;
    memset(rec, 0, (size_t)rle_bpv);
    copy = rle_bpv - 1 < vpc->raw_bytes_per_voxel ? rle_bpv - 1 :
           vpc->raw_bytes_per_voxel;
    memcpy(rec, voxel, (size_t)copy);
    {
        float q = 255.0f * opacity;
        rec[rle_bpv - 1] = q <= 0.0f ? 0 : q >= 255.0f ? 255 :
                           (unsigned char)(int)q;
    }
    return 1;
}

/* World axes along i, j, k of each copy, as VolPack 1.0 orders them: the
 * X copy runs y, z, x; the Y copy z, x, y; the Z copy x, y, z. */
static const int copy_axes[3][3] = { { 1, 2, 0 }, { 2, 0, 1 }, { 0, 1, 2 } };

/*
 * Checks the run-length invariants of one copy: an even number of run
 * bytes per scanline summing to ilen; zeros only as the leading transparent
 * run, the final opaque run or a split separator between two 255s; offsets
 * consistent with the runs.  Fails the test on the first violation.
 */
static void check_rle_invariants(const vpRLE *rle)
{
    size_t scans = (size_t)rle->jlen * rle->klen;

    assert_int_equal(rle->scan_run[0], 0);
    assert_int_equal(rle->scan_data[0], 0);
    assert_int_equal(rle->scan_run[scans], rle->num_runs);
    assert_int_equal(rle->scan_data[scans], rle->num_voxels);
    for (size_t s = 0; s < scans; s++) {
        size_t b = rle->scan_run[s], e = rle->scan_run[s + 1];
        size_t sum = 0, opaque = 0;
        assert_true(e > b);
        assert_int_equal((e - b) % 2, 0);
        for (size_t r = b; r < e; r++) {
            unsigned len = rle->runs[r];
            if (len == 0 && r != b && r != e - 1) {
                if (!(rle->runs[r - 1] == 255 && rle->runs[r + 1] != 0))
                    print_error("scanline %zu: stray 0 at run %zu\n", s,
                                r - b);
                assert_int_equal(rle->runs[r - 1], 255);
            }
            sum += len;
            if ((r - b) % 2 == 1)
                opaque += len;
        }
        assert_int_equal(sum, (size_t)rle->ilen);
        assert_int_equal(rle->scan_data[s + 1] - rle->scan_data[s], opaque);
    }
}

/* Decodes one copy and compares every voxel with brute force. */
static void check_copy_against_raw(const Vol *v, int axis)
{
    vpContext *vpc = v->vpc;
    const vpClassified *cv = vpc->cv;
    vpResult err = VP_OK;
    const vpRLE *rle = vp_rle_axis(vpc, axis, &err);
    const int len[3] = { v->xlen, v->ylen, v->zlen };
    const int *ax = copy_axes[axis];
    int bpv;
    unsigned char expect[32];
    const unsigned char *data;
    size_t kept = 0;

    assert_non_null(cv);
    assert_int_equal(err, VP_OK);
    assert_non_null(rle);
    bpv = cv->rle_bpv;
    assert_int_equal(rle->ilen, len[ax[0]]);
    assert_int_equal(rle->jlen, len[ax[1]]);
    assert_int_equal(rle->klen, len[ax[2]]);
    check_rle_invariants(rle);
    data = rle->data;
    for (int k = 0; k < rle->klen; k++)
        for (int j = 0; j < rle->jlen; j++) {
            size_t s = (size_t)k * rle->jlen + j;
            size_t r = rle->scan_run[s], e = rle->scan_run[s + 1];
            int i = 0;
            for (; r < e; r += 2) {
                int t = rle->runs[r], o = rle->runs[r + 1];
                for (int n = 0; n < t + o; n++, i++) {
                    int c[3];
                    c[ax[0]] = i;
                    c[ax[1]] = j;
                    c[ax[2]] = k;
                    int want = brute_record(vpc, vol_voxel(v, c[0], c[1], c[2]),
                                            bpv, expect);
                    int have = n >= t;
                    if (want != have)
                        print_error("axis %d voxel (%d,%d,%d): kept %d, "
                                    "expected %d\n", axis, c[0], c[1], c[2],
                                    have, want);
                    assert_int_equal(have, want);
                    if (have) {
                        assert_memory_equal(data, expect, (size_t)bpv);
                        data += bpv;
                        kept++;
                    }
                }
            }
            assert_int_equal(i, rle->ilen);
        }
    assert_int_equal(kept, rle->num_voxels);
}

/* Deep equality of two copies. */
static void assert_rle_equal(const vpRLE *a, const vpRLE *b, int bpv)
{
    size_t scans = (size_t)a->jlen * a->klen + 1;

    assert_int_equal(a->ilen, b->ilen);
    assert_int_equal(a->jlen, b->jlen);
    assert_int_equal(a->klen, b->klen);
    assert_int_equal(a->num_runs, b->num_runs);
    assert_int_equal(a->num_voxels, b->num_voxels);
    assert_memory_equal(a->runs, b->runs, a->num_runs);
    if (a->num_voxels)
        assert_memory_equal(a->data, b->data, a->num_voxels * (size_t)bpv);
    assert_memory_equal(a->scan_run, b->scan_run, scans * sizeof(size_t));
    assert_memory_equal(a->scan_data, b->scan_data, scans * sizeof(size_t));
}

/* A deep copy of a copy, to compare volumes built one after the other. */
static vpRLE *rle_clone(const vpRLE *a, int bpv)
{
    size_t scans = (size_t)a->jlen * a->klen + 1;
    vpRLE *b = calloc(1, sizeof *b);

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
    free(b->runs);
    free(b->data);
    free(b->scan_run);
    free(b->scan_data);
    free(b);
}

/* ---------------------------------------------------------------------
 * vpRamp.
 * ------------------------------------------------------------------- */

static void test_ramp_values(void **state)
{
    float t[16];
    int x[3] = { 2, 6, 10 };
    float y[3] = { 0.0f, 1.0f, 0.5f };

    (void)state;
    for (int i = 0; i < 16; i++)
        t[i] = -7.0f;
    assert_int_equal(vpRamp(t, sizeof(float), 3, x, y), VP_OK);
    /* outside the ramp nothing is written */
    assert_true(t[0] == -7.0f && t[1] == -7.0f && t[11] == -7.0f);
    assert_float_equal(t[2], 0.0f, 0.0);
    assert_float_equal(t[3], 0.25f, 1e-7);
    assert_float_equal(t[4], 0.5f, 1e-7);
    assert_float_equal(t[6], 1.0f, 0.0);
    assert_float_equal(t[8], 0.75f, 1e-7);
    assert_float_equal(t[10], 0.5f, 0.0);

    /* a stride in bytes: every other float of an interleaved table */
    for (int i = 0; i < 16; i++)
        t[i] = -7.0f;
    int x2[2] = { 0, 4 };
    float y2[2] = { 1.0f, 0.0f };
    assert_int_equal(vpRamp(t, 2 * sizeof(float), 2, x2, y2), VP_OK);
    for (int i = 0; i <= 4; i++) {
        assert_float_equal(t[2 * i], 1.0f - 0.25f * (float)i, 1e-7);
        assert_true(t[2 * i + 1] == -7.0f);
    }

    /* one point sets one entry */
    int x1[1] = { 3 };
    float y1[1] = { 0.125f };
    assert_int_equal(vpRamp(t, sizeof(float), 1, x1, y1), VP_OK);
    assert_float_equal(t[3], 0.125f, 0.0);
}

static void test_ramp_brainsmall_table(void **state)
{
    /* the density ramp of VolPack's examples; 1/24 steps, exact ends */
    float d[256];
    int x[3] = { 0, 24, 255 };
    float y[3] = { 0.0f, 1.0f, 1.0f };

    (void)state;
    assert_int_equal(vpRamp(d, sizeof(float), 3, x, y), VP_OK);
    for (int i = 0; i <= 24; i++)
        assert_float_equal(d[i], (float)((double)i / 24.0), 0.0);
    for (int i = 24; i < 256; i++)
        assert_float_equal(d[i], 1.0f, 0.0);
}

static void test_ramp_errors(void **state)
{
    float t[8];
    int up[2] = { 1, 4 }, flat[2] = { 3, 3 }, down[2] = { 4, 1 };
    float y[2] = { 0.0f, 1.0f };

    (void)state;
    assert_int_equal(vpRamp(t, sizeof(float), 0, up, y), VPERROR_BAD_VALUE);
    assert_int_equal(vpRamp(t, sizeof(float), -1, up, y), VPERROR_BAD_VALUE);
    assert_int_equal(vpRamp(t, sizeof(float), 2, flat, y), VPERROR_BAD_VALUE);
    assert_int_equal(vpRamp(t, sizeof(float), 2, down, y), VPERROR_BAD_VALUE);
    assert_int_equal(vpRamp(NULL, sizeof(float), 2, up, y),
                     VPERROR_BAD_VALUE);
}

/* ---------------------------------------------------------------------
 * Classification against brute force.
 * ------------------------------------------------------------------- */

static void classify_and_check_all(int nsf, int f0, int f1, double minop,
                                   uint32_t seed, int permuted)
{
    Vol v;

    vol_init(&v, 17, 9, 13, nsf, f0, f1, seed, permuted);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, minop), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(vpGetError(v.vpc), VP_OK);
    assert_non_null(v.vpc->cv);
    assert_true(v.vpc->cv->min_opacity == minop);
    for (int axis = VP_X_AXIS; axis <= VP_Z_AXIS; axis++)
        check_copy_against_raw(&v, axis);
    vol_free(&v);
}

static void test_classify_random_fast_path(void **state)
{
    (void)state;
    /* two one-byte parameters, 4-byte records */
    classify_and_check_all(2, 1, 2, 0.05, 12345u, 0);
    classify_and_check_all(2, 1, 2, 0.3, 777u, 1);
}

static void test_classify_random_two_byte_param(void **state)
{
    (void)state;
    /* a 2-byte parameter takes the general path */
    classify_and_check_all(2, 0, 2, 0.1, 4242u, 0);
    classify_and_check_all(1, 0, 1, 0.0, 99u, 1);
}

static void test_classify_random_padded_record(void **state)
{
    Vol v;

    (void)state;
    /* three shading fields end at byte 4: rle_bpv = roundup(5, 2) = 6,
     * one byte more than the raw voxel holds */
    classify_and_check_all(3, 1, 2, 0.05, 31337u, 0);
    vol_init(&v, 5, 4, 3, 3, 1, 2, 1u, 0);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(v.vpc->cv->rle_bpv, 6);
    vol_free(&v);
}

static void test_classify_keep_all(void **state)
{
    Vol v;
    vpResult err;

    (void)state;
    /* min_opacity -1 keeps every voxel, even those of opacity 0 */
    classify_and_check_all(2, 1, 2, -1.0, 5u, 0);
    vol_init(&v, 17, 9, 13, 2, 1, 2, 5u, 0);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, -1.0), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    for (int a = 0; a < 3; a++)
        assert_int_equal(vp_rle_axis(v.vpc, a, &err)->num_voxels,
                         (size_t)17 * 9 * 13);
    vol_free(&v);
}

/* Copies built from an X or Y copy (as a loaded file may hold) equal the
 * ones built from Z. */
static void test_transpose_from_any_copy(void **state)
{
    Vol v;
    vpResult err;
    vpRLE *ref[3];
    vpClassified *cv;

    (void)state;
    vol_init(&v, 17, 9, 13, 2, 1, 2, 2024u, 0);
    assert_int_equal(vpSetd(v.vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    cv = v.vpc->cv;
    for (int a = 0; a < 3; a++)
        ref[a] = rle_clone(vp_rle_axis(v.vpc, a, &err), cv->rle_bpv);
    for (int keep = VP_X_AXIS; keep <= VP_Y_AXIS; keep++) {
        for (int a = 0; a < 3; a++)
            if (a != keep) {
                vp_rle_free(v.vpc, cv->axis[a]);
                cv->axis[a] = NULL;
            }
        for (int a = 0; a < 3; a++) {
            const vpRLE *r = vp_rle_axis(v.vpc, a, &err);
            assert_non_null(r);
            assert_rle_equal(r, ref[a], cv->rle_bpv);
        }
    }
    for (int a = 0; a < 3; a++)
        rle_clone_free(ref[a]);
    vol_free(&v);
}

/* ---------------------------------------------------------------------
 * Long scanlines: runs over 255 and 510 voxels, along each copy's i axis.
 * ------------------------------------------------------------------- */

/* A volume whose voxel (x,y,z) is opaque when pattern(i) says so, i being
 * the coordinate along long_axis; one 1-byte field, one parameter. */
static vpContext *long_volume(int long_axis, int n, int (*pattern)(int),
                              unsigned char **raw_out, float *table)
{
    int len[3] = { 2, 3, 2 };
    vpContext *vpc = vpCreateContext();
    unsigned char *raw;
    size_t count;

    assert_non_null(vpc);
    len[long_axis] = n;
    count = (size_t)len[0] * len[1] * len[2];
    raw = malloc(count);
    assert_non_null(raw);
    for (int z = 0; z < len[2]; z++)
        for (int y = 0; y < len[1]; y++)
            for (int x = 0; x < len[0]; x++) {
                int c[3] = { x, y, z };
                raw[((size_t)z * len[1] + y) * len[0] + x] =
                    (unsigned char)(pattern(c[long_axis]) ? 200 : 10);
            }
    for (int i = 0; i < 256; i++)
        table[i] = i >= 100 ? 1.0f : 0.0f;
    assert_int_equal(vpSetVolumeSize(vpc, len[0], len[1], len[2]), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 1, 1, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, 0, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, raw, (int)count, 1, len[0],
                                    len[0] * len[1]), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 0, table,
                                          256 * (int)sizeof(float)), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    *raw_out = raw;
    return vpc;
}

static int all_clear(int i) { (void)i; return 0; }
static int all_opaque(int i) { (void)i; return 1; }
static int middle_300(int i) { return i >= 100 && i < 400; }
/* short runs everywhere, some long ones, and runs starting past 255 */
static int mixed(int i)
{
    return (i % 7 == 0) || (i >= 300 && i < 570) || (i >= 800 && i < 1000);
}

/* The runs of every scanline of the copy along the long axis (if want is
 * not NULL), and the pattern in every copy. */
static void expect_scanline_runs(int long_axis, int n, int (*pattern)(int),
                                 const unsigned char *want, size_t nwant)
{
    /* copy whose i axis is the long one: y -> X copy, z -> Y, x -> Z */
    static const int copy_of[3] = { VP_Z_AXIS, VP_X_AXIS, VP_Y_AXIS };
    unsigned char *raw;
    float table[256];
    vpContext *vpc = long_volume(long_axis, n, pattern, &raw, table);
    vpResult err;
    const vpRLE *rle = vp_rle_axis(vpc, copy_of[long_axis], &err);

    assert_non_null(rle);
    assert_int_equal(rle->ilen, n);
    if (want != NULL)
        for (size_t s = 0; s < (size_t)rle->jlen * rle->klen; s++) {
            assert_int_equal(rle->scan_run[s + 1] - rle->scan_run[s], nwant);
            assert_memory_equal(rle->runs + rle->scan_run[s], want, nwant);
        }
    /* every copy, decoded, holds exactly the pattern */
    for (int a = 0; a < 3; a++) {
        const vpRLE *c = vp_rle_axis(vpc, a, &err);
        const int *ax = copy_axes[a];
        const unsigned char *data;
        assert_non_null(c);
        check_rle_invariants(c);
        data = c->data;
        for (int k = 0; k < c->klen; k++)
            for (int j = 0; j < c->jlen; j++) {
                size_t s = (size_t)k * c->jlen + j;
                int i = 0;
                for (size_t r = c->scan_run[s]; r < c->scan_run[s + 1];
                     r += 2)
                    for (int n = 0; n < c->runs[r] + c->runs[r + 1];
                         n++, i++) {
                        int co[3];
                        co[ax[0]] = i;
                        co[ax[1]] = j;
                        co[ax[2]] = k;
                        assert_int_equal(n >= c->runs[r],
                                         pattern(co[long_axis]));
                        if (n >= c->runs[r]) {
                            assert_int_equal(data[0], 200);
                            assert_int_equal(data[1], 255);
                            data += 2;
                        }
                    }
            }
    }
    vpDestroyContext(vpc);
    free(raw);
}

static void test_long_scanlines(void **state)
{
    static const unsigned char clear600[] = { 255, 0, 255, 0, 90, 0 };
    static const unsigned char opaque600[] = { 0, 255, 0, 255, 0, 90 };
    static const unsigned char clear300[] = { 255, 0, 45, 0 };
    static const unsigned char clear255[] = { 255, 0 };
    static const unsigned char clear256[] = { 255, 0, 1, 0 };
    static const unsigned char mid600[] = { 100, 255, 0, 45, 200, 0 };

    (void)state;
    for (int axis = 0; axis < 3; axis++) {
        expect_scanline_runs(axis, 600, all_clear, clear600, 6);
        expect_scanline_runs(axis, 600, all_opaque, opaque600, 6);
        expect_scanline_runs(axis, 300, all_clear, clear300, 4);
        expect_scanline_runs(axis, 255, all_clear, clear255, 2);
        expect_scanline_runs(axis, 256, all_clear, clear256, 4);
        expect_scanline_runs(axis, 600, middle_300, mid600, 6);
        expect_scanline_runs(axis, VP_MAX_VOLUME_DIM, mixed, NULL, 0);
    }
}

/* ---------------------------------------------------------------------
 * The three classification entry points agree.
 * ------------------------------------------------------------------- */

/* 8-bit scalars and the raw voxels vpScanlineNormals makes of them
 * (4-byte voxels {u16 normal; u8 scalar; u8 gradient}). */
typedef struct {
    vpContext *vpc;
    int xlen, ylen, zlen;
    unsigned char *scalars;
    unsigned char *raw;
    float scalar_table[256], grad_table[VP_GRAD_MAX + 1];
} ScalarVol;

static void scalar_vol_init(ScalarVol *s, int xlen, int ylen, int zlen,
                            uint32_t seed)
{
    size_t n = (size_t)xlen * ylen * zlen;
    int sx[3] = { 0, 60, 255 }, gx[3] = { 0, 10, VP_GRAD_MAX };
    float sy[3] = { 0.0f, 0.0f, 1.0f }, gy[3] = { 0.2f, 1.0f, 1.0f };

    memset(s, 0, sizeof *s);
    s->xlen = xlen;
    s->ylen = ylen;
    s->zlen = zlen;
    s->scalars = malloc(n);
    s->raw = calloc(n, 4);
    assert_true(s->scalars && s->raw);
    /* smooth blobs plus noise, so gradients and normals vary */
    for (int z = 0; z < zlen; z++)
        for (int y = 0; y < ylen; y++)
            for (int x = 0; x < xlen; x++) {
                int d = (x - xlen / 2) * (x - xlen / 2) +
                        (y - ylen / 2) * (y - ylen / 2) +
                        (z - zlen / 2) * (z - zlen / 2);
                int v = 255 - 6 * d + (int)(rng_next(&seed) % 40);
                s->scalars[((size_t)z * ylen + y) * xlen + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    s->vpc = vpCreateContext();
    assert_non_null(s->vpc);
    assert_int_equal(vpSetVolumeSize(s->vpc, xlen, ylen, zlen), VP_OK);
    assert_int_equal(vpSetVoxelSize(s->vpc, 4, 3, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(s->vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(s->vpc, 1, 1, 2, VP_SCALAR_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(s->vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpRamp(s->scalar_table, sizeof(float), 3, sx, sy),
                     VP_OK);
    assert_int_equal(vpRamp(s->grad_table, sizeof(float), 3, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(s->vpc, 0, 1, s->scalar_table,
                                          sizeof s->scalar_table), VP_OK);
    assert_int_equal(vpSetClassifierTable(s->vpc, 1, 2, s->grad_table,
                                          sizeof s->grad_table), VP_OK);
    assert_int_equal(vpSetd(s->vpc, VP_MIN_VOXEL_OPACITY, 0.1), VP_OK);
    /* the raw voxels, scanline by scanline, as vpClassifyScalars must
     * see them */
    for (int z = 0; z < zlen; z++)
        for (int y = 0; y < ylen; y++) {
            size_t slice = (size_t)xlen * ylen;
            unsigned char *sd = s->scalars + (z * slice) + (size_t)y * xlen;
            assert_int_equal(vpScanlineNormals(s->vpc, xlen, sd,
                y > 0 ? sd - xlen : NULL, y < ylen - 1 ? sd + xlen : NULL,
                z > 0 ? sd - slice : NULL, z < zlen - 1 ? sd + slice : NULL,
                s->raw + 4 * ((size_t)z * slice + (size_t)y * xlen),
                1, 2, 0), VP_OK);
        }
}

static void scalar_vol_free(ScalarVol *s)
{
    vpDestroyContext(s->vpc);
    free(s->scalars);
    free(s->raw);
}

static void test_scanline_and_scalars_match_volume(void **state)
{
    ScalarVol s;
    vpRLE *ref;
    int bpv;
    size_t n, scan_bytes;

    (void)state;
    scalar_vol_init(&s, 21, 11, 9, 8u);
    n = (size_t)s.xlen * s.ylen * s.zlen;
    scan_bytes = 4 * (size_t)s.xlen;
    assert_int_equal(vpSetRawVoxels(s.vpc, s.raw, (int)(4 * n), 4,
                                    (int)scan_bytes,
                                    (int)scan_bytes * s.ylen), VP_OK);
    assert_int_equal(vpClassifyVolume(s.vpc), VP_OK);
    bpv = s.vpc->cv->rle_bpv;
    ref = rle_clone(s.vpc->cv->axis[VP_Z_AXIS], bpv);
    assert_true(ref->num_voxels > 0 && ref->num_voxels < n);

    /* vpClassifyScalars needs no raw array */
    assert_int_equal(vpSetRawVoxels(s.vpc, NULL, 0, 0, 0, 0), VP_OK);
    assert_int_equal(vpClassifyScalars(s.vpc, s.scalars, (int)n, 1, 2, 0),
                     VP_OK);
    assert_int_equal(vpGetError(s.vpc), VP_OK);
    assert_rle_equal(s.vpc->cv->axis[VP_Z_AXIS], ref, bpv);

    /* vpClassifyScanline: z-major, then y; only complete at the end */
    assert_int_equal(vpDestroyClassifiedVolume(s.vpc), VP_OK);
    for (int z = 0; z < s.zlen; z++)
        for (int y = 0; y < s.ylen; y++) {
            vpResult err;
            if (z + y > 0) {
                /* a half-built volume cannot be used */
                assert_null(vp_rle_axis(s.vpc, VP_Z_AXIS, &err));
                assert_int_equal(err, VPERROR_BAD_VOLUME);
            }
            assert_int_equal(vpClassifyScanline(s.vpc,
                s.raw + scan_bytes * ((size_t)z * s.ylen + y)), VP_OK);
        }
    {
        vpResult err;
        const vpRLE *z = vp_rle_axis(s.vpc, VP_Z_AXIS, &err);
        assert_non_null(z);
        assert_rle_equal(z, ref, bpv);
    }
    /* a further scanline starts a new volume */
    assert_int_equal(vpClassifyScanline(s.vpc, s.raw), VP_OK);
    assert_int_equal(s.vpc->cv->next_scanline, 1);
    rle_clone_free(ref);
    scalar_vol_free(&s);
}

static int status_calls;
static double status_last;

static void count_status(double fraction, void *client)
{
    (void)client;
    assert_true(fraction >= status_last && fraction <= 1.0);
    status_calls++;
    status_last = fraction;
}

static void test_progress_reports(void **state)
{
    ScalarVol s;
    size_t n;

    (void)state;
    scalar_vol_init(&s, 8, 7, 150, 3u);
    n = (size_t)s.xlen * s.ylen * s.zlen;
    assert_int_equal(vpSetRawVoxels(s.vpc, s.raw, (int)(4 * n), 4,
                                    4 * s.xlen, 4 * s.xlen * s.ylen), VP_OK);
    assert_int_equal(vpSetCallback(s.vpc, VP_STATUS_FUNC,
                                   (void *)count_status), VP_OK);
    status_calls = 0;
    status_last = 0.0;
    assert_int_equal(vpClassifyVolume(s.vpc), VP_OK);
    assert_true(status_calls >= 1 && status_calls <= 101);
    assert_float_equal(status_last, 1.0, 0.0);
    status_calls = 0;
    status_last = 0.0;
    assert_int_equal(vpClassifyScalars(s.vpc, s.scalars, (int)n, 1, 2, 0),
                     VP_OK);
    assert_true(status_calls >= 1 && status_calls <= 101);
    assert_float_equal(status_last, 1.0, 0.0);
    scalar_vol_free(&s);
}

/* ---------------------------------------------------------------------
 * Lazy copies and the VP_VIEW_?_AXIS switches.
 * ------------------------------------------------------------------- */

static void test_lazy_copies(void **state)
{
    Vol v;
    vpResult err;
    const vpRLE *x;

    (void)state;
    vol_init(&v, 17, 9, 13, 2, 1, 2, 11u, 0);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_non_null(v.vpc->cv->axis[VP_Z_AXIS]);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    assert_null(v.vpc->cv->axis[VP_Y_AXIS]);
    x = vp_rle_axis(v.vpc, VP_X_AXIS, &err);
    assert_non_null(x);
    assert_int_equal(err, VP_OK);
    assert_ptr_equal(v.vpc->cv->axis[VP_X_AXIS], x);
    assert_null(v.vpc->cv->axis[VP_Y_AXIS]);
    /* built once */
    assert_ptr_equal(vp_rle_axis(v.vpc, VP_X_AXIS, &err), x);
    /* reclassifying starts over with the Z copy alone */
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    vol_free(&v);
}

static void test_skip_flags(void **state)
{
    Vol v;
    vpResult err = VP_OK;

    (void)state;
    vol_init(&v, 17, 9, 13, 2, 1, 2, 12u, 0);
    /* nothing classified yet */
    assert_null(vp_rle_axis(v.vpc, VP_Z_AXIS, &err));
    assert_int_equal(err, VPERROR_BAD_VOLUME);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);

    assert_int_equal(vpEnable(v.vpc, VP_VIEW_X_AXIS, 0), VP_OK);
    assert_null(vp_rle_axis(v.vpc, VP_X_AXIS, &err));
    assert_int_equal(err, VPERROR_BAD_VOLUME);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    assert_non_null(vp_rle_axis(v.vpc, VP_Y_AXIS, &err));

    /* Z disabled for rendering; still the source of the others */
    assert_int_equal(vpEnable(v.vpc, VP_VIEW_X_AXIS, 1), VP_OK);
    assert_int_equal(vpEnable(v.vpc, VP_VIEW_Z_AXIS, 0), VP_OK);
    assert_null(vp_rle_axis(v.vpc, VP_Z_AXIS, &err));
    assert_int_equal(err, VPERROR_BAD_VOLUME);
    assert_non_null(vp_rle_axis(v.vpc, VP_X_AXIS, &err));
    check_copy_against_raw(&v, VP_X_AXIS);

    /* a bad axis */
    assert_null(vp_rle_axis(v.vpc, 3, &err));
    assert_int_equal(err, VPERROR_BAD_VALUE);
    /* probing does not record an error */
    assert_int_equal(vpGetError(v.vpc), VP_OK);
    vol_free(&v);
}

/* ---------------------------------------------------------------------
 * Errors of the layout functions.
 * ------------------------------------------------------------------- */

static void test_null_context(void **state)
{
    float t[4];
    unsigned char b[4];

    (void)state;
    assert_int_equal(vpSetVolumeSize(NULL, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelSize(NULL, 1, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(NULL, 0, 1, 0, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetRawVoxels(NULL, b, 4, 1, 1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetClassifierTable(NULL, 0, 0, t, 16),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpClassifyVolume(NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpClassifyScalars(NULL, b, 4, 0, -1, -1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpClassifyScanline(NULL, b), VPERROR_BAD_VALUE);
    assert_int_equal(vpDestroyClassifiedVolume(NULL), VPERROR_BAD_VALUE);
}

static void test_layout_errors(void **state)
{
    vpContext *vpc = vpCreateContext();

    (void)state;
    assert_non_null(vpc);
    /* volume size: hardening beyond VolPack 1.0, which took anything */
    assert_int_equal(vpSetVolumeSize(vpc, -1, 4, 4), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVolumeSize(vpc, 4, VP_MAX_VOLUME_DIM + 1, 4),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVolumeSize(vpc, 0, 0, 0), VP_OK);
    assert_int_equal(vpSetVolumeSize(vpc, VP_MAX_VOLUME_DIM,
                                     VP_MAX_VOLUME_DIM, VP_MAX_VOLUME_DIM),
                     VP_OK);
    assert_int_equal(vpc->zlen, VP_MAX_VOLUME_DIM);

    /* voxel size: at most 5 fields; counts within the field count */
    assert_int_equal(vpSetVoxelSize(vpc, 8, VP_MAX_FIELDS, 1, 1),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpGetError(vpc), VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 3, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 1, 3), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, -1, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 1, -1), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 5, 5, 5), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 2, 1, 1), VP_OK);

    /* voxel fields */
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 0, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(vpc, -1, 1, 0, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(vpc, 0, 3, 0, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, 4, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, -1, 255), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVoxelField(vpc, 1, 2, 2, 1000), VP_OK);
    assert_int_equal(vpc->field_size[1], 2);
    assert_int_equal(vpc->field_offset[1], 2);
    assert_int_equal(vpc->field_max[1], 1000);

    /* classifier tables: parameter and field ranges */
    {
        float t[256];
        assert_int_equal(vpSetClassifierTable(vpc, 1, 0, t, sizeof t),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpSetClassifierTable(vpc, -1, 0, t, sizeof t),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 2, t, sizeof t),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpSetClassifierTable(vpc, 0, -1, t, sizeof t),
                         VPERROR_BAD_VALUE);
        assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
        /* a wrong size is accepted here and caught at use */
        assert_int_equal(vpSetClassifierTable(vpc, 0, 0, t, 12), VP_OK);
        assert_ptr_equal(vpc->clsfy_table[0], t);
    }
    assert_int_equal(vpGetError(vpc), VP_OK);
    vpDestroyContext(vpc);
}

/* Which calls drop the classified volume. */
static void test_layout_changes_destroy_volume(void **state)
{
    Vol v;

    (void)state;
    vol_init(&v, 6, 5, 4, 2, 1, 2, 21u, 0);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    /* size 0 (dropping the raw array after classifying) keeps it */
    assert_int_equal(vpSetRawVoxels(v.vpc, NULL, 0, 0, 0, 0), VP_OK);
    assert_non_null(v.vpc->cv);
    assert_int_equal(vpSetRawVoxels(v.vpc, v.raw, (int)v.raw_size, 4,
                                    4 * 6, 4 * 30), VP_OK);
    assert_null(v.vpc->cv);

    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(vpSetVoxelField(v.vpc, 2, 1, 3, 200), VP_OK);
    assert_null(v.vpc->cv);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(vpSetVoxelSize(v.vpc, 4, 3, 2, 2), VP_OK);
    assert_null(v.vpc->cv);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    v.vpc->view_valid = 1;
    assert_int_equal(vpSetVolumeSize(v.vpc, 6, 5, 4), VP_OK);
    assert_null(v.vpc->cv);
    assert_int_equal(v.vpc->view_valid, 0);

    /* a failed call changes nothing */
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_int_equal(vpSetVoxelField(v.vpc, 7, 1, 3, 200), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetVolumeSize(v.vpc, -6, 5, 4), VPERROR_BAD_VALUE);
    assert_non_null(v.vpc->cv);
    assert_int_equal(vpDestroyClassifiedVolume(v.vpc), VP_OK);
    assert_null(v.vpc->cv);
    assert_int_equal(vpDestroyClassifiedVolume(v.vpc), VP_OK);
    vol_free(&v);
}

/* ---------------------------------------------------------------------
 * Errors at classification time: chkRaw, chkVF, chkCl.
 * ------------------------------------------------------------------- */

/* Classifies after mutate(); expects code, recorded, and the previous
 * classified volume untouched. */
static void expect_classify_error(void (*mutate)(Vol *), vpResult code)
{
    Vol v;
    vpClassified *before;

    vol_init(&v, 6, 5, 4, 2, 1, 2, 33u, 0);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    before = v.vpc->cv;
    assert_non_null(before);
    mutate(&v);
    assert_int_equal(vpGetError(v.vpc), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), code);
    assert_int_equal(vpGetError(v.vpc), code);
    assert_ptr_equal(v.vpc->cv, before);
    vol_free(&v);
}

static void no_raw(Vol *v) { v->vpc->raw_voxels = NULL; }
static void raw_size(Vol *v) { v->vpc->raw_voxels_size -= 4; }
static void zero_dim(Vol *v) { v->vpc->ylen = 0; }
static void bpv_zero(Vol *v) { v->vpc->raw_bytes_per_voxel = 0; }
static void no_fields(Vol *v) { v->vpc->num_voxel_fields = 0; }
static void field_size3(Vol *v) { v->vpc->field_size[1] = 3; }
static void field_outside(Vol *v) { v->vpc->field_offset[2] = 4; }
static void field_overlap(Vol *v) { v->vpc->field_offset[1] = 1; }
static void no_shade_fields(Vol *v) { v->vpc->num_shade_fields = 0; }
static void table_size(Vol *v) { v->vpc->clsfy_table_size[1] -= 4; }
static void table_null(Vol *v) { v->vpc->clsfy_table[0] = NULL; }
static void params_order(Vol *v)
{
    /* parameter fields must be strictly increasing */
    v->vpc->param_field[0] = 2;
    v->vpc->param_field[1] = 1;
    v->vpc->clsfy_table_size[0] = 201 * (int)sizeof(float);
    v->vpc->clsfy_table_size[1] = 256 * (int)sizeof(float);
}
static void params_same(Vol *v)
{
    v->vpc->param_field[0] = 2;
    v->vpc->clsfy_table_size[0] = 201 * (int)sizeof(float);
}
static void param_field_bad(Vol *v) { v->vpc->param_field[1] = 3; }

static void test_classify_errors(void **state)
{
    (void)state;
    expect_classify_error(no_raw, VPERROR_BAD_VOLUME);
    expect_classify_error(raw_size, VPERROR_BAD_VOLUME);
    expect_classify_error(zero_dim, VPERROR_BAD_VOLUME);
    expect_classify_error(bpv_zero, VPERROR_BAD_VOXEL);
    expect_classify_error(no_fields, VPERROR_BAD_VOXEL);
    expect_classify_error(field_size3, VPERROR_BAD_VOXEL);
    expect_classify_error(field_outside, VPERROR_BAD_VOXEL);
    expect_classify_error(field_overlap, VPERROR_BAD_VOXEL);
    expect_classify_error(no_shade_fields, VPERROR_BAD_VOXEL);
    expect_classify_error(table_size, VPERROR_BAD_CLASSIFIER);
    expect_classify_error(table_null, VPERROR_BAD_CLASSIFIER);
    expect_classify_error(params_order, VPERROR_BAD_CLASSIFIER);
    expect_classify_error(params_same, VPERROR_BAD_CLASSIFIER);
    expect_classify_error(param_field_bad, VPERROR_BAD_CLASSIFIER);
}

/* The calls in the wrong order. */
static void test_classify_wrong_order(void **state)
{
    vpContext *vpc = vpCreateContext();
    unsigned char raw[4 * 4 * 4 * 2] = { 0 };
    unsigned char scalars[4 * 4 * 4] = { 0 };
    float table[256];   /* kept by pointer: must outlive the context */

    (void)state;
    assert_non_null(vpc);
    /* nothing declared at all */
    assert_int_equal(vpClassifyVolume(vpc), VPERROR_BAD_VOXEL);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOXEL);
    assert_int_equal(vpClassifyScalars(vpc, scalars, 64, 0, -1, -1),
                     VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOLUME);

    assert_int_equal(vpSetVolumeSize(vpc, 4, 4, 4), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, 2, 2, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, 0, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 1, 255), VP_OK);
    /* no raw voxels yet */
    assert_int_equal(vpClassifyVolume(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, raw, sizeof raw, 2, 8, 32), VP_OK);
    /* classify before tables */
    assert_int_equal(vpClassifyVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpClassifyScanline(vpc, raw), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpClassifyScalars(vpc, scalars, 64, 0, -1, -1),
                     VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_CLASSIFIER);
    assert_null(vpc->cv);

    /* scalars: the length must match the volume, fields must be valid */
    assert_int_equal(vpClassifyScalars(vpc, scalars, 63, 0, -1, -1),
                     VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SIZE);
    assert_int_equal(vpClassifyScalars(vpc, scalars, 64, 5, -1, -1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);

    /* with a table everything works */
    for (int i = 0; i < 256; i++)
        table[i] = 1.0f;
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, table, sizeof table),
                     VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    assert_int_equal(vpClassifyScalars(vpc, scalars, 64, 0, -1, -1), VP_OK);
    assert_int_equal(vpGetError(vpc), VP_OK);
    /* the scanline path checks only on the first scanline */
    assert_int_equal(vpClassifyScanline(vpc, raw), VP_OK);
    vpc->clsfy_table_size[0] = 0;
    assert_int_equal(vpClassifyScanline(vpc, raw), VP_OK);
    assert_int_equal(vpClassifyScanline(vpc, NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * The other checks of volume.c and its helpers.
 * ------------------------------------------------------------------- */

static void test_check_shader(void **state)
{
    vpContext *vpc = vpCreateContext();
    float color[2 * 8 * 3], weight[4 * 2];

    (void)state;
    assert_non_null(vpc);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 3, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, 7), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 3), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, 255), VP_OK);
    vpc->shading_mode = VP_SHADE_LOOKUP;
    vpc->color_channels = 3;
    vpc->num_materials = 2;
    vpc->color_field = 0;
    vpc->weight_field = 1;
    vpc->shade_color_table = color;
    vpc->shade_color_table_size = sizeof color;
    vpc->shade_weight_table = weight;
    vpc->shade_weight_table_size = sizeof weight;
    assert_int_equal(vp_check_shader(vpc), VP_OK);

    vpc->shade_color_table_size -= 4;
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SHADER);
    vpc->shade_color_table_size += 4;
    vpc->shade_color_table = NULL;
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    vpc->shade_color_table = color;
    vpc->color_field = 2;       /* not a shading field */
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    vpc->color_field = 1;       /* shading field, but not 2 bytes */
    vpc->shade_color_table_size = 3 * 4 * 4 * 2;
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    vpc->color_field = 0;
    vpc->shade_color_table_size = sizeof color;
    vpc->weight_field = 0;      /* 2 bytes */
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    vpc->weight_field = 2;      /* not a shading field */
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    vpc->weight_field = 1;
    vpc->shade_weight_table_size -= 4;
    assert_int_equal(vp_check_shader(vpc), VPERROR_BAD_SHADER);
    /* one material needs no weights */
    vpc->num_materials = 1;
    vpc->shade_color_table_size = sizeof color / 2;
    assert_int_equal(vp_check_shader(vpc), VP_OK);
    /* a callback shader is not checked */
    vpc->shading_mode = VP_SHADE_CALLBACK;
    vpc->shade_color_table = NULL;
    assert_int_equal(vp_check_shader(vpc), VP_OK);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SHADER);
    vpDestroyContext(vpc);
}

static void test_check_image(void **state)
{
    vpContext *vpc = vpCreateContext();
    unsigned char img[16];
    static const int gray[] = { VP_LUMINANCE, VP_LUMINANCEA };
    static const int rgb[] = { VP_RGB, VP_BGR, VP_RGBA, VP_ABGR };

    (void)state;
    assert_non_null(vpc);
    vpc->image = NULL;
    vpc->image_width = vpc->image_height = 2;
    vpc->pixel_type = VP_LUMINANCE;
    vpc->color_channels = 1;
    assert_int_equal(vp_check_image(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_IMAGE);
    vpc->image = img;
    vpc->image_width = 0;
    assert_int_equal(vp_check_image(vpc), VPERROR_BAD_IMAGE);
    vpc->image_width = 2;
    vpc->image_height = -1;
    assert_int_equal(vp_check_image(vpc), VPERROR_BAD_IMAGE);
    vpc->image_height = 2;
    for (int c = 1; c <= 3; c += 2) {
        vpc->color_channels = c;
        vpc->pixel_type = VP_ALPHA;
        assert_int_equal(vp_check_image(vpc), VP_OK);
        for (size_t i = 0; i < 2; i++) {
            vpc->pixel_type = gray[i];
            assert_int_equal(vp_check_image(vpc),
                             c == 1 ? VP_OK : VPERROR_BAD_OPTION);
        }
        for (size_t i = 0; i < 4; i++) {
            vpc->pixel_type = rgb[i];
            assert_int_equal(vp_check_image(vpc),
                             c == 3 ? VP_OK : VPERROR_BAD_OPTION);
        }
    }
    vpc->pixel_type = 12345;
    assert_int_equal(vp_check_image(vpc), VPERROR_BAD_OPTION);
    vpDestroyContext(vpc);
}

static void test_voxel_helpers(void **state)
{
    vpContext *vpc = vpCreateContext();
    unsigned char v[8] = { 0x34, 0x12, 0xff, 7, 0x78, 0x56, 0x34, 0x12 };
    float t0[256], t1[8];
    uint16_t s16;
    uint32_t s32;

    (void)state;
    assert_non_null(vpc);
    memcpy(&s16, v, 2);
    memcpy(&s32, v + 4, 4);
    assert_int_equal(vp_field_value(v + 2, 1), 0xff);
    assert_int_equal(vp_field_value(v, 2), s16);
    assert_int_equal(vp_field_value(v + 4, 4), s32);
    /* fields need not be aligned */
    memcpy(&s16, v + 1, 2);
    assert_int_equal(vp_field_value(v + 1, 2), s16);
    memcpy(&s32, v + 3, 4);
    assert_int_equal(vp_field_value(v + 3, 4), s32);

    /* rle_bpv = roundup(max(offset+size) of shading fields + 1, largest) */
    assert_int_equal(vpSetVoxelSize(vpc, 8, 3, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 1, 0, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 2, 2, 7), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 4, 4, 255), VP_OK);
    assert_int_equal(vp_rle_bytes_per_voxel(vpc), 2);       /* 1+1 */
    vpc->num_shade_fields = 2;
    assert_int_equal(vp_rle_bytes_per_voxel(vpc), 6);       /* 5 -> 6 */
    vpc->num_shade_fields = 3;
    assert_int_equal(vp_rle_bytes_per_voxel(vpc), 12);      /* 9 -> 12 */

    /* opacity: the product of the table lookups, out-of-range clamped */
    for (int i = 0; i < 256; i++)
        t0[i] = 0.5f;
    for (int i = 0; i < 8; i++)
        t1[i] = 0.125f * (float)i;
    vpc->num_clsfy_params = 2;
    vpc->param_field[0] = 0;
    vpc->param_field[1] = 1;
    vpc->clsfy_table[0] = t0;
    vpc->clsfy_table[1] = t1;
    {
        unsigned char vox[8] = { 9, 0, 3, 0, 0, 0, 0, 0 };
        assert_float_equal(vp_voxel_opacity(vpc, vox), 0.5 * 0.375, 0.0);
        vox[2] = 0xff;      /* 255 > field_max 7 */
        vox[3] = 0xff;
        assert_float_equal(vp_voxel_opacity(vpc, vox), 0.5 * 0.875, 0.0);
    }
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * Compatibility: the classified volume VolPack 1.0 wrote for brainsmall.
 * ------------------------------------------------------------------- */

static unsigned char *read_file(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b;
    long len;

    if (f == NULL)
        return NULL;
    if (fseek(f, 0, SEEK_END) != 0 || (len = ftell(f)) < 0 ||
        fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return NULL;
    }
    b = malloc((size_t)len + 1);
    if (b != NULL && fread(b, 1, (size_t)len, f) != (size_t)len) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *n = (size_t)len;
    return b;
}

static uint32_t word(const unsigned char *b, size_t off)
{
    uint32_t v;
    memcpy(&v, b + off, 4);
    return v;
}

static void test_brainsmall_matches_volpack(void **state)
{
    char *rv_path = tu_data_path("volpack-files/brainsmall.rv");
    char *cv_path = tu_data_path("volpack-files/brainsmall.cv");
    unsigned char *rv = NULL, *cvf = NULL;
    size_t nrv = 0, ncv = 0, off;
    vpContext *vpc;
    float dens[256], grad[VP_GRAD_MAX + 1];
    int dx[3] = { 0, 24, 255 }, gx[4] = { 0, 5, 20, VP_GRAD_MAX };
    float dy[3] = { 0.0f, 1.0f, 1.0f }, gy[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    int nvf, rle_bpv;
    const int lens[3] = { 128, 128, 84 };

    (void)state;
    assert_non_null(rv_path);
    assert_non_null(cv_path);
    rv = read_file(rv_path, &nrv);
    cvf = read_file(cv_path, &ncv);
    if (rv == NULL || cvf == NULL) {
        print_error("cannot read %s (\"make check\" makes it with "
                    "test/mkref)\n", rv == NULL ? rv_path : cv_path);
        fail();
    }
    free(rv_path);
    free(cv_path);
    if (nrv < 64 || ncv < 64 || word(rv, 0) != VP_RVFILE_MAGIC ||
        word(cvf, 0) != VP_CVFILE_MAGIC)
        fail_msg("VolPack's brainsmall.rv or brainsmall.cv has no valid "
                 "header");
    /* the raw volume as makevolume wrote it: the header (magic, sizes,
     * bytes per voxel, field counts; from byte 44 the field sizes, then
     * their offsets, then their maxima), then the voxels */
    vpc = vpCreateContext();
    assert_non_null(vpc);
    nvf = (int)word(rv, 20);
    assert_int_equal(vpSetVolumeSize(vpc, (int)word(rv, 4), (int)word(rv, 8),
                                     (int)word(rv, 12)), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, (int)word(rv, 16), nvf,
                                    (int)word(rv, 24), (int)word(rv, 28)),
                     VP_OK);
    for (int f = 0; f < nvf; f++)
        assert_int_equal(vpSetVoxelField(vpc, f,
                         (int)word(rv, 44 + 4 * (size_t)f),
                         (int)word(rv, 44 + 4 * (size_t)(nvf + f)),
                         (int)word(rv, 44 + 4 * (size_t)(2 * nvf + f))),
                         VP_OK);
    off = 44 + 12 * (size_t)nvf;
    assert_int_equal(vpSetRawVoxels(vpc, rv + off, (int)(nrv - off),
                                    (int)word(rv, 32), (int)word(rv, 36),
                                    (int)word(rv, 40)), VP_OK);
    /* classifyvolume's classifier */
    assert_int_equal(vpRamp(dens, sizeof(float), 3, dx, dy), VP_OK);
    assert_int_equal(vpRamp(grad, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, dens, sizeof dens),
                     VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, grad, sizeof grad),
                     VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    rle_bpv = (int)word(cvf, 16);
    assert_int_equal(vpc->cv->rle_bpv, rle_bpv);

    /* the .cv copies, X, Y, Z, after the 64-byte header and 12 bytes per
     * field, each padded to 8 bytes */
    off = (64 + 12 * (size_t)word(cvf, 20) + 7) & ~(size_t)7;
    for (int a = 0; a < 3; a++) {
        size_t nruns = word(cvf, 24 + 12 * (size_t)a);
        size_t nvox = word(cvf, 28 + 12 * (size_t)a);
        size_t noffs = word(cvf, 32 + 12 * (size_t)a);
        vpResult err;
        const vpRLE *r = vp_rle_axis(vpc, a, &err);
        assert_non_null(r);
        assert_int_equal(r->num_runs, nruns);
        assert_int_equal(r->num_voxels, nvox);
        assert_true(off + nruns <= ncv);
        assert_memory_equal(r->runs, cvf + off, nruns);
        off += (nruns + 7) & ~(size_t)7;
        assert_true(off + nvox * (size_t)rle_bpv <= ncv);
        assert_memory_equal(r->data, cvf + off, nvox * (size_t)rle_bpv);
        off += (nvox * (size_t)rle_bpv + 7) & ~(size_t)7;
        off += (noffs * (size_t)lens[a] * 8 + 7) & ~(size_t)7;
    }
    assert_int_equal(off, ncv);
    vpDestroyContext(vpc);
    free(rv);
    free(cvf);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ramp_values),
        cmocka_unit_test(test_ramp_brainsmall_table),
        cmocka_unit_test(test_ramp_errors),
        cmocka_unit_test(test_classify_random_fast_path),
        cmocka_unit_test(test_classify_random_two_byte_param),
        cmocka_unit_test(test_classify_random_padded_record),
        cmocka_unit_test(test_classify_keep_all),
        cmocka_unit_test(test_transpose_from_any_copy),
        cmocka_unit_test(test_long_scanlines),
        cmocka_unit_test(test_scanline_and_scalars_match_volume),
        cmocka_unit_test(test_progress_reports),
        cmocka_unit_test(test_lazy_copies),
        cmocka_unit_test(test_skip_flags),
        cmocka_unit_test(test_null_context),
        cmocka_unit_test(test_layout_errors),
        cmocka_unit_test(test_layout_changes_destroy_volume),
        cmocka_unit_test(test_classify_errors),
        cmocka_unit_test(test_classify_wrong_order),
        cmocka_unit_test(test_check_shader),
        cmocka_unit_test(test_check_image),
        cmocka_unit_test(test_voxel_helpers),
        cmocka_unit_test(test_brainsmall_matches_volpack),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
