/*
 * test_file.c: the file formats of src/file.c (.rv, .cv, .vpc).
 *
 *  - round trips of synthetic volumes and contexts, compared exactly;
 *  - VolPack's own brainsmall.rv and brainsmall.cv (made by test/mkref
 *    with the original library): their header counts and array sizes,
 *    and a store that is byte-identical to the file read;
 *  - byte-swapped files load to the same data;
 *  - every truncation of small files, and corrupted headers, fail with
 *    VPERROR_IO or VPERROR_BAD_FILE, leave the context byte for byte as it
 *    was, and free everything they allocated (counted through the
 *    allocation-logging callbacks; valgrind checks the rest).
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
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "volpack.h"
#include "vp_internal.h"
#include "testutil.h"

/* ---------------------------------------------------------------------
 * Helpers: random numbers, allocation counting, an in-memory file.
 * ------------------------------------------------------------------- */

static uint32_t rng_next(uint32_t *s)
{
    uint32_t x = *s;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    return *s = x;
}

/* Blocks the library allocated and has not freed (through the logging
 * callbacks, which every library allocation goes through). */
static long live_blocks;
/* The largest single allocation seen. */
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

/* One in-memory file shared by the read and write callbacks below; the
 * descriptor must be MEM_FD. */
#define MEM_FD 4242
static struct {
    unsigned char *buf;
    size_t len, cap, pos;
    size_t chunk;               /* largest transfer per call, 0: any */
    size_t write_limit;         /* writes fail past this, 0: never */
    long calls;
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
    mem.calls++;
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
    mem.calls++;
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
    assert_int_equal(vpSetCallback(vpc, VP_LOG_ALLOC_FUNC, (void *)log_alloc),
                     VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_LOG_FREE_FUNC, (void *)log_free),
                     VP_OK);
}

/* A context with memory I/O and allocation counting. */
static vpContext *new_context(void)
{
    vpContext *vpc = vpCreateContext();
    assert_non_null(vpc);
    use_mem_io(vpc);
    use_logging(vpc);
    return vpc;
}

/* Stores with fn into a fresh in-memory file; returns a malloc'd copy. */
static unsigned char *store_mem(vpContext *vpc,
                                vpResult (*fn)(vpContext *, int),
                                size_t *len)
{
    unsigned char *copy;
    mem_reset();
    assert_int_equal(fn(vpc, MEM_FD), VP_OK);
    *len = mem.len;
    copy = malloc(mem.len ? mem.len : 1);
    assert_non_null(copy);
    memcpy(copy, mem.buf, mem.len);
    return copy;
}

/* Loads data[0..len) with fn. */
static vpResult load_mem(vpContext *vpc, vpResult (*fn)(vpContext *, int),
                         const unsigned char *data, size_t len)
{
    mem_set(data, len);
    return fn(vpc, MEM_FD);
}

static uint32_t rd32(const unsigned char *p, size_t off)
{
    uint32_t v;
    memcpy(&v, p + off, sizeof v);
    return v;
}

static void wr32(unsigned char *p, size_t off, uint32_t v)
{
    memcpy(p + off, &v, sizeof v);
}

static uint32_t bswap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

static void swap_word_at(unsigned char *p, size_t off)
{
    wr32(p, off, bswap32(rd32(p, off)));
}

static void reverse_bytes(unsigned char *p, int n)
{
    for (int i = 0; i < n / 2; i++) {
        unsigned char t = p[i];
        p[i] = p[n - 1 - i];
        p[n - 1 - i] = t;
    }
}

/* ---------------------------------------------------------------------
 * Context snapshots: a failed load must leave every byte as it was (the
 * recorded error aside).
 * ------------------------------------------------------------------- */

typedef struct {
    unsigned char bytes[sizeof(vpContext)];
    long blocks;
} Snapshot;

static void snap(const vpContext *vpc, Snapshot *s)
{
    vpContext c;
    memcpy(&c, vpc, sizeof c);
    c.error_code = VP_OK;
    memcpy(s->bytes, &c, sizeof c);
    s->blocks = live_blocks;
}

static void assert_unchanged(const vpContext *vpc, const Snapshot *s)
{
    vpContext c;
    memcpy(&c, vpc, sizeof c);
    c.error_code = VP_OK;
    assert_memory_equal(&c, s->bytes, sizeof c);
    assert_int_equal(live_blocks, s->blocks);
}

/* Loads a bad file: the result must be IO or BAD_FILE (or want if set),
 * recorded, with the context unchanged and nothing leaked. */
static vpResult load_bad(vpContext *vpc, vpResult (*fn)(vpContext *, int),
                         const unsigned char *data, size_t len, vpResult want)
{
    Snapshot s;
    vpResult r;

    (void)vpGetError(vpc);
    snap(vpc, &s);
    r = load_mem(vpc, fn, data, len);
    if (want != VP_OK) {
        assert_int_equal(r, want);
    } else if (r != VPERROR_IO && r != VPERROR_BAD_FILE) {
        print_error("length %zu: result %u\n", len, r);
        fail();
    }
    assert_int_equal(vpGetError(vpc), r);
    assert_unchanged(vpc, &s);
    return r;
}

/* ---------------------------------------------------------------------
 * Synthetic volumes: 4-byte voxels {u16 a (max 1000); u8 b; u8 c (max
 * 200)}, 2 shading fields, classified on b and c with random tables.
 * ------------------------------------------------------------------- */

typedef struct {
    vpContext *vpc;
    int xlen, ylen, zlen;
    unsigned char *raw;
    size_t raw_size;
    float tb[256], tc[201];
} Vol;

static void vol_init_nsf(Vol *v, int xlen, int ylen, int zlen, int nsf,
                         uint32_t seed)
{
    memset(v, 0, sizeof *v);
    v->vpc = new_context();
    v->xlen = xlen;
    v->ylen = ylen;
    v->zlen = zlen;
    v->raw_size = (size_t)xlen * ylen * zlen * 4;
    v->raw = malloc(v->raw_size);
    assert_non_null(v->raw);
    for (size_t i = 0; i < v->raw_size; i += 4) {
        uint16_t a = (uint16_t)(rng_next(&seed) % 1001);
        memcpy(v->raw + i, &a, 2);
        v->raw[i + 2] = (unsigned char)rng_next(&seed);
        v->raw[i + 3] = (unsigned char)(rng_next(&seed) % 201);
    }
    /* runs of both kinds, some long ones */
    for (int i = 0; i < 256; i++)
        v->tb[i] = i < 100 ? 0.0f : (float)(rng_next(&seed) % 1000) / 999.0f;
    for (int i = 0; i < 201; i++)
        v->tc[i] = (float)(rng_next(&seed) % 1000) / 999.0f;
    assert_int_equal(vpSetVolumeSize(v->vpc, xlen, ylen, zlen), VP_OK);
    assert_int_equal(vpSetVoxelSize(v->vpc, 4, 3, nsf, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 0, 2, 0, 1000), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(v->vpc, 2, 1, 3, 200), VP_OK);
    assert_int_equal(vpSetRawVoxels(v->vpc, v->raw, (int)v->raw_size, 4,
                                    4 * xlen, 4 * xlen * ylen), VP_OK);
    assert_int_equal(vpSetClassifierTable(v->vpc, 0, 1, v->tb, sizeof v->tb),
                     VP_OK);
    assert_int_equal(vpSetClassifierTable(v->vpc, 1, 2, v->tc, sizeof v->tc),
                     VP_OK);
    assert_int_equal(vpSetd(v->vpc, VP_MIN_VOXEL_OPACITY, 0.1), VP_OK);
}

/* The usual layout: 2 shading fields, 4-byte records. */
static void vol_init(Vol *v, int xlen, int ylen, int zlen, uint32_t seed)
{
    vol_init_nsf(v, xlen, ylen, zlen, 2, seed);
}

/* Classifies and builds all three copies. */
static void vol_classify(Vol *v)
{
    vpResult r;
    assert_int_equal(vpClassifyVolume(v->vpc), VP_OK);
    for (int a = 0; a < 3; a++)
        assert_non_null(vp_rle_axis(v->vpc, a, &r));
}

static void vol_free(Vol *v)
{
    vpDestroyContext(v->vpc);
    free(v->raw);
}

static void assert_rle_equal(const vpRLE *a, const vpRLE *b, size_t bpv)
{
    size_t scans;

    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(a->ilen, b->ilen);
    assert_int_equal(a->jlen, b->jlen);
    assert_int_equal(a->klen, b->klen);
    assert_int_equal(a->num_runs, b->num_runs);
    assert_int_equal(a->num_voxels, b->num_voxels);
    assert_memory_equal(a->runs, b->runs, a->num_runs);
    if (a->num_voxels != 0)
        assert_memory_equal(a->data, b->data, a->num_voxels * bpv);
    scans = (size_t)a->jlen * a->klen + 1;
    assert_memory_equal(a->scan_run, b->scan_run, scans * sizeof(size_t));
    assert_memory_equal(a->scan_data, b->scan_data, scans * sizeof(size_t));
}

/* ---------------------------------------------------------------------
 * VolPack's files in the test data folder.
 * ------------------------------------------------------------------- */

/* "<data folder>/volpack-files/<name>" in a static buffer; the test
 * fails when it is not there. */
static const char *vp_file(const char *name)
{
    static char buf[4200];
    struct stat st;

    snprintf(buf, sizeof buf, "%s/volpack-files/%s", tu_data_dir(), name);
    if (stat(buf, &st) != 0)
        fail_msg("%s is missing (\"make check\" makes it with test/mkref)",
                 buf);
    return buf;
}

static unsigned char *slurp(const char *path, size_t *len)
{
    FILE *fp = fopen(path, "rb");
    unsigned char *buf;
    long n;

    assert_non_null(fp);
    assert_int_equal(fseek(fp, 0, SEEK_END), 0);
    n = ftell(fp);
    assert_true(n >= 0);
    rewind(fp);
    buf = malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, fp), (size_t)n);
    fclose(fp);
    *len = (size_t)n;
    return buf;
}

/* A temporary file holding data; returns its descriptor at offset 0. */
static int temp_file(const unsigned char *data, size_t len)
{
    char path[] = "/tmp/test_file.XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    unlink(path);
    assert_int_equal(write(fd, data, len), (ssize_t)len);
    assert_int_equal(lseek(fd, 0, SEEK_SET), 0);
    return fd;
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

/* ---------------------------------------------------------------------
 * .cv file anatomy, for crafting files in the tests (native order).
 * ------------------------------------------------------------------- */

typedef struct {
    size_t head;                        /* header + fields + padding */
    size_t start[3], end[3];            /* each copy's bytes, 0 if absent */
    size_t runs[3], data[3], offs[3];   /* array offsets */
    int nsf, bpv;
    int fsize[VP_MAX_FIELDS], foff[VP_MAX_FIELDS];
} CvMap;

static size_t up8(size_t n)
{
    return (n + 7) / 8 * 8;
}

static void cv_map(const unsigned char *f, size_t len, CvMap *m)
{
    const size_t klen[3] = { rd32(f, 4), rd32(f, 8), rd32(f, 12) };
    size_t off;

    memset(m, 0, sizeof *m);
    m->bpv = (int)rd32(f, 16);
    m->nsf = (int)rd32(f, 20);
    for (int i = 0; i < m->nsf; i++) {
        m->fsize[i] = (int)rd32(f, 64 + 4 * i);
        m->foff[i] = (int)rd32(f, 64 + 4 * (m->nsf + i));
    }
    off = m->head = up8(64 + 12 * (size_t)m->nsf);
    for (int a = 0; a < 3; a++) {
        size_t nr = rd32(f, 24 + 12 * a), nv = rd32(f, 28 + 12 * a);
        size_t no = rd32(f, 32 + 12 * a);
        if (nr == 0)
            continue;
        m->start[a] = m->runs[a] = off;
        off += up8(nr);
        m->data[a] = off;
        off += up8(nv * (size_t)m->bpv);
        m->offs[a] = off;
        off += up8(no * klen[a] * 8);
        m->end[a] = off;
    }
    assert_int_equal(off, len);
}

/* A copy of the .cv file f with only the copies in keep (bit a = axis a). */
static unsigned char *cv_subset(const unsigned char *f, size_t len,
                                unsigned keep, size_t *out_len)
{
    CvMap m;
    unsigned char *o = malloc(len);
    size_t n;

    assert_non_null(o);
    cv_map(f, len, &m);
    memcpy(o, f, m.head);
    n = m.head;
    for (int a = 0; a < 3; a++) {
        if (!(keep & (1u << a))) {
            wr32(o, 24 + 12 * a, 0);
            wr32(o, 28 + 12 * a, 0);
            wr32(o, 32 + 12 * a, 0);
        } else if (m.end[a] != 0) {
            memcpy(o + n, f + m.start[a], m.end[a] - m.start[a]);
            n += m.end[a] - m.start[a];
        }
    }
    *out_len = n;
    return o;
}

/* The .cv file f as a writer of the other byte order would have made it. */
static unsigned char *cv_swapped(const unsigned char *f, size_t len)
{
    CvMap m;
    unsigned char *o = malloc(len);

    assert_non_null(o);
    memcpy(o, f, len);
    cv_map(f, len, &m);
    for (int a = 0; a < 3; a++) {
        size_t nv = rd32(f, 28 + 12 * a);
        if (m.end[a] == 0)
            continue;
        for (size_t v = 0; v < nv; v++)
            for (int i = 0; i < m.nsf; i++)
                if (m.fsize[i] > 1)
                    reverse_bytes(o + m.data[a] + v * (size_t)m.bpv +
                                  m.foff[i], m.fsize[i]);
        for (size_t p = m.offs[a]; p < m.end[a]; p += 4)
            swap_word_at(o, p);
    }
    for (size_t w = 0; w < 16 + 3 * (size_t)m.nsf; w++)
        swap_word_at(o, 4 * w);
    return o;
}

/* ---------------------------------------------------------------------
 * .rv tests.
 * ------------------------------------------------------------------- */

static void test_rv_roundtrip(void **state)
{
    Vol v;
    vpContext *b;
    unsigned char *file;
    size_t len;
    int fd;
    (void)state;

    vol_init(&v, 5, 4, 3, 11);
    file = store_mem(v.vpc, vpStoreRawVolume, &len);
    assert_int_equal(len, 44 + 12 * 3 + v.raw_size);
    assert_int_equal(rd32(file, 0), VP_RVFILE_MAGIC);
    assert_memory_equal(file + 80, v.raw, v.raw_size);

    /* through a real file and libc read */
    fd = temp_file(file, len);
    b = vpCreateContext();
    assert_int_equal(vpLoadRawVolume(b, fd), VP_OK);
    close(fd);
    {
        int sizes[3], offs[3], maxes[3], i;
        void *data;
        assert_int_equal(vpGeti(b, VP_XLEN, &i), VP_OK);
        assert_int_equal(i, 5);
        assert_int_equal(vpGeti(b, VP_ZLEN, &i), VP_OK);
        assert_int_equal(i, 3);
        assert_int_equal(vpGeti(b, VP_BYTES_PER_VOXEL, &i), VP_OK);
        assert_int_equal(i, 4);
        assert_int_equal(vpGeti(b, VP_VOXEL_FIELD_COUNT, &i), VP_OK);
        assert_int_equal(i, 3);
        assert_int_equal(vpGeti(b, VP_SHADE_FIELD_COUNT, &i), VP_OK);
        assert_int_equal(i, 2);
        assert_int_equal(vpGeti(b, VP_CLASSIFY_FIELD_COUNT, &i), VP_OK);
        assert_int_equal(i, 2);
        assert_int_equal(vpGeti(b, VP_VOXEL_YSTRIDE, &i), VP_OK);
        assert_int_equal(i, 20);
        assert_int_equal(vpGeti(b, VP_VOXEL_DATA_SIZE, &i), VP_OK);
        assert_int_equal(i, (int)v.raw_size);
        assert_int_equal(vpGeti(b, VP_FIELD_SIZES, sizes), VP_OK);
        assert_int_equal(vpGeti(b, VP_FIELD_OFFSETS, offs), VP_OK);
        assert_int_equal(vpGeti(b, VP_FIELD_MAXES, maxes), VP_OK);
        assert_int_equal(sizes[0], 2);
        assert_int_equal(offs[2], 3);
        assert_int_equal(maxes[0], 1000);
        assert_int_equal(maxes[2], 200);
        assert_int_equal(vpGetp(b, VP_VOXEL_DATA, &data), VP_OK);
        assert_memory_equal(data, v.raw, v.raw_size);
        /* the application owns the array */
        vpDestroyContext(b);
        free(data);
    }

    /* through callbacks that move 7 bytes at a time */
    b = new_context();
    mem_set(file, len);
    mem.chunk = 7;
    assert_int_equal(vpLoadRawVolume(b, MEM_FD), VP_OK);
    assert_memory_equal(b->raw_voxels, v.raw, v.raw_size);
    free(b->raw_voxels);
    /* the array is not freed by the library and not counted as ours */
    live_blocks--;
    vpDestroyContext(b);
    free(file);
    vol_free(&v);
    mem_reset();
}

static void test_rv_swapped(void **state)
{
    Vol v;
    vpContext *b;
    unsigned char *file;
    size_t len;
    (void)state;

    vol_init(&v, 6, 3, 2, 12);
    file = store_mem(v.vpc, vpStoreRawVolume, &len);
    for (size_t w = 0; w < 11 + 9; w++)
        swap_word_at(file, 4 * w);
    assert_int_equal(file[0], 0x4F);     /* big-endian magic 4F 4F 7F 7F */
    for (size_t i = 80; i < len; i += 4)
        reverse_bytes(file + i, 2);      /* field 0 is 2 bytes, 1-2 are 1 */
    b = new_context();
    assert_int_equal(load_mem(b, vpLoadRawVolume, file, len), VP_OK);
    assert_int_equal(b->xlen, 6);
    assert_int_equal(b->field_max[0], 1000);
    assert_int_equal(b->zstride, 4 * 6 * 3);
    assert_memory_equal(b->raw_voxels, v.raw, v.raw_size);
    free(b->raw_voxels);
    vpDestroyContext(b);
    free(file);
    vol_free(&v);
    mem_reset();
}

/* VP_MMAP_FUNC: maps the whole file and returns base + offset. */
static struct {
    void *base;
    size_t len;
    unsigned offset;
    int calls;
} mapping;

static void *map_file(int fd, unsigned offset, void *client)
{
    struct stat st;
    (void)client;
    mapping.calls++;
    if (fstat(fd, &st) != 0)
        return NULL;
    mapping.len = (size_t)st.st_size;
    mapping.base = mmap(NULL, mapping.len, PROT_READ | PROT_WRITE,
                        MAP_PRIVATE, fd, 0);
    if (mapping.base == MAP_FAILED)
        return NULL;
    mapping.offset = offset;
    return (unsigned char *)mapping.base + offset;
}

static void test_rv_mmap(void **state)
{
    Vol v;
    vpContext *b;
    unsigned char *file;
    size_t len;
    int fd;
    Snapshot s;
    (void)state;

    vol_init(&v, 7, 5, 3, 13);
    file = store_mem(v.vpc, vpStoreRawVolume, &len);
    b = vpCreateContext();
    use_logging(b);
    assert_int_equal(vpSetCallback(b, VP_MMAP_FUNC, (void *)map_file), VP_OK);

    memset(&mapping, 0, sizeof mapping);
    fd = temp_file(file, len);
    assert_int_equal(vpLoadRawVolume(b, fd), VP_OK);
    assert_int_equal(mapping.calls, 1);
    assert_int_equal(mapping.offset, 44 + 12 * 3);
    assert_ptr_equal(b->raw_voxels, (unsigned char *)mapping.base + 80);
    assert_memory_equal(b->raw_voxels, v.raw, v.raw_size);
    munmap(mapping.base, mapping.len);
    close(fd);

    /* a file too short for its voxels is refused before mapping */
    memset(&mapping, 0, sizeof mapping);
    fd = temp_file(file, len - 1);
    snap(b, &s);
    assert_int_equal(vpLoadRawVolume(b, fd), VPERROR_IO);
    assert_int_equal(vpGetError(b), VPERROR_IO);
    assert_unchanged(b, &s);
    assert_int_equal(mapping.calls, 0);
    close(fd);

    /* a swapped file cannot be mapped: it is read and swapped */
    for (size_t w = 0; w < 11 + 9; w++)
        swap_word_at(file, 4 * w);
    for (size_t i = 80; i < len; i += 4)
        reverse_bytes(file + i, 2);
    fd = temp_file(file, len);
    assert_int_equal(vpLoadRawVolume(b, fd), VP_OK);
    assert_int_equal(mapping.calls, 0);
    assert_memory_equal(b->raw_voxels, v.raw, v.raw_size);
    free(b->raw_voxels);
    close(fd);
    vpDestroyContext(b);
    free(file);
    vol_free(&v);
    mem_reset();
}

static void test_rv_brainsmall(void **state)
{
    const char *path = vp_file("brainsmall.rv");
    unsigned char *orig, *again;
    size_t len, len2;
    vpContext *b;
    int fd;
    (void)state;
    orig = slurp(path, &len);
    assert_int_equal(len, 5505104);
    b = vpCreateContext();
    fd = open(path, O_RDONLY);
    assert_true(fd >= 0);
    assert_int_equal(vpLoadRawVolume(b, fd), VP_OK);
    close(fd);
    assert_int_equal(b->xlen, 128);
    assert_int_equal(b->ylen, 128);
    assert_int_equal(b->zlen, 84);
    assert_int_equal(b->raw_bytes_per_voxel, 4);
    assert_int_equal(b->num_voxel_fields, 3);
    assert_int_equal(b->num_shade_fields, 2);
    assert_int_equal(b->num_clsfy_params, 2);
    assert_int_equal(b->xstride, 4);
    assert_int_equal(b->ystride, 512);
    assert_int_equal(b->zstride, 65536);
    assert_int_equal(b->field_size[0], 2);
    assert_int_equal(b->field_size[1], 1);
    assert_int_equal(b->field_offset[1], 2);
    assert_int_equal(b->field_offset[2], 3);
    assert_int_equal(b->field_max[0], 7923);
    assert_int_equal(b->field_max[1], 255);
    assert_int_equal(b->field_max[2], 221);
    assert_memory_equal(b->raw_voxels, orig + 80, len - 80);

    use_mem_io(b);
    again = store_mem(b, vpStoreRawVolume, &len2);
    assert_int_equal(len2, len);
    assert_memory_equal(again, orig, len);
    free(b->raw_voxels);
    vpDestroyContext(b);
    free(again);
    free(orig);
    mem_reset();
}

/* ---------------------------------------------------------------------
 * .cv tests.
 * ------------------------------------------------------------------- */

static void cv_roundtrip_one(int xlen, int ylen, int zlen, int nsf,
                             uint32_t seed)
{
    /* record sizes for 1, 2, 3 shading fields of sizes 2, 1, 1 */
    static const int rec[4] = { 0, 4, 4, 6 };
    Vol v;
    vpContext *b;
    unsigned char *file;
    size_t len, expect, bpv = (size_t)rec[nsf], pos;
    vpClassified *cv;
    long blocks;

    vol_init_nsf(&v, xlen, ylen, zlen, nsf, seed);
    vol_classify(&v);
    cv = v.vpc->cv;
    assert_int_equal(cv->rle_bpv, rec[nsf]);
    file = store_mem(v.vpc, vpStoreClassifiedVolume, &len);
    assert_int_equal(rd32(file, 0), VP_CVFILE_MAGIC);
    assert_int_equal(rd32(file, 16), (uint32_t)cv->rle_bpv);
    assert_int_equal(rd32(file, 20), (uint32_t)nsf);
    assert_int_equal(rd32(file, 64 + 4 * (2 * nsf)), 1000);  /* max[0] */
    pos = 64 + 12 * (size_t)nsf;
    expect = up8(pos);
    /* zero padding after the fields (odd nsf) and after each array */
    for (; pos < expect; pos++)
        assert_int_equal(file[pos], 0);
    for (int a = 0; a < 3; a++) {
        const vpRLE *c = cv->axis[a];
        size_t d = c->num_voxels * bpv;
        assert_int_equal(rd32(file, 24 + 12 * a), c->num_runs);
        assert_int_equal(rd32(file, 28 + 12 * a), c->num_voxels);
        assert_int_equal(rd32(file, 32 + 12 * a), 1);
        assert_memory_equal(file + expect, c->runs, c->num_runs);
        for (pos = expect + c->num_runs; pos < expect + up8(c->num_runs);
             pos++)
            assert_int_equal(file[pos], 0);
        expect += up8(c->num_runs);
        assert_memory_equal(file + expect, c->data, d);
        for (pos = expect + d; pos < expect + up8(d); pos++)
            assert_int_equal(file[pos], 0);
        expect += up8(d);
        for (int k = 0; k < c->klen; k++) {
            size_t s = (size_t)k * (size_t)c->jlen;
            assert_int_equal(rd32(file, expect + 8 * k), c->scan_run[s]);
            assert_int_equal(rd32(file, expect + 8 * k + 4),
                             c->scan_data[s] * bpv);
        }
        expect += up8((size_t)c->klen * 8);
    }
    assert_int_equal(len, expect);
    {
        float mo;
        memcpy(&mo, file + 60, 4);
        assert_true(mo == 0.1f);
    }

    /* into a fresh context: it takes the file's layout */
    b = new_context();
    assert_int_equal(load_mem(b, vpLoadClassifiedVolume, file, len), VP_OK);
    assert_non_null(b->cv);
    for (int a = 0; a < 3; a++)
        assert_rle_equal(b->cv->axis[a], cv->axis[a], bpv);
    assert_int_equal(b->cv->rle_bpv, cv->rle_bpv);
    assert_true(b->min_opacity == (double)0.1f);
    assert_int_equal(b->xlen, xlen);
    assert_int_equal(b->zlen, zlen);
    assert_int_equal(b->raw_bytes_per_voxel, cv->rle_bpv);
    assert_int_equal(b->num_voxel_fields, nsf);
    assert_int_equal(b->num_shade_fields, nsf);
    assert_int_equal(b->field_max[0], 1000);
    assert_null(b->raw_voxels);

    /* again, into the same context: the old volume is freed, and the new
     * one has as many blocks; then into the original one, whose layout is
     * compatible: it keeps its raw voxels */
    blocks = live_blocks;
    assert_int_equal(load_mem(b, vpLoadClassifiedVolume, file, len), VP_OK);
    assert_int_equal(live_blocks, blocks);
    vpDestroyContext(b);
    b = NULL;
    assert_int_equal(load_mem(v.vpc, vpLoadClassifiedVolume, file, len),
                     VP_OK);
    if (bpv <= 4) {
        assert_ptr_equal(v.vpc->raw_voxels, v.raw);
        assert_int_equal(v.vpc->num_voxel_fields, 3);
    } else {
        /* 6-byte records do not fit 4-byte voxels: the file's layout */
        assert_null(v.vpc->raw_voxels);
        assert_int_equal(v.vpc->raw_bytes_per_voxel, 6);
    }

    /* a store of the loaded volume is the same file */
    {
        unsigned char *again;
        size_t len2;
        again = store_mem(v.vpc, vpStoreClassifiedVolume, &len2);
        assert_int_equal(len2, len);
        assert_memory_equal(again, file, len);
        free(again);
    }
    free(file);
    vol_free(&v);
    mem_reset();
}

static void test_cv_roundtrip(void **state)
{
    (void)state;
    cv_roundtrip_one(13, 7, 5, 2, 21);
    cv_roundtrip_one(1, 1, 1, 2, 22);
    /* odd field counts: padding after the fields; 6-byte records */
    cv_roundtrip_one(6, 5, 7, 1, 26);
    cv_roundtrip_one(7, 3, 5, 3, 27);
    /* scanlines longer than 255: split runs in every copy */
    cv_roundtrip_one(300, 3, 2, 2, 23);
    cv_roundtrip_one(2, 280, 3, 3, 24);
    cv_roundtrip_one(3, 2, 270, 1, 25);
}

/* Copies only as the context has them: disabled axes are not made. */
static void test_cv_subset_store(void **state)
{
    Vol v;
    vpContext *b;
    unsigned char *file;
    size_t len;
    vpRLE *full[3];
    vpResult r;
    (void)state;

    vol_init(&v, 9, 6, 4, 31);
    /* reference copies from a first classification */
    vol_classify(&v);
    for (int a = 0; a < 3; a++) {
        full[a] = v.vpc->cv->axis[a];
        v.vpc->cv->axis[a] = NULL;
    }
    assert_int_equal(vpEnable(v.vpc, VP_VIEW_X_AXIS, 0), VP_OK);
    assert_int_equal(vpEnable(v.vpc, VP_VIEW_Y_AXIS, 0), VP_OK);
    assert_int_equal(vpClassifyVolume(v.vpc), VP_OK);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    file = store_mem(v.vpc, vpStoreClassifiedVolume, &len);
    assert_null(v.vpc->cv->axis[VP_X_AXIS]);
    for (int w = 6; w < 12; w++)
        assert_int_equal(rd32(file, 4 * w), 0);
    assert_int_equal(rd32(file, 48), full[2]->num_runs);

    b = new_context();
    assert_int_equal(load_mem(b, vpLoadClassifiedVolume, file, len), VP_OK);
    assert_null(b->cv->axis[VP_X_AXIS]);
    assert_null(b->cv->axis[VP_Y_AXIS]);
    assert_rle_equal(b->cv->axis[VP_Z_AXIS], full[2], 4);
    /* the missing copies are made from the one there */
    assert_rle_equal(vp_rle_axis(b, VP_X_AXIS, &r), full[0], 4);
    assert_rle_equal(vp_rle_axis(b, VP_Y_AXIS, &r), full[1], 4);
    /* a copy that exists is stored even if its axis is disabled */
    assert_int_equal(vpEnable(b, VP_VIEW_Y_AXIS, 0), VP_OK);
    free(file);
    file = store_mem(b, vpStoreClassifiedVolume, &len);
    assert_int_equal(rd32(file, 36), full[1]->num_runs);

    /* a file with only an X copy builds Z (and Y) from it */
    {
        unsigned char *xonly;
        size_t xlen;
        vpContext *c = new_context();
        xonly = cv_subset(file, len, 1u << VP_X_AXIS, &xlen);
        assert_int_equal(load_mem(c, vpLoadClassifiedVolume, xonly, xlen),
                         VP_OK);
        assert_null(c->cv->axis[VP_Z_AXIS]);
        assert_rle_equal(vp_rle_axis(c, VP_Z_AXIS, &r), full[2], 4);
        assert_rle_equal(vp_rle_axis(c, VP_Y_AXIS, &r), full[1], 4);
        vpDestroyContext(c);
        free(xonly);
    }
    for (int a = 0; a < 3; a++)
        vp_rle_free(v.vpc, full[a]);
    vpDestroyContext(b);
    free(file);
    vol_free(&v);
    mem_reset();
}

static void test_cv_store_errors(void **state)
{
    Vol v;
    (void)state;

    vol_init(&v, 4, 4, 4, 41);
    /* no classified volume */
    mem_reset();
    assert_int_equal(vpStoreClassifiedVolume(v.vpc, MEM_FD),
                     VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(v.vpc), VPERROR_BAD_VOLUME);
    vol_classify(&v);
    /* writes that fail, at every point of the file */
    for (size_t limit = 1; limit < 200; limit += 13) {
        mem_reset();
        mem.write_limit = limit;
        assert_int_equal(vpStoreClassifiedVolume(v.vpc, MEM_FD), VPERROR_IO);
        assert_int_equal(vpGetError(v.vpc), VPERROR_IO);
        mem_reset();
        mem.write_limit = limit;
        assert_int_equal(vpStoreRawVolume(v.vpc, MEM_FD), VPERROR_IO);
        mem_reset();
        mem.write_limit = limit;
        assert_int_equal(vpStoreContext(v.vpc, MEM_FD), VPERROR_IO);
    }
    (void)vpGetError(v.vpc);
    /* short writes are continued */
    mem_reset();
    mem.chunk = 5;
    assert_int_equal(vpStoreClassifiedVolume(v.vpc, MEM_FD), VP_OK);
    /* no raw volume */
    assert_int_equal(vpSetRawVoxels(v.vpc, NULL, 0, 0, 0, 0), VP_OK);
    assert_int_equal(vpStoreRawVolume(v.vpc, MEM_FD), VPERROR_BAD_VOLUME);
    vol_free(&v);
    mem_reset();
}

/* Loads brainsmall.cv from a real descriptor; returns the context. */
static vpContext *load_brainsmall_cv(const char *path)
{
    vpContext *b = vpCreateContext();
    int fd = open(path, O_RDONLY);
    assert_true(fd >= 0);
    assert_int_equal(vpLoadClassifiedVolume(b, fd), VP_OK);
    close(fd);
    return b;
}

static void test_cv_brainsmall(void **state)
{
    static const size_t runs[3] = { 88578, 105618, 90010 };
    const char *path = vp_file("brainsmall.cv");
    unsigned char *orig, *again;
    size_t len, len2;
    vpContext *b;
    double t[9];
    (void)state;
    orig = slurp(path, &len);
    assert_int_equal(len, 3215848);

    /* load time: median of 9 loads from the file */
    for (int i = 0; i < 9; i++) {
        double t0 = now_ms();
        b = load_brainsmall_cv(path);
        t[i] = now_ms() - t0;
        vpDestroyContext(b);
    }
    for (int i = 1; i < 9; i++)
        for (int j = i; j > 0 && t[j] < t[j - 1]; j--) {
            double x = t[j];
            t[j] = t[j - 1];
            t[j - 1] = x;
        }
    print_message("vpLoadClassifiedVolume(brainsmall.cv): median %.2f ms "
                  "(min %.2f, max %.2f)\n", t[4], t[0], t[8]);

    b = load_brainsmall_cv(path);
    assert_int_equal(b->xlen, 128);
    assert_int_equal(b->ylen, 128);
    assert_int_equal(b->zlen, 84);
    assert_int_equal(b->cv->rle_bpv, 4);
    assert_int_equal(b->raw_bytes_per_voxel, 4);
    assert_int_equal(b->num_voxel_fields, 2);
    assert_int_equal(b->num_shade_fields, 2);
    assert_int_equal(b->field_size[0], 2);
    assert_int_equal(b->field_size[1], 1);
    assert_int_equal(b->field_offset[1], 2);
    assert_int_equal(b->field_max[0], 7923);
    assert_int_equal(b->field_max[1], 255);
    assert_true(b->min_opacity == (double)0.05f);
    for (int a = 0; a < 3; a++) {
        const vpRLE *c = b->cv->axis[a];
        unsigned lo = 255, hi = 0;
        assert_non_null(c);
        assert_int_equal(c->num_runs, runs[a]);
        assert_int_equal(c->num_voxels, 244067);
        for (size_t i = 0; i < c->num_voxels; i++) {
            unsigned q = c->data[4 * i + 3];
            lo = q < lo ? q : lo;
            hi = q > hi ? q : hi;
        }
        assert_int_equal(lo, 12);
        assert_int_equal(hi, 255);
    }

    /* stored again: the same bytes */
    use_mem_io(b);
    again = store_mem(b, vpStoreClassifiedVolume, &len2);
    assert_int_equal(len2, len);
    assert_memory_equal(again, orig, len);
    free(again);

    /* every copy made from any other one equals VolPack's */
    for (int src = 0; src < 3; src++) {
        unsigned char *sub;
        size_t sublen;
        vpContext *c = new_context();
        vpResult r;
        sub = cv_subset(orig, len, 1u << src, &sublen);
        assert_int_equal(load_mem(c, vpLoadClassifiedVolume, sub, sublen),
                         VP_OK);
        for (int a = 0; a < 3; a++)
            assert_rle_equal(vp_rle_axis(c, a, &r), b->cv->axis[a], 4);
        vpDestroyContext(c);
        free(sub);
    }

    /* written by a machine of the other byte order */
    {
        unsigned char *sw = cv_swapped(orig, len);
        vpContext *c = new_context();
        assert_int_equal(sw[0], 0x4F);
        assert_int_equal(load_mem(c, vpLoadClassifiedVolume, sw, len), VP_OK);
        assert_true(c->min_opacity == (double)0.05f);
        assert_int_equal(c->field_max[0], 7923);
        for (int a = 0; a < 3; a++)
            assert_rle_equal(c->cv->axis[a], b->cv->axis[a], 4);
        vpDestroyContext(c);
        free(sw);
    }
    vpDestroyContext(b);
    free(orig);
    mem_reset();
}

/* A loaded volume renders (the copies are usable by the renderer). */
static void test_cv_brainsmall_render(void **state)
{
    const char *path = vp_file("brainsmall.cv");
    vpContext *b;
    float *shade;
    unsigned char *image;
    size_t lit = 0;
    (void)state;
    b = load_brainsmall_cv(path);
    shade = malloc((VP_NORM_MAX + 1) * sizeof(float));
    image = calloc(256, 256);
    assert_non_null(shade);
    assert_non_null(image);
    for (int i = 0; i <= VP_NORM_MAX; i++)
        shade[i] = 200.0f;
    assert_int_equal(vpSetLookupShader(b, 1, 1, 0, shade,
                                       (VP_NORM_MAX + 1) * sizeof(float), 0,
                                       NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(b, image, 256, 256, 256, VP_LUMINANCE),
                     VP_OK);
    for (int view = 0; view < 3; view++) {
        /* one view per principal axis */
        assert_int_equal(vpCurrentMatrix(b, VP_MODEL), VP_OK);
        assert_int_equal(vpIdentityMatrix(b), VP_OK);
        if (view == 1)
            assert_int_equal(vpRotate(b, VP_Y_AXIS, 90.0), VP_OK);
        if (view == 2)
            assert_int_equal(vpRotate(b, VP_X_AXIS, 90.0), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(b), VP_OK);
        lit = 0;
        for (size_t i = 0; i < 256 * 256; i++)
            lit += image[i] != 0;
        assert_true(lit > 1000);
    }
    vpDestroyContext(b);
    free(shade);
    free(image);
}

static void test_cv_swapped_small(void **state)
{
    Vol v;
    vpContext *b;
    unsigned char *file, *sw;
    size_t len;
    (void)state;

    vol_init(&v, 6, 5, 4, 51);
    vol_classify(&v);
    file = store_mem(v.vpc, vpStoreClassifiedVolume, &len);
    sw = cv_swapped(file, len);
    b = new_context();
    assert_int_equal(load_mem(b, vpLoadClassifiedVolume, sw, len), VP_OK);
    for (int a = 0; a < 3; a++)
        assert_rle_equal(b->cv->axis[a], v.vpc->cv->axis[a], 4);
    vpDestroyContext(b);
    free(sw);
    free(file);
    vol_free(&v);
    mem_reset();
}

/* ---------------------------------------------------------------------
 * .vpc tests.
 * ------------------------------------------------------------------- */

static int16_t rd16(const unsigned char *p, size_t off)
{
    int16_t v;
    memcpy(&v, p + off, sizeof v);
    return v;
}

static double rdd(const unsigned char *p, size_t off)
{
    double v;
    memcpy(&v, p + off, sizeof v);
    return v;
}

typedef struct {
    Vol v;
    float *color, *weight;
    unsigned char image[40 * 30 * 3];
} CtxFixture;

/* A context with a little of everything. */
static void ctx_init(CtxFixture *f)
{
    vpContext *vpc;
    vpMatrix4 m;

    vol_init(&f->v, 5, 4, 3, 61);
    vol_classify(&f->v);
    vpc = f->v.vpc;
    f->color = malloc(1001 * 3 * 2 * sizeof(float));
    f->weight = malloc(256 * 2 * sizeof(float));
    assert_non_null(f->color);
    assert_non_null(f->weight);
    for (int i = 0; i < 1001 * 3 * 2; i++)
        f->color[i] = (float)i * 0.25f;
    for (int i = 0; i < 256 * 2; i++)
        f->weight[i] = (float)(i % 256) / 255.0f;
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, f->color,
                                       1001 * 3 * 2 * sizeof(float), 1,
                                       f->weight, 256 * 2 * sizeof(float)),
                     VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL1, VP_DIFFUSE,
                                   VP_EXTERIOR, 0.25, 0.5, 0.75), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                   VP_BOTH_SIDES, 7.0, 0, 0), VP_OK);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT2, VP_DIRECTION, 0, 1, 0),
                     VP_OK);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT2, VP_COLOR, 0.5, 0.25, 1.0),
                     VP_OK);
    assert_int_equal(vpEnable(vpc, VP_LIGHT2, 1), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_LIGHT_BOTH_SIDES, 1), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_DEPTH_CUE, 1), VP_OK);
    assert_int_equal(vpSetDepthCueing(vpc, 1.5, 0.75), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 0.125), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_INT_WIDTH_HINT, 77), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT3), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_SHADOW_BIAS, 9), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_AXIS_OVERRIDE, VP_Y_AXIS), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_VIEW_Z_AXIS, 0), VP_OK);
    assert_int_equal(vpEnable(vpc, VP_CLAMP_SHADE_TABLE, 0), VP_OK);
    assert_int_equal(vpSetImage(vpc, f->image, 40, 30, 120, VP_RGB), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
    vpIdentity4(m);
    m[0][3] = 0.5;
    m[2][1] = -0.25;
    assert_int_equal(vpSetMatrix(vpc, m), VP_OK);
}

static void ctx_free(CtxFixture *f)
{
    vol_free(&f->v);
    free(f->color);
    free(f->weight);
}

static void test_vpc_roundtrip(void **state)
{
    CtxFixture f;
    vpContext *a, *b;
    unsigned char *file;
    size_t len, colour_bytes = 1001 * 3 * 2 * 4, weight_bytes = 256 * 2 * 4;
    long before;
    (void)state;

    ctx_init(&f);
    a = f.v.vpc;
    file = store_mem(a, vpStoreContext, &len);
    assert_int_equal(len, 24 + 2120 + 4 + colour_bytes + 4 + weight_bytes +
                     4 + sizeof f.v.tb + 4 + sizeof f.v.tc);
    /* the header and a sample of VolPack's x86-64 offsets */
    assert_int_equal(rd32(file, 0), VP_VPCFILE_MAGIC);
    assert_int_equal(rd32(file, 4), 1);
    assert_int_equal(rd32(file, 8), 1);
    assert_int_equal(rd32(file, 12), 6);
    {
        const unsigned char *p = file + 24;
        assert_int_equal(rd32(p, 0), 5);
        assert_int_equal(rd16(p, 12), 4);
        assert_int_equal(rd16(p, 14), 3);
        assert_int_equal(rd16(p, 18), 2);
        assert_int_equal(rd16(p, 34), 3);                /* field_offset[2] */
        assert_int_equal(rd32(p, 44), 1000);
        assert_int_equal(rd32(p, 80), 5 * 4 * 3 * 4);
        assert_true(rdd(p, 96) == 0.1);
        assert_int_equal(rd32(p, 104), 2);
        assert_int_equal(rd32(p, 112), 2);               /* param_field[1] */
        assert_int_equal(rd32(p, 184), 256 * 4);
        assert_int_equal(rd32(p, 208), 3);
        assert_int_equal(rd32(p, 212), VP_SHADE_LOOKUP);
        assert_int_equal(rd32(p, 224), (int)colour_bytes);
        assert_int_equal(rd16(p, 244), 2);
        assert_int_equal(rd16(p, 248), 1);
        /* matl_props[1][0][DIFF_G] */
        assert_true(rdd(p, 256 + 8 * (20 + VP_MP_DIFF_G)) == 0.5 * 255.0);
        assert_int_equal(rd16(p, 1216 + 4), 1);          /* light 2 on */
        assert_true(rdd(p, 1424 + 8 * (3 * 2 + 2)) == 1.0);
        assert_int_equal(rd32(p, 1568), 1);
        assert_int_equal(rd16(p, 1576), 1);
        assert_true(rdd(p, 1584) == 1.5);
        assert_true(rdd(p, 1608) == 0.125);
        assert_true(rdd(p, 1616 + 128 + 8 * 3) == 0.5);  /* VIEW[0][3] */
        assert_int_equal(rd16(p, 2000), VP_VIEW);
        assert_int_equal(rd32(p, 2004), 1);
        assert_int_equal(rd32(p, 2008), VP_Y_AXIS);
        assert_int_equal(rd32(p, 2024), 40);
        assert_int_equal(rd16(p, 2032), 120);
        assert_int_equal(rd32(p, 2036), VP_RGB);
        assert_true(rdd(p, 2040) == 0.95);
        assert_int_equal(rd16(p, 2048), 77);
        assert_int_equal(rd16(p, 2052), 0);
        assert_int_equal(rd16(p, 2080), a->cv->rle_bpv);
        assert_int_equal(rd32(p, 2092), 1);              /* skip Z */
        assert_int_equal(rd16(p, 2098), VP_LIGHT3);
        assert_int_equal(rd32(p, 2116), 9);
        /* pointers are not written */
        for (size_t o = 0; o < 8; o++) {
            assert_int_equal(p[72 + o], 0);
            assert_int_equal(p[216 + o], 0);
            assert_int_equal(p[2016 + o], 0);
        }
        assert_int_equal(rd32(p, 2120), colour_bytes);
        assert_memory_equal(p + 2124, f.color, colour_bytes);
    }

    b = new_context();
    /* pointers of the loading context are reset, the shadow table too */
    b->raw_voxels = f.v.raw;
    b->image = f.image;
    b->shadow_color_table = f.weight;
    before = live_blocks;
    assert_int_equal(load_mem(b, vpLoadContext, file, len), VP_OK);
    /* four tables, now the application's */
    assert_int_equal(live_blocks - before, 4);
    live_blocks = before;
    assert_null(b->raw_voxels);
    assert_null(b->image);
    assert_null(b->cv);
    assert_null(b->shadow_color_table);
    assert_non_null(b->shade_color_table);
    assert_true(b->shade_color_table != f.color);
    assert_memory_equal(b->shade_color_table, f.color, colour_bytes);
    assert_memory_equal(b->shade_weight_table, f.weight, weight_bytes);
    assert_memory_equal(b->clsfy_table[0], f.v.tb, sizeof f.v.tb);
    assert_memory_equal(b->clsfy_table[1], f.v.tc, sizeof f.v.tc);
    assert_int_equal(b->clsfy_table_size[1], sizeof f.v.tc);
    assert_null(b->clsfy_table[2]);
    /* everything in the prefix came across */
    assert_int_equal(b->xlen, 5);
    assert_int_equal(b->zlen, 3);
    assert_int_equal(b->raw_voxels_size, a->raw_voxels_size);
    assert_int_equal(b->zstride, a->zstride);
    assert_memory_equal(b->field_size, a->field_size, sizeof a->field_size);
    assert_memory_equal(b->field_offset, a->field_offset,
                        sizeof a->field_offset);
    assert_memory_equal(b->field_max, a->field_max, sizeof a->field_max);
    assert_memory_equal(b->param_field, a->param_field,
                        sizeof a->param_field);
    assert_int_equal(b->num_clsfy_params, 2);
    assert_true(b->min_opacity == a->min_opacity);
    assert_int_equal(b->color_channels, 3);
    assert_int_equal(b->num_materials, 2);
    assert_int_equal(b->color_field, 0);
    assert_int_equal(b->weight_field, 1);
    assert_memory_equal(b->matl_props, a->matl_props, sizeof a->matl_props);
    assert_memory_equal(b->light_enable, a->light_enable,
                        sizeof a->light_enable);
    assert_memory_equal(b->light_vector, a->light_vector,
                        sizeof a->light_vector);
    assert_memory_equal(b->light_color, a->light_color,
                        sizeof a->light_color);
    assert_int_equal(b->light_both_sides, 1);
    assert_int_equal(b->dc_enable, 1);
    assert_true(b->dc_front_factor == 1.5);
    assert_true(b->dc_density == 0.75);
    assert_true(b->dc_quantization == 0.125);
    assert_memory_equal(b->transforms, a->transforms, sizeof a->transforms);
    assert_int_equal(b->current_matrix, VP_VIEW);
    assert_int_equal(b->concat_left, 1);
    assert_int_equal(b->axis_override, VP_Y_AXIS);
    assert_int_equal(b->image_width, 40);
    assert_int_equal(b->image_height, 30);
    assert_int_equal(b->image_bytes_per_scan, 120);
    assert_int_equal(b->pixel_type, VP_RGB);
    assert_true(b->max_opacity == 0.95);
    assert_int_equal(b->int_width_hint, 77);
    assert_int_equal(b->clamp_shade_table, 0);
    assert_int_equal(b->skip_rle[VP_Z_AXIS], 1);
    assert_int_equal(b->skip_rle[VP_X_AXIS], 0);
    assert_int_equal(b->shadow_light_num, VP_LIGHT3);
    assert_int_equal(b->shadow_bias, 9);
    /* the callbacks of the loading context are its own */
    assert_ptr_equal((void *)b->read_func, (void *)mem_read);

    /* the loaded context stores the same file, table for table */
    {
        unsigned char *again;
        size_t len2;
        again = store_mem(b, vpStoreContext, &len2);
        assert_int_equal(len2, len);
        /* rle_bytes_per_voxel: there is no classified volume any more */
        wr32(again, 24 + 2080, rd32(file, 24 + 2080));
        assert_memory_equal(again, file, len);
        free(again);
    }
    free(b->shade_color_table);
    free(b->shade_weight_table);
    free(b->clsfy_table[0]);
    free(b->clsfy_table[1]);
    vpDestroyContext(b);
    free(file);
    ctx_free(&f);
    mem_reset();
}

static void gray_shader(void *voxel, float *i, void *client)
{
    (void)voxel; (void)client;
    *i = 1.0f;
}

static void test_vpc_callback_shading(void **state)
{
    vpContext *a, *b;
    unsigned char *file;
    size_t len;
    (void)state;

    a = new_context();
    assert_int_equal(vpSetCallback(a, VP_GRAY_SHADE_FUNC, (void *)gray_shader),
                     VP_OK);
    file = store_mem(a, vpStoreContext, &len);
    assert_int_equal(len, 24 + 2120 + 8);
    assert_int_equal(rd32(file, 24 + 212), VP_SHADE_CALLBACK);
    /* no callback in the loading context: lookup */
    b = new_context();
    assert_int_equal(load_mem(b, vpLoadContext, file, len), VP_OK);
    assert_int_equal(b->shading_mode, VP_SHADE_LOOKUP);
    /* with one: the callback */
    assert_int_equal(vpSetCallback(b, VP_GRAY_SHADE_FUNC, (void *)gray_shader),
                     VP_OK);
    assert_int_equal(load_mem(b, vpLoadContext, file, len), VP_OK);
    assert_int_equal(b->shading_mode, VP_SHADE_CALLBACK);
    vpDestroyContext(a);
    vpDestroyContext(b);
    free(file);
    mem_reset();
}

/* ---------------------------------------------------------------------
 * Truncated and corrupted files.
 * ------------------------------------------------------------------- */

/* A context with state to preserve: raw voxels and a classified volume. */
static void victim(Vol *v)
{
    vol_init(v, 3, 3, 2, 71);
    vol_classify(v);
}

static void truncations(vpResult (*store)(vpContext *, int),
                        vpResult (*load)(vpContext *, int), int xl, int yl,
                        int zl)
{
    Vol src, dst;
    unsigned char *file;
    size_t len;

    vol_init(&src, xl, yl, zl, 81);
    vol_classify(&src);
    file = store_mem(src.vpc, store, &len);
    victim(&dst);
    for (size_t n = 0; n < len; n++)
        load_bad(dst.vpc, load, file, n, VPERROR_IO);
    /* and the whole file loads */
    assert_int_equal(load_mem(dst.vpc, load, file, len), VP_OK);
    if (load == vpLoadRawVolume)
        free(dst.vpc->raw_voxels);
    if (load == vpLoadContext) {
        free(dst.vpc->clsfy_table[0]);
        free(dst.vpc->clsfy_table[1]);
    }
    free(file);
    vol_free(&src);
    vol_free(&dst);
    mem_reset();
}

static void test_truncated_files(void **state)
{
    (void)state;
    truncations(vpStoreRawVolume, vpLoadRawVolume, 3, 2, 2);
    truncations(vpStoreClassifiedVolume, vpLoadClassifiedVolume, 4, 3, 2);
    truncations(vpStoreClassifiedVolume, vpLoadClassifiedVolume, 3, 1, 5);
    truncations(vpStoreContext, vpLoadContext, 2, 2, 2);
}

/* A few truncations of VolPack's brainsmall.cv, in and between arrays. */
static void test_truncated_brainsmall(void **state)
{
    const char *path = vp_file("brainsmall.cv");
    unsigned char *orig;
    size_t len;
    Vol dst;
    CvMap m;
    (void)state;
    orig = slurp(path, &len);
    cv_map(orig, len, &m);
    victim(&dst);
    {
        const size_t cuts[] = { 0, 63, 64, 87, m.head, m.runs[0] + 1000,
                                m.data[0], m.data[0] + 12345, m.offs[0] + 7,
                                m.runs[1] + 5, m.data[2] + 976268,
                                m.offs[2], len - 8, len - 1 };
        for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++)
            load_bad(dst.vpc, vpLoadClassifiedVolume, orig, cuts[i],
                     VPERROR_IO);
    }
    vol_free(&dst);
    free(orig);
    mem_reset();
}

static void test_corrupt_rv(void **state)
{
    Vol src, dst;
    unsigned char *file, *bad;
    size_t len;
    (void)state;

    vol_init(&src, 3, 2, 2, 91);
    file = store_mem(src.vpc, vpStoreRawVolume, &len);
    bad = malloc(len);
    assert_non_null(bad);
    victim(&dst);
#define RV_BAD(word, value) do {                                          \
        memcpy(bad, file, len);                                           \
        wr32(bad, 4 * (word), (uint32_t)(value));                         \
        load_bad(dst.vpc, vpLoadRawVolume, bad, len, VPERROR_BAD_FILE);   \
    } while (0)
    RV_BAD(0, 0x12345678);              /* magic */
    RV_BAD(1, 100000);                  /* xlen */
    RV_BAD(2, 0);                       /* ylen */
    RV_BAD(3, 0x80000000u);             /* zlen */
    RV_BAD(4, 0);                       /* bytes per voxel */
    RV_BAD(4, 0x7fffffff);              /* size overflows */
    RV_BAD(5, 7);                       /* nvf */
    RV_BAD(5, 6);
    RV_BAD(5, 0);
    RV_BAD(6, 4);                       /* nsf > nvf */
    RV_BAD(7, 9);                       /* num_clsfy > nvf */
    RV_BAD(8, 400);                     /* xstride past the block */
    RV_BAD(9, (uint32_t)-12);           /* negative ystride */
    RV_BAD(11, 3);                      /* field size */
    RV_BAD(11 + 3 + 2, 4);              /* field 2 offset past the voxel */
    RV_BAD(11 + 6, 0x80000000u);        /* field max */
#undef RV_BAD
#define RV_STRIDE(zstride) do {                                           \
        memcpy(bad, file, len);                                           \
        wr32(bad, 40, (uint32_t)(zstride));                               \
        load_bad(dst.vpc, vpLoadRawVolume, bad, len, VPERROR_BAD_FILE);   \
    } while (0)
    /* the last voxel past the end of the block */
    memcpy(bad, file, len);
    wr32(bad, 40, 48);
    load_bad(dst.vpc, vpLoadRawVolume, bad, len, VPERROR_BAD_FILE);
    {
        /* 3x2x2 voxels of bpv bytes fill the block exactly with the
         * strides bpv, 3 bpv, 6 bpv: a z stride one voxel longer puts
         * the last voxel just past the block's end, one byte longer
         * makes it overhang the end by a byte; both are refused */
        const uint32_t bpv = rd32(file, 16);
        assert_int_equal(rd32(file, 40), 6 * bpv);
        RV_STRIDE(7 * bpv);
        RV_STRIDE(6 * bpv + 1);
    }
#undef RV_STRIDE
    free(bad);
    free(file);
    vol_free(&src);
    vol_free(&dst);
    mem_reset();
}

static void test_corrupt_cv(void **state)
{
    Vol src, dst;
    unsigned char *file, *bad;
    size_t len;
    CvMap m;
    (void)state;

    vol_init(&src, 5, 4, 3, 101);
    vol_classify(&src);
    file = store_mem(src.vpc, vpStoreClassifiedVolume, &len);
    cv_map(file, len, &m);
    bad = malloc(len);
    assert_non_null(bad);
    victim(&dst);
#define CV_BAD(word, value) do {                                              \
        memcpy(bad, file, len);                                               \
        wr32(bad, 4 * (word), (uint32_t)(value));                             \
        load_bad(dst.vpc, vpLoadClassifiedVolume, bad, len, VPERROR_BAD_FILE);\
    } while (0)
    CV_BAD(0, 0x5F5F4F4E);              /* magic */
    CV_BAD(1, 1025);                    /* huge dims */
    CV_BAD(2, 0xFFFFFFFFu);
    CV_BAD(3, 0);
    CV_BAD(4, 3);                       /* record too small for the fields */
    CV_BAD(4, 9);                       /* and too large */
    CV_BAD(5, 7);                       /* nsf */
    CV_BAD(5, 0);
    CV_BAD(6, 0);                       /* X: no runs but voxels */
    CV_BAD(6, 0xFFFFFFF0u);             /* X: more runs than possible */
    CV_BAD(6, 10);                      /* X: fewer than 2 per scanline */
    CV_BAD(7, 5 * 4 * 3 + 1);           /* X: more voxels than the volume */
    CV_BAD(8, 100);                     /* X: offsets per slice */
    CV_BAD(16, 3);                      /* field size */
    CV_BAD(18, 40000);                  /* field offset */
    CV_BAD(18, 3);                      /* field 0 overlaps the opacity */
    CV_BAD(21, 0x80000000u);            /* field max */
    {
        float nan = NAN, big = 2.0f;
        uint32_t w;
        memcpy(&w, &nan, 4);
        CV_BAD(15, w);                  /* min_opacity */
        memcpy(&w, &big, 4);
        CV_BAD(15, w);
    }
    /* voxel counts that disagree with the runs: one more or one fewer */
    CV_BAD(7, rd32(file, 28) + 1);
    CV_BAD(13, rd32(file, 52) - 1);
    /* run counts that disagree with the scanlines */
    CV_BAD(12, rd32(file, 48) + 2);
#undef CV_BAD
    /* run lengths that do not sum to ilen */
    memcpy(bad, file, len);
    bad[m.runs[0]] += 1;
    load_bad(dst.vpc, vpLoadClassifiedVolume, bad, len, VPERROR_BAD_FILE);
    memcpy(bad, file, len);
    bad[m.runs[2] + 1] = 200;
    load_bad(dst.vpc, vpLoadClassifiedVolume, bad, len, VPERROR_BAD_FILE);
    /* a scan offset that disagrees with the runs */
    memcpy(bad, file, len);
    wr32(bad, m.offs[1] + 8, rd32(file, m.offs[1] + 8) + 2);
    load_bad(dst.vpc, vpLoadClassifiedVolume, bad, len, VPERROR_BAD_FILE);
    memcpy(bad, file, len);
    wr32(bad, m.offs[2] + 12, rd32(file, m.offs[2] + 12) + 4);
    load_bad(dst.vpc, vpLoadClassifiedVolume, bad, len, VPERROR_BAD_FILE);
    /* a swapped file with a corrupt header is caught after swapping */
    {
        unsigned char *sw = cv_swapped(file, len);
        sw[4] = 0x40;                   /* xlen 0x40000005 */
        load_bad(dst.vpc, vpLoadClassifiedVolume, sw, len, VPERROR_BAD_FILE);
        free(sw);
    }
    free(bad);
    free(file);
    vol_free(&src);
    vol_free(&dst);
    mem_reset();
}

static void test_corrupt_vpc(void **state)
{
    Vol dst;
    vpContext *a;
    unsigned char *file, *bad;
    size_t len;
    (void)state;

    a = new_context();
    {
        static float t[256];
        assert_int_equal(vpSetVoxelSize(a, 2, 2, 1, 1), VP_OK);
        assert_int_equal(vpSetClassifierTable(a, 0, 1, t, sizeof t), VP_OK);
    }
    file = store_mem(a, vpStoreContext, &len);
    assert_int_equal(len, 24 + 2120 + 4 + 4 + 4 + 1024);
    bad = malloc(len);
    assert_non_null(bad);
    victim(&dst);
    /* header: magic (swapped too) is BAD_FILE, version and limits BAD_VALUE */
    memcpy(bad, file, len);
    wr32(bad, 0, 0x8F8F4F4F);
    load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_FILE);
    for (int w = 1; w < 6; w++) {
        memcpy(bad, file, len);
        wr32(bad, 4 * w, rd32(file, 4 * w) + 1);
        load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_VALUE);
    }
#define VPC_BAD32(off, value) do {                                         \
        memcpy(bad, file, len);                                            \
        wr32(bad, 24 + (off), (uint32_t)(value));                          \
        load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_FILE);      \
    } while (0)
#define VPC_BAD16(off, value) do {                                         \
        int16_t s_ = (int16_t)(value);                                     \
        memcpy(bad, file, len);                                            \
        memcpy(bad + 24 + (off), &s_, 2);                                  \
        load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_FILE);      \
    } while (0)
    VPC_BAD32(0, 5000);                 /* xlen */
    VPC_BAD16(14, 9);                   /* nvf */
    VPC_BAD16(16, 3);                   /* nsf > nvf */
    VPC_BAD16(18, 3);                   /* field size */
    VPC_BAD32(104, 7);                  /* num_clsfy_params */
    VPC_BAD32(108, 6);                  /* param_field */
    VPC_BAD32(208, 2);                  /* colour channels */
    VPC_BAD32(212, 0);                  /* shading mode */
    VPC_BAD16(244, 6);                  /* materials */
    VPC_BAD16(246, 6);                  /* colour field */
    VPC_BAD16(2000, 8);                 /* current matrix */
    VPC_BAD32(2008, 3);                 /* axis override */
    VPC_BAD32(2036, 17);                /* pixel type */
    VPC_BAD16(2098, 1);                 /* shadow light */
    VPC_BAD16(2048, -5);                /* hint */
    {
        double nan = NAN;
        memcpy(bad, file, len);
        memcpy(bad + 24 + 1608, &nan, 8);
        load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_FILE);
        memcpy(bad, file, len);
        memcpy(bad + 24 + 1616 + 40, &nan, 8);
        load_bad(dst.vpc, vpLoadContext, bad, len, VPERROR_BAD_FILE);
    }
    /* a table whose length is not the size the context declares */
    VPC_BAD32(2120 + 8, 1020);
    VPC_BAD32(2120, 64);
#undef VPC_BAD32
#undef VPC_BAD16
    free(bad);
    free(file);
    vpDestroyContext(a);
    vol_free(&dst);
    mem_reset();
}

/* Headers that announce far more than the file holds cost nothing. */
static void test_hostile_sizes(void **state)
{
    Vol dst;
    unsigned char rv[44 + 12];
    unsigned char cv[64 + 16];
    (void)state;

    victim(&dst);
    largest_block = 0;
    /* a 1024^3 x 2-byte raw volume (2 GiB), no data */
    memset(rv, 0, sizeof rv);
    wr32(rv, 0, VP_RVFILE_MAGIC);
    wr32(rv, 4, 1024);
    wr32(rv, 8, 1024);
    wr32(rv, 12, 1023);
    wr32(rv, 16, 2);
    wr32(rv, 20, 1);
    wr32(rv, 32, 2);
    wr32(rv, 36, 2048);
    wr32(rv, 40, 2048 * 1024);
    wr32(rv, 44, 2);
    wr32(rv, 52, 65535);
    load_bad(dst.vpc, vpLoadRawVolume, rv, sizeof rv, VPERROR_IO);
    /* a 1024^3 classified volume with every voxel kept, no data */
    memset(cv, 0, sizeof cv);
    wr32(cv, 0, VP_CVFILE_MAGIC);
    wr32(cv, 4, 1024);
    wr32(cv, 8, 1024);
    wr32(cv, 12, 1024);
    wr32(cv, 16, 2);
    wr32(cv, 20, 1);
    wr32(cv, 48, 1024u * 1024u * 1028u);
    wr32(cv, 52, 1024u * 1024u * 1024u);
    wr32(cv, 56, 1);
    wr32(cv, 64, 1);
    wr32(cv, 72, 255);
    load_bad(dst.vpc, vpLoadClassifiedVolume, cv, sizeof cv, VPERROR_IO);
    /* nothing near the announced gigabytes was allocated */
    assert_true(largest_block <= 64 << 20);
    vol_free(&dst);
    mem_reset();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rv_roundtrip),
        cmocka_unit_test(test_rv_swapped),
        cmocka_unit_test(test_rv_mmap),
        cmocka_unit_test(test_rv_brainsmall),
        cmocka_unit_test(test_cv_roundtrip),
        cmocka_unit_test(test_cv_subset_store),
        cmocka_unit_test(test_cv_store_errors),
        cmocka_unit_test(test_cv_brainsmall),
        cmocka_unit_test(test_cv_brainsmall_render),
        cmocka_unit_test(test_cv_swapped_small),
        cmocka_unit_test(test_vpc_roundtrip),
        cmocka_unit_test(test_vpc_callback_shading),
        cmocka_unit_test(test_truncated_files),
        cmocka_unit_test(test_truncated_brainsmall),
        cmocka_unit_test(test_corrupt_rv),
        cmocka_unit_test(test_corrupt_cv),
        cmocka_unit_test(test_corrupt_vpc),
        cmocka_unit_test(test_hostile_sizes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
