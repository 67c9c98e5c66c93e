/*
 * fuzz_vpc.c: vpLoadContext on arbitrary bytes (libFuzzer target).
 *
 * The file is loaded into a fresh context and into one that holds a
 * classified volume.  An accepted context hands its tables to the
 * application (freed here); it is then queried, given raw voxels of its
 * own layout (when small), classified with its own tables and rendered in
 * every way.  Every result must be a valid code; nothing may fault or
 * leak.  A refused file must leave the context as it was.
 */
#include "fuzz_common.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

#define FZ_VPC_VOXEL_BYTES (1 << 18)

static const int fz_vpc_iopts[] = {
    VP_XLEN, VP_YLEN, VP_ZLEN, VP_BYTES_PER_VOXEL, VP_VOXEL_FIELD_COUNT,
    VP_SHADE_FIELD_COUNT, VP_FIELD_SIZES, VP_FIELD_OFFSETS, VP_FIELD_MAXES,
    VP_CLASSIFY_FIELD_COUNT, VP_CLASSIFY_FIELDS, VP_CLASSIFY_TABLE_SIZES,
    VP_COLOR_CHANNELS, VP_SHADE_COLOR_SIZE, VP_MATERIAL_COUNT,
    VP_VIEW_AXIS, VP_INTERMEDIATE_WIDTH, VP_INTERMEDIATE_HEIGHT,
    VP_COMPOSITE_ORDER, VP_VIEW_X_SIZE, VP_MMOCTREE_THRESHOLDS,
    VP_SHADOW_WIDTH, VP_PIXEL_TYPE, VP_STEREO_MODE,
};

static void fz_vpc_accepted(vpContext *vpc, unsigned seed)
{
    void *tabs[2 + VP_MAX_FIELDS];
    int ncl = 0, bpv = 0, x = 0, y = 0, z = 0, iv[VP_MAX_FIELDS * 2];
    unsigned char *vox = NULL;
    fz_tables t;
    vpResult r;
    double d;

    memset(tabs, 0, sizeof(tabs));
    memset(&t, 0, sizeof(t));
    (void)vpGetp(vpc, VP_SHADE_COLOR_TABLE, &tabs[0]);
    (void)vpGetp(vpc, VP_SHADE_WEIGHT_TABLE, &tabs[1]);
    (void)vpGeti(vpc, VP_CLASSIFY_FIELD_COUNT, &ncl);
    FZ_CHECK(ncl >= 0 && ncl < VP_MAX_FIELDS, "classifier count");
    (void)vpGetp(vpc, VP_CLASSIFY_TABLES, &tabs[2]);
    for (size_t i = 0; i < sizeof(fz_vpc_iopts) / sizeof(int); i++) {
        r = vpGeti(vpc, fz_vpc_iopts[i], iv);
        fz_result(vpc, r, "vpGeti of a loaded context");
    }
    r = vpGetd(vpc, VP_MAX_RAY_OPACITY, &d);
    FZ_CHECK(r == VP_OK && d >= 0.0 && d <= 1.0, "max ray opacity");
    /* hints may ask for gigabytes legitimately: not what is tested here */
    (void)vpSeti(vpc, VP_INT_WIDTH_HINT, 0);
    (void)vpSeti(vpc, VP_INT_HEIGHT_HINT, 0);
    (void)vpSeti(vpc, VP_SHADOW_WIDTH_HINT, 0);
    (void)vpSeti(vpc, VP_SHADOW_HEIGHT_HINT, 0);
    r = vpShadeTable(vpc);
    /* a singular MODEL is returned without being recorded (as VolPack) */
    if (r == VPERROR_SINGULAR)
        FZ_CHECK(vpGetError(vpc) == VP_OK, "vpShadeTable recorded SINGULAR");
    else
        fz_result(vpc, r, "vpShadeTable of a loaded context");
    (void)vpGeti(vpc, VP_BYTES_PER_VOXEL, &bpv);
    (void)vpGeti(vpc, VP_XLEN, &x);
    (void)vpGeti(vpc, VP_YLEN, &y);
    (void)vpGeti(vpc, VP_ZLEN, &z);
    if (bpv > 0 && x > 0 && y > 0 && z > 0 &&
        (long long)bpv * x * y * z <= FZ_VPC_VOXEL_BYTES) {
        size_t n = (size_t)bpv * x * y * z;
        vox = malloc(n);
        if (vox != NULL) {
            for (size_t i = 0; i < n; i++)
                vox[i] = (unsigned char)(i * 131u + seed);
            (void)vpSetRawVoxels(vpc, vox, (int)n, bpv, bpv * x, bpv * x * y);
            r = vpClassifyVolume(vpc);
            fz_result(vpc, r, "vpClassifyVolume with the loaded tables");
        }
    }
    (void)vpSetImage(vpc, t.img, 32, 32, 32 * 4, VP_RGBA);
    (void)vpGetError(vpc);
    fz_render_all(vpc, &t);
    (void)vpSetImage(vpc, t.img, 32, 32, 32, VP_LUMINANCE);
    (void)vpGetError(vpc);
    fz_render_all(vpc, &t);
    {
        int fd = memfd_create("vpfuzz-vpc", 0);
        if (fd >= 0) {
            r = vpStoreContext(vpc, fd);
            fz_result(vpc, r, "vpStoreContext of a loaded context");
            if (r == VP_OK) {
                vpContext *c2 = fz_create();
                void *t2[2 + VP_MAX_FIELDS];
                int n2 = 0;
                memset(t2, 0, sizeof(t2));
                lseek(fd, 0, SEEK_SET);
                r = vpLoadContext(c2, fd);
                FZ_CHECK(r == VP_OK, "a stored context does not load");
                (void)vpGetp(c2, VP_SHADE_COLOR_TABLE, &t2[0]);
                (void)vpGetp(c2, VP_SHADE_WEIGHT_TABLE, &t2[1]);
                (void)vpGeti(c2, VP_CLASSIFY_FIELD_COUNT, &n2);
                (void)vpGetp(c2, VP_CLASSIFY_TABLES, &t2[2]);
                vpDestroyContext(c2);
                for (int i = 0; i < 2 + n2 && i < 2 + VP_MAX_FIELDS; i++)
                    fz_free_handed(t2[i]);
            }
            close(fd);
        }
    }
    vpDestroyContext(vpc);
    free(vox);
    for (int i = 0; i < 2 + ncl; i++)
        fz_free_handed(tabs[i]);
    fz_tables_free(&t);
}

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    static unsigned char vox[4 * 4 * 4 * 4];
    static float opac[256], shade[VP_NORM_MAX + 1];
    unsigned seed = size > 0 ? data[0] : 0;

    for (int pass = 0; pass < 2; pass++) {
        vpContext *vpc = fz_create();
        int fd = fz_memfd(data, size), xlen = -1, want = 0;
        vpResult r;
        if (vpc == NULL || fd < 0) {
            vpDestroyContext(vpc);
            if (fd >= 0)
                close(fd);
            return 0;
        }
        if (pass) {
            for (int i = 0; i < 256; i++)
                opac[i] = i / 255.0f;
            (void)vpSetVolumeSize(vpc, 4, 4, 4);
            (void)vpSetVoxelSize(vpc, 4, 2, 1, 1);
            (void)vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX);
            (void)vpSetVoxelField(vpc, 1, 1, 2, 255);
            (void)vpSetRawVoxels(vpc, vox, sizeof(vox), 4, 16, 64);
            (void)vpSetClassifierTable(vpc, 0, 1, opac, sizeof(opac));
            (void)vpClassifyVolume(vpc);
            (void)vpSetLookupShader(vpc, 1, 1, 0, shade, sizeof(shade), 0,
                                    NULL, 0);
            want = 4;
        }
        r = vpLoadContext(vpc, fd);
        close(fd);
        fz_result(vpc, r, "vpLoadContext");
        if (r == VP_OK) {
            fz_vpc_accepted(vpc, seed);
        } else {
            FZ_CHECK(vpGeti(vpc, VP_XLEN, &xlen) == VP_OK && xlen == want,
                     "a refused file changed the context");
            vpDestroyContext(vpc);
        }
        FZ_CHECK(fz_live == 0, "the library leaked a block");
        fz_live = 0;
    }
    return 0;
}
