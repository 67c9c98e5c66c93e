/*
 * volume.c: the raw volume layout (size, voxel fields, raw array), the
 * consistency checks VolPack 1.0 runs before each piece of work, and the
 * per-voxel helpers the classifier shares with the other stages.
 */
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "vp_internal.h"

vpResult vpSetVolumeSize(vpContext *vpc, int xlen, int ylen, int zlen)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* VolPack 1.0 accepts anything here; rejecting impossible sizes early
     * keeps later size arithmetic bounded.  0 stays legal: it means "not
     * set yet", as in a fresh context. */
    if (xlen < 0 || ylen < 0 || zlen < 0 || xlen > VP_MAX_VOLUME_DIM ||
        ylen > VP_MAX_VOLUME_DIM || zlen > VP_MAX_VOLUME_DIM)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->xlen = xlen;
    vpc->ylen = ylen;
    vpc->zlen = zlen;
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    vp_invalidate_view(vpc);
    return VP_OK;
}

vpResult vpSetVoxelSize(vpContext *vpc, int bytes_per_voxel,
                        int num_voxel_fields, int num_shade_fields,
                        int num_clsfy_fields)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (num_voxel_fields >= VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    if (num_clsfy_fields < 0 || num_clsfy_fields > num_voxel_fields ||
        num_shade_fields < 0 || num_shade_fields > num_voxel_fields)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->raw_bytes_per_voxel = bytes_per_voxel;
    vpc->num_voxel_fields = num_voxel_fields;
    vpc->num_shade_fields = num_shade_fields;
    vpc->num_clsfy_params = num_clsfy_fields;
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    return VP_OK;
}

vpResult vpSetVoxelField(vpContext *vpc, int field_num, int field_size,
                         int field_offset, int field_max)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (field_num < 0 || field_num >= vpc->num_voxel_fields)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (field_size != 1 && field_size != 2 && field_size != 4)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (field_offset < 0 || field_offset >= vpc->raw_bytes_per_voxel)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->field_size[field_num] = field_size;
    vpc->field_offset[field_num] = field_offset;
    vpc->field_max[field_num] = field_max;
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    return VP_OK;
}

vpResult vpSetRawVoxels(vpContext *vpc, void *raw_voxels, int raw_voxels_size,
                        int xstride, int ystride, int zstride)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vpc->raw_voxels = raw_voxels;
    vpc->raw_voxels_size = raw_voxels_size;
    vpc->xstride = xstride;
    vpc->ystride = ystride;
    vpc->zstride = zstride;
    /* Applications call this with size 0 to drop the raw array after
     * classifying; the classified volume must survive that (VolPack 1.0). */
    if (raw_voxels_size != 0)
        vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    return VP_OK;
}

vpResult vp_check_voxel_fields(vpContext *vpc)
{
    int bpv = vpc->raw_bytes_per_voxel;
    int end = 0;

    if (bpv <= 0 || vpc->num_voxel_fields <= 0 ||
        vpc->num_voxel_fields > VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_BAD_VOXEL);
    for (int f = 0; f < vpc->num_voxel_fields; f++) {
        int size = vpc->field_size[f], off = vpc->field_offset[f];
        if (size != 1 && size != 2 && size != 4)
            return vp_error(vpc, VPERROR_BAD_VOXEL);
        if (off < end || off > bpv - size)
            return vp_error(vpc, VPERROR_BAD_VOXEL);
        end = off + size;
    }
    return VP_OK;
}

vpResult vp_check_raw_volume(vpContext *vpc)
{
    vpResult r = vp_check_voxel_fields(vpc);
    uint64_t bytes;

    if (r != VP_OK)
        return r;
    /* vpSetVolumeSize keeps dimensions within VP_MAX_VOLUME_DIM; a loaded
     * file or a direct write might not. */
    if (vpc->xlen > VP_MAX_VOLUME_DIM || vpc->ylen > VP_MAX_VOLUME_DIM ||
        vpc->zlen > VP_MAX_VOLUME_DIM)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    if (vpc->xlen <= 0 || vpc->ylen <= 0 || vpc->zlen <= 0 ||
        vpc->raw_voxels == NULL || vpc->raw_voxels_size <= 0)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    /* In 64 bits: with dimensions up to 1024 and any int bpv the product
     * cannot wrap, where a 32-bit size_t could wrap onto a small size. */
    bytes = (uint64_t)vpc->raw_bytes_per_voxel * (uint64_t)vpc->xlen *
            (uint64_t)vpc->ylen * (uint64_t)vpc->zlen;
    if (bytes != (uint64_t)vpc->raw_voxels_size || bytes > SIZE_MAX)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    {
        /* VolPack trusts the strides; we make sure every voxel they
         * address lies inside the array (negative strides would start
         * before it), so no reader can run off the application's data */
        const int64_t lens[3] = { vpc->xlen, vpc->ylen, vpc->zlen };
        const int64_t strides[3] = { vpc->xstride, vpc->ystride,
                                     vpc->zstride };
        int64_t last = vpc->raw_bytes_per_voxel;
        int a;
        for (a = 0; a < 3; a++) {
            if (strides[a] < 0)
                return vp_error(vpc, VPERROR_BAD_VOLUME);
            last += (lens[a] - 1) * strides[a];
        }
        if (last > (int64_t)vpc->raw_voxels_size)
            return vp_error(vpc, VPERROR_BAD_VOLUME);
    }
    return VP_OK;
}

vpResult vp_check_classifier(vpContext *vpc)
{
    vpResult r = vp_check_voxel_fields(vpc);
    int nvf = vpc->num_voxel_fields;
    int last = -1;

    if (r != VP_OK)
        return r;
    if (vpc->num_shade_fields < 1 || vpc->num_shade_fields > nvf ||
        vpc->num_clsfy_params < 1 || vpc->num_clsfy_params > nvf)
        return vp_error(vpc, VPERROR_BAD_VOXEL);
    for (int p = 0; p < vpc->num_clsfy_params; p++) {
        int f = vpc->param_field[p];
        long long want;
        if (f < 0 || f >= nvf || f <= last)
            return vp_error(vpc, VPERROR_BAD_CLASSIFIER);
        /* A negative maximum would make the table empty and every lookup
         * out of bounds; VolPack 1.0 does not catch it. */
        if (vpc->clsfy_table[p] == NULL || vpc->field_max[f] < 0)
            return vp_error(vpc, VPERROR_BAD_CLASSIFIER);
        want = ((long long)vpc->field_max[f] + 1) * (long long)sizeof(float);
        if ((long long)vpc->clsfy_table_size[p] != want)
            return vp_error(vpc, VPERROR_BAD_CLASSIFIER);
        last = f;
    }
    return VP_OK;
}

vpResult vp_check_shader(vpContext *vpc)
{
    int nsf = vpc->num_shade_fields, nm = vpc->num_materials;
    int cf = vpc->color_field, wf = vpc->weight_field;
    long long want;

    if (vpc->shading_mode == VP_SHADE_CALLBACK)
        return VP_OK;
    if (cf < 0 || cf >= nsf || cf >= VP_MAX_FIELDS ||
        vpc->shade_color_table == NULL)
        return vp_error(vpc, VPERROR_BAD_SHADER);
    want = (long long)vpc->color_channels * (long long)sizeof(float) *
           ((long long)vpc->field_max[cf] + 1) * nm;
    if ((long long)vpc->shade_color_table_size != want ||
        vpc->field_size[cf] != 2)
        return vp_error(vpc, VPERROR_BAD_SHADER);
    if (nm > 1) {
        if (wf < 0 || wf >= vpc->num_voxel_fields || wf >= nsf ||
            wf >= VP_MAX_FIELDS || vpc->field_size[wf] != 1 ||
            vpc->shade_weight_table == NULL)
            return vp_error(vpc, VPERROR_BAD_SHADER);
        want = ((long long)vpc->field_max[wf] + 1) *
               (long long)sizeof(float) * nm;
        if ((long long)vpc->shade_weight_table_size != want)
            return vp_error(vpc, VPERROR_BAD_SHADER);
    }
    return VP_OK;
}

vpResult vp_check_image(vpContext *vpc)
{
    if (vpc->image == NULL || vpc->image_width <= 0 ||
        vpc->image_height <= 0)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    switch (vpc->pixel_type) {
    case VP_ALPHA:
        return VP_OK;
    case VP_LUMINANCE:
    case VP_LUMINANCEA:
        if (vpc->color_channels != 1)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        return VP_OK;
    case VP_RGB:
    case VP_BGR:
    case VP_RGBA:
    case VP_ABGR:
        if (vpc->color_channels != 3)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        return VP_OK;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
}

unsigned vp_field_value(const unsigned char *p, int size)
{
    /* memcpy because voxel fields are not necessarily aligned. */
    switch (size) {
    case 1:
        return p[0];
    case 2: {
        uint16_t v;
        memcpy(&v, p, sizeof v);
        return v;
    }
    case 4: {
        uint32_t v;
        memcpy(&v, p, sizeof v);
        return v;
    }
    default:
        return 0;
    }
}

double vp_voxel_opacity(const vpContext *vpc, const unsigned char *voxel)
{
    /* The product is formed in float, as VolPack 1.0 does, so the kept set
     * and the opacity bytes agree with its classified files bit for bit.
     * Values above field_max are clamped rather than read past the table:
     * the raw data is the application's and may break its own promise. */
    float opacity = 1.0f;

    for (int p = 0; p < vpc->num_clsfy_params; p++) {
        int f = vpc->param_field[p];
        unsigned v = vp_field_value(voxel + vpc->field_offset[f],
                                    vpc->field_size[f]);
        if (v > (unsigned)vpc->field_max[f])
            v = (unsigned)vpc->field_max[f];
        opacity *= vpc->clsfy_table[p][v];
    }
    return opacity;
}

int vp_rle_bytes_per_voxel(const vpContext *vpc)
{
    int end = 0, largest = 1, bytes;

    for (int f = 0; f < vpc->num_shade_fields && f < VP_MAX_FIELDS; f++) {
        if (vpc->field_offset[f] + vpc->field_size[f] > end)
            end = vpc->field_offset[f] + vpc->field_size[f];
        if (vpc->field_size[f] > largest)
            largest = vpc->field_size[f];
    }
    /* The opacity byte follows the shading fields; rounding up to the
     * largest field keeps records aligned for that field size. */
    bytes = end + 1;
    return (bytes + largest - 1) / largest * largest;
}

size_t vp_size_mul(size_t a, size_t b)
{
    if (a != 0 && b > SIZE_MAX / a)
        return SIZE_MAX;
    return a * b;
}

size_t vp_size_add(size_t a, size_t b)
{
    return b > SIZE_MAX - a ? SIZE_MAX : a + b;
}

size_t vp_voxel_count(int xlen, int ylen, int zlen)
{
    if (xlen <= 0 || ylen <= 0 || zlen <= 0)
        return 0;
    return vp_size_mul(vp_size_mul((size_t)xlen, (size_t)ylen),
                       (size_t)zlen);
}

void vp_progress_begin(vpContext *vpc, vpProgress *pg, size_t total)
{
    pg->vpc = vpc;
    pg->total = total;
    pg->percent = 0;
    vp_status(vpc, 0.0);
}

void vp_progress_update(vpProgress *pg, size_t done)
{
    unsigned percent;

    /* the end is reported by vp_progress_end alone, so 1.0 comes once
     * and only when the work really is complete */
    if (done >= pg->total)
        return;
    /* in double: done * 100 could wrap a 32-bit size_t */
    percent = (unsigned)((double)done * 100.0 / (double)pg->total);
    if (percent > pg->percent) {
        pg->percent = percent;
        vp_status(pg->vpc, (double)done / (double)pg->total);
    }
}

void vp_progress_end(vpProgress *pg)
{
    vp_status(pg->vpc, 1.0);
}

void vp_advise_large(void *p, size_t n)
{
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    /* A page fault costs ~12 us on the virtual machines this runs on,
     * more than classifying a thousand voxels, and a run-length copy of a
     * big volume is written once into fresh memory: with transparent huge
     * pages it faults once per 2 MiB instead of once per 4 KiB.  Advice
     * only, for the whole 2 MiB pages inside the block; a refusal (no THP,
     * other kernels) changes nothing. */
    const uintptr_t huge = (uintptr_t)2 << 20;
    uintptr_t a, e;

    if (p == NULL || n < 4 * huge)
        return;
    a = ((uintptr_t)p + huge - 1) & ~(huge - 1);
    e = ((uintptr_t)p + n) & ~(huge - 1);
    if (e > a)
        (void)madvise((void *)a, e - a, MADV_HUGEPAGE);
#else
    (void)p;
    (void)n;
#endif
}
