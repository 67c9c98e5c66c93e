/*
 * mkcorpus.c: writes the seed corpus test/corpus/ (run by build.sh
 * corpus; the files are kept in the tree, so this only needs to run when
 * the corpus is to be remade).
 *
 *   mkcorpus OUTDIR [VOLPACK_FILES_DIR]
 *
 * Seeds: small volumes stored by this library (.rv, .cv, .vpc, .oct) in
 * several layouts, byte-swapped copies, hand-made edge cases (every
 * header word at 0, 1, -1, huge; truncations at every section), and
 * files derived from the reference brainsmall files (headers with their
 * data cut short, prefixes) so that the real layouts are covered without
 * the 5 MB.  Render seeds (.rnd) are parameter bytes for fuzz_render.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "volpack.h"

static const char *outdir;
static int nfiles;
static long nbytes;

static void put(const char *name, const void *data, size_t n)
{
    char path[4096];
    FILE *f;
    snprintf(path, sizeof(path), "%s/%s", outdir, name);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(data, 1, n, f) != n || fclose(f) != 0) {
        fprintf(stderr, "mkcorpus: cannot write %s: %s\n", path,
                strerror(errno));
        exit(1);
    }
    nfiles++;
    nbytes += (long)n;
}

static unsigned char *slurp_fd(int fd, size_t *n)
{
    off_t len = lseek(fd, 0, SEEK_END);
    unsigned char *b = malloc(len > 0 ? (size_t)len : 1);
    if (b == NULL || pread(fd, b, (size_t)len, 0) != len)
        exit(1);
    *n = (size_t)len;
    return b;
}

static unsigned char *slurp(const char *path, size_t max, size_t *n)
{
    FILE *f = fopen(path, "rb");
    unsigned char *b;
    if (f == NULL)
        return NULL;
    b = malloc(max);
    *n = fread(b, 1, max, f);
    fclose(f);
    return b;
}

static uint32_t bswap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

/* A small scene: xl*yl*zl, 4-byte voxels (normal, density, gradient). */
static vpContext *scene(int xl, int yl, int zl, int nsf, unsigned char **vox,
                        float *dramp, float *gramp, float *shade)
{
    vpContext *c = vpCreateContext();
    size_t n = (size_t)xl * yl * zl;
    unsigned char *s = malloc(n);
    int dx[] = { 0, 50, 255 }, gx[] = { 0, 20, VP_GRAD_MAX };
    float dy[] = { 0.0f, 0.2f, 1.0f }, gy[] = { 0.3f, 1.0f, 1.0f };
    *vox = calloc(n, 4);
    for (size_t i = 0; i < n; i++)
        s[i] = (unsigned char)((i * 37) % 251 + (i % xl) * 3);
    vpSetVolumeSize(c, xl, yl, zl);
    vpSetVoxelSize(c, 4, 3, nsf, 2);
    vpSetVoxelField(c, 0, 2, 0, VP_NORM_MAX);
    vpSetVoxelField(c, 1, 1, 2, 255);
    vpSetVoxelField(c, 2, 1, 3, VP_GRAD_MAX);
    vpSetRawVoxels(c, *vox, (int)(n * 4), 4, 4 * xl, 4 * xl * yl);
    vpVolumeNormals(c, s, (int)n, 1, 2, 0);
    vpRamp(dramp, 4, 3, dx, dy);
    vpRamp(gramp, 4, 3, gx, gy);
    vpSetClassifierTable(c, 0, 1, dramp, 256 * 4);
    vpSetClassifierTable(c, 1, 2, gramp, (VP_GRAD_MAX + 1) * 4);
    vpSetd(c, VP_MIN_VOXEL_OPACITY, 0.05);
    vpClassifyVolume(c);
    vpSetLookupShader(c, 1, 1, 0, shade, (VP_NORM_MAX + 1) * 4, 0, NULL, 0);
    vpShadeTable(c);
    free(s);
    return c;
}

/* A context with small fields and tables (a .vpc of about 2.5 KB) and
 * settings away from the defaults. */
static vpContext *small_context(void)
{
    static float opac[32], shade[64 * 3 * 2], weight[16 * 2];
    vpContext *c = vpCreateContext();
    for (int i = 0; i < 32; i++)
        opac[i] = i / 31.0f;
    for (int i = 0; i < 64 * 3 * 2; i++)
        shade[i] = (float)(i % 255);
    for (int i = 0; i < 32; i++)
        weight[i] = 0.5f;
    vpSetVolumeSize(c, 6, 5, 4);
    vpSetVoxelSize(c, 4, 3, 2, 1);
    vpSetVoxelField(c, 0, 2, 0, 63);
    vpSetVoxelField(c, 1, 1, 2, 15);
    vpSetVoxelField(c, 2, 1, 3, 31);
    vpSetClassifierTable(c, 0, 2, opac, sizeof(opac));
    vpSetLookupShader(c, 3, 2, 0, shade, sizeof(shade), 1, weight,
                      sizeof(weight));
    vpSetMaterial(c, VP_MATERIAL1, VP_SPECULAR, VP_BOTH_SIDES, 0.9, 0.2, 0.1);
    vpSetLight(c, VP_LIGHT2, VP_DIRECTION, -1, 0.5, 0.25);
    vpEnable(c, VP_LIGHT2, 1);
    vpSetDepthCueing(c, 1.5, 0.7);
    vpEnable(c, VP_DEPTH_CUE, 1);
    vpSetd(c, VP_MAX_RAY_OPACITY, 0.9);
    vpSetd(c, VP_MIN_VOXEL_OPACITY, 0.1);
    vpRotate(c, VP_Y_AXIS, 33);
    vpSeti(c, VP_CONCAT_MODE, VP_CONCAT_LEFT);
    vpSeti(c, VP_INT_WIDTH_HINT, 40);
    vpSeti(c, VP_AXIS_OVERRIDE, VP_Y_AXIS);
    return c;
}

typedef vpResult (*store_fn)(vpContext *, int);

static unsigned char *stored(vpContext *c, store_fn f, size_t *n)
{
    int fd = memfd_create("mkcorpus", 0);
    unsigned char *b;
    if (fd < 0 || f(c, fd) != VP_OK) {
        fprintf(stderr, "mkcorpus: store failed\n");
        exit(1);
    }
    b = slurp_fd(fd, n);
    close(fd);
    return b;
}

/* name.ext plus mutations: swapped header words, each header word set to
 * special values, truncations. */
static void variants(const char *stem, const char *ext, const unsigned char *b,
                     size_t n, int hwords, int swap_all_words, int words)
{
    static const uint32_t specials[] = { 0, 0xFFFFFFFFu, 0x80000000u, 1025 };
    char name[256];
    unsigned char *m = malloc(n + 8);
    int w;
    size_t k;

    snprintf(name, sizeof(name), "%s%s", stem, ext);
    put(name, b, n);
    /* the other byte order: every 4-byte word of the header swapped */
    if (swap_all_words) {
        memcpy(m, b, n);
        for (w = 0; w < hwords && (size_t)(4 * w + 4) <= n; w++) {
            uint32_t v;
            memcpy(&v, m + 4 * w, 4);
            v = bswap32(v);
            memcpy(m + 4 * w, &v, 4);
        }
        snprintf(name, sizeof(name), "%s-swapped-header%s", stem, ext);
        put(name, m, n);
    }
    for (w = 1; words && w < hwords && (size_t)(4 * w + 4) <= n; w++)
        for (k = 0; k < sizeof(specials) / sizeof(specials[0]); k++) {
            memcpy(m, b, n);
            memcpy(m + 4 * w, &specials[k], 4);
            snprintf(name, sizeof(name), "%s-w%02d-%08x%s", stem, w,
                     (unsigned)specials[k], ext);
            put(name, m, n);
        }
    /* truncations: inside the header, at its end, in the data, one short */
    {
        size_t cuts[] = { 0, 3, 4, 20, (size_t)hwords * 4 - 1,
                          (size_t)hwords * 4, (size_t)hwords * 4 + 1,
                          n / 3, n / 2, n - 8, n - 1 };
        for (k = 0; k < sizeof(cuts) / sizeof(cuts[0]); k++) {
            if (cuts[k] >= n)
                continue;
            snprintf(name, sizeof(name), "%s-cut%06zu%s", stem, cuts[k], ext);
            put(name, b, cuts[k]);
        }
    }
    /* a byte flipped in the data, and trailing garbage */
    if (n > (size_t)hwords * 4 + 16) {
        memcpy(m, b, n);
        m[hwords * 4 + 5] ^= 0xFF;
        m[n - 3] ^= 0x5A;
        snprintf(name, sizeof(name), "%s-flipped%s", stem, ext);
        put(name, m, n);
        memcpy(m, b, n);
        memset(m + n, 0xEE, 8);
        snprintf(name, sizeof(name), "%s-trailing%s", stem, ext);
        put(name, m, n + 8);
    }
    free(m);
}

static void render_seeds(void)
{
    /* fuzz_render parameter bytes: a few hand-made starting points */
    unsigned char b[2048];
    unsigned s = 12345;
    int k, i;
    for (k = 0; k < 12; k++) {
        char name[64];
        for (i = 0; i < (int)sizeof(b); i++) {
            s = s * 1103515245u + 12345u;
            b[i] = (unsigned char)(s >> 16);
        }
        /* sensible sizes and layouts first */
        b[0] = (unsigned char)(4 + k); b[1] = 0;
        b[2] = (unsigned char)(3 + k % 5); b[3] = 0;
        b[4] = (unsigned char)(2 + k % 7); b[5] = 0;
        b[6] = 3; b[7] = 0;                 /* bpv 4 */
        b[8] = 2; b[9] = 0;                 /* 3 fields */
        snprintf(name, sizeof(name), "render-%02d.rnd", k);
        put(name, b, 64 + (size_t)k * 150);
    }
    memset(b, 0, sizeof(b));
    put("render-zeros.rnd", b, 512);
    memset(b, 0xFF, sizeof(b));
    put("render-ones.rnd", b, 512);
    put("render-empty.rnd", b, 0);
}

int main(int argc, char **argv)
{
    float dramp[256], gramp[VP_GRAD_MAX + 1], shade[VP_NORM_MAX + 1];
    unsigned char *vox, *b;
    size_t n;
    vpContext *c;

    if (argc < 2) {
        fprintf(stderr, "usage: mkcorpus OUTDIR [VOLPACK_FILES_DIR]\n");
        return 2;
    }
    outdir = argv[1];

    /* small volumes in a few shapes: tiny, thin, runs over 255 */
    {
        static const int dims[][4] = { { 5, 4, 3, 2 }, { 1, 1, 1, 2 },
                                       { 300, 2, 1, 1 }, { 2, 3, 17, 2 } };
        for (int d = 0; d < 4; d++) {
            char stem[64];
            c = scene(dims[d][0], dims[d][1], dims[d][2], dims[d][3], &vox,
                      dramp, gramp, shade);
            snprintf(stem, sizeof(stem), "small%d", d);
            b = stored(c, vpStoreRawVolume, &n);
            variants(stem, ".rv", b, n, 11 + 9, 1, d == 0);
            free(b);
            b = stored(c, vpStoreClassifiedVolume, &n);
            variants(stem, ".cv", b, n, 16 + 3 * dims[d][3], 1, d == 0);
            free(b);
            if (d == 0) {
                vpContext *v = small_context();
                b = stored(v, vpStoreContext, &n);
                vpDestroyContext(v);
                variants(stem, ".vpc", b, n, 6, 0, 1);
                /* every 8-byte field of the prefix as NaN, in turn */
                for (size_t off = 24; off + 8 <= 24 + 2120; off += 64) {
                    unsigned char *m = malloc(n);
                    char name[64];
                    uint64_t nan = 0x7FF8000000000001ull;
                    memcpy(m, b, n);
                    memcpy(m + off, &nan, 8);
                    snprintf(name, sizeof(name), "small0-nan%04zu.vpc", off);
                    put(name, m, n);
                    free(m);
                }
                free(b);
                if (vpCreateMinMaxOctree(c, 0, 2) == VP_OK) {
                    b = stored(c, vpStoreMinMaxOctree, &n);
                    variants(stem, ".oct", b, n, 14, 1, 1);
                    free(b);
                    vpDestroyMinMaxOctree(c);
                }
            }
            vpDestroyContext(c);
            free(vox);
        }
    }
    /* hand-made: magic only, both byte orders */
    {
        uint32_t m[4] = { VP_RVFILE_MAGIC, VP_CVFILE_MAGIC, VP_VPCFILE_MAGIC,
                          VP_OCTFILE_MAGIC };
        const char *ext[4] = { ".rv", ".cv", ".vpc", ".oct" };
        for (int k = 0; k < 4; k++) {
            char name[64];
            uint32_t s = bswap32(m[k]);
            snprintf(name, sizeof(name), "magic-only%s", ext[k]);
            put(name, &m[k], 4);
            snprintf(name, sizeof(name), "magic-swapped%s", ext[k]);
            put(name, &s, 4);
        }
        put("empty.rv", m, 0);
        put("empty.cv", m, 0);
        put("empty.vpc", m, 0);
        put("empty.oct", m, 0);
    }
    /* derived from the reference files: headers with short data */
    if (argc > 2) {
        char path[4096];
        static const size_t keep_rv[] = { 44, 80, 4096, 65536 };
        static const size_t keep_cv[] = { 64, 88, 4096, 32768, 131072 };
        static const size_t keep_oct[] = { 56, 80, 2048, 16384 };
        snprintf(path, sizeof(path), "%s/brainsmall.rv", argv[2]);
        if ((b = slurp(path, 65536, &n)) != NULL) {
            for (size_t k = 0; k < 4 && keep_rv[k] <= n; k++) {
                char name[64];
                snprintf(name, sizeof(name), "brainsmall-head%06zu.rv",
                         keep_rv[k]);
                put(name, b, keep_rv[k]);
            }
            /* the real header shrunk to a 4x4x4 volume of its data */
            {
                uint32_t h[20];
                unsigned char f[80 + 256];
                memcpy(h, b, 80);
                h[1] = h[2] = h[3] = 4;
                h[9] = 16; h[10] = 64;     /* xstride stays 4 */
                memcpy(f, h, 80);
                memcpy(f + 80, b + 80 + 60 * 512, 256);
                put("brainsmall-shrunk.rv", f, sizeof(f));
            }
            free(b);
        }
        snprintf(path, sizeof(path), "%s/brainsmall.cv", argv[2]);
        if ((b = slurp(path, 131072, &n)) != NULL) {
            for (size_t k = 0; k < 5 && keep_cv[k] <= n; k++) {
                char name[64];
                snprintf(name, sizeof(name), "brainsmall-head%06zu.cv",
                         keep_cv[k]);
                put(name, b, keep_cv[k]);
            }
            free(b);
        }
        snprintf(path, sizeof(path), "%s/brainsmall.oct", argv[2]);
        if ((b = slurp(path, 16384, &n)) != NULL) {
            for (size_t k = 0; k < 4 && keep_oct[k] <= n; k++) {
                char name[64];
                snprintf(name, sizeof(name), "brainsmall-head%06zu.oct",
                         keep_oct[k]);
                put(name, b, keep_oct[k]);
            }
            free(b);
        }
    }
    render_seeds();
    printf("mkcorpus: %d files, %ld bytes in %s\n", nfiles, nbytes, outdir);
    return 0;
}
