/*
 * fuzz_cv.c: vpLoadClassifiedVolume on arbitrary bytes (libFuzzer
 * target).
 *
 * An accepted volume is rendered (mono, stereo) with a shader made for
 * its layout, stored and reloaded (the reload must render the same
 * image), and loaded a second time over itself (the compatible-layout
 * path).  A refused file must leave a context holding a volume able to
 * render exactly what it rendered before.
 */
#include "fuzz_common.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

#define FZ_CV_RENDER_VOXELS (1 << 18)

/* A context with a small classified volume of its own. */
typedef struct {
    vpContext *vpc;
    unsigned char vox[6 * 5 * 4 * 4];
    float opac[256];
    float shade[VP_NORM_MAX + 1];
    unsigned char img[24 * 24], ref[24 * 24];
} fz_cv_prepared;

static int fz_cv_prepare(fz_cv_prepared *p)
{
    vpContext *c = p->vpc = fz_create();
    int i;
    if (c == NULL)
        return 0;
    for (i = 0; i < (int)sizeof(p->vox); i++)
        p->vox[i] = (unsigned char)(i * 53);
    for (i = 0; i < 256; i++)
        p->opac[i] = i / 255.0f;
    for (i = 0; i <= VP_NORM_MAX; i++)
        p->shade[i] = (float)(i % 200);
    if (vpSetVolumeSize(c, 6, 5, 4) || vpSetVoxelSize(c, 4, 2, 1, 1) ||
        vpSetVoxelField(c, 0, 2, 0, VP_NORM_MAX) ||
        vpSetVoxelField(c, 1, 1, 2, 255) ||
        vpSetRawVoxels(c, p->vox, sizeof(p->vox), 4, 24, 120) ||
        vpSetClassifierTable(c, 0, 1, p->opac, sizeof(p->opac)) ||
        vpClassifyVolume(c) ||
        vpSetLookupShader(c, 1, 1, 0, p->shade, sizeof(p->shade), 0, NULL,
                          0) ||
        vpSetImage(c, p->img, 24, 24, 24, VP_LUMINANCE) ||
        vpRotate(c, VP_Y_AXIS, 30) || vpRenderClassifiedVolume(c))
        return 0;
    memcpy(p->ref, p->img, sizeof(p->ref));
    return 1;
}

static void fz_cv_accepted(vpContext *vpc, const uint8_t *data, size_t size,
                           unsigned seed)
{
    int x = 0, y = 0, z = 0;
    fz_tables t;
    vpResult r;

    memset(&t, 0, sizeof(t));
    (void)vpGeti(vpc, VP_XLEN, &x);
    (void)vpGeti(vpc, VP_YLEN, &y);
    (void)vpGeti(vpc, VP_ZLEN, &z);
    fz_setup_tables(vpc, &t, seed);
    (void)vpRotate(vpc, (int)(seed % 3), (double)(seed % 360));
    (void)vpGetError(vpc);
    if ((long long)x * y * z <= FZ_CV_RENDER_VOXELS) {
        fz_render_all(vpc, &t);
        /* store, reload into a fresh context: the same image */
        r = vpRenderClassifiedVolume(vpc);
        (void)vpGetError(vpc);
        if (r == VP_OK) {
            unsigned char before[sizeof(t.img)];
            int fd = memfd_create("vpfuzz-cv", 0);
            memcpy(before, t.img, sizeof(before));
            if (fd >= 0) {
                r = vpStoreClassifiedVolume(vpc, fd);
                fz_result(vpc, r, "vpStoreClassifiedVolume");
                if (r == VP_OK) {
                    lseek(fd, 0, SEEK_SET);
                    r = vpLoadClassifiedVolume(vpc, fd);
                    FZ_CHECK(r == VP_OK, "a stored volume does not load");
                    r = vpRenderClassifiedVolume(vpc);
                    FZ_CHECK(r == VP_OK, "a reloaded volume does not render");
                    FZ_CHECK(memcmp(before, t.img, sizeof(before)) == 0,
                             "round trip changed the image");
                }
                close(fd);
            }
        }
    }
    /* the same file again, over its own layout */
    {
        int fd = fz_memfd(data, size);
        if (fd >= 0) {
            r = vpLoadClassifiedVolume(vpc, fd);
            close(fd);
            FZ_CHECK(r == VP_OK, "a file loaded once does not load twice");
        }
    }
    vpDestroyContext(vpc);
    fz_tables_free(&t);
}

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    unsigned seed = size > 0 ? data[size - 1] : 0;
    for (int pass = 0; pass < 2; pass++) {
        fz_cv_prepared *p = calloc(1, sizeof(*p));
        int fd = fz_memfd(data, size);
        vpResult r;
        if (p == NULL || fd < 0 || !fz_cv_prepare(p)) {
            if (p != NULL)
                vpDestroyContext(p->vpc);
            free(p);
            if (fd >= 0)
                close(fd);
            return 0;
        }
        if (pass)
            (void)vpSetCallback(p->vpc, VP_MMAP_FUNC, (void *)fz_mmap);
        r = vpLoadClassifiedVolume(p->vpc, fd);
        close(fd);
        fz_result(p->vpc, r, "vpLoadClassifiedVolume");
        if (r == VP_OK) {
            fz_cv_accepted(p->vpc, data, size, seed);
        } else {
            memset(p->img, 0, sizeof(p->img));
            r = vpRenderClassifiedVolume(p->vpc);
            FZ_CHECK(r == VP_OK && memcmp(p->img, p->ref, sizeof(p->ref)) == 0,
                     "a refused file changed the context");
            vpDestroyContext(p->vpc);
        }
        fz_unmap_all();
        free(p);
        FZ_CHECK(fz_live == 0, "the library leaked a block");
        fz_live = 0;
    }
    return 0;
}
