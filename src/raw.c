/*
 * raw.c: vpRenderRawVolume, shear-warp rendering straight from the raw
 * voxels.
 *
 * The raw voxels are classified, for the current view's principal axis
 * only, into a temporary run-length copy laid out in that axis' i,j,k
 * order (read through the raw strides, so no other copy is made), which
 * the compositing kernel of vpRenderClassifiedVolume then renders; the
 * copy is freed afterwards.  With a min-max octree, the spans of each
 * scanline that the octree proves transparent under the current
 * classifier are not classified at all.  Every kept voxel gets the same
 * record and opacity byte as vpClassifyVolume gives it, so the image is
 * bit-identical to classifying and then calling vpRenderClassifiedVolume.
 *
 * The application's classified volume (vpc->cv), if any, is left alone.
 */
#include <string.h>

#include "vp_internal.h"




/* What classifying one voxel needs, in locals of the scanline loop. */
typedef struct {
    int np;
    const float *table[2];
    int offset[2], size[2];
    unsigned max[2];
    float threshold;
    int bytes1;                 /* both parameter fields are one byte */
    int rec;                    /* record bytes */
    int copy;                   /* raw bytes copied into a record */
    int rec4;                   /* 4-byte records, raw voxels >= 4 bytes */
    /* bytes1: the tables over all 256 byte values, entries past a
     * field's maximum repeating the last one (the clamp of
     * classification), so the loop needs no clamp */
    float tab256[2][256];
} Plan;

/* The bits of 255.0f (IEEE single). */
#define Q255 INT32_C(0x437F0000)

/* Growing run and record buffers: the temporary copy itself, or one
 * slice of a slab (see classify_axis). */
typedef struct {
    unsigned char *runs, *data;
    size_t nruns, nvox;         /* bytes, records used */
    size_t runs_cap, data_cap;  /* bytes, records allocated */
} Sink;

static void sink_free(vpContext *vpc, Sink *k)
{
    vp_free(vpc, k->runs);
    vp_free(vpc, k->data);
    memset(k, 0, sizeof *k);
}

/* Room for need_runs more run bytes and need_recs more records. */
static int sink_reserve(vpContext *vpc, Sink *k, size_t need_runs,
                        size_t need_recs, size_t rec)
{
    if (k->nruns + need_runs > k->runs_cap) {
        size_t cap = k->runs_cap * 2;
        unsigned char *p;
        if (cap < k->nruns + need_runs)
            cap = k->nruns + need_runs;
        p = vp_realloc(vpc, k->runs, cap, "raw render runs");
        if (p == NULL)
            return 0;
        k->runs = p;
        k->runs_cap = cap;
    }
    if (k->nvox + need_recs > k->data_cap) {
        size_t cap = k->data_cap * 2;
        unsigned char *p;
        if (cap < k->nvox + need_recs)
            cap = k->nvox + need_recs;
        if (cap > SIZE_MAX / rec)
            return 0;
        p = vp_realloc(vpc, k->data, cap * rec, "raw render data");
        if (p == NULL)
            return 0;
        k->data = p;
        k->data_cap = cap;
    }
    return 1;
}

/* Where the encoding of one scanline stands: positions [0, pos) are
 * encoded; the current run is [start, pos), visible or not; tr is the
 * length of the transparent run before a visible one; sp is the next
 * octree span. */
typedef struct {
    int vis_run, start, pos, sp;
    unsigned tr;
} Enc;

/*
 * Classifies the voxels of positions [c0, c1) of one scanline (voxels
 * istride bytes apart from vox) that lie in its nsp octree spans (start,
 * end) -- all others are known transparent -- and appends their runs and
 * records to out (which has room for the whole scanline).  np, bytes1 and
 * rec4 (4-byte records copied whole from a raw voxel of at least 4
 * bytes) are constants in each instance.  The opacity is the float
 * product classify.c forms, in the same order, with values above a
 * field's maximum clamped; everything lives in locals, since the record
 * stores (char stores) could otherwise force reloads.  Records are written
 * for every classified voxel and kept (d advanced) only if visible, so
 * the loop branches only where a run ends.
 */
static FORCE_INLINE void encode(const Plan *plan, Enc *st, Sink *out,
                                const unsigned char *vox, ptrdiff_t istride,
                                int c0, int c1, const int *spans, int nsp,
                                const int np, const int bytes1,
                                const int rec4)
{
    const float *const t0 = bytes1 ? plan->tab256[0] : plan->table[0];
    const float *const t1 = bytes1 ? plan->tab256[1] : plan->table[1];
    const int off0 = plan->offset[0], off1 = plan->offset[1];
    const int sz0 = plan->size[0], sz1 = plan->size[1];
    const unsigned max0 = plan->max[0], max1 = plan->max[1];
    const float threshold = plan->threshold;
    const size_t rec = (size_t)plan->rec;
    const int copy = plan->copy;
    unsigned char *r = out->runs + out->nruns;
    unsigned char *d = out->data + out->nvox * rec;
    unsigned char *const d0 = d;
    int vis_run = st->vis_run, start = st->start, pos = st->pos;
    int sp = st->sp;
    unsigned t = st->tr;

    while (sp < nsp && spans[2 * sp] < c1) {
        const int a = spans[2 * sp] > c0 ? spans[2 * sp] : c0;
        const int e = spans[2 * sp + 1] < c1 ? spans[2 * sp + 1] : c1;
        const unsigned char *v = vox + (ptrdiff_t)a * istride;
        if (a > pos && vis_run) {
            /* the voxels skipped before a are transparent */
            r = vp_rle_put_pair(r, t, (unsigned)(pos - start));
            vis_run = 0;
            start = pos;
        }
        for (int i = a; i < e; i++, v += istride) {
            float opacity = 1.0f, q;
            int32_t qb;
            int vis;
            if (bytes1) {
                opacity *= t0[v[off0]];
                if (np == 2)
                    opacity *= t1[v[off1]];
            } else {
                unsigned x0 = vp_field_value(v + off0, sz0);
                if (x0 > max0)
                    x0 = max0;
                opacity *= t0[x0];
                if (np == 2) {
                    unsigned x1 = vp_field_value(v + off1, sz1);
                    if (x1 > max1)
                        x1 = max1;
                    opacity *= t1[x1];
                }
            }
            vis = opacity > threshold;
            if (rec4) {
                memcpy(d, v, 4);
            } else {
                int b = 0;
                for (; b < copy; b++)
                    d[b] = v[b];
                for (; b < (int)rec - 1; b++)
                    d[b] = 0;
            }
            /* (int)(255 * opacity) clamped to 0..255, as classification
             * stores it.  Floats order like their bits read as signed
             * integers when non-negative, and every negative one reads
             * negative, so both clamps are integer min/max: no branch to
             * mispredict.  (Only a NaN would differ, and a NaN opacity is
             * never kept.) */
            q = 255.0f * opacity;
            memcpy(&qb, &q, 4);
            qb = qb > 0 ? qb : 0;
            qb = qb < Q255 ? qb : Q255;
            memcpy(&q, &qb, 4);
            d[rec - 1] = (unsigned char)(int)q;
            d += vis ? rec : 0;
            if (vis != vis_run) {
                if (vis_run)
                    r = vp_rle_put_pair(r, t, (unsigned)(i - start));
                else
                    t = (unsigned)(i - start);
                vis_run = vis;
                start = i;
            }
        }
        pos = e;
        if (spans[2 * sp + 1] > c1)
            break;              /* the span goes on in the next chunk */
        sp++;
    }
    st->vis_run = vis_run;
    st->start = start;
    st->pos = pos;
    st->sp = sp;
    st->tr = t;
    out->nruns = (size_t)(r - out->runs);
    out->nvox += (size_t)(d - d0) / rec;
}

static void encode_any(const Plan *pl, Enc *st, Sink *out,
                       const unsigned char *vox, ptrdiff_t istride, int c0,
                       int c1, const int *spans, int nsp)
{
    if (pl->bytes1 && pl->np == 2) {
        if (pl->rec4)
            encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 2, 1, 1);
        else
            encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 2, 1, 0);
    } else if (pl->bytes1 && pl->np == 1) {
        if (pl->rec4)
            encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 1, 1, 1);
        else
            encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 1, 1, 0);
    } else if (pl->np == 2) {
        encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 2, 0, 0);
    } else {
        encode(pl, st, out, vox, istride, c0, c1, spans, nsp, 1, 0, 0);
    }
}

/* Ends a scanline of ilen voxels: the rest is transparent, and it always
 * ends after a visible run, possibly empty. */
static void encode_end(Enc *st, Sink *out, int ilen)
{
    unsigned char *r = out->runs + out->nruns;

    if (st->vis_run && ilen > st->pos) {
        r = vp_rle_put_pair(r, st->tr, (unsigned)(st->pos - st->start));
        st->vis_run = 0;
        st->start = st->pos;
    }
    if (st->vis_run)
        r = vp_rle_put_pair(r, st->tr, (unsigned)(ilen - st->start));
    else
        r = vp_rle_put_pair(r, (unsigned)(ilen - st->start), 0);
    out->nruns = (size_t)(r - out->runs);
}

/* Record size: the classified volume's, or with a shade callback the
 * whole raw voxel (VolPack hands the raw voxel to the callback in a raw
 * render) plus the opacity byte, padded to the largest field size. */
static int record_bytes(const vpContext *vpc)
{
    int largest = 1, bytes;

    if (vpc->shading_mode != VP_SHADE_CALLBACK)
        return vp_rle_bytes_per_voxel(vpc);
    for (int f = 0; f < vpc->num_voxel_fields; f++)
        if (vpc->field_size[f] > largest)
            largest = vpc->field_size[f];
    bytes = vpc->raw_bytes_per_voxel + 1;
    return (bytes + largest - 1) / largest * largest;
}

/* Scanlines classified together when i is not the raw axis with the
 * smallest stride (see classify_axis). */
#define TILE 16

static size_t abs_stride(ptrdiff_t s)
{
    return s < 0 ? (size_t)0 - (size_t)s : (size_t)s;
}

/*
 * Builds the copy of view v's principal axis; NULL with *err set.
 *
 * Scanlines are stored slice by slice (k, then j), each classified along
 * i.  Taking them one at a time in that order is right when i is the raw
 * axis with the smallest stride.  Otherwise neighbouring scanlines (along
 * k for the X copy of an x-fastest volume, along j for the Y copy) share
 * cache lines, and one at a time every line would be fetched again from
 * far away for each of them; so TILE neighbouring scanlines are
 * classified one after the other, each into its own buffer, and the
 * buffers are appended in storage order afterwards (after the tile for
 * neighbours along j, after the slab of TILE slices for neighbours along
 * k).
 */
static vpRLE *classify_axis(vpContext *vpc, const vpView *v, int use_octree,
                            int rec, vpResult *err)
{
    enum { NATURAL, TILE_J, TILE_K };
    const int *pa = vp_axis_perm[v->axis];
    const int len[3] = { vpc->xlen, vpc->ylen, vpc->zlen };
    const ptrdiff_t stride[3] = { vpc->xstride, vpc->ystride, vpc->zstride };
    const int ilen = len[pa[0]], jlen = len[pa[1]], klen = len[pa[2]];
    const ptrdiff_t is = stride[pa[0]], js = stride[pa[1]], ks = stride[pa[2]];
    const size_t ai = abs_stride(is), aj = abs_stride(js), ak = abs_stride(ks);
    const unsigned char *raw = vpc->raw_voxels;
    const size_t scans = (size_t)jlen * (size_t)klen;
    const size_t per_scan_runs = (size_t)ilen + 2;
    const int mode = (ai <= aj && ai <= ak) ? NATURAL
                     : (ak < aj && klen > 1) ? TILE_K
                     : jlen > 1 ? TILE_J : NATURAL;
    const int tk = mode == TILE_K ? TILE : 1, tj = mode == TILE_J ? TILE : 1;
    /* Whole scanlines: splitting them into chunks of i that stay in L1
     * whatever the stride aliasing cost more in per-chunk work than the
     * L1 misses it saved (measured on brainsmall); the tile's lines are
     * then found in L2. */
    const int chunk = ilen;
    int full[2] = { 0, ilen };
    int *cache = NULL, *nspans = NULL, cap = 2, block = 1, nlist = 1;
    size_t *rel = NULL;         /* TILE_K: per slice and j, run and record
                                 * offsets within the slice's buffer */
    Sink whole, part[TILE];
    Enc st[TILE];
    const unsigned char *vox[TILE];
    const int *sp_list[TILE];
    int sp_n[TILE];
    Plan pl;
    vpRLE *rle;

    memset(&whole, 0, sizeof whole);
    memset(part, 0, sizeof part);
    memset(&pl, 0, sizeof pl);
    pl.np = vpc->num_clsfy_params;
    pl.bytes1 = 1;
    for (int p = 0; p < pl.np; p++) {
        int f = vpc->param_field[p];
        pl.table[p] = vpc->clsfy_table[p];
        pl.offset[p] = vpc->field_offset[f];
        pl.size[p] = vpc->field_size[f];
        pl.max[p] = (unsigned)vpc->field_max[f];
        pl.bytes1 &= pl.size[p] == 1;
    }
    if (pl.bytes1)
        for (int p = 0; p < pl.np; p++)
            for (unsigned x = 0; x < 256; x++)
                pl.tab256[p][x] = pl.table[p][x < pl.max[p] ? x : pl.max[p]];
    pl.threshold = (float)vpc->min_opacity;
    pl.rec = rec;
    /* padding may reach past a short raw voxel: those bytes are zero */
    pl.copy = rec - 1 < vpc->raw_bytes_per_voxel ? rec - 1
                                                 : vpc->raw_bytes_per_voxel;
    /* then the copied opacity slot is simply overwritten */
    pl.rec4 = rec == 4 && vpc->raw_bytes_per_voxel >= 4;

    rle = vp_rle_create(vpc, ilen, jlen, klen);
    if (rle == NULL)
        goto nomem;
    /* a guess; the buffers double as needed */
    if (!sink_reserve(vpc, &whole, 2 * scans + per_scan_runs,
                      scans * (size_t)ilen / 4 + (size_t)ilen, (size_t)rec))
        goto nomem;
    if (mode == TILE_K) {
        rel = vp_alloc(vpc, sizeof(size_t) * 2 * TILE * (size_t)jlen,
                       "raw render slab");
        if (rel == NULL)
            goto nomem;
    }
    if (use_octree) {
        /* The spans depend on j / block and k / block only.  Those of
         * every j block are found once per k block; in TILE_K order,
         * those of every k block of the slab once per j block. */
        block = vp_octree_block(vpc);
        cap = vp_octree_span_cap(vpc);
        nlist = mode == TILE_K ? TILE / (block < TILE ? block : TILE) + 1
                               : (jlen + block - 1) / block;
        cache = vp_alloc(vpc, sizeof(int) * (size_t)cap * (size_t)nlist,
                         "octree spans");
        nspans = vp_alloc(vpc, sizeof(int) * (size_t)nlist, "octree spans");
        if (cache == NULL || nspans == NULL)
            goto nomem;
    }

    for (int k0 = 0; k0 < klen; k0 += tk) {
        const int nk = klen - k0 < tk ? klen - k0 : tk;
        const int kb0 = k0 / block;
        if (use_octree && mode != TILE_K && k0 % block == 0)
            for (int b = 0; b < nlist; b++)
                nspans[b] = vp_octree_spans(vpc, v->axis, b * block, k0, ilen,
                                            cache + (size_t)b * cap);
        for (int j0 = 0; j0 < jlen; j0 += tj) {
            const int nj = jlen - j0 < tj ? jlen - j0 : tj;
            const int n = nk * nj;      /* scanlines in this group */
            if (use_octree && mode == TILE_K && j0 % block == 0)
                for (int b = 0; b <= (k0 + nk - 1) / block - kb0; b++)
                    nspans[b] = vp_octree_spans(vpc, v->axis, j0,
                                                (kb0 + b) * block, ilen,
                                                cache + (size_t)b * cap);
            for (int t = 0; t < n; t++) {
                const int k = k0 + (mode == TILE_K ? t : 0);
                const int j = j0 + (mode == TILE_J ? t : 0);
                Sink *out = mode == NATURAL ? &whole : &part[t];
                vox[t] = raw + (ptrdiff_t)k * ks + (ptrdiff_t)j * js;
                memset(&st[t], 0, sizeof st[t]);
                sp_list[t] = full;
                sp_n[t] = 1;
                if (use_octree) {
                    int b = mode == TILE_K ? k / block - kb0 : j / block;
                    sp_list[t] = cache + (size_t)b * cap;
                    sp_n[t] = nspans[b];
                }
                /* at most ilen + 2 run bytes and ilen records */
                if (!sink_reserve(vpc, out, per_scan_runs, (size_t)ilen,
                                  (size_t)rec))
                    goto nomem;
                if (mode == TILE_K) {
                    rel[2 * ((size_t)t * jlen + j)] = out->nruns;
                    rel[2 * ((size_t)t * jlen + j) + 1] = out->nvox;
                } else if (mode == NATURAL) {
                    rle->scan_run[(size_t)k * jlen + j] = out->nruns;
                    rle->scan_data[(size_t)k * jlen + j] = out->nvox;
                }
            }
            for (int c0 = 0; c0 < ilen; c0 += chunk) {
                const int c1 = ilen - c0 < chunk ? ilen : c0 + chunk;
                for (int t = 0; t < n; t++)
                    encode_any(&pl, &st[t], mode == NATURAL ? &whole
                                                            : &part[t],
                               vox[t], is, c0, c1, sp_list[t], sp_n[t]);
            }
            for (int t = 0; t < n; t++)
                encode_end(&st[t], mode == NATURAL ? &whole : &part[t], ilen);
            /* TILE_J: the tile's scanlines follow each other in storage */
            for (int t = 0; mode == TILE_J && t < n; t++) {
                Sink *pt = &part[t];
                size_t s = (size_t)k0 * jlen + (size_t)(j0 + t);
                if (!sink_reserve(vpc, &whole, pt->nruns, pt->nvox,
                                  (size_t)rec))
                    goto nomem;
                rle->scan_run[s] = whole.nruns;
                rle->scan_data[s] = whole.nvox;
                memcpy(whole.runs + whole.nruns, pt->runs, pt->nruns);
                memcpy(whole.data + whole.nvox * (size_t)rec, pt->data,
                       pt->nvox * (size_t)rec);
                whole.nruns += pt->nruns;
                whole.nvox += pt->nvox;
                pt->nruns = pt->nvox = 0;
            }
        }
        /* TILE_K: the slab's slices, in order */
        for (int t = 0; mode == TILE_K && t < nk; t++) {
            Sink *pt = &part[t];
            size_t s0 = (size_t)(k0 + t) * jlen;
            if (!sink_reserve(vpc, &whole, pt->nruns, pt->nvox, (size_t)rec))
                goto nomem;
            for (int j = 0; j < jlen; j++) {
                rle->scan_run[s0 + j] =
                    whole.nruns + rel[2 * ((size_t)t * jlen + j)];
                rle->scan_data[s0 + j] =
                    whole.nvox + rel[2 * ((size_t)t * jlen + j) + 1];
            }
            memcpy(whole.runs + whole.nruns, pt->runs, pt->nruns);
            memcpy(whole.data + whole.nvox * (size_t)rec, pt->data,
                   pt->nvox * (size_t)rec);
            whole.nruns += pt->nruns;
            whole.nvox += pt->nvox;
            pt->nruns = pt->nvox = 0;
        }
    }
    rle->scan_run[scans] = whole.nruns;
    rle->scan_data[scans] = whole.nvox;
    rle->runs = whole.runs;
    rle->data = whole.data;
    rle->num_runs = whole.nruns;
    rle->num_voxels = whole.nvox;
    for (int t = 0; t < TILE; t++)
        sink_free(vpc, &part[t]);
    vp_free(vpc, rel);
    vp_free(vpc, cache);
    vp_free(vpc, nspans);
    return rle;

nomem:
    sink_free(vpc, &whole);
    for (int t = 0; t < TILE; t++)
        sink_free(vpc, &part[t]);
    vp_free(vpc, rel);
    vp_free(vpc, cache);
    vp_free(vpc, nspans);
    vp_rle_free(vpc, rle);
    *err = vp_error(vpc, VPERROR_NO_MEMORY);
    return NULL;
}

vpResult vpRenderRawVolume(vpContext *vpc)
{
    vpResult r;
    vpRLE *rle;
    vpClassified tmp, *saved;
    int use_octree, rec;
    long long t0;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    t0 = vp_now_us();
    if ((r = vp_check_raw_volume(vpc)) != VP_OK ||
        (r = vp_check_classifier(vpc)) != VP_OK ||
        (r = vp_check_shader(vpc)) != VP_OK ||
        (r = vp_check_image(vpc)) != VP_OK)
        return r;
    if (vpc->num_clsfy_params > 2)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    if ((r = vp_update_view(vpc)) != VP_OK)     /* SINGULAR, BAD_OPTION */
        return r;

    use_octree = vp_octree_prepare(vpc);
    if (use_octree < 0)
        return VPERROR_NO_MEMORY;               /* recorded */
    rec = record_bytes(vpc);
    rle = classify_axis(vpc, &vpc->view, use_octree, rec, &r);
    if (rle == NULL)
        return r;

    /* The kernel takes the record size from vpc->cv; give it a stand-in
     * volume holding only this copy for the duration of the composite,
     * and put the application's classified volume back untouched. */
    memset(&tmp, 0, sizeof tmp);
    tmp.xlen = vpc->xlen;
    tmp.ylen = vpc->ylen;
    tmp.zlen = vpc->zlen;
    tmp.rle_bpv = rec;
    tmp.min_opacity = vpc->min_opacity;
    tmp.axis[vpc->view.axis] = rle;
    saved = vpc->cv;
    vpc->cv = &tmp;
    r = vp_render_view(vpc, &vpc->view, rle, &vpc->ibuf, vpc->image, NULL);
    vpc->cv = saved;
    vp_rle_free(vpc, rle);
    vpc->timer_us[VPTIMER_RENDER] += vp_now_us() - t0;
    return r;
}
