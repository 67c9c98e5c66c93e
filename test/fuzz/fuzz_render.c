/*
 * fuzz_render.c: a whole pipeline driven by fuzzed parameters (libFuzzer
 * target): volume size, voxel layout and fields, voxel bytes, classifier
 * and shade tables (NaN, infinities, negatives among their values),
 * matrices, windows, lights, depth cueing, opacity limits, stereo angle
 * and mode, image size and pixel type, the way of classifying, the
 * renderer, extraction and the intermediate image.  Every call must
 * return a valid code and leave the context consistent (checked by the
 * sanitizers, which also see every read or write out of bounds).
 *
 * Before the fuzzed renders, differential oracles (fz_oracles) compare
 * images that must be byte for byte the same, on the scene as set up,
 * with the renderer vpRenderStereo was given (shear-warp or ray cast):
 *  - angle 0: both eyes of every mode (and re-projection or ray-cast
 *    method) equal the mono render;
 *  - at the fuzzed angle: the left eye of VP_STEREO_LEFT_EYE (every
 *    re-projection or method) and of VP_STEREO_SEPARATE equal a mono
 *    render with VIEW = Ry(+a/2) VIEW, the right eye of SEPARATE one with
 *    Ry(-a/2) VIEW; shear-warp VP_REPROJECT_LINEAR (left and middle eye)
 *    equals SEPARATE in both images;
 *  - every image above, rendered again on 2 or 3 threads, equals the one
 *    rendered on 1.
 * They are compiled in with FZ_ORACLES (build.sh defines it); a program
 * that includes this file (test/test_corpus.c) gets them by defining it
 * first.
 */
/* first: it defines _GNU_SOURCE (memfd_create) before any system header */
#include "fuzz_common.h"
#include <math.h>

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

typedef struct {
    const uint8_t *p;
    size_t n, i;
} fz_in;

static unsigned fz_byte(fz_in *in)
{
    /* past the end the input reads as zeros */
    return in->i < in->n ? in->p[in->i++] : 0;
}

static int fz_int(fz_in *in, int lo, int hi)
{
    unsigned v = fz_byte(in) | fz_byte(in) << 8;
    return lo + (int)(v % (unsigned)(hi - lo + 1));
}

static double fz_double(fz_in *in)
{
    static const double special[] = {
        0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, -1e-300, 1e300, -1e300, NAN,
        INFINITY, -INFINITY, 1e-6, 1e6, 90.0, 45.0, 20.0, 2.0, 255.0, 1e-11,
    };
    unsigned k = fz_byte(in);
    if (k < 2 * sizeof(special) / sizeof(special[0]))
        return special[k % (sizeof(special) / sizeof(special[0]))];
    return ((double)fz_int(in, -30000, 30000)) / 100.0;
}

static float fz_table_value(fz_in *in)
{
    static const float special[] = { 0.0f, 1.0f, NAN, INFINITY, -INFINITY,
                                     -1.0f, 2.0f, 1e30f, 0.5f };
    unsigned k = fz_byte(in);
    if (k < sizeof(special) / sizeof(special[0]))
        return special[k];
    return (float)k / 255.0f;
}

/* ---- differential oracles ---- */
#ifdef FZ_ORACLES

typedef struct {
    unsigned char *img;         /* the vpSetImage buffer */
    int iw, ih, scan, bpp;
    size_t n;                   /* scan * ih */
    int raycast;                /* vpRenderStereo ray casts */
    int mode, rep;              /* of the last pair, for the messages */
    unsigned char *buf[7];      /* mono, separate L/R, pair L/R, threaded L/R */
} fz_oracle;

/* The visible bytes of two images are the same (the padding at the end
 * of each scanline is not compared). */
static int fz_same(const fz_oracle *o, const unsigned char *a,
                   const unsigned char *b)
{
    for (int y = 0; y < o->ih; y++)
        if (memcmp(a + (size_t)y * o->scan, b + (size_t)y * o->scan,
                   (size_t)o->iw * o->bpp) != 0)
            return 0;
    return 1;
}

/* what, with the mode and re-projection (or method) the oracle ran */
static void fz_oracle_fail(const char *what, int mode, int rep)
{
    static char msg[256];
    if (mode == 0) {            /* a mono render */
        FZ_FAIL(what);
        return;
    }
    snprintf(msg, sizeof(msg), "%s (VP_STEREO_MODE %d, %s %d)", what, mode,
             rep >= VP_RAYCAST_POINT ? "VP_RAYCAST_METHOD"
                                     : "VP_STEREO_REPROJECTION", rep);
    FZ_FAIL(msg);
}

#define FZ_SAME(o, a, b, what)                                             \
    do {                                                                   \
        if (!fz_same((o), (a), (b)))                                       \
            fz_oracle_fail((what), (o)->mode, (o)->rep);                   \
    } while (0)

/* A mono render (the renderer vpRenderStereo uses) into out; 1 if VP_OK. */
static int fz_mono(vpContext *vpc, fz_oracle *o, unsigned char *out)
{
    vpResult r;
    memset(o->img, 0xA5, o->n);
    r = o->raycast ? vpRenderRayCast(vpc) : vpRenderClassifiedVolume(vpc);
    fz_result(vpc, r, "oracle: mono render");
    if (r != VP_OK)
        return 0;
    memcpy(out, o->img, o->n);
    return 1;
}

/* A stereo pair in mode and re-projection (shear-warp) or method (ray
 * cast) rep on threads; 1 if VP_OK. */
static int fz_pair(vpContext *vpc, fz_oracle *o, int mode, int rep,
                   int threads, unsigned char *l, unsigned char *r)
{
    vpResult res;
    o->mode = mode;
    o->rep = rep;
    if (vpSeti(vpc, VP_STEREO_MODE, mode) != VP_OK ||
        vpSeti(vpc, o->raycast ? VP_RAYCAST_METHOD : VP_STEREO_REPROJECTION,
               rep) != VP_OK ||
        vpSeti(vpc, VP_NUM_THREADS, threads) != VP_OK) {
        FZ_FAIL("oracle: a stereo option was refused");
        (void)vpGetError(vpc);
        return 0;
    }
    memset(l, 0xA5, o->n);
    memset(r, 0xA5, o->n);
    res = vpRenderStereo(vpc, l, r);
    fz_result(vpc, res, "oracle: vpRenderStereo");
    return res == VP_OK;
}

/* A mono render of the eye at Ry(degrees) VIEW into out; 1 if VP_OK.
 * Ry is the matrix vpRotate builds and the product is vpMatrixMult4's,
 * as vpRenderStereo makes them.  VIEW is restored. */
static int fz_mono_eye(vpContext *vpc, fz_oracle *o, double degrees,
                       vpMatrix4 view, unsigned char *out)
{
    vpMatrix4 ry, eye;
    int ok = 0;
    if (vpCurrentMatrix(vpc, VP_VIEW) != VP_OK ||
        vpIdentityMatrix(vpc) != VP_OK ||
        vpRotate(vpc, VP_Y_AXIS, degrees) != VP_OK ||
        vpGetMatrix(vpc, VP_VIEW, ry) != VP_OK) {
        FZ_FAIL("oracle: could not make Ry");
        (void)vpGetError(vpc);
    } else {
        vpMatrixMult4(eye, ry, view);
        /* a product that overflowed is refused: no oracle then */
        if (vpSetMatrix(vpc, eye) == VP_OK)
            ok = fz_mono(vpc, o, out);
        else
            (void)vpGetError(vpc);
    }
    if (vpSetMatrix(vpc, view) != VP_OK) {
        FZ_FAIL("oracle: VIEW could not be restored");
        (void)vpGetError(vpc);
    }
    return ok;
}

static void fz_oracles(vpContext *vpc, fz_oracle *o, int threads)
{
    static const int sw_reps[3] = { VP_REPROJECT_NEAREST, VP_REPROJECT_LINEAR,
                                    VP_REPROJECT_SUBPIXEL };
    static const int rc_reps[3] = { VP_RAYCAST_POINT, VP_RAYCAST_SEGMENT,
                                    VP_RAYCAST_LINEAR };
    const int *reps;
    unsigned char *m = o->buf[0], *sl = o->buf[1], *sr = o->buf[2];
    unsigned char *l = o->buf[3], *r = o->buf[4];
    unsigned char *tl = o->buf[5], *tr = o->buf[6];
    int mode0, rep0, threads0, cur0, renderer, have_sep = 0;
    double angle;
    vpMatrix4 view;

    if (vpGeti(vpc, VP_STEREO_MODE, &mode0) != VP_OK ||
        vpGeti(vpc, VP_STEREO_RENDERER, &renderer) != VP_OK ||
        vpGeti(vpc, VP_NUM_THREADS, &threads0) != VP_OK ||
        vpGeti(vpc, VP_CURRENT_MATRIX, &cur0) != VP_OK ||
        vpGetd(vpc, VP_STEREO_ANGLE, &angle) != VP_OK ||
        vpGetMatrix(vpc, VP_VIEW, view) != VP_OK) {
        FZ_FAIL("oracle: an option could not be read");
        (void)vpGetError(vpc);
        return;
    }
    o->raycast = renderer == VP_RENDERER_RAYCAST;
    reps = o->raycast ? rc_reps : sw_reps;
    if (vpGeti(vpc, o->raycast ? VP_RAYCAST_METHOD : VP_STEREO_REPROJECTION,
               &rep0) != VP_OK ||
        vpSeti(vpc, VP_NUM_THREADS, 1) != VP_OK) {
        FZ_FAIL("oracle: an option could not be read");
        (void)vpGetError(vpc);
        return;
    }
    if (!fz_mono(vpc, o, m))
        goto restore;
    /* the same on threads */
    if (vpSeti(vpc, VP_NUM_THREADS, threads) == VP_OK && fz_mono(vpc, o, l))
        FZ_SAME(o, l, m, "oracle: mono on threads differs from 1 thread");
    (void)vpGetError(vpc);

    /* angle 0: every mode is the mono render */
    if (vpSetd(vpc, VP_STEREO_ANGLE, 0.0) != VP_OK) {
        FZ_FAIL("oracle: angle 0 refused");
        (void)vpGetError(vpc);
        goto restore;
    }
    for (int k = 0; k < 7; k++) {
        int mode = k == 0 ? VP_STEREO_SEPARATE
                   : k <= 3 ? VP_STEREO_LEFT_EYE : VP_STEREO_MIDDLE_EYE;
        int rep = reps[(k + 2) % 3];
        if (!fz_pair(vpc, o, mode, rep, 1, l, r))
            continue;
        FZ_SAME(o, l, m, "oracle: angle 0: left eye differs from mono");
        FZ_SAME(o, r, m, "oracle: angle 0: right eye differs from mono");
    }
    if (!(angle > 0.0))
        goto restore;
    if (vpSetd(vpc, VP_STEREO_ANGLE, angle) != VP_OK) {
        FZ_FAIL("oracle: the fuzzed angle refused");
        (void)vpGetError(vpc);
        goto restore;
    }
    /* the eyes' own mono renders; SEPARATE is those two */
    if (fz_pair(vpc, o, VP_STEREO_SEPARATE, reps[0], 1, sl, sr)) {
        have_sep = 1;
        if (fz_pair(vpc, o, VP_STEREO_SEPARATE, reps[0], threads, tl, tr)) {
            FZ_SAME(o, tl, sl, "oracle: SEPARATE left on threads differs");
            FZ_SAME(o, tr, sr, "oracle: SEPARATE right on threads differs");
        }
        if (fz_mono_eye(vpc, o, +angle / 2, view, m))
            FZ_SAME(o, sl, m, "oracle: SEPARATE left differs from mono eye");
        if (fz_mono_eye(vpc, o, -angle / 2, view, m))
            FZ_SAME(o, sr, m, "oracle: SEPARATE right differs from mono eye");
    }
    for (int k = 1; k < 7; k++) {
        int mode = k <= 3 ? VP_STEREO_LEFT_EYE : VP_STEREO_MIDDLE_EYE;
        int rep = reps[(k - 1) % 3];
        if (!fz_pair(vpc, o, mode, rep, 1, l, r))
            continue;
        if (have_sep && mode == VP_STEREO_LEFT_EYE)
            FZ_SAME(o, l, sl, "oracle: LEFT_EYE's left eye differs from "
                              "the mono render of that eye");
        if (have_sep && !o->raycast && rep == VP_REPROJECT_LINEAR) {
            FZ_SAME(o, l, sl, "oracle: LINEAR left differs from SEPARATE");
            FZ_SAME(o, r, sr, "oracle: LINEAR right differs from SEPARATE");
        }
        if (fz_pair(vpc, o, mode, rep, threads, tl, tr)) {
            FZ_SAME(o, tl, l, "oracle: left eye on threads differs");
            FZ_SAME(o, tr, r, "oracle: right eye on threads differs");
        }
    }
restore:
    if (vpSetd(vpc, VP_STEREO_ANGLE, angle) != VP_OK ||
        vpSeti(vpc, VP_STEREO_MODE, mode0) != VP_OK ||
        vpSeti(vpc, o->raycast ? VP_RAYCAST_METHOD : VP_STEREO_REPROJECTION,
               rep0) != VP_OK ||
        vpSeti(vpc, VP_NUM_THREADS, threads0) != VP_OK ||
        vpCurrentMatrix(vpc, cur0) != VP_OK)
        FZ_FAIL("oracle: the options could not be restored");
    (void)vpGetError(vpc);
}
#endif /* FZ_ORACLES */

#define FZ_CALL(call)                                                      \
    do {                                                                   \
        vpResult r_ = (call);                                              \
        fz_result(vpc, r_, #call);                                         \
    } while (0)

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    fz_in in = { data, size, 0 };
    vpContext *vpc = fz_create();
    int xl, yl, zl, bpv, nvf, nsf, ncl, nv, i, ch, nm, pt, iw, ih, bpp, scan;
    unsigned char *vox = NULL, *scalars = NULL, *img = NULL, *left = NULL;
    unsigned char *right = NULL, *dst = NULL;
    float *ctab[VP_MAX_FIELDS] = { NULL }, *shade = NULL, *weight = NULL;
    float *shadow = NULL;
    int cf = 0, wf = 0, shade_bytes = 0, weight_bytes = 0;
    float filt[64];
    int sizes[VP_MAX_FIELDS], offs[VP_MAX_FIELDS], maxes[VP_MAX_FIELDS];
    size_t nvox, shade_n = 1;

    if (vpc == NULL)
        return 0;
    xl = fz_int(&in, 1, 20);
    yl = fz_int(&in, 1, 20);
    zl = fz_int(&in, 1, 20);
    bpv = fz_int(&in, 1, 12);
    nvf = fz_int(&in, 1, VP_MAX_FIELDS - 1);
    nsf = fz_int(&in, 0, nvf);
    ncl = fz_int(&in, 0, nvf);
    nvox = (size_t)xl * yl * zl;
    FZ_CALL(vpSetVolumeSize(vpc, xl, yl, zl));
    FZ_CALL(vpSetVoxelSize(vpc, bpv, nvf, nsf, ncl));
    for (int f = 0; f < nvf; f++) {
        static const int fs[4] = { 1, 2, 4, 3 };
        sizes[f] = fs[fz_byte(&in) & 3];
        offs[f] = fz_int(&in, 0, bpv);
        maxes[f] = fz_byte(&in) & 1 ? fz_int(&in, 0, 300)
                                    : (sizes[f] == 2 ? VP_NORM_MAX : 255);
        FZ_CALL(vpSetVoxelField(vpc, f, sizes[f], offs[f], maxes[f]));
    }
    vox = malloc(nvox * (size_t)bpv);
    scalars = malloc(nvox);
    if (vox == NULL || scalars == NULL)
        goto out;
    for (size_t k = 0; k < nvox * (size_t)bpv; k++)
        vox[k] = (unsigned char)(fz_byte(&in) ^ (k * 29u));
    for (size_t k = 0; k < nvox; k++)
        scalars[k] = (unsigned char)(fz_byte(&in) + k * 7u);
    FZ_CALL(vpSetRawVoxels(vpc, vox, (int)(nvox * (size_t)bpv), bpv, bpv * xl,
                           bpv * xl * yl));
    if (fz_byte(&in) & 1)
        FZ_CALL(vpVolumeNormals(vpc, scalars, (int)nvox, fz_int(&in, -1, 3),
                                fz_int(&in, -1, 3), fz_int(&in, -1, 3)));
    /* classifier tables: sized right most of the time */
    for (int p = 0; p < ncl; p++) {
        int f = fz_int(&in, 0, nvf - 1), n = 1, bytes;
        if (f < nvf && maxes[f] >= 0 && maxes[f] <= 65535)
            n = maxes[f] + 1;
        ctab[p] = malloc((size_t)n * sizeof(float));
        if (ctab[p] == NULL)
            goto out;
        for (int k = 0; k < n; k++)
            ctab[p][k] = fz_table_value(&in);
        bytes = n * (int)sizeof(float);
        if ((fz_byte(&in) & 15) == 0)
            bytes -= 4;
        FZ_CALL(vpSetClassifierTable(vpc, p, f, ctab[p], bytes));
    }
    FZ_CALL(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, fz_double(&in)));
    switch (fz_byte(&in) % 3) {
    case 0:
        FZ_CALL(vpClassifyVolume(vpc));
        break;
    case 1:
        FZ_CALL(vpClassifyScalars(vpc, scalars, (int)nvox, fz_int(&in, -1, 3),
                                  fz_int(&in, -1, 3), fz_int(&in, -1, 3)));
        break;
    default:
        for (int s = 0; s < yl * zl; s++) {
            vpResult r = vpClassifyScanline(vpc, vox + (size_t)s * bpv * xl);
            fz_result(vpc, r, "vpClassifyScanline");
            if (r != VP_OK)
                break;
        }
    }
    if (fz_byte(&in) & 1)
        FZ_CALL(vpCreateMinMaxOctree(vpc, 0, 1 << fz_int(&in, 0, 4)));
    /* shading */
    ch = fz_byte(&in) & 1 ? 3 : 1;
    nm = fz_int(&in, 1, 3);
    cf = fz_int(&in, 0, nvf - 1);
    wf = fz_int(&in, 0, nvf - 1);
    {
        int rows = maxes[cf] >= 0 && maxes[cf] <= 65535 ? maxes[cf] + 1 : 1;
        int wrows = maxes[wf] >= 0 && maxes[wf] <= 65535 ? maxes[wf] + 1 : 1;
        shade_n = (size_t)rows * ch * nm;
        shade = calloc(shade_n, sizeof(float));
        weight = calloc((size_t)wrows * nm, sizeof(float));
        if (shade == NULL || weight == NULL)
            goto out;
        for (int k = 0; k < wrows * nm; k++)
            weight[k] = fz_table_value(&in);
        shade_bytes = rows * ch * nm * (int)sizeof(float);
        weight_bytes = wrows * nm * (int)sizeof(float);
        FZ_CALL(vpSetLookupShader(vpc, ch, nm, cf, shade, shade_bytes, wf,
                                  weight, weight_bytes));
    }
    for (int m = 0; m < nm; m++)
        FZ_CALL(vpSetMaterial(vpc, VP_MATERIAL0 + m,
                              VP_AMBIENT + fz_int(&in, 0, 3), VP_BOTH_SIDES,
                              fz_double(&in), fz_double(&in),
                              fz_double(&in)));
    for (int l = 0; l < 2; l++) {
        FZ_CALL(vpEnable(vpc, VP_LIGHT0 + fz_int(&in, 0, 5),
                         (int)(fz_byte(&in) & 1)));
        FZ_CALL(vpSetLight(vpc, VP_LIGHT0 + fz_int(&in, 0, 5),
                           fz_byte(&in) & 1 ? VP_DIRECTION : VP_COLOR,
                           fz_double(&in), fz_double(&in), fz_double(&in)));
    }
    FZ_CALL(vpEnable(vpc, VP_LIGHT_BOTH_SIDES, (int)(fz_byte(&in) & 1)));
    FZ_CALL(vpEnable(vpc, VP_REVERSE_SURFACE_SIDES, (int)(fz_byte(&in) & 1)));
    FZ_CALL(vpShadeTable(vpc));
    if (fz_byte(&in) & 1) {
        /* shade values of the fuzzer's own, NaN and infinities included */
        for (int k = 0; k < 64; k++)
            shade[(size_t)fz_int(&in, 0, 65535) % shade_n] =
                fz_table_value(&in);
    }
    /* view */
    for (int k = fz_int(&in, 0, 6); k > 0; k--) {
        vpMatrix4 m;
        FZ_CALL(vpCurrentMatrix(vpc, fz_int(&in, 0, 2)));
        switch (fz_byte(&in) % 6) {
        case 0:
            FZ_CALL(vpRotate(vpc, fz_int(&in, 0, 2), fz_double(&in)));
            break;
        case 1:
            FZ_CALL(vpScale(vpc, fz_double(&in), fz_double(&in),
                            fz_double(&in)));
            break;
        case 2:
            FZ_CALL(vpTranslate(vpc, fz_double(&in), fz_double(&in),
                                fz_double(&in)));
            break;
        case 3:
            for (int q = 0; q < 16; q++)
                m[q / 4][q % 4] = fz_double(&in);
            FZ_CALL(fz_byte(&in) & 1 ? vpSetMatrix(vpc, m)
                                     : vpMultMatrix(vpc, m));
            break;
        case 4:
            FZ_CALL(vpWindow(vpc, VP_PARALLEL, fz_double(&in),
                             fz_double(&in), fz_double(&in), fz_double(&in),
                             fz_double(&in), fz_double(&in)));
            break;
        default:
            FZ_CALL(vpSeti(vpc, VP_CONCAT_MODE, fz_byte(&in) & 1
                                                    ? VP_CONCAT_LEFT
                                                    : VP_CONCAT_RIGHT));
        }
    }
    FZ_CALL(vpSeti(vpc, VP_AXIS_OVERRIDE, fz_int(&in, -1, 2)));
    FZ_CALL(vpSetd(vpc, VP_MAX_RAY_OPACITY, fz_double(&in)));
    FZ_CALL(vpEnable(vpc, VP_DEPTH_CUE, (int)(fz_byte(&in) & 1)));
    FZ_CALL(vpSetDepthCueing(vpc, fz_double(&in), fz_double(&in)));
    FZ_CALL(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, fz_double(&in)));
    FZ_CALL(vpSetd(vpc, VP_STEREO_ANGLE, fz_double(&in)));
    FZ_CALL(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_SEPARATE +
                                            fz_int(&in, 0, 2)));
    FZ_CALL(vpSeti(vpc, VP_STEREO_REPROJECTION, VP_REPROJECT_NEAREST +
                                                    fz_int(&in, 0, 2)));
    FZ_CALL(vpEnable(vpc, VP_VIEW_X_AXIS + fz_int(&in, 0, 2),
                     (int)(fz_byte(&in) & 7) != 0));
    FZ_CALL(vpSeti(vpc, VP_INT_WIDTH_HINT, fz_int(&in, 0, 64)));
    /* threads (0 is refused), shadows, the ray-casting renderer */
    FZ_CALL(vpSeti(vpc, VP_NUM_THREADS, fz_int(&in, 0, 3)));
    if (fz_byte(&in) & 1) {
        shadow = calloc(shade_n, sizeof(float));
        if (shadow == NULL)
            goto out;
        FZ_CALL(vpSetShadowLookupShader(vpc, ch, nm, cf, shade, shade_bytes,
                                        wf, weight, weight_bytes, shadow,
                                        fz_byte(&in) & 7 ? shade_bytes
                                                         : shade_bytes - 4));
        FZ_CALL(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT0 + fz_int(&in, -1, 5)));
        FZ_CALL(vpSeti(vpc, VP_SHADOW_BIAS, fz_int(&in, -1, 8)));
        FZ_CALL(vpSeti(vpc, VP_SHADOW_WIDTH_HINT, fz_int(&in, 0, 64)));
        FZ_CALL(vpEnable(vpc, VP_SHADOW, 1));
        FZ_CALL(vpShadeTable(vpc));
        for (int k = 0; k < 16; k++)
            shadow[(size_t)fz_int(&in, 0, 65535) % shade_n] =
                fz_table_value(&in);
    }
    FZ_CALL(vpSeti(vpc, VP_STEREO_RENDERER, VP_RENDERER_SHEAR_WARP +
                                                fz_int(&in, 0, 1)));
    FZ_CALL(vpSeti(vpc, VP_RAYCAST_METHOD, VP_RAYCAST_POINT +
                                               fz_int(&in, 0, 2)));
    {
        /* steps the replayed corpus can afford under valgrind, and one
         * refused value */
        static const double steps[4] = { 0.5, 1.0, 2.5, -1.0 };
        FZ_CALL(vpSetd(vpc, VP_RAYCAST_STEP, steps[fz_int(&in, 0, 3)]));
    }
    /* image */
    pt = VP_ALPHA + fz_int(&in, 0, 6);
    iw = fz_int(&in, 1, 64);
    ih = fz_int(&in, 1, 64);
    bpp = pt == VP_LUMINANCEA ? 2 : pt == VP_RGB || pt == VP_BGR ? 3
          : pt == VP_RGBA || pt == VP_ABGR ? 4 : 1;
    scan = iw * bpp + fz_int(&in, 0, 3);
    img = malloc((size_t)scan * ih);
    left = malloc((size_t)scan * ih);
    right = malloc((size_t)scan * ih);
    if (img == NULL || left == NULL || right == NULL)
        goto out;
    FZ_CALL(vpSetImage(vpc, img, iw, ih, scan, pt));
#ifdef FZ_ORACLES
    /* the oracles, on 1 thread against 2 or 3 */
    {
        fz_oracle o = { img, iw, ih, scan, bpp, (size_t)scan * ih, 0, 0, 0,
                        { 0 } };
        int ok = 1;
        for (int k = 0; k < 7; k++)
            ok &= (o.buf[k] = malloc(o.n)) != NULL;
        if (ok)
            fz_oracles(vpc, &o, 2 + (int)(size & 1));
        for (int k = 0; k < 7; k++)
            free(o.buf[k]);
    }
#endif
    /* render */
    nv = fz_int(&in, 1, 4);
    for (i = 0; i < nv; i++) {
        switch (fz_byte(&in) % 6) {
        case 5: FZ_CALL(vpRenderRayCast(vpc)); break;
        case 0: FZ_CALL(vpRenderClassifiedVolume(vpc)); break;
        case 1: FZ_CALL(vpRenderStereo(vpc, left, right)); break;
        case 2: FZ_CALL(vpRenderRawVolume(vpc)); break;
        case 3: FZ_CALL(vpBruteForceRender(vpc)); break;
        default: {
            int w = 0, h = 0;
            vpResult r = vpGeti(vpc, VP_INTERMEDIATE_WIDTH, &w);
            fz_result(vpc, r, "vpGeti(VP_INTERMEDIATE_WIDTH)");
            r = vpGeti(vpc, VP_INTERMEDIATE_HEIGHT, &h);
            fz_result(vpc, r, "vpGeti(VP_INTERMEDIATE_HEIGHT)");
            if (w > 0 && h > 0 && w <= 4096 && h <= 4096) {
                unsigned char *ib = malloc((size_t)w * h * 4);
                if (ib != NULL) {
                    FZ_CALL(vpGetImage(vpc, ib, w, h, w * 4,
                                       VP_ALPHA + fz_int(&in, 0, 6),
                                       VP_IMAGE_BUFFER));
                    free(ib);
                }
            }
        }
        }
    }
    /* extraction of a box */
    {
        int x0 = fz_int(&in, 0, xl - 1), x1 = fz_int(&in, x0, xl - 1);
        int y0 = fz_int(&in, 0, yl - 1), y1 = fz_int(&in, y0, yl - 1);
        int z0 = fz_int(&in, 0, zl - 1), z1 = fz_int(&in, z0, zl - 1);
        int field = fz_int(&in, -4, nvf - 1), fsz = 4;
        size_t n = (size_t)(x1 - x0 + 1) * (y1 - y0 + 1) * (z1 - z0 + 1);
        dst = malloc(n * (size_t)fsz);
        if (dst != NULL) {
            if (field >= 0)
                fsz = sizes[field];
            else if (field == VP_COLOR_FIELD)
                fsz = ch;
            else
                fsz = 1;
            FZ_CALL(vpExtract(vpc, VP_RAW_VOLUME + fz_int(&in, 0, 4), x0, y0,
                              z0, x1, y1, z1, field, dst, (int)(n * fsz), fsz,
                              fsz * (x1 - x0 + 1),
                              fsz * (x1 - x0 + 1) * (y1 - y0 + 1)));
        }
    }
    /* resampling through the context's filter */
    {
        int taps = fz_int(&in, 1, 4), phases = 1 << fz_int(&in, 0, 3);
        int dims[2] = { xl, yl }, ddims[2] = { fz_int(&in, 1, 24), yl };
        int ss[2] = { bpv, bpv * xl }, ds[2] = { 1, ddims[0] };
        unsigned char *out = malloc((size_t)ddims[0] * yl * 4);
        for (int k = 0; k < taps * phases; k++)
            filt[k] = fz_table_value(&in);
        FZ_CALL(vpSetFilter(vpc, taps, phases, filt));
        if (out != NULL) {
            ds[0] = 1;
            FZ_CALL(vpResample(vpc, 2, dims, ddims, ss, ds, VP_UCHAR, vox,
                               out));
            free(out);
        }
    }
    if (fz_byte(&in) & 1)
        FZ_CALL(vpTranspose(vpc, fz_int(&in, 0, 2)));
    FZ_CALL(vpRenderClassifiedVolume(vpc));
out:
    vpDestroyContext(vpc);
    free(vox);
    free(scalars);
    for (int p = 0; p < VP_MAX_FIELDS; p++)
        free(ctab[p]);
    free(shade);
    free(weight);
    free(shadow);
    free(img);
    free(left);
    free(right);
    free(dst);
    FZ_CHECK(fz_live == 0, "the library leaked a block");
    fz_live = 0;
    return 0;
}
