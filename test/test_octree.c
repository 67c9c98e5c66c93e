/*
 * test_octree.c: the min-max octree (src/octree.c) and vpRenderRawVolume
 * (src/raw.c).
 *
 *  - the structure of octrees built from synthetic volumes, read back from
 *    their .oct files: header and node layout, levels, depth-first child
 *    blocks, the subdivision rule, node min/max really bounding the voxels
 *    below;
 *  - vpOctreeMask against a brute-force mask computed from those nodes,
 *    and no visible voxel inside a node it calls transparent;
 *  - .oct round trips, VolPack's own brainsmall.oct (test/mkref): our
 *    octree of brainsmall.rv is byte-identical to it, and it loads and
 *    stores back unchanged, also from the other byte order;
 *  - every truncation of a small .oct file and corrupted files fail
 *    cleanly: the context keeps its octree and nothing leaks;
 *  - vpRenderRawVolume, with and without an octree, bit-identical to
 *    vpClassifyVolume + vpRenderClassifiedVolume for views on all three
 *    principal axes (several shaders, strided raw data) and for brainsmall;
 *  - every error code of the seven functions, and the octree timer.
 *
 * VolPack's files are in the test data folder (VP_TEST_DATA, made by
 * "make check"); a missing file is a failure.
 */
#define _GNU_SOURCE
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "volpack.h"
#include "vp_internal.h"
#include "testutil.h"

/* ---------------------------------------------------------------------
 * Helpers: allocation counting, an in-memory file.
 * ------------------------------------------------------------------- */

static long live_blocks;        /* library blocks not yet freed */
static int largest_block;

static void log_alloc(void *ptr, int size, char *use, int line, char *file,
                      void *client)
{
    (void)ptr; (void)use; (void)line; (void)file; (void)client;
    live_blocks++;
    if (size > largest_block)
        largest_block = size;
}

static void log_free(void *ptr, void *client)
{
    (void)ptr; (void)client;
    live_blocks--;
}

#define MEM_FD 4243
static struct {
    unsigned char *buf;
    size_t len, cap, pos;
    size_t chunk;               /* largest transfer per call, 0: any */
    size_t write_limit;         /* writes fail past this, 0: never */
} mem;

static void mem_reset(void)
{
    free(mem.buf);
    memset(&mem, 0, sizeof mem);
}

static void mem_set(const unsigned char *data, size_t len)
{
    mem_reset();
    mem.buf = malloc(len ? len : 1);
    assert_non_null(mem.buf);
    memcpy(mem.buf, data, len);
    mem.len = mem.cap = len;
}

static int mem_read(int fd, void *buf, unsigned n)
{
    size_t k = n;
    if (fd != MEM_FD)
        return -1;
    if (mem.chunk != 0 && k > mem.chunk)
        k = mem.chunk;
    if (k > mem.len - mem.pos)
        k = mem.len - mem.pos;
    memcpy(buf, mem.buf + mem.pos, k);
    mem.pos += k;
    return (int)k;
}

static int mem_write(int fd, void *buf, unsigned n)
{
    size_t k = n;
    if (fd != MEM_FD)
        return -1;
    if (mem.chunk != 0 && k > mem.chunk)
        k = mem.chunk;
    if (mem.write_limit != 0) {
        if (mem.len >= mem.write_limit)
            return -1;
        if (k > mem.write_limit - mem.len)
            k = mem.write_limit - mem.len;
    }
    if (mem.len + k > mem.cap) {
        size_t cap = mem.cap ? 2 * mem.cap : 4096;
        while (cap < mem.len + k)
            cap *= 2;
        mem.buf = realloc(mem.buf, cap);
        assert_non_null(mem.buf);
        mem.cap = cap;
    }
    memcpy(mem.buf + mem.len, buf, k);
    mem.len += k;
    return (int)k;
}

static void use_mem_io(vpContext *vpc)
{
    assert_int_equal(vpSetCallback(vpc, VP_READ_FUNC, (void *)mem_read),
                     VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_WRITE_FUNC, (void *)mem_write),
                     VP_OK);
}

static void use_logging(vpContext *vpc)
{
    assert_int_equal(vpSetCallback(vpc, VP_LOG_ALLOC_FUNC,
                                   (void *)log_alloc), VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_LOG_FREE_FUNC, (void *)log_free),
                     VP_OK);
}

/* Stores the context's octree into a malloc'd buffer. */
static unsigned char *store_octree(vpContext *vpc, size_t *len)
{
    unsigned char *out;

    mem_reset();
    assert_int_equal(vpStoreMinMaxOctree(vpc, MEM_FD), VP_OK);
    out = malloc(mem.len ? mem.len : 1);
    assert_non_null(out);
    memcpy(out, mem.buf, mem.len);
    *len = mem.len;
    mem_reset();
    return out;
}

static vpResult load_octree(vpContext *vpc, const unsigned char *buf,
                            size_t len)
{
    vpResult r;
    mem_set(buf, len);
    r = vpLoadMinMaxOctree(vpc, MEM_FD);
    mem_reset();
    return r;
}

static unsigned char *read_file(const char *path, size_t *len)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf;
    long n;

    if (fp == NULL)
        return NULL;
    fseek(fp, 0, SEEK_END);
    n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    buf = malloc(n > 0 ? (size_t)n : 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, fp), (size_t)n);
    fclose(fp);
    *len = (size_t)n;
    return buf;
}

/* The malloc'd path of rel in the test data folder; the test fails when
 * the file is not there. */
static char *data_file(const char *rel)
{
    char *path = tu_data_path(rel);
    assert_non_null(path);
    if (!tu_file_exists(path))
        fail_msg("%s is missing (\"make check\" makes it with test/mkref)",
                 path);
    return path;
}

/* vpLoadRawVolume's voxel array is the application's to free. */
static void destroy_loaded(vpContext *vpc)
{
    void *voxels = NULL;
    assert_int_equal(vpGetp(vpc, VP_VOXEL_DATA, &voxels), VP_OK);
    vpDestroyContext(vpc);
    free(voxels);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* ---------------------------------------------------------------------
 * A synthetic scene: 4-byte voxels {normal, density, gradient} from a
 * scalar field, the classifier of test_render, a lookup shader.
 * ------------------------------------------------------------------- */

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
} voxel;

#define IMG 112

typedef struct {
    vpContext *vpc;
    int xl, yl, zl;
    size_t n;
    voxel *vox;
    unsigned char *scalars;
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[(VP_NORM_MAX + 1) * 3 * 2];
    float weights[256 * 2];
    unsigned char image[IMG * IMG * 3];
} scene;

static scene *make_scene(int xl, int yl, int zl, double minop)
{
    int dx[] = { 0, 40, 120, 255 };
    float dy[] = { 0.0f, 0.0f, 0.8f, 1.0f };
    int gx[] = { 0, 3, 40, VP_GRAD_MAX };
    float gy[] = { 0.2f, 0.5f, 1.0f, 1.0f };
    scene *s = calloc(1, sizeof *s);
    vpContext *vpc;

    assert_non_null(s);
    s->xl = xl;
    s->yl = yl;
    s->zl = zl;
    s->n = (size_t)xl * yl * zl;
    s->vox = calloc(s->n, sizeof(voxel));
    s->scalars = malloc(s->n);
    assert_non_null(s->vox);
    assert_non_null(s->scalars);
    for (int z = 0; z < zl; z++)
        for (int y = 0; y < yl; y++)
            for (int x = 0; x < xl; x++) {
                double fx = (x - xl * 0.45) / (xl * 0.3);
                double fy = (y - yl * 0.55) / (yl * 0.3);
                double fz = (z - zl * 0.5) / (zl * 0.35);
                double r = sqrt(fx * fx + fy * fy + fz * fz);
                double v = 255.0 * exp(-r * r * 1.5) +
                           40.0 * sin(x * 0.9) * cos(y * 0.7 + z * 0.3);
                s->scalars[((size_t)z * yl + y) * xl + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    s->vpc = vpc = vpCreateContext();
    assert_non_null(vpc);
    assert_int_equal(vpSetVolumeSize(vpc, xl, yl, zl), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, (int)(s->n * sizeof(voxel)),
                                    sizeof(voxel), sizeof(voxel) * xl,
                                    sizeof(voxel) * xl * yl), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, s->scalars, (int)s->n, 1, 2, 0),
                     VP_OK);
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(s->gramp, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, minop), VP_OK);
    use_mem_io(vpc);
    return s;
}

static void free_scene(scene *s)
{
    if (s == NULL)
        return;
    vpDestroyContext(s->vpc);
    free(s->vox);
    free(s->scalars);
    free(s);
}

/* mode 0: gray, 1 material; 1: RGB, 2 materials weighted by density;
 * 2: gray shade callback; 3: RGB, 1 material, depth cueing. */
static void gray_cb(void *v, float *i, void *client)
{
    const voxel *p = v;
    (void)client;
    *i = (float)(p->normal % 251) * (float)p->density / 255.0f;
}

static void set_shader(scene *s, int mode)
{
    vpContext *vpc = s->vpc;
    int ch = (mode == 1 || mode == 3) ? 3 : 1;
    int nm = mode == 1 ? 2 : 1;

    if (mode == 2) {
        assert_int_equal(vpSetCallback(vpc, VP_GRAY_SHADE_FUNC,
                                       (void *)gray_cb), VP_OK);
    } else {
        assert_int_equal(vpSetLookupShader(vpc, ch, nm, 0, s->shade,
                             (int)(sizeof(float) * ch * nm *
                                   (VP_NORM_MAX + 1)),
                             1, nm > 1 ? s->weights : NULL,
                             nm > 1 ? (int)(sizeof(float) * 256 * nm) : 0),
                         VP_OK);
        for (int w = 0; w < 256; w++) {
            s->weights[2 * w] = w / 255.0f;
            s->weights[2 * w + 1] = 1.0f - w / 255.0f;
        }
        if (nm > 1) {
            assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL1, VP_DIFFUSE,
                                           VP_BOTH_SIDES, 0.9, 0.2, 0.1),
                             VP_OK);
        }
    }
    assert_int_equal(vpEnable(vpc, VP_DEPTH_CUE, mode == 3), VP_OK);
    assert_int_equal(vpSetImage(vpc, s->image, IMG, IMG, IMG * ch,
                                ch == 3 ? VP_RGB : VP_LUMINANCE), VP_OK);
}

static void set_view(vpContext *vpc, double yaw, double pitch, int shade)
{
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, yaw), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, pitch), VP_OK);
    if (shade)
        assert_int_equal(vpShadeTable(vpc), VP_OK);
}

/* ---------------------------------------------------------------------
 * Reading an .oct file back (facts 3.3), native byte order.
 * ------------------------------------------------------------------- */

typedef struct {
    uint32_t h[14];
    int ncp;
    uint32_t psize[6], pmax[6], noff[6];
    const unsigned char *nodes;
    size_t bytes;
} oct_file;

static void oct_parse(const unsigned char *buf, size_t len, oct_file *of)
{
    assert_true(len >= 56);
    memcpy(of->h, buf, 56);
    assert_int_equal(of->h[0], VP_OCTFILE_MAGIC);
    of->ncp = (int)of->h[4];
    assert_true(of->ncp >= 1 && of->ncp <= 5);
    assert_true(len >= 56 + 12 * (size_t)of->ncp);
    memcpy(of->psize, buf + 56, 4 * (size_t)of->ncp);
    memcpy(of->pmax, buf + 56 + 4 * of->ncp, 4 * (size_t)of->ncp);
    memcpy(of->noff, buf + 56 + 8 * of->ncp, 4 * (size_t)of->ncp);
    of->nodes = buf + 56 + 12 * of->ncp;
    of->bytes = of->h[13];
    assert_int_equal(len, 56 + 12 * (size_t)of->ncp + of->bytes);
}

static unsigned of_val(const oct_file *of, size_t off, int p, int which)
{
    const unsigned char *q = of->nodes + off + of->noff[p] +
                             which * of->psize[p];
    if (of->psize[p] == 1)
        return q[0];
    {
        uint16_t v;
        memcpy(&v, q, 2);
        return v;
    }
}

static uint32_t of_child(const oct_file *of, size_t off, int level)
{
    uint32_t c;
    if (level == (int)of->h[5] - 1)
        return 0;
    memcpy(&c, of->nodes + off + of->h[12], 4);
    return c;
}

static size_t of_node_bytes(const oct_file *of, int level)
{
    return level == (int)of->h[5] - 1 ? of->h[9] : of->h[10];
}

/* ---------------------------------------------------------------------
 * Octree structure.
 * ------------------------------------------------------------------- */

typedef struct {
    const scene *s;
    const oct_file *of;
    int field[2];               /* voxel fields of the parameters */
    int thresh[2];
    size_t cursor;
    long nodes;
} walk_ctx;

static unsigned vox_field(const voxel *v, int f)
{
    return f == 0 ? v->normal : f == 1 ? v->density : v->gradient;
}

static void check_node(walk_ctx *w, size_t off, int level, int x0, int y0,
                       int z0, int size)
{
    const scene *s = w->s;
    const oct_file *of = w->of;
    int x1 = x0 + size < s->xl ? x0 + size : s->xl;
    int y1 = y0 + size < s->yl ? y0 + size : s->yl;
    int z1 = z0 + size < s->zl ? z0 + size : s->zl;
    int inside = x0 + size <= s->xl && y0 + size <= s->yl &&
                 z0 + size <= s->zl;
    int split = 0;
    uint32_t child;

    w->nodes++;
    for (int p = 0; p < of->ncp; p++) {
        unsigned lo = of_val(of, off, p, 0), hi = of_val(of, off, p, 1);
        unsigned amin = UINT32_MAX, amax = 0;
        for (int z = z0; z < z1; z++)
            for (int y = y0; y < y1; y++)
                for (int x = x0; x < x1; x++) {
                    unsigned v = vox_field(
                        &s->vox[((size_t)z * s->yl + y) * s->xl + x],
                        w->field[p]);
                    if (v < amin) amin = v;
                    if (v > amax) amax = v;
                }
        assert_true(lo <= hi);
        if (x0 >= s->xl || y0 >= s->yl || z0 >= s->zl) {
            /* outside the volume: min = max = 0 */
            assert_int_equal(lo, 0);
            assert_int_equal(hi, 0);
        } else {
            /* the node bounds every voxel below it ... */
            assert_true(lo <= amin);
            assert_true(hi >= amax);
            /* ... exactly when it lies inside the volume */
            if (inside) {
                assert_int_equal(lo, amin);
                assert_int_equal(hi, amax);
            }
        }
        if ((long long)hi - lo > w->thresh[p])
            split = 1;
    }
    child = of_child(of, off, level);
    if (level == (int)of->h[5] - 1)
        return;
    /* subdivided exactly when a range exceeds its threshold */
    assert_int_equal(child != 0, split);
    if (child == 0)
        return;
    /* child blocks are allocated depth-first */
    assert_int_equal(child, w->cursor);
    w->cursor += 8 * of_node_bytes(of, level + 1);
    for (int c = 0; c < 8; c++) {
        int h = size / 2;
        check_node(w, child + c * of_node_bytes(of, level + 1), level + 1,
                   x0 + (c & 1) * h, y0 + ((c >> 1) & 1) * h,
                   z0 + (c >> 2) * h, h);
    }
}

static void check_structure(scene *s, int base, int t0, int t1, int f0,
                            int f1)
{
    vpContext *vpc = s->vpc;
    unsigned char *buf;
    size_t len;
    oct_file of;
    walk_ctx w;
    int maxdim = s->xl, levels = 1, size = base;

    if (s->yl > maxdim) maxdim = s->yl;
    if (s->zl > maxdim) maxdim = s->zl;
    while (size < maxdim) {
        size *= 2;
        levels++;
    }
    assert_int_equal(vpSetClassifierTable(vpc, 0, f0, NULL, 0), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, f1, NULL, 0), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 0, t0), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, t1), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 999, base), VP_OK);
    buf = store_octree(vpc, &len);
    oct_parse(buf, len, &of);

    assert_int_equal(of.h[1], s->xl);
    assert_int_equal(of.h[2], s->yl);
    assert_int_equal(of.h[3], s->zl);
    assert_int_equal(of.ncp, 2);
    assert_int_equal(of.h[5], levels);
    assert_int_equal(of.h[6], size);
    assert_int_equal(of.h[7], base);
    {
        /* the node layout: min/max pairs, a status byte, padding to 2;
         * then padding to 4 and the child offset */
        int fs[3] = { 2, 1, 1 }, fm[3] = { VP_NORM_MAX, 255, VP_GRAD_MAX };
        int range = 2 * fs[f0] + 2 * fs[f1];
        int basebytes = (range + 2) & ~1;
        int child = (basebytes + 3) & ~3;
        assert_int_equal(of.psize[0], fs[f0]);
        assert_int_equal(of.psize[1], fs[f1]);
        assert_int_equal(of.pmax[0], fm[f0]);
        assert_int_equal(of.pmax[1], fm[f1]);
        assert_int_equal(of.noff[0], 0);
        assert_int_equal(of.noff[1], 2 * fs[f0]);
        assert_int_equal(of.h[8], range);
        assert_int_equal(of.h[9], basebytes);
        assert_int_equal(of.h[10], child + 4);
        assert_int_equal(of.h[11], range);
        assert_int_equal(of.h[12], child);
    }
    memset(&w, 0, sizeof w);
    w.s = s;
    w.of = &of;
    w.field[0] = f0;
    w.field[1] = f1;
    w.thresh[0] = t0;
    w.thresh[1] = t1;
    w.cursor = of_node_bytes(&of, 0);
    check_node(&w, 0, 0, 0, 0, 0, size);
    /* every byte belongs to a node */
    assert_int_equal(w.cursor, of.bytes);
    free(buf);
}

static void test_structure(void **state)
{
    static const int bases[] = { 1, 2, 4, 8, 32, 64 };
    scene *s = make_scene(37, 29, 23, 0.05);
    (void)state;

    for (size_t b = 0; b < sizeof bases / sizeof bases[0]; b++) {
        check_structure(s, bases[b], 4, 4, 1, 2);
        check_structure(s, bases[b], 0, 0, 1, 2);
    }
    check_structure(s, 4, 20, 2, 1, 2);
    check_structure(s, 2, 0, 0, 1, 2);
    check_structure(s, 2, 100000, 100000, 1, 2); /* only the root */
    /* a two-byte parameter (the normal field) */
    check_structure(s, 4, 500, 4, 0, 2);
    check_structure(s, 2, 0, 0, 0, 1);
    free_scene(s);
}

/* ---------------------------------------------------------------------
 * vpOctreeMask against a brute force.
 * ------------------------------------------------------------------- */

#define ST_EMPTY 0
#define ST_PART 1
#define ST_FULL 2

typedef struct {
    const scene *s;
    const oct_file *of;
    const float *tab[2];
    int maxv[2];
    float minop;
    int max_level;
    unsigned char *mask;
} mask_ctx;

static int node_status(const mask_ctx *m, size_t off, int level)
{
    const oct_file *of = m->of;
    int lo[2], hi[2];
    long vis = 0, all;

    for (int p = 0; p < 2; p++) {
        lo[p] = (int)of_val(of, off, p, 0);
        hi[p] = (int)of_val(of, off, p, 1);
        if (lo[p] > m->maxv[p]) lo[p] = m->maxv[p];
        if (hi[p] > m->maxv[p]) hi[p] = m->maxv[p];
    }
    all = (long)(hi[0] - lo[0] + 1) * (hi[1] - lo[1] + 1);
    for (int a = lo[0]; a <= hi[0]; a++)
        for (int b = lo[1]; b <= hi[1]; b++) {
            float o = 1.0f;
            o *= m->tab[0][a];
            o *= m->tab[1][b];
            vis += o > m->minop;
        }
    if (vis == 0)
        return ST_EMPTY;
    if (vis == all || of_child(of, off, level) == 0)
        return ST_FULL;
    return ST_PART;
}

static void fill(const mask_ctx *m, int x0, int y0, int z0, int size,
                 unsigned char v)
{
    for (int z = z0; z < z0 + size && z < m->s->zl; z++)
        for (int y = y0; y < y0 + size && y < m->s->yl; y++)
            for (int x = x0; x < x0 + size && x < m->s->xl; x++)
                m->mask[((size_t)z * m->s->yl + y) * m->s->xl + x] = v;
}

static void brute_mask(const mask_ctx *m, size_t off, int level, int x0,
                       int y0, int z0, int size)
{
    int st = node_status(m, off, level);

    if (st == ST_EMPTY) {
        fill(m, x0, y0, z0, size, 0);
    } else if (st == ST_FULL) {
        fill(m, x0, y0, z0, size, 255);
    } else if (level >= m->max_level) {
        fill(m, x0, y0, z0, size, 128);
    } else {
        size_t child = of_child(m->of, off, level);
        size_t cb = of_node_bytes(m->of, level + 1);
        int h = size / 2;
        for (int c = 0; c < 8; c++)
            brute_mask(m, child + c * cb, level + 1, x0 + (c & 1) * h,
                       y0 + ((c >> 1) & 1) * h, z0 + (c >> 2) * h, h);
    }
}

static void check_mask(scene *s, int base, int thresh, double minop)
{
    vpContext *vpc = s->vpc;
    unsigned char *buf, *got, *want;
    size_t len;
    oct_file of;
    mask_ctx m;
    int levels;

    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, minop), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 0, thresh), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, thresh), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, base), VP_OK);
    buf = store_octree(vpc, &len);
    oct_parse(buf, len, &of);
    levels = (int)of.h[5];
    got = malloc(s->n);
    want = malloc(s->n);
    assert_non_null(got);
    assert_non_null(want);
    memset(&m, 0, sizeof m);
    m.s = s;
    m.of = &of;
    m.tab[0] = s->dramp;
    m.tab[1] = s->gramp;
    m.maxv[0] = 255;
    m.maxv[1] = VP_GRAD_MAX;
    m.minop = (float)minop;
    m.mask = want;
    for (int ml = -1; ml <= levels + 1; ml++) {
        m.max_level = ml;
        brute_mask(&m, 0, 0, 0, 0, 0, (int)of.h[6]);
        memset(got, 0x5A, s->n);
        assert_int_equal(vpOctreeMask(vpc, got, (int)s->n, ml), VP_OK);
        assert_memory_equal(got, want, s->n);
    }
    /* full depth: no visible voxel where the octree says transparent,
     * and no 128 at all */
    assert_int_equal(vpOctreeMask(vpc, got, (int)s->n, levels), VP_OK);
    for (size_t i = 0; i < s->n; i++) {
        float o = 1.0f;
        o *= s->dramp[s->vox[i].density];
        o *= s->gramp[s->vox[i].gradient];
        assert_true(got[i] == 0 || got[i] == 255);
        if (o > (float)minop)
            assert_int_equal(got[i], 255);
    }
    free(got);
    free(want);
    free(buf);
}

static void test_mask(void **state)
{
    scene *s = make_scene(37, 29, 23, 0.05);
    (void)state;

    check_mask(s, 4, 4, 0.05);
    check_mask(s, 2, 0, 0.05);
    check_mask(s, 1, 8, 0.3);
    check_mask(s, 8, 0, 0.0);
    check_mask(s, 4, 4, 0.95);
    check_mask(s, 4, 4, 1.0);                   /* nothing visible */
    free_scene(s);
}

/* ---------------------------------------------------------------------
 * Files.
 * ------------------------------------------------------------------- */

static void test_round_trip(void **state)
{
    scene *s = make_scene(21, 17, 11, 0.05);
    vpContext *vpc = s->vpc;
    unsigned char *a, *b, *c;
    size_t la, lb, lc;
    int size;
    (void)state;

    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 0, 2), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, 2), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 2), VP_OK);
    a = store_octree(vpc, &la);
    assert_int_equal(vpGeti(vpc, VP_MMOCTREE_THRESHOLDS, (int[6]){ 0 }),
                     VP_OK);
    /* after a classification (a render would do one) the file still
     * holds no status */
    {
        unsigned char *mask = malloc(s->n);
        assert_int_equal(vpOctreeMask(vpc, mask, (int)s->n, 99), VP_OK);
        free(mask);
    }
    b = store_octree(vpc, &lb);
    assert_int_equal(la, lb);
    assert_memory_equal(a, b, la);
    /* load it back, in small pieces */
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    mem_set(a, la);
    mem.chunk = 7;
    assert_int_equal(vpLoadMinMaxOctree(vpc, MEM_FD), VP_OK);
    mem_reset();
    c = store_octree(vpc, &lc);
    assert_int_equal(la, lc);
    assert_memory_equal(a, c, la);
    /* a write that fails part way */
    mem_reset();
    mem.write_limit = la / 2;
    assert_int_equal(vpStoreMinMaxOctree(vpc, MEM_FD), VPERROR_IO);
    assert_int_equal(vpGetError(vpc), VPERROR_IO);
    mem_reset();
    /* through real files and libc read/write too */
    {
        char *path = tu_out_path("test_octree_tmp.oct");
        int fd = open(path, O_CREAT | O_TRUNC | O_WRONLY, 0644);
        vpContext *v2 = vpCreateContext();
        assert_true(fd >= 0);
        assert_int_equal(vpSetCallback(vpc, VP_WRITE_FUNC, NULL), VP_OK);
        assert_int_equal(vpStoreMinMaxOctree(vpc, fd), VP_OK);
        close(fd);
        use_mem_io(vpc);
        free(c);
        c = read_file(path, &lc);
        assert_non_null(c);
        assert_int_equal(lc, la);
        assert_memory_equal(a, c, la);
        unlink(path);
        free(path);
        vpDestroyContext(v2);
    }
    assert_int_equal(vpGeti(vpc, VP_MMOCTREE_SIZE, &size), VP_OK);
    free(a);
    free(b);
    free(c);
    free_scene(s);
}

/* Converts a native .oct file to the other byte order, in place. */
static void swap_node(const oct_file *of, unsigned char *nodes, size_t off,
                      int level)
{
    uint32_t child = of_child(of, off, level);
    for (int p = 0; p < of->ncp; p++)
        if (of->psize[p] == 2) {
            unsigned char *q = nodes + off + of->noff[p];
            unsigned char t = q[0]; q[0] = q[1]; q[1] = t;
            t = q[2]; q[2] = q[3]; q[3] = t;
        }
    if (level < (int)of->h[5] - 1) {
        unsigned char *q = nodes + off + of->h[12];
        unsigned char t = q[0]; q[0] = q[3]; q[3] = t;
        t = q[1]; q[1] = q[2]; q[2] = t;
    }
    if (child != 0)
        for (int c = 0; c < 8; c++)
            swap_node(of, nodes, child + c * of_node_bytes(of, level + 1),
                      level + 1);
}

static unsigned char *byteswap_oct(const unsigned char *buf, size_t len)
{
    unsigned char *out = malloc(len);
    oct_file of;
    size_t words;

    assert_non_null(out);
    memcpy(out, buf, len);
    oct_parse(buf, len, &of);
    /* nodes first: the walk reads the native child offsets */
    swap_node(&of, out + 56 + 12 * of.ncp, 0, 0);
    words = 14 + 3 * (size_t)of.ncp;
    for (size_t i = 0; i < words; i++) {
        unsigned char *q = out + 4 * i, t;
        t = q[0]; q[0] = q[3]; q[3] = t;
        t = q[1]; q[1] = q[2]; q[2] = t;
    }
    return out;
}

static void test_byteswapped(void **state)
{
    scene *s = make_scene(21, 17, 11, 0.05);
    vpContext *vpc = s->vpc;
    unsigned char *a, *sw, *b;
    size_t la, lb;
    (void)state;

    /* with a two-byte parameter, so node values get swapped too */
    for (int f0 = 0; f0 <= 1; f0++) {
        assert_int_equal(vpSetClassifierTable(vpc, 0, f0, NULL, 0), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 2, NULL, 0), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 2), VP_OK);
        a = store_octree(vpc, &la);
        sw = byteswap_oct(a, la);
        assert_memory_not_equal(a, sw, 8);
        assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
        assert_int_equal(load_octree(vpc, sw, la), VP_OK);
        b = store_octree(vpc, &lb);
        assert_int_equal(la, lb);
        assert_memory_equal(a, b, la);
        free(a);
        free(b);
        free(sw);
    }
    free_scene(s);
}

/* A context whose octree is known: after a failed load it must still be
 * exactly this one. */
static void check_unchanged(vpContext *vpc, const unsigned char *ref,
                            size_t rlen, long live)
{
    size_t len;
    unsigned char *now = store_octree(vpc, &len);
    assert_int_equal(len, rlen);
    assert_memory_equal(now, ref, rlen);
    free(now);
    assert_int_equal(live_blocks, live);
}

static void test_truncated_and_corrupt(void **state)
{
    scene *s = make_scene(9, 7, 5, 0.05);
    vpContext *vpc = s->vpc;
    unsigned char *file, *ref, *bad;
    size_t flen, rlen;
    oct_file of;
    long live;
    int ok = 0, failed = 0;
    (void)state;

    use_logging(vpc);
    /* the file to break, and a different octree already installed */
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 0, 0), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, 0), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 1), VP_OK);
    file = store_octree(vpc, &flen);
    oct_parse(file, flen, &of);
    assert_true(of.h[5] >= 3);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
    ref = store_octree(vpc, &rlen);
    assert_true(rlen != flen);
    live = live_blocks;

    /* every truncation */
    for (size_t n = 0; n < flen; n++) {
        vpResult r = load_octree(vpc, file, n);
        assert_int_equal(r, VPERROR_IO);
        assert_int_equal(vpGetError(vpc), VPERROR_IO);
        check_unchanged(vpc, ref, rlen, live);
    }
    /* ... also with no octree before */
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    live = live_blocks;
    for (size_t n = 0; n < flen; n += 5) {
        assert_int_equal(load_octree(vpc, file, n), VPERROR_IO);
        assert_int_equal(live_blocks, live);
        mem_reset();
        assert_int_equal(vpStoreMinMaxOctree(vpc, MEM_FD), VPERROR_BAD_SIZE);
    }
    (void)vpGetError(vpc);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
    live = live_blocks;

    /* every byte flipped: a clean failure or a usable octree */
    bad = malloc(flen);
    assert_non_null(bad);
    for (size_t i = 0; i < flen; i++)
        for (int f = 0; f < 2; f++) {
            vpResult r;
            memcpy(bad, file, flen);
            bad[i] ^= f ? 0xFF : 0x01;
            r = load_octree(vpc, bad, flen);
            (void)vpGetError(vpc);
            if (r == VP_OK) {
                unsigned char *mask = malloc(s->n);
                ok++;
                /* usable: a mask does not crash */
                assert_int_equal(vpOctreeMask(vpc, mask, (int)s->n, 99),
                                 VP_OK);
                free(mask);
                assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
                assert_int_equal(live_blocks, live);
            } else {
                failed++;
                assert_true(r == VPERROR_BAD_FILE || r == VPERROR_IO ||
                            r == VPERROR_BAD_VOLUME ||
                            r == VPERROR_BAD_VOXEL);
                check_unchanged(vpc, ref, rlen, live);
            }
        }
    print_message("byte flips: %d loaded, %d refused\n", ok, failed);
    assert_true(failed > 0);

    /* targeted corruptions */
    {
        size_t hb = 56 + 12 * (size_t)of.ncp;
        uint32_t root_child, v;
        struct { size_t off; uint32_t value; vpResult want; } cases[] = {
            { 0, 0x12345678u, VPERROR_BAD_FILE },       /* magic */
            { 4, 10, VPERROR_BAD_VOLUME },              /* xlen */
            { 16, 1, VPERROR_BAD_VOLUME },              /* ncp */
            { 20, 0, VPERROR_BAD_FILE },                /* levels */
            { 20, 16, VPERROR_BAD_FILE },
            { 24, 4096, VPERROR_BAD_FILE },             /* root size */
            { 28, 3, VPERROR_BAD_FILE },                /* base size */
            { 32, 1000, VPERROR_BAD_FILE },             /* range bytes */
            { 44, 0, VPERROR_BAD_FILE },                /* status in min */
            { 48, 2, VPERROR_BAD_FILE },                /* child in min */
            { 52, 0, VPERROR_BAD_FILE },                /* no nodes */
            { 52, 0xFFFFFFF0u, VPERROR_IO },            /* huge, short */
            { 56, 2, VPERROR_BAD_VOXEL },               /* param size */
            { 60, 4, VPERROR_BAD_VOXEL },
            { 64, 254, VPERROR_BAD_VOXEL },             /* param max */
            { 72, 3, VPERROR_BAD_FILE },                /* node offset */
        };
        for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
            memcpy(bad, file, flen);
            memcpy(bad + cases[c].off, &cases[c].value, 4);
            largest_block = 0;
            assert_int_equal(load_octree(vpc, bad, flen), cases[c].want);
            assert_int_equal(vpGetError(vpc), cases[c].want);
            /* a header cannot make it allocate what the file lacks */
            assert_true(largest_block <= (int)(64 << 20));
            {
                size_t len;
                unsigned char *now = store_octree(vpc, &len);
                free(now);
            }
            assert_int_equal(live_blocks, live);
        }
        /* the root's child pointing back at the root (a cycle), inside
         * the root block, past the end; min > max */
        memcpy(&root_child, file + hb + of.h[12], 4);
        assert_true(root_child != 0);
        {
            uint32_t bads[] = { 0, 4, (uint32_t)of.bytes,
                                (uint32_t)of.bytes - 8, 0xFFFFFFFFu };
            for (size_t k = 0; k < sizeof bads / sizeof bads[0]; k++) {
                memcpy(bad, file, flen);
                v = bads[k];
                if (v == 0)
                    continue;           /* 0 is "no children": legal */
                memcpy(bad + hb + of.h[12], &v, 4);
                assert_int_equal(load_octree(vpc, bad, flen),
                                 VPERROR_BAD_FILE);
                assert_int_equal(live_blocks, live);
            }
        }
        /* a grandchild block pointing at its grandparent's block */
        {
            uint32_t c1;
            memcpy(bad, file, flen);
            memcpy(&c1, file + hb + root_child + of.h[12], 4);
            if (c1 != 0) {
                memcpy(bad + hb + root_child + of.h[12], &root_child, 4);
                assert_int_equal(load_octree(vpc, bad, flen),
                                 VPERROR_BAD_FILE);
            }
        }
        memcpy(bad, file, flen);
        bad[hb + of.noff[0]] = 200;
        bad[hb + of.noff[0] + 1] = 100;
        assert_int_equal(load_octree(vpc, bad, flen), VPERROR_BAD_FILE);
        (void)vpGetError(vpc);
        assert_int_equal(live_blocks, live);
    }
    free(bad);
    free(file);
    free(ref);
    free_scene(s);
}

static void test_brainsmall_file(void **state)
{
    char *rv = data_file("volpack-files/brainsmall.rv");
    char *oct = data_file("volpack-files/brainsmall.oct");
    unsigned char *vp, *ours, *sw;
    size_t lvp, lours;
    vpContext *vpc;
    int fd, size;
    (void)state;

    vp = read_file(oct, &lvp);
    assert_non_null(vp);
    vpc = vpCreateContext();
    fd = open(rv, O_RDONLY);
    assert_true(fd >= 0);
    assert_int_equal(vpLoadRawVolume(vpc, fd), VP_OK);
    close(fd);
    use_mem_io(vpc);
    /* makeoctree's calls */
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, NULL, 0), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, NULL, 0), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 0, 4), VP_OK);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, 4), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
    ours = store_octree(vpc, &lours);
    assert_int_equal(lours, 136748);
    assert_int_equal(lours, lvp);
    assert_memory_equal(ours, vp, lvp);
    free(ours);
    assert_int_equal(vpGeti(vpc, VP_MMOCTREE_SIZE, &size), VP_OK);
    if (size != 0)
        assert_int_equal(size, 136740);         /* VolPack's x86-64 value */

    /* VolPack's file loads and stores back unchanged, from both orders */
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    assert_int_equal(load_octree(vpc, vp, lvp), VP_OK);
    ours = store_octree(vpc, &lours);
    assert_int_equal(lours, lvp);
    assert_memory_equal(ours, vp, lvp);
    free(ours);
    sw = byteswap_oct(vp, lvp);
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
    assert_int_equal(load_octree(vpc, sw, lvp), VP_OK);
    ours = store_octree(vpc, &lours);
    assert_memory_equal(ours, vp, lvp);
    free(ours);
    free(sw);

    /* the node counts of facts 3.3: 1, 8, 64, 384, 3000, 15864 */
    {
        oct_file of;
        long count[6] = { 0 };
        size_t stack[64][2];
        int sp = 0;
        oct_parse(vp, lvp, &of);
        stack[sp][0] = 0;
        stack[sp++][1] = 0;
        while (sp > 0) {
            size_t off = stack[--sp][0];
            int level = (int)stack[sp][1];
            uint32_t c = of_child(&of, off, level);
            count[level]++;
            if (c != 0)
                for (int k = 0; k < 8; k++) {
                    stack[sp][0] = c + k * of_node_bytes(&of, level + 1);
                    stack[sp++][1] = (size_t)level + 1;
                }
        }
        assert_int_equal(count[0], 1);
        assert_int_equal(count[1], 8);
        assert_int_equal(count[2], 64);
        assert_int_equal(count[3], 384);
        assert_int_equal(count[4], 3000);
        assert_int_equal(count[5], 15864);
    }
    /* a volume of another size refuses it */
    {
        vpContext *v2 = vpCreateContext();
        scene *s = make_scene(21, 17, 11, 0.05);
        use_mem_io(v2);
        assert_int_equal(load_octree(s->vpc, vp, lvp), VPERROR_BAD_VOLUME);
        free_scene(s);
        vpDestroyContext(v2);
    }
    free(vp);
    free(rv);
    free(oct);
    destroy_loaded(vpc);
}

/* ---------------------------------------------------------------------
 * vpRenderRawVolume against the classified render.
 * ------------------------------------------------------------------- */

static const double views[][2] = {
    { 0, 0 }, { 90, 0 }, { 0, 90 }, { 30, -15 }, { 130, -15 },
    { 200, 40 }, { 45, 35.26 }, { 300, -70 }, { 260, 10 }, { 180, 180 },
};
#define NVIEWS (sizeof views / sizeof views[0])

static size_t image_bytes(int mode)
{
    return (size_t)IMG * IMG * ((mode == 1 || mode == 3) ? 3 : 1);
}

/* Renders every view classified (classifying first) and raw (no octree,
 * then the given octrees); every image must be the same.  Returns the
 * bit mask of principal axes seen. */
static int compare_views(scene *s, int mode, int check_cv)
{
    vpContext *vpc = s->vpc;
    size_t nb = image_bytes(mode);
    unsigned char *want = malloc(nb);
    int axes = 0;
    static const int bases[] = { 0, 1, 2, 4, 16 };

    assert_non_null(want);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    for (size_t v = 0; v < NVIEWS; v++) {
        int axis, zsize0, zsize1;
        set_view(vpc, views[v][0], views[v][1], mode != 2);
        memset(s->image, 0xA5, sizeof s->image);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        memcpy(want, s->image, nb);
        assert_int_equal(vpGeti(vpc, VP_VIEW_AXIS, &axis), VP_OK);
        axes |= 1 << axis;
        assert_int_equal(vpGeti(vpc, VP_VIEW_Z_SIZE, &zsize0), VP_OK);
        for (size_t b = 0; b < sizeof bases / sizeof bases[0]; b++) {
            if (bases[b] == 0) {
                assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);
            } else {
                int np;
                assert_int_equal(vpGeti(vpc, VP_CLASSIFY_FIELD_COUNT, &np),
                                 VP_OK);
                for (int p = 0; p < np; p++)
                    assert_int_equal(vpMinMaxOctreeThreshold(vpc, p, 3),
                                     VP_OK);
                assert_int_equal(vpCreateMinMaxOctree(vpc, 0, bases[b]),
                                 VP_OK);
            }
            memset(s->image, 0x5A, sizeof s->image);
            assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
            if (memcmp(s->image, want, nb) != 0)
                fail_msg("view (%g, %g) axis %d shader %d octree base %d: "
                         "raw render differs in %zu bytes", views[v][0],
                         views[v][1], axis, mode, bases[b],
                         tu_count_diff(s->image, want, nb));
        }
        if (check_cv) {
            /* the program's classified volume is untouched */
            assert_int_equal(vpGeti(vpc, VP_VIEW_Z_SIZE, &zsize1), VP_OK);
            assert_int_equal(zsize0, zsize1);
            memset(s->image, 0xA5, sizeof s->image);
            assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
            assert_memory_equal(s->image, want, nb);
        }
    }
    free(want);
    return axes;
}

static void test_raw_render(void **state)
{
    (void)state;
    for (int mode = 0; mode < 4; mode++) {
        scene *s = make_scene(37, 29, 23, 0.05);
        set_shader(s, mode);
        assert_int_equal(vpSetd(s->vpc, VP_MAX_RAY_OPACITY,
                                mode == 0 ? 0.95 : 1.0), VP_OK);
        assert_int_equal(compare_views(s, mode, 1), 7);
        free_scene(s);
    }
    /* other thresholds, and a large volume dimension in one axis */
    {
        scene *s = make_scene(70, 9, 33, 0.3);
        set_shader(s, 0);
        assert_int_equal(compare_views(s, 0, 0), 7);
        assert_int_equal(vpSetd(s->vpc, VP_MIN_VOXEL_OPACITY, 0.0), VP_OK);
        compare_views(s, 0, 0);
        free_scene(s);
    }
    /* scanlines longer than 255 voxels (runs split as 255, 0, rest),
     * also entirely transparent */
    {
        scene *s = make_scene(300, 6, 5, 0.05);
        set_shader(s, 0);
        compare_views(s, 0, 0);
        assert_int_equal(vpSetd(s->vpc, VP_MIN_VOXEL_OPACITY, 1.0), VP_OK);
        compare_views(s, 0, 0);
        free_scene(s);
    }
}

/* One parameter, a two-byte parameter, classifier tables above 1. */
static void test_raw_render_classifiers(void **state)
{
    scene *s = make_scene(31, 26, 19, 0.05);
    vpContext *vpc = s->vpc;
    static float ntab[VP_NORM_MAX + 1];
    float big[256];
    (void)state;

    set_shader(s, 0);
    /* one parameter: density */
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(compare_views(s, 0, 0), 7);
    /* three shading fields: 6-byte records from 4-byte voxels (the
     * padding byte past the voxel is zero) */
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 3, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(compare_views(s, 0, 0), 7);
    /* two parameters, the first the two-byte normal field */
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2), VP_OK);
    for (int n = 0; n <= VP_NORM_MAX; n++)
        ntab[n] = (n % 7) ? 1.0f : 0.3f;
    assert_int_equal(vpSetClassifierTable(vpc, 0, 0, ntab, sizeof ntab),
                     VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(compare_views(s, 0, 0), 7);
    /* opacities above 1 are clamped like classification does (VolPack's
     * raw renderer indexes past its table there: bug, not copied) */
    for (int i = 0; i < 256; i++)
        big[i] = i < 60 ? 0.0f : i / 40.0f;
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, big, sizeof big),
                     VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(compare_views(s, 0, 0), 7);
    /* an octree built for other classifier fields is not used (same
     * image), rather than trusted */
    assert_int_equal(vpSetClassifierTable(vpc, 0, 0, NULL, 0), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 2), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    {
        unsigned char want[IMG * IMG];
        assert_int_equal(vpClassifyVolume(vpc), VP_OK);
        set_view(vpc, 30, 20, 1);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        memcpy(want, s->image, sizeof want);
        memset(s->image, 0, sizeof s->image);
        assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
        assert_memory_equal(s->image, want, sizeof want);
        {
            unsigned char *m = malloc(s->n);
            assert_int_equal(vpOctreeMask(vpc, m, (int)s->n, 9),
                             VPERROR_BAD_CLASSIFIER);
            free(m);
        }
        (void)vpGetError(vpc);
    }
    free_scene(s);
}

/* Raw voxels in another memory order: the renderer reads the strides. */
static void test_raw_render_strides(void **state)
{
    scene *s = make_scene(23, 19, 15, 0.05);
    vpContext *vpc = s->vpc;
    voxel *t = malloc(s->n * sizeof(voxel));
    unsigned char *want = malloc(NVIEWS * IMG * IMG);
    int xl = s->xl, yl = s->yl, zl = s->zl;
    (void)state;

    assert_non_null(t);
    assert_non_null(want);
    set_shader(s, 0);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    for (size_t v = 0; v < NVIEWS; v++) {
        set_view(vpc, views[v][0], views[v][1], 1);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        memcpy(want + v * IMG * IMG, s->image, IMG * IMG);
    }
    /* z fastest, then x, then y */
    for (int z = 0; z < zl; z++)
        for (int y = 0; y < yl; y++)
            for (int x = 0; x < xl; x++)
                t[((size_t)y * xl + x) * zl + z] =
                    s->vox[((size_t)z * yl + y) * xl + x];
    assert_int_equal(vpSetRawVoxels(vpc, t, (int)(s->n * sizeof(voxel)),
                                    (int)sizeof(voxel) * zl,
                                    (int)sizeof(voxel) * zl * xl,
                                    (int)sizeof(voxel)), VP_OK);
    for (int oct = 0; oct < 2; oct++) {
        if (oct)
            assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 2), VP_OK);
        for (size_t v = 0; v < NVIEWS; v++) {
            set_view(vpc, views[v][0], views[v][1], 1);
            assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
            assert_memory_equal(s->image, want + v * IMG * IMG, IMG * IMG);
        }
    }
    free(t);
    free(want);
    free_scene(s);
}

/* brainsmall: the reference pipeline (testutil) and rendervolume's. */
static void test_raw_render_brainsmall(void **state)
{
    tu_brain *b = NULL;
    unsigned char want[TU_IMAGE_SIZE * TU_IMAGE_SIZE];
    static const double yaws[] = { 0, 30, 45, 60, 90, 130, 200, 300 };
    int axes = 0;
    (void)state;

    TU_BRAIN_OR_FAIL(1.0, &b);
    for (int oct = 0; oct < 2; oct++) {
        if (oct) {
            assert_int_equal(vpMinMaxOctreeThreshold(b->vpc, 0, 4), VP_OK);
            assert_int_equal(vpMinMaxOctreeThreshold(b->vpc, 1, 4), VP_OK);
            assert_int_equal(vpCreateMinMaxOctree(b->vpc, 0, 4), VP_OK);
        }
        for (size_t y = 0; y < sizeof yaws / sizeof yaws[0] + 1; y++) {
            int axis;
            if (y < sizeof yaws / sizeof yaws[0]) {
                assert_int_equal(tu_brain_set_model(b, yaws[y]), VP_OK);
            } else {
                set_view(b->vpc, 10, 80, 1);    /* a Y-axis view */
            }
            assert_int_equal(tu_brain_render(b), VP_OK);
            memcpy(want, b->image, sizeof want);
            memset(b->image, 0x5A, sizeof b->image);
            assert_int_equal(vpRenderRawVolume(b->vpc), VP_OK);
            assert_int_equal(vpGeti(b->vpc, VP_VIEW_AXIS, &axis), VP_OK);
            axes |= 1 << axis;
            if (memcmp(b->image, want, sizeof want) != 0)
                fail_msg("brainsmall view %zu (octree %d): %zu pixels "
                         "differ", y, oct,
                         tu_count_diff(b->image, want, sizeof want));
        }
    }
    assert_int_equal(axes, 7);
    tu_brain_free(b);
}

/* rendervolume's set-up: brainsmall.rv, VolPack's brainsmall.oct. */
typedef struct {
    vpContext *vpc;
    float dramp[256], gramp[VP_GRAD_MAX + 1], shade[VP_NORM_MAX + 1];
    unsigned char image[256 * 256];
} rv_scene;

static rv_scene *rendervolume_scene(const char *rv)
{
    static int dx[] = { 0, 24, 255 }, gx[] = { 0, 5, 20, 221 };
    static float dy[] = { 0.0f, 1.0f, 1.0f }, gy[] = { 0, 0, 1, 1 };
    rv_scene *s = calloc(1, sizeof *s);
    vpContext *vpc;
    int fd;

    assert_non_null(s);
    s->vpc = vpc = vpCreateContext();
    fd = open(rv, O_RDONLY);
    assert_true(fd >= 0);
    assert_int_equal(vpLoadRawVolume(vpc, fd), VP_OK);
    close(fd);
    vpRamp(s->dramp, sizeof(float), 3, dx, dy);
    vpRamp(s->gramp, sizeof(float), 4, gx, gy);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof s->dramp), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof s->gramp), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->shade,
                                       sizeof s->shade, 0, NULL, 0), VP_OK);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, 0.18, 0.18,
                  0.18);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, 0.35, 0.35,
                  0.35);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, 0.39, 0.39,
                  0.39);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES, 10.0, 0.0,
                  0.0);
    vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0);
    vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0);
    vpEnable(vpc, VP_LIGHT0, 1);
    vpSetDepthCueing(vpc, 1.4, 1.5);
    vpEnable(vpc, VP_DEPTH_CUE, 1);
    vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
    vpRotate(vpc, VP_Y_AXIS, 130.0);
    vpRotate(vpc, VP_X_AXIS, -15.0);
    vpCurrentMatrix(vpc, VP_PROJECT);
    vpIdentityMatrix(vpc);
    vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5);
    vpCurrentMatrix(vpc, VP_MODEL);
    assert_int_equal(vpSetImage(vpc, s->image, 256, 256, 256, VP_LUMINANCE),
                     VP_OK);
    vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    return s;
}

static double median(double *v, int n)
{
    for (int i = 1; i < n; i++)
        for (int j = i; j > 0 && v[j] < v[j - 1]; j--) {
            double t = v[j]; v[j] = v[j - 1]; v[j - 1] = t;
        }
    return v[n / 2];
}

/* Median milliseconds of one call over n frames turning 5 degrees. */
static double time_frames(vpContext *vpc, vpResult (*render)(vpContext *),
                          int n)
{
    double t[64];
    assert_true(n <= 64);
    for (int i = 0; i < n; i++) {
        double t0 = now_ms();
        assert_int_equal(vpShadeTable(vpc), VP_OK);
        assert_int_equal(render(vpc), VP_OK);
        t[i] = now_ms() - t0;
        vpRotate(vpc, VP_Y_AXIS, 5.0);
    }
    return median(t, n);
}

static void test_rendervolume(void **state)
{
    char *rv = data_file("volpack-files/brainsmall.rv");
    char *oct = data_file("volpack-files/brainsmall.oct");
    char *pgm = data_file("volpack-images/rendervolume-classified.pgm");
    rv_scene *s;
    tu_image ref;
    unsigned char *octbuf, classified[256 * 256];
    size_t octlen;
    double t_raw, t_oct, t_cl;
    (void)state;

    assert_int_equal(tu_read_pgm(pgm, &ref), 0);
    assert_int_equal(ref.width, 256);
    octbuf = read_file(oct, &octlen);
    s = rendervolume_scene(rv);
    use_mem_io(s->vpc);

    assert_int_equal(vpClassifyVolume(s->vpc), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s->vpc), VP_OK);
    memcpy(classified, s->image, sizeof classified);
    /* raw without an octree, with VolPack's, with ours */
    for (int pass = 0; pass < 3; pass++) {
        if (pass == 1)
            assert_int_equal(load_octree(s->vpc, octbuf, octlen), VP_OK);
        if (pass == 2) {
            assert_int_equal(vpMinMaxOctreeThreshold(s->vpc, 0, 4), VP_OK);
            assert_int_equal(vpMinMaxOctreeThreshold(s->vpc, 1, 4), VP_OK);
            assert_int_equal(vpCreateMinMaxOctree(s->vpc, 0, 4), VP_OK);
        }
        memset(s->image, 0xA5, sizeof s->image);
        assert_int_equal(vpRenderRawVolume(s->vpc), VP_OK);
        assert_memory_equal(s->image, classified, sizeof classified);
    }
    /* VolPack gives this image on all three paths; ours is the classified
     * renderer's, whatever it differs by */
    print_message("vs VolPack's rendervolume image: %zu pixels differ, by "
                  "at most %d\n", tu_count_diff(s->image, ref.pix, 65536),
                  tu_max_abs_error(s->image, ref.pix, 65536));
    assert_true(tu_max_abs_error(s->image, ref.pix, 65536) <= 2);

    /* timings (rendervolume's 36-frame turn, median per frame) */
    t_oct = time_frames(s->vpc, vpRenderRawVolume, 36);
    assert_int_equal(vpDestroyMinMaxOctree(s->vpc), VP_OK);
    t_raw = time_frames(s->vpc, vpRenderRawVolume, 36);
    t_cl = time_frames(s->vpc, vpRenderClassifiedVolume, 36);
    print_message("brainsmall per frame (median of 36, with vpShadeTable): "
                  "raw %.2f ms, raw+octree %.2f ms, classified %.2f ms\n",
                  t_raw, t_oct, t_cl);

    tu_image_free(&ref);
    free(octbuf);
    destroy_loaded(s->vpc);
    free(s);
    free(rv);
    free(oct);
    free(pgm);
}

static void test_timer(void **state)
{
    scene *s = make_scene(37, 29, 23, 0.05);
    vpContext *vpc = s->vpc;
    int us = -1, render_us = -1;
    (void)state;

    set_shader(s, 0);
    set_view(vpc, 30, 20, 1);
    assert_int_equal(vpClearTimer(vpc, VPTIMER_CLSFY_OCTREE), VP_OK);
    assert_int_equal(vpClearTimer(vpc, VPTIMER_RENDER), VP_OK);
    assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
    assert_int_equal(vpGetTimer(vpc, VPTIMER_CLSFY_OCTREE, &us), VP_OK);
    assert_int_equal(us, 0);                    /* no octree: no time */
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 1), VP_OK);
    for (int i = 0; i < 50; i++)
        assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
    assert_int_equal(vpGetTimer(vpc, VPTIMER_CLSFY_OCTREE, &us), VP_OK);
    assert_int_equal(vpGetTimer(vpc, VPTIMER_RENDER, &render_us), VP_OK);
    assert_true(us > 0);
    assert_true(render_us >= us);
    free_scene(s);
}

/* ---------------------------------------------------------------------
 * Errors.
 * ------------------------------------------------------------------- */

#define EXPECT(call, code)                                                 \
    do {                                                                   \
        assert_int_equal((call), (code));                                  \
        assert_int_equal(vpGetError(vpc), (code));                         \
    } while (0)

static void test_errors_octree(void **state)
{
    scene *s = make_scene(13, 11, 9, 0.05);
    vpContext *vpc = s->vpc;
    unsigned char *mask = malloc(s->n);
    unsigned char *file;
    size_t flen;
    (void)state;

    assert_non_null(mask);
    /* NULL contexts */
    assert_int_equal(vpCreateMinMaxOctree(NULL, 0, 4), VPERROR_BAD_VALUE);
    assert_int_equal(vpDestroyMinMaxOctree(NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpMinMaxOctreeThreshold(NULL, 0, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpOctreeMask(NULL, mask, 1, 0), VPERROR_BAD_VALUE);
    assert_int_equal(vpStoreMinMaxOctree(NULL, MEM_FD), VPERROR_BAD_VALUE);
    assert_int_equal(vpLoadMinMaxOctree(NULL, MEM_FD), VPERROR_BAD_VALUE);
    assert_int_equal(vpRenderRawVolume(NULL), VPERROR_BAD_VALUE);

    /* vpMinMaxOctreeThreshold */
    EXPECT(vpMinMaxOctreeThreshold(vpc, -1, 4), VPERROR_BAD_VALUE);
    EXPECT(vpMinMaxOctreeThreshold(vpc, 2, 4), VPERROR_BAD_VALUE);
    EXPECT(vpMinMaxOctreeThreshold(vpc, 1, -3), VPERROR_BAD_VALUE);
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, 7), VP_OK);
    {
        int th[6];
        assert_int_equal(vpGeti(vpc, VP_MMOCTREE_THRESHOLDS, th), VP_OK);
        assert_int_equal(th[1], 7);
    }
    assert_int_equal(vpMinMaxOctreeThreshold(vpc, 1, 4), VP_OK);

    /* no octree */
    EXPECT(vpOctreeMask(vpc, mask, (int)s->n, 9), VPERROR_BAD_SIZE);
    mem_reset();
    EXPECT(vpStoreMinMaxOctree(vpc, MEM_FD), VPERROR_BAD_SIZE);
    assert_int_equal(vpDestroyMinMaxOctree(vpc), VP_OK);

    /* vpCreateMinMaxOctree */
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 0), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 3), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 1024), VPERROR_BAD_VALUE);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, -4), VPERROR_BAD_VALUE);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 512), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 12345, 1), VP_OK);
    /* classifier fields out of order, repeated, out of range, 4 bytes */
    assert_int_equal(vpSetClassifierTable(vpc, 0, 2, NULL, 0), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 1, NULL, 0), VP_OK);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 4), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, NULL, 0), VP_OK);
    EXPECT(vpCreateMinMaxOctree(vpc, 0, 4), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, NULL, 0), VP_OK);
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
    {
        /* a context with a 4-byte classifier field */
        vpContext *v2 = vpCreateContext();
        uint32_t raw[4 * 4 * 4];
        memset(raw, 0, sizeof raw);
        assert_int_equal(vpSetVolumeSize(v2, 4, 4, 4), VP_OK);
        assert_int_equal(vpSetVoxelSize(v2, 4, 1, 1, 1), VP_OK);
        assert_int_equal(vpSetVoxelField(v2, 0, 4, 0, 1000), VP_OK);
        assert_int_equal(vpSetRawVoxels(v2, raw, sizeof raw, 4, 16, 64),
                         VP_OK);
        assert_int_equal(vpSetClassifierTable(v2, 0, 0, NULL, 0), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(v2, 0, 2),
                         VPERROR_BAD_CLASSIFIER);
        assert_int_equal(vpGetError(v2), VPERROR_BAD_CLASSIFIER);
        /* no classifier parameters */
        assert_int_equal(vpSetVoxelSize(v2, 4, 1, 1, 0), VP_OK);
        assert_int_equal(vpSetVoxelField(v2, 0, 4, 0, 1000), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(v2, 0, 2), VPERROR_BAD_VOXEL);
        /* bad voxel fields, then no raw voxels */
        assert_int_equal(vpSetVoxelSize(v2, 4, 1, 1, 1), VP_OK);
        assert_int_equal(vpSetVoxelField(v2, 0, 4, 0, 1000), VP_OK);
        assert_int_equal(vpSetVoxelSize(v2, 2, 1, 1, 1), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(v2, 0, 2), VPERROR_BAD_VOXEL);
        assert_int_equal(vpSetVoxelSize(v2, 4, 1, 1, 1), VP_OK);
        assert_int_equal(vpSetRawVoxels(v2, NULL, 0, 4, 16, 64), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(v2, 0, 2), VPERROR_BAD_VOLUME);
        assert_int_equal(vpSetRawVoxels(v2, raw, 100, 4, 16, 64), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(v2, 0, 2), VPERROR_BAD_VOLUME);
        /* and loading needs the raw volume too */
        use_mem_io(v2);
        {
            size_t l;
            unsigned char *f = store_octree(vpc, &l);
            assert_int_equal(load_octree(v2, f, l), VPERROR_BAD_VOLUME);
            free(f);
        }
        vpDestroyContext(v2);
    }

    /* vpOctreeMask */
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    EXPECT(vpOctreeMask(vpc, mask, (int)s->n - 1, 9), VPERROR_BAD_SIZE);
    EXPECT(vpOctreeMask(vpc, mask, -1, 9), VPERROR_BAD_SIZE);
    EXPECT(vpOctreeMask(vpc, NULL, (int)s->n, 9), VPERROR_BAD_SIZE);
    /* the classifier is checked (VolPack's inverted check is a bug) */
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, NULL, 0), VP_OK);
    EXPECT(vpOctreeMask(vpc, mask, (int)s->n, 9), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp) - 4), VP_OK);
    EXPECT(vpOctreeMask(vpc, mask, (int)s->n, 9), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpOctreeMask(vpc, mask, (int)s->n, 9), VP_OK);
    {
        /* three parameters: an octree can be built, not classified */
        static float ntab[VP_NORM_MAX + 1];
        assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 3), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 0, ntab, sizeof ntab),
                         VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 1, s->dramp,
                                              sizeof s->dramp), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 2, 2, s->gramp,
                                              sizeof s->gramp), VP_OK);
        assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
        EXPECT(vpOctreeMask(vpc, mask, (int)s->n, 9),
               VPERROR_LIMIT_EXCEEDED);
        file = store_octree(vpc, &flen);
        assert_int_equal(load_octree(vpc, file, flen), VP_OK);
        free(file);
        assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                              sizeof s->dramp), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                              sizeof s->gramp), VP_OK);
    }

    /* vpLoadMinMaxOctree */
    assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 4), VP_OK);
    file = store_octree(vpc, &flen);
    EXPECT(load_octree(vpc, file, 0), VPERROR_IO);
    EXPECT(load_octree(vpc, file, 55), VPERROR_IO);
    EXPECT(load_octree(vpc, file, 60), VPERROR_IO);
    {
        unsigned char bad[16] = { 1, 2, 3, 4 };
        unsigned char *b2 = malloc(flen);
        memcpy(b2, file, flen);
        memcpy(b2, bad, 4);
        EXPECT(load_octree(vpc, b2, flen), VPERROR_BAD_FILE);
        free(b2);
    }
    /* a raw volume of another size, another parameter count, another
     * parameter size or maximum */
    {
        scene *t = make_scene(13, 11, 8, 0.05);
        vpContext *w = t->vpc;
        assert_int_equal(load_octree(w, file, flen), VPERROR_BAD_VOLUME);
        assert_int_equal(vpGetError(w), VPERROR_BAD_VOLUME);
        free_scene(t);
        t = make_scene(13, 11, 9, 0.05);
        w = t->vpc;
        assert_int_equal(vpSetVoxelSize(w, sizeof(voxel), 3, 2, 1), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(load_octree(w, file, flen), VPERROR_BAD_VOLUME);
        assert_int_equal(vpGetError(w), VPERROR_BAD_VOLUME);
        assert_int_equal(vpSetVoxelSize(w, sizeof(voxel), 3, 2, 2), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 2, 1, 3, 200), VP_OK);
        assert_int_equal(vpSetClassifierTable(w, 0, 1, NULL, 0), VP_OK);
        assert_int_equal(vpSetClassifierTable(w, 1, 2, NULL, 0), VP_OK);
        assert_int_equal(load_octree(w, file, flen), VPERROR_BAD_VOXEL);
        assert_int_equal(vpGetError(w), VPERROR_BAD_VOXEL);
        assert_int_equal(vpSetClassifierTable(w, 1, 0, NULL, 0), VP_OK);
        assert_int_equal(load_octree(w, file, flen), VPERROR_BAD_VOXEL);
        assert_int_equal(vpSetClassifierTable(w, 1, 2, NULL, 0), VP_OK);
        assert_int_equal(vpSetVoxelField(w, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(load_octree(w, file, flen), VP_OK);
        free_scene(t);
    }
    free(file);
    free(mask);
    free_scene(s);
}

static void test_errors_raw(void **state)
{
    scene *s = make_scene(13, 11, 9, 0.05);
    vpContext *vpc = s->vpc;
    vpMatrix4 persp;
    (void)state;

    set_shader(s, 0);
    set_view(vpc, 30, 20, 1);
    assert_int_equal(vpRenderRawVolume(vpc), VP_OK);

    /* chkRaw */
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, 12, 4, 4 * 13, 4 * 13 * 11),
                     VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, NULL, (int)(s->n * 4), 4, 4 * 13,
                                    4 * 13 * 11), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, (int)(s->n * 4), 4, 4 * 13,
                                    4 * 13 * 11), VP_OK);
    /* chkVF inside chkRaw */
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 1, VP_GRAD_MAX), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_VOXEL);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    /* chkCl */
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, NULL, 0), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp, 12), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 1, s->gramp,
                                          256 * sizeof(float)), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_CLASSIFIER);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof s->gramp), VP_OK);
    /* chkSh */
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, s->shade, 400, 0, NULL,
                                       0), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 1, s->shade,
                                       256 * sizeof(float), 0, NULL, 0),
                     VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_SHADER);   /* 1-byte field */
    set_shader(s, 0);
    /* chkImg */
    assert_int_equal(vpSetImage(vpc, NULL, IMG, IMG, IMG, VP_LUMINANCE),
                     VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpSetImage(vpc, s->image, IMG, IMG, 3 * IMG, VP_RGB),
                     VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_OPTION);
    set_shader(s, 0);
    /* more than two classifier parameters */
    {
        static float ntab[VP_NORM_MAX + 1];
        assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 3), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 0, ntab, sizeof ntab),
                         VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 1, s->dramp,
                                              sizeof s->dramp), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 2, 2, s->gramp,
                                              sizeof s->gramp), VP_OK);
        EXPECT(vpRenderRawVolume(vpc), VPERROR_LIMIT_EXCEEDED);
        assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                              sizeof s->dramp), VP_OK);
        assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                              sizeof s->gramp), VP_OK);
    }
    assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
    /* a non-affine view */
    vpIdentity4(persp);
    persp[3][2] = 0.5;
    assert_int_equal(vpCurrentMatrix(vpc, VP_PROJECT), VP_OK);
    assert_int_equal(vpSetMatrix(vpc, persp), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_BAD_OPTION);
    /* a singular one */
    vpIdentity4(persp);
    persp[0][0] = persp[1][1] = persp[0][1] = persp[1][0] = 0.0;
    assert_int_equal(vpSetMatrix(vpc, persp), VP_OK);
    EXPECT(vpRenderRawVolume(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5,
                              0.5), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpRenderRawVolume(vpc), VP_OK);
    assert_int_equal(vpGetError(vpc), VP_OK);
    free_scene(s);
}

/* The calls that VolPack makes destroy the octree. */
static void test_destroyed(void **state)
{
    scene *s = make_scene(13, 11, 9, 0.05);
    vpContext *vpc = s->vpc;
    int i;
    (void)state;

    for (i = 0; i < 4; i++) {
        assert_int_equal(vpCreateMinMaxOctree(vpc, 0, 2), VP_OK);
        switch (i) {
        case 0:
            assert_int_equal(vpSetVolumeSize(vpc, 13, 11, 9), VP_OK);
            break;
        case 1:
            assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 3, 2, 2),
                             VP_OK);
            break;
        case 2:
            assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX),
                             VP_OK);
            break;
        case 3:
            /* always, even with size 0 (unlike the classified volume) */
            assert_int_equal(vpSetRawVoxels(vpc, s->vox, 0, 4, 52, 572),
                             VP_OK);
            break;
        }
        mem_reset();
        EXPECT(vpStoreMinMaxOctree(vpc, MEM_FD), VPERROR_BAD_SIZE);
    }
    free_scene(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_mask),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_byteswapped),
        cmocka_unit_test(test_truncated_and_corrupt),
        cmocka_unit_test(test_brainsmall_file),
        cmocka_unit_test(test_raw_render),
        cmocka_unit_test(test_raw_render_classifiers),
        cmocka_unit_test(test_raw_render_strides),
        cmocka_unit_test(test_raw_render_brainsmall),
        cmocka_unit_test(test_rendervolume),
        cmocka_unit_test(test_timer),
        cmocka_unit_test(test_errors_octree),
        cmocka_unit_test(test_errors_raw),
        cmocka_unit_test(test_destroyed),
    };
    int r = cmocka_run_group_tests(tests, NULL, NULL);
    mem_reset();
    return r;
}
