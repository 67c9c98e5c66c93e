/*
 * composite_stereo.c: the stereo compositing kernels (He and Kaufman's
 * re-projection), generated from composite_body.h, and the stereo pass.
 */
#include "kernel.h"

/* ---------------------------------------------------------------------
 * Stereo re-projection (He and Kaufman).  Every voxel of a slice moves by
 * the same offset from the rendered eye to a target eye, so a rendered
 * pixel's samples land on one target pixel until the offset's integer
 * part changes.  Nearest re-projection accumulates those samples in a
 * per-pixel segment (front to back "over", no division anywhere) and
 * composites the segment onto the target pixel when the offset changes.
 * Linear re-projection composites every sample, interpolated between two
 * neighbouring rendered pixels, straight into the target.
 * ------------------------------------------------------------------- */

/* a' = 1-(1-a)^r and a'/a, tabulated over a in [0,1] as pairs (a', a'/a)
 * so that one lookup interpolates both; the ratio tends to r as a tends
 * to 0, so no division by a small a is needed at run time. */
static void corr_table(float *corr, double r)
{
    int i;
    for (i = 0; i <= VP_CORR_N + 1; i++) {
        double a = (double)i / VP_CORR_N;
        double ap;
        if (a > 1.0) a = 1.0;
        ap = a >= 1.0 ? 1.0 : -expm1(r * log1p(-a));
        corr[2 * i] = (float)ap;
        corr[2 * i + 1] = (float)(a > 1e-9 ? ap / a : r);
    }
}

static inline __attribute__((always_inline)) void
correct(const vpEyeTarget *t, float *a, float *c, int ch)
{
    const float *tab = t->corr;
    float x = *a * VP_CORR_N;
    int i = (int)x, k;
    float f, r;
    if (i < 0) i = 0;
    if (i > VP_CORR_N) i = VP_CORR_N;
    f = x - i;
#if defined(__SSE2__)
    {
        /* both lanes at once, each the scalar t[i] + f * (t[i+1] - t[i]) */
        const __m128 lo = _mm_loadl_pi(_mm_setzero_ps(),
                                       (const __m64 *)(const void *)(tab + 2 * i));
        const __m128 hi = _mm_loadl_pi(_mm_setzero_ps(),
                                       (const __m64 *)(const void *)(tab + 2 * i + 2));
        const __m128 v = _mm_add_ps(lo, _mm_mul_ps(_mm_set1_ps(f),
                                                   _mm_sub_ps(hi, lo)));
        *a = _mm_cvtss_f32(v);
        r = _mm_cvtss_f32(_mm_shuffle_ps(v, v, _MM_SHUFFLE(1, 1, 1, 1)));
    }
#else
    *a = tab[2 * i] + f * (tab[2 * i + 2] - tab[2 * i]);
    r = tab[2 * i + 1] + f * (tab[2 * i + 3] - tab[2 * i + 1]);
#endif
    for (k = 0; k < ch; k++)
        c[k] *= r;
}

/* Composite segment sg onto target pixel px of target t, whose link is
 * lk (unless it is opaque), and empty the segment.  (seg_onto: the same
 * for the target pixel of index ti.) */
static inline __attribute__((always_inline)) void
seg_onto_px(vpStereoTargets *st, vpEyeTarget *t, float *sg, float *px,
            uint32_t *lk, const int CH)
{
    const int PS = CH + 1;
    int c;
    if (*lk == 0 && sg[CH] > 0.0f) {
        float a = sg[CH], col[3], tt;
        for (c = 0; c < CH; c++)
            col[c] = sg[c];
        if (t->correct)
            correct(t, &a, col, CH);
        tt = 1.0f - px[CH];
        if (t->racc != NULL) {
            /* the pixel's offset: the mean of its segments', weighted
             * like their colours (by the opacity each adds) */
            const size_t ti = (size_t)(lk - t->ib->lnk);
            const size_t si = (size_t)(sg - t->seg) / (size_t)PS;
            const float w = a * tt;
            t->racc[2 * ti] += w * t->sres[2 * si];
            t->racc[2 * ti + 1] += w * t->sres[2 * si + 1];
        }
        for (c = 0; c < CH; c++)
            px[c] += col[c] * tt;
        px[CH] += a * tt;
        t->composites++;
        if (px[CH] >= st->max_opacity_f)
            *lk = 1;
    }
    for (c = 0; c <= CH; c++)
        sg[c] = 0.0f;
}

static inline __attribute__((always_inline)) void
seg_onto(vpStereoTargets *st, vpEyeTarget *t, float *sg, size_t ti,
         const int CH)
{
    seg_onto_px(st, t, sg, t->ib->pix + ti * (CH + 1), t->ib->lnk + ti, CH);
}

/* Row and column of a pixel index of the rendered image, without a
 * division (a flush can have one open segment per rendered pixel): the
 * double product is within 1 of the quotient. */
static inline void sum_rowcol(const vpStereoTargets *st, size_t idx, int *r,
                              int *x)
{
    const int W = st->width;
    int64_t q = (int64_t)((double)idx * (1.0 / W));
    if (q * W > (int64_t)idx)
        q--;
    else if ((q + 1) * W <= (int64_t)idx)
        q++;
    *r = (int)q;
    *x = (int)((int64_t)idx - q * W);
}

/* Composite every open segment of target t onto its pixel and empty it.
 * The open segments are listed as they open, so a flush costs what was
 * re-projected, not the size of the image. */
static inline __attribute__((always_inline)) void
flush_body(vpStereoTargets *st, vpEyeTarget *t, const int CH)
{
    const int SS = CH + 1;
    const int TW = t->ib->width, TH = t->ib->height;
    size_t n;
    int c;
    for (n = 0; n < t->nopen; n++) {
        const uint32_t idx = t->open[n];
        float *sg = t->seg + (size_t)idx * SS;
        int r, x;
        /* a segment closed early (close_if_full) stays listed, emptied:
         * opacity 0 and, as a segment only ever takes samples of opacity
         * above 0, every lane 0 (on opaque brainsmall 85 % of the list) */
        if (!(sg[CH] > 0.0f))
            continue;
        sum_rowcol(st, idx, &r, &x);
        const int tq = r + t->nv;
        const int tp = x + t->nu;
        if (tq >= 0 && tq < TH && tp >= 0 && tp < TW)
            seg_onto(st, t, sg, (size_t)tq * TW + tp, CH);
        else
            for (c = 0; c <= CH; c++)
                sg[c] = 0.0f;
    }
    t->nopen = 0;
}

/* with the channel count a constant, the per-segment loops unroll */
static void stereo_flush(vpStereoTargets *st, vpEyeTarget *t)
{
    if (st->channels == 1)
        flush_body(st, t, 1);
    else
        flush_body(st, t, 3);
}

/* Target t's offset from the rendered slice k at (slu, slv): rounded to
 * whole pixels into t's (nu, nv), the remainder into (ru, rv).  Returns
 * whether the rounded offset changed, after flushing t with flush (the
 * first slice sets it without). */
static int target_offset(vpStereoTargets *st, vpEyeTarget *t, int k,
                         double slu, double slv,
                         void (*flush)(vpStereoTargets *, vpEyeTarget *),
                         int *remap)
{
    const double ou = t->v.shear_i * k + t->v.trans_i - slu;
    const double ov = t->v.shear_j * k + t->v.trans_j - slv;
    const int nu = (int)floor(ou + 0.5), nv = (int)floor(ov + 0.5);
    int moved = 0;
    if (!t->started || nu != t->nu || nv != t->nv) {
        if (t->started) {
            flush(st, t);
            *remap |= nv != t->nv;
            moved = 1;
        }
        t->nu = nu;
        t->nv = nv;
        t->started = 1;
    }
    t->ru = (float)(ou - nu);
    t->rv = (float)(ov - nv);
    return moved;
}

static void vp_stereo_slice(vpKArgs *ka, vpStereoTargets *st, int k,
                            double slu, double slv, int su)
{
    int e, remap = 0;
    const int kk = vp_view_slice(ka->v, k);
    for (e = 0; e < st->count; e++) {
        vpEyeTarget *t = &st->t[e];
        const double tu = t->v.shear_i * k + t->v.trans_i;
        const double tv = t->v.shear_j * k + t->v.trans_j;
        if (st->linear) {
            /* the target's pixel su_T + i uses the same voxel pair as the
             * rendered pixel su_R + i, with its own weights */
            const int tsu = (int)ceil(tu) - 1, tsv = (int)ceil(tv) - 1;
            const float fu = (float)(tu - tsu), fv = (float)(tv - tsv);
            const int dsu = tsu - ((int)ceil(slu) - 1);
            const int dsv = tsv - ((int)ceil(slv) - 1);
            remap |= t->started && dsv != t->dsv;
            t->started = 1;
            t->dsu = dsu;
            t->dsv = dsv;
            t->wTL = fu * fv;
            t->wBL = fu * (1.0f - fv);
            t->wTR = (1.0f - fu) * fv;
            t->wBR = (1.0f - fu) * (1.0f - fv);
            t->sdc = ka->dc ? (float)(ka->dc_scale * exp(t->dc_step * kk))
                            : 1.0f;
            continue;
        }
        target_offset(st, t, k, slu, slv, stereo_flush, &remap);
    }
    /* Threads own bands of rendered rows and so of target rows, while the
     * row offset holds.  When it changes, a thread would start writing
     * target rows another may still be compositing (or flushing) for
     * earlier slices: all meet here first.  Every thread takes the same
     * decisions slice by slice, so all reach the barrier together. */
    if (remap && st->barrier != NULL)
        vp_barrier_wait(st->barrier);
    for (e = 0; e < st->count; e++) {
        vpEyeTarget *t = &st->t[e];
        t->rowoff = st->linear ? t->dsv : t->nv;
        t->qoff = su + (st->linear ? t->dsu : t->nu);
        /* the rendered columns p whose target pixel p + qoff exists */
        t->cmin = -t->qoff;
        t->cmax = t->ib->width - 1 - t->qoff;
    }
}

/* Per intermediate row: the target rows and segment row.  The column
 * offsets and valid ranges only change per slice (vp_stereo_slice). */
static inline void
vp_stereo_row(vpStereoTargets *st, int row, int su, const int NE,
              const int CH)
{
    const int PS = CH + 1;
    int e;
    for (e = 0; e < NE; e++) {
        vpEyeTarget *t = &st->t[e];
        const int tq = row + t->rowoff;
        if (tq < 0 || tq >= t->ib->height) {
            t->pmin = 1;        /* no target row: every column is full */
            t->pmax = 0;
            t->tlnk = t->ib->lnk;
            t->trow = t->ib->pix;
        } else {
            t->pmin = t->cmin;
            t->pmax = t->cmax;
            t->trow = t->ib->pix + (size_t)tq * t->ib->width * PS;
            t->tlnk = t->ib->lnk + (size_t)tq * t->ib->width;
        }
        if (!st->linear) {
            const size_t rb = (size_t)row * st->width + su;
            t->srow = t->seg + rb * PS;
            t->rowbase = (uint32_t)rb;
        }
    }
}

/* The run of rendered pixels from p (this row) through which target t
 * can take no more samples, 0 if it can take one at p.  Columns whose
 * target pixel lies outside the target image are full; inside, fullness
 * is the target's own opaque-pixel links, compressed as the mono kernel
 * compresses its own, so no per-rendered-pixel state has to be rebuilt
 * when the offset changes.  Nearest: a target pixel that the open
 * segment would make opaque gets that segment now, which makes it opaque
 * (as the exact render would have at that sample) and its links valid. */
/* (Closing a segment, out of line so that the compositing loop keeps its
 * registers, with one copy per channel count so that neither tests it:
 * about 8 000 closes a left-eye pair of brainsmall at O=1.0.) */
static __attribute__((noinline)) void
seg_close1(vpStereoTargets *st, vpEyeTarget *t, int p, int q)
{
    seg_onto_px(st, t, t->srow + (size_t)p * 2, t->trow + (size_t)q * 2,
                t->tlnk + q, 1);
}

static __attribute__((noinline)) void
seg_close3(vpStereoTargets *st, vpEyeTarget *t, int p, int q)
{
    seg_onto_px(st, t, t->srow + (size_t)p * 4, t->trow + (size_t)q * 4,
                t->tlnk + q, 3);
}

static inline __attribute__((always_inline)) void
seg_close(vpStereoTargets *st, vpEyeTarget *t, int p, int q, const int CH)
{
    if (CH == 1)
        seg_close1(st, t, p, q);
    else
        seg_close3(st, t, p, q);
}

static inline int target_close(vpStereoTargets *st, vpEyeTarget *t, int p,
                               int q, const int CH)
{
    seg_close(st, t, p, q, CH);
    if (t->tlnk[q] == 0)
        return 0;               /* rounding: not opaque after all */
    return opaque_run(t->tlnk, q, t->ib->width);
}

/* Closing a segment as soon as it would fill its target pixel, rather
 * than when the scan next reaches the pixel, composites the same values
 * (nothing reaches the segment or the pixel in between) but lets that
 * next visit skip the pixel with its neighbours in one run instead of
 * stopping there.  The caller knows the target pixel takes samples. */
static inline __attribute__((always_inline)) void
close_if_full(vpStereoTargets *st, vpEyeTarget *t, int p, const int CH)
{
    const int q = p + t->qoff;
    const float ta = t->trow[(size_t)q * (CH + 1) + CH];
    const float sa = t->srow[(size_t)p * (CH + 1) + CH];
    if (ta + sa * (1.0f - ta) >= st->max_opacity_f)
        seg_close(st, t, p, q, CH);
}

/* Whether target t takes a sample at rendered pixel p: its target pixel
 * exists and is not opaque. */
static inline __attribute__((always_inline)) int
target_takes(const vpEyeTarget *t, int p)
{
    return p >= t->pmin && p <= t->pmax && t->tlnk[p + t->qoff] == 0;
}

/* The run from p through which target t takes nothing, when it takes
 * nothing at p: outside its image, or its opaque target pixels. */
static inline __attribute__((always_inline)) int
target_full_run(vpEyeTarget *t, int p)
{
    if (p < t->pmin)
        return t->pmin - p;
    if (p > t->pmax)
        return INT_MAX / 2;
    return opaque_run(t->tlnk, p + t->qoff, t->ib->width);
}

static inline __attribute__((always_inline)) int
target_run(vpStereoTargets *st, vpEyeTarget *t, int p, const int CH)
{
    const int q = p + t->qoff;
    float ta, sa;
    if (!target_takes(t, p))
        return target_full_run(t, p);
    if (st->linear)
        return 0;
    ta = t->trow[(size_t)q * (CH + 1) + CH];
    sa = t->srow[(size_t)p * (CH + 1) + CH];
    if (!(ta + sa * (1.0f - ta) >= st->max_opacity_f))
        return 0;
    return target_close(st, t, p, q, CH);
}

/* Linear: reload the four voxels with each target eye's own opacity
 * correction and depth cue, resample them with its own weights and
 * composite onto the target pixel: the target eye's own arithmetic. */
#define LIN_VOXEL(rec, a, c, t)                                            \
    do {                                                                   \
        if ((rec) != NULL) { LOADX(rec, a, c, (t)->v.opac_correct, (t)->sdc, 0); } \
        else { int z_; (a) = 0.0f; for (z_ = 0; z_ < KCH; z_++) (c)[z_] = 0.0f; } \
    } while (0)

#define LIN_DELIVER(p)                                                     \
    do {                                                                   \
        int e_;                                                            \
        for (e_ = 0; e_ < NEYES; e_++) {                                   \
            vpEyeTarget *tg_ = &st->t[e_];                                  \
            const int q_ = (p) + tg_->qoff;                                 \
            float a_, col_[KCH], *px_, tt_;                                \
            float xa[4], xc[4][KCH];                                       \
            int k_;                                                        \
            if ((p) < tg_->pmin || (p) > tg_->pmax || tg_->tlnk[q_] != 0)   \
                continue;                                                  \
            LIN_VOXEL(prt, xa[0], xc[0], tg_);                              \
            LIN_VOXEL(crt, xa[1], xc[1], tg_);                              \
            LIN_VOXEL(prb, xa[2], xc[2], tg_);                              \
            LIN_VOXEL(crb, xa[3], xc[3], tg_);                              \
            a_ = tg_->wTL * xa[0] + tg_->wTR * xa[1] + tg_->wBL * xa[2] +     \
                 tg_->wBR * xa[3];                                          \
            if (!(a_ > minop))                                             \
                continue;                                                  \
            for (k_ = 0; k_ < KCH; k_++)                                   \
                col_[k_] = tg_->wTL * xc[0][k_] + tg_->wTR * xc[1][k_] +      \
                           tg_->wBL * xc[2][k_] + tg_->wBR * xc[3][k_];       \
            px_ = tg_->trow + (size_t)q_ * PS;                              \
            tt_ = 1.0f - px_[KCH];                                         \
            for (k_ = 0; k_ < KCH; k_++)                                   \
                px_[k_] += col_[k_] * tt_;                                 \
            px_[KCH] += a_ * tt_;                                          \
            tg_->composites++;                                              \
            if (px_[KCH] >= maxopf)                                         \
                tg_->tlnk[q_] = 1;                                          \
        }                                                                  \
    } while (0)

#if defined(__SSE2__)
static const float vp_ones4[4] __attribute__((aligned(16))) = {
    1.0f, 1.0f, 1.0f, 1.0f };
#endif

/* "over" of one grey sample (cc, aa) into two (colour, opacity) pairs,
 * lo and hi, in one pass, as the four lanes of one vector.  Lane by lane
 * the same IEEE single operations in the same order as COMPOSITE_DIRECT
 * and SEG_ADD (a product, then a sum; no contraction), so that a rendered
 * pixel stays bit-identical to a mono render's while a segment costs a
 * few instructions instead of a second scalar composite. */
static inline __attribute__((always_inline)) void
over2_g1(float *lo, float *hi, float cc, float aa)
{
#if defined(__SSE2__)
    __m128 v = _mm_loadl_pi(_mm_setzero_ps(), (const __m64 *)(void *)lo);
    v = _mm_loadh_pi(v, (const __m64 *)(void *)hi);
    {
        /* (pshufd: one instruction where shufps needs a copy first) */
        const __m128 a = _mm_castsi128_ps(_mm_shuffle_epi32(
            _mm_castps_si128(v), _MM_SHUFFLE(3, 3, 1, 1)));
        const __m128 t = _mm_sub_ps(_mm_load_ps(vp_ones4), a);
        const __m128 s = _mm_setr_ps(cc, aa, cc, aa);
        v = _mm_add_ps(v, _mm_mul_ps(s, t));
    }
    _mm_storel_pi((__m64 *)(void *)lo, v);
    _mm_storeh_pi((__m64 *)(void *)hi, v);
#else
    const float t = 1.0f - lo[1], u = 1.0f - hi[1];
    lo[0] += cc * t;
    lo[1] += aa * t;
    hi[0] += cc * u;
    hi[1] += aa * u;
#endif
}

/* Whether a grey segment is empty: its opacity is +0 (a segment only
 * takes samples of opacity above 0), so its bits are 0, tested without a
 * float compare and its unordered case. */
static inline __attribute__((always_inline)) int
seg_empty_g1(const float *sg)
{
    uint32_t b;
    memcpy(&b, sg + 1, sizeof(b));
    return b == 0;
}

/* Grey left eye: a sample into rendered pixel px and its open segment sg
 * at once.  Returns whether the pixel reached maxopf; *opens whether the
 * segment was empty. */
static inline __attribute__((always_inline)) int
fused_g1(float *px, float *sg, float cc, float aa, float maxopf, int *opens)
{
    *opens = seg_empty_g1(sg);
    over2_g1(px, sg, cc, aa);
    return px[1] >= maxopf;
}

/* Middle eye, grey: a sample into the open segments sg0 and sg1 of the
 * two targets at once; *o0, *o1: whether each was empty (opens).
 * (close_if_full's two tests done on the same vector cost more,
 * measured.) */
static inline __attribute__((always_inline)) void
fused_seg2(float *sg0, float *sg1, float cc, float aa, int *o0, int *o1)
{
    *o0 = seg_empty_g1(sg0);
    *o1 = seg_empty_g1(sg1);
    over2_g1(sg0, sg1, cc, aa);
}

/* The segment of pixel p of target t opens: list it, and with
 * VP_REPROJECT_SUBPIXEL note this slice's sub-pixel offset, the segment's
 * (its first sample is usually the one that counts most: an offset
 * weighted over all its samples, measured, placed the images 0.3-1 dB
 * worse, and costs a multiply-add per sample) */
#define SEG_OPENS(t, p)                                                    \
    do {                                                                   \
        const uint32_t ix_ = (t)->rowbase + (uint32_t)(p);                 \
        (t)->open[(t)->nopen++] = ix_;                                     \
        if ((t)->sres != NULL) {                                           \
            (t)->sres[2 * (size_t)ix_] = (t)->ru;                          \
            (t)->sres[2 * (size_t)ix_ + 1] = (t)->rv;                      \
        }                                                                  \
    } while (0)

/* Nearest: add one sample to the open segment of pixel p of target t,
 * whose segment row is srow (the left eye's one target keeps it in a
 * local of the row loop).  "over" into a per-segment accumulator: the
 * segment's colour and opacity are built without dividing by a
 * transparency that can reach 0. */
#define SEG_ADD(t, srow, p)                                                \
    do {                                                                   \
        float *sg_ = (srow) + (size_t)(p) * PS;                            \
        float st_ = 1.0f - sg_[KCH];                                       \
        if (sg_[KCH] == 0.0f)   /* opens: aa_ > segmin >= 0 keeps it open */ \
            SEG_OPENS(t, p);                                               \
        for (c_ = 0; c_ < KCH; c_++)                                       \
            sg_[c_] += cc_[c_] * st_;                                      \
        sg_[KCH] += aa_ * st_;                                             \
    } while (0)

/* ... to every target that can still take it (target_run also hands a
 * segment that has made its target pixel opaque over to it).  CHECKED:
 * PIXEL_OPAQUE has just run target_run at p, so a target pixel that is
 * not marked opaque can take the sample. */
#define SEG_DELIVER(p, CHECKED)                                            \
    do {                                                                   \
        int e_;                                                            \
        for (e_ = 0; e_ < NEYES; e_++) {                                   \
            vpEyeTarget *t_ = &st->t[e_];                                  \
            if ((CHECKED) ? target_takes(t_, (p))                          \
                          : target_run(st, t_, (p), KCH) == 0) {           \
                SEG_ADD(t_, t_->srow, (p));                                \
                close_if_full(st, t_, (p), KCH);                           \
            }                                                              \
        }                                                                  \
    } while (0)

/* Pixels from p that every image can skip, 0 if one still takes samples
 * at p: the shortest of the eyes' runs. */
static inline __attribute__((always_inline)) int
skip_run(vpStereoTargets *st, uint32_t *lnk, int p, int end, int direct,
         const int CH, const int NE)
{
    int s = INT_MAX, e;
    if (direct) {
        if (lnk[p] == 0)
            return 0;
        s = opaque_run(lnk, p, end);
    }
    for (e = 0; e < NE; e++) {
        const int r = target_run(st, &st->t[e], p, CH);
        if (r == 0)
            return 0;
        if (r < s)
            s = r;
    }
    return s;
}

/* Middle eye (two targets, no rendered image): whether each target
 * takes a sample at p (*tk0, *tk1), and when neither does, the pixels
 * from p that both can skip (*s; returns 1).  Unlike target_run this
 * never closes a segment: every sample the middle eye delivers is
 * followed by close_if_full, and a flush empties what it composites, so
 * an open segment that would fill its target pixel has been closed
 * already (the images are those of target_run, byte for byte). */
static inline __attribute__((always_inline)) int
mid_skip(vpStereoTargets *st, int p, int *tk0, int *tk1, int *s)
{
    vpEyeTarget *t0 = &st->t[0], *t1 = &st->t[1];
    const int k0 = target_takes(t0, p), k1 = target_takes(t1, p);
    int r0, r1;
    *tk0 = k0;
    *tk1 = k1;
    if (k0 || k1)
        return 0;
    r0 = target_full_run(t0, p);
    r1 = target_full_run(t1, p);
    *s = r0 < r1 ? r0 : r1;
    return 1;
}

/* the common case, a rendered pixel still taking samples, stays inline;
 * the run found is kept for OPAQUE_RUN, which always follows */
#define PIXEL_OPAQUE(p)                                                    \
    ((!direct || lnk[p] != 0) &&                                           \
     (skip_s_ = skip_run(st, lnk, (p), lnk_end, direct, KCH, NEYES)) != 0)
#define OPAQUE_RUN(p) skip_s_

/* Middle eye, grey, after mid_skip at p (tk0_, tk1_): SEG_DELIVER's
 * work, both segments at once when both targets take the sample. */
#define MID_DELIVER(p)                                                     \
    do {                                                                   \
        if (tk0_ && tk1_) {                                                \
            int o0_, o1_;                                                  \
            fused_seg2(st->t[0].srow + (size_t)(p) * 2,                    \
                       st->t[1].srow + (size_t)(p) * 2, cc_[0], aa_,       \
                       &o0_, &o1_);                                        \
            if (o0_)                                                       \
                SEG_OPENS(&st->t[0], (p));                                 \
            if (o1_)                                                       \
                SEG_OPENS(&st->t[1], (p));                                 \
            close_if_full(st, &st->t[0], (p), KCH);                        \
            close_if_full(st, &st->t[1], (p), KCH);                        \
        } else {                                                           \
            vpEyeTarget *t_ = &st->t[tk0_ ? 0 : 1];                        \
            SEG_ADD(t_, t_->srow, (p));                                    \
            close_if_full(st, t_, (p), KCH);                               \
        }                                                                  \
    } while (0)

/* VP_HIDE_INT(x): x becomes a value the compiler cannot see through.  The
 * rare paths of the left eye's sample (a segment opens, the pixel fills)
 * index other rows by p; seen through, gcc 12 keeps such addresses as
 * induction variables of the sample loop, one more value stepped in
 * memory every sample and fewer registers for the rest (callgrind: 1.7 %
 * fewer instructions per LEFT+NEAREST pair at O=1.0, 2.3 % at O=0.2). */
#if defined(__GNUC__)
#define VP_HIDE_INT(x) __asm__("" : "+r"(x))
#else
#define VP_HIDE_INT(x) ((void)0)
#endif

/* Nearest.  While the rendered pixel is still taking samples its segment
 * takes them too, unchecked: the target pixel changes only at a flush,
 * and a flush onto an opaque target pixel drops the segment, so checking
 * here would only repeat work (the left eye alone has one target).  A
 * rendered pixel that is opaque goes on feeding the targets that can
 * still take samples. */
#define SAMPLE_AND_COMPOSITE_X(p, CHECKED)                                 \
    do {                                                                   \
        RESAMPLE();                                                        \
        if (aa_ > segmin) {                                                \
            if (direct && lnk[p] == 0) {                                   \
                int full_ = 0;                                             \
                if (KCH == 1 && NEYES == 1) {                              \
                    int op_;                                               \
                    float *px2_ = row + (size_t)(p) * 2;                   \
                    full_ = fused_g1(px2_, (float *)((uintptr_t)px2_ +     \
                                                     sgoff),               \
                                     cc_[0], aa_, maxopf, &op_);           \
                    if (op_) {                                             \
                        int ph_ = (p);                                     \
                        VP_HIDE_INT(ph_);                                  \
                        SEG_OPENS(&st->t[0], ph_);                         \
                    }                                                      \
                    ncomp++;                                               \
                    if (full_)                                             \
                        lnk[p] = 1;                                        \
                } else {                                                   \
                    COMPOSITE_DIRECT(p, full_ = 1);                        \
                    SEG_ADD(&st->t[0], srow0, (p));                        \
                }                                                          \
                if (full_) {                                               \
                    int ph_ = (p);                                         \
                    VP_HIDE_INT(ph_);                                      \
                    if (target_takes(&st->t[0], ph_))                      \
                        close_if_full(st, &st->t[0], ph_, KCH);            \
                }                                                          \
            } else {                                                       \
                DELIVER_(p, CHECKED);                                      \
            }                                                              \
        } else if (aa_ > minop && direct && lnk[p] == 0) {                 \
            /* VP_MIN_VOXEL_OPACITY < 0: the rendered pixel takes a        \
             * sample of opacity 0 as a mono render does; no segment does, \
             * as a segment of opacity 0 looks empty and would be listed   \
             * as opening again at every such sample (fuzz_render found    \
             * the list overflowing: render-stereo-zero-opacity.rnd) */    \
            COMPOSITE_DIRECT(p, (void)0);                                  \
        }                                                                  \
    } while (0)
#define SAMPLE_AND_COMPOSITE(p) SAMPLE_AND_COMPOSITE_X(p, 0)
#define SAMPLE_AND_COMPOSITE_CHECKED(p) SAMPLE_AND_COMPOSITE_X(p, 1)

/* one kernel set per target count: the left eye has one target, the
 * middle eye two, and a constant count unrolls the per-target loops.
 * DELIVER_: a sample for the targets when the rendered pixel takes none
 * (the middle eye's grey kernels redefine it, and PIXEL_OPAQUE, below) */
#define DELIVER_(p, CHECKED) SEG_DELIVER(p, CHECKED)

#define KNAME compsl_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

#define KNAME compsl_g1_r4
#define KCH 1
#define KSHADE 0
#define KSTEREO 1
#define KEYES 1
#define KREC4 1
#include "composite_body.h"

#define KNAME compsl_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

#define KNAME compsl_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

#define KNAME compsl_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

#define KNAME compsl_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

#define KNAME compsl_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 1
#define KEYES 1
#include "composite_body.h"

/* The middle eye's grey kernels: mid_skip's tests, kept for MID_DELIVER,
 * and both segments in one pass (fused_seg2) */
#undef MID2_
#define MID2_ (KCH == 1)
#undef PIXEL_OPAQUE
#define PIXEL_OPAQUE(p)                                                    \
    (MID2_ ? mid_skip(st, (p), &tk0_, &tk1_, &skip_s_) :                   \
     (skip_s_ = skip_run(st, lnk, (p), lnk_end, direct, KCH, NEYES)) != 0)
#undef DELIVER_
#define DELIVER_(p, CHECKED)                                               \
    do {                                                                   \
        if (MID2_ && (CHECKED))                                            \
            MID_DELIVER(p);                                                \
        else                                                               \
            SEG_DELIVER(p, CHECKED);                                       \
    } while (0)

#define KNAME compsm_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#define KNAME compsm_g1_r4
#define KCH 1
#define KSHADE 0
#define KSTEREO 1
#define KEYES 2
#define KREC4 1
#include "composite_body.h"

#define KNAME compsm_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#define KNAME compsm_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#define KNAME compsm_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#define KNAME compsm_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#define KNAME compsm_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 1
#define KEYES 2
#include "composite_body.h"

#undef PIXEL_OPAQUE
#define PIXEL_OPAQUE(p)                                                    \
    ((!direct || lnk[p] != 0) &&                                           \
     (skip_s_ = skip_run(st, lnk, (p), lnk_end, direct, KCH, NEYES)) != 0)
#undef SAMPLE_AND_COMPOSITE
#undef SAMPLE_AND_COMPOSITE_CHECKED
/* Linear: every sample, re-sampled with the target's own weights, goes
 * straight into the target image. */
#define SAMPLE_AND_COMPOSITE_CHECKED(p) SAMPLE_AND_COMPOSITE(p)
#define SAMPLE_AND_COMPOSITE(p)                                            \
    do {                                                                   \
        RESAMPLE();                                                        \
        if (direct && aa_ > minop && lnk[p] == 0)                          \
            COMPOSITE_DIRECT(p, (void)0);                                  \
        LIN_DELIVER(p);                                                    \
    } while (0)

#define KNAME compl_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 2
#include "composite_body.h"

#define KNAME compl_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 2
#include "composite_body.h"

#define KNAME compl_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 2
#include "composite_body.h"

#define KNAME compl_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 2
#include "composite_body.h"

#define KNAME compl_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 2
#include "composite_body.h"

#define KNAME compl_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 2
#include "composite_body.h"

/* ---------------------------------------------------------------------
 * Nearest re-projection with segments read off the rendered pixel's own
 * sums.  A rendered pixel's colour C and opacity A are its samples'
 * front-to-back "over"; the samples it took since slice k0 form the
 * segment
 *     C_seg = (C - C0) / (1 - A0),   A_seg = (A - A0) / (1 - A0),
 * where (C0, A0) were its sums at k0.  So while the pixel takes samples
 * a composited sample costs what it costs in a mono render: the kernel is
 * the mono loop.  Segments are read off where a target's integer offset
 * changes (the same slices for every pixel: a flush scans the pixels
 * samples can have reached) and where the pixel fills.  1 - A0 stays
 * above the guard VP_SUM_GUARD: from the guard on (possible only with a
 * ray cutoff above 1 - guard) and once the rendered pixel is full while
 * its target pixel is not, the pixel's segment is an explicit
 * accumulator, as in the kernels above.
 *
 * Error: the pixel's sums carry a rounding error of at most about
 * 2^-24 per sample; dividing by 1 - A0 >= guard multiplies it by at most
 * 1/guard = 32, so a segment of n samples is within about n * 2^-19 of
 * the explicit accumulator's (a grey level is 2^-8 of full scale).  The
 * target eye's opacity correction is applied once per segment in both.
 * ------------------------------------------------------------------- */

#define VP_SUM_GUARD (1.0 / 32.0)

static inline int sum_band_row(const vpStereoTargets *st, int r)
{
    return st->band_count <= 1 ||
           (r / VP_BAND_ROWS) % st->band_count == st->band;
}

/* 64 bits of a row of n bits (nw words) from bit b on; bits outside the
 * row read as 1 (a target pixel off the image takes nothing). */
static inline uint64_t sum_word(const uint64_t *row, int nw, int n, int w)
{
    uint64_t x;
    if (w < 0 || w >= nw)
        return ~UINT64_C(0);
    x = row[w];
    if (w == nw - 1 && (n & 63) != 0)
        x |= ~UINT64_C(0) << (n & 63);
    return x;
}

static inline uint64_t sum_bits(const uint64_t *row, int nw, int n, int b)
{
    const int o = b & 63, w = (b - o) / 64;
    uint64_t x = sum_word(row, nw, n, w) >> o;
    if (o != 0)
        x |= sum_word(row, nw, n, w + 1) << (64 - o);
    return x;
}

/* "over" of segment (col, a) onto target pixel px (column q of a row
 * whose full-pixel bits are fullrow), with the target's opacity
 * correction; returns whether the pixel is full. */
static inline __attribute__((always_inline)) int
sum_onto(const vpStereoTargets *st, vpEyeTarget *t, float *px,
         uint64_t *fullrow, unsigned q, float a, float *col, const int CH)
{
    float tt;
    int c;
    if (t->correct)
        correct(t, &a, col, CH);
    tt = 1.0f - px[CH];
    for (c = 0; c < CH; c++)
        px[c] += col[c] * tt;
    px[CH] += a * tt;
    t->composites++;
    if (px[CH] >= st->max_opacity_f) {
        fullrow[q >> 6] |= UINT64_C(1) << (q & 63);
        return 1;
    }
    return 0;
}

/* Whether target pixel q of a row whose full-pixel bits are fullrow is
 * full: its bit, set where a segment took it to the ray cutoff (as a
 * render's link is set after the sample that gets there; its opacity
 * alone would call an empty pixel full at a cutoff of 0). */
static inline int sum_tfull(const uint64_t *fullrow, unsigned q)
{
    return (int)((fullrow[q >> 6] >> (q & 63)) & 1u);
}

/* Rendered pixel x of row r, target t, and the sample cc (colour, then
 * opacity at 3) it has just taken (fill: 1, the pixel reached the fill
 * hook's opacity) or that reached it while it was pending (fill: 0).
 * Returns whether the target still takes samples at x afterwards.
 *
 * The pixel's segment becomes an explicit accumulator for that target
 * (bit t->expl): the segment so far, read off the sums, then each later
 * sample, the pixel's own below the guard, or those it gets as pending;
 * a segment that would fill the target pixel goes onto it at once, where
 * the target's own render stops.
 * While a pixel is implicit its slot in t->seg holds its sums at the
 * segment's start. */
static inline __attribute__((always_inline)) int
sum_event(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
          const float *cc, int fill, const int CH)
{
    const int PS = CH + 1, W = st->width, mw = st->mw;
    const float maxopf = st->max_opacity_f;
    const int tr = r + t->nv;
    const unsigned TW = (unsigned)t->ib->width;
    const unsigned q = x + (unsigned)t->nu;
    const float *px = st->rpix + ((size_t)r * W + x) * PS;
    float *sg = t->seg + ((size_t)r * W + x) * PS, *tp = NULL;
    uint64_t *const xrow = t->expl + (size_t)r * mw;
    const uint64_t bit = UINT64_C(1) << (x & 63);
    float a = 0.0f, col[3];
    int c;
    if (tr >= 0 && tr < t->ib->height && q < TW) {  /* (unsigned q) */
        tp = t->ib->pix + ((size_t)tr * TW + q) * PS;
        if (sum_tfull(t->full + (size_t)tr * t->fullw, q))
            tp = NULL;          /* full: takes nothing */
    }
    if (fill && !(xrow[x >> 6] & bit)) {
        const float sa = sg[CH];
        if (tp != NULL) {
            const float d = 1.0f - sa;
            if (sa == 0.0f) {
                a = px[CH];     /* the ray's first segment */
                for (c = 0; c < CH; c++)
                    col[c] = px[c];
            } else {
                const float inv = 1.0f / d;
                a = (px[CH] - sa) * inv;
                for (c = 0; c < CH; c++)
                    col[c] = (px[c] - sg[c]) * inv;
            }
        }
        xrow[x >> 6] |= bit;
        for (c = 0; c <= CH; c++)
            sg[c] = 0.0f;
        if (tp == NULL)
            return 0;
        if (!(a > 0.0f))
            return 1;
    } else {
        if (tp == NULL)
            return 0;
        a = sg[CH];
        for (c = 0; c < CH; c++)
            col[c] = sg[c];
        if (cc[3] > st->seg_min) {
            const float u = 1.0f - a;
            for (c = 0; c < CH; c++)
                col[c] += cc[c] * u;
            a += cc[3] * u;
        }
        if (!(a > 0.0f))
            return 1;
    }
    if (tp[CH] + a * (1.0f - tp[CH]) >= maxopf) {
        /* fills the target pixel: onto it now */
        for (c = 0; c <= CH; c++)
            sg[c] = 0.0f;
        if (sum_onto(st, t, tp, t->full + (size_t)tr * t->fullw, q, a, col,
                     CH))
            return 0;
        return 1;               /* rounding: not full after all */
    }
    if (!(sg[CH] > 0.0f))
        t->open[t->nopen++] = (uint32_t)((size_t)r * W + x);
    for (c = 0; c < CH; c++)
        sg[c] = col[c];
    sg[CH] = a;
    return 1;
}

static __attribute__((noinline)) int
vp_sum_event_g(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
               const float *cc, int fill)
{
    return sum_event(st, t, r, x, cc, fill, 1);
}
static __attribute__((noinline)) int
vp_sum_event_c(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
               const float *cc, int fill)
{
    return sum_event(st, t, r, x, cc, fill, 3);
}

/* The fill events of rendered row r, queued by the sample loop (columns
 * su + p: the pixel reached the fill hook's opacity with the queued
 * sample); a full pixel's link is set as in a mono render and, where a
 * target still takes samples, its bit in t->pend.  (The loop queues and
 * this runs after the row, so that the loop keeps the mono loop's
 * registers.) */
static inline __attribute__((always_inline)) void
sum_events_body(vpStereoTargets *st, int r, int su, int n, const int CH,
                const int NE)
{
    const int PS = CH + 1, W = st->width, mw = st->mw;
    const float maxopf = st->max_opacity_f;
    const float *const rrow = st->rpix + (size_t)r * W * PS;
    uint32_t *const rlnk = st->rlnk + (size_t)r * W;
    uint64_t *const frow = st->fullr + (size_t)r * mw;
    int i, e;
    for (i = 0; i < n; i++) {
        const unsigned x = (unsigned)(su + st->fq[i]);
        const float *cc = st->fqs + (size_t)i * 4;
        const uint64_t bit = UINT64_C(1) << (x & 63);
        const int full = rrow[(size_t)x * PS + CH] >= maxopf;
        if (full && NE == 1) {
            /* the common case inline (sum_event's first branch): a full
             * implicit pixel whose segment fills its target pixel */
            vpEyeTarget *t = &st->t[0];
            const int tr = r + t->nv;
            const unsigned q = x + (unsigned)t->nu;
            uint64_t *xw = t->expl + (size_t)r * mw + (x >> 6);
            if (tr >= 0 && tr < t->ib->height &&
                q < (unsigned)t->ib->width && !(*xw & bit)) {
                const float *px = rrow + (size_t)x * PS;
                float *tp = t->ib->pix + ((size_t)tr * t->ib->width + q) * PS;
                float *sg = t->seg + ((size_t)r * W + x) * PS;
                const float ta = tp[CH], sa = sg[CH];
                float a, col[3];
                int c;
                if (sa == 0.0f) {
                    a = px[CH];
                    for (c = 0; c < CH; c++)
                        col[c] = px[c];
                } else {
                    const float inv = 1.0f / (1.0f - sa);
                    a = (px[CH] - sa) * inv;
                    for (c = 0; c < CH; c++)
                        col[c] = (px[c] - sg[c]) * inv;
                }
                if (!sum_tfull(t->full + (size_t)tr * t->fullw, q) &&
                    a > 0.0f && ta + a * (1.0f - ta) >= maxopf) {
                    *xw |= bit;
                    for (c = 0; c <= CH; c++)
                        sg[c] = 0.0f;
                    if (sum_onto(st, t, tp, t->full + (size_t)tr * t->fullw,
                                 q, a, col, CH)) {
                        rlnk[x] = 1;
                        frow[x >> 6] |= bit;
                        continue;
                    }
                    /* rounding: not full after all, so pending */
                    t->pend[(size_t)r * mw + (x >> 6)] |= bit;
                    t->npend[r]++;
                    st->npall[r]++;
                    rlnk[x] = 1;
                    frow[x >> 6] |= bit;
                    continue;
                }
            }
        }
        for (e = 0; e < NE; e++) {
            vpEyeTarget *t = &st->t[e];
            const int k = CH == 1 ? vp_sum_event_g(st, t, r, x, cc, 1)
                                  : vp_sum_event_c(st, t, r, x, cc, 1);
            if (full && k) {
                t->pend[(size_t)r * mw + (x >> 6)] |= bit;
                t->npend[r]++;
                st->npall[r]++;
            }
        }
        if (full) {
            rlnk[x] = 1;
            frow[x >> 6] |= bit;
        }
    }
}

/* A pending pixel's sample (cc: colour, opacity at 3) for target t:
 * into its explicit segment; when the target pixel takes no more, the
 * pixel is done for it. */
static inline __attribute__((always_inline)) void
sum_pend_body(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
              const float *cc, const int CH)
{
    if (sum_event(st, t, r, x, cc, 0, CH))
        return;
    t->pend[(size_t)r * st->mw + (x >> 6)] &= ~(UINT64_C(1) << (x & 63));
    t->npend[r]--;
    st->npall[r]--;
}

static __attribute__((noinline)) void
sum_pend_g(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
           const float *cc)
{
    sum_pend_body(st, t, r, x, cc, 1);
}
static __attribute__((noinline)) void
sum_pend_c(vpStereoTargets *st, vpEyeTarget *t, int r, unsigned x,
           const float *cc)
{
    sum_pend_body(st, t, r, x, cc, 3);
}

static __attribute__((noinline)) void
sum_events_g1(vpStereoTargets *st, int r, int su, int n)
{
    sum_events_body(st, r, su, n, 1, 1);
}
static __attribute__((noinline)) void
sum_events_g2(vpStereoTargets *st, int r, int su, int n)
{
    sum_events_body(st, r, su, n, 1, 2);
}
static __attribute__((noinline)) void
sum_events_c1(vpStereoTargets *st, int r, int su, int n)
{
    sum_events_body(st, r, su, n, 3, 1);
}
static __attribute__((noinline)) void
sum_events_c2(vpStereoTargets *st, int r, int su, int n)
{
    sum_events_body(st, r, su, n, 3, 2);
}

#define SUM_FILLS(R)                                                       \
    do {                                                                   \
        if (nfq_ != 0) {                                                   \
            if (KCH == 1 && NEYES == 1)                                    \
                sum_events_g1(st, (R), su, nfq_);                          \
            else if (KCH == 1)                                             \
                sum_events_g2(st, (R), su, nfq_);                          \
            else if (NEYES == 1)                                           \
                sum_events_c1(st, (R), su, nfq_);                          \
            else                                                           \
                sum_events_c2(st, (R), su, nfq_);                          \
        }                                                                  \
    } while (0)

/* The pixels x0 + i (i < 64) of a rendered row whose opacity differs
 * from their slot's, of those in cand. */
static inline __attribute__((always_inline)) uint64_t
sum_changed(const float *rp, const float *sp, int x0, uint64_t cand,
            const int CH)
{
    const int PS = CH + 1;
    uint64_t ch = 0;
#if defined(__SSE2__)
    if (CH == 1) {
        /* two grey pixels a vector: the opacity lanes are 1 and 3 */
        /* (every pair compared, without a branch on cand: the pairs a
         * flush skips are random, and mispredicted the test cost more) */
        const int lo = vp_ctz64(cand) & ~1, hi = 63 - vp_clz64(cand);
        int i;
        /* (a pair starting at hi would read a pixel past it, which can
         * be past the image: that pixel is compared alone) */
        const int pairs_end = (hi & 1) ? hi : hi - 1;
        for (i = lo; i < pairs_end; i += 2) {
            const __m128 a = _mm_loadu_ps(rp + (size_t)(x0 + i) * 2);
            const __m128 s = _mm_loadu_ps(sp + (size_t)(x0 + i) * 2);
            const int m = _mm_movemask_ps(_mm_cmpneq_ps(a, s));
            ch |= (uint64_t)(((m >> 1) & 1) | ((m >> 2) & 2)) << i;
        }
        if (!(hi & 1) && rp[(size_t)(x0 + hi) * 2 + 1] !=
                             sp[(size_t)(x0 + hi) * 2 + 1])
            ch |= UINT64_C(1) << hi;
        return ch & cand;
    }
#endif
    while (cand != 0) {
        const int i = vp_ctz64(cand);
        cand &= cand - 1;
        if (rp[(size_t)(x0 + i) * PS + CH] != sp[(size_t)(x0 + i) * PS + CH])
            ch |= UINT64_C(1) << i;
    }
    return ch;
}

/* A flush of target t: every segment since the last one onto its target
 * pixel, at the offset that held for it.  Implicit segments: the pixels
 * of the rectangle samples have reached whose opacity changed since the
 * slot took their sums (a change of colour alone, by rounding, stays in
 * the sums for the next segment); a full pixel's segment ends there, and
 * its slot becomes an empty accumulator.  Explicit ones: the list of open
 * segments.  At the last flush (last) every slot is left zero, as the
 * next render expects. */
static inline __attribute__((always_inline)) void
sum_flush_body(vpStereoTargets *st, vpEyeTarget *t, int last, const int CH)
{
    const int PS = CH + 1, W = st->width, mw = st->mw;
    const int TW = t->ib->width, TH = t->ib->height;
    const int w0 = st->clo >> 6, w1 = st->chi >> 6;
    int r, c, w;
    size_t n;
    for (r = st->rlo; r <= st->rhi; r++) {
        uint64_t *xm = t->expl + (size_t)r * mw;
        const uint64_t *fr = st->fullr + (size_t)r * mw;
        const float *rp = st->rpix + (size_t)r * W * PS;
        float *sp = t->seg + (size_t)r * W * PS;
        const int tr = r + t->nv;
        const int onrow = tr >= 0 && tr < TH;
        float *tp = t->ib->pix + (size_t)(onrow ? tr : 0) * TW * PS;
        uint64_t *fullrow = t->full + (size_t)(onrow ? tr : 0) * t->fullw;
        if (!sum_band_row(st, r))
            continue;
        for (w = w0; w <= w1; w++) {
            uint64_t cand = ~xm[w];
            if (w == w0)
                cand &= ~UINT64_C(0) << (st->clo & 63);
            if (w == w1 && (st->chi & 63) != 63)
                cand &= (UINT64_C(1) << ((st->chi & 63) + 1)) - 1;
            if (cand == 0)
                continue;
            if (last) {
                /* every implicit pixel with sums: its slot goes back to
                 * zero, after its last segment */
                uint64_t k = cand;
                while (k != 0) {
                    const int x = 64 * w + vp_ctz64(k);
                    const float *a = rp + (size_t)x * PS;
                    float *s = sp + (size_t)x * PS;
                    k &= k - 1;
                    if (a[CH] == 0.0f)
                        continue;
                    if (a[CH] != s[CH]) {
                        const unsigned q = (unsigned)(x + t->nu);
                        if (onrow && q < (unsigned)TW) {
                            float *px = tp + (size_t)q * PS;
                            if (!sum_tfull(fullrow, q)) {
                                const float inv = 1.0f / (1.0f - s[CH]);
                                float col[3];
                                for (c = 0; c < CH; c++)
                                    col[c] = (a[c] - s[c]) * inv;
                                sum_onto(st, t, px, fullrow, q,
                                         (a[CH] - s[CH]) * inv, col, CH);
                            }
                        }
                    }
                    for (c = 0; c <= CH; c++)
                        s[c] = 0.0f;
                }
                continue;
            }
            cand = sum_changed(rp, sp, 64 * w, cand, CH);
            xm[w] |= cand & fr[w];
            while (cand != 0) {
                const int x = 64 * w + vp_ctz64(cand);
                const float *a = rp + (size_t)x * PS;
                float *s = sp + (size_t)x * PS;
                const unsigned q = (unsigned)(x + t->nu);
                cand &= cand - 1;
                if (onrow && q < (unsigned)TW) {
                    float *px = tp + (size_t)q * PS;
                    if (!sum_tfull(fullrow, q)) {
                        const float inv = 1.0f / (1.0f - s[CH]);
                        float col[3];
                        for (c = 0; c < CH; c++)
                            col[c] = (a[c] - s[c]) * inv;
                        sum_onto(st, t, px, fullrow, q,
                                 (a[CH] - s[CH]) * inv, col, CH);
                    }
                }
                if (fr[w] & (UINT64_C(1) << (x & 63)))
                    for (c = 0; c <= CH; c++)
                        s[c] = 0.0f;
                else
                    for (c = 0; c <= CH; c++)
                        s[c] = a[c];
            }
        }
    }
    for (n = 0; n < t->nopen; n++) {
        const size_t idx = t->open[n];
        float *sg = t->seg + idx * PS;
        int rr, x;
        if (!(sg[CH] > 0.0f))
            continue;       /* closed early, and emptied */
        sum_rowcol(st, idx, &rr, &x);
        {
            const int tr = rr + t->nv;
            const unsigned q = (unsigned)(x + t->nu);
            if (tr >= 0 && tr < TH && q < (unsigned)TW) {
                float *px = t->ib->pix + ((size_t)tr * TW + q) * PS;
                if (!sum_tfull(t->full + (size_t)tr * t->fullw, q)) {
                    float col[3];
                    for (c = 0; c < CH; c++)
                        col[c] = sg[c];
                    sum_onto(st, t, px, t->full + (size_t)tr * t->fullw, q,
                             sg[CH], col, CH);
                }
            }
        }
        for (c = 0; c <= CH; c++)
            sg[c] = 0.0f;
    }
    t->nopen = 0;
}

static void sum_flush(vpStereoTargets *st, vpEyeTarget *t, int last)
{
    if (st->channels == 1)
        sum_flush_body(st, t, last, 1);
    else
        sum_flush_body(st, t, last, 3);
}

/* a flush where an offset changes (not the last) */
static void sum_flush_mid(vpStereoTargets *st, vpEyeTarget *t)
{
    sum_flush(st, t, 0);
}

/* After the offsets of the targets in moved (bit e) changed, and they
 * were flushed: per such target the full rendered pixels whose new target
 * pixel still takes samples, from the bit masks.  (Not for the others: a
 * full pixel whose segment fills its target pixel is composited at that
 * target's next flush, and until then its target pixel does not look
 * full.) */
static void sum_pending(vpStereoTargets *st, int moved)
{
    const int mw = st->mw;
    const int w0 = st->clo >> 6, w1 = st->chi >> 6;
    int r, w, e;
    for (r = st->rlo; r <= st->rhi; r++) {
        const uint64_t *fr = st->fullr + (size_t)r * mw;
        int all = 0;
        if (!sum_band_row(st, r))
            continue;
        for (e = 0; e < st->count; e++) {
            vpEyeTarget *t = &st->t[e];
            uint64_t *pm = t->pend + (size_t)r * mw;
            const int tr = r + t->nv;
            int n = 0;
            if (!((moved >> e) & 1)) {
                all += t->npend[r];
                continue;
            }
            for (w = w0; w <= w1; w++) {
                uint64_t x = 0;
                if (fr[w] != 0 && tr >= 0 && tr < t->ib->height) {
                    x = fr[w] & ~sum_bits(t->full + (size_t)tr * t->fullw,
                                          t->fullw, t->ib->width,
                                          64 * w + t->nu);
                    n += (int)vp_popcount64(x);
                }
                pm[w] = x;
            }
            t->npend[r] = n;
            all += n;
        }
        st->npall[r] = all;
    }
}

/* Per slice: each target's offset, rounded; a flush where it changes;
 * the rectangle grows by the slice's reach. */
static void vp_sum_slice(vpKArgs *ka, vpStereoTargets *st, int k,
                         double slu, double slv, int su, int sv)
{
    int e, remap = 0, moved = 0;
    const int *box = ka->rle->slice_box + 4 * (size_t)k;
    for (e = 0; e < st->count; e++) {
        if (target_offset(st, &st->t[e], k, slu, slv, sum_flush_mid, &remap))
            moved |= 1 << e;
    }
    /* the barrier as in vp_stereo_slice: a row offset change hands target
     * rows to other threads, and sum_pending reads the new ones */
    if (remap && st->barrier != NULL)
        vp_barrier_wait(st->barrier);
    if (moved && st->rlo <= st->rhi)
        sum_pending(st, moved);
    if (box[0] <= box[1]) {
        /* pixel p of row j takes voxels p-1 and p of scanlines j-1, j */
        const int r0 = sv + box[2], r1 = sv + box[3] + 1;
        const int c0 = su + box[0], c1 = su + box[1] + 1;
        if (r0 < st->rlo) st->rlo = r0;
        if (r1 > st->rhi) st->rhi = r1 < st->height ? r1 : st->height - 1;
        if (c0 < st->clo) st->clo = c0;
        if (c1 > st->chi) st->chi = c1 < st->width ? c1 : st->width - 1;
    }
}

/* A row of a slice, for the pending sampler: the two voxel scanlines
 * (mask, counts, records), the rendered row and column offset, the depth
 * cue and the bilinear weights (TL, TR, BL, BR). */
typedef struct {
    const uint64_t *tm, *bm;
    const uint32_t *tb, *bb;
    const unsigned char *td0, *bd0;
    int r, su;
    float sdc;
    float w[4];
} vpSumRow;

/* The voxel at i of a scanline (mask m, counts b, records d0), or NULL
 * when it is transparent or off the scanline. */
static inline const unsigned char *
sum_voxel(const uint64_t *m, const uint32_t *b, const unsigned char *d0,
          int i, int n, int bpv)
{
    uint64_t w;
    unsigned o;
    if (i < 0 || i >= n)
        return NULL;
    w = m[i >> 6];
    o = (unsigned)i & 63u;
    if (!((w >> o) & 1u))
        return NULL;
    return d0 + (size_t)(b[i >> 6] +
                         vp_popcount64(w & ((UINT64_C(1) << o) - 1))) * bpv;
}

/* Whether voxel p-1 or p of a scanline of n voxels (mask m) is there. */
static inline unsigned sum_voxel_bits(const uint64_t *m, int p, int n)
{
    unsigned b = 0;
    if (p < n)
        b = (unsigned)(m[p >> 6] >> (p & 63)) & 1u;
    if (p > 0)
        b |= (unsigned)(m[(p - 1) >> 6] >> ((p - 1) & 63)) & 1u;
    return b;
}

#define SUM_VOXEL(rec, a, c, LOAD)                                         \
    do {                                                                   \
        if ((rec) != NULL) { LOAD(rec, a, c); }                            \
        else { int z_; (a) = 0.0f; for (z_ = 0; z_ < KCH; z_++) (c)[z_] = 0.0f; } \
    } while (0)

#undef PIXEL_OPAQUE
#undef OPAQUE_RUN
#undef SAMPLE_AND_COMPOSITE
#undef SAMPLE_AND_COMPOSITE_CHECKED
#define PIXEL_OPAQUE(p) (lnk[p] != 0)
#define OPAQUE_RUN(p) OPAQUE_RUN_MONO(p)
/* the pixel queued with its sample (colour, opacity at 3) for SUM_FILLS */
#define SUM_QUEUE(p)                                                       \
    do {                                                                   \
        float *fs_ = st->fqs + (size_t)nfq_ * 4;                           \
        for (c_ = 0; c_ < KCH; c_++)                                       \
            fs_[c_] = cc_[c_];                                             \
        fs_[3] = aa_;                                                      \
        st->fq[nfq_++] = (p);                                              \
    } while (0)
/* the mono sample, with the fill hook where the mono one marks the pixel
 * opaque */
#define SAMPLE_AND_COMPOSITE(p)                                            \
    do {                                                                   \
        RESAMPLE();                                                        \
        if (aa_ > minop && lnk[p] == 0)                                    \
            COMPOSITE_OVER(p, fillop, SUM_QUEUE(p));                       \
    } while (0)
#define SAMPLE_AND_COMPOSITE_CHECKED(p) SAMPLE_AND_COMPOSITE(p)

#define KNAME comps1_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps1_g1_r4
#define KCH 1
#define KSHADE 0
#define KSTEREO 3
#define KEYES 1
#define KREC4 1
#include "composite_body.h"

#define KNAME comps1_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps1_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps1_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps1_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps1_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 3
#define KEYES 1
#include "composite_body.h"

#define KNAME comps2_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

#define KNAME comps2_g1_r4
#define KCH 1
#define KSHADE 0
#define KSTEREO 3
#define KEYES 2
#define KREC4 1
#include "composite_body.h"

#define KNAME comps2_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

#define KNAME comps2_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

#define KNAME comps2_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

#define KNAME comps2_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

#define KNAME comps2_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 3
#define KEYES 2
#include "composite_body.h"

/* [one target, two][shading][gray, rgb] */
static const vpKernel sum_kernels[2][3][2] = {
    { { comps1_g1, comps1_c1 },
      { comps1_gn, comps1_cn },
      { comps1_gp, comps1_cp } },
    { { comps2_g1, comps2_c1 },
      { comps2_gn, comps2_cn },
      { comps2_gp, comps2_cp } },
};


/* [nearest, one target; nearest, two; linear][shading][gray, rgb] */
static const vpKernel stereo_kernels[3][3][2] = {
    { { compsl_g1, compsl_c1 },
      { compsl_gn, compsl_cn },
      { compsl_gp, compsl_cp } },
    { { compsm_g1, compsm_c1 },
      { compsm_gn, compsm_cn },
      { compsm_gp, compsm_cp } },
    { { compl_g1, compl_c1 },
      { compl_gn, compl_cn },
      { compl_gp, compl_cp } },
};

/* the flushes after the last slice */
static void stereo_finish(vpStereoTargets *st)
{
    int e;
    if (!st->linear)
        for (e = 0; e < st->count; e++)
            if (st->t[e].started) {
                if (st->sums)
                    sum_flush(st, &st->t[e], 1);
                else
                    stereo_flush(st, &st->t[e]);
            }
}

/* VP_REPROJECT_SUBPIXEL.  A segment lands on the target pixel of the
 * offset rounded to whole pixels, while its samples belong up to half a
 * pixel away, by the remainder at their slices: the error zero-order
 * re-projection cannot represent (below a quarter of a degree, nearest
 * re-projection is no better than copying the rendered eye).  Each target
 * pixel's content, which came from segments of mean remainder d = racc /
 * opacity, belongs at q + d, so pixel q takes the image at q - d,
 * bilinearly, from copies of the rows as they were before this pass (d
 * is at most half a pixel: rows y-1, y and y+1).  The copies have an
 * empty pixel at each end, and the row and column of the four taps are
 * picked by index, not by branches on the signs of d (random from pixel
 * to pixel).  A pixel nothing reached stays empty. */
static inline __attribute__((always_inline)) void
shift_body(vpIntImage *ib, float *racc, float *rows, const int CH)
{
    const int W = ib->width, H = ib->height;
    const int PS = CH + 1;
    const size_t rs = (size_t)W * PS, prs = rs + 2 * (size_t)PS;
    float *sel[3];
    int x, y, c;
    if (W <= 0 || H <= 0)
        return;
    /* sel[0..2]: rows y-1, y, y+1 as they were, from the second pixel */
    for (c = 0; c < 3; c++) {
        sel[c] = rows + c * prs + PS;
        memset(rows + c * prs, 0, prs * sizeof(float));
    }
    memcpy(sel[1], ib->pix, rs * sizeof(float));
    if (H > 1)
        memcpy(sel[2], ib->pix + rs, rs * sizeof(float));
    for (y = 0; y < H; y++) {
        float *const out = ib->pix + (size_t)y * rs;
        float *const ra = racc + (size_t)y * W * 2;
        const float *const cur = sel[1];
        int lo, hi;
        vp_row_extent(cur, W, PS, &lo, &hi);
        for (x = lo; x <= hi; x++) {
            const float A = cur[(size_t)x * PS + CH];
            float du, dv, sx, sy, fx, fy, w0, w1, w2, w3, inv;
            const float *r0, *r1;
            int x0, y0;
            if (!(A > 0.0f))
                continue;
            inv = 1.0f / A;
            du = ra[2 * x] * inv;
            dv = ra[2 * x + 1] * inv;
            ra[2 * x] = ra[2 * x + 1] = 0.0f;   /* ready for the next render */
            if (du == 0.0f && dv == 0.0f)
                continue;           /* (angle 0: every pixel) */
            /* at most half a pixel (NaN from absurd input: -1/2); written
             * as maxss / minss operate, not as calls to fmaxf / fminf */
            du = du > -0.5f ? du : -0.5f;
            du = du < 0.5f ? du : 0.5f;
            dv = dv > -0.5f ? dv : -0.5f;
            dv = dv < 0.5f ? dv : 0.5f;
            /* q - d lies in [x0, x0 + 1] x [y0, y0 + 1]; sx, sy > -1, so
             * the truncation of s + 1 is floor(s) + 1 */
            sx = (float)x - du;
            sy = (float)y - dv;
            x0 = (int)(sx + 1.0f) - 1;
            y0 = (int)(sy + 1.0f) - 1;
            fx = sx - (float)x0;
            fy = sy - (float)y0;
            r0 = sel[y0 - y + 1] + (ptrdiff_t)x0 * PS;
            r1 = sel[y0 - y + 2] + (ptrdiff_t)x0 * PS;
            w0 = (1.0f - fx) * (1.0f - fy);
            w1 = fx * (1.0f - fy);
            w2 = (1.0f - fx) * fy;
            w3 = fx * fy;
#if defined(__SSE2__)
            if (CH == 1) {
                /* grey: each row's two taps are four adjacent floats */
                const __m128 s0 = _mm_mul_ps(_mm_loadu_ps(r0),
                                             _mm_setr_ps(w0, w0, w1, w1));
                const __m128 s1 = _mm_mul_ps(_mm_loadu_ps(r1),
                                             _mm_setr_ps(w2, w2, w3, w3));
                __m128 s = _mm_add_ps(s0, s1);
                s = _mm_add_ps(s, _mm_movehl_ps(s, s));
                _mm_storel_pi((__m64 *)(void *)(out + (size_t)x * 2), s);
                continue;
            }
#endif
            /* (summed in the grey vector's order, so that a colour image
             * of grey data gets the grey image's bytes in every channel:
             * test_grey_kernels_match_rgb) */
#if defined(__GNUC__)
#pragma GCC unroll 4
#endif
            for (c = 0; c < PS; c++)
                out[(size_t)x * PS + c] = (w0 * r0[c] + w2 * r1[c]) +
                                          (w1 * r0[PS + c] + w3 * r1[PS + c]);
        }
        /* rotate: the next row's copy comes from rows not yet moved */
        {
            float *const t = sel[0];
            sel[0] = sel[1];
            sel[1] = sel[2];
            sel[2] = t;
            if (y + 2 < H)
                memcpy(t, ib->pix + (size_t)(y + 2) * rs, rs * sizeof(float));
            else
                memset(t, 0, rs * sizeof(float));
        }
    }
    /* The copies sit after the sums in one buffer, where a later render
     * with a larger target image has sums: they must be left zero too. */
    memset(rows, 0, 3 * prs * sizeof(float));
}

/* with the channel count a constant, the per-pixel loops unroll */
void vp_subpixel_shift(vpIntImage *ib, float *racc, float *rows)
{
    if (ib->channels == 1)
        shift_body(ib, racc, rows, 1);
    else
        shift_body(ib, racc, rows, 3);
}

typedef struct {
    vpKArgs ka[VP_MAX_THREADS];
    vpStereoTargets st[VP_MAX_THREADS];
    vpBarrier barrier;
    vpKernel kernel;
} vpStereoBands;

static void stereo_band(void *arg, int index, int count)
{
    vpStereoBands *b = arg;
    (void)count;
    b->kernel(&b->ka[index]);
    /* the last mapping holds to the end: this band's target rows are its
     * own, whatever the others are still doing */
    stereo_finish(&b->st[index]);
}

/* The stereo pass over n threads, each with its own copy of the targets
 * (row cursors, counters, a share of the open-segment lists sized to its
 * rows).  Returns 0 when done; -1 if the threads could not start and -2
 * if memory ran out (nothing written either way). */
static int stereo_bands(vpContext *vpc, vpKArgs *ka, vpKernel kernel, int n)
{
    vpStereoTargets *st = ka->st;
    vpStereoBands *b = vp_alloc(vpc, sizeof(*b), "stereo thread bands");
    size_t off = 0;
    int i, e, r, ok;
    if (b == NULL)
        return -2;
    if (vp_barrier_init(&b->barrier, n) != 0) {
        vp_free(vpc, b);
        return -1;
    }
    b->kernel = kernel;
    for (i = 0; i < n; i++) {
        size_t rows = 0;
        for (r = 0; r < st->height; r++)
            rows += (r / VP_BAND_ROWS) % n == i;
        b->st[i] = *st;
        b->st[i].barrier = &b->barrier;
        b->st[i].band = i;
        b->st[i].band_count = n;
        if (st->sums) {
            b->st[i].fqs = st->fqs + (size_t)i * (st->width + 1) * 4;
            b->st[i].fq = st->fq + (size_t)i * (st->width + 1);
        }
        for (e = 0; e < st->count; e++) {
            b->st[i].t[e].nopen = 0;
            if (!st->linear)
                b->st[i].t[e].open = st->t[e].open + off;
        }
        off += rows * (size_t)st->width;
        b->ka[i] = *ka;
        b->ka[i].st = &b->st[i];
        b->ka[i].band = i;
        b->ka[i].band_count = n;
        b->ka[i].composites = 0;
    }
    ok = vp_parallel_pool_all(vpc, n, stereo_band, b) == 0;
    if (ok)
        for (i = 0; i < n; i++) {
            ka->composites += b->ka[i].composites;
            for (e = 0; e < st->count; e++)
                st->t[e].composites += b->st[i].t[e].composites;
        }
    vp_barrier_destroy(&b->barrier);
    vp_free(vpc, b);
    return ok ? 0 : -1;
}

vpResult vp_composite_stereo(vpContext *vpc, vpKArgs *ka)
{
    vpStereoTargets *st = ka->st;
    const double Lr = sqrt(1.0 + ka->v->shear_i * ka->v->shear_i +
                           ka->v->shear_j * ka->v->shear_j);
    vpResult r;
    int e;

    if ((r = vp_rle_masks(vpc, (vpRLE *)ka->rle)) != VP_OK)
        return vp_error(vpc, r);

    st->channels = vpc->color_channels;
    st->width = ka->ib->width;
    st->height = ka->ib->height;
    st->direct = ka->direct;
    st->max_opacity_f = vp_float_at_least(ka->max_opacity);
    st->min_opacity = ka->min_opacity;
    st->seg_min = ka->min_opacity > 0.0f ? ka->min_opacity : 0.0f;
    st->band = 0;
    st->band_count = 1;
    if (st->sums) {
        /* below the guard a segment read off the sums would divide by
         * less than VP_SUM_GUARD: the fill hook runs from there on */
        st->fill_opacity = ka->max_opacity < 1.0 - VP_SUM_GUARD
                               ? ka->max_opacity : 1.0 - VP_SUM_GUARD;
        st->rpix = ka->ib->pix;
        st->rlnk = ka->ib->lnk;
        st->rlo = st->height;
        st->rhi = -1;
        st->clo = st->width;
        st->chi = -1;
    }
    for (e = 0; e < st->count; e++) {
        vpEyeTarget *t = &st->t[e];
        double Lt = sqrt(1.0 + t->v.shear_i * t->v.shear_i +
                         t->v.shear_j * t->v.shear_j);
        t->started = 0;
        t->composites = 0;
        {
            double delta = t->v.depth_dk - t->v.depth_di * t->v.shear_i -
                           t->v.depth_dj * t->v.shear_j;
            t->dc_step = vpc->dc_density * (t->v.k_ascending ? delta : -delta);
        }
        /* each eye gets its own opacity correction where the shears differ */
        t->correct = (Lt != Lr);
        if (t->correct) {
            const size_t n = VP_CORR_N + 2;
            float *tab = vpc->stereo_buf[4 + e];
            if (tab == NULL) {
                tab = vp_calloc(vpc, 2 * n * sizeof(float),
                                "stereo opacity correction");
                if (tab == NULL)
                    return vp_error(vpc, VPERROR_NO_MEMORY);
                vpc->stereo_buf[4 + e] = tab;
                vpc->stereo_cap[4 + e] = 2 * n * sizeof(float);
                vpc->stereo_corr_ratio[e] = 0.0;
            }
            if (vpc->stereo_corr_ratio[e] != Lt / Lr) {
                corr_table(tab, Lt / Lr);
                vpc->stereo_corr_ratio[e] = Lt / Lr;
            }
            t->corr = tab;
        }
    }
    {
        /* (nearest: one target and a rendered eye, or two and none) */
        vpKernel kernel = stereo_kernels[st->linear ? 2
                                         : st->direct ? 0 : 1]
                                        [vp_kernel_shading(vpc)]
                                        [vpc->color_channels == 3];
        if (st->sums)
            kernel = sum_kernels[st->count - 1][vp_kernel_shading(vpc)]
                                [vpc->color_channels == 3];
        if (kernel == compsl_g1 && vp_rec4(vpc))
            kernel = compsl_g1_r4;
        else if (kernel == compsm_g1 && vp_rec4(vpc))
            kernel = compsm_g1_r4;
        else if (kernel == comps1_g1 && vp_rec4(vpc))
            kernel = comps1_g1_r4;
        else if (kernel == comps2_g1 && vp_rec4(vpc))
            kernel = comps2_g1_r4;
        const int n = vp_band_threads(vpc, ka->ib);
        const int r = n > 1 ? stereo_bands(vpc, ka, kernel, n) : -1;
        if (r == 0)
            return VP_OK;
        if (r == -2)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        kernel(ka);         /* one thread, or threads could not start */
        stereo_finish(st);
    }
    return VP_OK;
}

