/*
 * vpstereo.c: render a volume to a stereo pair with vpRenderStereo and
 * write the left and right images, the two side by side and a red-cyan
 * anaglyph, in any format OpenImageIO writes.  The manual is
 * doc/vpstereo.1; "vpstereo -h" lists the options.
 *
 * Inputs: the built-in phantom (examples/phantom.c) when no file is
 * given; a .den file (examples/phantom.c reads it); a raw 8- or 16-bit
 * volume whose sizes are given with -raw; VolPack's own files: a raw
 * volume (.rv, vpLoadRawVolume), a classified volume (.cv,
 * vpLoadClassifiedVolume), and a context (.vpc, vpLoadContext) that goes
 * with a .rv or .cv.  VolPack's files are recognised by their magic
 * number, whatever their name.
 *
 * The scene is the reference scene of scene.h (VolPack's example voxel
 * {normal, density, gradient}, vpVolumeNormals, density and gradient
 * opacity ramps, one material, light 0, depth cueing, VP_MAX_RAY_OPACITY
 * 0.95, MODEL = Ry(yaw) then Rx(pitch)); a .vpc context replaces the
 * classification, shading and view with its own.
 *
 * The times are medians of -frames renders after one untimed warm-up.
 * Each eye is also rendered alone with vpRenderClassifiedVolume (VIEW =
 * Ry(+-angle/2) VIEW, as vpRenderStereo places the eyes) to give He and
 * Kaufman's timesaving V = 1 - (T_pair - T_left) / T_right.
 *
 * Exit status: 0 success, 1 a file that cannot be read or written or a
 * failed VolPack call, 2 a bad command line.
 */
#define _POSIX_C_SOURCE 200809L
#ifdef HAVE_CONFIG_H
#include "config.h"
#endif

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "volpack.h"
#include "phantom.h"
#include "scene.h"
#include "vp_image.h"

#ifndef PACKAGE_VERSION
#define PACKAGE_VERSION "unknown"
#endif

#define PROG "vpstereo"
#define EXIT_USAGE 2

#define MAX_RAMP 32             /* points of an opacity ramp */
#define MAX_SAVE 8              /* -save files */
#define MAX_IMAGE 8192          /* image width or height */

/* the images written (-write) */
#define OUT_LEFT     1u
#define OUT_RIGHT    2u
#define OUT_SBS      4u
#define OUT_ANAGLYPH 8u
#define OUT_ALL      15u

typedef struct {
    int n;
    int x[MAX_RAMP];
    float y[MAX_RAMP];
} Ramp;

typedef struct {
    const char *out;
    const char *files[2];
    int nfiles;
    double yaw, pitch, opacity, angle;
    int view_given, class_given, size_given;
    int n, width, height, frames, threads;
    int mode, reproj;
    /* -raw: a headerless volume */
    int raw, raw_dims[3], raw_bits, raw_big;
    long long raw_offset;
    int window_given;
    long window[2];
    int field;                  /* -field: the .rv field, -1 automatic */
    Ramp dramp, gramp;
    unsigned outputs;
    const char *save[MAX_SAVE];
    int nsave;
    int verbose, quiet;
} Options;

/* what the positional files are */
enum { K_OTHER, K_RV, K_CV, K_VPC, K_VPC_SWAPPED, K_OCT };

static int quiet;

static void info(const char *fmt, ...)
    __attribute__((format(printf, 1, 2)));
static void info(const char *fmt, ...)
{
    va_list ap;
    if (quiet)
        return;
    va_start(ap, fmt);
    vprintf(fmt, ap);
    va_end(ap);
}

static void usage(FILE *f)
{
    fprintf(f,
"usage: vpstereo [options] [volume-file] [context.vpc]\n"
"Renders a stereo pair of a volume (the built-in phantom without a file).\n"
"Input:\n"
"  FILE            .den, .rv, .cv (VolPack files are recognised by content);\n"
"                  a .vpc context goes with a .rv or .cv file\n"
"  -raw XxYxZ      FILE is a headerless volume of these sizes (x fastest)\n"
"  -bits 8|16      bits per raw voxel (default 8)\n"
"  -endian little|big  byte order of 16-bit raw voxels (default little)\n"
"  -offset BYTES   bytes to skip at the start of a raw file (default 0)\n"
"  -window LO,HI   16-bit values mapped to 0..255 (default: the data range)\n"
"  -field N        the field of a .rv file used as density (default: auto)\n"
"  -n SIZE         edge of the built-in phantom (default %d)\n"
"View and classification:\n"
"  -yaw DEG        rotation about y (default 30)\n"
"  -pitch DEG      rotation about x, after the yaw (default -15)\n"
"  -size N|WxH     image size in pixels (default 256)\n"
"  -opacity O      maximum opacity of the density ramp, 0 < O <= 1 (default 1)\n"
"  -ramp X:Y,...   density -> opacity ramp, X 0..255 (default 0:0,24:1,255:1)\n"
"  -gramp X:Y,...  gradient -> opacity factor, X 0..%d\n"
"                  (default 0:0,5:0,20:1,%d:1)\n"
"Stereo:\n"
"  -angle DEG      angle between the eyes, 0..%g (default 2)\n"
"  -mode M         separate, left (default) or middle\n"
"  -reproj R       nearest (default), linear or subpixel\n"
"Output:\n"
"  -o PATH         output (default vpstereo.png; the format follows the\n"
"                  extension); PATH_left, _right, _sbs, _anaglyph are written\n"
"  -write LIST     which of left,right,sbs,anaglyph (default all); with one,\n"
"                  it is written to PATH itself\n"
"  -save FILE      also store the volume or context: .rv, .cv or .vpc\n"
"                  (may be repeated)\n"
"Running:\n"
"  -threads N      VP_NUM_THREADS, 1..%d (default 1)\n"
"  -frames K       timed renders, median reported; 0: no timing (default 5)\n"
"  -v              progress on stderr even when it is not a terminal\n"
"  -q              no progress and no report on stdout\n"
"  -h, -version    this help; the version\n"
"Exit status: 0 success, 1 bad file or failed render or write, 2 bad usage.\n",
        PHANTOM_DEFAULT_SIZE, VP_GRAD_MAX, VP_GRAD_MAX, VP_STEREO_ANGLE_MAX,
        VP_MAX_THREADS);
}

/* ------------------------------------------------------------------ */
/* command line */

static int parse_double(const char *s, double *out)
{
    char *end;
    double v;
    errno = 0;
    v = strtod(s, &end);
    if (end == s || *end != '\0' || errno != 0 || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

static int parse_long(const char *s, long lo, long hi, long *out)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (end == s || *end != '\0' || errno != 0 || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int parse_int(const char *s, int lo, int hi, int *out)
{
    long v;
    if (parse_long(s, lo, hi, &v))
        return -1;
    *out = (int)v;
    return 0;
}

/* "AxBxC..." with count numbers in lo..hi */
static int parse_dims(const char *s, int count, int lo, int hi, int *out)
{
    char buf[128], *p, *tok, *save = NULL;
    int i = 0;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    for (p = buf; (tok = strtok_r(p, "xX", &save)) != NULL; p = NULL) {
        if (i >= count || parse_int(tok, lo, hi, &out[i]))
            return -1;
        i++;
    }
    return i == count && s[0] != 'x' && s[strlen(s) - 1] != 'x' &&
           strstr(s, "xx") == NULL ? 0 : -1;
}

/* "X:Y,X:Y,...": X increasing integers in 0..xmax, Y in 0..1.  The ramp
 * is extended to X = 0 and X = xmax with its end values. */
static int parse_ramp(const char *s, int xmax, Ramp *r)
{
    char buf[1024], *p, *tok, *save = NULL;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    r->n = 0;
    for (p = buf; (tok = strtok_r(p, ",", &save)) != NULL; p = NULL) {
        char *colon = strchr(tok, ':');
        double y;
        long x;
        if (colon == NULL || r->n >= MAX_RAMP - 2)
            return -1;
        *colon = '\0';
        if (parse_long(tok, 0, xmax, &x) || parse_double(colon + 1, &y) ||
            y < 0.0 || y > 1.0)
            return -1;
        if (r->n > 0 && x <= r->x[r->n - 1])
            return -1;
        if (r->n == 0 && x > 0) {       /* flat down to 0 */
            r->x[0] = 0;
            r->y[0] = (float)y;
            r->n = 1;
        }
        r->x[r->n] = (int)x;
        r->y[r->n] = (float)y;
        r->n++;
    }
    if (r->n == 0)
        return -1;
    if (r->x[r->n - 1] < xmax) {        /* flat up to xmax */
        r->x[r->n] = xmax;
        r->y[r->n] = r->y[r->n - 1];
        r->n++;
    }
    if (r->n == 1) {                    /* the single point 0 == xmax */
        return -1;
    }
    return 0;
}

static int parse_outputs(const char *s, unsigned *out)
{
    char buf[256], *p, *tok, *save = NULL;
    unsigned m = 0;
    if (strlen(s) >= sizeof buf)
        return -1;
    strcpy(buf, s);
    for (p = buf; (tok = strtok_r(p, ",", &save)) != NULL; p = NULL) {
        if (!strcmp(tok, "left")) m |= OUT_LEFT;
        else if (!strcmp(tok, "right")) m |= OUT_RIGHT;
        else if (!strcmp(tok, "sbs")) m |= OUT_SBS;
        else if (!strcmp(tok, "anaglyph")) m |= OUT_ANAGLYPH;
        else if (!strcmp(tok, "all")) m |= OUT_ALL;
        else return -1;
    }
    if (m == 0)
        return -1;
    *out = m;
    return 0;
}

/* the extension of path, without the dot ("" if none) */
static const char *extension(const char *path)
{
    const char *slash = strrchr(path, '/');
    const char *base = slash ? slash + 1 : path;
    const char *dot = strrchr(base, '.');
    return dot == NULL || dot == base ? "" : dot + 1;
}

static int save_kind(const char *path)
{
    const char *e = extension(path);
    return !strcmp(e, "rv") ? K_RV : !strcmp(e, "cv") ? K_CV
         : !strcmp(e, "vpc") ? K_VPC : K_OTHER;
}

/* the words of -mode, -reproj and -endian and their values */
typedef struct {
    const char *name;
    int value;
} Keyword;

static const Keyword mode_names[] = {
    { "separate", VP_STEREO_SEPARATE }, { "left", VP_STEREO_LEFT_EYE },
    { "middle", VP_STEREO_MIDDLE_EYE }, { NULL, 0 }
};
static const Keyword reproj_names[] = {
    { "nearest", VP_REPROJECT_NEAREST }, { "linear", VP_REPROJECT_LINEAR },
    { "subpixel", VP_REPROJECT_SUBPIXEL }, { NULL, 0 }
};
static const Keyword endian_names[] = {
    { "little", 0 }, { "big", 1 }, { NULL, 0 }
};

static int keyword(const char *v, const Keyword *k, int *out)
{
    for (; k->name != NULL; k++)
        if (!strcmp(v, k->name)) {
            *out = k->value;
            return 0;
        }
    return -1;
}

static const char *name_of(const Keyword *k, int value)
{
    for (; k->name != NULL; k++)
        if (k->value == value)
            return k->name;
    return "?";
}

/* the options that take a value */
static const char *const valued[] = {
    "-o", "-yaw", "-pitch", "-opacity", "-angle", "-n", "-size", "-frames",
    "-reproj", "-mode", "-threads", "-raw", "-bits", "-endian", "-offset",
    "-window", "-field", "-ramp", "-gramp", "-write", "-save", NULL
};

static int bad_value(const char *opt, const char *v, const char *why)
{
    fprintf(stderr, PROG ": bad value for %s: '%s' (%s)\n", opt, v, why);
    return -1;
}

/* 0 to go on, 1 to exit with success (-h, -version), -1 on error */
static int parse_args(int argc, char **argv, Options *o)
{
    char gbuf[64];
    int i, k;

    memset(o, 0, sizeof *o);
    o->out = "vpstereo.png";
    o->yaw = 30.0;
    o->pitch = -15.0;
    o->opacity = 1.0;
    o->angle = 2.0;
    o->n = PHANTOM_DEFAULT_SIZE;
    o->width = o->height = 256;
    o->frames = 5;
    o->threads = 1;
    o->mode = VP_STEREO_LEFT_EYE;
    o->reproj = VP_REPROJECT_NEAREST;
    o->raw_bits = 8;
    o->field = -1;
    o->outputs = OUT_ALL;
    parse_ramp("0:0,24:1,255:1", 255, &o->dramp);
    snprintf(gbuf, sizeof gbuf, "0:0,5:0,20:1,%d:1", VP_GRAD_MAX);
    parse_ramp(gbuf, VP_GRAD_MAX, &o->gramp);

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        char opt[32];

        if (a[0] != '-' || a[1] == '\0') {
            if (o->nfiles >= 2) {
                fprintf(stderr, PROG ": too many files: %s (at most a volume "
                        "and a .vpc context)\n", a);
                return -1;
            }
            o->files[o->nfiles++] = a;
            continue;
        }
        /* --name is accepted for -name */
        if (a[1] == '-' && a[2] != '\0')
            a++;
        if (!strcmp(a, "-h") || !strcmp(a, "-help")) {
            usage(stdout);
            return 1;
        }
        if (!strcmp(a, "-version")) {
            printf(PROG " (volpack-stereo) %s\n", PACKAGE_VERSION);
            return 1;
        }
        if (!strcmp(a, "-v")) {
            o->verbose = 1;
            continue;
        }
        if (!strcmp(a, "-q")) {
            o->quiet = 1;
            continue;
        }
        for (k = 0; valued[k] != NULL && strcmp(valued[k], a); k++)
            ;
        if (valued[k] == NULL) {
            fprintf(stderr, PROG ": unknown option %s (vpstereo -h lists "
                    "the options)\n", argv[i]);
            return -1;
        }
        if (i + 1 >= argc) {
            fprintf(stderr, PROG ": %s needs a value\n", a);
            return -1;
        }
        v = argv[++i];
        snprintf(opt, sizeof opt, "%s", a);

        if (!strcmp(a, "-o")) {
            if (v[0] == '\0')
                return bad_value(opt, v, "an empty path");
            o->out = v;
        } else if (!strcmp(a, "-yaw")) {
            if (parse_double(v, &o->yaw))
                return bad_value(opt, v, "degrees expected");
            o->view_given = 1;
        } else if (!strcmp(a, "-pitch")) {
            if (parse_double(v, &o->pitch))
                return bad_value(opt, v, "degrees expected");
            o->view_given = 1;
        } else if (!strcmp(a, "-opacity")) {
            if (parse_double(v, &o->opacity) || !(o->opacity > 0.0) ||
                o->opacity > 1.0)
                return bad_value(opt, v, "a number in (0, 1] expected");
            o->class_given = 1;
        } else if (!strcmp(a, "-angle")) {
            if (parse_double(v, &o->angle) || o->angle < 0.0 ||
                o->angle > VP_STEREO_ANGLE_MAX)
                return bad_value(opt, v, "degrees from 0 to 20 expected");
        } else if (!strcmp(a, "-n")) {
            if (parse_int(v, 4, 512, &o->n))
                return bad_value(opt, v, "an edge from 4 to 512 expected");
        } else if (!strcmp(a, "-size")) {
            if (strchr(v, 'x') || strchr(v, 'X')) {
                int wh[2];
                if (parse_dims(v, 2, 8, MAX_IMAGE, wh))
                    return bad_value(opt, v, "N or WxH, 8 to 8192 each");
                o->width = wh[0];
                o->height = wh[1];
            } else {
                if (parse_int(v, 8, MAX_IMAGE, &o->width))
                    return bad_value(opt, v, "N or WxH, 8 to 8192 each");
                o->height = o->width;
            }
            o->size_given = 1;
        } else if (!strcmp(a, "-frames")) {
            if (parse_int(v, 0, 1000, &o->frames))
                return bad_value(opt, v, "0 to 1000 expected");
        } else if (!strcmp(a, "-threads")) {
            if (parse_int(v, 1, VP_MAX_THREADS, &o->threads))
                return bad_value(opt, v, "1 to 64 expected");
        } else if (!strcmp(a, "-reproj")) {
            if (keyword(v, reproj_names, &o->reproj))
                return bad_value(opt, v, "nearest, linear or subpixel");
        } else if (!strcmp(a, "-mode")) {
            if (keyword(v, mode_names, &o->mode))
                return bad_value(opt, v, "separate, left or middle");
        } else if (!strcmp(a, "-raw")) {
            long long nvox;
            if (parse_dims(v, 3, 1, VP_MAX_VOLUME_DIM, o->raw_dims))
                return bad_value(opt, v, "XxYxZ, 1 to 1024 each");
            nvox = (long long)o->raw_dims[0] * o->raw_dims[1] *
                   o->raw_dims[2];
            if (nvox * (long long)sizeof(RefVoxel) > INT_MAX)
                return bad_value(opt, v, "more voxels than the library "
                                 "takes: at most 2^29");
            o->raw = 1;
        } else if (!strcmp(a, "-bits")) {
            if (strcmp(v, "8") && strcmp(v, "16"))
                return bad_value(opt, v, "8 or 16");
            o->raw_bits = atoi(v);
        } else if (!strcmp(a, "-endian")) {
            if (keyword(v, endian_names, &o->raw_big))
                return bad_value(opt, v, "little or big");
        } else if (!strcmp(a, "-offset")) {
            long off;
            if (parse_long(v, 0, LONG_MAX, &off))
                return bad_value(opt, v, "a byte count expected");
            o->raw_offset = off;
        } else if (!strcmp(a, "-window")) {
            char buf[64], *comma;
            if (strlen(v) >= sizeof buf || (strcpy(buf, v),
                (comma = strchr(buf, ',')) == NULL))
                return bad_value(opt, v, "LO,HI expected");
            *comma = '\0';
            if (parse_long(buf, 0, 65535, &o->window[0]) ||
                parse_long(comma + 1, 0, 65535, &o->window[1]) ||
                o->window[1] <= o->window[0])
                return bad_value(opt, v, "LO,HI with 0 <= LO < HI <= 65535");
            o->window_given = 1;
        } else if (!strcmp(a, "-field")) {
            if (parse_int(v, 0, VP_MAX_FIELDS - 1, &o->field))
                return bad_value(opt, v, "a field number expected");
        } else if (!strcmp(a, "-ramp")) {
            if (parse_ramp(v, 255, &o->dramp))
                return bad_value(opt, v, "X:Y,... with X increasing in "
                                 "0..255 and Y in 0..1");
            o->class_given = 1;
        } else if (!strcmp(a, "-gramp")) {
            if (parse_ramp(v, VP_GRAD_MAX, &o->gramp))
                return bad_value(opt, v, "X:Y,... with X increasing in "
                                 "0..221 and Y in 0..1");
            o->class_given = 1;
        } else if (!strcmp(a, "-write")) {
            if (parse_outputs(v, &o->outputs))
                return bad_value(opt, v, "a list of left, right, sbs, "
                                 "anaglyph");
        } else if (!strcmp(a, "-save")) {
            if (save_kind(v) == K_OTHER)
                return bad_value(opt, v, "a file name ending in .rv, .cv "
                                 "or .vpc");
            if (o->nsave >= MAX_SAVE)
                return bad_value(opt, v, "too many -save files");
            o->save[o->nsave++] = v;
        }
    }
    if (o->raw && o->nfiles == 0) {
        fprintf(stderr, PROG ": -raw needs the file of the volume\n");
        return -1;
    }
    if (!o->raw && (o->raw_bits != 8 || o->raw_offset != 0 ||
                    o->window_given || o->raw_big)) {
        fprintf(stderr, PROG ": -bits, -endian, -offset and -window are for "
                "-raw volumes\n");
        return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ */
/* progress (VP_STATUS_FUNC) of the long steps, normals and classification,
 * whose name is the client data (NULL during renders) */

static int progress_style;      /* 0 none, 1 bar on a terminal, 2 lines */
static const char *progress_step;
static int progress_decile = -1;

static void progress(double fraction, void *client)
{
    const char *step = client;

    if (step == NULL)           /* a render: short, not shown */
        return;
    if (fraction < 0.0) fraction = 0.0;
    if (fraction > 1.0) fraction = 1.0;
    if (progress_style == 1) {
        int width = 40, done = (int)(fraction * width + 0.5);
        fprintf(stderr, "\r%-9s [%.*s%*s] %3d%%", step, done,
                "########################################", width - done,
                "", (int)(fraction * 100.0 + 0.5));
        if (fraction >= 1.0)
            fputs("\r\033[K", stderr);  /* done: clear the line */
        fflush(stderr);
    } else if (progress_style == 2) {
        int d = (int)(fraction * 10.0);
        if (step != progress_step || fraction <= 0.0) {
            progress_step = step;
            progress_decile = -1;
        }
        if (d > progress_decile) {
            progress_decile = d;
            fprintf(stderr, PROG ": %s %d%%\n", step, 10 * d);
        }
    }
}

/* ------------------------------------------------------------------ */
/* loading */

/* Reports a failed VolPack call; returns 1 if it failed. */
static int failed(vpResult r, const char *what)
{
    if (r == VP_OK)
        return 0;
    fprintf(stderr, PROG ": %s: %s\n", what, vpGetErrorString(r));
    return 1;
}

/* a scene.c step in main: the failing call is in s.step */
#define SCENE(call) \
    do { if (failed((call), s.step)) goto done; } while (0)

static uint32_t swap32(uint32_t v)
{
    return (v >> 24) | ((v >> 8) & 0xff00u) | ((v << 8) & 0xff0000u) |
           (v << 24);
}

/* K_* from the first four bytes; -1 (with a message) if unreadable */
static int file_kind(const char *path)
{
    unsigned char b[4];
    uint32_t m, magic[4] = { VP_RVFILE_MAGIC, VP_CVFILE_MAGIC,
                             VP_VPCFILE_MAGIC, VP_OCTFILE_MAGIC };
    int kinds[4] = { K_RV, K_CV, K_VPC, K_OCT }, i;
    struct stat st;
    FILE *f = fopen(path, "rb");

    if (f == NULL) {
        fprintf(stderr, PROG ": cannot open %s: %s\n", path, strerror(errno));
        return -1;
    }
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fprintf(stderr, PROG ": %s is a directory\n", path);
        fclose(f);
        return -1;
    }
    if (fread(b, 1, 4, f) != 4) {
        fclose(f);
        return K_OTHER;
    }
    fclose(f);
    memcpy(&m, b, 4);
    for (i = 0; i < 4; i++) {
        if (m == magic[i])
            return kinds[i];
        if (swap32(m) == magic[i])
            return kinds[i] == K_VPC ? K_VPC_SWAPPED : kinds[i];
    }
    return K_OTHER;
}

/* Runs load(vpc, fd) on path; 0 or -1 with a message. */
static int load_fd(vpContext *vpc, const char *path, const char *what,
                   vpResult (*load)(vpContext *, int))
{
    int fd = open(path, O_RDONLY);
    vpResult r;
    if (fd < 0) {
        fprintf(stderr, PROG ": cannot open %s: %s\n", path, strerror(errno));
        return -1;
    }
    r = load(vpc, fd);
    close(fd);
    if (r != VP_OK) {
        fprintf(stderr, PROG ": cannot read %s as %s: %s%s\n", path, what,
                vpGetErrorString(r), r == VPERROR_IO
                ? " (the file ends early or cannot be read)" : "");
        return -1;
    }
    return 0;
}

/* The scalars (and their voxels) of s are in place: checks the sizes. */
static int check_dims(const RefScene *s, const char *what)
{
    long long nvox = (long long)s->xlen * s->ylen * s->zlen;
    if (s->xlen < 1 || s->ylen < 1 || s->zlen < 1 ||
        s->xlen > VP_MAX_VOLUME_DIM || s->ylen > VP_MAX_VOLUME_DIM ||
        s->zlen > VP_MAX_VOLUME_DIM ||
        nvox * (long long)sizeof(RefVoxel) > INT_MAX) {
        fprintf(stderr, PROG ": %s is %dx%dx%d: the library takes at most "
                "%d per axis and 2^29 voxels\n", what, s->xlen, s->ylen,
                s->zlen, VP_MAX_VOLUME_DIM);
        return -1;
    }
    return 0;
}

/* s->scalars and sizes set: allocates the voxels of the reference layout */
static int alloc_voxels(RefScene *s)
{
    s->voxels = calloc((size_t)s->xlen * (size_t)s->ylen * (size_t)s->zlen,
                       sizeof(RefVoxel));
    if (s->voxels == NULL) {
        fprintf(stderr, PROG ": out of memory for %dx%dx%d voxels\n",
                s->xlen, s->ylen, s->zlen);
        return -1;
    }
    return 0;
}

/* A headerless 8- or 16-bit volume, as 8-bit scalars in s. */
static int load_raw(RefScene *s, const char *path, const Options *o)
{
    size_t bytes = (size_t)o->raw_bits / 8;
    size_t nvox = (size_t)o->raw_dims[0] * (size_t)o->raw_dims[1] *
                  (size_t)o->raw_dims[2];
    size_t need = nvox * bytes, i;
    unsigned char *buf;
    struct stat st;
    FILE *f = fopen(path, "rb");

    if (f == NULL) {
        fprintf(stderr, PROG ": cannot open %s: %s\n", path, strerror(errno));
        return -1;
    }
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fprintf(stderr, PROG ": %s is not a regular file\n", path);
        fclose(f);
        return -1;
    }
    if ((unsigned long long)st.st_size !=
        (unsigned long long)o->raw_offset + need) {
        fprintf(stderr, PROG ": %s has %lld bytes; -raw %dx%dx%d of %d bits "
                "after %lld bytes of offset needs %llu\n", path,
                (long long)st.st_size, o->raw_dims[0], o->raw_dims[1],
                o->raw_dims[2], o->raw_bits, o->raw_offset,
                (unsigned long long)o->raw_offset + need);
        fclose(f);
        return -1;
    }
    buf = malloc(need);
    if (buf == NULL) {
        fprintf(stderr, PROG ": out of memory for %s\n", path);
        fclose(f);
        return -1;
    }
    if (fseeko(f, (off_t)o->raw_offset, SEEK_SET) != 0 ||
        fread(buf, 1, need, f) != need) {
        fprintf(stderr, PROG ": cannot read %s\n", path);
        free(buf);
        fclose(f);
        return -1;
    }
    fclose(f);
    if (bytes == 2) {
        /* 16 bits: LO..HI (the data's range by default) to 0..255 */
        long lo = 65535, hi = 0;
        double scale;
        for (i = 0; i < nvox; i++) {
            long v = o->raw_big ? (buf[2 * i] << 8) | buf[2 * i + 1]
                                : (buf[2 * i + 1] << 8) | buf[2 * i];
            if (v < lo) lo = v;
            if (v > hi) hi = v;
        }
        if (o->window_given) {
            lo = o->window[0];
            hi = o->window[1];
        }
        info("raw:      16-bit values %ld..%ld mapped to 0..255\n", lo, hi);
        scale = hi > lo ? 255.0 / (double)(hi - lo) : 0.0;
        for (i = 0; i < nvox; i++) {
            long v = o->raw_big ? (buf[2 * i] << 8) | buf[2 * i + 1]
                                : (buf[2 * i + 1] << 8) | buf[2 * i];
            double d = ((double)v - (double)lo) * scale;
            buf[i] = (unsigned char)(d <= 0.0 ? 0 : d >= 255.0 ? 255
                                                  : (int)(d + 0.5));
        }
    }
    s->scalars = buf;
    s->xlen = o->raw_dims[0];
    s->ylen = o->raw_dims[1];
    s->zlen = o->raw_dims[2];
    return alloc_voxels(s);
}

/* A .rv file.  With the reference layout (VolPack's example voxel) its
 * voxels are used as they are (*have_normals = 1); otherwise one field is
 * taken as the density and the scene is built from it.  With a .vpc
 * context (with_context) the file's layout is kept whatever it is. */
static int load_rv(RefScene *s, const char *path, const Options *o,
                   int with_context, int *have_normals)
{
    vpContext *vpc = with_context ? s->vpc : vpCreateContext();
    int nf = 0, bpv = 0, sizes[VP_MAX_FIELDS], offs[VP_MAX_FIELDS];
    int maxes[VP_MAX_FIELDS], xs = 0, ys = 0, zs = 0, f, rc = -1;
    void *data = NULL;

    *have_normals = 0;
    if (vpc == NULL) {
        fprintf(stderr, PROG ": vpCreateContext failed\n");
        return -1;
    }
    if (load_fd(vpc, path, "a VolPack raw volume (.rv)", vpLoadRawVolume))
        goto done;
    vpGeti(vpc, VP_XLEN, &s->xlen);
    vpGeti(vpc, VP_YLEN, &s->ylen);
    vpGeti(vpc, VP_ZLEN, &s->zlen);
    vpGeti(vpc, VP_BYTES_PER_VOXEL, &bpv);
    vpGeti(vpc, VP_VOXEL_FIELD_COUNT, &nf);
    vpGetp(vpc, VP_VOXEL_DATA, &data);
    if (nf < 1 || nf > VP_MAX_FIELDS) {
        fprintf(stderr, PROG ": %s: %d voxel fields\n", path, nf);
        goto done;
    }
    vpGeti(vpc, VP_FIELD_SIZES, sizes);
    vpGeti(vpc, VP_FIELD_OFFSETS, offs);
    vpGeti(vpc, VP_FIELD_MAXES, maxes);
    vpGeti(vpc, VP_VOXEL_XSTRIDE, &xs);
    vpGeti(vpc, VP_VOXEL_YSTRIDE, &ys);
    vpGeti(vpc, VP_VOXEL_ZSTRIDE, &zs);
    info("volume:   %s: VolPack raw volume, %dx%dx%d, %d fields, "
         "%d bytes per voxel\n", path, s->xlen, s->ylen, s->zlen, nf, bpv);
    if (with_context) {
        s->voxels = data;       /* ours to free (vpLoadRawVolume(3)) */
        data = NULL;
        *have_normals = 1;
        rc = 0;
        goto done;
    }
    if (check_dims(s, path))
        goto done;
    if (o->field < 0 && bpv == (int)sizeof(RefVoxel) && nf == 3 &&
        sizes[0] == 2 && sizes[1] == 1 && sizes[2] == 1 &&
        offs[0] == (int)offsetof(RefVoxel, normal) &&
        offs[1] == (int)offsetof(RefVoxel, density) &&
        offs[2] == (int)offsetof(RefVoxel, gradient) &&
        maxes[0] == VP_NORM_MAX && maxes[1] == VP_SCALAR_MAX &&
        maxes[2] == VP_GRAD_MAX && xs == bpv && ys == bpv * s->xlen &&
        zs == bpv * s->xlen * s->ylen) {
        /* VolPack's example voxel, normals included */
        s->voxels = data;
        data = NULL;
        *have_normals = 1;
        rc = 0;
        goto done;
    }
    /* one field as the density */
    f = o->field;
    if (f < 0) {
        for (f = 0; f < nf && !(sizes[f] == 1 && maxes[f] > 0); f++)
            ;
        if (f == nf) {
            fprintf(stderr, PROG ": %s has no 1-byte field to use as the "
                    "density: choose one with -field\n", path);
            goto done;
        }
    }
    if (f >= nf || (sizes[f] != 1 && sizes[f] != 2) || maxes[f] <= 0) {
        fprintf(stderr, PROG ": %s: field %d cannot be the density (the "
                "file has %d fields; a field of 1 or 2 bytes is needed)\n",
                path, f, nf);
        goto done;
    }
    {
        size_t nvox = (size_t)s->xlen * s->ylen * s->zlen, i;
        int sz = sizes[f];
        unsigned char *buf = malloc(nvox * (size_t)sz);
        if (buf == NULL) {
            fprintf(stderr, PROG ": out of memory for %s\n", path);
            goto done;
        }
        if (failed(vpExtract(vpc, VP_RAW_VOLUME, 0, 0, 0, s->xlen - 1,
                             s->ylen - 1, s->zlen - 1, f, buf,
                             (int)(nvox * (size_t)sz), sz, sz * s->xlen,
                             sz * s->xlen * s->ylen), "vpExtract")) {
            free(buf);
            goto done;
        }
        for (i = 0; i < nvox; i++) {
            unsigned v = sz == 1 ? buf[i]
                                 : ((const unsigned short *)(void *)buf)[i];
            double d = (double)v * 255.0 / (double)maxes[f];
            buf[i] = (unsigned char)(d >= 255.0 ? 255 : (int)(d + 0.5));
        }
        s->scalars = buf;
        info("volume:   field %d (%d byte%s, max %d) as the density\n", f,
             sz, sz > 1 ? "s" : "", maxes[f]);
    }
    rc = alloc_voxels(s);
done:
    free(data);
    if (!with_context)
        vpDestroyContext(vpc);
    return rc;
}

/* ------------------------------------------------------------------ */
/* scene */

static vpResult set_ramps(RefScene *s, const Options *o)
{
    int dx[MAX_RAMP], gx[MAX_RAMP], i;
    float dy[MAX_RAMP], gy[MAX_RAMP];

    for (i = 0; i < o->dramp.n; i++) {
        dx[i] = o->dramp.x[i];
        dy[i] = (float)(o->dramp.y[i] * o->opacity);
    }
    for (i = 0; i < o->gramp.n; i++) {
        gx[i] = o->gramp.x[i];
        gy[i] = o->gramp.y[i];
    }
    s->step = "vpRamp(density)";
    if (vpRamp(s->density_ramp, (int)sizeof(float), o->dramp.n, dx, dy))
        return vpGetError(s->vpc);
    s->step = "vpRamp(gradient)";
    if (vpRamp(s->gradient_ramp, (int)sizeof(float), o->gramp.n, gx, gy))
        return vpGetError(s->vpc);
    s->step = "vpSetClassifierTable";
    if (vpSetClassifierTable(s->vpc, 0, REF_DENSITY_FIELD, s->density_ramp,
                             (int)sizeof(s->density_ramp)) ||
        vpSetClassifierTable(s->vpc, 1, REF_GRADIENT_FIELD, s->gradient_ramp,
                             (int)sizeof(s->gradient_ramp)))
        return vpGetError(s->vpc);
    s->step = "vpSetd(VP_MIN_VOXEL_OPACITY)";
    return vpSetd(s->vpc, VP_MIN_VOXEL_OPACITY, 0.05 * o->opacity);
}

static int save_files(RefScene *s, const Options *o, int have_raw)
{
    int i;
    for (i = 0; i < o->nsave; i++) {
        const char *p = o->save[i];
        int kind = save_kind(p), fd;
        vpResult r;
        if (kind == K_RV && !have_raw) {
            fprintf(stderr, PROG ": cannot save %s: a classified volume has "
                    "no raw voxels\n", p);
            return -1;
        }
        fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd < 0) {
            fprintf(stderr, PROG ": cannot create %s: %s\n", p,
                    strerror(errno));
            return -1;
        }
        r = kind == K_RV ? vpStoreRawVolume(s->vpc, fd)
          : kind == K_CV ? vpStoreClassifiedVolume(s->vpc, fd)
                         : vpStoreContext(s->vpc, fd);
        if (close(fd) != 0 && r == VP_OK)
            r = VPERROR_IO;
        if (r != VP_OK) {
            fprintf(stderr, PROG ": cannot write %s: %s\n", p,
                    vpGetErrorString(r));
            return -1;
        }
        info("saved    %s\n", p);
    }
    return 0;
}

/* ------------------------------------------------------------------ */
/* images */

/* "dir/name.ext" -> "dir/name<suffix>.ext" in a malloc()ed string */
static char *suffixed(const char *path, const char *suffix)
{
    const char *e = extension(path);
    size_t stem = *e ? (size_t)(e - 1 - path) : strlen(path);
    size_t len = strlen(path) + strlen(suffix) + 1;
    char *r = malloc(len);
    if (r == NULL)
        return NULL;
    memcpy(r, path, stem);
    snprintf(r + stem, len - stem, "%s%s", suffix, path + stem);
    return r;
}

static int write_image(const Options *o, unsigned which, const char *suffix,
                       int w, int h, int channels, const unsigned char *px)
{
    char err[512];
    char *path;
    int r = 0;

    if (!(o->outputs & which))
        return 0;
    path = o->outputs == which ? strdup(o->out) : suffixed(o->out, suffix);
    if (path == NULL) {
        fprintf(stderr, PROG ": out of memory\n");
        return -1;
    }
    if (vp_image_write(path, w, h, channels, px, 0, err, (int)sizeof(err))) {
        fprintf(stderr, PROG ": cannot write %s: %s\n", path, err);
        r = -1;
    } else {
        info("wrote    %s (%dx%d, %d channel%s)\n", path, w, h, channels,
             channels > 1 ? "s" : "");
    }
    free(path);
    return r;
}

/* luminance of pixel i of an image of c channels (1 or 3) */
static unsigned char luma(const unsigned char *p, size_t i, int c)
{
    if (c == 1)
        return p[i];
    p += 3 * i;
    return (unsigned char)((299 * p[0] + 587 * p[1] + 114 * p[2] + 500) /
                           1000);
}

static int write_images(const Options *o, int w, int h, int c,
                        const unsigned char *left, const unsigned char *right)
{
    size_t npix = (size_t)w * (size_t)h, row = (size_t)w * (size_t)c, i;
    unsigned char *sbs = NULL, *ana = NULL;
    int y, rc = -1;

    if (o->outputs & OUT_SBS) {
        if ((sbs = malloc(2 * npix * (size_t)c)) == NULL)
            goto oom;
        for (y = 0; y < h; y++) {
            memcpy(sbs + (size_t)y * 2 * row, left + (size_t)y * row, row);
            memcpy(sbs + (size_t)y * 2 * row + row, right + (size_t)y * row,
                   row);
        }
    }
    if (o->outputs & OUT_ANAGLYPH) {
        /* red: the left eye; green and blue (cyan): the right eye */
        if ((ana = malloc(3 * npix)) == NULL)
            goto oom;
        for (i = 0; i < npix; i++) {
            ana[3 * i + 0] = luma(left, i, c);
            ana[3 * i + 1] = ana[3 * i + 2] = luma(right, i, c);
        }
    }
    if (write_image(o, OUT_LEFT, "_left", w, h, c, left) ||
        write_image(o, OUT_RIGHT, "_right", w, h, c, right) ||
        write_image(o, OUT_SBS, "_sbs", 2 * w, h, c, sbs) ||
        write_image(o, OUT_ANAGLYPH, "_anaglyph", w, h, 3, ana))
        goto done;
    rc = 0;
    goto done;
oom:
    fprintf(stderr, PROG ": out of memory for the images\n");
done:
    free(sbs);
    free(ana);
    return rc;
}

/* ------------------------------------------------------------------ */
/* rendering */

/* Times frames calls of render (median), after one warm-up; 0 or -1. */
static int time_pair(RefScene *s, const Options *o, unsigned char *left,
                     unsigned char *right, double *t, double *median,
                     double *first)
{
    int f;
    double t0 = ref_now_ms();
    if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
        return -1;
    *first = ref_now_ms() - t0;
    for (f = 0; f < o->frames; f++) {
        t0 = ref_now_ms();
        if (failed(vpRenderStereo(s->vpc, left, right), "vpRenderStereo"))
            return -1;
        t[f] = ref_now_ms() - t0;
    }
    *median = o->frames > 0 ? ref_median(t, o->frames) : *first;
    return 0;
}

/* Each eye alone with vpRenderClassifiedVolume into scratch, as
 * vpRenderStereo places it: VIEW = Ry(+-angle/2) VIEW. */
static int time_eyes(RefScene *s, const Options *o, int w, int h,
                     int pixel_type, unsigned char *scratch, double *t,
                     double te[2])
{
    vpMatrix4 view;
    int eye, f, cur = VP_MODEL, concat = VP_CONCAT_RIGHT, rc = -1;
    void *saved = NULL;

    if (failed(vpGetp(s->vpc, VP_IMAGE, &saved), "vpGetp(VP_IMAGE)") ||
        failed(vpGetMatrix(s->vpc, VP_VIEW, view), "vpGetMatrix(VP_VIEW)") ||
        failed(vpGeti(s->vpc, VP_CURRENT_MATRIX, &cur),
               "vpGeti(VP_CURRENT_MATRIX)") ||
        failed(vpGeti(s->vpc, VP_CONCAT_MODE, &concat),
               "vpGeti(VP_CONCAT_MODE)"))
        return -1;
    for (eye = 0; eye < 2; eye++) {
        vpCurrentMatrix(s->vpc, VP_VIEW);
        vpSeti(s->vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
        vpRotate(s->vpc, VP_Y_AXIS, eye == 0 ? 0.5 * o->angle
                                             : -0.5 * o->angle);
        vpSetImage(s->vpc, scratch, w, h, w, pixel_type);
        for (f = 0; f < o->frames; f++) {
            double t0 = ref_now_ms();
            if (failed(vpRenderClassifiedVolume(s->vpc),
                       "vpRenderClassifiedVolume"))
                goto done;
            t[f] = ref_now_ms() - t0;
        }
        te[eye] = ref_median(t, o->frames);
        vpSetMatrix(s->vpc, view);
    }
    rc = 0;
done:
    vpCurrentMatrix(s->vpc, VP_VIEW);
    vpSetMatrix(s->vpc, view);
    vpSeti(s->vpc, VP_CONCAT_MODE, concat);
    vpCurrentMatrix(s->vpc, cur);
    vpSetImage(s->vpc, saved, w, h, w, pixel_type);
    return rc;
}

static int render_and_write(RefScene *s, const Options *o, int w, int h,
                            int have_raw)
{
    int c = 1, pixel_type = VP_LUMINANCE, policy = 0, rc = -1;
    size_t bytes;
    unsigned char *left = NULL, *right = NULL, *scratch = NULL;
    double *t = NULL, pair = 0.0, first = 0.0, te[2] = { 0.0, 0.0 };

    if (vpGeti(s->vpc, VP_COLOR_CHANNELS, &c) != VP_OK || c != 3)
        c = 1;
    pixel_type = c == 3 ? VP_RGB : VP_LUMINANCE;
    bytes = (size_t)w * (size_t)h * (size_t)c;
    left = calloc(bytes, 1);
    right = calloc(bytes, 1);
    scratch = calloc(bytes, 1);
    t = malloc((size_t)(o->frames > 0 ? o->frames : 1) * sizeof(double));
    if (!left || !right || !scratch || !t) {
        fprintf(stderr, PROG ": out of memory for %dx%d images\n", w, h);
        goto done;
    }
    if (failed(vpSetImage(s->vpc, left, w, h, w, pixel_type), "vpSetImage") ||
        failed(vpSetd(s->vpc, VP_STEREO_ANGLE, o->angle),
               "vpSetd(VP_STEREO_ANGLE)") ||
        failed(vpSeti(s->vpc, VP_STEREO_MODE, o->mode),
               "vpSeti(VP_STEREO_MODE)") ||
        failed(vpSeti(s->vpc, VP_STEREO_REPROJECTION, o->reproj),
               "vpSeti(VP_STEREO_REPROJECTION)"))
        goto done;
    /* (after vpSetImage: a context file keeps the image size) */
    if (save_files(s, o, have_raw))
        goto done;
    info("stereo:   angle %g deg, mode %s, re-projection %s, %d thread%s\n",
         o->angle, name_of(mode_names, o->mode),
         name_of(reproj_names, o->reproj), o->threads,
         o->threads > 1 ? "s" : "");
    if (time_pair(s, o, left, right, t, &pair, &first))
        goto done;
    if (o->frames > 0) {
        info("pair:     %.3f ms (median of %d; first pair %.3f ms)\n", pair,
             o->frames, first);
        if (time_eyes(s, o, w, h, pixel_type, scratch, t, te))
            goto done;
        info("eyes:     left alone %.3f ms, right alone %.3f ms; pair / "
             "(left + right) = %.2f\n", te[0], te[1],
             te[0] + te[1] > 0.0 ? pair / (te[0] + te[1]) : 0.0);
        if (te[1] > 0.0)
            info("V:        1 - (T_pair - T_left) / T_right = %.2f\n",
                 1.0 - (pair - te[0]) / te[1]);
    } else {
        info("pair:     %.3f ms (one render)\n", first);
    }
    if (vpGeti(s->vpc, VP_STEREO_AXIS_POLICY, &policy) == VP_OK)
        info("axes:     %s\n",
             policy == VP_STEREO_SHARED_AXIS ? "both eyes on one principal axis"
             : policy == VP_STEREO_FELL_BACK ? "eyes on different principal "
                                               "axes: two exact renders"
             : "not reported");
    rc = write_images(o, w, h, c, left, right);
done:
    free(left);
    free(right);
    free(scratch);
    free(t);
    return rc;
}

/* frees what vpLoadContext allocated (vpLoadContext(3)) */
static void free_context_tables(vpContext *vpc)
{
    void *p = NULL, *tables[VP_MAX_FIELDS] = { NULL };
    int n = 0, i;
    if (vpc == NULL)
        return;
    if (vpGetp(vpc, VP_SHADE_COLOR_TABLE, &p) == VP_OK)
        free(p);
    p = NULL;
    if (vpGetp(vpc, VP_SHADE_WEIGHT_TABLE, &p) == VP_OK)
        free(p);
    if (vpGeti(vpc, VP_CLASSIFY_FIELD_COUNT, &n) == VP_OK && n > 0 &&
        n <= VP_MAX_FIELDS && vpGetp(vpc, VP_CLASSIFY_TABLES, tables) == VP_OK)
        for (i = 0; i < n; i++)
            free(tables[i]);
}

int main(int argc, char **argv)
{
    Options o;
    RefScene s;
    const char *volume = NULL, *context = NULL;
    int kind = K_OTHER, i, rc = 1, have_normals = 0, w, h;
    double t0;

    setvbuf(stdout, NULL, _IOLBF, 0);   /* keep stdout and stderr in order */
    memset(&s, 0, sizeof(s));
    i = parse_args(argc, argv, &o);
    if (i != 0)
        return i > 0 ? 0 : EXIT_USAGE;
    quiet = o.quiet;
    progress_style = o.quiet ? 0 : isatty(STDERR_FILENO) ? 1
                   : o.verbose ? 2 : 0;

    /* which file is the volume and which the context */
    for (i = 0; i < o.nfiles; i++) {
        int k = o.raw && i == 0 ? K_OTHER : file_kind(o.files[i]);
        if (k < 0)
            return 1;
        if (k == K_VPC_SWAPPED) {
            fprintf(stderr, PROG ": %s is a .vpc context from a machine of "
                    "the other byte order (context files are not portable)\n",
                    o.files[i]);
            return 1;
        }
        if (k == K_OCT) {
            fprintf(stderr, PROG ": %s is a min-max octree, not a volume\n",
                    o.files[i]);
            return 1;
        }
        if (k == K_VPC) {
            if (context != NULL) {
                fprintf(stderr, PROG ": two .vpc contexts given\n");
                return EXIT_USAGE;
            }
            context = o.files[i];
        } else {
            if (volume != NULL) {
                fprintf(stderr, PROG ": two volumes given: %s and %s\n",
                        volume, o.files[i]);
                return EXIT_USAGE;
            }
            volume = o.files[i];
            kind = k;
        }
    }
    if (context != NULL && (volume == NULL || (kind != K_RV && kind != K_CV))) {
        fprintf(stderr, PROG ": a .vpc context (%s) has no voxels: give the "
                ".rv or .cv volume that goes with it\n", context);
        return EXIT_USAGE;
    }
    if (kind == K_CV && o.class_given)
        fprintf(stderr, PROG ": %s is classified already: -opacity, -ramp "
                "and -gramp are ignored\n", volume);
    if (context != NULL && o.class_given)
        fprintf(stderr, PROG ": the classification of %s is used: -opacity, "
                "-ramp and -gramp are ignored\n", context);

    s.vpc = vpCreateContext();
    if (s.vpc == NULL) {
        fprintf(stderr, PROG ": vpCreateContext failed\n");
        return 1;
    }
    if (progress_style &&
        failed(vpSetCallback(s.vpc, VP_STATUS_FUNC, (void *)progress),
               "vpSetCallback(VP_STATUS_FUNC)"))
        goto done;
    if (context != NULL) {
        if (load_fd(s.vpc, context, "a VolPack context (.vpc)",
                    vpLoadContext))
            goto done;
        info("context:  %s\n", context);
    }

    /* the volume */
    if (volume == NULL) {
        s.scalars = phantom_make(o.n, &s.xlen, &s.ylen, &s.zlen);
        if (s.scalars == NULL) {
            fprintf(stderr, PROG ": cannot make a %d^3 phantom\n", o.n);
            goto done;
        }
        info("volume:   built-in phantom, %dx%dx%d\n", s.xlen, s.ylen,
             s.zlen);
        if (alloc_voxels(&s))
            goto done;
    } else if (o.raw) {
        if (load_raw(&s, volume, &o))
            goto done;
        info("volume:   %s: raw, %dx%dx%d, %d bits\n", volume, s.xlen,
             s.ylen, s.zlen, o.raw_bits);
    } else if (kind == K_RV) {
        if (load_rv(&s, volume, &o, context != NULL, &have_normals))
            goto done;
    } else if (kind == K_CV) {
        if (load_fd(s.vpc, volume, "a VolPack classified volume (.cv)",
                    vpLoadClassifiedVolume))
            goto done;
        vpGeti(s.vpc, VP_XLEN, &s.xlen);
        vpGeti(s.vpc, VP_YLEN, &s.ylen);
        vpGeti(s.vpc, VP_ZLEN, &s.zlen);
        info("volume:   %s: VolPack classified volume, %dx%dx%d\n", volume,
             s.xlen, s.ylen, s.zlen);
        if (context == NULL) {
            int nsf = 0, sizes[VP_MAX_FIELDS], maxes[VP_MAX_FIELDS], nf = 0;
            vpGeti(s.vpc, VP_SHADE_FIELD_COUNT, &nsf);
            vpGeti(s.vpc, VP_VOXEL_FIELD_COUNT, &nf);
            if (nf >= 1 && nf <= VP_MAX_FIELDS) {
                vpGeti(s.vpc, VP_FIELD_SIZES, sizes);
                vpGeti(s.vpc, VP_FIELD_MAXES, maxes);
            }
            if (nsf < 1 || nf < 1 || nf > VP_MAX_FIELDS || sizes[0] != 2 ||
                maxes[0] != VP_NORM_MAX) {
                fprintf(stderr, PROG ": %s: its first shading field is not "
                        "an encoded normal (2 bytes, maximum %d), which "
                        "vpstereo shades with; give the .vpc context that "
                        "goes with it\n", volume, VP_NORM_MAX);
                goto done;
            }
        }
    } else {
        s.scalars = den_load(volume, &s.xlen, &s.ylen, &s.zlen);
        if (s.scalars == NULL) {
            fprintf(stderr, PROG ": cannot read %s: not a .den volume nor "
                    "a VolPack .rv, .cv or .vpc file (a headerless volume "
                    "needs -raw XxYxZ)\n", volume);
            goto done;
        }
        info("volume:   %s: .den, %dx%dx%d\n", volume, s.xlen, s.ylen,
             s.zlen);
        if (check_dims(&s, volume) || alloc_voxels(&s))
            goto done;
    }
    if (failed(vpSeti(s.vpc, VP_NUM_THREADS, o.threads),
               "vpSeti(VP_NUM_THREADS)"))
        goto done;

    /* layout, normals and classification */
    if (kind != K_CV) {
        if (context == NULL) {
            SCENE(ref_layout(&s, 1));
            if (!have_normals) {
                vpSetClientData(s.vpc, (void *)"normals");
                t0 = ref_now_ms();
                SCENE(ref_normals(&s));
                info("normals:  %.1f ms\n", ref_now_ms() - t0);
            }
            SCENE(set_ramps(&s, &o));
        }
        vpSetClientData(s.vpc, (void *)"classify");
        t0 = ref_now_ms();
        if (failed(vpClassifyVolume(s.vpc), "vpClassifyVolume"))
            goto done;
        info("classify: %.1f ms\n", ref_now_ms() - t0);
    }
    vpSetClientData(s.vpc, NULL);

    /* shading and the view */
    if (context == NULL) {
        SCENE(ref_shading(&s));
        SCENE(ref_view(&s));
        if (failed(vpCurrentMatrix(s.vpc, VP_VIEW), "vpCurrentMatrix") ||
            failed(vpIdentityMatrix(s.vpc), "vpIdentityMatrix"))
            goto done;
    }
    if (context == NULL || o.view_given) {
        if (context != NULL)
            vpSeti(s.vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
        SCENE(ref_model(&s, o.yaw, o.pitch));
        info("view:     yaw %g, pitch %g\n", o.yaw, o.pitch);
    } else {
        info("view:     the context's\n");
    }
    if (failed(vpShadeTable(s.vpc), "vpShadeTable"))
        goto done;

    w = o.width;
    h = o.height;
    if (context != NULL && !o.size_given) {
        int cw = 0, ch = 0;
        vpGeti(s.vpc, VP_IMAGE_WIDTH, &cw);
        vpGeti(s.vpc, VP_IMAGE_HEIGHT, &ch);
        if (cw >= 8 && ch >= 8 && cw <= MAX_IMAGE && ch <= MAX_IMAGE) {
            w = cw;
            h = ch;
        }
    }
    info("image:    %dx%d\n", w, h);

    if (render_and_write(&s, &o, w, h, kind != K_CV))
        goto done;
    rc = 0;
done:
    if (context != NULL)
        free_context_tables(s.vpc);
    ref_free(&s);
    return rc;
}
