/*
 * vp_internal.h: the one private header of volpack-stereo.
 *
 * The context holds all state (no globals), so contexts are independent and
 * may be used from different threads at once.  Names starting with vp_ are
 * internal: the version script keeps them out of libvolpack.so.
 */
#ifndef VP_INTERNAL_H
#define VP_INTERNAL_H

#include <pthread.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include "volpack.h"

#define VP_SHADE_CALLBACK 20   /* shading_mode values, as VolPack 1.0 */
#define VP_SHADE_LOOKUP   21

/* Property slots of matl_props[m][side][p]; colours are stored x255. */
enum { VP_MP_AMB_R, VP_MP_DIFF_R, VP_MP_SPEC_R, VP_MP_AMB_G, VP_MP_DIFF_G,
       VP_MP_SPEC_G, VP_MP_AMB_B, VP_MP_DIFF_B, VP_MP_SPEC_B, VP_MP_SHINY,
       VP_MP_COUNT };
#define VP_SIDE_EXTERIOR 0
#define VP_SIDE_INTERIOR 1

typedef void (*vpGrayShadeFunc)(void *voxel, float *i, void *client);
typedef void (*vpRGBShadeFunc)(void *voxel, float *r, float *g, float *b,
                               void *client);
typedef int (*vpIOFunc)(int fd, void *buf, unsigned nbytes);
typedef void *(*vpMmapFunc)(int fd, unsigned offset, void *client);
typedef void (*vpLogAllocFunc)(void *ptr, int size, char *use, int line,
                               char *file, void *client);
typedef void (*vpLogFreeFunc)(void *ptr, void *client);
typedef void (*vpStatusFunc)(double fraction, void *client);

/*
 * One run-length copy of the classified volume, in the permuted (i,j,k)
 * order of its principal axis (X copy: i=y j=z k=x; Y: i=z j=x k=y;
 * Z: i=x j=y k=z).  Runs are bytes in (transparent, non-transparent) pairs
 * per scanline, longer runs split as 255,0,rest; each scanline has an even
 * number of run bytes summing to ilen.  Voxel records are rle_bpv bytes:
 * the first rle_bpv-1 raw bytes, then the opacity byte.
 *
 * scan_run[s] and scan_data[s] give the byte offset into runs and the voxel
 * index into data of scanline s = k*jlen + j (klen*jlen + 1 entries, the
 * last one being the totals), so any scanline is reached in O(1).
 */
typedef struct {
    int ilen, jlen, klen;
    size_t num_runs;            /* bytes in runs */
    size_t num_voxels;          /* records in data */
    unsigned char *runs;
    unsigned char *data;        /* num_voxels * rle_bpv bytes */
    size_t *scan_run;
    size_t *scan_data;
    int mapped;                 /* runs/data point into a mapped file */
    /* The runs as bits, for the shear-warp kernels (vp_rle_masks): bit x
     * of the mask_words words at mask + s * mask_words is set when voxel
     * x of scanline s is non-transparent, and mask_base at the same index
     * counts the records before each word.  One all-zero scanline follows
     * the last. */
    uint64_t *mask;
    uint32_t *mask_base;
    size_t mask_words;
    /* per slice k, at 4 * k: the first and last i, then the first and
     * last j, of its non-transparent voxels (first > last: none) */
    int *slice_box;
} vpRLE;

/* The classified volume: up to three copies; copies are built lazily. */
typedef struct {
    int xlen, ylen, zlen;
    int rle_bpv;
    double min_opacity;          /* the threshold it was classified with */
    vpRLE *axis[3];              /* indexed by VP_X_AXIS..VP_Z_AXIS */
    /* 1: copy made by classification that nothing has used yet; freed
     * once another copy has been made from it (rle.c) */
    unsigned char unused[3];
    /* incremental construction through vpClassifyScanline */
    int next_scanline;           /* 0..ylen*zlen */
    size_t runs_cap, data_cap;
} vpClassified;

/*
 * The factored view for one eye: everything the compositing and warp
 * stages need, derived from the matrices, the volume size and the image.
 */
typedef struct {
    int axis;                   /* principal axis, VP_X_AXIS.. */
    int icount, jcount, kcount; /* permuted volume size */
    double shear_i, shear_j;
    double trans_i, trans_j;
    int k_ascending;            /* 1: k = 0..kcount-1 is front to back */
    int int_width, int_height;  /* intermediate image size */
    double depth_000, depth_di, depth_dj, depth_dk; /* depth(i,j,k) coeffs */
    double warp[3][3];          /* intermediate (u,v,1) -> image (x,y,1) */
    double pvm[4][4];           /* permuted view matrix */
    float opac_correct[256];    /* 1-(1-q/255)^L */
} vpView;

/* An intermediate image: premultiplied colour (0..255) and opacity, with
 * run links marking opaque pixels for early ray termination. */
typedef struct {
    int width, height, channels;
    size_t cap;                 /* pixels allocated */
    float *pix;                 /* width*height*(channels+1) floats */
    uint32_t *lnk;              /* 0: not opaque; n: n opaque from here */
} vpIntImage;

struct _vp_context {
    /* volume layout */
    int xlen, ylen, zlen;
    int raw_bytes_per_voxel;
    int num_voxel_fields, num_shade_fields, num_clsfy_params;
    int field_size[VP_MAX_FIELDS], field_offset[VP_MAX_FIELDS],
        field_max[VP_MAX_FIELDS];
    void *raw_voxels;
    int raw_voxels_size;
    int xstride, ystride, zstride;

    /* classification */
    double min_opacity;
    int param_field[VP_MAX_FIELDS];
    float *clsfy_table[VP_MAX_FIELDS];
    int clsfy_table_size[VP_MAX_FIELDS];
    int param_maxrange[VP_MAX_FIELDS];   /* octree thresholds */
    int skip_rle[3];                     /* vpEnable(VP_VIEW_?_AXIS, 0) */
    vpClassified *cv;
    struct vpOctree *octree;             /* min-max octree (octree.c) */

    /* shading */
    int color_channels;
    int shading_mode;
    vpGrayShadeFunc gray_shade_func;
    vpRGBShadeFunc rgb_shade_func;
    float *shade_color_table;
    int shade_color_table_size;
    float *shade_weight_table;
    int shade_weight_table_size;
    int num_materials, color_field, weight_field;
    double matl_props[VP_MAX_MATERIAL][2][VP_MP_COUNT];
    int light_enable[VP_MAX_LIGHTS];
    vpVector4 light_vector[VP_MAX_LIGHTS];
    vpVector3 light_color[VP_MAX_LIGHTS];
    int light_both_sides, reverse_surface_sides, clamp_shade_table;

    /* depth cueing */
    int dc_enable;
    double dc_front_factor, dc_density, dc_quantization;
    int dc_table_len_hint;
    float *dc_table;            /* built on demand by the renderer */
    int dc_table_len;

    /* matrices */
    vpMatrix4 transforms[3];    /* VP_MODEL, VP_VIEW, VP_PROJECT */
    int current_matrix, concat_left, axis_override;

    /* image */
    unsigned char *image;
    int image_width, image_height, image_bytes_per_scan, pixel_type;
    double max_opacity;
    int int_width_hint, int_height_hint;

    /* shadows (shadow.c) */
    int enable_shadows, shadow_light_num, shadow_width_hint,
        shadow_height_hint, shadow_bias;
    float *shadow_color_table;
    int shadow_color_table_size;
    /* the shadow buffer of the last shadowed render (shadow.c) */
    float *shadow_buf;
    size_t shadow_cap;
    int shadow_width, shadow_height;

    /* resampling filter of vpSetFilter (application-owned weights) */
    float *filter_weights;
    int filter_taps, filter_phases;

    /* factored view and intermediate image of the last render */
    int view_valid;
    vpView view;
    vpIntImage ibuf;

    /* worker threads (VP_NUM_THREADS), 1..VP_MAX_THREADS */
    int num_threads;
    struct vpPool *pool;        /* threads.c: its threads, or NULL */

    /* stereo */
    double stereo_angle;
    int stereo_mode, stereo_reprojection;
    int stereo_axis_policy;
    long long stereo_left_composites, stereo_right_composites,
        stereo_segment_composites;
    long long stereo_left_warp_us, stereo_right_warp_us;
    vpIntImage ibuf_right;
    vpIntImage ibuf_middle;
    /* stereo scratch, kept between renders (fresh pages cost more than
     * clearing): segments and lists of open ones per target, and each
     * target's opacity-correction tables with the ratio they were built
     * for (0: none yet), which rarely changes from one render to the next;
     * VP_REPROJECT_SUBPIXEL: per target, the segments' offsets and the
     * target pixels' offset sums; segments read off the sums: per target
     * its bit masks, and the rendered rows' masks with the fill queues */
#define VP_STEREO_NBUF 13
    void *stereo_buf[VP_STEREO_NBUF];
    size_t stereo_cap[VP_STEREO_NBUF];
    double stereo_corr_ratio[2];

    /* ray casting (raycast.c): options and the last render's counters */
    int stereo_renderer;        /* VP_RENDERER_* */
    int raycast_method;         /* VP_RAYCAST_POINT.. */
    double raycast_step;        /* d_ray in voxels */
    int raycast_skip_empty;     /* VP_RAYCAST_SKIP_EMPTY */
    long long rc_left_composites, rc_right_composites, rc_rays,
        rc_terminated, rc_samples, rc_skipped;
    /* end of ray casting */

    /* callbacks */
    vpIOFunc read_func, write_func;
    vpMmapFunc mmap_func;
    vpLogAllocFunc log_alloc_func;
    vpLogFreeFunc log_free_func;
    vpStatusFunc status_func;
    void *client_data;

    /* errors, timers, debugging */
    vpResult error_code;
    long long timer_us[VPTIMER_COUNT];
    int debug_enable[VPDEBUG_COUNT];
    int trace_u, trace_v, trace_shadow_k;
};

/* ---- context.c ---- */
/* Records code as the context's error unless one is already pending;
 * returns code.  vpc may be NULL (nothing is recorded). */
vpResult vp_error(vpContext *vpc, vpResult code);
/* Tests only (the shared library does not export it): when above 0, the
 * allocation by vp_alloc, vp_calloc or vp_realloc that brings it to 0
 * fails, as if memory had run out.  Set it only while no render runs. */
extern long vp_test_fail_alloc;
/* Tests only, like vp_test_fail_alloc: when not 0, nearest stereo
 * re-projection accumulates every segment explicitly (the kernels of
 * VP_REPROJECT_SUBPIXEL without its shift) instead of reading segments
 * off the rendered pixels' sums: the reference the sums are tested
 * against. */
extern int vp_test_explicit_segments;
/* Allocation through the context's logging callbacks; NULL on failure
 * (the caller returns VPERROR_NO_MEMORY).  vpc may be NULL. */
void *vp_alloc(vpContext *vpc, size_t bytes, const char *use);
void *vp_calloc(vpContext *vpc, size_t bytes, const char *use);
void *vp_realloc(vpContext *vpc, void *ptr, size_t bytes, const char *use);
void vp_free(vpContext *vpc, void *ptr);
long long vp_now_us(void);

/* The smallest float f with (double)f >= m: for every float x, x >= f
 * exactly when (double)x >= m, so a per-sample opacity test can stay in
 * float without changing a single decision (composite.c, raycast.c). */
static inline float vp_float_at_least(double m)
{
    float f = (float)m;
    if ((double)f < m)
        f = nextafterf(f, INFINITY);
    return f;
}
void vp_status(vpContext *vpc, double fraction);

/* The opacity at which the renderers (shear-warp kernels and ray caster)
 * end a ray: VP_MAX_RAY_OPACITY, but no higher than 1 - 2^-14.  A ray
 * that has reached it can gather at most 2^-14 of its brightest colour
 * (1/64 of an 8-bit level for colours up to 255), yet float opacity takes
 * many more samples to round up to 1.0: at the default 1.0, brainsmall
 * (O=1.0) composites a third fewer samples and changes a byte by 1 on at
 * most 31 of 65536 pixels (doc/speed.md).  vpGetd still reports the
 * value set. */
#define VP_RAY_CUTOFF (1.0 - 1.0 / 16384.0)
static inline double vp_ray_cutoff(double max_opacity)
{
    return max_opacity < VP_RAY_CUTOFF ? max_opacity : VP_RAY_CUTOFF;
}

/* ---- volume.c: the checks VolPack 1.0 runs before work ---- */
vpResult vp_check_voxel_fields(vpContext *vpc);   /* BAD_VOXEL */
vpResult vp_check_raw_volume(vpContext *vpc);     /* + BAD_VOLUME */
vpResult vp_check_classifier(vpContext *vpc);     /* + BAD_CLASSIFIER */
vpResult vp_check_shader(vpContext *vpc);         /* BAD_SHADER */
vpResult vp_check_image(vpContext *vpc);          /* BAD_IMAGE/OPTION */
/* Opacity of one raw voxel: product of the classifier table lookups. */
double vp_voxel_opacity(const vpContext *vpc, const unsigned char *voxel);
/* Unsigned value of a 1-, 2- or 4-byte field at p (native byte order). */
unsigned vp_field_value(const unsigned char *p, int size);
int vp_rle_bytes_per_voxel(const vpContext *vpc);

/* ---- classify.c / rle.c ---- */
void vp_destroy_classified(vpContext *vpc);
/* Returns the copy for axis, building it from an existing copy if needed;
 * NULL with *err set when there is no classified volume or no memory. */
vpRLE *vp_rle_axis(vpContext *vpc, int axis, vpResult *err);
/* An empty copy of the given permuted size (offset arrays allocated). */
vpRLE *vp_rle_create(vpContext *vpc, int ilen, int jlen, int klen);
/* Appends one (transparent, non-transparent) pair, splitting runs longer
 * than 255 as 255,0,rest; returns the new end. */
unsigned char *vp_rle_put_pair(unsigned char *dst, unsigned transparent,
                               unsigned opaque);
void vp_rle_free(vpContext *vpc, vpRLE *rle);
/* A function the compiler must inline, so that its constant arguments
 * specialise it (the kernels' and loaders' per-layout copies). */
#if defined(__GNUC__)
#define FORCE_INLINE inline __attribute__((always_inline))
#else
#define FORCE_INLINE inline
#endif

/* The set bits of x (in SWAR: x86-64's baseline has no popcnt). */
static inline unsigned vp_popcount64(uint64_t x)
{
    x = x - ((x >> 1) & UINT64_C(0x5555555555555555));
    x = (x & UINT64_C(0x3333333333333333)) +
        ((x >> 2) & UINT64_C(0x3333333333333333));
    x = (x + (x >> 4)) & UINT64_C(0x0f0f0f0f0f0f0f0f);
    return (unsigned)((x * UINT64_C(0x0101010101010101)) >> 56);
}
/* The zero bits below the lowest set bit of x, and above the highest
 * (x != 0). */
static inline int vp_ctz64(uint64_t x)
{
#if defined(__GNUC__)
    return __builtin_ctzll(x);
#else
    int n = 0;
    while (!(x & 1)) { x >>= 1; n++; }
    return n;
#endif
}
static inline int vp_clz64(uint64_t x)
{
#if defined(__GNUC__)
    return __builtin_clzll(x);
#else
    int n = 0;
    while (!(x >> 63)) { x <<= 1; n++; }
    return n;
#endif
}
/* Makes rle's masks unless it has them: VPERROR_NO_MEMORY, or
 * VPERROR_BAD_VOLUME for runs that do not cover their scanline or do not
 * match its records.  The masks are a cache of the runs, made by the
 * compositing entries (vp_composite, vp_composite_stereo) on the calling
 * thread before any band starts, whence their const copy is cast. */
vpResult vp_rle_masks(vpContext *vpc, vpRLE *rle);

/* ---- brute.c ---- */
/* Shade of one raw voxel (lookup or callback), 0..255, not premultiplied;
 * field values above their maximum are clamped. */
void vp_shade_raw_voxel(const vpContext *vpc, const unsigned char *vox,
                        float *out);

/* ---- file.c ---- */
/* All of n bytes through the context's read or write callback, in pieces
 * the callbacks' unsigned count can hold; 0 on a short or failed call. */
int vp_read_bytes(vpContext *vpc, int fd, void *buf, size_t n);
int vp_write_bytes(vpContext *vpc, int fd, const void *buf, size_t n);
/* n bytes into a new buffer that grows as data arrives (a truncated file
 * announcing a huge size fails after allocating about what it held). */
vpResult vp_read_alloc(vpContext *vpc, int fd, size_t n, const char *use,
                       unsigned char **out);

/* ---- octree.c ---- */
void vp_destroy_octree(vpContext *vpc);
/* The octree's spans of non-transparent voxels for the raw renderer
 * (raw.c): prepare, its block size, the ints a call may write, and the
 * (start, end) pairs of scanline (j, k) along axis within [0, ilen). */
int vp_octree_prepare(vpContext *vpc);
int vp_octree_block(const vpContext *vpc);
int vp_octree_span_cap(const vpContext *vpc);
int vp_octree_spans(const vpContext *vpc, int axis, int j, int k, int ilen,
                    int *spans);
/* vpGeti(VP_MMOCTREE_SIZE) */
int vp_octree_size(const vpContext *vpc);

/* ---- matrix.c ---- */
void vp_matrix_copy(vpMatrix4 dst, const vpMatrix4 src);
void vp_rotation_matrix(vpMatrix4 m, int axis, double degrees);
/* Inverse of a 4x4 matrix; VPERROR_SINGULAR if it has none. */
vpResult vp_matrix_invert(vpMatrix4 inv, const vpMatrix4 m);

/* ---- view.c ---- */
void vp_invalidate_view(vpContext *vpc);
/* vm = Viewport * PROJECT * VIEW * MODEL * Pre for the given VIEW. */
void vp_screen_matrix(const vpContext *vpc, const vpMatrix4 view,
                      vpMatrix4 vm);
/* Factor an affine view; axis < 0 means choose the principal axis
 * (honouring VP_AXIS_OVERRIDE). */
vpResult vp_factor_view(const vpContext *vpc, const vpMatrix4 vm,
                        int axis, vpView *out);
void vp_view_shift(vpView *v, double du, double dv);
/* The slice index k of the kk-th slice in compositing order. */
static inline int vp_view_slice(const vpView *v, int kk)
{
    return v->k_ascending ? kk : v->kcount - 1 - kk;
}
/* vp_axis_perm[axis][0..2]: the object axes (VP_X_AXIS..) that are i, j
 * and k when axis is the principal axis (view.c) */
extern const int vp_axis_perm[3][3];
/* Factor the context's own view into vpc->view if it is stale. */
vpResult vp_update_view(vpContext *vpc);

/* ---- shadow.c ---- */
/* The shadow light's shear of the rendered view's slices. */
typedef struct {
    double shear_i, shear_j, trans_i, trans_j;
    int width, height;          /* of the shadow buffer */
    float opac_correct[256];    /* along the light's path */
} vpShadowView;
typedef struct {
    int on;
    vpShadowView view;
    int icount, jcount, bias;
    float *buf;                 /* width x height opacities (vpc's) */
    float *sf;                  /* light let through, each voxel of the
                                   slice being composited */
    float *dense;               /* opacities of the slice being added */
} vpShadow;
/* The shadow checks VolPack 1.0 makes before a render: errors (recorded),
 * or *use_shadow = 0 when shadows are off
 * (or were just turned off for a disabled light) */
vpResult vp_check_shadow(vpContext *vpc, int *use_shadow);
/* shade.c: object-space xyz of inv * p (a light vector), normalized, or
 * zero when it has no direction */
void vp_to_object(vpVector3 out, vpMatrix4 inv, const double *p);
/* The light's view of v: VPERROR_BAD_SHADOW when the light does not meet
 * the slices in compositing order; nothing recorded. */
vpResult vp_shadow_view(const vpContext *vpc, const vpView *v,
                        vpShadowView *sv);
/* Set up for one render of v (sh->on says whether it is shadowed). */
vpResult vp_shadow_begin(vpContext *vpc, const vpView *v, vpShadow *sh);
void vp_shadow_end(vpContext *vpc, vpShadow *sh);

/* ---- composite.c: arguments of one compositing pass ---- */
typedef struct vpStereoTargets vpStereoTargets;   /* stereo.c */
typedef struct {
    vpContext *vpc;
    const vpView *v;            /* the composited (rendered) view */
    const vpRLE *rle;
    vpIntImage *ib;             /* its intermediate image */
    int direct;                 /* composite samples into ib */
    int bpv;                    /* classified record size */
    const float *opc;           /* opacity correction of v */
    const float *color_table, *weight_table;
    int color_off, weight_off, nm;
    unsigned color_max, weight_max;  /* table rows - 1: indices clamp */
    float min_opacity;
    double max_opacity;
    int dc;                     /* depth cueing on */
    double dc_step, dc_scale;
    long long composites;       /* samples composited into ib */
    vpStereoTargets *st;        /* re-projection targets, or NULL */
    vpShadow *sh;               /* shadows, or NULL */
    const float *shadow_table;
    /* this thread's share: intermediate rows r with
     * (r / VP_BAND_ROWS) % band_count == band (1 band: all rows, and
     * this pass reports progress) */
    int band, band_count;
} vpKArgs;
#define VP_BAND_ROWS 4
int vp_kernel_shading(const vpContext *vpc);
/* Before compositing slice kk (compositing order): the buffer takes
 * slice kk - bias, and sh->sf gets slice kk's light. */
void vp_shadow_slice(const vpKArgs *ka, vpShadow *sh, int kk);

/* Stereo re-projection targets: eyes that receive the rendered view's
 * samples shifted by a per-slice offset instead of being rendered. */
#define VP_CORR_N 1024
typedef struct {
    vpView v;                   /* the target eye's own factorization */
    vpIntImage *ib;             /* its intermediate image */
    float *seg;                 /* nearest: per rendered pixel, the open
                                   segment (colour[CH], alpha) */
    uint32_t *open;             /* rendered pixels with an open segment */
    size_t nopen;
    uint32_t rowbase;           /* index of the current row's first pixel */
    int nu, nv, started;
    int correct;                /* the eyes' opacity corrections differ */
    const float *corr;  /* VP_CORR_N + 2 pairs (a', a'/a): correct() */
    long long composites;       /* composites into ib */
    /* linear: this slice's bilinear weights, integer pixel offset from
     * the rendered slice, and depth cue */
    float wTL, wTR, wBL, wBR, sdc;
    int dsu, dsv;
    double dc_step;
    /* this intermediate row: the target row and the column offset */
    float *trow;
    uint32_t *tlnk;
    int qoff, pmin, pmax, cmin, cmax, rowoff;
    float *srow;                /* nearest: segments of the rendered row */
    /* VP_REPROJECT_SUBPIXEL (both NULL otherwise): this slice's offset
     * left over from the rounding to whole pixels (u, v), each segment's
     * at the slice it opened (per rendered pixel), and per target pixel
     * the sum of its segments' offsets weighted by the opacity each
     * added; ru, rv are set in every nearest render */
    float ru, rv;
    float *sres, *racc;
    /* nearest, segments read off the rendered pixel's sums (st->sums):
     * seg holds, while a rendered pixel is implicit, its sums when the
     * segment opened; per rendered row (st->mw words) the pixels full in the
     * rendered image whose target pixel still takes samples (pend), and
     * those whose segment for this target is an explicit accumulator
     * (expl); per target row (fullw words) the full target pixels (full) */
    uint64_t *pend, *full, *expl;
    int *npend;                 /* per rendered row: pend's bits */
    int fullw;
} vpEyeTarget;

struct vpStereoTargets {
    struct vpBarrier *barrier;  /* threads: the barrier of the bands,
                                   met when a target row offset changes */
    int count, linear, channels, direct;
    int width, height;          /* of the rendered intermediate image */
    /* the least float >= the ray cutoff: a float opacity reaches one
     * exactly when it reaches the other, without a conversion to double
     * in every test (1 % fewer instructions per MIDDLE+NEAREST pair at
     * O=0.2) */
    float max_opacity_f;
    float min_opacity;
    /* segments read off the sums (composite_stereo.c): the rendered
     * image; the rendered opacity from which its pixel's samples take the
     * fill hook (the ray cutoff, or the guard below it); per rendered row
     * (mw words) the full pixels (fullr); the rectangle of rendered pixels
     * that samples have reached (rows rlo..rhi, columns clo..chi) */
    int sums;
    float *rpix;
    uint32_t *rlnk;
    double fill_opacity;
    float seg_min;
    uint64_t *fullr;
    int *npall;                 /* per rendered row: npend summed */
    int mw;
    /* the row's pixels (p) queued for the fill hook, and their samples
     * (4 floats each: colour, opacity at 3) */
    int *fq;
    float *fqs;
    int rlo, rhi, clo, chi;
    int band, band_count;       /* the rows this copy works on */
    vpEyeTarget t[2];
};
vpResult vp_composite_stereo(vpContext *vpc, vpKArgs *ka);
/* VP_REPROJECT_SUBPIXEL, after compositing: move every pixel of the
 * target image ib by the mean offset in racc (2 floats per pixel, as
 * vpEyeTarget's), zeroing racc as it goes (only pixels with opacity get
 * sums); rows: scratch of 3 rows of ib, each 2 pixels longer, left
 * zero. */
void vp_subpixel_shift(vpIntImage *ib, float *racc, float *rows);
void vp_kargs_init(vpContext *vpc, const vpView *v, const vpRLE *rle,
                   vpIntImage *ib, vpKArgs *ka);

/* ---- render.c / composite.c / warp.c ---- */
vpResult vp_ibuf_reserve(vpContext *vpc, vpIntImage *ib, int w, int h,
                         int channels);
void vp_ibuf_free(vpContext *vpc, vpIntImage *ib);
vpResult vp_depth_cue_table(vpContext *vpc, int needed);
/* Composite the classified volume into ib for view v. */
vpResult vp_composite(vpContext *vpc, const vpView *v, const vpRLE *rle,
                      vpIntImage *ib);
/* Warp ib through v->warp into image (layout of vpSetImage), on
 * vp_warp_threads(vpc) threads, or on n (vp_warp_n; 1: this thread
 * only, without the pool, so it may run inside a pool's part). */
void vp_warp(vpContext *vpc, const vpView *v, const vpIntImage *ib,
             unsigned char *image);
void vp_warp_n(vpContext *vpc, const vpView *v, const vpIntImage *ib,
               unsigned char *image, int n);
int vp_warp_threads(const vpContext *vpc);
/* The pixels of intermediate row r that can hold anything: [*lo, *hi]
 * (*lo = W for an empty row), found by a word-wise scan. */
void vp_row_extent(const float *r, int W, int PS, int *lo, int *hi);
/* The same warp computed pixel by pixel without shortcuts: the definition
 * vp_warp must match byte for byte (kept for the tests). */
void vp_warp_reference(const vpContext *vpc, const vpView *v,
                       const vpIntImage *ib, unsigned char *image);
/* The checks vpRenderClassifiedVolume makes before factoring the view
 * (shader, voxel fields) and after (classified copy, image). */
vpResult vp_render_precheck(vpContext *vpc);
vpResult vp_render_postcheck(vpContext *vpc, const vpView *v,
                             const unsigned char *image, const vpRLE **rle);
/* Clear ib, composite, depth-cue and warp one view into image; the warp's
 * microseconds are added to *warp_us when it is not NULL. */
vpResult vp_render_view(vpContext *vpc, const vpView *v, const vpRLE *rle,
                        vpIntImage *ib, unsigned char *image,
                        long long *warp_us);
/* Its first part: reserve and clear ib, and composite. */
vpResult vp_render_composite(vpContext *vpc, const vpView *v,
                             const vpRLE *rle, vpIntImage *ib);
void vp_clear_ibuf(vpIntImage *ib);
/* The pixels only (an image whose links nothing reads). */
void vp_clear_pix(vpIntImage *ib);
vpResult vp_depth_cue_pixels(vpContext *vpc, const vpView *v, vpIntImage *ib);
/* vp_depth_cue_pixels in two steps: the table (the only write to the
 * context; VPERROR_NO_MEMORY), then the pixels (reads only). */
vpResult vp_depth_cue_prepare(vpContext *vpc, const vpView *v,
                              const vpIntImage *ib);
void vp_depth_cue_apply(const vpContext *vpc, const vpView *v,
                        vpIntImage *ib);
int vp_pixel_bytes(int pixel_type);

/* ---- raycast.c ---- */
/* vpRenderStereo with VP_STEREO_RENDERER = VP_RENDERER_RAYCAST (the
 * arguments are already checked). */
vpResult vp_raycast_stereo(vpContext *vpc, unsigned char *left_image,
                           unsigned char *right_image);

/* ---- threads.c ---- */
/* Part index of count of a task; parts must write disjoint data. */
typedef void (*vpTaskFunc)(void *arg, int index, int count);
/* Runs fn(arg, i, count) for i = 0..count-1 (count clamped to 1 ..
 * VP_MAX_THREADS), part 0 on the calling thread, and returns when all
 * are done.  Never fails: without threads the parts run here in turn. */
void vp_parallel(int count, vpTaskFunc fn, void *arg);
/* The same with all count parts running at once (2 <= count <=
 * VP_MAX_THREADS), for parts that wait for each other; returns -1 and
 * runs nothing if the threads cannot all be created, else 0. */
int vp_parallel_all(int count, vpTaskFunc fn, void *arg);
/* The same on the context's own threads, kept between calls (vpc->pool);
 * vp_pool_destroy joins them. */
void vp_parallel_pool(vpContext *vpc, int count, vpTaskFunc fn, void *arg);
int vp_parallel_pool_all(vpContext *vpc, int count, vpTaskFunc fn,
                         void *arg);
void vp_pool_destroy(vpContext *vpc);
/* A barrier for count threads that polls (for at most VP_SPIN_US, under
 * its mutex) before it sleeps.  vp_barrier_init returns 0 or -1. */
typedef struct vpBarrier {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int count, arrived;
    unsigned long gen;
} vpBarrier;
int vp_barrier_init(vpBarrier *b, int count);
void vp_barrier_wait(vpBarrier *b);
void vp_barrier_destroy(vpBarrier *b);

/* ---- sizes, progress, the normals kernel (volume.c, normals.c) ---- */
/* a * b and a + b, saturating at SIZE_MAX: a size that does not fit
 * then fails its allocation (VPERROR_NO_MEMORY) instead of wrapping. */
size_t vp_size_mul(size_t a, size_t b);
size_t vp_size_add(size_t a, size_t b);
/* xlen*ylen*zlen in size_t (0 if any is not positive). */
size_t vp_voxel_count(int xlen, int ylen, int zlen);
/* Progress through the status callback: 0.0 at begin, done/total each
 * time another whole percent is done, exactly 1.0 at end; the fractions
 * increase strictly, at most 101 calls.  Call it from the thread that
 * called the library only. */
typedef struct {
    vpContext *vpc;
    size_t total;
    unsigned percent;           /* last reported */
} vpProgress;
void vp_progress_begin(vpContext *vpc, vpProgress *pg, size_t total);
void vp_progress_update(vpProgress *pg, size_t done);
void vp_progress_end(vpProgress *pg);
/* vpScanlineNormals' kernel with vpVolumeNormals' tables, for callers
 * that compute many scanlines (vpClassifyScalars).  The plan checks the
 * fields as vpScanlineNormals does (errors recorded). */
typedef struct vpNormalsPlan vpNormalsPlan;
vpNormalsPlan *vp_normals_plan(vpContext *vpc, int scalar_field,
                               int grad_field, int norm_field,
                               vpResult *err);
void vp_normals_plan_free(vpContext *vpc, vpNormalsPlan *np);
void vp_normals_scanline(const vpNormalsPlan *np, const unsigned char *s,
                         const unsigned char *ym, const unsigned char *yp,
                         const unsigned char *zm, const unsigned char *zp,
                         int len, unsigned char *out, ptrdiff_t xstride);
/* Hints that a large fresh block will be written through (transparent
 * huge pages where the system has them); never fails, changes nothing
 * for small blocks. */
void vp_advise_large(void *p, size_t n);
/* ---- end of sizes, progress, normals kernel ---- */

#endif /* VP_INTERNAL_H */
