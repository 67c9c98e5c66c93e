/*
 * vpdemo.c: render a volume with volpack-stereo and write the image.
 *
 *   vpdemo [-o out.png] [-yaw deg] [-pitch deg] [-n size] [-size pixels]
 *          [-opacity o] [-frames k] [-stereo] [-angle deg] [file.den]
 *
 * Without a file it renders the built-in phantom (examples/phantom.c).  The
 * settings follow the VolPack stereo references (../shared/reference,
 * README.md): 4-byte voxels {normal, density, gradient}, vpVolumeNormals,
 * density and gradient ramps, one material, light 0, depth cueing,
 * VP_MAX_RAY_OPACITY 0.95, VP_CONCAT_LEFT, MODEL = Ry(yaw) then Rx(pitch).
 *
 * -stereo renders the two eyes with vpRenderStereo (VP_STEREO_ANGLE) and
 * writes OUT_left, OUT_right, OUT_sbs (left | right, for parallel viewing)
 * and OUT_anaglyph (red = left eye, cyan = right eye) next to OUT.
 *
 * The image file format follows the extension of -o (anything OpenImageIO
 * writes: .png .tif .exr .ppm .pgm .jpg ...).  Times are the median of
 * -frames renders after one untimed warm-up render.
 *
 * It also builds against the original VolPack 1.0 header (mono only).
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "volpack.h"
#include "phantom.h"
#include "vp_image.h"

/* the voxel of VolPack's example programs */
typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

#define NORMAL_FIELD   0
#define DENSITY_FIELD  1
#define GRADIENT_FIELD 2

typedef struct {
    const char *out;
    const char *den;
    double yaw, pitch, opacity, angle;
    int n, size, frames, stereo;
} Options;

typedef struct {
    vpContext *vpc;
    Voxel *voxels;
    unsigned char *scalars;
    int xlen, ylen, zlen;
    float density_ramp[VP_SCALAR_MAX + 1];
    float gradient_ramp[VP_GRAD_MAX + 1];
    float shade_table[VP_NORM_MAX + 1];
} Scene;

static void usage(FILE *f)
{
    fprintf(f,
        "usage: vpdemo [options] [file.den]\n"
        "  -o PATH       output image (default vpdemo.png; format by extension)\n"
        "  -yaw DEG      rotation about y (default 30)\n"
        "  -pitch DEG    rotation about x, after the yaw (default -15)\n"
        "  -n SIZE       edge of the built-in phantom (default %d)\n"
        "  -size PIXELS  image width and height (default 256)\n"
        "  -opacity O    maximum voxel opacity of the classifier (default 1)\n"
        "  -frames K     renders to time, median reported (default 5)\n"
        "  -stereo       render a stereo pair with vpRenderStereo\n"
        "  -angle DEG    stereo angle between the eyes (default 2)\n"
        "  -h            this help\n",
        PHANTOM_DEFAULT_SIZE);
}

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec / 1e6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(*v), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static int parse_double(const char *s, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    char *end;
    long v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || v < lo || v > hi)
        return -1;
    *out = (int)v;
    return 0;
}

static int parse_args(int argc, char **argv, Options *o)
{
    int i;
    o->out = "vpdemo.png";
    o->den = NULL;
    o->yaw = 30.0;
    o->pitch = -15.0;
    o->opacity = 1.0;
    o->angle = 2.0;
    o->n = PHANTOM_DEFAULT_SIZE;
    o->size = 256;
    o->frames = 5;
    o->stereo = 0;
    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *v;
        int bad = 0;
        if (!strcmp(a, "-h") || !strcmp(a, "-help") || !strcmp(a, "--help")) {
            usage(stdout);
            exit(0);
        }
        if (!strcmp(a, "-stereo")) {
            o->stereo = 1;
            continue;
        }
        if (a[0] != '-' || a[1] == '\0') {
            if (o->den != NULL) {
                fprintf(stderr, "vpdemo: more than one volume file given\n");
                return -1;
            }
            o->den = a;
            continue;
        }
        if (strcmp(a, "-o") && strcmp(a, "-yaw") && strcmp(a, "-pitch") &&
            strcmp(a, "-opacity") && strcmp(a, "-angle") &&
            strcmp(a, "-n") && strcmp(a, "-size") && strcmp(a, "-frames")) {
            fprintf(stderr, "vpdemo: unknown option %s\n", a);
            usage(stderr);
            return -1;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, "vpdemo: %s needs a value\n", a);
            return -1;
        }
        v = argv[++i];
        if (!strcmp(a, "-o"))
            o->out = v;
        else if (!strcmp(a, "-yaw"))
            bad = parse_double(v, &o->yaw);
        else if (!strcmp(a, "-pitch"))
            bad = parse_double(v, &o->pitch);
        else if (!strcmp(a, "-opacity"))
            bad = parse_double(v, &o->opacity) || o->opacity <= 0.0 ||
                  o->opacity > 1.0;
        else if (!strcmp(a, "-angle"))
            bad = parse_double(v, &o->angle);
        else if (!strcmp(a, "-n"))
            bad = parse_int(v, 4, 512, &o->n);
        else if (!strcmp(a, "-size"))
            bad = parse_int(v, 8, 8192, &o->size);
        else
            bad = parse_int(v, 1, 10000, &o->frames);
        if (bad) {
            fprintf(stderr, "vpdemo: bad value for %s: %s\n", a, v);
            return -1;
        }
    }
    return 0;
}

/* A progress bar for the long steps (VP_STATUS_FUNC), on a terminal only
 * so that logs and pipes stay clean; the client data names the step. */
static void progress_bar(double fraction, void *client)
{
    const char *step = client != NULL ? client : "";
    int width = 40, done = (int)(fraction * width + 0.5);

    if (done < 0) done = 0;
    if (done > width) done = width;
    fprintf(stderr, "\r%-9s [%.*s%*s] %3d%%", step, done,
            "########################################", width - done, "",
            (int)(fraction * 100.0 + 0.5));
    if (fraction >= 1.0)
        fputs("\r\033[K", stderr);    /* done: clear the line */
    fflush(stderr);
}

/* Reports a failed VolPack call; returns 1 if it failed. */
static int failed(vpResult r, const char *what)
{
    if (r == VP_OK)
        return 0;
    fprintf(stderr, "vpdemo: %s: %s\n", what, vpGetErrorString(r));
    return 1;
}

#define CHECK(call) do { if (failed((call), #call)) return -1; } while (0)

/* Builds the context, the classified volume and the shading table. */
static int scene_setup(Scene *s, const Options *o)
{
    int density_x[] = { 0, 24, 255 };
    float density_y[] = { 0.0f, (float)o->opacity, (float)o->opacity };
    int gradient_x[] = { 0, 5, 20, 221 };
    float gradient_y[] = { 0.0f, 0.0f, 1.0f, 1.0f };
    size_t count = (size_t)s->xlen * (size_t)s->ylen * (size_t)s->zlen;
    double t0;
    vpContext *vpc;

    s->voxels = malloc(count * sizeof(Voxel));
    if (s->voxels == NULL) {
        fprintf(stderr, "vpdemo: out of memory\n");
        return -1;
    }
    vpc = s->vpc = vpCreateContext();
    if (vpc == NULL) {
        fprintf(stderr, "vpdemo: vpCreateContext failed\n");
        return -1;
    }

    /* the volume and its voxel layout */
    CHECK(vpSetVolumeSize(vpc, s->xlen, s->ylen, s->zlen));
    CHECK(vpSetVoxelSize(vpc, (int)sizeof(Voxel), 3, 1, 2));
    CHECK(vpSetVoxelField(vpc, NORMAL_FIELD, (int)sizeof(short),
                          (int)offsetof(Voxel, normal), VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, DENSITY_FIELD, 1,
                          (int)offsetof(Voxel, density), VP_SCALAR_MAX));
    CHECK(vpSetVoxelField(vpc, GRADIENT_FIELD, 1,
                          (int)offsetof(Voxel, gradient), VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, s->voxels, (int)(count * sizeof(Voxel)),
                         (int)sizeof(Voxel), (int)sizeof(Voxel) * s->xlen,
                         (int)sizeof(Voxel) * s->xlen * s->ylen));
    if (isatty(STDERR_FILENO))
        CHECK(vpSetCallback(vpc, VP_STATUS_FUNC, (void *)progress_bar));
    CHECK(vpSetClientData(vpc, (void *)"normals"));
    t0 = now_ms();
    CHECK(vpVolumeNormals(vpc, s->scalars, (int)count, DENSITY_FIELD,
                          GRADIENT_FIELD, NORMAL_FIELD));
    printf("normals:  %.1f ms\n", now_ms() - t0);

    /* classification: opacity = density ramp * gradient ramp */
    CHECK(vpRamp(s->density_ramp, (int)sizeof(float), 3, density_x,
                 density_y));
    CHECK(vpRamp(s->gradient_ramp, (int)sizeof(float), 4, gradient_x,
                 gradient_y));
    CHECK(vpSetClassifierTable(vpc, 0, DENSITY_FIELD, s->density_ramp,
                               (int)sizeof(s->density_ramp)));
    CHECK(vpSetClassifierTable(vpc, 1, GRADIENT_FIELD, s->gradient_ramp,
                               (int)sizeof(s->gradient_ramp)));
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05 * o->opacity));
    CHECK(vpSetClientData(vpc, (void *)"classify"));
    t0 = now_ms();
    CHECK(vpClassifyVolume(vpc));
    printf("classify: %.1f ms\n", now_ms() - t0);
    CHECK(vpSetClientData(vpc, (void *)"render"));

    /* shading: one material, light 0, depth cueing; the light is set
     * while MODEL is still the identity */
    CHECK(vpSetLookupShader(vpc, 1, 1, NORMAL_FIELD, s->shade_table,
                            (int)sizeof(s->shade_table), 0, NULL, 0));
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                        0.18, 0.18, 0.18));
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                        0.35, 0.35, 0.35));
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                        0.39, 0.39, 0.39));
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                        10.0, 0.0, 0.0));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    CHECK(vpEnable(vpc, VP_LIGHT0, 1));
    CHECK(vpSetDepthCueing(vpc, 1.4, 1.5));
    CHECK(vpEnable(vpc, VP_DEPTH_CUE, 1));
    CHECK(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95));

    /* the view */
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    CHECK(vpCurrentMatrix(vpc, VP_VIEW));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_Y_AXIS, o->yaw));
    CHECK(vpRotate(vpc, VP_X_AXIS, o->pitch));
    CHECK(vpShadeTable(vpc));
    return 0;
}

static void scene_free(Scene *s)
{
    if (s->vpc)
        vpDestroyContext(s->vpc);
    free(s->voxels);
    free(s->scalars);
}

static int write_image(const char *path, int w, int h, int channels,
                       const unsigned char *px)
{
    char err[512];
    if (vp_image_write(path, w, h, channels, px, 0, err, (int)sizeof(err))) {
        fprintf(stderr, "vpdemo: cannot write %s: %s\n", path, err);
        return -1;
    }
    printf("wrote %s (%dx%d, %d channel%s)\n", path, w, h, channels,
           channels > 1 ? "s" : "");
    return 0;
}

/* Times frames renders of the mono image (after one warm-up). */
static int render_mono(Scene *s, const Options *o, double *ms)
{
    double *t = malloc((size_t)o->frames * sizeof(double));
    double t0, first;
    int f;
    if (t == NULL) {
        fprintf(stderr, "vpdemo: out of memory\n");
        return -1;
    }
    t0 = now_ms();
    if (failed(vpRenderClassifiedVolume(s->vpc), "vpRenderClassifiedVolume")) {
        free(t);
        return -1;
    }
    first = now_ms() - t0;
    for (f = 0; f < o->frames; f++) {
        t0 = now_ms();
        if (failed(vpRenderClassifiedVolume(s->vpc),
                   "vpRenderClassifiedVolume")) {
            free(t);
            return -1;
        }
        t[f] = now_ms() - t0;
    }
    *ms = median(t, o->frames);
    printf("mono:     %.3f ms/frame (median of %d; first frame %.3f ms)\n",
           *ms, o->frames, first);
    free(t);
    return 0;
}

#ifdef VP_STEREO_ANGLE
/* "dir/name.ext" -> "dir/name<suffix>.ext" in a malloc()ed string */
static char *suffixed(const char *path, const char *suffix)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t stem, len;
    char *r;
    if (dot == NULL || dot == base)
        dot = path + strlen(path);
    stem = (size_t)(dot - path);
    len = strlen(path) + strlen(suffix) + 1;
    r = malloc(len);
    if (r == NULL)
        return NULL;
    memcpy(r, path, stem);
    snprintf(r + stem, len - stem, "%s%s", suffix, dot);
    return r;
}

static int write_suffixed(const char *out, const char *suffix, int w, int h,
                          int channels, const unsigned char *px)
{
    char *path = suffixed(out, suffix);
    int r;
    if (path == NULL) {
        fprintf(stderr, "vpdemo: out of memory\n");
        return -1;
    }
    r = write_image(path, w, h, channels, px);
    free(path);
    return r;
}

static int render_stereo(Scene *s, const Options *o, double mono_ms)
{
    int w = o->size, h = o->size, f, rc = -1;
    size_t npix = (size_t)w * (size_t)h;
    unsigned char *left = malloc(npix), *right = malloc(npix);
    unsigned char *sbs = malloc(2 * npix), *ana = malloc(3 * npix);
    double *t = malloc((size_t)o->frames * sizeof(double));
    double t0, first, ms;
    int policy = 0;
    size_t i;
    int y;

    if (!left || !right || !sbs || !ana || !t) {
        fprintf(stderr, "vpdemo: out of memory\n");
        goto done;
    }
    if (failed(vpSetd(s->vpc, VP_STEREO_ANGLE, o->angle),
               "vpSetd(VP_STEREO_ANGLE)"))
        goto done;
    t0 = now_ms();
    if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
        goto done;
    first = now_ms() - t0;
    for (f = 0; f < o->frames; f++) {
        t0 = now_ms();
        if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
            goto done;
        t[f] = now_ms() - t0;
    }
    ms = median(t, o->frames);
    printf("stereo:   %.3f ms/pair (median of %d; first pair %.3f ms), "
           "%.2fx one mono frame, angle %g deg\n",
           ms, o->frames, first, mono_ms > 0.0 ? ms / mono_ms : 0.0,
           o->angle);
    {
        /* V = 1 - (T_pair - T_left) / T_right, He and Kaufman's timesaving,
         * with each eye timed alone as vpRenderClassifiedVolume after
         * VIEW = Ry(+-a/2) VIEW */
        double te[2] = { 0.0, 0.0 };
        void *saved = NULL;
        vpMatrix4 view;
        int eye, cur = VP_MODEL, concat = VP_CONCAT_RIGHT;
        if (vpGetp(s->vpc, VP_IMAGE, &saved) == VP_OK &&
            vpGetMatrix(s->vpc, VP_VIEW, view) == VP_OK &&
            vpGeti(s->vpc, VP_CURRENT_MATRIX, &cur) == VP_OK &&
            vpGeti(s->vpc, VP_CONCAT_MODE, &concat) == VP_OK) {
            for (eye = 0; eye < 2; eye++) {
                vpCurrentMatrix(s->vpc, VP_VIEW);
                vpSeti(s->vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
                vpRotate(s->vpc, VP_Y_AXIS, eye == 0 ? 0.5 * o->angle
                                                     : -0.5 * o->angle);
                vpSetImage(s->vpc, eye == 0 ? left : right, w, h, w,
                           VP_LUMINANCE);
                for (f = 0; f < o->frames; f++) {
                    t0 = now_ms();
                    if (failed(vpRenderClassifiedVolume(s->vpc),
                               "vpRenderClassifiedVolume"))
                        goto done;
                    t[f] = now_ms() - t0;
                }
                te[eye] = median(t, o->frames);
                vpSetMatrix(s->vpc, view);
            }
            vpSeti(s->vpc, VP_CONCAT_MODE, concat);
            vpCurrentMatrix(s->vpc, cur);
            vpSetImage(s->vpc, saved, w, h, w, VP_LUMINANCE);
            if (te[1] > 0.0)
                printf("stereo:   left eye alone %.3f ms, right eye alone "
                       "%.3f ms: timesaving V = %.2f\n", te[0], te[1],
                       1.0 - (ms - te[0]) / te[1]);
            /* the images written are the pair's */
            if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
                goto done;
        }
    }
    if (vpGeti(s->vpc, VP_STEREO_AXIS_POLICY, &policy) == VP_OK)
        printf("stereo:   %s\n",
               policy == VP_STEREO_SHARED_AXIS ? "both eyes on one principal axis"
               : policy == VP_STEREO_FELL_BACK ? "eyes on different axes: two exact renders"
               : "axis policy not reported");

    for (y = 0; y < h; y++) {
        memcpy(sbs + (size_t)y * 2 * w, left + (size_t)y * w, (size_t)w);
        memcpy(sbs + (size_t)y * 2 * w + w, right + (size_t)y * w,
               (size_t)w);
    }
    for (i = 0; i < npix; i++) {
        ana[3 * i + 0] = left[i];
        ana[3 * i + 1] = right[i];
        ana[3 * i + 2] = right[i];
    }
    if (write_suffixed(o->out, "_left", w, h, 1, left) ||
        write_suffixed(o->out, "_right", w, h, 1, right) ||
        write_suffixed(o->out, "_sbs", 2 * w, h, 1, sbs) ||
        write_suffixed(o->out, "_anaglyph", w, h, 3, ana))
        goto done;
    rc = 0;
done:
    free(left);
    free(right);
    free(sbs);
    free(ana);
    free(t);
    return rc;
}
#endif

int main(int argc, char **argv)
{
    Options o;
    Scene s;
    unsigned char *image = NULL;
    double mono_ms = 0.0;
    int rc = 1;

    setvbuf(stdout, NULL, _IOLBF, 0);   /* keep stdout and stderr in order */
    memset(&s, 0, sizeof(s));
    if (parse_args(argc, argv, &o))
        return 1;

    if (o.den) {
        s.scalars = den_load(o.den, &s.xlen, &s.ylen, &s.zlen);
        if (s.scalars == NULL) {
            fprintf(stderr, "vpdemo: cannot read %s as a .den volume\n",
                    o.den);
            return 1;
        }
        printf("volume:   %s, %dx%dx%d\n", o.den, s.xlen, s.ylen, s.zlen);
    } else {
        s.scalars = phantom_make(o.n, &s.xlen, &s.ylen, &s.zlen);
        if (s.scalars == NULL) {
            fprintf(stderr, "vpdemo: cannot make a %d^3 phantom\n", o.n);
            return 1;
        }
        printf("volume:   built-in phantom, %dx%dx%d\n", s.xlen, s.ylen,
               s.zlen);
    }
    printf("view:     yaw %g, pitch %g, image %dx%d, opacity %g\n", o.yaw,
           o.pitch, o.size, o.size, o.opacity);

    image = calloc((size_t)o.size * (size_t)o.size, 1);
    if (image == NULL) {
        fprintf(stderr, "vpdemo: out of memory\n");
        goto done;
    }
    if (scene_setup(&s, &o))
        goto done;
    if (failed(vpSetImage(s.vpc, image, o.size, o.size, o.size, VP_LUMINANCE),
               "vpSetImage"))
        goto done;
    if (render_mono(&s, &o, &mono_ms))
        goto done;

    if (o.stereo) {
#ifdef VP_STEREO_ANGLE
        if (render_stereo(&s, &o, mono_ms))
            goto done;
#else
        fprintf(stderr, "vpdemo: built against a VolPack without "
                        "vpRenderStereo\n");
        goto done;
#endif
    } else if (write_image(o.out, o.size, o.size, 1, image)) {
        goto done;
    }
    rc = 0;
done:
    scene_free(&s);
    free(image);
    return rc;
}
