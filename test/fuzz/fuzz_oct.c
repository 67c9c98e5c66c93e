/*
 * fuzz_oct.c: vpLoadMinMaxOctree on arbitrary bytes (libFuzzer target),
 * loaded over the layout of the corpus' small0 scene (5x4x3, two one-byte
 * classifier fields) and over a fresh context.  An accepted octree gives
 * a mask, a raw render through it and a store; a refused file leaves no
 * octree.  Nothing the library allocates may outlive the context.
 */
#include "fuzz_common.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    static unsigned char vox[5 * 4 * 3 * 4];
    static float dr[256], gr[VP_GRAD_MAX + 1];
    for (int pass = 0; pass < 2; pass++) {
        vpContext *vpc = fz_create();
        int fd = fz_memfd(data, size), sz = -1;
        vpResult r;
        FZ_CHECK(vpc != NULL && fd >= 0, "setup");
        if (pass) {
            (void)vpSetVolumeSize(vpc, 5, 4, 3);
            (void)vpSetVoxelSize(vpc, 4, 3, 2, 2);
            (void)vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX);
            (void)vpSetVoxelField(vpc, 1, 1, 2, 255);
            (void)vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX);
            (void)vpSetRawVoxels(vpc, vox, sizeof(vox), 4, 20, 80);
            (void)vpSetClassifierTable(vpc, 0, 1, dr, sizeof(dr));
            (void)vpSetClassifierTable(vpc, 1, 2, gr, sizeof(gr));
        }
        r = vpLoadMinMaxOctree(vpc, fd);
        close(fd);
        fz_result(vpc, r, "vpLoadMinMaxOctree");
        if (r == VP_OK) {
            unsigned char mask[5 * 4 * 3];
            fz_tables t;
            memset(&t, 0, sizeof(t));
            r = vpOctreeMask(vpc, mask, sizeof(mask), 3);
            fz_result(vpc, r, "vpOctreeMask");
            (void)vpSetImage(vpc, t.img, 24, 24, 24, VP_LUMINANCE);
            r = vpRenderRawVolume(vpc);
            fz_result(vpc, r, "vpRenderRawVolume with a loaded octree");
            fd = memfd_create("corpus-oct", 0);
            r = vpStoreMinMaxOctree(vpc, fd);
            fz_result(vpc, r, "vpStoreMinMaxOctree");
            close(fd);
            vpDestroyContext(vpc);
            FZ_CHECK(fz_live == 0, "the library leaked a block");
            fz_live = 0;
            continue;
        } else {
            FZ_CHECK(vpGeti(vpc, VP_MMOCTREE_SIZE, &sz) == VP_OK && sz == 0,
                     "a refused octree file left an octree");
        }
        vpDestroyContext(vpc);
        FZ_CHECK(fz_live == 0, "the library leaked a block");
        fz_live = 0;
    }
    return 0;
}
