/*
 * brute.c: vpBruteForceRender, the slow reference renderer, and
 * vpGetImage, which copies out the intermediate image.
 *
 * The brute-force renderer shares only the factorization (vpView) with
 * the fast path.  It has no run-length volume, no coherence and no early
 * ray termination: every slice classifies the raw voxels with the
 * classifier tables, corrects the opacities for the view, shades every
 * voxel (lookup tables or callback), applies the exact per-voxel depth
 * cue, premultiplies, resamples the slice with the four bilinear weights
 * into a dense (icount+1) x (jcount+1) array and composites that array
 * "over" the intermediate image with the min_opacity test.  A plain
 * floating-point bilinear warp (no weight quantization) then makes the
 * final image.  It is the reference the fast renderer is tested against.
 */
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "vp_internal.h"


/* Output conversion of the final warp: truncation, clamped to 0..255. */
static unsigned char brute_byte(double x)
{
    if (!(x > 0.0))
        return 0;               /* also NaN */
    if (x >= 255.0)
        return 255;
    return (unsigned char)(int)x;
}

/* 1 if every voxel the strides address lies inside the raw array. */
static int strides_in_bounds(const vpContext *vpc)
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

/* Opacity byte of a voxel as classification makes it (float product,
 * float threshold, truncation); -1 if the voxel is transparent. */
static int brute_opacity_byte(const vpContext *vpc, const unsigned char *vox,
                              float threshold)
{
    float op = (float)vp_voxel_opacity(vpc, vox), q;
    if (!(op > threshold))
        return -1;
    q = 255.0f * op;
    if (!(q > 0.0f))
        return 0;
    if (q >= 255.0f)
        return 255;
    return (int)q;
}

/* Shade of one raw voxel on the 0..255 scale, not premultiplied. */
void vp_shade_raw_voxel(const vpContext *vpc, const unsigned char *vox,
                        float *out)
{
    const int CH = vpc->color_channels;
    int c;
    if (vpc->shading_mode == VP_SHADE_CALLBACK) {
        float r = 0.0f, g = 0.0f, b = 0.0f;
        if (CH == 1) {
            if (vpc->gray_shade_func != NULL)
                vpc->gray_shade_func((void *)vox, &r, vpc->client_data);
            out[0] = r;
        } else {
            if (vpc->rgb_shade_func != NULL)
                vpc->rgb_shade_func((void *)vox, &r, &g, &b,
                                    vpc->client_data);
            out[0] = r;
            out[1] = g;
            out[2] = b;
        }
        return;
    } else {
        const int cf = vpc->color_field, nm = vpc->num_materials;
        unsigned n = vp_field_value(vox + vpc->field_offset[cf],
                                    vpc->field_size[cf]);
        const float *row;
        /* the table has field_max+1 rows (checked); never read past it */
        if (n > (unsigned)vpc->field_max[cf])
            n = (unsigned)vpc->field_max[cf];
        row = vpc->shade_color_table + (size_t)n * nm * CH;
        if (nm == 1) {
            for (c = 0; c < CH; c++)
                out[c] = row[c];
        } else {
            const int wf = vpc->weight_field;
            unsigned w = vp_field_value(vox + vpc->field_offset[wf],
                                        vpc->field_size[wf]);
            const float *wt;
            int m;
            if (w > (unsigned)vpc->field_max[wf])
                w = (unsigned)vpc->field_max[wf];
            wt = vpc->shade_weight_table + (size_t)w * nm;
            for (c = 0; c < CH; c++)
                out[c] = 0.0f;
            for (m = 0; m < nm; m++)
                for (c = 0; c < CH; c++)
                    out[c] += row[m * CH + c] * wt[m];
        }
    }
}

/* The plain bilinear reverse-mapped warp with floating-point weights. */
static void brute_warp(const vpContext *vpc, const vpView *v,
                       const vpIntImage *ib)
{
    const int W = ib->width, H = ib->height, CH = ib->channels, PS = CH + 1;
    const int ow = vpc->image_width, oh = vpc->image_height;
    const int type = vpc->pixel_type, bpp = vp_pixel_bytes(type);
    const double a = v->warp[0][0], b = v->warp[0][1], c = v->warp[0][2];
    const double d = v->warp[1][0], e = v->warp[1][1], f = v->warp[1][2];
    const double det = a * e - b * d;
    int x, y, n, ch;

    for (y = 0; y < oh; y++) {
        unsigned char *out = vpc->image +
                             (size_t)y * (size_t)vpc->image_bytes_per_scan;
        for (x = 0; x < ow; x++, out += bpp) {
            /* (u, v) = warp^-1 (x, y) */
            const double px = x - c, py = y - f;
            const double u = (e * px - b * py) / det;
            const double w = (-d * px + a * py) / det;
            double acc[4] = { 0.0, 0.0, 0.0, 0.0 };
            double fu, fw;
            long long iu, iw;
            if (u > -2.0 && u < W + 1.0 && w > -2.0 && w < H + 1.0) {
                iu = (long long)floor(u);
                iw = (long long)floor(w);
                fu = u - (double)iu;
                fw = w - (double)iw;
                for (n = 0; n < 4; n++) {
                    const long long pu = iu + (n & 1), pv = iw + (n >> 1);
                    const double wt = ((n & 1) ? fu : 1.0 - fu) *
                                      ((n >> 1) ? fw : 1.0 - fw);
                    const float *p;
                    if (pu < 0 || pu >= W || pv < 0 || pv >= H)
                        continue;       /* outside is transparent */
                    p = ib->pix + ((size_t)pv * W + (size_t)pu) * PS;
                    for (ch = 0; ch < PS; ch++)
                        acc[ch] += wt * p[ch];
                }
            }
            switch (type) {
            case VP_ALPHA:
                out[0] = brute_byte(acc[CH] * 255.0);
                break;
            case VP_LUMINANCE:
                out[0] = brute_byte(acc[0]);
                break;
            case VP_LUMINANCEA:
                out[0] = brute_byte(acc[0]);
                out[1] = brute_byte(acc[1] * 255.0);
                break;
            case VP_RGB:
                out[0] = brute_byte(acc[0]);
                out[1] = brute_byte(acc[1]);
                out[2] = brute_byte(acc[2]);
                break;
            case VP_RGBA:
                out[0] = brute_byte(acc[0]);
                out[1] = brute_byte(acc[1]);
                out[2] = brute_byte(acc[2]);
                out[3] = brute_byte(acc[3] * 255.0);
                break;
            case VP_BGR:
                out[0] = brute_byte(acc[2]);
                out[1] = brute_byte(acc[1]);
                out[2] = brute_byte(acc[0]);
                break;
            default: /* VP_ABGR */
                out[0] = brute_byte(acc[3] * 255.0);
                out[1] = brute_byte(acc[2]);
                out[2] = brute_byte(acc[1]);
                out[3] = brute_byte(acc[0]);
                break;
            }
        }
    }
}

vpResult vpBruteForceRender(vpContext *vpc)
{
    vpResult r;
    const vpView *v;
    int CH, PS, kk, i, j, c;
    int ilen, jlen, klen;
    ptrdiff_t istr, jstr, kstr;
    size_t nvox, nres;
    float *vox = NULL, *res = NULL;
    float threshold;
    vpIntImage *ib;
    const unsigned char *raw;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK ||
        (r = vp_check_classifier(vpc)) != VP_OK ||
        (r = vp_check_shader(vpc)) != VP_OK ||
        (r = vp_check_image(vpc)) != VP_OK)
        return r;
    if (vpc->shading_mode == VP_SHADE_CALLBACK &&
        (vpc->color_channels == 1 ? vpc->gray_shade_func == NULL
                                  : vpc->rgb_shade_func == NULL))
        return vp_error(vpc, VPERROR_BAD_SHADER);
    if (!strides_in_bounds(vpc))
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    if ((r = vp_update_view(vpc)) != VP_OK)
        return r;
    v = &vpc->view;
    CH = vpc->color_channels;
    PS = CH + 1;

    {
        const int lens[3] = { vpc->xlen, vpc->ylen, vpc->zlen };
        const int strd[3] = { vpc->xstride, vpc->ystride, vpc->zstride };
        const int *pm = vp_axis_perm[v->axis];
        ilen = lens[pm[0]];
        jlen = lens[pm[1]];
        klen = lens[pm[2]];
        istr = strd[pm[0]];
        jstr = strd[pm[1]];
        kstr = strd[pm[2]];
    }
    if (ilen != v->icount || jlen != v->jcount || klen != v->kcount)
        return vp_error(vpc, VPERROR_BAD_VOLUME);   /* cannot happen */

    nvox = (size_t)ilen * (size_t)jlen;
    nres = (size_t)(ilen + 1) * (size_t)(jlen + 1);
    vox = vp_alloc(vpc, nvox * PS * sizeof(float), "brute-force slice");
    res = vp_alloc(vpc, nres * PS * sizeof(float), "brute-force resample");
    if (vox == NULL || res == NULL) {
        vp_free(vpc, vox);
        vp_free(vpc, res);
        return vp_error(vpc, VPERROR_NO_MEMORY);
    }
    ib = &vpc->ibuf;
    if ((r = vp_ibuf_reserve(vpc, ib, v->int_width, v->int_height, CH)) !=
        VP_OK) {
        vp_free(vpc, vox);
        vp_free(vpc, res);
        return r;
    }
    vp_clear_ibuf(ib);

    threshold = (float)vpc->min_opacity;
    raw = vpc->raw_voxels;
    for (kk = 0; kk < klen; kk++) {
        const int k = v->k_ascending ? kk : klen - 1 - kk;
        const double slu = v->shear_i * k + v->trans_i;
        const double slv = v->shear_j * k + v->trans_j;
        int su = (int)ceil(slu) - 1, sv = (int)ceil(slv) - 1;
        const float fu = (float)(slu - su), fv = (float)(slv - sv);
        /* weights of voxels (i-1,j-1), (i,j-1), (i-1,j), (i,j) */
        const float wTL = fu * fv, wTR = (1.0f - fu) * fv;
        const float wBL = fu * (1.0f - fv), wBR = (1.0f - fu) * (1.0f - fv);

        /* 1-4: classify, correct, shade, depth cue, premultiply */
        for (j = 0; j < jlen; j++) {
            for (i = 0; i < ilen; i++) {
                const unsigned char *p = raw + (ptrdiff_t)i * istr +
                                         (ptrdiff_t)j * jstr +
                                         (ptrdiff_t)k * kstr;
                float *o = vox + ((size_t)j * ilen + i) * PS;
                int q = brute_opacity_byte(vpc, p, threshold);
                float alpha, shade[3];
                double dc = 1.0;
                if (q < 0) {
                    for (c = 0; c < PS; c++)
                        o[c] = 0.0f;
                    continue;
                }
                alpha = v->opac_correct[q];
                vp_shade_raw_voxel(vpc, p, shade);
                if (vpc->dc_enable) {
                    double depth = v->depth_000 + v->depth_di * i +
                                   v->depth_dj * j + v->depth_dk * k;
                    if (depth < 0.0)
                        depth = 0.0;
                    dc = vpc->dc_front_factor *
                         exp(-vpc->dc_density * (1.0 - depth));
                }
                for (c = 0; c < CH; c++)
                    o[c] = (float)(shade[c] * alpha * dc);
                o[CH] = alpha;
            }
        }

        /* 5: resample into the dense (ilen+1) x (jlen+1) array */
        for (j = 0; j <= jlen; j++) {
            for (i = 0; i <= ilen; i++) {
                float *o = res + ((size_t)j * (ilen + 1) + i) * PS;
                const float *tl = NULL, *tr = NULL, *bl = NULL, *br = NULL;
                if (j > 0 && i > 0)
                    tl = vox + ((size_t)(j - 1) * ilen + (i - 1)) * PS;
                if (j > 0 && i < ilen)
                    tr = vox + ((size_t)(j - 1) * ilen + i) * PS;
                if (j < jlen && i > 0)
                    bl = vox + ((size_t)j * ilen + (i - 1)) * PS;
                if (j < jlen && i < ilen)
                    br = vox + ((size_t)j * ilen + i) * PS;
                for (c = 0; c < PS; c++) {
                    float s = 0.0f;
                    if (tl != NULL) s += wTL * tl[c];
                    if (tr != NULL) s += wTR * tr[c];
                    if (bl != NULL) s += wBL * bl[c];
                    if (br != NULL) s += wBR * br[c];
                    o[c] = s;
                }
            }
        }

        /* 6: composite "over", front to back, with the min_opacity test.
         * A rounding residue must not push the slice off the image. */
        if (su > ib->width - 1 - ilen) su = ib->width - 1 - ilen;
        if (sv > ib->height - 1 - jlen) sv = ib->height - 1 - jlen;
        if (su < 0) su = 0;
        if (sv < 0) sv = 0;
        for (j = 0; j <= jlen; j++) {
            float *px = ib->pix + ((size_t)(sv + j) * ib->width + su) * PS;
            const float *o = res + (size_t)j * (ilen + 1) * PS;
            for (i = 0; i <= ilen; i++, px += PS, o += PS) {
                float t;
                if (!(o[CH] > threshold))
                    continue;
                t = 1.0f - px[CH];
                for (c = 0; c < CH; c++)
                    px[c] += o[c] * t;
                px[CH] += o[CH] * t;
            }
        }
    }
    vp_free(vpc, vox);
    vp_free(vpc, res);

    brute_warp(vpc, v, ib);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * vpGetImage: the intermediate image or the shadow buffer of the last
 * render (0 x 0 before any), converted as the final warp converts
 * pixels: colour truncated and clamped, alpha = opacity * 255.
 * ------------------------------------------------------------------- */

vpResult vpGetImage(vpContext *vpc, void *image, int width, int height,
                    int scan_bytes, int pixel_type, int image_type)
{
    const vpIntImage *ib;
    int bpp, x, y, CH, PS;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    bpp = vp_pixel_bytes(pixel_type);
    if (image_type != VP_IMAGE_BUFFER && image_type != VP_SHADOW_BUFFER)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (bpp == 0)
        return vp_error(vpc, VPERROR_BAD_OPTION);

    if (image_type == VP_SHADOW_BUFFER) {
        /* shadow buffers hold opacity only: ALPHA is the one format */
        if (pixel_type != VP_ALPHA)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        const int w = vpc->shadow_buf != NULL ? vpc->shadow_width : 0;
        const int h = vpc->shadow_buf != NULL ? vpc->shadow_height : 0;
        if (width != w || height != h || scan_bytes < width)
            return vp_error(vpc, VPERROR_BAD_SIZE);
        if (width == 0 || height == 0)
            return VP_OK;
        if (image == NULL)
            return vp_error(vpc, VPERROR_BAD_SIZE);
        for (y = 0; y < height; y++) {
            unsigned char *out = (unsigned char *)image +
                                 (size_t)y * (size_t)scan_bytes;
            const float *p = vpc->shadow_buf + (size_t)y * (size_t)width;
            for (x = 0; x < width; x++)
                out[x] = brute_byte((double)p[x] * 255.0);
        }
        return VP_OK;
    }

    ib = &vpc->ibuf;
    {
        /* a buffer that holds no render has size 0 x 0 */
        int w = ib->pix != NULL ? ib->width : 0;
        int h = ib->pix != NULL ? ib->height : 0;
        if (width != w || height != h)
            return vp_error(vpc, VPERROR_BAD_SIZE);
    }
    if ((long long)scan_bytes < (long long)width * bpp)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    CH = ib->pix != NULL ? ib->channels : vpc->color_channels;
    switch (pixel_type) {
    case VP_ALPHA:
        break;
    case VP_LUMINANCE:
    case VP_LUMINANCEA:
        if (CH != 1)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        break;
    default:
        if (CH != 3)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        break;
    }
    if (width == 0 || height == 0)
        return VP_OK;
    if (image == NULL)
        return vp_error(vpc, VPERROR_BAD_SIZE);

    PS = CH + 1;
    for (y = 0; y < height; y++) {
        unsigned char *out = (unsigned char *)image +
                             (size_t)y * (size_t)scan_bytes;
        const float *p = ib->pix + (size_t)y * (size_t)ib->width * PS;
        for (x = 0; x < width; x++, p += PS, out += bpp) {
            const double a = (double)p[CH] * 255.0;
            switch (pixel_type) {
            case VP_ALPHA:
                out[0] = brute_byte(a);
                break;
            case VP_LUMINANCE:
                out[0] = brute_byte(p[0]);
                break;
            case VP_LUMINANCEA:
                out[0] = brute_byte(p[0]);
                out[1] = brute_byte(a);
                break;
            case VP_RGB:
                out[0] = brute_byte(p[0]);
                out[1] = brute_byte(p[1]);
                out[2] = brute_byte(p[2]);
                break;
            case VP_RGBA:
                out[0] = brute_byte(p[0]);
                out[1] = brute_byte(p[1]);
                out[2] = brute_byte(p[2]);
                out[3] = brute_byte(a);
                break;
            case VP_BGR:
                out[0] = brute_byte(p[2]);
                out[1] = brute_byte(p[1]);
                out[2] = brute_byte(p[0]);
                break;
            default: /* VP_ABGR */
                out[0] = brute_byte(a);
                out[1] = brute_byte(p[2]);
                out[2] = brute_byte(p[1]);
                out[3] = brute_byte(p[0]);
                break;
            }
        }
    }
    return VP_OK;
}
