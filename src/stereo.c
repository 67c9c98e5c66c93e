/*
 * stereo.c: vpRenderStereo, He and Kaufman's stereo shear-warp.
 *
 * The eyes see PROJECT * Ry(+a/2) * VIEW * MODEL (left) and
 * PROJECT * Ry(-a/2) * VIEW * MODEL (right).  In VP_STEREO_LEFT_EYE the
 * left eye is composited exactly (the same kernel arithmetic as a mono
 * render) and the right eye receives the left's samples by re-projection
 * in the same pass; in VP_STEREO_MIDDLE_EYE the centre view's samples are
 * re-projected onto both eyes, so both carry the same (halved) error.
 * Both eyes must share the rendered view's principal axis and slice
 * order; when they cannot, the render falls back to two exact renders and
 * vpGeti(VP_STEREO_AXIS_POLICY) says so.
 */
#include <limits.h>
#include <math.h>
#include <string.h>
#include "vp_internal.h"

/* the share of the non-transparent voxels in front of the slice at which
 * nearest re-projection is exact (measured on brainsmall, 1 degree, the
 * reference yaws: 0.1 gives the best worst case, 35.5 dB nearest and
 * 37.8 dB middle-eye at opacity 1.0, against 34.7 and 34.3 at the front
 * slice; 0.05 to 0.2 are within 0.3 dB of it) */
#define VP_ALIGN_SHARE 0.1
/* the slices over which VP_REPROJECT_SUBPIXEL weighs the eyes' sharpness
 * (centre_middle): those by which 2 % to 20 % of the non-transparent
 * voxels lie in front */
#define VP_SHARP_FROM 0.02
#define VP_SHARP_TO 0.2

static void eye_view(const vpContext *vpc, double degrees, vpMatrix4 vm)
{
    vpMatrix4 ry, view;
    vp_rotation_matrix(ry, VP_Y_AXIS, degrees);
    vpMatrixMult4(view, ry, (double (*)[4])vpc->transforms[VP_VIEW]);
    vp_screen_matrix(vpc, view, vm);
}

/* One eye's depth cue and warp, for finish_images. */
typedef struct {
    vpContext *vpc;             /* read only (the table is made) */
    const vpView *v;
    vpIntImage *ib;
    unsigned char *image;
    int dc;                     /* depth-cue first (its table is made) */
    long long dc_us, warp_us;
} vpFinish;

static void finish_part(void *arg, int index, int count)
{
    vpFinish *f = (vpFinish *)arg + index;
    long long t0 = vp_now_us(), t1;
    (void)count;
    if (f->dc)
        vp_depth_cue_apply(f->vpc, f->v, f->ib);
    t1 = vp_now_us();
    vp_warp_n(f->vpc, f->v, f->ib, f->image, 1);
    f->dc_us = t1 - t0;
    f->warp_us = vp_now_us() - t1;
}

/* Depth cue and warp the n (at most 2) intermediate images ib[e] of views
 * v[e] into images img[e], adding each warp's microseconds to *warp_us[e].
 * The eyes are independent: with threads, and an image too small for a
 * warp to be split (vp_warp_threads), the eyes take a thread each, and
 * VPTIMER_DEPTHCUE / VPTIMER_WARP get the wall-clock time of the
 * longest depth cue and the rest of the section. */
static vpResult finish_images(vpContext *vpc, int n,
                              const vpView *const *v, vpIntImage *const *ib,
                              unsigned char *const *img,
                              long long *const *warp_us)
{
    vpFinish f[2];
    int e, dc = vpc->dc_enable;
    long long t0 = vp_now_us(), dmax = 0;
    vpResult r;
    /* the table is shared context state: made before any thread reads;
     * if it cannot grow, no image without the depth cue asked for */
    for (e = 0; e < n && dc; e++)
        if ((r = vp_depth_cue_prepare(vpc, v[e], ib[e])) != VP_OK)
            return r;
    for (e = 0; e < n; e++) {
        f[e].vpc = vpc;
        f[e].v = v[e];
        f[e].ib = ib[e];
        f[e].image = img[e];
        f[e].dc = dc;
        f[e].dc_us = f[e].warp_us = 0;
    }
    if (n > 1 && vpc->num_threads > 1 && vp_warp_threads(vpc) == 1) {
        vp_parallel_pool(vpc, n < vpc->num_threads ? n : vpc->num_threads,
                         finish_part, f);
        for (e = 0; e < n; e++) {
            if (f[e].dc_us > dmax)
                dmax = f[e].dc_us;
            *warp_us[e] += f[e].warp_us;
        }
        vpc->timer_us[VPTIMER_DEPTHCUE] += dmax;
        vpc->timer_us[VPTIMER_WARP] += vp_now_us() - t0 - dmax;
        return VP_OK;
    }
    for (e = 0; e < n; e++) {
        long long t1;
        if (dc)
            vp_depth_cue_apply(vpc, v[e], ib[e]);
        t1 = vp_now_us();
        vpc->timer_us[VPTIMER_DEPTHCUE] += t1 - t0;
        vp_warp(vpc, v[e], ib[e], img[e]);
        t0 = vp_now_us();
        vpc->timer_us[VPTIMER_WARP] += t0 - t1;
        *warp_us[e] += t0 - t1;
    }
    return VP_OK;
}

/* Two exact, independent renders: the reference all modes compare to. */
static vpResult render_separate(vpContext *vpc, const vpMatrix4 vml,
                                const vpMatrix4 vmr, unsigned char *left,
                                unsigned char *right)
{
    vpView vl, vr;
    const vpRLE *rl, *rr;
    vpResult r;

    if ((r = vp_factor_view(vpc, vml, -1, &vl)) != VP_OK ||
        (r = vp_factor_view(vpc, vmr, -1, &vr)) != VP_OK)
        return vp_error(vpc, r);
    if ((r = vp_render_postcheck(vpc, &vl, left, &rl)) != VP_OK ||
        (r = vp_render_postcheck(vpc, &vr, right, &rr)) != VP_OK)
        return r;
    {
        /* both passes, then the eyes' depth cue and warps (at once, with
         * threads: see finish_images) */
        const vpView *fv[2] = { &vl, &vr };
        vpIntImage *fib[2] = { &vpc->ibuf, &vpc->ibuf_right };
        unsigned char *fimg[2] = { left, right };
        long long *fwarp[2] = { &vpc->stereo_left_warp_us,
                                &vpc->stereo_right_warp_us };
        long long lc;
        if ((r = vp_render_composite(vpc, &vl, rl, fib[0])) != VP_OK)
            return r;
        lc = vpc->stereo_left_composites;
        if ((r = vp_render_composite(vpc, &vr, rr, fib[1])) != VP_OK)
            return r;
        vpc->stereo_right_composites = vpc->stereo_left_composites;
        vpc->stereo_left_composites = lc;
        if ((r = finish_images(vpc, 2, fv, fib, fimg, fwarp)) != VP_OK)
            return r;
    }
    vpc->stereo_axis_policy =
        vl.axis == vr.axis ? VP_STEREO_SHARED_AXIS : VP_STEREO_FELL_BACK;
    return VP_OK;
}

/* Factors eye view vm into *t and says whether it shares the rendered
 * view's principal axis and slice order.  Where the eyes' own axes differ
 * (views near 45 degrees between two axes) we render both eyes exactly
 * instead of forcing one axis on both, as He and Kaufman suggest: a forced
 * axis gives a valid image but not the one a mono render of that eye
 * gives, and such views are rare. */
static int same_axis(const vpContext *vpc, const vpMatrix4 vm,
                     const vpView *rend, vpView *t)
{
    if (vp_factor_view(vpc, vm, -1, t) != VP_OK)
        return 0;
    return t->axis == rend->axis && t->k_ascending == rend->k_ascending;
}

/* Nearest re-projection misplaces a sample by the offset's rounding
 * error, which changes linearly over the slices.  Shift the target eye's
 * grid so that the error is zero at slice k (compositing order) and so
 * smallest around it; both eyes of the middle-eye mode then get errors of
 * the same size. */
/* Eye t's offset (o[0] along i, o[1] along j) from the rendered view r at
 * slice kk (compositing order): the same for every voxel of the slice. */
static void slice_offset(const vpView *r, const vpView *t, int kk,
                         double o[2])
{
    const int k = vp_view_slice(r, kk);
    o[0] = t->trans_i - r->trans_i + k * (t->shear_i - r->shear_i);
    o[1] = t->trans_j - r->trans_j + k * (t->shear_j - r->shear_j);
}

static void align_target(const vpView *r, vpView *t, int kk)
{
    double o[2];
    slice_offset(r, t, kk, o);
    vp_view_shift(t, floor(o[0] + 0.5) - o[0], floor(o[1] + 0.5) - o[1]);
}

/* How sharp eye t's own render is along i (c 0) or j (c 1) over slices
 * kw[0]..kw[1] (compositing order): a slice whose samples fall at
 * fraction f between two voxels weighs them 1-f and f, and |1 - 2f| is 1
 * on a voxel and 0 half way.  The sum over the slices. */
static double sharpness(const vpView *t, int c, const int kw[2])
{
    double s = 0.0;
    int kk;
    for (kk = kw[0]; kk <= kw[1]; kk++) {
        const int k = vp_view_slice(t, kk);
        const double u = c ? t->trans_j + k * t->shear_j
                           : t->trans_i + k * t->shear_i;
        s += fabs(1.0 - 2.0 * (u - floor(u)));
    }
    return s;
}

/* The middle eye is never shown, so its grid may sit wherever serves the
 * two eyes best: shifted (by under a pixel, rightwards and downwards, so
 * that no slice leaves its image) until, at slice kk (compositing order),
 * the eyes' offsets from it have opposite rounding remainders, r and -r,
 * choosing of the two such places half a pixel apart the one where r is
 * smaller.  Where the rendered view's own grid is whole-pixel aligned and
 * the eyes' are not (views along an axis, yaws 0 and 90 on brainsmall),
 * its samples were sharper than either eye's; the shift halves that
 * difference for both.  Measured on brainsmall, 1 degree: the worse eye
 * gains 0.2-6.6 dB at yaws 0, 90 and 130 (nearest 0.9-4.8 dB), the eyes
 * at the other yaws move by at most 0.12 dB, and nearest's two eyes come
 * within 0.7 dB of each other at every yaw (doc/stereo.md).
 *
 * With kw (VP_REPROJECT_SUBPIXEL) the remainders are split unequally
 * instead, |r_L| s_L = |r_R| s_R, where s is each eye's sharpness over
 * the slices kw: the sub-pixel pass blurs what it moves, which costs a
 * sharp eye more than a blurred one.  Along an axis the eyes' phases hold
 * over the slices and one eye can be much sharper than the other (yaw 0
 * on brainsmall: 0.69 against 0.19), and with equal remainders the
 * sharper eye came out 3.6 dB worse; off axis the phases cycle, the
 * sharpness sums come out alike and so do the remainders. */
static void centre_middle(vpView *m, const vpView *l, const vpView *r,
                          int kk, const int *kw)
{
    double ol[2], orr[2], d[2];
    int c;
    slice_offset(m, l, kk, ol);
    slice_offset(m, r, kk, orr);
    for (c = 0; c < 2; c++) {
        if (kw != NULL) {
            /* the eyes' offsets are D apart (mod 1); r_L - r_R = D */
            const double D = (ol[c] - orr[c]) - floor(ol[c] - orr[c] + 0.5);
            const double sl = sharpness(l, c, kw), sr = sharpness(r, c, kw);
            d[c] = ol[c] - (sl + sr > 0.0 ? D * sr / (sl + sr) : 0.5 * D);
        } else {
            /* shifted by the mean, the offsets are +h and -h; by the
             * mean plus a half, +(h - 1/2) and -(h + 1/2): remainders
             * ra or rb */
            const double h = 0.5 * (ol[c] - orr[c]);
            const double ra = h - floor(h + 0.5), rb = (h - 0.5) - floor(h);
            d[c] = 0.5 * (ol[c] + orr[c]) +
                   (fabs(ra) <= fabs(rb) ? 0.0 : 0.5);
        }
        d[c] -= floor(d[c]);
    }
    vp_view_shift(m, d[0], d[1]);
}

/* Where the visible surfaces are: with early ray termination most of an
 * image comes from the first material a ray meets, so the slice (in
 * compositing order) by which the given share of the non-transparent
 * voxels has been passed.  The counts come from the run-length index at
 * one lookup per slice. */
static int surface_slice(const vpView *v, const vpRLE *rle, double share)
{
    const size_t J = (size_t)v->jcount;
    const size_t total = rle->scan_data[(size_t)v->kcount * J] -
                         rle->scan_data[0];
    size_t seen = 0;
    int kk;
    if (total == 0)
        return 0;
    for (kk = 0; kk < v->kcount; kk++) {
        const size_t k = (size_t)vp_view_slice(v, kk);
        seen += rle->scan_data[(k + 1) * J] - rle->scan_data[k * J];
        if ((double)seen >= share * (double)total)
            return kk;
    }
    return v->kcount - 1;
}

/* Scratch buffer n of the context, grown to at least bytes, or NULL.
 * A new buffer is zeroed; *fresh says whether it was replaced. */
static void *scratch(vpContext *vpc, int n, size_t bytes, int *fresh)
{
    *fresh = 0;
    if (bytes > vpc->stereo_cap[n]) {
        void *p = vp_calloc(vpc, bytes, "stereo scratch");
        if (p == NULL)
            return NULL;
        vp_free(vpc, vpc->stereo_buf[n]);
        vpc->stereo_buf[n] = p;
        vpc->stereo_cap[n] = bytes;
        *fresh = 1;
    }
    return vpc->stereo_buf[n];
}

/* Segment state of target e for a rendered image of w x h: the segments
 * and the list of open ones (each pixel opens at most once per flush).
 * The final flush of every render empties all segments, so the buffer
 * stays zero from one render to the next and needs no clearing.  With
 * VP_REPROJECT_SUBPIXEL also each segment's offset (written when it
 * opens, before anything reads it) and, for the target image t->ib, the
 * offset sums followed by vp_subpixel_shift's three rows.  The buffer is
 * zero between renders (a larger target image later puts sums where the
 * rows were): a new buffer is, the shift zeroes every sum it reads, which
 * is every sum a render wrote (a pixel gets a sum only with opacity), and
 * then its rows; a render that fails after compositing clears the sums. */
static vpResult target_alloc(vpContext *vpc, int e, vpEyeTarget *t, int w,
                             int h, int nearest, int subpixel)
{
    size_t seg = (size_t)w * h * (vpc->color_channels + 1) * sizeof(float);
    int fresh;
    t->sres = t->racc = NULL;
    if (!nearest)
        return VP_OK;           /* linear re-projection keeps no segments */
    t->seg = scratch(vpc, 2 * e, seg, &fresh);
    t->open = scratch(vpc, 2 * e + 1, (size_t)w * h * sizeof(uint32_t),
                      &fresh);
    if (t->seg == NULL || t->open == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    t->nopen = 0;
    if (subpixel) {
        const size_t tn = (size_t)t->ib->width * t->ib->height;
        const size_t rows = 3 * ((size_t)t->ib->width + 2) *
                            (vpc->color_channels + 1);
        t->sres = scratch(vpc, 6 + e, (size_t)w * h * 2 * sizeof(float),
                          &fresh);
        t->racc = scratch(vpc, 8 + e, (2 * tn + rows) * sizeof(float),
                          &fresh);
        if (t->sres == NULL || t->racc == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
    }
    return VP_OK;
}

/* Segments read off the sums (VP_REPROJECT_NEAREST): per target the bit
 * masks of pending and explicit rendered pixels and of full target
 * pixels, and the rendered image's mask of full pixels, all zero for the
 * render.  (The sums at a segment's start live in the target's segment
 * slots, zero between renders like the segments.) */
static vpResult sums_alloc(vpContext *vpc, vpStereoTargets *st,
                           const vpIntImage *rib)
{
    const int w = rib->width, h = rib->height;
    const int mw = (w + 63) / 64 + 1;
    const size_t rw = (size_t)h * mw;
    const size_t fq = VP_MAX_THREADS * (size_t)(w + 1);
    uint64_t *m;
    int e, fresh;
    st->mw = mw;
    /* the rendered rows' masks and counts, and each thread band's fill
     * queue (a pixel at most once a row) */
    m = scratch(vpc, 12, rw * sizeof(uint64_t) + (size_t)h * sizeof(int) +
                fq * 5 * sizeof(float), &fresh);
    if (m == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    memset(m, 0, rw * sizeof(uint64_t) + (size_t)h * sizeof(int));
    st->fullr = m;
    st->npall = (int *)(void *)(m + rw);
    st->fqs = (float *)(void *)(st->npall + h);
    st->fq = (int *)(void *)(st->fqs + fq * 4);
    for (e = 0; e < st->count; e++) {
        vpEyeTarget *t = &st->t[e];
        const int tw = (t->ib->width + 63) / 64;
        const size_t tn = (size_t)t->ib->height * tw;
        const size_t bytes = (2 * rw + tn) * sizeof(uint64_t) +
                             (size_t)h * sizeof(int);
        uint64_t *tm = scratch(vpc, 10 + e, bytes, &fresh);
        if (tm == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        memset(tm, 0, bytes);
        t->pend = tm;
        t->expl = tm + rw;
        t->full = tm + 2 * rw;
        t->fullw = tw;
        t->npend = (int *)(void *)(tm + 2 * rw + tn);
    }
    return VP_OK;
}

vpResult vpRenderStereo(vpContext *vpc, unsigned char *left_image,
                        unsigned char *right_image)
{
    vpMatrix4 vml, vmr, vmc;
    vpView vrend;
    vpStereoTargets st;
    vpKArgs ka;
    const vpRLE *rle;
    vpIntImage *rib, *tib[2];
    unsigned char *timg[2];
    long long *twarp[2];
    vpResult r;
    long long t0, t1;
    int e, ks, ntargets, fallback = 0;
    const int middle = vpc != NULL && vpc->stereo_mode == VP_STEREO_MIDDLE_EYE;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (left_image == NULL || right_image == NULL ||
        left_image == right_image)
        return vp_error(vpc, VPERROR_BAD_IMAGE);
    /* ray casting (raycast.c) */
    if (vpc->stereo_renderer == VP_RENDERER_RAYCAST)
        return vp_raycast_stereo(vpc, left_image, right_image);
    t0 = vp_now_us();
    vpc->stereo_left_composites = vpc->stereo_right_composites = 0;
    vpc->stereo_segment_composites = 0;
    vpc->stereo_left_warp_us = vpc->stereo_right_warp_us = 0;
    if ((r = vp_render_precheck(vpc)) != VP_OK)
        return r;

    eye_view(vpc, +0.5 * vpc->stereo_angle, vml);
    eye_view(vpc, -0.5 * vpc->stereo_angle, vmr);

    /* Shadows: a voxel's shadow does not depend on the eye, but the
     * re-projecting kernels have no shadow buffer: two exact renders. */
    if (vpc->stereo_mode == VP_STEREO_SEPARATE || vpc->enable_shadows) {
        r = render_separate(vpc, vml, vmr, left_image, right_image);
        vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
        return r;
    }

    memset(&st, 0, sizeof(st));
    if (middle) {
        vp_screen_matrix(vpc, vpc->transforms[VP_VIEW], vmc);
        r = vp_factor_view(vpc, vmc, -1, &vrend);
        ntargets = 2;
        if (r == VP_OK &&
            (!same_axis(vpc, vml, &vrend, &st.t[0].v) ||
             !same_axis(vpc, vmr, &vrend, &st.t[1].v)))
            fallback = 1;
        rib = &vpc->ibuf_middle;
        tib[0] = &vpc->ibuf;
        tib[1] = &vpc->ibuf_right;
        timg[0] = left_image;
        timg[1] = right_image;
        twarp[0] = &vpc->stereo_left_warp_us;
        twarp[1] = &vpc->stereo_right_warp_us;
    } else {
        r = vp_factor_view(vpc, vml, -1, &vrend);
        ntargets = 1;
        if (r == VP_OK && !same_axis(vpc, vmr, &vrend, &st.t[0].v))
            fallback = 1;
        rib = &vpc->ibuf;
        tib[0] = &vpc->ibuf_right;
        timg[0] = right_image;
        twarp[0] = &vpc->stereo_right_warp_us;
    }
    if (r != VP_OK)
        return vp_error(vpc, r);
    if (fallback) {
        r = render_separate(vpc, vml, vmr, left_image, right_image);
        vpc->stereo_axis_policy = VP_STEREO_FELL_BACK;
        vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
        return r;
    }
    if ((r = vp_render_postcheck(vpc, &vrend, left_image, &rle)) != VP_OK)
        return r;
    vpc->stereo_axis_policy = VP_STEREO_SHARED_AXIS;
    /* (the slice depends on the run-length index only, not on shifts) */
    ks = surface_slice(&vrend, rle, VP_ALIGN_SHARE);
    if (middle && vpc->stereo_reprojection != VP_REPROJECT_LINEAR) {
        int kw[2], *sharp = NULL;
        if (vpc->stereo_reprojection == VP_REPROJECT_SUBPIXEL) {
            kw[0] = surface_slice(&vrend, rle, VP_SHARP_FROM);
            kw[1] = surface_slice(&vrend, rle, VP_SHARP_TO);
            sharp = kw;
        }
        centre_middle(&vrend, &st.t[0].v, &st.t[1].v, ks, sharp);
    }
    /* (not for VP_REPROJECT_SUBPIXEL: its shift corrects each pixel's
     * own misplacement, and a target grid left where the eye's own render
     * puts it keeps that render's resampling phases; on a shifted grid
     * even exact re-sampling, LINEAR, stays at 37-45 dB of the exact eye
     * on brainsmall: doc/stereo.md) */
    if (vpc->stereo_reprojection == VP_REPROJECT_NEAREST)
        for (e = 0; e < ntargets; e++)
            align_target(&vrend, &st.t[e].v, ks);

    /* intermediate images and segment state */
    if ((r = vp_ibuf_reserve(vpc, rib, vrend.int_width, vrend.int_height,
                             vpc->color_channels)) != VP_OK)
        return r;
    for (e = 0; e < ntargets; e++)
        if ((r = vp_ibuf_reserve(vpc, tib[e], st.t[e].v.int_width,
                                 st.t[e].v.int_height,
                                 vpc->color_channels)) != VP_OK)
            return r;
    st.count = ntargets;
    st.linear = vpc->stereo_reprojection == VP_REPROJECT_LINEAR;
    st.sums = vpc->stereo_reprojection == VP_REPROJECT_NEAREST &&
              !vp_test_explicit_segments;
    r = VP_OK;
    for (e = 0; e < ntargets && r == VP_OK; e++) {
        st.t[e].ib = tib[e];
        r = target_alloc(vpc, e, &st.t[e], rib->width, rib->height,
                         !st.linear,
                         vpc->stereo_reprojection == VP_REPROJECT_SUBPIXEL);
    }
    if (r == VP_OK && st.sums)
        r = sums_alloc(vpc, &st, rib);
    if (r == VP_OK) {
        t1 = vp_now_us();
        /* the middle eye's own image is composited only to read segments
         * off its sums (it is never shown) */
        if (!middle || st.sums)
            vp_clear_ibuf(rib);
        /* (a target read off the sums keeps its full pixels in bit masks:
         * its links are not read) */
        for (e = 0; e < ntargets; e++) {
            if (st.sums)
                vp_clear_pix(tib[e]);
            else
                vp_clear_ibuf(tib[e]);
        }
        vpc->timer_us[VPTIMER_CLEAR] += vp_now_us() - t1;

        vp_kargs_init(vpc, &vrend, rle, rib, &ka);
        ka.direct = !middle || st.sums;
        ka.st = &st;
        r = vp_composite_stereo(vpc, &ka);
        for (e = 0; e < ntargets; e++) {
            const size_t tn = (size_t)tib[e]->width * tib[e]->height;
            if (st.t[e].racc == NULL)
                continue;
            if (r == VP_OK)
                vp_subpixel_shift(tib[e], st.t[e].racc,
                                  st.t[e].racc + 2 * tn);
            else
                memset(st.t[e].racc, 0, 2 * tn * sizeof(float));
        }
        vpc->timer_us[VPTIMER_COMPOSITE] += vp_now_us() - t1;
    }
    if (r == VP_OK) {
        /* the two output eyes: rendered and re-projected, or both
         * re-projected from the middle eye */
        const vpView *fv[2];
        vpIntImage *fib[2];
        unsigned char *fimg[2];
        long long *fwarp[2];
        int n = 0;
        if (middle) {
            vpc->stereo_left_composites = st.t[0].composites;
            vpc->stereo_right_composites = st.t[1].composites;
            vpc->stereo_segment_composites =
                st.t[0].composites + st.t[1].composites;
        } else {
            vpc->stereo_left_composites = ka.composites;
            vpc->stereo_right_composites = st.t[0].composites;
            vpc->stereo_segment_composites = st.t[0].composites;
            fv[n] = &vrend;
            fib[n] = rib;
            fimg[n] = left_image;
            fwarp[n++] = &vpc->stereo_left_warp_us;
        }
        for (e = 0; e < ntargets; e++) {
            fv[n] = &st.t[e].v;
            fib[n] = tib[e];
            fimg[n] = timg[e];
            fwarp[n++] = twarp[e];
        }
        r = finish_images(vpc, n, fv, fib, fimg, fwarp);
    }
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}
