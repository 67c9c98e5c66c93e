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
#include "scene.h"
#include "vp_image.h"

typedef struct {
    const char *out;
    const char *den;
    double yaw, pitch, opacity, angle;
    int n, size, frames, stereo;
    const char *reproj;         /* -reproj, or NULL: the library default */
} Options;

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
        "  -reproj HOW   stereo re-projection: nearest (default), linear or\n"
        "                subpixel\n"
        "  -h            this help\n",
        PHANTOM_DEFAULT_SIZE);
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
    o->reproj = NULL;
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
            strcmp(a, "-n") && strcmp(a, "-size") && strcmp(a, "-frames") &&
            strcmp(a, "-reproj")) {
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
        else if (!strcmp(a, "-reproj")) {
            o->reproj = v;
            bad = strcmp(v, "nearest") && strcmp(v, "linear") &&
                  strcmp(v, "subpixel");
        }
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
/* a scene.c step: the failing call is in s->step */
#define SCENE(call) \
    do { vpResult r_ = (call); if (failed(r_, s->step)) return -1; } \
    while (0)

/* Builds the context, the classified volume and the shading table: the
 * reference scene of scene.h with opacity o->opacity and the view of o. */
static int scene_setup(RefScene *s, const Options *o)
{
    double t0;
    vpContext *vpc;

    vpc = s->vpc = vpCreateContext();
    if (vpc == NULL) {
        fprintf(stderr, "vpdemo: vpCreateContext failed\n");
        return -1;
    }
    if (isatty(STDERR_FILENO))
        CHECK(vpSetCallback(vpc, VP_STATUS_FUNC, (void *)progress_bar));
    CHECK(vpSetClientData(vpc, (void *)"normals"));

    /* the volume and its voxel layout (one shade field: the normal) */
    SCENE(ref_layout(s, 1));
    t0 = ref_now_ms();
    SCENE(ref_normals(s));
    printf("normals:  %.1f ms\n", ref_now_ms() - t0);

    /* classification: opacity = density ramp * gradient ramp */
    SCENE(ref_classifier(s, o->opacity));
    CHECK(vpSetClientData(vpc, (void *)"classify"));
    t0 = ref_now_ms();
    CHECK(vpClassifyVolume(vpc));
    printf("classify: %.1f ms\n", ref_now_ms() - t0);
    CHECK(vpSetClientData(vpc, (void *)"render"));

    /* shading and the view; the light is set while MODEL is still the
     * identity */
    SCENE(ref_shading(s));
    SCENE(ref_view(s));
    CHECK(vpCurrentMatrix(vpc, VP_VIEW));
    CHECK(vpIdentityMatrix(vpc));
    SCENE(ref_model(s, o->yaw, o->pitch));
    CHECK(vpShadeTable(vpc));
    return 0;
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
static int render_mono(RefScene *s, const Options *o, double *ms)
{
    double *t = malloc((size_t)o->frames * sizeof(double));
    double t0, first;
    int f;
    if (t == NULL) {
        fprintf(stderr, "vpdemo: out of memory\n");
        return -1;
    }
    t0 = ref_now_ms();
    if (failed(vpRenderClassifiedVolume(s->vpc), "vpRenderClassifiedVolume")) {
        free(t);
        return -1;
    }
    first = ref_now_ms() - t0;
    for (f = 0; f < o->frames; f++) {
        t0 = ref_now_ms();
        if (failed(vpRenderClassifiedVolume(s->vpc),
                   "vpRenderClassifiedVolume")) {
            free(t);
            return -1;
        }
        t[f] = ref_now_ms() - t0;
    }
    *ms = ref_median(t, o->frames);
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

static int render_stereo(RefScene *s, const Options *o, double mono_ms)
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
    if (o->reproj != NULL &&
        failed(vpSeti(s->vpc, VP_STEREO_REPROJECTION,
                      !strcmp(o->reproj, "linear")     ? VP_REPROJECT_LINEAR
                      : !strcmp(o->reproj, "subpixel") ? VP_REPROJECT_SUBPIXEL
                                                       : VP_REPROJECT_NEAREST),
               "vpSeti(VP_STEREO_REPROJECTION)"))
        goto done;
    t0 = ref_now_ms();
    if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
        goto done;
    first = ref_now_ms() - t0;
    for (f = 0; f < o->frames; f++) {
        t0 = ref_now_ms();
        if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
            goto done;
        t[f] = ref_now_ms() - t0;
    }
    ms = ref_median(t, o->frames);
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
                    t0 = ref_now_ms();
                    if (failed(vpRenderClassifiedVolume(s->vpc),
                               "vpRenderClassifiedVolume"))
                        goto done;
                    t[f] = ref_now_ms() - t0;
                }
                te[eye] = ref_median(t, o->frames);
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
    RefScene s;
    unsigned char *image = NULL;
    double mono_ms = 0.0;
    int rc = 1;

    setvbuf(stdout, NULL, _IOLBF, 0);   /* keep stdout and stderr in order */
    memset(&s, 0, sizeof(s));
    if (parse_args(argc, argv, &o))
        return 1;

    if (o.den) {
        if (ref_load(&s, o.den, 0) != 0) {
            fprintf(stderr, "vpdemo: cannot read %s as a .den volume\n",
                    o.den);
            return 1;
        }
        printf("volume:   %s, %dx%dx%d\n", o.den, s.xlen, s.ylen, s.zlen);
    } else {
        if (ref_load(&s, NULL, o.n) != 0) {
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
    ref_free(&s);
    free(image);
    return rc;
}
