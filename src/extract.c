/*
 * extract.c: vpExtract (one field of a box of the raw or the classified
 * volume) and vpTranspose (reorder the raw array in place).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "vp_internal.h"


static unsigned char ext_byte(double x)
{
    if (!(x > 0.0))
        return 0;
    if (x >= 255.0)
        return 255;
    return (unsigned char)(int)x;
}

/* 1 if every voxel the raw strides address lies inside the raw array. */
static int raw_in_bounds(const vpContext *vpc)
{
    const long long lens[3] = { vpc->xlen, vpc->ylen, vpc->zlen };
    const long long st[3] = { vpc->xstride, vpc->ystride, vpc->zstride };
    long long lo = 0, hi = 0;
    int a;
    for (a = 0; a < 3; a++) {
        long long span = (lens[a] - 1) * st[a];
        if (span < 0) lo += span; else hi += span;
    }
    return lo >= 0 && hi + vpc->raw_bytes_per_voxel <=
                          (long long)vpc->raw_voxels_size;
}

/* Opacity byte of a raw voxel: the classifier's float product times 255,
 * truncated and clamped (min_opacity is not applied). */
static unsigned char raw_opacity_byte(const vpContext *vpc,
                                      const unsigned char *vox)
{
    float q = 255.0f * (float)vp_voxel_opacity(vpc, vox);
    if (!(q > 0.0f))
        return 0;
    if (q >= 255.0f)
        return 255;
    return (unsigned char)(int)q;
}

/* Shaded colour of a raw voxel (not premultiplied, no depth cue). */
static void raw_color(const vpContext *vpc, const unsigned char *vox,
                      unsigned char *out)
{
    float s[3] = { 0.0f, 0.0f, 0.0f };
    int c;
    vp_shade_raw_voxel(vpc, vox, s);
    for (c = 0; c < vpc->color_channels; c++)
        out[c] = ext_byte(s[c]);
}

/* The destination of box voxel (x,y,z), as a byte offset into dst. */
typedef struct {
    unsigned char *dst;
    int x0, y0, z0;
    ptrdiff_t xs, ys, zs;
    int fsize;
} Dest;

static inline unsigned char *dest_at(const Dest *d, int x, int y, int z)
{
    return d->dst + (ptrdiff_t)(x - d->x0) * d->xs +
           (ptrdiff_t)(y - d->y0) * d->ys + (ptrdiff_t)(z - d->z0) * d->zs;
}

/* 1 if every element the destination strides address lies inside
 * dst[0 .. size). */
static int dest_in_bounds(const Dest *d, const long long n[3], size_t size)
{
    const long long st[3] = { d->xs, d->ys, d->zs };
    long long lo = 0, hi = 0;
    int a;
    for (a = 0; a < 3; a++) {
        long long span;
        /* (no buffer of an int size spans more than 2^31 bytes; the
         * bound keeps the sums below from overflowing) */
        if (n[a] > 1 && (st[a] > (1LL << 31) || st[a] < -(1LL << 31) ||
                         n[a] > (1LL << 31)))
            return 0;
        span = (n[a] - 1) * st[a];
        if (span < 0) lo += span; else hi += span;
    }
    return lo >= 0 && hi + d->fsize <= (long long)size;
}

vpResult vpExtract(vpContext *vpc, int volume_type, int x0, int y0, int z0,
                   int x1, int y1, int z1, int field, void *dst,
                   int dst_size, int dst_xstride, int dst_ystride,
                   int dst_zstride)
{
    vpResult r;
    int classified, axis = -1, fsize, x, y, z;
    int xlen, ylen, zlen;
    long long n[3];
    uint64_t count;
    Dest d;
    const vpRLE *rle = NULL;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    switch (volume_type) {
    case VP_RAW_VOLUME: classified = 0; break;
    case VP_CLASSIFIED_VOLUME: classified = 1; break;
    case VP_CLX_VOLUME: classified = 1; axis = VP_X_AXIS; break;
    case VP_CLY_VOLUME: classified = 1; axis = VP_Y_AXIS; break;
    case VP_CLZ_VOLUME: classified = 1; axis = VP_Z_AXIS; break;
    default: return vp_error(vpc, VPERROR_BAD_OPTION);
    }

    if (!classified) {
        if ((r = vp_check_raw_volume(vpc)) != VP_OK)
            return r;
        if (!raw_in_bounds(vpc))
            return vp_error(vpc, VPERROR_BAD_VOLUME);
        xlen = vpc->xlen;
        ylen = vpc->ylen;
        zlen = vpc->zlen;
    } else {
        const vpClassified *cv = vpc->cv;
        if ((r = vp_check_voxel_fields(vpc)) != VP_OK)
            return r;
        if (cv == NULL || cv->xlen <= 0 || cv->ylen <= 0 || cv->zlen <= 0 ||
            cv->rle_bpv <= 0)
            return vp_error(vpc, VPERROR_BAD_VOLUME);
        xlen = cv->xlen;
        ylen = cv->ylen;
        zlen = cv->zlen;
    }

    /* the box (inclusive) */
    if (x0 < 0 || y0 < 0 || z0 < 0 || x1 >= xlen || y1 >= ylen ||
        z1 >= zlen || x0 > x1 || y0 > y1 || z0 > z1)
        return vp_error(vpc, VPERROR_BAD_VALUE);

    /* the field */
    if (field == VP_OPACITY_FIELD || field == VP_CORRECTED_OPAC_FIELD) {
        fsize = 1;
    } else if (field == VP_COLOR_FIELD) {
        if (classified)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        fsize = vpc->color_channels;
    } else if (field >= 0 && field < vpc->num_voxel_fields &&
               (!classified || field < vpc->num_shade_fields)) {
        fsize = vpc->field_size[field];
        /* a classified record holds the first rle_bpv-1 raw bytes */
        if (classified &&
            vpc->field_offset[field] + fsize > vpc->cv->rle_bpv - 1)
            return vp_error(vpc, VPERROR_BAD_VALUE);
    } else {
        return vp_error(vpc, VPERROR_BAD_VALUE);
    }

    /* the destination */
    n[0] = (long long)x1 - x0 + 1;
    n[1] = (long long)y1 - y0 + 1;
    n[2] = (long long)z1 - z0 + 1;
    count = (uint64_t)n[0] * (uint64_t)n[1] * (uint64_t)n[2];
    d.dst = dst;
    d.x0 = x0;
    d.y0 = y0;
    d.z0 = z0;
    d.xs = dst_xstride;
    d.ys = dst_ystride;
    d.zs = dst_zstride;
    d.fsize = fsize;
    if (dst == NULL || dst_size < 0 ||
        (uint64_t)dst_size != count * (uint64_t)fsize ||
        !dest_in_bounds(&d, n, (size_t)dst_size))
        return vp_error(vpc, VPERROR_BAD_SIZE);

    /* what the special fields need */
    if (field == VP_OPACITY_FIELD || field == VP_CORRECTED_OPAC_FIELD) {
        if (!classified && (r = vp_check_classifier(vpc)) != VP_OK)
            return r;
    }
    if (field == VP_COLOR_FIELD) {
        if ((r = vp_check_shader(vpc)) != VP_OK)
            return r;
        if (vpc->shading_mode == VP_SHADE_CALLBACK &&
            (vpc->color_channels == 1 ? vpc->gray_shade_func == NULL
                                      : vpc->rgb_shade_func == NULL))
            return vp_error(vpc, VPERROR_BAD_SHADER);
    }
    if (field == VP_CORRECTED_OPAC_FIELD) {
        /* the correction depends on the view: factor it (SINGULAR, for
         * one, while no image size is set) */
        if ((r = vp_update_view(vpc)) != VP_OK)
            return r;
    }

    if (!classified) {
        const unsigned char *raw = vpc->raw_voxels;
        const int off = field >= 0 ? vpc->field_offset[field] : 0;
        for (z = z0; z <= z1; z++)
            for (y = y0; y <= y1; y++)
                for (x = x0; x <= x1; x++) {
                    const unsigned char *v = raw +
                        (ptrdiff_t)x * vpc->xstride +
                        (ptrdiff_t)y * vpc->ystride +
                        (ptrdiff_t)z * vpc->zstride;
                    unsigned char *o = dest_at(&d, x, y, z);
                    if (field >= 0) {
                        memcpy(o, v + off, (size_t)fsize);
                    } else if (field == VP_OPACITY_FIELD) {
                        o[0] = raw_opacity_byte(vpc, v);
                    } else if (field == VP_CORRECTED_OPAC_FIELD) {
                        o[0] = ext_byte(255.0 * vpc->view.opac_correct[
                                   raw_opacity_byte(vpc, v)]);
                    } else {
                        raw_color(vpc, v, o);
                    }
                }
        return VP_OK;
    }

    /* Classified: pick a copy.  VP_CLASSIFIED_VOLUME takes one that
     * exists (X, then Y, then Z), else builds one. */
    if (axis < 0) {
        int a;
        for (a = VP_X_AXIS; a <= VP_Z_AXIS && axis < 0; a++)
            if (vpc->cv->axis[a] != NULL && !vpc->skip_rle[a])
                axis = a;
        for (a = VP_Z_AXIS; a >= VP_X_AXIS && axis < 0; a--)
            if (!vpc->skip_rle[a])
                axis = a;
        if (axis < 0)
            return vp_error(vpc, VPERROR_BAD_VOLUME);
    }
    rle = vp_rle_axis(vpc, axis, &r);
    if (rle == NULL)
        return vp_error(vpc, r);

    {
        const int bpv = vpc->cv->rle_bpv;
        const int *pm = vp_axis_perm[axis];
        const int lo[3] = { x0, y0, z0 }, hi[3] = { x1, y1, z1 };
        const int off = field >= 0 ? vpc->field_offset[field] : 0;
        int i, j, k, c[3];

        /* transparent voxels are not stored: they read as 0 */
        for (z = z0; z <= z1; z++)
            for (y = y0; y <= y1; y++)
                for (x = x0; x <= x1; x++)
                    memset(dest_at(&d, x, y, z), 0, (size_t)fsize);
        for (k = lo[pm[2]]; k <= hi[pm[2]]; k++) {
            for (j = lo[pm[1]]; j <= hi[pm[1]]; j++) {
                const size_t s = (size_t)k * rle->jlen + j;
                const unsigned char *run = rle->runs + rle->scan_run[s];
                const unsigned char *end = rle->runs + rle->scan_run[s + 1];
                const unsigned char *rec = rle->data +
                                           rle->scan_data[s] * (size_t)bpv;
                const unsigned char *rec_end = rle->data +
                    rle->scan_data[s + 1] * (size_t)bpv;
                int nz = 0;
                i = 0;
                c[pm[1]] = j;
                c[pm[2]] = k;
                while (run < end && i < rle->ilen) {
                    int len = *run++, q;
                    if (!nz) {
                        i += len;
                    } else {
                        for (q = 0; q < len && i < rle->ilen &&
                                    rec < rec_end; q++, i++, rec += bpv) {
                            unsigned char *o;
                            if (i < lo[pm[0]] || i > hi[pm[0]])
                                continue;
                            c[pm[0]] = i;
                            o = dest_at(&d, c[0], c[1], c[2]);
                            if (field >= 0)
                                memcpy(o, rec + off, (size_t)fsize);
                            else if (field == VP_OPACITY_FIELD)
                                o[0] = rec[bpv - 1];
                            else
                                o[0] = ext_byte(255.0 * vpc->view.opac_correct[
                                                    rec[bpv - 1]]);
                        }
                    }
                    nz ^= 1;
                }
            }
        }
    }
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * vpTranspose: after the call kaxis has the largest stride and the i
 * axis of that principal view is contiguous (VolPack 1.0's behaviour;
 * its man page says the opposite).
 * ------------------------------------------------------------------- */

vpResult vpTranspose(vpContext *vpc, int kaxis)
{
    vpResult r;
    int lens[3], old[3], nst[3], i, j, k;
    const int *pm;
    size_t bytes, bpv;
    unsigned char *tmp, *raw;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK)
        return r;
    if (kaxis != VP_X_AXIS && kaxis != VP_Y_AXIS && kaxis != VP_Z_AXIS)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (!raw_in_bounds(vpc))
        return vp_error(vpc, VPERROR_BAD_VOLUME);

    lens[0] = vpc->xlen;
    lens[1] = vpc->ylen;
    lens[2] = vpc->zlen;
    old[0] = vpc->xstride;
    old[1] = vpc->ystride;
    old[2] = vpc->zstride;
    pm = vp_axis_perm[kaxis];
    bpv = (size_t)vpc->raw_bytes_per_voxel;
    /* new layout: i fastest, then j, then k, packed */
    nst[pm[0]] = (int)bpv;
    nst[pm[1]] = (int)(bpv * (size_t)lens[pm[0]]);
    nst[pm[2]] = (int)(bpv * (size_t)lens[pm[0]] * (size_t)lens[pm[1]]);
    if (nst[0] == old[0] && nst[1] == old[1] && nst[2] == old[2])
        return VP_OK;           /* already in that order */

    bytes = (size_t)vpc->raw_voxels_size;
    tmp = vp_alloc(vpc, bytes, "vpTranspose copy");
    if (tmp == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);   /* volume untouched */
    raw = vpc->raw_voxels;
    memcpy(tmp, raw, bytes);
    {
        const ptrdiff_t si = old[pm[0]], sj = old[pm[1]], sk = old[pm[2]];
        unsigned char *out = raw;
        for (k = 0; k < lens[pm[2]]; k++)
            for (j = 0; j < lens[pm[1]]; j++) {
                const unsigned char *in = tmp + (ptrdiff_t)k * sk +
                                          (ptrdiff_t)j * sj;
                for (i = 0; i < lens[pm[0]]; i++, in += si, out += bpv)
                    memcpy(out, in, bpv);
            }
    }
    vp_free(vpc, tmp);
    vpc->xstride = nst[0];
    vpc->ystride = nst[1];
    vpc->zstride = nst[2];
    /* the voxel values are unchanged: the classified volume stays valid */
    return VP_OK;
}
