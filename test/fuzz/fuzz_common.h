/*
 * fuzz_common.h: helpers shared by the fuzz targets (test/fuzz/fuzz_*.c)
 * and by test/test_corpus.c, which includes the targets to replay the
 * seed corpus in "make check".
 *
 * A target reports a broken invariant through FZ_FAIL(what); by default
 * that prints and aborts (libFuzzer then saves the input).  test_corpus.c
 * defines FZ_FAIL before including the targets to count failures instead.
 */
#ifndef VP_FUZZ_COMMON_H
#define VP_FUZZ_COMMON_H

#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>
#include "volpack.h"

#include "fuzz_check.h"

/* Every result is VP_OK or a VolPack error code. */
static inline int fz_code_ok(vpResult r)
{
    return r == VP_OK ||
           (r >= VPERROR_FIRST && r <= VPERROR_NOT_IMPLEMENTED);
}

/* A call's result: a valid code, and recorded in the context if it is an
 * error (only the first error is kept, so the context must have been
 * clear: callers read vpGetError after every call). */
static inline void fz_result(vpContext *vpc, vpResult r, const char *what)
{
    vpResult e;
    if (!fz_code_ok(r))
        FZ_FAIL(what);
    e = vpGetError(vpc);
    /* as in VolPack 1.0, two results are returned without being recorded:
     * vpShadeTable's singular MODEL and a render's VPERROR_BAD_SHADOW */
    if (r != VP_OK && e != r &&
        !(e == VP_OK && (r == VPERROR_SINGULAR || r == VPERROR_BAD_SHADOW)))
        FZ_FAIL(what);
}

/* Blocks the library holds, counted through VP_LOG_ALLOC_FUNC and
 * VP_LOG_FREE_FUNC on every context made by fz_create(); arrays a loader
 * hands to the application are released with fz_free_handed().  After an
 * input, with every context destroyed, the count must be 0. */
static long fz_live;

static void fz_log_alloc(void *p, int size, char *use, int line, char *file,
                         void *client)
{
    (void)p; (void)size; (void)use; (void)line; (void)file; (void)client;
    fz_live++;
}

static void fz_log_free(void *p, void *client)
{
    (void)p; (void)client;
    fz_live--;
}

static inline vpContext *fz_create(void)
{
    vpContext *vpc = vpCreateContext();
    if (vpc != NULL) {
        (void)vpSetCallback(vpc, VP_LOG_ALLOC_FUNC, (void *)fz_log_alloc);
        (void)vpSetCallback(vpc, VP_LOG_FREE_FUNC, (void *)fz_log_free);
    }
    return vpc;
}

static inline void fz_free_handed(void *p)
{
    if (p != NULL) {
        fz_live--;
        free(p);
    }
}

/* An in-memory file holding data, positioned at 0; -1 on failure. */
static inline int fz_memfd(const uint8_t *data, size_t size)
{
    int fd = memfd_create("vpfuzz", 0);
    size_t done = 0;
    if (fd < 0)
        return -1;
    while (done < size) {
        ssize_t n = write(fd, data + done, size - done);
        if (n <= 0) {
            close(fd);
            return -1;
        }
        done += (size_t)n;
    }
    if (lseek(fd, 0, SEEK_SET) != 0) {
        close(fd);
        return -1;
    }
    return fd;
}

/* A VP_MMAP_FUNC that maps the whole file and answers base + offset; the
 * mappings are released by fz_unmap_all() once the context is gone. */
#define FZ_MAX_MAPS 16
static void *fz_maps[FZ_MAX_MAPS];
static size_t fz_map_len[FZ_MAX_MAPS];
static int fz_nmaps;

static void *fz_mmap(int fd, unsigned offset, void *client)
{
    struct stat st;
    void *p;
    (void)client;
    if (fz_nmaps >= FZ_MAX_MAPS || fstat(fd, &st) != 0 || st.st_size <= 0 ||
        (uint64_t)offset >= (uint64_t)st.st_size)
        return NULL;
    p = mmap(NULL, (size_t)st.st_size, PROT_READ | PROT_WRITE, MAP_PRIVATE,
             fd, 0);
    if (p == MAP_FAILED)
        return NULL;
    fz_maps[fz_nmaps] = p;
    fz_map_len[fz_nmaps++] = (size_t)st.st_size;
    return (unsigned char *)p + offset;
}

static inline int fz_is_mapped(const void *p)
{
    for (int i = 0; i < fz_nmaps; i++)
        if ((const unsigned char *)p >= (const unsigned char *)fz_maps[i] &&
            (const unsigned char *)p <
                (const unsigned char *)fz_maps[i] + fz_map_len[i])
            return 1;
    return 0;
}

static inline void fz_unmap_all(void)
{
    for (int i = 0; i < fz_nmaps; i++)
        munmap(fz_maps[i], fz_map_len[i]);
    fz_nmaps = 0;
}

/* Reads every byte of [p, p+n): a short mapping or a wild pointer faults
 * here, inside the fuzzer, instead of silently. */
static inline unsigned fz_touch(const void *p, size_t n)
{
    const volatile unsigned char *b = p;
    unsigned s = 0;
    for (size_t i = 0; i < n; i++)
        s += b[i];
    return s;
}

/* A classifier table for every parameter and a lookup shader when the
 * context's layout allows one (tables of at most 64K entries), so that a
 * loaded layout can be classified and rendered.  The tables are owned by
 * the caller (fz_tables). */
typedef struct {
    float *clsfy[VP_MAX_FIELDS];
    float *shade, *weight;
    unsigned char img[48 * 48 * 4], left[48 * 48 * 4], right[48 * 48 * 4];
} fz_tables;

static inline void fz_tables_free(fz_tables *t)
{
    for (int i = 0; i < VP_MAX_FIELDS; i++)
        free(t->clsfy[i]);
    free(t->shade);
    free(t->weight);
    memset(t, 0, sizeof(*t));
}

static inline void fz_setup_tables(vpContext *vpc, fz_tables *t,
                                   unsigned seed)
{
    int nvf = 0, nsf = 0, ncl = 0, sizes[VP_MAX_FIELDS], maxes[VP_MAX_FIELDS];
    if (vpGeti(vpc, VP_VOXEL_FIELD_COUNT, &nvf) != VP_OK ||
        vpGeti(vpc, VP_SHADE_FIELD_COUNT, &nsf) != VP_OK ||
        vpGeti(vpc, VP_CLASSIFY_FIELD_COUNT, &ncl) != VP_OK || nvf <= 0 ||
        nvf > VP_MAX_FIELDS ||
        vpGeti(vpc, VP_FIELD_SIZES, sizes) != VP_OK ||
        vpGeti(vpc, VP_FIELD_MAXES, maxes) != VP_OK) {
        (void)vpGetError(vpc);
        return;
    }
    for (int p = 0; p < ncl && p < nvf && p < VP_MAX_FIELDS; p++) {
        int f = nvf - ncl + p;        /* the last fields, increasing */
        if (f < 0 || maxes[f] < 0 || maxes[f] > 65535)
            continue;
        t->clsfy[p] = malloc(((size_t)maxes[f] + 1) * sizeof(float));
        if (t->clsfy[p] == NULL)
            continue;
        for (int i = 0; i <= maxes[f]; i++)
            t->clsfy[p][i] = (float)((i * 37u + seed) % 101u) / 100.0f;
        (void)vpSetClassifierTable(vpc, p, f, t->clsfy[p],
                                   (maxes[f] + 1) * (int)sizeof(float));
    }
    for (int f = 0; f < nsf && f < nvf; f++) {
        if (sizes[f] != 2 || maxes[f] < 0 || maxes[f] > 65535)
            continue;
        t->shade = malloc(((size_t)maxes[f] + 1) * sizeof(float));
        if (t->shade == NULL)
            break;
        (void)vpSetLookupShader(vpc, 1, 1, f, t->shade,
                                (maxes[f] + 1) * (int)sizeof(float), 0, NULL,
                                0);
        (void)vpShadeTable(vpc);
        break;
    }
    (void)vpSetImage(vpc, t->img, 48, 48, 48, VP_LUMINANCE);
    (void)vpGetError(vpc);
}

/* Renders in every way; each result must be a valid code. */
static inline void fz_render_all(vpContext *vpc, fz_tables *t)
{
    vpResult r;
    r = vpRenderClassifiedVolume(vpc);
    fz_result(vpc, r, "vpRenderClassifiedVolume");
    r = vpRenderStereo(vpc, t->left, t->right);
    fz_result(vpc, r, "vpRenderStereo");
    r = vpRenderRawVolume(vpc);
    fz_result(vpc, r, "vpRenderRawVolume");
    r = vpBruteForceRender(vpc);
    fz_result(vpc, r, "vpBruteForceRender");
}

#endif /* VP_FUZZ_COMMON_H */
