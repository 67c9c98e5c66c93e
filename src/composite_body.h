/*
 * composite_body.h: the one compositing body, included by composite.c once
 * per specialisation.  Before including, define:
 *   KNAME   name of the generated function
 *   KCH     colour channels (1 or 3)
 *   KSHADE  0: lookup, one material; 1: lookup, several materials;
 *           2: shade callback
 *   KSTEREO 0: one intermediate image; 1: also re-project onto the
 *           stereo targets of ka->st, nearest, a segment accumulated per
 *           sample; 2: linear; 3: nearest, segments read off the rendered
 *           pixel's own sums (the mono loop, with hooks per slice, per row
 *           and where a pixel fills: see composite_stereo.c)
 *   KEYES   (stereo) the number of targets, 1 or 2; 0: st->count
 *   KSHADOW 0 or 1: voxels lit through the shadow buffer of ka->sh
 *           (lookup shading, mono only)
 *   KREC4   0 or 1: 4-byte records, colour at byte 0, opacity at byte 3
 *           (the layout of VolPack's example voxel; ka's are ignored)
 *
 * The body walks the run-length slices front to back.  Each intermediate
 * scanline of a slice mixes two voxel scanlines ("top" j-1 and "bottom"
 * j) with the slice's four bilinear weights; stretches where both are
 * transparent are skipped without touching pixels, and opaque pixels are
 * skipped by their run links (early ray termination).  The arithmetic of
 * the directly composited image is the same in every specialisation, so
 * the rendered eye of a stereo pair is bit-identical to a mono render.
 */

#ifndef KEYES
#define KEYES 0
#endif
#ifndef KREC4
#define KREC4 0
#endif
#undef NEYES
#define NEYES (KEYES ? KEYES : st->count)

/* LOADX(rec, a, c, OPC, SDC, F): opacity and premultiplied, depth-cued
 * colour of one classified voxel record; with shadows each colour entry
 * adds the shadow light's term scaled by F, the light the shadow buffer
 * lets through at the voxel (F is not evaluated without shadows). */
#undef LIT_
#undef SROW_
#if KSHADOW
#define LIT_(t, u, i, f) ((t)[i] + (u)[i] * (f))
#define SROW_(off) (stab + (off))
#else
#define LIT_(t, u, i, f) ((t)[i])
#define SROW_(off) ((const float *)NULL)
#endif
#undef LOADX
#if KSHADE == 0
#define LOADX(rec, a, c, OPC, SDC, F)                                      \
    do {                                                                   \
        uint16_t n_;                                                       \
        const float *t_, *u_;                                              \
        float w_;                                                          \
        int ch_;                                                           \
        memcpy(&n_, (rec) + coff, 2);                                      \
        if (n_ > cmax) n_ = (uint16_t)cmax;  /* data above its max */      \
        t_ = ctab + (size_t)n_ * KCH;                                      \
        u_ = SROW_((size_t)n_ * KCH);                                      \
        (a) = (OPC)[(rec)[bpv1]];                                          \
        w_ = (a) * (SDC);                                                  \
        for (ch_ = 0; ch_ < KCH; ch_++)                                    \
            (c)[ch_] = LIT_(t_, u_, ch_, F) * w_;                          \
        (void)u_;                                                          \
    } while (0)
#elif KSHADE == 1
#define LOADX(rec, a, c, OPC, SDC, F)                                      \
    do {                                                                   \
        uint16_t n_;                                                       \
        const float *t_, *u_, *wt_;                                        \
        float w_, s_[KCH];                                                 \
        int m_, ch_;                                                       \
        memcpy(&n_, (rec) + coff, 2);                                      \
        if (n_ > cmax) n_ = (uint16_t)cmax;  /* data above its max */      \
        t_ = ctab + (size_t)n_ * nm * KCH;                                 \
        u_ = SROW_((size_t)n_ * nm * KCH);                                 \
        wt_ = wtab + (size_t)((rec)[woff] > wmax ? wmax : (rec)[woff]) * nm; \
        for (ch_ = 0; ch_ < KCH; ch_++) s_[ch_] = 0.0f;                    \
        for (m_ = 0; m_ < nm; m_++)                                        \
            for (ch_ = 0; ch_ < KCH; ch_++)                                \
                s_[ch_] += LIT_(t_, u_, m_ * KCH + ch_, F) * wt_[m_];      \
        (a) = (OPC)[(rec)[bpv1]];                                          \
        w_ = (a) * (SDC);                                                  \
        for (ch_ = 0; ch_ < KCH; ch_++) (c)[ch_] = s_[ch_] * w_;           \
        (void)u_;                                                          \
    } while (0)
#else
/* a shading callback has no shadow term */
#define LOADX(rec, a, c, OPC, SDC, F)                                      \
    do {                                                                   \
        float s_[3] = { 0.0f, 0.0f, 0.0f };                                \
        float w_;                                                          \
        int ch_;                                                           \
        if (KCH == 1) ka->vpc->gray_shade_func((void *)(rec), &s_[0],      \
                                               ka->vpc->client_data);      \
        else ka->vpc->rgb_shade_func((void *)(rec), &s_[0], &s_[1],        \
                                     &s_[2], ka->vpc->client_data);        \
        (a) = (OPC)[(rec)[bpv1]];                                          \
        w_ = (a) * (SDC);                                                  \
        for (ch_ = 0; ch_ < KCH; ch_++) (c)[ch_] = s_[ch_] * w_;           \
    } while (0)
#endif
/* the top (j-1) and bottom (j) scanlines' voxel at position p */
#undef LOAD_T
#undef LOAD_B
#define LOAD_T(rec, a, c) LOADX(rec, a, c, opc, sdc, sft[p])
#define LOAD_B(rec, a, c) LOADX(rec, a, c, opc, sdc, sfb[p])

/* The record layout and the tables LOADX reads, as locals of a kernel
 * (the common 4-byte record, colour field at 0 and opacity byte at 3, as
 * constants: three registers more for the inner loop). */
#undef KRECORD_LAYOUT
#if KREC4
#define KRECORD_LAYOUT const int bpv = 4, bpv1 = 3, coff = 0
#else
#define KRECORD_LAYOUT                                                     \
    const int bpv = ka->bpv, bpv1 = ka->bpv - 1, coff = ka->color_off
#endif
#undef KRECORD_SHADE
#if KSHADE == 1
#define KRECORD_SHADE                                                      \
    const int woff = ka->weight_off, nm = ka->nm;                          \
    const unsigned wmax = ka->weight_max;                                  \
    const float *wtab = ka->weight_table;                                  \
    const float *ctab = ka->color_table
#elif KSHADE == 0
#define KRECORD_SHADE const float *ctab = ka->color_table
#else
#define KRECORD_SHADE const int no_table_ = 0; (void)no_table_
#endif
#undef KRECORD_TABLES
#define KRECORD_TABLES                                                     \
    KRECORD_LAYOUT;                                                        \
    const unsigned cmax = ka->color_max;                                   \
    KRECORD_SHADE;                                                         \
    const float *opc = ka->opc

/* RELOAD_PREV(m, base, d0, d, pr, pa, pc, LOAD): after a skip over
 * opaque pixels to pixel p + 1, voxel p of one scanline (the new previous
 * voxel; zero if transparent) and its cursor d at the first record after
 * it, from the records before the mask word and the bits below p in it. */
#undef RELOAD_PREV
#define RELOAD_PREV(m, base, d0, d, pr, pa, pc, LOAD)                      \
    do {                                                                   \
        const uint64_t w_ = (m)[p >> 6];                                   \
        const unsigned o_ = (unsigned)p & 63u;                             \
        const unsigned char *r_ = (d0) +                                   \
            (size_t)((base)[p >> 6] +                                      \
                     vp_popcount64(w_ & ((UINT64_C(1) << o_) - 1))) * bpv; \
        if ((w_ >> o_) & 1u) {                                             \
            LOAD(r_, pa, pc);                                              \
            (pr) = r_;                                                     \
            (d) = r_ + bpv;                                                \
        } else {                                                           \
            (pa) = 0.0f;                                                   \
            for (ch = 0; ch < KCH; ch++) (pc)[ch] = 0.0f;                  \
            (pr) = NULL;                                                   \
            (d) = r_;                                                      \
        }                                                                  \
    } while (0)

/* CHUNK_(TZ, BZ): the samples of a chunk (a stretch where neither
 * scanline's run changes), for constant nonzero-ness of the top (TZ) and
 * bottom (BZ) voxels.  The caller picks one of three copies per chunk, so
 * the per-sample loop tests neither flag and holds two fewer values: 2-4 %
 * fewer instructions per render (more in stereo, whose loop has more
 * values live).  A skip over opaque pixels ends the chunk (q = -1). */
#undef HP_PRE_
#undef HP_IN_
#if KSTEREO == 1 || KSTEREO == 2
/* every pass of a chunk's loop sets have_prev, which only code after the
 * chunk reads: set once, it leaves the stereo loop a register (stored
 * per sample it was one of the loop's spills); the mono loop keeps it
 * per sample, with which gcc 12 allocates its registers better */
#define HP_PRE_ have_prev = 1;
#define HP_IN_
#else
#define HP_PRE_
#define HP_IN_ have_prev = 1;
#endif
#undef CHUNK_
#define CHUNK_(TZ, BZ)                                                     \
HP_PRE_                                                                    \
for (q = 0; q < n; q++) {                                                  \
    float cta = 0, ctc[KCH], cba = 0, cbc[KCH];                            \
    if (PIXEL_OPAQUE(p)) {                                                 \
        /* jump over the opaque pixels, keeping both                       \
         * cursors in step, and reload voxel p-1 */                        \
        int s = OPAQUE_RUN(p);                                             \
        if (p + s > icount) { p = icount + 1; break; }                     \
        /* voxels p .. p+s-2 are not needed */                             \
        p += s - 1;                                                        \
        RELOAD_PREV(tm, tb, td0, td, prt, pta, ptc, LOAD_T);               \
        RELOAD_PREV(bm, bb, bd0, bd, prb, pba, pbc, LOAD_B);               \
        p++;                                                               \
        HP_IN_                                                             \
        q = -1;             /* chunk consumed: restart */                  \
        break;                                                             \
    }                                                                      \
    crt = (TZ) ? td : NULL;                                                \
    crb = (BZ) ? bd : NULL;                                                \
    if (TZ) { LOAD_T(td, cta, ctc); td += bpv; }                           \
    else { for (ch = 0; ch < KCH; ch++) ctc[ch] = 0; }                     \
    if (BZ) { LOAD_B(bd, cba, cbc); bd += bpv; }                           \
    else { for (ch = 0; ch < KCH; ch++) cbc[ch] = 0; }                     \
    SAMPLE_AND_COMPOSITE_CHECKED(p);                                       \
    pta = cta; pba = cba;                                                  \
    prt = crt; prb = crb;                                                  \
    for (ch = 0; ch < KCH; ch++) { ptc[ch] = ctc[ch]; pbc[ch] = cbc[ch]; } \
    HP_IN_                                                                 \
    p++;                                                                   \
}

#if KSTEREO == 3
#undef VP_CAT_
#undef VP_CAT
#define VP_CAT_(a, b) a##b
#define VP_CAT(a, b) VP_CAT_(a, b)
/* The pending pixels of one row (composite_stereo.c): each takes this
 * slice's sample, re-sampled from the records, for its targets.  Out of
 * the kernel, so that the sample loop keeps the mono loop's registers. */
static __attribute__((noinline)) void VP_CAT(KNAME, _pend)(vpKArgs *ka,
                                                          const vpSumRow *sr)
{
    KRECORD_TABLES;
    const float sdc = sr->sdc;
    const float wTL = sr->w[0], wTR = sr->w[1], wBL = sr->w[2], wBR = sr->w[3];
    vpStereoTargets *st = ka->st;
    const int icount = ka->v->icount, r = sr->r, su = sr->su;
    int e, w;
    (void)coff;
    (void)cmax;
    for (e = 0; e < NEYES; e++) {
        vpEyeTarget *t = &st->t[e];
        const uint64_t *pw = t->pend + (size_t)r * st->mw;
        if (t->npend[r] == 0)
            continue;
        for (w = 0; w < st->mw; w++) {
            uint64_t b = pw[w];
            while (b != 0) {
                const int x = 64 * w + vp_ctz64(b);
                const int p = x - su;
                float pta = 0, ptc[KCH], cta = 0, ctc[KCH];
                float pba = 0, pbc[KCH], cba = 0, cbc[KCH];
                b &= b - 1;
                if (p < 0 || p > icount)
                    continue;
                /* (most visits find the four voxels transparent) */
                if (!(sum_voxel_bits(sr->tm, p, icount) |
                      sum_voxel_bits(sr->bm, p, icount)))
                    continue;
                SUM_VOXEL(sum_voxel(sr->tm, sr->tb, sr->td0, p - 1, icount,
                                    bpv), pta, ptc, LOAD_T);
                SUM_VOXEL(sum_voxel(sr->tm, sr->tb, sr->td0, p, icount, bpv),
                          cta, ctc, LOAD_T);
                SUM_VOXEL(sum_voxel(sr->bm, sr->bb, sr->bd0, p - 1, icount,
                                    bpv), pba, pbc, LOAD_B);
                SUM_VOXEL(sum_voxel(sr->bm, sr->bb, sr->bd0, p, icount, bpv),
                          cba, cbc, LOAD_B);
                {
                    RESAMPLE();
                    if (aa_ > st->seg_min) {
                        float s4[4] = { 0.0f, 0.0f, 0.0f, aa_ };
                        for (c_ = 0; c_ < KCH; c_++)
                            s4[c_] = cc_[c_];
                        if (KCH == 1)
                            sum_pend_g(st, t, r, (unsigned)x, s4);
                        else
                            sum_pend_c(st, t, r, (unsigned)x, s4);
                    }
                }
            }
        }
    }
}
#endif

static void KNAME(vpKArgs *ka)
{
    const vpView *v = ka->v;
    const vpRLE *rle = ka->rle;
    vpIntImage *ib = ka->ib;
    KRECORD_TABLES;
#if KSHADOW
    const float *stab = ka->shadow_table;
#endif
    const float minop = ka->min_opacity;
#if KSTEREO == 1
    /* the least opacity a segment takes: above 0, so that an open segment
     * is never empty (its opacity tells whether it is listed) */
    const float segmin = minop > 0.0f ? minop : 0.0f;
#endif
    /* (the stereo kernels test opacity in float; the mono ones keep the
     * double test, with which gcc 12 allocates their loop's registers
     * better: 1.5 % fewer instructions per render, measured) */
    const double maxop = ka->max_opacity;
    const float maxopf = vp_float_at_least(maxop);
    const int icount = v->icount, jcount = v->jcount, kcount = v->kcount;
    const int W = ib->width, H = ib->height;
    const int PS = KCH + 1;                 /* floats per pixel */
    /* composite into ib?  Nearest stereo: the left eye (one target) is
     * rendered, the middle eye (two) is not */
    const int direct = KSTEREO == 1 ? KEYES == 1 : ka->direct;
    long long ncomp = 0;
    float sdc = 1.0f;                       /* per-slice depth cue */
    int kk;
#if KSTEREO
    vpStereoTargets *st = ka->st;
#endif
#if KSTEREO == 3
    /* the rendered pixel's opacity at which the fill hook runs: the ray
     * cutoff, or the guard below it (composite_stereo.c) */
    const double fillop = st->fill_opacity;
#endif
    (void)coff;
    (void)cmax;
    (void)maxopf;
    (void)H;
    (void)direct;

    for (kk = 0; kk < kcount; kk++) {
        const int k = v->k_ascending ? kk : kcount - 1 - kk;
        const double slu = v->shear_i * k + v->trans_i;
        const double slv = v->shear_j * k + v->trans_j;
        int su = (int)ceil(slu) - 1, sv = (int)ceil(slv) - 1;
        const float fu = (float)(slu - su), fv = (float)(slv - sv);
        const float wTL = fu * fv, wBL = fu * (1.0f - fv);
        const float wTR = (1.0f - fu) * fv, wBR = (1.0f - fu) * (1.0f - fv);
        int j;

        /* a rounding residue must not push a slice off the image */
        if (su > W - 1 - icount) su = W - 1 - icount;
        if (sv > H - 1 - jcount) sv = H - 1 - jcount;
        if (su < 0) su = 0;
        if (sv < 0) sv = 0;
        if (ka->dc)
            sdc = (float)(ka->dc_scale * exp(ka->dc_step * kk));
#if KSTEREO == 1 || KSTEREO == 2
        vp_stereo_slice(ka, st, k, slu, slv, su);
#elif KSTEREO == 3
        vp_sum_slice(ka, st, k, slu, slv, su, sv);
#endif
#if KSHADOW
        vp_shadow_slice(ka, ka->sh, kk);
#endif

        if (ka->band == 0 && ka->vpc->status_func != NULL)
            vp_status(ka->vpc, (double)kk / kcount);
        for (j = 0; j <= jcount; j++) {
            /* a row whose two voxel scanlines hold no voxel gets nothing
             * from this slice: the index says so in O(1) */
            {
                const size_t s0 = (size_t)k * jcount;
                const size_t *sd = rle->scan_data + s0;
                if ((j == 0 || sd[j] == sd[j - 1]) &&
                    (j == jcount || sd[j + 1] == sd[j]))
                    continue;
            }
            const unsigned char *td = NULL, *bd = NULL;
            float *row = ib->pix + ((size_t)(sv + j) * W + su) * PS;
            uint32_t *lnk = ib->lnk + (size_t)(sv + j) * W + su;
            const int lnk_end = W - su;     /* pixels left in this row */
            float pta = 0, ptc[KCH], pba = 0, pbc[KCH];
            int have_prev = 0, p = 0, ch;
            /* the records behind the four voxels (stereo re-sampling) */
            const unsigned char *prt = NULL, *prb = NULL;
            const unsigned char *crt = NULL, *crb = NULL;
#if KSHADOW
            /* the light at the voxels of scanlines j-1 and j */
            const float *sft = ka->sh->sf + (size_t)(j > 0 ? j - 1 : 0) * icount;
            const float *sfb = ka->sh->sf + (size_t)(j < jcount ? j : 0) * icount;
#endif
            /* threads own interleaved bands of intermediate rows, so that
             * every pixel is composited by one thread in slice order */
            if (ka->band_count > 1 &&
                ((sv + j) / VP_BAND_ROWS) % ka->band_count != ka->band)
                continue;
#if KSTEREO == 1 || KSTEREO == 2
            int skip_s_ = 0;        /* the run PIXEL_OPAQUE found */
#if KEYES == 2
            int tk0_ = 0, tk1_ = 0; /* middle eye: the targets taking p */
            (void)tk0_;
            (void)tk1_;
#endif
            /* (a row that gets here has a voxel: see scan_data above) */
            vp_stereo_row(st, sv + j, su, NEYES, KCH);
            float *const srow0 = st->t[0].srow;
            /* the left eye's segment row as a byte offset from its pixel
             * row (two allocations: as integers, not a pointer
             * difference): one register instead of another induction
             * pointer, 2 % fewer instructions per pair */
            const uintptr_t sgoff = (uintptr_t)srow0 - (uintptr_t)row;
            (void)srow0;
            (void)sgoff;
#endif
            /* the top (j-1) and bottom (j) voxel scanlines: their mask
             * words, the records before each word and their first record
             * (a missing scanline has the zero mask after the last and no
             * records); td and bd: the next record from voxel p on */
            const size_t nw = rle->mask_words;
            const size_t zs = (size_t)kcount * jcount * nw;
            const uint64_t *tm = rle->mask + zs, *bm = rle->mask + zs;
            const uint32_t *tb = rle->mask_base + zs, *bb = rle->mask_base + zs;
            const unsigned char *td0 = rle->data, *bd0 = rle->data;
            for (ch = 0; ch < KCH; ch++) ptc[ch] = pbc[ch] = 0.0f;
            if (j > 0) {
                const size_t s = (size_t)k * jcount + (j - 1);
                tm = rle->mask + s * nw;
                tb = rle->mask_base + s * nw;
                td = td0 = rle->data + rle->scan_data[s] * bpv;
            }
            if (j < jcount) {
                const size_t s = (size_t)k * jcount + j;
                bm = rle->mask + s * nw;
                bb = rle->mask_base + s * nw;
                bd = bd0 = rle->data + rle->scan_data[s] * bpv;
            }
#if KSTEREO == 3
            int nfq_ = 0;           /* pixels queued for SUM_FILLS */
#endif

            while (p < icount) {
                /* a chunk: from p to where either scanline's bit changes */
                const unsigned tnz = (unsigned)(tm[p >> 6] >> (p & 63)) & 1u;
                const unsigned bnz = (unsigned)(bm[p >> 6] >> (p & 63)) & 1u;
                int n = vp_mask_change(tm, bm, nw, p, tnz, bnz) - p, q;
                if (n > icount - p) n = icount - p;

                if (!tnz && !bnz) {
                    /* both transparent: only pixel p still sees voxel p-1 */
                    if (have_prev) {
                        float cta = 0, ctc[KCH], cba = 0, cbc[KCH];
                        for (ch = 0; ch < KCH; ch++) ctc[ch] = cbc[ch] = 0;
                        crt = crb = NULL;
                        SAMPLE_AND_COMPOSITE(p);
                        have_prev = 0;
                        prt = prb = NULL;
                        for (ch = 0; ch < KCH; ch++) ptc[ch] = pbc[ch] = 0;
                        pta = pba = 0;
                    }
                    p += n;
                    continue;
                }

                if (tnz && bnz) { CHUNK_(1, 1) }
                else if (tnz) { CHUNK_(1, 0) }
                else { CHUNK_(0, 1) }
            }
            if (p == icount && have_prev) {
                float cta = 0, ctc[KCH], cba = 0, cbc[KCH];
                for (ch = 0; ch < KCH; ch++) ctc[ch] = cbc[ch] = 0;
                crt = crb = NULL;
                SAMPLE_AND_COMPOSITE(p);
            }
#if KSTEREO == 3
            /* the row's pending pixels first: a pixel that filled in this
             * row has had this slice's sample */
            if (st->npall[sv + j] != 0) {
                const vpSumRow sr_ = { tm, bm, tb, bb, td0, bd0, sv + j, su,
                                       sdc, { wTL, wTR, wBL, wBR } };
                VP_CAT(KNAME, _pend)(ka, &sr_);
            }
            SUM_FILLS(sv + j);
#endif
            (void)prt; (void)prb; (void)crt; (void)crb;
            (void)lnk_end;
        }
    }
    ka->composites += ncomp;
}

#undef KNAME
#undef KCH
#undef KSHADE
#undef KSTEREO
#undef KEYES
#undef KSHADOW
#undef KREC4
