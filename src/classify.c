/*
 * classify.c: classifier tables, ramps, and classification of raw voxels,
 * 8-bit scalars or application scanlines into the Z run-length copy (the
 * other copies are made from it on demand, see rle.c).
 *
 * All three entry points feed one scanline builder, so they produce the
 * same volume from the same voxels.  A new volume is built aside and only
 * replaces the old one when complete: a failure leaves the context as it
 * was.
 */
#include <pthread.h>
#include <stdatomic.h>
#include <stdint.h>
#include <string.h>

#include "vp_internal.h"


vpResult vpSetClassifierTable(vpContext *vpc, int param_num, int param_field,
                              float *table, int table_size)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (param_num < 0 || param_num >= vpc->num_clsfy_params ||
        param_num >= VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (param_field < 0 || param_field >= vpc->num_voxel_fields)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* Kept by pointer: applications edit the table in place and only
     * reclassify.  The size is checked when it is used. */
    vpc->param_field[param_num] = param_field;
    vpc->clsfy_table[param_num] = table;
    vpc->clsfy_table_size[param_num] = table_size;
    return VP_OK;
}

vpResult vpRamp(float *dst, int stride, int num_points, int *ramp_x,
                float *ramp_y)
{
    /* No context here, so errors are returned, not recorded (VolPack 1.0). */
    if (dst == NULL || ramp_x == NULL || ramp_y == NULL || num_points < 1)
        return VPERROR_BAD_VALUE;
    for (int p = 1; p < num_points; p++)
        if (ramp_x[p] <= ramp_x[p - 1])
            return VPERROR_BAD_VALUE;
    if (num_points == 1) {
        *(float *)((char *)dst + (ptrdiff_t)ramp_x[0] * stride) = ramp_y[0];
        return VP_OK;
    }
    for (int p = 0; p + 1 < num_points; p++) {
        int x0 = ramp_x[p], x1 = ramp_x[p + 1];
        double y0 = ramp_y[p];
        double slope = ((double)ramp_y[p + 1] - y0) / (double)(x1 - x0);
        for (int x = x0; x <= x1; x++)
            *(float *)((char *)dst + (ptrdiff_t)x * stride) =
                (float)(y0 + slope * (double)(x - x0));
    }
    return VP_OK;
}

/* ---------------------------------------------------------------------- */

/* What classification needs from the context, gathered once per volume so
 * the per-voxel loop touches nothing else. */
typedef struct {
    int nparams;
    const float *table[VP_MAX_FIELDS];
    int offset[VP_MAX_FIELDS], size[VP_MAX_FIELDS];
    unsigned max[VP_MAX_FIELDS];
    double min_opacity; /* as set, recorded in the volume */
    float threshold;    /* VolPack 1.0 compares in float: the kept set
                         * then matches its files exactly */
    int bytes1;         /* every parameter field is one byte */
    int copy;           /* raw bytes copied into a record */
    int rec4;           /* 4-byte records copied whole from the raw voxel */
    int rle_bpv;
} Plan;

static void plan_init(const vpContext *vpc, double min_opacity, Plan *pl)
{
    int raw_bpv = vpc->raw_bytes_per_voxel;

    pl->nparams = vpc->num_clsfy_params;
    pl->bytes1 = 1;
    for (int p = 0; p < pl->nparams; p++) {
        int f = vpc->param_field[p];
        pl->table[p] = vpc->clsfy_table[p];
        pl->offset[p] = vpc->field_offset[f];
        pl->size[p] = vpc->field_size[f];
        pl->max[p] = (unsigned)vpc->field_max[f];
        pl->bytes1 &= pl->size[p] == 1;
    }
    pl->min_opacity = min_opacity;
    pl->threshold = (float)min_opacity;
    pl->rle_bpv = vp_rle_bytes_per_voxel(vpc);
    /* Padding to the alignment may reach past a short raw voxel; those
     * record bytes are zero instead of read from the next voxel. */
    pl->copy = pl->rle_bpv - 1 < raw_bpv ? pl->rle_bpv - 1 : raw_bpv;
    /* Then the copied opacity slot is simply overwritten. */
    pl->rec4 = pl->rle_bpv == 4 && raw_bpv >= 4;
}

/* Must equal vp_voxel_opacity (volume.c), only without the context.  np
 * and bytes1 are constants in each instance (np 0: any count; bytes1:
 * every parameter field is one byte).  The caller passes its own copy of
 * the plan: record stores are char stores, which may alias anything, so a
 * plan read through a pointer would be reloaded for every voxel. */
static FORCE_INLINE float plan_opacity(const Plan pl, const unsigned char *v,
                                       const int np, const int bytes1)
{
    const int n = np > 0 ? np : pl.nparams;
    float opacity = 1.0f;

    for (int p = 0; p < n; p++) {
        unsigned x;
        if (bytes1)
            x = v[pl.offset[p]];
        else
            x = vp_field_value(v + pl.offset[p], pl.size[p]);
        if (x > pl.max[p])
            x = pl.max[p];
        opacity *= pl.table[p][x];
    }
    return opacity;
}

static inline unsigned char opacity_byte(float opacity)
{
    float q = 255.0f * opacity;

    if (!(q > 0.0f))
        return 0;
    if (q >= 255.0f)
        return 255;
    return (unsigned char)(int)q;
}

static void cv_free(vpContext *vpc, vpClassified *cv)
{
    if (cv == NULL)
        return;
    for (int a = 0; a < 3; a++)
        vp_rle_free(vpc, cv->axis[a]);
    vp_free(vpc, cv);
}

void vp_destroy_classified(vpContext *vpc)
{
    if (vpc == NULL)
        return;
    cv_free(vpc, vpc->cv);
    vpc->cv = NULL;
}

vpResult vpDestroyClassifiedVolume(vpContext *vpc)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vp_destroy_classified(vpc);
    return VP_OK;
}

static size_t scanline_count(const vpClassified *cv)
{
    return (size_t)cv->ylen * (size_t)cv->zlen;
}

/* An empty volume of the context's size whose Z copy grows as scanlines
 * arrive; NULL when out of memory. */
static vpClassified *build_begin(vpContext *vpc, const Plan *pl)
{
    vpClassified *cv = vp_calloc(vpc, sizeof *cv, "vpClassified");
    vpRLE *z;
    size_t scans;

    if (cv == NULL)
        return NULL;
    cv->xlen = vpc->xlen;
    cv->ylen = vpc->ylen;
    cv->zlen = vpc->zlen;
    cv->rle_bpv = pl->rle_bpv;
    cv->min_opacity = pl->min_opacity;
    scans = scanline_count(cv);
    z = cv->axis[VP_Z_AXIS] = vp_rle_create(vpc, cv->xlen, cv->ylen, cv->zlen);
    if (z == NULL)
        goto fail;
    /* Reserve the worst case (every voxel kept, the most run bytes per
     * scanline): pages never touched cost nothing, the tail is given back
     * at the end, and nothing is copied while the volume grows.  Where the
     * system refuses that much address space, start small and grow. */
    cv->runs_cap = scans * ((size_t)cv->xlen + 2);
    cv->data_cap = scans * (size_t)cv->xlen;
    if (cv->data_cap <= SIZE_MAX / (size_t)cv->rle_bpv) {
        z->runs = vp_alloc(vpc, cv->runs_cap, "RLE runs");
        z->data = vp_alloc(vpc, cv->data_cap * (size_t)cv->rle_bpv,
                           "RLE data");
    }
    if (z->runs != NULL && z->data != NULL) {
        vp_advise_large(z->runs, cv->runs_cap);
        vp_advise_large(z->data, cv->data_cap * (size_t)cv->rle_bpv);
    } else {
        vp_free(vpc, z->runs);
        vp_free(vpc, z->data);
        /* (the worst case does not even fit size_t on 32-bit systems) */
        cv->runs_cap = 2 * scans + (size_t)cv->xlen + 2;
        cv->data_cap = scans * (size_t)cv->xlen / 16 + (size_t)cv->xlen;
        z->runs = vp_alloc(vpc, cv->runs_cap, "RLE runs");
        z->data = NULL;
        if (cv->data_cap <= SIZE_MAX / (size_t)cv->rle_bpv)
            z->data = vp_alloc(vpc, cv->data_cap * (size_t)cv->rle_bpv,
                               "RLE data");
        if (z->runs == NULL || z->data == NULL)
            goto fail;
    }
    return cv;
fail:
    cv_free(vpc, cv);
    return NULL;
}

/* Grows *buf so it holds at least need elements of elem bytes; leaves it
 * untouched on failure. */
static int reserve(vpContext *vpc, unsigned char **buf, size_t *cap,
                   size_t need, size_t elem, const char *use)
{
    size_t ncap = *cap;
    unsigned char *p;

    if (need <= ncap)
        return 1;
    while (ncap < need)
        ncap = ncap > SIZE_MAX / 2 ? need : 2 * ncap;
    if (ncap > SIZE_MAX / elem)
        return 0;
    p = vp_realloc(vpc, *buf, ncap * elem, use);
    if (p == NULL)
        return 0;
    *buf = p;
    *cap = ncap;
    return 1;
}

/* Classifies xlen voxels xstride bytes apart into records at data and run
 * bytes at *runs; returns the number of records. */
/* (forced inline, stamped out per parameter count: otherwise GCC may
 * keep one generic copy) */
static FORCE_INLINE size_t encode_scanline(const Plan *pl,
                                           const unsigned char *vox,
                                           ptrdiff_t xstride, int xlen,
                                           unsigned char **runs,
                                           unsigned char *data,
                                           const int np, const int bytes1,
                                           const int rec4)
{
    const Plan plan = *pl;
    const size_t bpv = (size_t)plan.rle_bpv;
    const int copy = plan.copy;
    const float threshold = plan.threshold;
    unsigned char *r = *runs, *d = data;
    unsigned t = 0, o = 0;

    for (int x = 0; x < xlen; x++, vox += xstride) {
        float opacity = plan_opacity(plan, vox, np, bytes1);
        if (opacity > threshold) {
            if (rec4) {
                memcpy(d, vox, 4);
            } else {
                int b = 0;
                for (; b < copy; b++)
                    d[b] = vox[b];
                for (; b < (int)bpv - 1; b++)
                    d[b] = 0;
            }
            d[bpv - 1] = opacity_byte(opacity);
            d += bpv;
            o++;
        } else {
            if (o != 0) {
                r = vp_rle_put_pair(r, t, o);
                t = o = 0;
            }
            t++;
        }
    }
    /* The scanline always ends after an opaque run, possibly empty. */
    *runs = vp_rle_put_pair(r, t, o);
    return (size_t)(d - data) / bpv;
}

/* The common classifiers (one or two one-byte parameters, 4-byte
 * records) get their own loops; the rest share the general one. */
static size_t encode_any(const Plan *pl, const unsigned char *vox,
                         ptrdiff_t xstride, int xlen, unsigned char **runs,
                         unsigned char *data)
{
    switch (pl->bytes1 ? pl->nparams : 0) {
    case 1:
        return pl->rec4 ?
            encode_scanline(pl, vox, xstride, xlen, runs, data, 1, 1, 1) :
            encode_scanline(pl, vox, xstride, xlen, runs, data, 1, 1, 0);
    case 2:
        return pl->rec4 ?
            encode_scanline(pl, vox, xstride, xlen, runs, data, 2, 1, 1) :
            encode_scanline(pl, vox, xstride, xlen, runs, data, 2, 1, 0);
    default:
        return encode_scanline(pl, vox, xstride, xlen, runs, data, 0, 0, 0);
    }
}

/* Classifies and encodes the next scanline (xlen voxels, xstride bytes
 * apart).  VPERROR_NO_MEMORY leaves cv as it was. */
static vpResult build_scanline(vpContext *vpc, vpClassified *cv,
                               const Plan *pl, const unsigned char *vox,
                               ptrdiff_t xstride)
{
    vpRLE *z = cv->axis[VP_Z_AXIS];
    size_t s = (size_t)cv->next_scanline;
    size_t bpv = (size_t)pl->rle_bpv;
    int xlen = cv->xlen;
    unsigned char *runs, *data;
    size_t kept;

    /* A scanline of L voxels encodes in at most L + 2 run bytes (only the
     * leading transparent and trailing opaque runs may be empty, and a
     * split run costs fewer bytes than voxels), so reserving up front
     * keeps the loop free of checks. */
    if (!reserve(vpc, &z->runs, &cv->runs_cap, z->num_runs + (size_t)xlen + 2,
                 1, "RLE runs") ||
        !reserve(vpc, &z->data, &cv->data_cap, z->num_voxels + (size_t)xlen,
                 bpv, "RLE data"))
        return vp_error(vpc, VPERROR_NO_MEMORY);

    z->scan_run[s] = z->num_runs;
    z->scan_data[s] = z->num_voxels;
    runs = z->runs + z->num_runs;
    data = z->data + z->num_voxels * bpv;
    kept = encode_any(pl, vox, xstride, xlen, &runs, data);
    z->num_runs = (size_t)(runs - z->runs);
    z->num_voxels += kept;
    cv->next_scanline++;
    return VP_OK;
}

/* Records the totals and gives back the unused growth room. */
static void build_finish(vpContext *vpc, vpClassified *cv)
{
    vpRLE *z = cv->axis[VP_Z_AXIS];
    size_t scans = scanline_count(cv);
    size_t data_bytes = z->num_voxels * (size_t)cv->rle_bpv;
    unsigned char *p;

    z->scan_run[scans] = z->num_runs;
    z->scan_data[scans] = z->num_voxels;
    /* Classification makes the Z copy whatever the view; a render along
     * another axis then frees it (vp_rle_axis) unless something used it. */
    cv->unused[VP_Z_AXIS] = 1;
    /* A failed shrink only wastes memory, so it is not an error. */
    p = vp_realloc(vpc, z->runs, z->num_runs, "RLE runs");
    if (p != NULL) {
        z->runs = p;
        cv->runs_cap = z->num_runs;
    }
    if (data_bytes != 0) {
        p = vp_realloc(vpc, z->data, data_bytes, "RLE data");
        if (p != NULL) {
            z->data = p;
            cv->data_cap = z->num_voxels;
        }
    }
}

/* Progress as whole percents, so the callback runs at most ~100 times. */
static void report_progress(vpContext *vpc, size_t done, size_t total)
{
    if (total != 0 && (done * 100 / total != (done - 1) * 100 / total ||
                       done == total))
        vp_status(vpc, (double)done / (double)total);
}

static void install(vpContext *vpc, vpClassified *cv)
{
    vp_destroy_classified(vpc);
    vpc->cv = cv;
}

/* ---------------------------------------------------------------------
 * Whole volumes (vpClassifyVolume, vpClassifyScalars): the scanlines, in
 * the Z copy's order s = z*ylen + y, are cut into chunks.  On one thread
 * the chunks are encoded one after the other at the end of the copy.  On
 * several, each thread takes the next chunk, encodes it into its own
 * staging buffer and, when all earlier chunks are in, appends it to the
 * copy.  Every scanline is encoded by the same code from the same voxels
 * whoever does it and the chunks are appended in order, so the copy is
 * identical byte for byte for any thread count.  Staging, rather than
 * encoding in place into per-chunk room, keeps the pages written to about
 * the size of the copy: on a virtual machine a page fault costs as much
 * as classifying a few thousand voxels.
 * ------------------------------------------------------------------- */

/* At least MIN_CHUNKS chunks, for balance between threads and progress
 * in whole percents, unless that makes them smaller than MIN_CHUNK_VOXELS
 * (a hand-over between threads costs microseconds); a chunk is at most
 * one slice, so progress comes at least per slice and staging is small. */
#define MIN_CHUNKS 256
#define MIN_CHUNK_VOXELS 16384

typedef struct {
    vpClassified *cv;
    Plan pl;
    /* the voxels: the raw array, or scalars through the normals kernel */
    const unsigned char *raw;
    ptrdiff_t xstride, ystride, zstride;
    const unsigned char *scalars;
    const vpNormalsPlan *np;
    int raw_bpv;
    unsigned char *scratch;     /* per part: one raw scanline */
    size_t scratch_bytes;
    size_t scans, chunk, nchunks;
    /* threads: per part, a chunk's worst case of run bytes then records */
    unsigned char *stage;
    size_t stage_runs, stage_bytes;
    atomic_size_t next;         /* next unclaimed chunk */
    size_t committed;           /* chunks appended; under lock */
    pthread_mutex_t lock;
    pthread_cond_t turn;
    vpProgress pg;
} Job;

/* The raw voxels of scanline s: in the array, or computed from the
 * scalars into the part's scratch scanline. */
static const unsigned char *job_scanline(const Job *jb, size_t s, int part,
                                         ptrdiff_t *xstride)
{
    const vpClassified *cv = jb->cv;
    size_t y = s % (size_t)cv->ylen, z = s / (size_t)cv->ylen;
    size_t xlen = (size_t)cv->xlen, slice = xlen * (size_t)cv->ylen;
    const unsigned char *sd;
    unsigned char *out;

    if (jb->scalars == NULL) {
        *xstride = jb->xstride;
        return jb->raw + (ptrdiff_t)z * jb->zstride +
               (ptrdiff_t)y * jb->ystride;
    }
    sd = jb->scalars + z * slice + y * xlen;
    out = jb->scratch + (size_t)part * jb->scratch_bytes;
    vp_normals_scanline(jb->np, sd, y > 0 ? sd - xlen : NULL,
                        y + 1 < (size_t)cv->ylen ? sd + xlen : NULL,
                        z > 0 ? sd - slice : NULL,
                        z + 1 < (size_t)cv->zlen ? sd + slice : NULL,
                        cv->xlen, out, jb->raw_bpv);
    *xstride = jb->raw_bpv;
    return out;
}

static size_t chunk_end(const Job *jb, size_t c)
{
    size_t e = (c + 1) * jb->chunk;
    return e < jb->scans ? e : jb->scans;
}

/* Encodes chunk c into runs and records at data; the Z copy's scanline
 * offsets are written relative to them.  Returns the records, and the run
 * bytes in *nruns. */
static size_t encode_chunk(const Job *jb, size_t c, unsigned char *runs,
                           unsigned char *data, int part, size_t *nruns)
{
    vpRLE *z = jb->cv->axis[VP_Z_AXIS];
    const size_t bpv = (size_t)jb->pl.rle_bpv;
    unsigned char *r = runs;
    size_t kept = 0;

    for (size_t s = c * jb->chunk, e = chunk_end(jb, c); s < e; s++) {
        ptrdiff_t xstride;
        const unsigned char *vox = job_scanline(jb, s, part, &xstride);
        z->scan_run[s] = (size_t)(r - runs);
        z->scan_data[s] = kept;
        kept += encode_any(&jb->pl, vox, xstride, jb->cv->xlen, &r,
                           data + kept * bpv);
    }
    *nruns = (size_t)(r - runs);
    return kept;
}

/* Makes chunk c's offsets absolute and counts it into the copy. */
static void commit_chunk(Job *jb, size_t c, size_t nruns, size_t kept)
{
    vpRLE *z = jb->cv->axis[VP_Z_AXIS];

    for (size_t s = c * jb->chunk, e = chunk_end(jb, c); s < e; s++) {
        z->scan_run[s] += z->num_runs;
        z->scan_data[s] += z->num_voxels;
    }
    z->num_runs += nruns;
    z->num_voxels += kept;
}

/* Part 0, which runs on the application's thread, reports the chunks
 * appended so far: the callback must not run on a worker, and must not
 * hold up the others (the lock is held on entry and on return). */
static void report_committed(Job *jb)
{
    size_t c = jb->committed;

    if (c == 0)
        return;
    pthread_mutex_unlock(&jb->lock);
    vp_progress_update(&jb->pg, chunk_end(jb, c - 1));
    pthread_mutex_lock(&jb->lock);
}

static void job_worker(void *arg, int part, int count)
{
    Job *jb = arg;
    vpRLE *z = jb->cv->axis[VP_Z_AXIS];
    const size_t bpv = (size_t)jb->pl.rle_bpv;
    unsigned char *runs = jb->stage + (size_t)part * jb->stage_bytes;
    unsigned char *data = runs + jb->stage_runs;
    size_t c;

    (void)count;
    while ((c = atomic_fetch_add(&jb->next, 1)) < jb->nchunks) {
        size_t nruns, kept = encode_chunk(jb, c, runs, data, part, &nruns);
        /* Chunks are claimed in order and the holder of the oldest one
         * never waits, so this always ends.  The copy has the worst-case
         * room (job_run), so appending never reallocates. */
        pthread_mutex_lock(&jb->lock);
        while (jb->committed != c) {
            pthread_cond_wait(&jb->turn, &jb->lock);
            if (part == 0)
                report_committed(jb);
        }
        pthread_mutex_unlock(&jb->lock);
        memcpy(z->runs + z->num_runs, runs, nruns);
        if (kept != 0)
            memcpy(z->data + z->num_voxels * bpv, data, kept * bpv);
        commit_chunk(jb, c, nruns, kept);
        pthread_mutex_lock(&jb->lock);
        jb->committed = c + 1;
        pthread_cond_broadcast(&jb->turn);
        if (part == 0)
            report_committed(jb);
        pthread_mutex_unlock(&jb->lock);
    }
    /* no chunk left to take: part 0 follows the others to the end */
    if (part == 0) {
        pthread_mutex_lock(&jb->lock);
        while (jb->committed < jb->nchunks) {
            pthread_cond_wait(&jb->turn, &jb->lock);
            report_committed(jb);
        }
        pthread_mutex_unlock(&jb->lock);
    }
}

/* One thread: each chunk goes straight to the end of the copy, growing it
 * if the worst case could not be reserved. */
static vpResult job_sequential(vpContext *vpc, Job *jb)
{
    vpClassified *cv = jb->cv;
    vpRLE *z = cv->axis[VP_Z_AXIS];
    const size_t xlen = (size_t)cv->xlen, bpv = (size_t)jb->pl.rle_bpv;

    for (size_t c = 0; c < jb->nchunks; c++) {
        size_t n = chunk_end(jb, c) - c * jb->chunk, nruns, kept;
        if (!reserve(vpc, &z->runs, &cv->runs_cap,
                     vp_size_add(z->num_runs, vp_size_mul(n, xlen + 2)), 1,
                     "RLE runs") ||
            !reserve(vpc, &z->data, &cv->data_cap,
                     vp_size_add(z->num_voxels, vp_size_mul(n, xlen)), bpv,
                     "RLE data"))
            return vp_error(vpc, VPERROR_NO_MEMORY);
        kept = encode_chunk(jb, c, z->runs + z->num_runs,
                            z->data + z->num_voxels * bpv, 0, &nruns);
        commit_chunk(jb, c, nruns, kept);
        vp_progress_update(&jb->pg, chunk_end(jb, c));
    }
    return VP_OK;
}

/* On the context's kept threads, as renders are: an application that
 * edits its tables and reclassifies would otherwise pay the creation and
 * join of every thread on every call (threads.c).  The parts need not run
 * at once (if they run in turn here, part 0 takes every chunk and the
 * others find none left), so vp_parallel_pool's fallback will do. */
static void job_parallel(vpContext *vpc, Job *jb, int parts)
{
    atomic_init(&jb->next, 0);
    jb->committed = 0;
    vp_parallel_pool(vpc, parts, job_worker, jb);
}

/* Classifies the whole volume described by jb (voxels and plan set) and
 * installs it; the context is untouched on failure. */
static vpResult job_run(vpContext *vpc, Job *jb)
{
    vpClassified *cv;
    const size_t xlen = (size_t)vpc->xlen, ylen = (size_t)vpc->ylen;
    const size_t bpv = (size_t)jb->pl.rle_bpv;
    int parts;
    vpResult r = VP_OK;

    jb->scans = ylen * (size_t)vpc->zlen;
    jb->chunk = (jb->scans + MIN_CHUNKS - 1) / MIN_CHUNKS;
    /* but not so small that handing chunks over costs more than them */
    if (jb->chunk < (MIN_CHUNK_VOXELS + xlen - 1) / xlen)
        jb->chunk = (MIN_CHUNK_VOXELS + xlen - 1) / xlen;
    if (jb->chunk > ylen)
        jb->chunk = ylen;
    jb->nchunks = (jb->scans + jb->chunk - 1) / jb->chunk;
    if ((cv = jb->cv = build_begin(vpc, &jb->pl)) == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    parts = vpc->num_threads;
    if ((size_t)parts > jb->nchunks)
        parts = (int)jb->nchunks;
    /* Threads append without growing the copy: a reallocation would call
     * the application's allocation callbacks from a worker thread. */
    if (cv->runs_cap < jb->scans * (xlen + 2) ||
        cv->data_cap < jb->scans * xlen)
        parts = 1;
    if (parts > 1) {
        /* records aligned to their size after the run bytes */
        jb->stage_runs = (jb->chunk * (xlen + 2) + 7) / 8 * 8;
        jb->stage_bytes = jb->stage_runs + jb->chunk * xlen * bpv;
        jb->stage = vp_alloc(vpc, vp_size_mul((size_t)parts, jb->stage_bytes),
                             "classification staging");
        if (jb->stage == NULL || pthread_mutex_init(&jb->lock, NULL) != 0) {
            vp_free(vpc, jb->stage);
            jb->stage = NULL;
            parts = 1;      /* slower, not wrong */
        } else if (pthread_cond_init(&jb->turn, NULL) != 0) {
            pthread_mutex_destroy(&jb->lock);
            vp_free(vpc, jb->stage);
            jb->stage = NULL;
            parts = 1;
        }
    }
    if (jb->scalars != NULL) {
        jb->scratch_bytes = (size_t)jb->raw_bpv * xlen;
        /* zeroed: the fields the normals kernel skips hold 0 */
        jb->scratch = vp_calloc(vpc, vp_size_mul((size_t)parts,
                                                 jb->scratch_bytes),
                                "scalar scanlines");
        if (jb->scratch == NULL)
            r = vp_error(vpc, VPERROR_NO_MEMORY);
    }
    if (r == VP_OK) {
        vp_progress_begin(vpc, &jb->pg, jb->scans);
        if (parts > 1)
            job_parallel(vpc, jb, parts);
        else
            r = job_sequential(vpc, jb);
    }
    if (jb->stage != NULL) {
        pthread_cond_destroy(&jb->turn);
        pthread_mutex_destroy(&jb->lock);
        vp_free(vpc, jb->stage);
        jb->stage = NULL;
    }
    vp_free(vpc, jb->scratch);
    jb->scratch = NULL;
    if (r != VP_OK) {
        cv_free(vpc, cv);
        return r;
    }
    cv->next_scanline = (int)jb->scans;
    build_finish(vpc, cv);
    install(vpc, cv);
    vp_progress_end(&jb->pg);
    return VP_OK;
}

vpResult vpClassifyVolume(vpContext *vpc)
{
    vpResult r;
    Job *jb;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK ||
        (r = vp_check_classifier(vpc)) != VP_OK)
        return r;
    if ((jb = vp_calloc(vpc, sizeof *jb, "classification job")) == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    plan_init(vpc, vpc->min_opacity, &jb->pl);
    jb->raw = vpc->raw_voxels;
    jb->xstride = vpc->xstride;
    jb->ystride = vpc->ystride;
    jb->zstride = vpc->zstride;
    r = job_run(vpc, jb);
    vp_free(vpc, jb);
    return r;
}

vpResult vpClassifyScalars(vpContext *vpc, unsigned char *scalar_data,
                           int length, int scalar_field, int gradient_field,
                           int normal_field)
{
    vpNormalsPlan *np;
    vpResult r;
    Job *jb;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (vpc->xlen <= 0 || vpc->ylen <= 0 || vpc->zlen <= 0 ||
        vpc->raw_bytes_per_voxel <= 0)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    if (length < 0 ||
        (size_t)length != vp_voxel_count(vpc->xlen, vpc->ylen, vpc->zlen) ||
        scalar_data == NULL)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    /* The normals' field errors come before the classifier's, the order
     * in which VolPack 1.0 reports them. */
    if ((np = vp_normals_plan(vpc, scalar_field, gradient_field,
                              normal_field, &r)) == NULL)
        return r;
    if ((r = vp_check_classifier(vpc)) != VP_OK) {
        vp_normals_plan_free(vpc, np);
        return r;
    }
    if ((jb = vp_calloc(vpc, sizeof *jb, "classification job")) == NULL) {
        vp_normals_plan_free(vpc, np);
        return vp_error(vpc, VPERROR_NO_MEMORY);
    }
    plan_init(vpc, vpc->min_opacity, &jb->pl);
    jb->scalars = scalar_data;
    jb->np = np;
    jb->raw_bpv = vpc->raw_bytes_per_voxel;
    r = job_run(vpc, jb);
    vp_free(vpc, jb);
    vp_normals_plan_free(vpc, np);
    return r;
}

vpResult vpClassifyScanline(vpContext *vpc, void *voxels)
{
    vpClassified *cv;
    vpResult r;
    Plan pl;
    size_t nscans;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (voxels == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    cv = vpc->cv;
    if (cv != NULL && cv->next_scanline > 0 &&
        (size_t)cv->next_scanline < scanline_count(cv)) {
        /* Continuing: the volume's own threshold, the context's tables. */
        plan_init(vpc, cv->min_opacity, &pl);
        if ((r = build_scanline(vpc, cv, &pl, voxels,
                                vpc->raw_bytes_per_voxel)) != VP_OK)
            return r;
    } else {
        /* The first scanline of a new volume; a finished one is replaced
         * only once this scanline is in. */
        if ((r = vp_check_classifier(vpc)) != VP_OK)
            return r;
        if (vpc->xlen <= 0 || vpc->ylen <= 0 || vpc->zlen <= 0)
            return vp_error(vpc, VPERROR_BAD_VOLUME);
        plan_init(vpc, vpc->min_opacity, &pl);
        if ((cv = build_begin(vpc, &pl)) == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        if ((r = build_scanline(vpc, cv, &pl, voxels,
                                vpc->raw_bytes_per_voxel)) != VP_OK) {
            cv_free(vpc, cv);
            return r;
        }
        install(vpc, cv);
    }
    nscans = scanline_count(cv);
    report_progress(vpc, (size_t)cv->next_scanline, nscans);
    if ((size_t)cv->next_scanline == nscans)
        build_finish(vpc, cv);
    return VP_OK;
}
