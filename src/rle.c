/*
 * rle.c: the run-length copies of the classified volume.
 *
 * Classification writes only the Z copy.  A render needs the copy of its
 * principal axis alone, so the X and Y copies are made on first request by
 * a streaming transpose of an existing copy, and most scenes never pay for
 * all three.  The Z copy stays marked unused until something asks for it;
 * an unused copy is freed as soon as another one has been made from it,
 * so a scene seen only along X or Y keeps one copy, not two.
 */
#include <string.h>

#include "vp_internal.h"

/* Bytes vp_rle_put_pair writes for one run: a run longer than 255 costs
 * a "255, 0" pair for each extra 255. */
static inline size_t run_bytes(unsigned len)
{
    return len == 0 ? 1 : 1 + 2 * (size_t)((len - 1) / 255);
}

static inline unsigned char *put_run(unsigned char *dst, unsigned len)
{
    /* The 0 between two 255s is an empty run of the other kind, so the
     * transparent/opaque alternation (and the parity) is preserved. */
    while (len > 255) {
        *dst++ = 255;
        *dst++ = 0;
        len -= 255;
    }
    *dst++ = (unsigned char)len;
    return dst;
}

unsigned char *vp_rle_put_pair(unsigned char *dst, unsigned transparent,
                               unsigned opaque)
{
    return put_run(put_run(dst, transparent), opaque);
}

vpRLE *vp_rle_create(vpContext *vpc, int ilen, int jlen, int klen)
{
    size_t scans = (size_t)jlen * (size_t)klen + 1;
    vpRLE *rle = vp_calloc(vpc, sizeof *rle, "vpRLE");

    if (rle == NULL)
        return NULL;
    rle->ilen = ilen;
    rle->jlen = jlen;
    rle->klen = klen;
    rle->scan_run = vp_alloc(vpc, scans * sizeof(size_t), "scan_run");
    rle->scan_data = vp_alloc(vpc, scans * sizeof(size_t), "scan_data");
    if (rle->scan_run == NULL || rle->scan_data == NULL) {
        vp_rle_free(vpc, rle);
        return NULL;
    }
    return rle;
}

void vp_rle_free(vpContext *vpc, vpRLE *rle)
{
    if (rle == NULL)
        return;
    if (!rle->mapped) {
        vp_free(vpc, rle->runs);
        vp_free(vpc, rle->data);
    }
    vp_free(vpc, rle->scan_run);
    vp_free(vpc, rle->scan_data);
    vp_free(vpc, rle->mask);
    vp_free(vpc, rle->mask_base);
    vp_free(vpc, rle->slice_box);
    vp_free(vpc, rle);
}

/* Sets bits [a, b) of m. */
static void set_bits(uint64_t *m, size_t a, size_t b)
{
    while (a < b) {
        const size_t w = a >> 6, o = a & 63;
        const size_t n = b - a < 64 - o ? b - a : 64 - o;
        m[w] |= (n == 64 ? ~UINT64_C(0) : (UINT64_C(1) << n) - 1) << o;
        a += n;
    }
}

/* Each slice's bounding box of non-transparent voxels, from the masks:
 * the stereo kernels scan only the intermediate pixels it can reach. */
static void slice_boxes(const vpRLE *rle, const uint64_t *mask, size_t nw,
                        int *box)
{
    int k, j;
    size_t w;
    for (k = 0; k < rle->klen; k++) {
        int ilo = rle->ilen, ihi = -1, jlo = rle->jlen, jhi = -1;
        for (j = 0; j < rle->jlen; j++) {
            const uint64_t *m = mask + ((size_t)k * rle->jlen + j) * nw;
            for (w = 0; w < nw && m[w] == 0; w++)
                ;
            if (w == nw)
                continue;
            if (j < jlo) jlo = j;
            jhi = j;
            if ((int)(w * 64) + vp_ctz64(m[w]) < ilo)
                ilo = (int)(w * 64) + vp_ctz64(m[w]);
            for (w = nw; m[w - 1] == 0; w--)
                ;
            if ((int)(w * 64) - 1 - vp_clz64(m[w - 1]) > ihi)
                ihi = (int)(w * 64) - 1 - vp_clz64(m[w - 1]);
        }
        box[4 * k] = ilo;
        box[4 * k + 1] = ihi;
        box[4 * k + 2] = jlo;
        box[4 * k + 3] = jhi;
    }
}

vpResult vp_rle_masks(vpContext *vpc, vpRLE *rle)
{
    const size_t scans = (size_t)rle->jlen * (size_t)rle->klen;
    const size_t ilen = rle->ilen > 0 ? (size_t)rle->ilen : 0;
    const size_t nw = ilen > 0 ? (ilen + 63) >> 6 : 1;
    uint64_t *mask;
    uint32_t *base;
    int *box;
    size_t s;
    vpResult r = VPERROR_BAD_VOLUME;

    if (rle->mask != NULL)
        return VP_OK;
    if (ilen > UINT32_MAX || scans + 1 > SIZE_MAX / sizeof(*mask) / nw)
        return VPERROR_NO_MEMORY;
    mask = vp_calloc(vpc, (scans + 1) * nw * sizeof(*mask), "RLE masks");
    base = vp_calloc(vpc, (scans + 1) * nw * sizeof(*base), "RLE mask counts");
    box = vp_alloc(vpc, 4 * ((size_t)rle->klen + 1) * sizeof(*box),
                   "RLE slice boxes");
    if (mask == NULL || base == NULL || box == NULL) {
        r = VPERROR_NO_MEMORY;
        goto fail;
    }
    for (s = 0; s < scans; s++) {
        const unsigned char *r = rle->runs + rle->scan_run[s];
        const unsigned char *end = rle->runs + rle->scan_run[s + 1];
        uint64_t *m = mask + s * nw;
        size_t pos = 0, n = 0, w;
        unsigned nz = 0;
        if (rle->scan_run[s + 1] < rle->scan_run[s])
            goto fail;
        for (; r < end; r++, nz ^= 1) {
            if (*r > ilen - pos)
                goto fail;
            if (nz)
                set_bits(m, pos, pos + *r);
            pos += *r;
        }
        for (w = 0; w < nw; w++) {
            base[s * nw + w] = (uint32_t)n;
            n += vp_popcount64(m[w]);
        }
        if (pos != ilen || n != rle->scan_data[s + 1] - rle->scan_data[s])
            goto fail;
    }
    slice_boxes(rle, mask, nw, box);
    rle->mask = mask;
    /* (boxes left from masks a caller dropped are part of that cache) */
    vp_free(vpc, rle->slice_box);
    rle->slice_box = box;
    rle->mask_base = base;
    rle->mask_words = nw;
    return VP_OK;
fail:
    vp_free(vpc, mask);
    vp_free(vpc, base);
    vp_free(vpc, box);
    return r;
}


/*
 * Per target scanline: where the next voxel would extend the open opaque
 * run, the (transparent, opaque) pair not yet written, and the run-byte
 * and voxel counts (first pass) or write cursors (second pass).  Keeping
 * all of it in one 16-byte cell means one cache line per voxel visit.
 * 32-bit counts suffice: with dimensions of at most VP_MAX_VOLUME_DIM a
 * copy has under 2^30 voxels and under 2^31 run bytes.
 */
typedef struct {
    uint32_t run, vox;
    uint16_t pos, t, o, pad;
} Cell;

typedef struct {
    const vpRLE *src;
    size_t scoef[3];            /* target scanline = sum scoef[d]*src[d] */
    size_t pcoef[3];            /* target position = sum pcoef[d]*src[d] */
    unsigned ilen;              /* target scanline length */
    size_t nscans;              /* target scanlines */
    Cell *cell;
    unsigned char *runs, *data;
} Transpose;

/*
 * One pass over the source's non-transparent voxels in storage order.  In
 * that order every target scanline receives its voxels at increasing
 * positions (the target position is the source's j or k axis, and the
 * target scanline fixes the other two), so one Cell per target scanline is
 * all the state the encoder needs.  With write == 0 the pass only counts;
 * with write == 1 it stores runs and records at the cursors.  Inlined once
 * per (write, bpv) pair with both constant; everything is in locals so the
 * compiler need not reload the Transpose after each store.
 */
/* (forced inline, stamped out per record size: otherwise GCC keeps one
 * copy and calls memcpy for every voxel) */
static FORCE_INLINE void transpose_pass(const Transpose *tp, const int write,
                                        const size_t bpv)
{
    const vpRLE *src = tp->src;
    const unsigned char *data = src->data;
    const unsigned char *const runs0 = src->runs;
    const size_t *const src_scan = src->scan_run;
    const int sjlen = src->jlen, sklen = src->klen;
    const unsigned silen = (unsigned)src->ilen;
    const size_t si = tp->scoef[0], sj = tp->scoef[1], sk = tp->scoef[2];
    const size_t pj = tp->pcoef[1], pk = tp->pcoef[2];
    const unsigned ilen = tp->ilen;
    const size_t nscans = tp->nscans;
    Cell *const cell = tp->cell;
    unsigned char *const runs = tp->runs, *const out = tp->data;
    size_t left = src->num_voxels;
    size_t sidx = 0;

    for (int k = 0; k < sklen; k++) {
        for (int j = 0; j < sjlen; j++, sidx++) {
            const unsigned char *r = runs0 + src_scan[sidx];
            const unsigned char *end = runs0 + src_scan[sidx + 1];
            size_t sbase = sk * (size_t)k + sj * (size_t)j;
            unsigned pos = (unsigned)(pk * (size_t)k + pj * (size_t)j);
            unsigned i = 0;

            for (; r + 1 < end; r += 2) {
                unsigned n = r[1];
                i += r[0];
                /* Bound a malformed (e.g. loaded) copy to its own size
                 * rather than trusting its run sums. */
                if (i >= silen)
                    break;
                if (n > silen - i)
                    n = silen - i;
                if (n > left)
                    n = (unsigned)left;
                left -= n;
                for (size_t s = sbase + si * i, e = s + si * n; s != e;
                     s += si) {
                    Cell *c = &cell[s];
                    if (c->o != 0 && c->pos == pos) {
                        c->o++;
                    } else {
                        if (c->o != 0) {
                            if (write)
                                c->run = (uint32_t)(vp_rle_put_pair(
                                    runs + c->run, c->t, c->o) - runs);
                            else
                                c->run += (uint32_t)(run_bytes(c->t) +
                                                     run_bytes(c->o));
                        }
                        c->t = (uint16_t)(pos - c->pos);
                        c->o = 1;
                    }
                    c->pos = (uint16_t)(pos + 1);
                    if (write)
                        memcpy(out + (size_t)c->vox * bpv, data, bpv);
                    c->vox++;
                    data += bpv;
                }
                i += n;
            }
        }
    }

    /* Close every scanline: its open pair, then the transparent tail. */
    for (size_t s = 0; s < nscans; s++) {
        Cell *c = &cell[s];
        unsigned t = c->o ? c->t : ilen;
        unsigned tail = c->o ? ilen - c->pos : 0;
        if (write) {
            unsigned char *p = vp_rle_put_pair(runs + c->run, t, c->o);
            if (tail != 0)
                p = vp_rle_put_pair(p, tail, 0);
            c->run = (uint32_t)(p - runs);
        } else {
            c->run += (uint32_t)(run_bytes(t) + run_bytes(c->o));
            if (tail != 0)
                c->run += (uint32_t)(run_bytes(tail) + run_bytes(0));
        }
    }
}

static void transpose_count(const Transpose *tp)
{
    transpose_pass(tp, 0, 1);   /* bpv only matters when writing */
}

/* Records are small: a memcpy call per voxel would cost more than the
 * rest of the transpose, so the usual sizes get fixed-size copies. */
static void transpose_write(const Transpose *tp, size_t bpv)
{
    switch (bpv) {
    case 2: transpose_pass(tp, 1, 2); break;
    case 4: transpose_pass(tp, 1, 4); break;
    case 8: transpose_pass(tp, 1, 8); break;
    default: transpose_pass(tp, 1, bpv); break;
    }
}

static vpRLE *transpose(vpContext *vpc, const vpClassified *cv,
                        int src_axis, int dst_axis, vpResult *err)
{
    const vpRLE *src = cv->axis[src_axis];
    const int len[3] = { cv->xlen, cv->ylen, cv->zlen };
    const int *dp = vp_axis_perm[dst_axis];
    const size_t bpv = (size_t)cv->rle_bpv;
    Transpose tp;
    vpRLE *dst;
    size_t runs_total = 0, vox_total = 0;

    memset(&tp, 0, sizeof tp);
    dst = vp_rle_create(vpc, len[dp[0]], len[dp[1]], len[dp[2]]);
    if (dst == NULL)
        goto nomem;
    tp.src = src;
    tp.ilen = (unsigned)dst->ilen;
    tp.nscans = (size_t)dst->jlen * (size_t)dst->klen;
    for (int d = 0; d < 3; d++) {
        int w = vp_axis_perm[src_axis][d];
        tp.scoef[d] = w == dp[2] ? (size_t)dst->jlen : w == dp[1] ? 1 : 0;
        tp.pcoef[d] = w == dp[0];
    }
    tp.cell = vp_calloc(vpc, tp.nscans * sizeof(Cell), "transpose state");
    if (tp.cell == NULL)
        goto nomem;

    transpose_count(&tp);

    /* Counts become start offsets, which the writing pass uses as cursors;
     * the encoder state starts afresh. */
    for (size_t s = 0; s < tp.nscans; s++) {
        Cell *c = &tp.cell[s];
        dst->scan_run[s] = runs_total;
        dst->scan_data[s] = vox_total;
        runs_total += c->run;
        vox_total += c->vox;
        c->run = (uint32_t)dst->scan_run[s];
        c->vox = (uint32_t)dst->scan_data[s];
        c->pos = c->t = c->o = 0;
    }
    dst->scan_run[tp.nscans] = runs_total;
    dst->scan_data[tp.nscans] = vox_total;
    dst->num_runs = runs_total;
    dst->num_voxels = vox_total;
    if (vox_total > SIZE_MAX / bpv)
        goto nomem;
    dst->runs = vp_alloc(vpc, runs_total, "RLE runs");
    /* At least one byte, so an empty volume still has a data block. */
    dst->data = vp_alloc(vpc, vox_total ? vox_total * bpv : 1, "RLE data");
    if (dst->runs == NULL || dst->data == NULL)
        goto nomem;
    vp_advise_large(dst->runs, runs_total);
    vp_advise_large(dst->data, vox_total * bpv);
    tp.runs = dst->runs;
    tp.data = dst->data;

    transpose_write(&tp, bpv);

    vp_free(vpc, tp.cell);
    return dst;

nomem:
    vp_free(vpc, tp.cell);
    vp_rle_free(vpc, dst);
    *err = vp_error(vpc, VPERROR_NO_MEMORY);
    return NULL;
}

vpRLE *vp_rle_axis(vpContext *vpc, int axis, vpResult *err)
{
    vpClassified *cv;
    int src = -1;
    vpResult dummy;

    if (err == NULL)
        err = &dummy;
    if (vpc == NULL || axis < VP_X_AXIS || axis > VP_Z_AXIS) {
        *err = VPERROR_BAD_VALUE;
        return NULL;
    }
    cv = vpc->cv;
    /* A volume still arriving through vpClassifyScanline is not usable;
     * 0 < next_scanline < ylen*zlen only while it is being built. */
    if (cv == NULL || vpc->skip_rle[axis] ||
        (cv->next_scanline > 0 &&
         (size_t)cv->next_scanline < (size_t)cv->ylen * (size_t)cv->zlen)) {
        *err = VPERROR_BAD_VOLUME;
        return NULL;
    }
    if (cv->axis[axis] != NULL) {
        /* A returned copy may be held by the caller (a stereo pair holds
         * two), so it is never freed from here on. */
        cv->unused[axis] = 0;
        *err = VP_OK;
        return cv->axis[axis];
    }
    /* Classification leaves a Z copy; a loaded file may hold only some
     * copies, and any one of them can produce the others. */
    for (int a = VP_Z_AXIS; a >= VP_X_AXIS; a--)
        if (cv->axis[a] != NULL) {
            src = a;
            break;
        }
    /* The transpose state is sized for VP_MAX_VOLUME_DIM (see Cell); a
     * loaded volume could claim more. */
    if (src < 0 || cv->xlen <= 0 || cv->ylen <= 0 || cv->zlen <= 0 ||
        cv->xlen > VP_MAX_VOLUME_DIM || cv->ylen > VP_MAX_VOLUME_DIM ||
        cv->zlen > VP_MAX_VOLUME_DIM || cv->rle_bpv <= 0) {
        *err = VPERROR_BAD_VOLUME;
        return NULL;
    }
    cv->axis[axis] = transpose(vpc, cv, src, axis, err);
    if (cv->axis[axis] == NULL)
        return NULL;
    /* The source was never handed out, so no caller holds it, and it can
     * be made again (transposes are exact) if asked for later. */
    if (cv->unused[src]) {
        vp_rle_free(vpc, cv->axis[src]);
        cv->axis[src] = NULL;
        cv->unused[src] = 0;
    }
    *err = VP_OK;
    return cv->axis[axis];
}
