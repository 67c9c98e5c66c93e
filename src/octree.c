/*
 * octree.c: the min-max octree of VolPack 1.0:
 * building it from the raw voxels, its .oct file, vpOctreeMask, and the
 * per-render classification that lets vpRenderRawVolume (raw.c) skip
 * regions no voxel of which can be visible.
 *
 * The nodes live in one block laid out exactly like the node data of an
 * .oct file (native byte order): for each classifier parameter p, min then
 * max at node_offset[p] (1 or 2 bytes each), a status byte, padding to 2
 * bytes (base_bytes_per_node), and for nodes above the base level padding
 * to 4 bytes and a 32-bit child offset in bytes from the root (0: no
 * children).  The 8 children of a node are stored together in the order
 * x + 2y + 4z; child blocks are allocated depth-first.  Storing and loading
 * therefore move the block as it is (swapped for the other byte order).
 *
 * The status byte is recomputed whenever the octree is used: EMPTY (no
 * combination of parameter values inside the node's min-max box is
 * visible under the current classifier), FULL (the node has no children,
 * or every combination is visible), PARTFULL (otherwise).  A file always
 * holds 0 there.
 */
#include <limits.h>
#include <string.h>

#include "vp_internal.h"


#define OCT_HEADER_WORDS 14
#define OCT_MAX_LEVELS 16        /* levels must be below this */
#define OCT_UNKNOWN 0
#define OCT_EMPTY 1
#define OCT_PARTFULL 2
#define OCT_FULL 3
/* Largest summed-area table (entries) built for a classification; a
 * classifier over two wide fields would need more, and then the octree is
 * simply not used for rendering. */
#define OCT_MAX_SAT ((size_t)1 << 24)

struct vpOctree {
    int xlen, ylen, zlen;
    int ncp;                            /* classifier parameters */
    int levels, root_node_size, base_node_size;
    int range_bytes, base_bytes, nonbase_bytes;
    int status_offset, child_offset;
    int param_size[VP_MAX_FIELDS];
    int param_max[VP_MAX_FIELDS];
    int node_offset[VP_MAX_FIELDS];
    /* the voxel layout the min/max values describe, to refuse a stale
     * octree rather than render wrong pixels */
    int param_field[VP_MAX_FIELDS];
    int field_offset[VP_MAX_FIELDS];
    const void *raw_voxels;
    size_t bytes;                       /* octree_bytes */
    unsigned char *nodes;
    int classified;                     /* statuses are current */
};

typedef struct vpOctree Oct;

/* ---------------------------------------------------------------------
 * Small helpers.
 * ------------------------------------------------------------------- */

static unsigned get_val(const unsigned char *p, int size)
{
    if (size == 1)
        return p[0];
    {
        uint16_t v;
        memcpy(&v, p, 2);
        return v;
    }
}

static void put_val(unsigned char *p, int size, unsigned v)
{
    if (size == 1) {
        p[0] = (unsigned char)v;
    } else {
        uint16_t w = (uint16_t)v;
        memcpy(p, &w, 2);
    }
}

static uint32_t get_u32(const unsigned char *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

static void put_u32(unsigned char *p, uint32_t v)
{
    memcpy(p, &v, 4);
}

static uint32_t bswap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

static void swap2(unsigned char *p)
{
    unsigned char t = p[0];
    p[0] = p[1];
    p[1] = t;
}

static void swap4(unsigned char *p)
{
    put_u32(p, bswap32(get_u32(p)));
}

static int node_bytes(const Oct *o, int level)
{
    return level == o->levels - 1 ? o->base_bytes : o->nonbase_bytes;
}

static void oct_free(vpContext *vpc, Oct *o)
{
    if (o == NULL)
        return;
    vp_free(vpc, o->nodes);
    vp_free(vpc, o);
}

void vp_destroy_octree(vpContext *vpc)
{
    if (vpc == NULL)
        return;
    oct_free(vpc, vpc->octree);
    vpc->octree = NULL;
}

vpResult vpDestroyMinMaxOctree(vpContext *vpc)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vp_destroy_octree(vpc);
    return VP_OK;
}

vpResult vpMinMaxOctreeThreshold(vpContext *vpc, int param, int range)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* VolPack 1.0 forgets to reject a negative param (bug): we do not.
     * Nor does it check the range; a negative one is refused here, as
     * this library always has (it could only mean "always subdivide"). */
    if (param < 0 || param >= vpc->num_clsfy_params ||
        param >= VP_MAX_FIELDS || range < 0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->param_maxrange[param] = range;
    return VP_OK;
}

/* The node layout VolPack 1.0 uses for these parameter sizes. */
static void set_layout(Oct *o)
{
    int off = 0;

    for (int p = 0; p < o->ncp; p++) {
        o->node_offset[p] = off;
        off += 2 * o->param_size[p];
    }
    o->range_bytes = off;
    o->status_offset = off;
    o->base_bytes = (off + 1 + 1) & ~1;
    o->child_offset = (o->base_bytes + 3) & ~3;
    o->nonbase_bytes = o->child_offset + 4;
}

/* ---------------------------------------------------------------------
 * Building.
 * ------------------------------------------------------------------- */

/* One level of the min/max pyramid: cells of `size` voxels per side, only
 * those that touch the volume (cnt per axis); the rest are min = max = 0.
 * mm[(cell*ncp + p)*2 + 0/1] = min/max of parameter p. */
typedef struct {
    int size;
    int cnt[3];
    uint16_t *mm;
} Level;

typedef struct {
    vpContext *vpc;
    Oct *o;
    Level lv[OCT_MAX_LEVELS];
    int thresh[VP_MAX_FIELDS];
    size_t cursor;              /* next free byte */
    int overflow;
} Build;

static const uint16_t zero_mm[2 * VP_MAX_FIELDS];

static const uint16_t *cell_mm(const Build *b, int l, int x, int y, int z)
{
    const Level *L = &b->lv[l];

    if (x >= L->cnt[0] || y >= L->cnt[1] || z >= L->cnt[2])
        return zero_mm;
    return L->mm + ((((size_t)z * L->cnt[1] + y) * L->cnt[0] + x) *
                    (size_t)b->o->ncp) * 2;
}

/* The base level from the voxels: min/max over the voxels of each cell. */
static void build_base(Build *b)
{
    const vpContext *vpc = b->vpc;
    const Oct *o = b->o;
    Level *L = &b->lv[o->levels - 1];
    const unsigned char *raw = vpc->raw_voxels;
    const int ncp = o->ncp, bs = o->base_node_size;
    const size_t cells = (size_t)L->cnt[0] * L->cnt[1] * L->cnt[2];

    for (size_t c = 0; c < cells; c++)
        for (int p = 0; p < ncp; p++) {
            L->mm[(c * ncp + p) * 2] = UINT16_MAX;
            L->mm[(c * ncp + p) * 2 + 1] = 0;
        }
    for (int z = 0; z < vpc->zlen; z++)
        for (int y = 0; y < vpc->ylen; y++) {
            const unsigned char *row = raw + (ptrdiff_t)z * vpc->zstride +
                                       (ptrdiff_t)y * vpc->ystride;
            size_t crow = ((size_t)(z / bs) * L->cnt[1] + (size_t)(y / bs)) *
                          (size_t)L->cnt[0];
            for (int x0 = 0; x0 < vpc->xlen; x0 += bs) {
                int x1 = x0 + bs < vpc->xlen ? x0 + bs : vpc->xlen;
                uint16_t *mm = L->mm + (crow + (size_t)(x0 / bs)) * ncp * 2;
                for (int p = 0; p < ncp; p++) {
                    const int off = o->field_offset[p], sz = o->param_size[p];
                    unsigned lo = mm[2 * p], hi = mm[2 * p + 1];
                    const unsigned char *v = row + (ptrdiff_t)x0 * vpc->xstride;
                    for (int x = x0; x < x1; x++, v += vpc->xstride) {
                        unsigned val = get_val(v + off, sz);
                        if (val < lo) lo = val;
                        if (val > hi) hi = val;
                    }
                    mm[2 * p] = (uint16_t)lo;
                    mm[2 * p + 1] = (uint16_t)hi;
                }
            }
        }
}

/* Level l from level l+1: each cell covers 8 cells below, those outside
 * the volume counting as min = max = 0. */
static void build_level(Build *b, int l)
{
    Level *L = &b->lv[l];
    const int ncp = b->o->ncp;

    for (int z = 0; z < L->cnt[2]; z++)
        for (int y = 0; y < L->cnt[1]; y++)
            for (int x = 0; x < L->cnt[0]; x++) {
                uint16_t *mm = L->mm + ((((size_t)z * L->cnt[1] + y) *
                                         L->cnt[0] + x) * ncp) * 2;
                for (int p = 0; p < ncp; p++) {
                    mm[2 * p] = UINT16_MAX;
                    mm[2 * p + 1] = 0;
                }
                for (int c = 0; c < 8; c++) {
                    const uint16_t *ch = cell_mm(b, l + 1, 2 * x + (c & 1),
                                                 2 * y + ((c >> 1) & 1),
                                                 2 * z + (c >> 2));
                    for (int p = 0; p < ncp; p++) {
                        if (ch[2 * p] < mm[2 * p]) mm[2 * p] = ch[2 * p];
                        if (ch[2 * p + 1] > mm[2 * p + 1])
                            mm[2 * p + 1] = ch[2 * p + 1];
                    }
                }
            }
}

/* Writes node (l,x,y,z) at off (nodes may be NULL: counting pass), then
 * allocates and expands its children if it is subdivided. */
static void expand(Build *b, unsigned char *nodes, int l, int x, int y,
                   int z, size_t off)
{
    const Oct *o = b->o;
    const uint16_t *mm = cell_mm(b, l, x, y, z);
    int split = 0;
    size_t csz, blk;

    for (int p = 0; p < o->ncp; p++) {
        if (nodes != NULL) {
            put_val(nodes + off + o->node_offset[p], o->param_size[p], mm[2 * p]);
            put_val(nodes + off + o->node_offset[p] + o->param_size[p],
                    o->param_size[p], mm[2 * p + 1]);
        }
        if ((long long)mm[2 * p + 1] - mm[2 * p] > (long long)b->thresh[p])
            split = 1;
    }
    if (l == o->levels - 1)
        return;
    if (!split || b->overflow)
        return;                 /* child offset stays 0 */
    csz = (size_t)node_bytes(o, l + 1);
    blk = b->cursor;
    if (blk > UINT32_MAX || b->cursor > UINT32_MAX - 8 * csz) {
        b->overflow = 1;        /* offsets are 32-bit in the format */
        return;
    }
    b->cursor += 8 * csz;
    if (nodes != NULL)
        put_u32(nodes + off + o->child_offset, (uint32_t)blk);
    for (int c = 0; c < 8; c++)
        expand(b, nodes, l + 1, 2 * x + (c & 1), 2 * y + ((c >> 1) & 1),
               2 * z + (c >> 2), blk + (size_t)c * csz);
}

vpResult vpCreateMinMaxOctree(vpContext *vpc, int root_node_size,
                              int base_node_size)
{
    vpResult r;
    Build b;
    Oct *o;
    int maxdim, levels, size, last = -1;

    (void)root_node_size;       /* ignored, as in VolPack 1.0 */
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK)
        return r;
    if (vpc->num_clsfy_params < 1 ||
        vpc->num_clsfy_params > vpc->num_voxel_fields)
        return vp_error(vpc, VPERROR_BAD_VOXEL);
    for (int p = 0; p < vpc->num_clsfy_params; p++) {
        int f = vpc->param_field[p];
        if (f < 0 || f >= vpc->num_voxel_fields || f <= last ||
            (vpc->field_size[f] != 1 && vpc->field_size[f] != 2))
            return vp_error(vpc, VPERROR_BAD_CLASSIFIER);
        last = f;
    }
    if (base_node_size < 1 || base_node_size > 512 ||
        (base_node_size & (base_node_size - 1)) != 0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    maxdim = vpc->xlen;
    if (vpc->ylen > maxdim) maxdim = vpc->ylen;
    if (vpc->zlen > maxdim) maxdim = vpc->zlen;
    levels = 1;
    size = base_node_size;
    while (size < maxdim) {
        size *= 2;
        levels++;
        if (levels >= OCT_MAX_LEVELS)
            return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    }

    o = vp_calloc(vpc, sizeof *o, "min-max octree");
    if (o == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    o->xlen = vpc->xlen;
    o->ylen = vpc->ylen;
    o->zlen = vpc->zlen;
    o->ncp = vpc->num_clsfy_params;
    o->levels = levels;
    o->root_node_size = size;
    o->base_node_size = base_node_size;
    for (int p = 0; p < o->ncp; p++) {
        int f = vpc->param_field[p];
        o->param_field[p] = f;
        o->field_offset[p] = vpc->field_offset[f];
        o->param_size[p] = vpc->field_size[f];
        o->param_max[p] = vpc->field_max[f];
    }
    o->raw_voxels = vpc->raw_voxels;
    set_layout(o);

    memset(&b, 0, sizeof b);
    b.vpc = vpc;
    b.o = o;
    for (int p = 0; p < o->ncp; p++)
        b.thresh[p] = vpc->param_maxrange[p];
    r = VP_OK;
    for (int l = 0; l < levels && r == VP_OK; l++) {
        Level *L = &b.lv[l];
        size_t cells;
        L->size = base_node_size << (levels - 1 - l);
        L->cnt[0] = (vpc->xlen + L->size - 1) / L->size;
        L->cnt[1] = (vpc->ylen + L->size - 1) / L->size;
        L->cnt[2] = (vpc->zlen + L->size - 1) / L->size;
        /* at most 1024^3 cells of at most 5 parameters: no overflow */
        cells = (size_t)L->cnt[0] * L->cnt[1] * L->cnt[2];
        if (cells > SIZE_MAX / (sizeof(uint16_t) * 2 * (size_t)o->ncp))
            r = VPERROR_NO_MEMORY;
        else if ((L->mm = vp_alloc(vpc, cells * 2 * (size_t)o->ncp *
                                        sizeof(uint16_t),
                                   "octree pyramid")) == NULL)
            r = VPERROR_NO_MEMORY;
    }
    if (r == VP_OK) {
        build_base(&b);
        for (int l = levels - 2; l >= 0; l--)
            build_level(&b, l);
        /* counting pass, then the real one into a block of that size */
        b.cursor = (size_t)node_bytes(o, 0);
        expand(&b, NULL, 0, 0, 0, 0, 0);
        if (b.overflow) {
            r = VPERROR_LIMIT_EXCEEDED;
        } else {
            o->bytes = b.cursor;
            o->nodes = vp_calloc(vpc, o->bytes, "octree nodes");
            if (o->nodes == NULL) {
                r = VPERROR_NO_MEMORY;
            } else {
                b.cursor = (size_t)node_bytes(o, 0);
                expand(&b, o->nodes, 0, 0, 0, 0, 0);
            }
        }
    }
    for (int l = 0; l < levels; l++)
        vp_free(vpc, b.lv[l].mm);
    if (r != VP_OK) {
        oct_free(vpc, o);
        return vp_error(vpc, r);
    }
    vp_destroy_octree(vpc);
    vpc->octree = o;
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Classifying the nodes for the current classifier.
 * ------------------------------------------------------------------- */

/* The octree still describes the context's raw voxels and classifier
 * fields.  Setting the volume size, voxel layout or raw voxels destroys
 * the octree, as in VolPack; this also catches vpSetClassifierTable
 * moving a parameter to another field. */
static int oct_matches_fields(const vpContext *vpc, const Oct *o)
{
    if (o->xlen != vpc->xlen || o->ylen != vpc->ylen || o->zlen != vpc->zlen ||
        o->ncp != vpc->num_clsfy_params)
        return 0;
    for (int p = 0; p < o->ncp; p++) {
        int f = vpc->param_field[p];
        if (f != o->param_field[p] || f < 0 || f >= vpc->num_voxel_fields ||
            vpc->field_size[f] != o->param_size[p] ||
            vpc->field_offset[f] != o->field_offset[p] ||
            vpc->field_max[f] != o->param_max[p])
            return 0;
    }
    return 1;
}

static int oct_matches(const vpContext *vpc, const Oct *o)
{
    return oct_matches_fields(vpc, o) && o->raw_voxels == vpc->raw_voxels;
}

typedef struct {
    const Oct *o;
    const uint32_t *sat;        /* (n0+1) x (n1+1), row-major in p0 */
    int n0, n1;                 /* parameter value counts */
} Classifier;

/* Visible parameter combinations in [a0,a1] x [b0,b1] (inclusive). */
static uint32_t sat_count(const Classifier *c, int a0, int a1, int b0, int b1)
{
    const size_t w = (size_t)c->n1 + 1;
    const uint32_t *s = c->sat;
    return s[(size_t)(a1 + 1) * w + (size_t)(b1 + 1)] -
           s[(size_t)a0 * w + (size_t)(b1 + 1)] -
           s[(size_t)(a1 + 1) * w + (size_t)b0] + s[(size_t)a0 * w + (size_t)b0];
}

static void node_box(const Oct *o, const unsigned char *node, int p,
                     int *lo, int *hi)
{
    unsigned a = get_val(node + o->node_offset[p], o->param_size[p]);
    unsigned z = get_val(node + o->node_offset[p] + o->param_size[p],
                         o->param_size[p]);
    unsigned m = (unsigned)o->param_max[p];
    /* classification clamps values above the field's maximum */
    if (a > m) a = m;
    if (z > m) z = m;
    *lo = (int)a;
    *hi = (int)z;
}

/* Sets the status of the node at off and, if it is PARTFULL, of its
 * children. */
static void classify_node(const Classifier *c, unsigned char *nodes,
                          size_t off, int level)
{
    const Oct *o = c->o;
    unsigned char *node = nodes + off;
    int a0, a1, b0 = 0, b1 = 0, st;
    uint32_t cnt, area;
    uint32_t child = 0;

    node_box(o, node, 0, &a0, &a1);
    if (o->ncp == 2)
        node_box(o, node, 1, &b0, &b1);
    if (level < o->levels - 1)
        child = get_u32(node + o->child_offset);
    if (a0 > a1 || b0 > b1) {
        st = OCT_FULL;          /* a loaded file may say min > max */
    } else {
        cnt = sat_count(c, a0, a1, b0, b1);
        area = (uint32_t)(a1 - a0 + 1) * (uint32_t)(b1 - b0 + 1);
        st = cnt == 0 ? OCT_EMPTY
             : (child == 0 || cnt == area) ? OCT_FULL : OCT_PARTFULL;
    }
    node[o->status_offset] = (unsigned char)st;
    if (st == OCT_PARTFULL) {
        size_t csz = (size_t)node_bytes(o, level + 1);
        for (int k = 0; k < 8; k++)
            classify_node(c, nodes, child + (size_t)k * csz, level + 1);
    }
}

/* Classifies every node that a traversal can reach under the context's
 * classifier (the caller has checked it: 1 or 2 parameters, valid
 * tables).  VPERROR_LIMIT_EXCEEDED if the parameter space is too large
 * for the table, VPERROR_NO_MEMORY; nothing is recorded. */
static vpResult oct_classify(vpContext *vpc, Oct *o)
{
    Classifier c;
    const float *t0 = vpc->clsfy_table[0];
    const float *t1 = o->ncp == 2 ? vpc->clsfy_table[1] : NULL;
    const float threshold = (float)vpc->min_opacity;
    uint32_t *sat;
    size_t w, entries;
    long long t_start = vp_now_us();

    c.o = o;
    c.n0 = o->param_max[0] + 1;
    c.n1 = o->ncp == 2 ? o->param_max[1] + 1 : 1;
    if (c.n0 <= 0 || c.n1 <= 0)
        return VPERROR_BAD_CLASSIFIER;
    w = (size_t)c.n1 + 1;
    entries = ((size_t)c.n0 + 1) * w;
    if ((size_t)c.n0 * (size_t)c.n1 > OCT_MAX_SAT)
        return VPERROR_LIMIT_EXCEEDED;
    sat = vp_alloc(vpc, entries * sizeof(uint32_t), "octree classifier");
    if (sat == NULL)
        return VPERROR_NO_MEMORY;
    memset(sat, 0, w * sizeof(uint32_t));
    for (int a = 0; a < c.n0; a++) {
        uint32_t *row = sat + (size_t)(a + 1) * w;
        const uint32_t *prev = row - w;
        uint32_t run = 0;
        row[0] = 0;
        for (int b2 = 0; b2 < c.n1; b2++) {
            /* the same float product and comparison as classification,
             * so EMPTY means exactly "no voxel would be kept" */
            float opacity = 1.0f;
            opacity *= t0[a];
            if (t1 != NULL)
                opacity *= t1[b2];
            run += opacity > threshold;
            row[b2 + 1] = prev[b2 + 1] + run;
        }
    }
    c.sat = sat;
    classify_node(&c, o->nodes, 0, 0);
    vp_free(vpc, sat);
    o->classified = 1;
    vpc->timer_us[VPTIMER_CLSFY_OCTREE] += vp_now_us() - t_start;
    return VP_OK;
}

/* For raw.c: classifies the octree for this render.  Returns 1 if the
 * octree is to be used (its statuses are current), 0 if there is none or
 * it cannot be used (then every voxel is classified; the image is the
 * same), -1 when out of memory (recorded). */
int vp_octree_prepare(vpContext *vpc)
{
    Oct *o = vpc->octree;
    vpResult r;

    if (o == NULL || o->ncp < 1 || o->ncp > 2 || !oct_matches(vpc, o))
        return 0;
    r = oct_classify(vpc, o);
    if (r == VPERROR_NO_MEMORY) {
        vp_error(vpc, r);
        return -1;
    }
    return r == VP_OK;
}

/* Scanlines with the same j / block and k / block meet the same nodes. */
int vp_octree_block(const vpContext *vpc)
{
    return vpc->octree->base_node_size;
}

/* Ints vp_octree_spans may write. */
int vp_octree_span_cap(const vpContext *vpc)
{
    const Oct *o = vpc->octree;
    return 2 * (o->root_node_size / o->base_node_size + 1);
}

typedef struct {
    const Oct *o;
    int wi, wj, wk;             /* world axes of i, j, k */
    int j, k, ilen;
    int *spans, n;              /* (start, end) pairs */
} Spans;

static void spans_emit(Spans *s, int a, int e)
{
    if (a >= s->ilen)
        return;
    if (e > s->ilen)
        e = s->ilen;
    if (s->n > 0 && s->spans[2 * s->n - 1] == a)
        s->spans[2 * s->n - 1] = e;
    else {
        s->spans[2 * s->n] = a;
        s->spans[2 * s->n + 1] = e;
        s->n++;
    }
}

static void spans_rec(Spans *s, size_t off, int level, int ci, int cj,
                      int ck, int size)
{
    const Oct *o = s->o;
    const unsigned char *node = o->nodes + off;
    int st = node[o->status_offset];
    int half, bj, bk;
    size_t child, csz;

    if (ci >= s->ilen || st == OCT_EMPTY)
        return;
    if (st != OCT_PARTFULL || level == o->levels - 1) {
        spans_emit(s, ci, ci + size);
        return;
    }
    child = get_u32(node + o->child_offset);
    csz = (size_t)node_bytes(o, level + 1);
    half = size / 2;
    bj = s->j - cj >= half;
    bk = s->k - ck >= half;
    for (int bi = 0; bi < 2; bi++) {
        int idx = (bi << s->wi) | (bj << s->wj) | (bk << s->wk);
        spans_rec(s, child + (size_t)idx * csz, level + 1, ci + bi * half,
                  cj + bj * half, ck + bk * half, half);
    }
}

/* The runs of scanline (j,k) of the given axis' i,j,k order that may hold
 * visible voxels, as increasing, disjoint (start, end) pairs within
 * [0, ilen); returns the number of pairs.  Needs vp_octree_prepare. */
int vp_octree_spans(const vpContext *vpc, int axis, int j, int k, int ilen,
                    int *spans)
{
    Spans s;

    s.o = vpc->octree;
    s.wi = vp_axis_perm[axis][0];
    s.wj = vp_axis_perm[axis][1];
    s.wk = vp_axis_perm[axis][2];
    s.j = j;
    s.k = k;
    s.ilen = ilen;
    s.spans = spans;
    s.n = 0;
    spans_rec(&s, 0, 0, 0, 0, 0, s.o->root_node_size);
    return s.n;
}

/* vpGeti(VP_MMOCTREE_SIZE): VolPack 1.0 reports sizeof(MinMaxOctree),
 * 72 on x86-64, plus the node bytes; programs that print it see the same
 * number. */
int vp_octree_size(const vpContext *vpc)
{
    if (vpc == NULL || vpc->octree == NULL)
        return 0;
    if (vpc->octree->bytes > (size_t)INT_MAX - 72)
        return INT_MAX;
    return 72 + (int)vpc->octree->bytes;
}

/* ---------------------------------------------------------------------
 * vpOctreeMask.
 * ------------------------------------------------------------------- */

typedef struct {
    const Oct *o;
    unsigned char *mask;
    int xlen, ylen, zlen;
    int max_level;
} Mask;

static void mask_fill(const Mask *m, int x0, int y0, int z0, int size,
                      unsigned char value)
{
    int x1 = x0 + size < m->xlen ? x0 + size : m->xlen;
    int y1 = y0 + size < m->ylen ? y0 + size : m->ylen;
    int z1 = z0 + size < m->zlen ? z0 + size : m->zlen;

    if (x0 >= x1)
        return;
    for (int z = z0; z < z1; z++)
        for (int y = y0; y < y1; y++)
            memset(m->mask + ((size_t)z * m->ylen + y) * m->xlen + x0, value,
                   (size_t)(x1 - x0));
}

static void mask_rec(const Mask *m, size_t off, int level, int x, int y,
                     int z, int size)
{
    const Oct *o = m->o;
    const unsigned char *node = o->nodes + off;
    int st = node[o->status_offset];

    if (x >= m->xlen || y >= m->ylen || z >= m->zlen)
        return;
    if (st == OCT_EMPTY) {
        mask_fill(m, x, y, z, size, 0);
    } else if (st != OCT_PARTFULL || level == o->levels - 1) {
        mask_fill(m, x, y, z, size, 255);
    } else if (level >= m->max_level) {
        mask_fill(m, x, y, z, size, 128);
    } else {
        size_t child = get_u32(node + o->child_offset);
        size_t csz = (size_t)node_bytes(o, level + 1);
        int h = size / 2;
        for (int c = 0; c < 8; c++)
            mask_rec(m, child + (size_t)c * csz, level + 1,
                     x + (c & 1) * h, y + ((c >> 1) & 1) * h,
                     z + (c >> 2) * h, h);
    }
}

/*
 * Fills array (x fastest, then y, then z) with 0 where the octree proves
 * every voxel transparent under the current classifier, 255 where a voxel
 * may be visible, and 128 where a node at max_level (the root is level 0)
 * has both and was not descended.  VolPack 1.0 inverts its classifier
 * check and does nothing with a valid classifier (bug); this follows the
 * documentation.
 */
vpResult vpOctreeMask(vpContext *vpc, unsigned char *array, int array_size,
                      int max_level)
{
    Oct *o;
    Mask m;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    o = vpc->octree;
    if (o == NULL || array == NULL || array_size < 0 ||
        (uint64_t)array_size !=
            (uint64_t)vpc->xlen * (uint64_t)vpc->ylen * (uint64_t)vpc->zlen)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    if ((r = vp_check_classifier(vpc)) != VP_OK)
        return r;
    if (vpc->num_clsfy_params > 2)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    /* an octree of other fields than the classifier's says nothing */
    if (!oct_matches_fields(vpc, o))
        return vp_error(vpc, VPERROR_BAD_CLASSIFIER);
    if ((r = oct_classify(vpc, o)) != VP_OK)
        return vp_error(vpc, r);
    m.o = o;
    m.mask = array;
    m.xlen = vpc->xlen;
    m.ylen = vpc->ylen;
    m.zlen = vpc->zlen;
    m.max_level = max_level;
    mask_rec(&m, 0, 0, 0, 0, 0, o->root_node_size);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * .oct files, as VolPack 1.0 writes them.  Header: 14 words, then param_size[ncp],
 * param_max[ncp], node_offset[ncp], then octree_bytes of nodes; all in the
 * writer's byte order.
 * ------------------------------------------------------------------- */

/* Zeroes the status byte of every node (files hold no status). */
static void clear_status(const Oct *o, unsigned char *nodes, size_t off,
                         int level)
{
    nodes[off + o->status_offset] = 0;
    if (level < o->levels - 1) {
        size_t child = get_u32(nodes + off + o->child_offset);
        size_t csz = (size_t)node_bytes(o, level + 1);
        if (child != 0)
            for (int c = 0; c < 8; c++)
                clear_status(o, nodes, child + (size_t)c * csz, level + 1);
    }
}

vpResult vpStoreMinMaxOctree(vpContext *vpc, int fd)
{
    const Oct *o;
    uint32_t h[OCT_HEADER_WORDS + 3 * VP_MAX_FIELDS];
    unsigned char *copy;
    int n = 0, ok;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    o = vpc->octree;
    if (o == NULL)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    h[n++] = VP_OCTFILE_MAGIC;
    h[n++] = (uint32_t)o->xlen;
    h[n++] = (uint32_t)o->ylen;
    h[n++] = (uint32_t)o->zlen;
    h[n++] = (uint32_t)o->ncp;
    h[n++] = (uint32_t)o->levels;
    h[n++] = (uint32_t)o->root_node_size;
    h[n++] = (uint32_t)o->base_node_size;
    h[n++] = (uint32_t)o->range_bytes;
    h[n++] = (uint32_t)o->base_bytes;
    h[n++] = (uint32_t)o->nonbase_bytes;
    h[n++] = (uint32_t)o->status_offset;
    h[n++] = (uint32_t)o->child_offset;
    h[n++] = (uint32_t)o->bytes;
    for (int p = 0; p < o->ncp; p++)
        h[n++] = (uint32_t)o->param_size[p];
    for (int p = 0; p < o->ncp; p++)
        h[n++] = (uint32_t)o->param_max[p];
    for (int p = 0; p < o->ncp; p++)
        h[n++] = (uint32_t)o->node_offset[p];
    if (!o->classified) {
        /* never classified: the statuses are still the file's zeros */
        ok = vp_write_bytes(vpc, fd, h, sizeof(uint32_t) * (size_t)n) &&
             vp_write_bytes(vpc, fd, o->nodes, o->bytes);
        return ok ? VP_OK : vp_error(vpc, VPERROR_IO);
    }
    copy = vp_alloc(vpc, o->bytes, "octree file copy");
    if (copy == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    memcpy(copy, o->nodes, o->bytes);
    clear_status(o, copy, 0, 0);
    ok = vp_write_bytes(vpc, fd, h, sizeof(uint32_t) * (size_t)n) &&
         vp_write_bytes(vpc, fd, copy, o->bytes);
    vp_free(vpc, copy);
    return ok ? VP_OK : vp_error(vpc, VPERROR_IO);
}


/* Byte ranges [a, a+an) and [b, b+bn) overlap. */
static int overlap(int a, int an, int b, int bn)
{
    return a < b + bn && b < a + an;
}

/* The node layout of a file header is self-consistent: every field lies
 * inside its node and no two overlap.  (Any such layout is usable; VolPack
 * writes the one set_layout makes.) */
static int layout_ok(const Oct *o)
{
    if (o->range_bytes < 0 || o->base_bytes < 1 || o->base_bytes > 256 ||
        o->nonbase_bytes < o->base_bytes || o->nonbase_bytes > 256 ||
        o->status_offset < 0 || o->status_offset >= o->base_bytes)
        return 0;
    for (int p = 0; p < o->ncp; p++) {
        int a = o->node_offset[p], an = 2 * o->param_size[p];
        if (a < 0 || a > o->base_bytes - an ||
            overlap(a, an, o->status_offset, 1))
            return 0;
        for (int q = 0; q < p; q++)
            if (overlap(a, an, o->node_offset[q], 2 * o->param_size[q]))
                return 0;
    }
    if (o->levels > 1) {
        if (o->child_offset < o->base_bytes ||
            o->child_offset > o->nonbase_bytes - 4)
            return 0;
    }
    return 1;
}

typedef struct {
    const Oct *o;
    unsigned char *nodes;
    int swap;
    size_t cursor;              /* end of the last child block seen */
} Walk;

/* Checks (and byte-swaps, if needed) the subtree at off: values in order,
 * child blocks inside the data, each after everything before it in
 * depth-first order (so no block is reached twice and there is no
 * cycle). */
static int walk_node(Walk *w, size_t off, int level)
{
    const Oct *o = w->o;
    unsigned char *node = w->nodes + off;
    size_t child, csz;

    for (int p = 0; p < o->ncp; p++) {
        unsigned char *mn = node + o->node_offset[p];
        unsigned char *mx = mn + o->param_size[p];
        if (w->swap && o->param_size[p] == 2) {
            swap2(mn);
            swap2(mx);
        }
        if (get_val(mn, o->param_size[p]) > get_val(mx, o->param_size[p]))
            return 0;
    }
    if (level == o->levels - 1)
        return 1;
    if (w->swap)
        swap4(node + o->child_offset);
    child = get_u32(node + o->child_offset);
    if (child == 0)
        return 1;
    csz = (size_t)node_bytes(o, level + 1);
    if (child < w->cursor || child > o->bytes ||
        o->bytes - child < 8 * csz)
        return 0;
    w->cursor = child + 8 * csz;
    for (int c = 0; c < 8; c++)
        if (!walk_node(w, child + (size_t)c * csz, level + 1))
            return 0;
    return 1;
}

vpResult vpLoadMinMaxOctree(vpContext *vpc, int fd)
{
    uint32_t h[OCT_HEADER_WORDS + 3 * VP_MAX_FIELDS];
    int swap = 0, ncp, maxdim;
    Oct *o;
    Walk w;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!vp_read_bytes(vpc, fd, h, sizeof(uint32_t) * OCT_HEADER_WORDS))
        return vp_error(vpc, VPERROR_IO);
    if (h[0] != VP_OCTFILE_MAGIC) {
        if (bswap32(h[0]) != VP_OCTFILE_MAGIC)
            return vp_error(vpc, VPERROR_BAD_FILE);
        swap = 1;
        for (int i = 0; i < OCT_HEADER_WORDS; i++)
            h[i] = bswap32(h[i]);
    }
    if ((r = vp_check_raw_volume(vpc)) != VP_OK)
        return r;
    if (h[1] != (uint32_t)vpc->xlen || h[2] != (uint32_t)vpc->ylen ||
        h[3] != (uint32_t)vpc->zlen ||
        h[4] != (uint32_t)vpc->num_clsfy_params)
        return vp_error(vpc, VPERROR_BAD_VOLUME);
    ncp = (int)h[4];
    if (ncp < 1 || ncp > vpc->num_voxel_fields || ncp >= VP_MAX_FIELDS)
        return vp_error(vpc, VPERROR_BAD_VOXEL);
    if (!vp_read_bytes(vpc, fd, h + OCT_HEADER_WORDS,
                    sizeof(uint32_t) * 3 * (size_t)ncp))
        return vp_error(vpc, VPERROR_IO);
    if (swap)
        for (int i = 0; i < 3 * ncp; i++)
            h[OCT_HEADER_WORDS + i] = bswap32(h[OCT_HEADER_WORDS + i]);
    for (int p = 0; p < ncp; p++) {
        int f = vpc->param_field[p];
        if (f < 0 || f >= vpc->num_voxel_fields ||
            h[OCT_HEADER_WORDS + p] != (uint32_t)vpc->field_size[f] ||
            h[OCT_HEADER_WORDS + ncp + p] != (uint32_t)vpc->field_max[f])
            return vp_error(vpc, VPERROR_BAD_VOXEL);
    }

    /* The header's own consistency. */
    maxdim = vpc->xlen;
    if (vpc->ylen > maxdim) maxdim = vpc->ylen;
    if (vpc->zlen > maxdim) maxdim = vpc->zlen;
    if (h[5] < 1 || h[5] >= OCT_MAX_LEVELS || h[7] < 1 || h[7] > 512 ||
        (h[7] & (h[7] - 1)) != 0 || h[6] != (h[7] << (h[5] - 1)) ||
        h[6] < (uint32_t)maxdim || h[13] == 0)
        return vp_error(vpc, VPERROR_BAD_FILE);
    for (int i = 8; i <= 12; i++)
        if (h[i] > 256)
            return vp_error(vpc, VPERROR_BAD_FILE);
    for (int p = 0; p < ncp; p++) {
        uint32_t sz = h[OCT_HEADER_WORDS + p];
        if ((sz != 1 && sz != 2) || h[OCT_HEADER_WORDS + 2 * ncp + p] > 256)
            return vp_error(vpc, VPERROR_BAD_FILE);
    }

    o = vp_calloc(vpc, sizeof *o, "min-max octree");
    if (o == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    o->xlen = vpc->xlen;
    o->ylen = vpc->ylen;
    o->zlen = vpc->zlen;
    o->ncp = ncp;
    o->levels = (int)h[5];
    o->root_node_size = (int)h[6];
    o->base_node_size = (int)h[7];
    o->range_bytes = (int)h[8];
    o->base_bytes = (int)h[9];
    o->nonbase_bytes = (int)h[10];
    o->status_offset = (int)h[11];
    o->child_offset = (int)h[12];
    o->bytes = h[13];
    for (int p = 0; p < ncp; p++) {
        int f = vpc->param_field[p];
        o->param_size[p] = (int)h[OCT_HEADER_WORDS + p];
        o->param_max[p] = (int)h[OCT_HEADER_WORDS + ncp + p];
        o->node_offset[p] = (int)h[OCT_HEADER_WORDS + 2 * ncp + p];
        o->param_field[p] = f;
        o->field_offset[p] = vpc->field_offset[f];
    }
    o->raw_voxels = vpc->raw_voxels;
    if (!layout_ok(o) || o->bytes < (size_t)node_bytes(o, 0)) {
        oct_free(vpc, o);
        return vp_error(vpc, VPERROR_BAD_FILE);
    }
    if ((r = vp_read_alloc(vpc, fd, o->bytes, "octree nodes", &o->nodes)) != VP_OK) {
        oct_free(vpc, o);
        return vp_error(vpc, r);
    }
    w.o = o;
    w.nodes = o->nodes;
    w.swap = swap;
    w.cursor = (size_t)node_bytes(o, 0);
    if (!walk_node(&w, 0, 0)) {
        oct_free(vpc, o);
        return vp_error(vpc, VPERROR_BAD_FILE);
    }
    vp_destroy_octree(vpc);
    vpc->octree = o;
    return VP_OK;
}
