/*
 * fuzz_rv.c: vpLoadRawVolume on arbitrary bytes (libFuzzer target).
 *
 * Each input is loaded twice, by reading and through VP_MMAP_FUNC.  An
 * accepted volume must be readable in full, classify and render (with
 * tables made for its layout), and survive a store/load round trip
 * byte for byte.  A refused one must leave a prepared context as it was.
 */
#include "fuzz_common.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

/* Volumes this small are also classified and rendered. */
#define FZ_RV_RENDER_VOXELS (1 << 16)

static void fz_rv_accepted(vpContext *vpc, int mapped, unsigned seed)
{
    void *raw = NULL;
    int size = 0, x = 0, y = 0, z = 0;
    fz_tables t;

    memset(&t, 0, sizeof(t));
    FZ_CHECK(vpGetp(vpc, VP_VOXEL_DATA, &raw) == VP_OK && raw != NULL,
             "loaded volume without voxels");
    FZ_CHECK(vpGeti(vpc, VP_VOXEL_DATA_SIZE, &size) == VP_OK && size > 0,
             "loaded volume without a size");
    /* a byte-swapped file is read even with VP_MMAP_FUNC set */
    mapped = mapped && fz_is_mapped(raw);
    (void)fz_touch(raw, (size_t)size);
    (void)vpGeti(vpc, VP_XLEN, &x);
    (void)vpGeti(vpc, VP_YLEN, &y);
    (void)vpGeti(vpc, VP_ZLEN, &z);
    /* store, reload, compare */
    {
        int fd = memfd_create("vpfuzz-rv", 0);
        if (fd >= 0) {
            vpResult r = vpStoreRawVolume(vpc, fd);
            fz_result(vpc, r, "vpStoreRawVolume of a loaded volume");
            if (r == VP_OK) {
                vpContext *c2 = fz_create();
                void *raw2 = NULL;
                int size2 = 0;
                FZ_CHECK(c2 != NULL, "vpCreateContext");
                lseek(fd, 0, SEEK_SET);
                r = vpLoadRawVolume(c2, fd);
                FZ_CHECK(r == VP_OK, "a stored volume does not load");
                (void)vpGetp(c2, VP_VOXEL_DATA, &raw2);
                (void)vpGeti(c2, VP_VOXEL_DATA_SIZE, &size2);
                FZ_CHECK(size2 == size && memcmp(raw, raw2, (size_t)size) == 0,
                         "round trip changed the voxels");
                vpDestroyContext(c2);
                fz_free_handed(raw2);
            }
            close(fd);
        }
    }
    if ((long long)x * y * z <= FZ_RV_RENDER_VOXELS) {
        vpResult r;
        fz_setup_tables(vpc, &t, seed);
        r = vpClassifyVolume(vpc);
        fz_result(vpc, r, "vpClassifyVolume of a loaded volume");
        (void)vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.1);
        (void)vpGetError(vpc);
        fz_render_all(vpc, &t);
        r = vpCreateMinMaxOctree(vpc, 0, 2);
        fz_result(vpc, r, "vpCreateMinMaxOctree");
        if (r == VP_OK) {
            r = vpRenderRawVolume(vpc);
            fz_result(vpc, r, "vpRenderRawVolume with an octree");
        }
        r = vpTranspose(vpc, (int)(seed % 3));
        fz_result(vpc, r, "vpTranspose");
    }
    vpDestroyContext(vpc);
    if (!mapped)
        fz_free_handed(raw);
    fz_tables_free(&t);
}

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    unsigned seed = size > 0 ? data[size - 1] : 0;
    for (int mapped = 0; mapped < 2; mapped++) {
        vpContext *vpc = fz_create();
        int fd = fz_memfd(data, size);
        vpResult r;
        if (vpc == NULL || fd < 0) {
            vpDestroyContext(vpc);
            if (fd >= 0)
                close(fd);
            return 0;
        }
        if (mapped)
            (void)vpSetCallback(vpc, VP_MMAP_FUNC, (void *)fz_mmap);
        r = vpLoadRawVolume(vpc, fd);
        close(fd);
        fz_result(vpc, r, "vpLoadRawVolume");
        if (r == VP_OK) {
            fz_rv_accepted(vpc, mapped, seed);
        } else {
            int x = -1;
            FZ_CHECK(vpGeti(vpc, VP_XLEN, &x) == VP_OK && x == 0,
                     "a refused file changed the context");
            vpDestroyContext(vpc);
        }
        fz_unmap_all();
        FZ_CHECK(fz_live == 0, "the library leaked a block");
        fz_live = 0;
    }
    return 0;
}
