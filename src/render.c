/*
 * render.c: vpRenderClassifiedVolume and the stages it runs: intermediate
 * image, compositing, depth cueing, warp.
 */
#include <math.h>
#include <string.h>
#include "vp_internal.h"

void vp_ibuf_free(vpContext *vpc, vpIntImage *ib)
{
    vp_free(vpc, ib->pix);
    vp_free(vpc, ib->lnk);
    memset(ib, 0, sizeof(*ib));
}

vpResult vp_ibuf_reserve(vpContext *vpc, vpIntImage *ib, int w, int h,
                         int channels)
{
    int aw = w > vpc->int_width_hint ? w : vpc->int_width_hint;
    int ah = h > vpc->int_height_hint ? h : vpc->int_height_hint;
    size_t need = (size_t)aw * (size_t)ah;

    /* Only ever enlarged, and rebuilt when the channel count changes. */
    if (need > ib->cap || channels != ib->channels) {
        float *pix = vp_alloc(vpc, need * (channels + 1) * sizeof(float),
                              "intermediate image");
        uint32_t *lnk = vp_alloc(vpc, need * sizeof(uint32_t),
                                 "intermediate links");
        if (pix == NULL || lnk == NULL) {
            vp_free(vpc, pix);
            vp_free(vpc, lnk);
            return vp_error(vpc, VPERROR_NO_MEMORY);
        }
        vp_ibuf_free(vpc, ib);
        ib->pix = pix;
        ib->lnk = lnk;
        ib->cap = need;
    }
    ib->width = w;
    ib->height = h;
    ib->channels = channels;
    return VP_OK;
}

void vp_clear_pix(vpIntImage *ib)
{
    size_t n = (size_t)ib->width * ib->height;
    memset(ib->pix, 0, n * (ib->channels + 1) * sizeof(float));
}

void vp_clear_ibuf(vpIntImage *ib)
{
    vp_clear_pix(ib);
    memset(ib->lnk, 0, (size_t)ib->width * ib->height * sizeof(uint32_t));
}

/* dc[c] = front * exp(-density * (1 - c*q)): transmission at depth c*q. */
vpResult vp_depth_cue_table(vpContext *vpc, int needed)
{
    int c;
    float *t;
    if (needed <= vpc->dc_table_len && vpc->dc_table != NULL)
        return VP_OK;
    t = vp_alloc(vpc, (size_t)needed * sizeof(float), "depth cue table");
    if (t == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    for (c = 0; c < needed; c++)
        t[c] = (float)(vpc->dc_front_factor *
                       exp(-vpc->dc_density *
                           (1.0 - c * vpc->dc_quantization)));
    vp_free(vpc, vpc->dc_table);
    vpc->dc_table = t;
    vpc->dc_table_len = needed;
    return VP_OK;
}

/* The depth of the point where pixel (0,0)'s ray enters the first slice;
 * depth is affine in the pixel, with steps depth_di and depth_dj. */
static double dc_base(const vpView *v)
{
    const int k0 = v->k_ascending ? 0 : v->kcount - 1;
    const double slu = v->shear_i * k0 + v->trans_i;
    const double slv = v->shear_j * k0 + v->trans_j;
    return v->depth_000 + v->depth_dk * k0 - v->depth_di * slu -
           v->depth_dj * slv;
}

vpResult vp_depth_cue_prepare(vpContext *vpc, const vpView *v,
                              const vpIntImage *ib)
{
    const double base = dc_base(v);
    const double q = vpc->dc_quantization;
    double dmax = base, corner;
    int len;

    /* depth is affine in (P,Q): its maximum is at a corner */
    corner = base + v->depth_di * (ib->width - 1);
    if (corner > dmax) dmax = corner;
    corner = base + v->depth_dj * (ib->height - 1);
    if (corner > dmax) dmax = corner;
    corner = base + v->depth_di * (ib->width - 1) +
             v->depth_dj * (ib->height - 1);
    if (corner > dmax) dmax = corner;
    /* !(x <= y) also catches NaN from absurd matrices or settings */
    {
        /* in double first: a huge or negative depth/q must not reach an
         * int conversion (NaN from absurd settings ends at the cap too) */
        const double n = dmax / q + 2;
        len = !(n <= 1e6) ? 1000000 : n < 2 ? 2 : (int)n;
    }
    return vp_depth_cue_table(vpc, len);
}

/* Each pixel gets the fog factor of the depth where its ray enters the
 * first slice; compositing already applied the change from there on.
 * Reads the context only (vp_depth_cue_prepare made the table), so the
 * eyes of a stereo pair can be cued at once on two threads. */
void vp_depth_cue_apply(const vpContext *vpc, const vpView *v,
                        vpIntImage *ib)
{
    const double base = dc_base(v);
    const double q = vpc->dc_quantization;
    const int PS = ib->channels + 1, CH = ib->channels;
    int P, Q, ch;

    /* most pixels are empty; the table index comes from one multiply */
    {
        const double invq = 1.0 / q;
        const double dx = v->depth_di * invq;
        const int last = vpc->dc_table_len - 1;
        const float *tab = vpc->dc_table;
        for (Q = 0; Q < ib->height; Q++) {
            float *const r = ib->pix + (size_t)Q * ib->width * PS;
            const double x0 = (base + v->depth_dj * Q) * invq;
            float *px;
            int hi;
            /* the word-wise scan passes the empty ends of the row at a
             * fraction of the per-pixel test's cost */
            vp_row_extent(r, ib->width, PS, &P, &hi);
            for (px = r + (size_t)P * PS; P <= hi; P++, px += PS) {
                double x;
                if (px[CH] <= 0.0f)
                    continue;
                x = x0 + dx * P;
                /* compare in double: a huge depth/q must not overflow
                 * int, and NaN from absurd settings ends at index 0 */
                {
                    const int idx = x > 0.0 ? (x < last ? (int)x : last) : 0;
                    const float f = tab[idx];
                    for (ch = 0; ch < CH; ch++)
                        px[ch] *= f;
                }
            }
        }
    }
}

vpResult vp_depth_cue_pixels(vpContext *vpc, const vpView *v, vpIntImage *ib)
{
    long long t0 = vp_now_us();
    vpResult r = vp_depth_cue_prepare(vpc, v, ib);
    if (r == VP_OK)
        vp_depth_cue_apply(vpc, v, ib);
    vpc->timer_us[VPTIMER_DEPTHCUE] += vp_now_us() - t0;
    return r;
}

vpResult vp_render_precheck(vpContext *vpc)
{
    vpResult r;
    if ((r = vp_check_shader(vpc)) != VP_OK)
        return r;
    /* without an image size the view cannot be factored: say why */
    if (vpc->image_width <= 0 || vpc->image_height <= 0)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    return VP_OK;
}

vpResult vp_render_postcheck(vpContext *vpc, const vpView *v,
                             const unsigned char *image, const vpRLE **rle)
{
    vpResult r;
    const vpRLE *copy;

    if ((r = vp_check_voxel_fields(vpc)) != VP_OK)
        return r;
    if (vpc->cv == NULL || vpc->xlen <= 0 || vpc->ylen <= 0 ||
        vpc->zlen <= 0 || vpc->cv->rle_bpv <= 0 ||
        vpc->cv->xlen != vpc->xlen || vpc->cv->ylen != vpc->ylen ||
        vpc->cv->zlen != vpc->zlen)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    copy = vp_rle_axis(vpc, v->axis, &r);
    if (copy == NULL)
        return vp_error(vpc, r);
    if (image == NULL || vpc->image_width <= 0 || vpc->image_height <= 0)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    if ((r = vp_check_image(vpc)) != VP_OK)
        return r;
    if (vpc->shading_mode == VP_SHADE_LOOKUP &&
        vpc->field_size[vpc->color_field] != 2)
        return vp_error(vpc, VPERROR_BAD_SHADER);
    *rle = copy;
    return VP_OK;
}

vpResult vp_render_composite(vpContext *vpc, const vpView *v,
                             const vpRLE *rle, vpIntImage *ib)
{
    vpResult r;
    long long t0, t1;

    r = vp_ibuf_reserve(vpc, ib, v->int_width, v->int_height,
                        vpc->color_channels);
    if (r != VP_OK)
        return r;
    t0 = vp_now_us();
    vp_clear_ibuf(ib);
    t1 = vp_now_us();
    vpc->timer_us[VPTIMER_CLEAR] += t1 - t0;
    r = vp_composite(vpc, v, rle, ib);
    vpc->timer_us[VPTIMER_COMPOSITE] += vp_now_us() - t0;
    return r;
}

vpResult vp_render_view(vpContext *vpc, const vpView *v, const vpRLE *rle,
                        vpIntImage *ib, unsigned char *image,
                        long long *warp_us)
{
    vpResult r;
    long long t0, t2;

    if ((r = vp_render_composite(vpc, v, rle, ib)) != VP_OK)
        return r;
    t0 = vp_now_us();
    /* (the table can fail to grow: no image without the depth cue asked
     * for; test_nomem) */
    if (vpc->dc_enable && (r = vp_depth_cue_pixels(vpc, v, ib)) != VP_OK)
        return r;
    t2 = vp_now_us();
    vpc->timer_us[VPTIMER_COMPOSITE] += t2 - t0;
    vp_warp(vpc, v, ib, image);
    t0 = vp_now_us();
    vpc->timer_us[VPTIMER_WARP] += t0 - t2;
    if (warp_us != NULL)
        *warp_us += t0 - t2;
    return VP_OK;
}

vpResult vpRenderClassifiedVolume(vpContext *vpc)
{
    vpResult r;
    const vpRLE *rle;
    long long t0;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    t0 = vp_now_us();
    if ((r = vp_render_precheck(vpc)) != VP_OK)
        return r;
    if ((r = vp_update_view(vpc)) != VP_OK)
        return r;
    if ((r = vp_render_postcheck(vpc, &vpc->view, vpc->image, &rle)) != VP_OK)
        return r;
    r = vp_render_view(vpc, &vpc->view, rle, &vpc->ibuf, vpc->image, NULL);
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}
