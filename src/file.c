/*
 * file.c: VolPack 1.0's file formats, byte for byte: raw volumes
 * (.rv), classified volumes (.cv) and context dumps (.vpc).  Min-max
 * octree files (.oct) are in octree.c.
 *
 * Files are written in the writer's byte order; a reader that finds the
 * magic number byte-swapped swaps everything as VolPack does.  All I/O
 * goes through the context's read and write callbacks; a call that moves
 * fewer bytes than asked is repeated for the rest, and one that moves none
 * (end of file) or fails is VPERROR_IO.
 *
 * A loader reads and checks the whole file into temporaries before it
 * touches the context, so a truncated, corrupt or hostile file leaves the
 * context exactly as it was and leaks nothing.  Buffers whose size a
 * header announces grow as the bytes actually arrive: a header that
 * claims gigabytes costs what the file really holds, not what it claims.
 */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>

#include "vp_internal.h"

/* ---------------------------------------------------------------------
 * I/O through the callbacks.
 * ------------------------------------------------------------------- */

/* The callbacks take an unsigned count and return int. */
#define IO_CHUNK ((size_t)1 << 30)
/* First allocation for data whose size comes from a header. */
#define READ_STEP ((size_t)16 << 20)

int vp_read_bytes(vpContext *vpc, int fd, void *buf, size_t n)
{
    unsigned char *p = buf;

    while (n > 0) {
        unsigned want = (unsigned)(n < IO_CHUNK ? n : IO_CHUNK);
        int got = vpc->read_func(fd, p, want);
        if (got <= 0 || (unsigned)got > want)
            return 0;
        p += got;
        n -= (size_t)got;
    }
    return 1;
}

int vp_write_bytes(vpContext *vpc, int fd, const void *buf, size_t n)
{
    const unsigned char *p = buf;

    while (n > 0) {
        unsigned want = (unsigned)(n < IO_CHUNK ? n : IO_CHUNK);
        int put = vpc->write_func(fd, (void *)p, want);
        if (put <= 0 || (unsigned)put > want)
            return 0;
        p += put;
        n -= (size_t)put;
    }
    return 1;
}

/* Bytes of zero padding after n bytes to reach a multiple of 8. */
static size_t pad8(size_t n)
{
    return (8 - n % 8) % 8;
}

static int skip_bytes(vpContext *vpc, int fd, size_t n)
{
    unsigned char junk[8];
    return n <= sizeof junk ? vp_read_bytes(vpc, fd, junk, n) : 0;
}

static int write_zeros(vpContext *vpc, int fd, size_t n)
{
    static const unsigned char zeros[8];
    return n <= sizeof zeros ? vp_write_bytes(vpc, fd, zeros, n) : 0;
}

/*
 * Reads n bytes into a new buffer (at least 1 byte is allocated).  The
 * buffer starts at READ_STEP at most and doubles while data keeps coming,
 * so a truncated file with a huge announced size fails with VPERROR_IO
 * after allocating about what it held.
 */
vpResult vp_read_alloc(vpContext *vpc, int fd, size_t n, const char *use,
                       unsigned char **out)
{
    size_t cap = n < READ_STEP ? n : READ_STEP, have = 0;
    unsigned char *buf = vp_alloc(vpc, cap, use);

    *out = NULL;
    if (buf == NULL)
        return VPERROR_NO_MEMORY;
    for (;;) {
        unsigned char *p;
        size_t ncap;
        if (!vp_read_bytes(vpc, fd, buf + have, cap - have)) {
            vp_free(vpc, buf);
            return VPERROR_IO;
        }
        have = cap;
        if (have == n)
            break;
        ncap = cap > n / 2 ? n : 2 * cap;
        p = vp_realloc(vpc, buf, ncap, use);
        if (p == NULL) {
            vp_free(vpc, buf);
            return VPERROR_NO_MEMORY;
        }
        buf = p;
        cap = ncap;
    }
    *out = buf;
    return VP_OK;
}

static uint32_t bswap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

static void swap_words(uint32_t *w, size_t n)
{
    for (size_t i = 0; i < n; i++)
        w[i] = bswap32(w[i]);
}

/* Header words 0..n-1 of a file whose magic is word 0: returns 1 (native),
 * 2 (swapped, now swapped back) or 0 (not this magic). */
static int check_magic(uint32_t *w, size_t n, uint32_t magic)
{
    if (w[0] == magic)
        return 1;
    if (bswap32(w[0]) != magic)
        return 0;
    swap_words(w, n);
    return 2;
}

/* Reverses the 2- and 4-byte fields of count packed records. */
static void swap_records(unsigned char *rec, size_t count, size_t bpv,
                         int nfields, const int *size, const int *offset)
{
    for (int f = 0; f < nfields; f++) {
        unsigned char *p = rec + offset[f];
        if (size[f] == 2) {
            for (size_t i = 0; i < count; i++, p += bpv) {
                unsigned char t = p[0];
                p[0] = p[1];
                p[1] = t;
            }
        } else if (size[f] == 4) {
            for (size_t i = 0; i < count; i++, p += bpv) {
                unsigned char t0 = p[0], t1 = p[1];
                p[0] = p[3];
                p[1] = p[2];
                p[2] = t1;
                p[3] = t0;
            }
        }
    }
}

/* ---------------------------------------------------------------------
 * Raw volumes (.rv): 11 words, field_size[nvf],
 * field_offset[nvf], field_max[nvf], then the voxel block as in memory.
 * ------------------------------------------------------------------- */

#define RV_WORDS 11

vpResult vpStoreRawVolume(vpContext *vpc, int fd)
{
    uint32_t hdr[RV_WORDS + 3 * VP_MAX_FIELDS];
    vpResult r;
    int nvf;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK)
        return r;
    nvf = vpc->num_voxel_fields;
    hdr[0] = VP_RVFILE_MAGIC;
    hdr[1] = (uint32_t)vpc->xlen;
    hdr[2] = (uint32_t)vpc->ylen;
    hdr[3] = (uint32_t)vpc->zlen;
    hdr[4] = (uint32_t)vpc->raw_bytes_per_voxel;
    hdr[5] = (uint32_t)nvf;
    hdr[6] = (uint32_t)vpc->num_shade_fields;
    hdr[7] = (uint32_t)vpc->num_clsfy_params;
    hdr[8] = (uint32_t)vpc->xstride;
    hdr[9] = (uint32_t)vpc->ystride;
    hdr[10] = (uint32_t)vpc->zstride;
    for (int f = 0; f < nvf; f++) {
        hdr[RV_WORDS + f] = (uint32_t)vpc->field_size[f];
        hdr[RV_WORDS + nvf + f] = (uint32_t)vpc->field_offset[f];
        hdr[RV_WORDS + 2 * nvf + f] = (uint32_t)vpc->field_max[f];
    }
    if (!vp_write_bytes(vpc, fd, hdr,
                     sizeof(uint32_t) * (RV_WORDS + 3 * (size_t)nvf)) ||
        !vp_write_bytes(vpc, fd, vpc->raw_voxels, (size_t)vpc->raw_voxels_size))
        return vp_error(vpc, VPERROR_IO);
    return VP_OK;
}

/* The layout a .rv header describes, checked. */
typedef struct {
    int xlen, ylen, zlen, bpv, nvf, nsf, ncf;
    int stride[3];
    int size[VP_MAX_FIELDS], offset[VP_MAX_FIELDS], max[VP_MAX_FIELDS];
    size_t bytes;
} RvLayout;

static int dim_ok(uint32_t len)
{
    return len >= 1 && len <= VP_MAX_VOLUME_DIM;
}

static int field_size_ok(uint32_t size)
{
    return size == 1 || size == 2 || size == 4;
}

static int rv_layout(const uint32_t *h, RvLayout *l)
{
    const uint32_t *fs, *fo, *fm;
    uint64_t bytes;
    int64_t lo = 0, hi = 0;
    int len[3];

    if (!dim_ok(h[1]) || !dim_ok(h[2]) || !dim_ok(h[3]))
        return 0;
    l->xlen = len[0] = (int)h[1];
    l->ylen = len[1] = (int)h[2];
    l->zlen = len[2] = (int)h[3];
    /* raw_voxels_size is an int */
    if (h[4] < 1 || h[4] > INT_MAX)
        return 0;
    bytes = (uint64_t)h[1] * h[2] * h[3] * h[4];
    if (bytes > INT_MAX || bytes > SIZE_MAX)
        return 0;
    l->bpv = (int)h[4];
    l->bytes = (size_t)bytes;
    l->nvf = (int)h[5];               /* 1..VP_MAX_FIELDS-1, checked */
    if (h[6] > h[5] || h[7] > h[5])
        return 0;
    l->nsf = (int)h[6];
    l->ncf = (int)h[7];
    fs = h + RV_WORDS;
    fo = fs + l->nvf;
    fm = fo + l->nvf;
    for (int f = 0; f < l->nvf; f++) {
        if (!field_size_ok(fs[f]) || fo[f] > h[4] || fs[f] > h[4] - fo[f] ||
            fm[f] > INT_MAX)
            return 0;
        l->size[f] = (int)fs[f];
        l->offset[f] = (int)fo[f];
        l->max[f] = (int)fm[f];
    }
    /* Every voxel must lie in the block the file holds. */
    for (int d = 0; d < 3; d++) {
        int32_t s = (int32_t)h[8 + d];
        int64_t e = (int64_t)(len[d] - 1) * s;
        l->stride[d] = s;
        if (e < 0)
            lo += e;
        else
            hi += e;
    }
    if (lo < 0 || hi + l->bpv > (int64_t)l->bytes)
        return 0;
    return 1;
}

vpResult vpLoadRawVolume(vpContext *vpc, int fd)
{
    uint32_t h[RV_WORDS + 3 * VP_MAX_FIELDS];
    RvLayout l;
    unsigned char *data = NULL;
    int swap;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!vp_read_bytes(vpc, fd, h, sizeof(uint32_t) * RV_WORDS))
        return vp_error(vpc, VPERROR_IO);
    if ((swap = check_magic(h, RV_WORDS, VP_RVFILE_MAGIC)) == 0 ||
        h[5] < 1 || h[5] >= VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_BAD_FILE);
    if (!vp_read_bytes(vpc, fd, h + RV_WORDS, sizeof(uint32_t) * 3 * h[5]))
        return vp_error(vpc, VPERROR_IO);
    if (swap == 2)
        swap_words(h + RV_WORDS, 3 * h[5]);
    if (!rv_layout(h, &l))
        return vp_error(vpc, VPERROR_BAD_FILE);

    if (vpc->mmap_func != NULL && swap == 1) {
        /* The voxels stay in the file.  A mapping past the end of a short
         * file would fault on first use, so a regular file must be long
         * enough (other descriptors cannot be checked). */
        unsigned offset =
            (unsigned)(sizeof(uint32_t) * (RV_WORDS + 3 * (size_t)l.nvf));
        struct stat st;
        if (fstat(fd, &st) == 0 && S_ISREG(st.st_mode) &&
            (uint64_t)st.st_size < (uint64_t)offset + l.bytes)
            return vp_error(vpc, VPERROR_IO);
        data = vpc->mmap_func(fd, offset, vpc->client_data);
        if (data == NULL || data == (void *)-1)
            return vp_error(vpc, VPERROR_IO);
    } else {
        if ((r = vp_read_alloc(vpc, fd, l.bytes, "raw voxels", &data)) != VP_OK)
            return vp_error(vpc, r);
        if (swap == 2)
            swap_records(data, l.bytes / (size_t)l.bpv, (size_t)l.bpv, l.nvf,
                         l.size, l.offset);
    }

    /* Install.  The array is the application's from now on. */
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    vpc->xlen = l.xlen;
    vpc->ylen = l.ylen;
    vpc->zlen = l.zlen;
    vpc->raw_bytes_per_voxel = l.bpv;
    vpc->num_voxel_fields = l.nvf;
    vpc->num_shade_fields = l.nsf;
    vpc->num_clsfy_params = l.ncf;
    for (int f = 0; f < l.nvf; f++) {
        vpc->field_size[f] = l.size[f];
        vpc->field_offset[f] = l.offset[f];
        vpc->field_max[f] = l.max[f];
    }
    vpc->raw_voxels = data;
    vpc->raw_voxels_size = (int)l.bytes;
    vpc->xstride = l.stride[0];
    vpc->ystride = l.stride[1];
    vpc->zstride = l.stride[2];
    vp_invalidate_view(vpc);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Classified volumes (.cv): 16 header words, the shading
 * fields, padding to 8, then for each copy X, Y, Z that exists its run
 * lengths, voxel records and per-slice scan offsets, each padded to 8.
 * ------------------------------------------------------------------- */

#define CV_WORDS 16


static int cv_building(const vpClassified *cv)
{
    return cv->next_scanline > 0 &&
           (size_t)cv->next_scanline < (size_t)cv->ylen * (size_t)cv->zlen;
}

vpResult vpStoreClassifiedVolume(vpContext *vpc, int fd)
{
    uint32_t h[CV_WORDS + 3 * VP_MAX_FIELDS];
    int32_t offs[2 * VP_MAX_VOLUME_DIM];
    vpClassified *cv;
    const vpRLE *copy[3];
    size_t bpv, hbytes;
    float mo;
    int nsf;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_voxel_fields(vpc)) != VP_OK)
        return r;
    nsf = vpc->num_shade_fields;
    if (nsf < 0 || nsf > vpc->num_voxel_fields)
        return vp_error(vpc, VPERROR_BAD_VOXEL);
    cv = vpc->cv;
    if (cv == NULL || cv_building(cv) || cv->rle_bpv <= 0)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    bpv = (size_t)cv->rle_bpv;
    /* VolPack always has all three copies unless one is disabled; make
     * the missing ones so that it can read the file. */
    for (int a = 0; a < 3; a++) {
        if (cv->axis[a] == NULL && !vpc->skip_rle[a] &&
            vp_rle_axis(vpc, a, &r) == NULL)
            return vp_error(vpc, r);
        copy[a] = cv->axis[a];
    }
    for (int a = 0; a < 3; a++) {
        const int len[3] = { cv->xlen, cv->ylen, cv->zlen };
        const vpRLE *c = copy[a];
        if (c == NULL)
            continue;
        if (c->ilen != len[vp_axis_perm[a][0]] || c->jlen != len[vp_axis_perm[a][1]] ||
            c->klen != len[vp_axis_perm[a][2]] || c->klen > VP_MAX_VOLUME_DIM ||
            c->num_runs == 0)
            return vp_error(vpc, VPERROR_BAD_VOLUME);
        /* scan offsets are 32-bit signed byte indices */
        if (c->num_runs > INT32_MAX || c->num_voxels > INT32_MAX / bpv)
            return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    }

    h[0] = VP_CVFILE_MAGIC;
    h[1] = (uint32_t)cv->xlen;
    h[2] = (uint32_t)cv->ylen;
    h[3] = (uint32_t)cv->zlen;
    h[4] = (uint32_t)cv->rle_bpv;
    h[5] = (uint32_t)nsf;
    for (int a = 0; a < 3; a++) {
        h[6 + 3 * a] = copy[a] ? (uint32_t)copy[a]->num_runs : 0;
        h[7 + 3 * a] = copy[a] ? (uint32_t)copy[a]->num_voxels : 0;
        h[8 + 3 * a] = copy[a] ? 1 : 0;
    }
    /* the threshold the volume was classified with */
    mo = (float)cv->min_opacity;
    memcpy(&h[15], &mo, sizeof mo);
    for (int f = 0; f < nsf; f++) {
        h[CV_WORDS + f] = (uint32_t)vpc->field_size[f];
        h[CV_WORDS + nsf + f] = (uint32_t)vpc->field_offset[f];
        h[CV_WORDS + 2 * nsf + f] = (uint32_t)vpc->field_max[f];
    }
    hbytes = sizeof(uint32_t) * (CV_WORDS + 3 * (size_t)nsf);
    if (!vp_write_bytes(vpc, fd, h, hbytes) ||
        !write_zeros(vpc, fd, pad8(hbytes)))
        return vp_error(vpc, VPERROR_IO);

    for (int a = 0; a < 3; a++) {
        const vpRLE *c = copy[a];
        size_t dbytes, obytes;
        if (c == NULL)
            continue;
        dbytes = c->num_voxels * bpv;
        /* one offset per slice, VolPack's: scanline 0 of each slice */
        for (int k = 0; k < c->klen; k++) {
            size_t s = (size_t)k * (size_t)c->jlen;
            offs[2 * k] = (int32_t)c->scan_run[s];
            offs[2 * k + 1] = (int32_t)(c->scan_data[s] * bpv);
        }
        obytes = sizeof(int32_t) * 2 * (size_t)c->klen;
        if (!vp_write_bytes(vpc, fd, c->runs, c->num_runs) ||
            !write_zeros(vpc, fd, pad8(c->num_runs)) ||
            !vp_write_bytes(vpc, fd, c->data, dbytes) ||
            !write_zeros(vpc, fd, pad8(dbytes)) ||
            !vp_write_bytes(vpc, fd, offs, obytes) ||
            !write_zeros(vpc, fd, pad8(obytes)))
            return vp_error(vpc, VPERROR_IO);
    }
    return VP_OK;
}

/*
 * Fills the per-scanline offsets of a copy from its run lengths.  Every
 * scanline must be (transparent, opaque) byte pairs summing to exactly
 * ilen and the scanlines must use every run byte; returns 0 otherwise.
 */
static int index_runs(vpRLE *c)
{
    const unsigned char *runs = c->runs;
    const size_t n = c->num_runs;
    const size_t nscans = (size_t)c->jlen * (size_t)c->klen;
    const unsigned ilen = (unsigned)c->ilen;
    size_t p = 0, vox = 0;

    for (size_t s = 0; s < nscans; s++) {
        unsigned i = 0;
        c->scan_run[s] = p;
        c->scan_data[s] = vox;
        do {
            unsigned t, o;
            if (n - p < 2)
                return 0;
            t = runs[p];
            o = runs[p + 1];
            p += 2;
            if (t > ilen - i)
                return 0;
            i += t;
            if (o > ilen - i)
                return 0;
            i += o;
            vox += o;
        } while (i < ilen);
    }
    if (p != n)
        return 0;
    c->scan_run[nscans] = p;
    c->scan_data[nscans] = vox;
    return 1;
}

static void cv_free(vpContext *vpc, vpClassified *cv)
{
    if (cv == NULL)
        return;
    for (int a = 0; a < 3; a++)
        vp_rle_free(vpc, cv->axis[a]);
    vp_free(vpc, cv);
}

/* Reads one copy (counts already checked against the header) into c. */
static vpResult cv_read_copy(vpContext *vpc, int fd, vpRLE *c, size_t bpv,
                             size_t num_offsets, int swap, int nsf,
                             const int *fsize, const int *foff)
{
    size_t dbytes = c->num_voxels * bpv;
    size_t nent = num_offsets * (size_t)c->klen, obytes = nent * 8;
    unsigned char *ob;
    vpResult r;

    if ((r = vp_read_alloc(vpc, fd, c->num_runs, "RLE runs", &c->runs)) != VP_OK)
        return r;
    if (!skip_bytes(vpc, fd, pad8(c->num_runs)))
        return VPERROR_IO;
    /* Checked before the voxels are read: the runs say how many there
     * must be. */
    if (!index_runs(c) ||
        c->scan_data[(size_t)c->jlen * (size_t)c->klen] != c->num_voxels)
        return VPERROR_BAD_FILE;
    if ((r = vp_read_alloc(vpc, fd, dbytes, "RLE data", &c->data)) != VP_OK)
        return r;
    if (!skip_bytes(vpc, fd, pad8(dbytes)))
        return VPERROR_IO;
    if (swap)
        swap_records(c->data, c->num_voxels, bpv, nsf, fsize, foff);
    if (nent == 0)
        return VP_OK;
    /* The offsets are redundant with the runs: they must agree. */
    if ((r = vp_read_alloc(vpc, fd, obytes, "scan offsets", &ob)) != VP_OK)
        return r;
    if (!skip_bytes(vpc, fd, pad8(obytes))) {
        vp_free(vpc, ob);
        return VPERROR_IO;
    }
    r = VP_OK;
    for (size_t e = 0; e < nent && r == VP_OK; e++) {
        uint32_t w[2];
        int64_t len, dat;
        memcpy(w, ob + 8 * e, sizeof w);
        if (swap)
            swap_words(w, 2);
        len = (int32_t)w[0];
        dat = (int32_t)w[1];
        if (num_offsets == 1) {
            size_t s = e * (size_t)c->jlen;
            if ((uint64_t)len != c->scan_run[s] ||
                (uint64_t)dat != c->scan_data[s] * bpv)
                r = VPERROR_BAD_FILE;
        } else if (len < 0 || (uint64_t)len > c->num_runs || dat < 0 ||
                   (uint64_t)dat > dbytes) {
            /* several offsets per slice: their order is not documented,
             * so only their range is checked (they are rebuilt anyway) */
            r = VPERROR_BAD_FILE;
        }
    }
    vp_free(vpc, ob);
    return r;
}

vpResult vpLoadClassifiedVolume(vpContext *vpc, int fd)
{
    uint32_t h[CV_WORDS + 3 * VP_MAX_FIELDS];
    int fsize[VP_MAX_FIELDS], foff[VP_MAX_FIELDS], fmax[VP_MAX_FIELDS];
    int len[3], nsf, rle_bpv, end = 0, swap, compatible;
    size_t hbytes;
    float mo;
    vpClassified *cv;
    vpResult r = VP_OK;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!vp_read_bytes(vpc, fd, h, sizeof(uint32_t) * CV_WORDS))
        return vp_error(vpc, VPERROR_IO);
    if ((swap = check_magic(h, CV_WORDS, VP_CVFILE_MAGIC)) == 0 ||
        !dim_ok(h[1]) || !dim_ok(h[2]) || !dim_ok(h[3]) ||
        h[5] < 1 || h[5] >= VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_BAD_FILE);
    swap = swap == 2;
    nsf = (int)h[5];
    hbytes = sizeof(uint32_t) * (CV_WORDS + 3 * (size_t)nsf);
    if (!vp_read_bytes(vpc, fd, h + CV_WORDS, hbytes - 4 * CV_WORDS) ||
        !skip_bytes(vpc, fd, pad8(hbytes)))
        return vp_error(vpc, VPERROR_IO);
    if (swap)
        swap_words(h + CV_WORDS, 3 * (size_t)nsf);

    /* Shading fields: within the record, before its opacity byte.  Field
     * offsets are shorts in VolPack, which bounds the record size. */
    for (int f = 0; f < nsf; f++) {
        uint32_t s = h[CV_WORDS + f], o = h[CV_WORDS + nsf + f];
        uint32_t m = h[CV_WORDS + 2 * nsf + f];
        if (!field_size_ok(s) || o > INT16_MAX || m > INT_MAX)
            return vp_error(vpc, VPERROR_BAD_FILE);
        fsize[f] = (int)s;
        foff[f] = (int)o;
        fmax[f] = (int)m;
        if (foff[f] + fsize[f] > end)
            end = foff[f] + fsize[f];
    }
    /* VolPack's record size is end + 1 rounded up to the largest field */
    if (h[4] < (uint32_t)end + 1 || h[4] > (uint32_t)end + 4)
        return vp_error(vpc, VPERROR_BAD_FILE);
    rle_bpv = (int)h[4];
    memcpy(&mo, &h[15], sizeof mo);
    if (!(mo >= 0.0f && mo <= 1.0f) && mo != -1.0f)
        return vp_error(vpc, VPERROR_BAD_FILE);
    len[0] = (int)h[1];
    len[1] = (int)h[2];
    len[2] = (int)h[3];
    for (int a = 0; a < 3; a++) {
        uint64_t ilen = (uint64_t)len[vp_axis_perm[a][0]];
        uint64_t jlen = (uint64_t)len[vp_axis_perm[a][1]];
        uint64_t nscans = jlen * (uint64_t)len[vp_axis_perm[a][2]];
        uint32_t runs = h[6 + 3 * a], vox = h[7 + 3 * a], noff = h[8 + 3 * a];
        if (runs == 0) {
            /* an absent copy has nothing at all */
            if (vox != 0 || noff != 0)
                return vp_error(vpc, VPERROR_BAD_FILE);
            continue;
        }
        /* at least one pair per scanline; ilen+2 bytes hold any VolPack
         * scanline, twice that is a generous sanity bound */
        if (runs < 2 * nscans || runs > nscans * (2 * ilen + 2) ||
            vox > nscans * ilen || noff > jlen ||
            (uint64_t)vox * (uint64_t)rle_bpv > SIZE_MAX)
            return vp_error(vpc, VPERROR_BAD_FILE);
    }

    cv = vp_calloc(vpc, sizeof *cv, "vpClassified");
    if (cv == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    cv->xlen = len[0];
    cv->ylen = len[1];
    cv->zlen = len[2];
    cv->rle_bpv = rle_bpv;
    cv->min_opacity = mo;
    cv->next_scanline = len[1] * len[2];       /* complete */
    for (int a = 0; a < 3 && r == VP_OK; a++) {
        vpRLE *c;
        if (h[6 + 3 * a] == 0)
            continue;
        c = cv->axis[a] = vp_rle_create(vpc, len[vp_axis_perm[a][0]],
                                        len[vp_axis_perm[a][1]],
                                        len[vp_axis_perm[a][2]]);
        if (c == NULL) {
            r = VPERROR_NO_MEMORY;
            break;
        }
        c->num_runs = h[6 + 3 * a];
        c->num_voxels = h[7 + 3 * a];
        r = cv_read_copy(vpc, fd, c, (size_t)rle_bpv, h[8 + 3 * a], swap,
                         nsf, fsize, foff);
    }
    if (r != VP_OK) {
        cv_free(vpc, cv);
        return vp_error(vpc, r);
    }

    /* Install.  A context whose layout cannot describe the records takes
     * the file's (VolPack's rule); the old volume is always freed. */
    compatible = vpc->xlen == len[0] && vpc->ylen == len[1] &&
                 vpc->zlen == len[2] &&
                 vpc->raw_bytes_per_voxel >= rle_bpv &&
                 vpc->num_voxel_fields >= nsf;
    for (int f = 0; f < nsf && compatible; f++)
        compatible = vpc->field_size[f] == fsize[f] &&
                     vpc->field_offset[f] == foff[f] &&
                     vpc->field_max[f] == fmax[f];
    vp_destroy_classified(vpc);
    if (!compatible) {
        vp_destroy_octree(vpc);
        vpc->raw_voxels = NULL;
        vpc->raw_voxels_size = 0;
        vpc->xstride = vpc->ystride = vpc->zstride = 0;
        vpc->xlen = len[0];
        vpc->ylen = len[1];
        vpc->zlen = len[2];
        vpc->raw_bytes_per_voxel = rle_bpv;
        vpc->num_voxel_fields = nsf;
        vpc->num_shade_fields = nsf;
        for (int f = 0; f < nsf; f++) {
            vpc->field_size[f] = fsize[f];
            vpc->field_offset[f] = foff[f];
            vpc->field_max[f] = fmax[f];
        }
    }
    vpc->min_opacity = mo;
    vpc->cv = cv;
    vp_invalidate_view(vpc);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Context dumps (.vpc).
 *
 * VolPack dumps the first 2120 bytes of its own context struct.  This
 * context has another layout, so each field is written at the offset and
 * with the type it has in VolPack's struct as compiled for x86-64 (the
 * only layout supported: 8-byte pointers, 4-byte int, natural alignment);
 * gaps are zero.  Pointers are written as 0: a loader resets them anyway.
 * Byte order is native and not checked, as in VolPack.
 * ------------------------------------------------------------------- */

#define VPC_WORDS 6
#define VPC_PREFIX 2120

/* offsets in VolPack's x86-64 struct */
enum {
    O_XLEN = 0, O_YLEN = 4, O_ZLEN = 8, O_RAW_BPV = 12, O_NVF = 14,
    O_NSF = 16, O_FIELD_SIZE = 18, O_FIELD_OFFSET = 30, O_FIELD_MAX = 44,
    O_RAW_VOXELS = 72, O_RAW_SIZE = 80, O_XSTRIDE = 84, O_YSTRIDE = 88,
    O_ZSTRIDE = 92, O_MIN_OPACITY = 96, O_NCP = 104, O_PARAM_FIELD = 108,
    O_CLSFY_TABLE = 136, O_CLSFY_TABLE_SIZE = 184, O_COLOR_CHANNELS = 208,
    O_SHADING_MODE = 212, O_SHADE_COLOR_TABLE = 216,
    O_SHADE_COLOR_SIZE = 224, O_SHADE_WEIGHT_TABLE = 232,
    O_SHADE_WEIGHT_SIZE = 240, O_NUM_MATERIALS = 244, O_COLOR_FIELD = 246,
    O_WEIGHT_FIELD = 248, O_MATL_PROPS = 256, O_LIGHT_ENABLE = 1216,
    O_LIGHT_VECTOR = 1232, O_LIGHT_COLOR = 1424, O_LIGHT_BOTH_SIDES = 1568,
    O_REVERSE_SIDES = 1572, O_DC_ENABLE = 1576, O_DC_FRONT = 1584,
    O_DC_DENSITY = 1592, O_DC_LEN_HINT = 1600, O_DC_QUANT = 1608,
    O_TRANSFORMS = 1616, O_CURRENT_MATRIX = 2000, O_CONCAT_LEFT = 2004,
    O_AXIS_OVERRIDE = 2008, O_IMAGE = 2016, O_IMAGE_WIDTH = 2024,
    O_IMAGE_HEIGHT = 2028, O_IMAGE_SCAN = 2032, O_PIXEL_TYPE = 2036,
    O_MAX_OPACITY = 2040, O_INT_WIDTH_HINT = 2048, O_INT_HEIGHT_HINT = 2050,
    O_CLAMP_SHADE = 2052, O_PARAM_MAXRANGE = 2056, O_RLE_BPV = 2080,
    O_SKIP_RLE = 2084, O_ENABLE_SHADOWS = 2096, O_SHADOW_LIGHT = 2098,
    O_SHADOW_WIDTH_HINT = 2100, O_SHADOW_HEIGHT_HINT = 2102,
    O_SHADOW_COLOR_TABLE = 2104, O_SHADOW_COLOR_SIZE = 2112,
    O_SHADOW_BIAS = 2116
};

static void put16(unsigned char *p, int off, int v)
{
    int16_t s = (int16_t)v;           /* VolPack's shorts wrap the same way */
    memcpy(p + off, &s, sizeof s);
}

static void put32(unsigned char *p, int off, int v)
{
    int32_t s = v;
    memcpy(p + off, &s, sizeof s);
}

static void putd(unsigned char *p, int off, double v)
{
    memcpy(p + off, &v, sizeof v);
}

static int get16(const unsigned char *p, int off)
{
    int16_t s;
    memcpy(&s, p + off, sizeof s);
    return s;
}

static int get32(const unsigned char *p, int off)
{
    int32_t s;
    memcpy(&s, p + off, sizeof s);
    return s;
}

static double getd(const unsigned char *p, int off)
{
    double v;
    memcpy(&v, p + off, sizeof v);
    return v;
}

static void vpc_encode(const vpContext *vpc, unsigned char *p)
{
    memset(p, 0, VPC_PREFIX);
    put32(p, O_XLEN, vpc->xlen);
    put32(p, O_YLEN, vpc->ylen);
    put32(p, O_ZLEN, vpc->zlen);
    put16(p, O_RAW_BPV, vpc->raw_bytes_per_voxel);
    put16(p, O_NVF, vpc->num_voxel_fields);
    put16(p, O_NSF, vpc->num_shade_fields);
    for (int f = 0; f < VP_MAX_FIELDS; f++) {
        put16(p, O_FIELD_SIZE + 2 * f, vpc->field_size[f]);
        put16(p, O_FIELD_OFFSET + 2 * f, vpc->field_offset[f]);
        put32(p, O_FIELD_MAX + 4 * f, vpc->field_max[f]);
        put32(p, O_PARAM_FIELD + 4 * f, vpc->param_field[f]);
        put32(p, O_CLSFY_TABLE_SIZE + 4 * f, vpc->clsfy_table_size[f]);
        put32(p, O_PARAM_MAXRANGE + 4 * f, vpc->param_maxrange[f]);
    }
    put32(p, O_RAW_SIZE, vpc->raw_voxels_size);
    put32(p, O_XSTRIDE, vpc->xstride);
    put32(p, O_YSTRIDE, vpc->ystride);
    put32(p, O_ZSTRIDE, vpc->zstride);
    putd(p, O_MIN_OPACITY, vpc->min_opacity);
    put32(p, O_NCP, vpc->num_clsfy_params);
    put32(p, O_COLOR_CHANNELS, vpc->color_channels);
    put32(p, O_SHADING_MODE, vpc->shading_mode);
    put32(p, O_SHADE_COLOR_SIZE, vpc->shade_color_table_size);
    put32(p, O_SHADE_WEIGHT_SIZE, vpc->shade_weight_table_size);
    put16(p, O_NUM_MATERIALS, vpc->num_materials);
    put16(p, O_COLOR_FIELD, vpc->color_field);
    put16(p, O_WEIGHT_FIELD, vpc->weight_field);
    for (int m = 0; m < VP_MAX_MATERIAL; m++)
        for (int s = 0; s < 2; s++)
            for (int q = 0; q < VP_MP_COUNT; q++)
                putd(p, O_MATL_PROPS + 8 * ((m * 2 + s) * VP_MP_COUNT + q),
                     vpc->matl_props[m][s][q]);
    for (int l = 0; l < VP_MAX_LIGHTS; l++) {
        put16(p, O_LIGHT_ENABLE + 2 * l, vpc->light_enable[l]);
        for (int q = 0; q < 4; q++)
            putd(p, O_LIGHT_VECTOR + 8 * (4 * l + q), vpc->light_vector[l][q]);
        for (int q = 0; q < 3; q++)
            putd(p, O_LIGHT_COLOR + 8 * (3 * l + q), vpc->light_color[l][q]);
    }
    put32(p, O_LIGHT_BOTH_SIDES, vpc->light_both_sides);
    put32(p, O_REVERSE_SIDES, vpc->reverse_surface_sides);
    put16(p, O_DC_ENABLE, vpc->dc_enable);
    putd(p, O_DC_FRONT, vpc->dc_front_factor);
    putd(p, O_DC_DENSITY, vpc->dc_density);
    put32(p, O_DC_LEN_HINT, vpc->dc_table_len_hint);
    putd(p, O_DC_QUANT, vpc->dc_quantization);
    for (int t = 0; t < 3; t++)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                putd(p, O_TRANSFORMS + 8 * (16 * t + 4 * i + j),
                     vpc->transforms[t][i][j]);
    put16(p, O_CURRENT_MATRIX, vpc->current_matrix);
    put32(p, O_CONCAT_LEFT, vpc->concat_left);
    put32(p, O_AXIS_OVERRIDE, vpc->axis_override);
    put32(p, O_IMAGE_WIDTH, vpc->image_width);
    put32(p, O_IMAGE_HEIGHT, vpc->image_height);
    put16(p, O_IMAGE_SCAN, vpc->image_bytes_per_scan);
    put32(p, O_PIXEL_TYPE, vpc->pixel_type);
    putd(p, O_MAX_OPACITY, vpc->max_opacity);
    put16(p, O_INT_WIDTH_HINT, vpc->int_width_hint);
    put16(p, O_INT_HEIGHT_HINT, vpc->int_height_hint);
    put16(p, O_CLAMP_SHADE, vpc->clamp_shade_table);
    put16(p, O_RLE_BPV, vpc->cv != NULL ? vpc->cv->rle_bpv : 0);
    for (int a = 0; a < 3; a++)
        put32(p, O_SKIP_RLE + 4 * a, vpc->skip_rle[a]);
    put16(p, O_ENABLE_SHADOWS, vpc->enable_shadows);
    put16(p, O_SHADOW_LIGHT, vpc->shadow_light_num);
    put16(p, O_SHADOW_WIDTH_HINT, vpc->shadow_width_hint);
    put16(p, O_SHADOW_HEIGHT_HINT, vpc->shadow_height_hint);
    put32(p, O_SHADOW_COLOR_SIZE, vpc->shadow_color_table_size);
    put32(p, O_SHADOW_BIAS, vpc->shadow_bias);
    /* O_RAW_VOXELS, O_CLSFY_TABLE, O_SHADE_*_TABLE, O_IMAGE and
     * O_SHADOW_COLOR_TABLE are pointers: left 0 */
}

static int finite_all(const double *v, int n)
{
    for (int i = 0; i < n; i++)
        if (!isfinite(v[i]))
            return 0;
    return 1;
}

static int hint_ok(int v)
{
    return v >= 0 && v <= 32767;
}

/*
 * Decodes a prefix into t (a copy of the live context) and checks every
 * value against what the setters accept, so that the loaded context keeps
 * the invariants the rest of the library relies on.  Returns 0 if any
 * value is out of range.
 */
static int vpc_decode(const unsigned char *p, vpContext *t)
{
    int nvf, ok = 1;

    t->xlen = get32(p, O_XLEN);
    t->ylen = get32(p, O_YLEN);
    t->zlen = get32(p, O_ZLEN);
    t->raw_bytes_per_voxel = get16(p, O_RAW_BPV);
    t->num_voxel_fields = nvf = get16(p, O_NVF);
    t->num_shade_fields = get16(p, O_NSF);
    t->num_clsfy_params = get32(p, O_NCP);
    ok &= t->xlen >= 0 && t->xlen <= VP_MAX_VOLUME_DIM &&
          t->ylen >= 0 && t->ylen <= VP_MAX_VOLUME_DIM &&
          t->zlen >= 0 && t->zlen <= VP_MAX_VOLUME_DIM;
    ok &= t->raw_bytes_per_voxel >= 0 && nvf >= 0 && nvf < VP_MAX_FIELDS &&
          t->num_shade_fields >= 0 && t->num_shade_fields <= nvf &&
          t->num_clsfy_params >= 0 && t->num_clsfy_params < VP_MAX_FIELDS;
    for (int f = 0; f < VP_MAX_FIELDS; f++) {
        t->field_size[f] = get16(p, O_FIELD_SIZE + 2 * f);
        t->field_offset[f] = get16(p, O_FIELD_OFFSET + 2 * f);
        t->field_max[f] = get32(p, O_FIELD_MAX + 4 * f);
        t->param_field[f] = get32(p, O_PARAM_FIELD + 4 * f);
        t->clsfy_table_size[f] = get32(p, O_CLSFY_TABLE_SIZE + 4 * f);
        t->param_maxrange[f] = get32(p, O_PARAM_MAXRANGE + 4 * f);
        /* a declared field may still be unset (size 0) */
        ok &= (t->field_size[f] == 0 || field_size_ok(
                   (uint32_t)t->field_size[f])) && t->field_offset[f] >= 0;
        ok &= t->param_field[f] >= 0 && t->param_field[f] < VP_MAX_FIELDS;
        ok &= t->clsfy_table_size[f] >= 0 && t->param_maxrange[f] >= 0;
    }
    t->raw_voxels_size = get32(p, O_RAW_SIZE);
    t->xstride = get32(p, O_XSTRIDE);
    t->ystride = get32(p, O_YSTRIDE);
    t->zstride = get32(p, O_ZSTRIDE);
    t->min_opacity = getd(p, O_MIN_OPACITY);
    ok &= t->raw_voxels_size >= 0;
    ok &= (t->min_opacity >= 0.0 && t->min_opacity <= 1.0) ||
          t->min_opacity == -1.0;

    t->color_channels = get32(p, O_COLOR_CHANNELS);
    t->shading_mode = get32(p, O_SHADING_MODE);
    t->shade_color_table_size = get32(p, O_SHADE_COLOR_SIZE);
    t->shade_weight_table_size = get32(p, O_SHADE_WEIGHT_SIZE);
    t->num_materials = get16(p, O_NUM_MATERIALS);
    t->color_field = get16(p, O_COLOR_FIELD);
    t->weight_field = get16(p, O_WEIGHT_FIELD);
    ok &= (t->color_channels == 1 || t->color_channels == 3) &&
          (t->shading_mode == VP_SHADE_CALLBACK ||
           t->shading_mode == VP_SHADE_LOOKUP) &&
          t->shade_color_table_size >= 0 && t->shade_weight_table_size >= 0;
    ok &= t->num_materials >= 1 && t->num_materials < VP_MAX_MATERIAL &&
          t->color_field >= 0 && t->color_field < VP_MAX_FIELDS &&
          t->weight_field >= -1 && t->weight_field < VP_MAX_FIELDS;
    for (int m = 0; m < VP_MAX_MATERIAL; m++)
        for (int s = 0; s < 2; s++)
            for (int q = 0; q < VP_MP_COUNT; q++)
                t->matl_props[m][s][q] = getd(
                    p, O_MATL_PROPS + 8 * ((m * 2 + s) * VP_MP_COUNT + q));
    ok &= finite_all(&t->matl_props[0][0][0],
                     VP_MAX_MATERIAL * 2 * VP_MP_COUNT);
    for (int l = 0; l < VP_MAX_LIGHTS; l++) {
        t->light_enable[l] = get16(p, O_LIGHT_ENABLE + 2 * l) != 0;
        for (int q = 0; q < 4; q++)
            t->light_vector[l][q] = getd(p, O_LIGHT_VECTOR + 8 * (4 * l + q));
        for (int q = 0; q < 3; q++)
            t->light_color[l][q] = getd(p, O_LIGHT_COLOR + 8 * (3 * l + q));
        ok &= finite_all(t->light_vector[l], 4) &&
              finite_all(t->light_color[l], 3);
    }
    t->light_both_sides = get32(p, O_LIGHT_BOTH_SIDES) != 0;
    t->reverse_surface_sides = get32(p, O_REVERSE_SIDES) != 0;

    t->dc_enable = get16(p, O_DC_ENABLE) != 0;
    t->dc_front_factor = getd(p, O_DC_FRONT);
    t->dc_density = getd(p, O_DC_DENSITY);
    t->dc_table_len_hint = get32(p, O_DC_LEN_HINT);
    t->dc_quantization = getd(p, O_DC_QUANT);
    ok &= isfinite(t->dc_front_factor) && t->dc_front_factor > 0.0 &&
          isfinite(t->dc_density) && t->dc_table_len_hint >= 0 &&
          t->dc_quantization > 0.0 && t->dc_quantization < 1.0;

    for (int m = 0; m < 3; m++)
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++)
                t->transforms[m][i][j] =
                    getd(p, O_TRANSFORMS + 8 * (16 * m + 4 * i + j));
    ok &= finite_all(&t->transforms[0][0][0], 3 * 16);
    t->current_matrix = get16(p, O_CURRENT_MATRIX);
    t->concat_left = get32(p, O_CONCAT_LEFT) != 0;
    t->axis_override = get32(p, O_AXIS_OVERRIDE);
    ok &= t->current_matrix >= VP_MODEL && t->current_matrix <= VP_PROJECT;
    ok &= t->axis_override >= VP_NO_AXIS && t->axis_override <= VP_Z_AXIS;

    t->image_width = get32(p, O_IMAGE_WIDTH);
    t->image_height = get32(p, O_IMAGE_HEIGHT);
    t->image_bytes_per_scan = get16(p, O_IMAGE_SCAN);
    t->pixel_type = get32(p, O_PIXEL_TYPE);
    t->max_opacity = getd(p, O_MAX_OPACITY);
    t->int_width_hint = get16(p, O_INT_WIDTH_HINT);
    t->int_height_hint = get16(p, O_INT_HEIGHT_HINT);
    t->clamp_shade_table = get16(p, O_CLAMP_SHADE) != 0;
    /* VolPack's fresh context has pixel type 0 */
    ok &= t->image_width >= 0 && t->image_height >= 0 &&
          (t->pixel_type == 0 ||
           (t->pixel_type >= VP_ALPHA && t->pixel_type <= VP_ABGR));
    ok &= t->max_opacity >= 0.0 && t->max_opacity <= 1.0;
    ok &= hint_ok(t->int_width_hint) && hint_ok(t->int_height_hint);

    for (int a = 0; a < 3; a++)
        t->skip_rle[a] = get32(p, O_SKIP_RLE + 4 * a) != 0;
    t->enable_shadows = get16(p, O_ENABLE_SHADOWS) != 0;
    t->shadow_light_num = get16(p, O_SHADOW_LIGHT);
    t->shadow_width_hint = get16(p, O_SHADOW_WIDTH_HINT);
    t->shadow_height_hint = get16(p, O_SHADOW_HEIGHT_HINT);
    t->shadow_color_table_size = get32(p, O_SHADOW_COLOR_SIZE);
    t->shadow_bias = get32(p, O_SHADOW_BIAS);
    ok &= t->shadow_light_num >= VP_LIGHT0 && t->shadow_light_num <= VP_LIGHT5;
    ok &= hint_ok(t->shadow_width_hint) && hint_ok(t->shadow_height_hint);
    ok &= t->shadow_color_table_size >= 0 && t->shadow_bias >= 0;
    return ok;
}

/* Writes a u32 byte count and the table (count 0 for none). */
static int write_table(vpContext *vpc, int fd, const float *table, int size)
{
    uint32_t n = table != NULL && size > 0 ? (uint32_t)size : 0;
    return vp_write_bytes(vpc, fd, &n, sizeof n) &&
           vp_write_bytes(vpc, fd, table, n);
}

vpResult vpStoreContext(vpContext *vpc, int fd)
{
    const uint32_t hdr[VPC_WORDS] = { VP_VPCFILE_MAGIC, VP_MAJOR_VERSION,
                                      VP_MINOR_VERSION, VP_MAX_FIELDS,
                                      VP_MAX_MATERIAL, VP_MAX_LIGHTS };
    unsigned char prefix[VPC_PREFIX];
    int ok;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vpc_encode(vpc, prefix);
    ok = vp_write_bytes(vpc, fd, hdr, sizeof hdr) &&
         vp_write_bytes(vpc, fd, prefix, sizeof prefix) &&
         write_table(vpc, fd, vpc->shade_color_table,
                     vpc->shade_color_table_size) &&
         write_table(vpc, fd, vpc->shade_weight_table,
                     vpc->shade_weight_table_size);
    for (int p = 0; ok && p < vpc->num_clsfy_params && p < VP_MAX_FIELDS; p++)
        ok = write_table(vpc, fd, vpc->clsfy_table[p],
                         vpc->clsfy_table_size[p]);
    return ok ? VP_OK : vp_error(vpc, VPERROR_IO);
}

/* Reads one table: a count that is 0 or the size the prefix declares. */
static vpResult read_table(vpContext *vpc, int fd, int size, float **out)
{
    uint32_t n;
    unsigned char *buf;
    vpResult r;

    *out = NULL;
    if (!vp_read_bytes(vpc, fd, &n, sizeof n))
        return VPERROR_IO;
    if (n == 0)
        return VP_OK;
    if (n != (uint32_t)size)
        return VPERROR_BAD_FILE;
    if ((r = vp_read_alloc(vpc, fd, n, "context table", &buf)) != VP_OK)
        return r;
    *out = (float *)(void *)buf;
    return VP_OK;
}

vpResult vpLoadContext(vpContext *vpc, int fd)
{
    uint32_t hdr[VPC_WORDS];
    unsigned char prefix[VPC_PREFIX];
    float *tab[2 + VP_MAX_FIELDS] = { NULL };
    vpContext *t;
    vpResult r = VP_OK;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!vp_read_bytes(vpc, fd, hdr, sizeof hdr))
        return vp_error(vpc, VPERROR_IO);
    if (hdr[0] != VP_VPCFILE_MAGIC)
        return vp_error(vpc, VPERROR_BAD_FILE);
    if (hdr[1] != VP_MAJOR_VERSION || hdr[2] != VP_MINOR_VERSION ||
        hdr[3] != VP_MAX_FIELDS || hdr[4] != VP_MAX_MATERIAL ||
        hdr[5] != VP_MAX_LIGHTS)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (!vp_read_bytes(vpc, fd, prefix, sizeof prefix))
        return vp_error(vpc, VPERROR_IO);

    /* Everything goes into a copy of the context first. */
    t = vp_alloc(vpc, sizeof *t, "context copy");
    if (t == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    *t = *vpc;
    if (!vpc_decode(prefix, t))
        r = VPERROR_BAD_FILE;
    if (r == VP_OK)
        r = read_table(vpc, fd, t->shade_color_table_size, &tab[0]);
    if (r == VP_OK)
        r = read_table(vpc, fd, t->shade_weight_table_size, &tab[1]);
    for (int p = 0; r == VP_OK && p < t->num_clsfy_params; p++)
        r = read_table(vpc, fd, t->clsfy_table_size[p], &tab[2 + p]);
    if (r != VP_OK) {
        for (int i = 0; i < 2 + VP_MAX_FIELDS; i++)
            vp_free(vpc, tab[i]);
        vp_free(vpc, t);
        return vp_error(vpc, r);
    }

    /* The application's arrays of the writing process are not ours:
     * every pointer is reset (the shadow table too, unlike VolPack), and
     * the tables just read become the application's. */
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    vp_free(vpc, vpc->dc_table);
    t->cv = NULL;
    t->octree = NULL;
    t->dc_table = NULL;
    t->dc_table_len = 0;
    t->raw_voxels = NULL;
    t->image = NULL;
    t->shadow_color_table = NULL;
    t->shade_color_table = tab[0];
    t->shade_weight_table = tab[1];
    for (int p = 0; p < VP_MAX_FIELDS; p++)
        t->clsfy_table[p] = p < t->num_clsfy_params ? tab[2 + p] : NULL;
    /* Callbacks are not in the file: without one for this channel count
     * the shading falls back to lookup tables. */
    if (t->shading_mode == VP_SHADE_CALLBACK &&
        !(t->color_channels == 1 ? t->gray_shade_func != NULL
                                 : t->rgb_shade_func != NULL))
        t->shading_mode = VP_SHADE_LOOKUP;
    *vpc = *t;
    vp_free(vpc, t);
    vp_invalidate_view(vpc);
    return VP_OK;
}
