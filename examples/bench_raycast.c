/*
 * bench_raycast.c: He and Kaufman's ray-casting experiment (section 6).
 *
 * Volumes: a generated 66^3 smooth analytic field with three iso-shells
 * (the paper used a 66^3 protein potential) and brainsmall (128x128x84,
 * if found).  256x256 image, VP_STEREO_ANGLE 1 degree, VP_MAX_RAY_OPACITY
 * 0.95, maximum voxel opacity O in {0.1, 0.5} (the classifier's density
 * table scaled to O).  For each, with VP_STEREO_RENDERER =
 * VP_RENDERER_RAYCAST:
 *   T_left, T_right  vpRenderRayCast of each eye's view alone
 *   T_sep            vpRenderStereo, VP_STEREO_SEPARATE
 *   T_pair           vpRenderStereo, VP_STEREO_LEFT_EYE, per method
 *   T_prep           vpRenderRayCast into a 1x1 image: the per-render
 *                    classification of the volume, which every call does
 *   V = 1 - (T_pair - T_left) / T_right   (T_right as the denominator,
 *       see reference/stereo-notes.md); V_noprep uses T_right - T_prep
 *   terminated       share of left rays stopped by VP_MAX_RAY_OPACITY
 *   accuracy         right eye vs the separately ray-cast right eye:
 *                    PSNR (full image), SSIM, max error
 * Times are process CPU times, medians of -n repetitions (default 7), the
 * renders of one repetition interleaved so that machine noise hits all
 * alike.  -noskip turns VP_RAYCAST_SKIP_EMPTY off (every render).
 *
 * Usage: bench_raycast [-n reps] [-csv file] [-svg file] [-step d]
 *        [-angle deg] [-acc] [-noskip] [-cg] [brainsmall.den]
 * (-step: VP_RAYCAST_STEP; -angle: VP_STEREO_ANGLE; -acc: accuracy and
 * counts only; -cg: every render of the timing loop once, no accuracy,
 * for instruction counts per render:
 *   valgrind --tool=callgrind --collect-atstart=no bench_raycast -cg
 * makes one dump per render, named like "field66 O0.1 pair-segment";
 * needs valgrind/callgrind.h at build time)
 * Defaults: bench_raycast.csv and bench_raycast.svg in the current
 * directory; brainsmall from $VP_TEST_DATA/brainsmall.den, else
 * test-data/brainsmall.den of the current directory (a build tree after
 * "make check" or "make bench").
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include "volpack.h"
#include "bench_metrics.h"
#ifdef __GLIBC__
#include <malloc.h>
#endif
/* -cg: each render collected and dumped by itself when run under
 * callgrind (the requests do nothing otherwise) */
#if defined(__has_include)
#if __has_include(<valgrind/callgrind.h>)
#include <valgrind/callgrind.h>
#define HAVE_CALLGRIND_H 1
#endif
#endif
#ifndef HAVE_CALLGRIND_H
#define CALLGRIND_TOGGLE_COLLECT ((void)0)
#define CALLGRIND_DUMP_STATS_AT(s) ((void)(s))
#endif

#define IMG 256
#define NMETH 3
#define NOP 2

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

static const double opacities[NOP] = { 0.1, 0.5 };
static int acc_only;            /* -acc: accuracy and counts, no timing */
static int noskip;              /* -noskip: VP_RAYCAST_SKIP_EMPTY 0 */
static int cg_only;             /* -cg: each render once, for callgrind */
static double angle = 1.0;      /* -angle: VP_STEREO_ANGLE, degrees */
static const int methods[NMETH] = { VP_RAYCAST_POINT, VP_RAYCAST_SEGMENT,
                                    VP_RAYCAST_LINEAR };
static const char *const mnames[NMETH] = { "point", "segment", "linear" };

static unsigned char img[IMG * IMG], L[IMG * IMG], R[IMG * IMG];
static unsigned char LS[IMG * IMG], RS[IMG * IMG], tiny[4];
static float dens[256], grad[VP_GRAD_MAX + 1], shade[VP_NORM_MAX + 1];
static float dens_unit[256];

/* CPU time of the process: the renders run on one thread (VP_NUM_THREADS
 * 1), and on a shared machine CPU time is far less disturbed by other
 * jobs than wall time */
static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

/* the scene of the renders being timed, to name the -cg dumps */
static const char *cur_vol = "";
static double cur_op;

static double t_begin(void)
{
    if (cg_only)
        CALLGRIND_TOGGLE_COLLECT;
    return now_ms();
}

static double t_end(double t0, const char *what)
{
    const double t = now_ms() - t0;
    if (cg_only) {
        char name[128];
        CALLGRIND_TOGGLE_COLLECT;
        snprintf(name, sizeof(name), "%s O%.1f %s", cur_vol, cur_op, what);
        CALLGRIND_DUMP_STATS_AT(name);
    }
    return t;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

#define CHECK(call)                                                        \
    do {                                                                   \
        vpResult r_ = (call);                                              \
        if (r_ != VP_OK) {                                                 \
            fprintf(stderr, "bench_raycast: %s failed: %s\n", #call,       \
                    vpGetErrorString(r_));                                 \
            exit(1);                                                       \
        }                                                                  \
    } while (0)

/* A context for scalars s (xlen*ylen*zlen bytes), MODEL turned by yaw. */
static vpContext *make_context(unsigned char *s, int xl, int yl, int zl,
                               Voxel **vox_out)
{
    static int gx[4] = { 0, 5, 20, 221 };
    static float gy[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    vpContext *vpc = vpCreateContext();
    const size_t n = (size_t)xl * yl * zl;
    Voxel *vox = calloc(n, sizeof(Voxel));
    if (vpc == NULL || vox == NULL) {
        fprintf(stderr, "bench_raycast: out of memory\n");
        exit(1);
    }
    CHECK(vpSetVolumeSize(vpc, xl, yl, zl));
    CHECK(vpSetVoxelSize(vpc, sizeof(Voxel), 3, 2, 2));
    CHECK(vpSetVoxelField(vpc, 0, sizeof(short), 0, VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, 2, 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, vox, (int)(n * sizeof(Voxel)), sizeof(Voxel),
                         xl * (int)sizeof(Voxel),
                         xl * yl * (int)sizeof(Voxel)));
    CHECK(vpVolumeNormals(vpc, s, (int)n, 1, 2, 0));
    CHECK(vpRamp(grad, sizeof(float), 4, gx, gy));
    CHECK(vpSetClassifierTable(vpc, 0, 1, dens, sizeof(dens)));
    CHECK(vpSetClassifierTable(vpc, 1, 2, grad, sizeof(grad)));
    CHECK(vpSetLookupShader(vpc, 1, 1, 0, shade, sizeof(shade), 0, NULL, 0));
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
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpRotate(vpc, VP_Y_AXIS, 30.0));
    CHECK(vpRotate(vpc, VP_X_AXIS, -15.0));
    CHECK(vpShadeTable(vpc));
    CHECK(vpSetImage(vpc, img, IMG, IMG, IMG, VP_LUMINANCE));
    CHECK(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(vpSeti(vpc, VP_STEREO_RENDERER, VP_RENDERER_RAYCAST));
    CHECK(vpSetd(vpc, VP_STEREO_ANGLE, 1.0));
    *vox_out = vox;
    return vpc;
}

/* 66^3: a distorted sphere whose density falls outward, so the density
 * table's three tents make three nested smooth iso-shells */
static unsigned char *field(int n)
{
    unsigned char *s = malloc((size_t)n * n * n);
    int x, y, z;
    if (s == NULL)
        exit(1);
    for (z = 0; z < n; z++)
        for (y = 0; y < n; y++)
            for (x = 0; x < n; x++) {
                double c = (n - 1) / 2.0;
                double dx = (x - c) / c, dy = (y - c) / (0.85 * c),
                       dz = (z - c) / c;
                double r = sqrt(dx * dx + dy * dy + dz * dz);
                double v = 255.0 * (1.0 - r) + 25.0 * sin(4.0 * dx) *
                                                   cos(3.0 * dz + dy);
                s[((size_t)z * n + y) * n + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    return s;
}

static void set_density_field(void)
{
    static const int centre[3] = { 60, 130, 200 };
    int i, k;
    for (i = 0; i < 256; i++) {
        double o = 0.0;
        for (k = 0; k < 3; k++) {
            double d = fabs((double)(i - centre[k])) / 20.0;
            if (d < 1.0 && 1.0 - d > o)
                o = 1.0 - d;
        }
        dens_unit[i] = (float)o;
    }
}

static void set_density_brain(void)
{
    int i;
    for (i = 0; i < 256; i++)
        dens_unit[i] = i >= 24 ? 1.0f : i / 24.0f;
}

static unsigned char *load_den(const char *path)
{
    const size_t n = (size_t)128 * 128 * 84;
    unsigned char *s = malloc(n);
    FILE *f = path ? fopen(path, "rb") : NULL;
    if (f == NULL || s == NULL || fseek(f, 62, SEEK_SET) != 0 ||
        fread(s, 1, n, f) != n) {
        if (f) fclose(f);
        free(s);
        return NULL;
    }
    fclose(f);
    return s;
}

static void view(vpContext *vpc, double yaw)
{
    CHECK(vpCurrentMatrix(vpc, VP_VIEW));
    CHECK(vpIdentityMatrix(vpc));
    if (yaw != 0.0)
        CHECK(vpRotate(vpc, VP_Y_AXIS, yaw));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
}

typedef struct {
    double tl, tr, tsep, tprep, tpair[NMETH], tl_noskip;
    double psnr[NMETH], ssim[NMETH];
    int maxerr[NMETH];
    double term, copy_psnr;
    double rcomp[NMETH], lcomp;
} Row;

static void run(vpContext *vpc, double op, int reps, Row *row)
{
#define NCOL (5 + NMETH)
    double *t = malloc(sizeof(double) * (size_t)reps * NCOL);
    int r, m, i, rays, term, lc, rc;
    if (t == NULL)
        exit(1);
    memset(row, 0, sizeof(*row));
    cur_op = op;
    for (i = 0; i < 256; i++)
        dens[i] = (float)(op * dens_unit[i]);
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05 * op));
    /* accuracy (deterministic, once) */
    CHECK(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_SEPARATE));
    if (cg_only) {
        /* one render first, so that the first counted one finds the
         * allocator in the state all the others find it in */
        CHECK(vpRenderStereo(vpc, LS, RS));
        goto timing;
    }
    CHECK(vpRenderStereo(vpc, LS, RS));
    row->copy_psnr = bm_psnr(LS, RS, IMG, IMG, IMG);
    CHECK(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE));
    for (m = 0; m < NMETH; m++) {
        CHECK(vpSeti(vpc, VP_RAYCAST_METHOD, methods[m]));
        CHECK(vpRenderStereo(vpc, L, R));
        if (memcmp(L, LS, sizeof(L)) != 0)
            fprintf(stderr, "bench_raycast: left eye not exact!\n");
        row->psnr[m] = bm_psnr(R, RS, IMG, IMG, IMG);
        row->ssim[m] = bm_ssim(R, RS, IMG, IMG, IMG);
        row->maxerr[m] = bm_max_error(R, RS, IMG, IMG, IMG);
        CHECK(vpGeti(vpc, VP_RAYCAST_RAYS, &rays));
        CHECK(vpGeti(vpc, VP_RAYCAST_TERMINATED_RAYS, &term));
        CHECK(vpGeti(vpc, VP_RAYCAST_LEFT_COMPOSITES, &lc));
        CHECK(vpGeti(vpc, VP_RAYCAST_RIGHT_COMPOSITES, &rc));
        row->term = rays > 0 ? (double)term / rays : 0.0;
        row->rcomp[m] = rc;
        row->lcomp = lc;
    }
timing:
    /* timing, interleaved */
    for (r = 0; r < (acc_only ? 0 : reps); r++) {
        double t0;
        view(vpc, +0.5 * angle);
        t0 = t_begin();
        CHECK(vpRenderRayCast(vpc));
        t[r * NCOL + 0] = t_end(t0, "left");
        /* the same without empty-space skipping */
        CHECK(vpSeti(vpc, VP_RAYCAST_SKIP_EMPTY, 0));
        t0 = t_begin();
        CHECK(vpRenderRayCast(vpc));
        t[r * NCOL + 4 + NMETH] = t_end(t0, "left-noskip");
        CHECK(vpSeti(vpc, VP_RAYCAST_SKIP_EMPTY, !noskip));
        view(vpc, -0.5 * angle);
        t0 = t_begin();
        CHECK(vpRenderRayCast(vpc));
        t[r * NCOL + 1] = t_end(t0, "right");
        CHECK(vpSetImage(vpc, tiny, 1, 1, 1, VP_LUMINANCE));
        t0 = t_begin();
        CHECK(vpRenderRayCast(vpc));
        t[r * NCOL + 3] = t_end(t0, "prep");
        CHECK(vpSetImage(vpc, img, IMG, IMG, IMG, VP_LUMINANCE));
        view(vpc, 0.0);
        CHECK(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_SEPARATE));
        t0 = t_begin();
        CHECK(vpRenderStereo(vpc, L, R));
        t[r * NCOL + 2] = t_end(t0, "separate");
        CHECK(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE));
        for (m = 0; m < NMETH; m++) {
            CHECK(vpSeti(vpc, VP_RAYCAST_METHOD, methods[m]));
            t0 = t_begin();
            CHECK(vpRenderStereo(vpc, L, R));
            t[r * NCOL + 4 + m] = t_end(t0, mnames[m]);
        }
    }
    {
        double *col = malloc(sizeof(double) * (size_t)reps);
        double *dst[NCOL];
        int c;
        dst[0] = &row->tl;
        dst[1] = &row->tr;
        dst[2] = &row->tsep;
        dst[3] = &row->tprep;
        for (m = 0; m < NMETH; m++)
            dst[4 + m] = &row->tpair[m];
        dst[4 + NMETH] = &row->tl_noskip;
        for (c = 0; c < NCOL; c++) {
            for (r = 0; r < reps; r++)
                col[r] = t[r * NCOL + c];
            *dst[c] = acc_only ? 0.0 : median(col, reps);
        }
        free(col);
    }
    free(t);
}

static double vsave(double pair, double l, double r)
{
    return 1.0 - (pair - l) / r;
}

int main(int argc, char **argv)
{
    const char *csv_path = "bench_raycast.csv", *svg_path = "bench_raycast.svg";
    const char *den = NULL;
    char denbuf[4096];
    int reps = 7, i, v, o, m, nvol = 0;
    double step = 1.0;
    Row rows[2][NOP];
    const char *vname[2] = { "field66", "brainsmall" };
    FILE *csv, *svg;

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) reps = atoi(argv[++i]);
        else if (!strcmp(argv[i], "-csv") && i + 1 < argc) csv_path = argv[++i];
        else if (!strcmp(argv[i], "-svg") && i + 1 < argc) svg_path = argv[++i];
        else if (!strcmp(argv[i], "-den") && i + 1 < argc) den = argv[++i];
        else if (!strcmp(argv[i], "-step") && i + 1 < argc)
            step = atof(argv[++i]);
        else if (!strcmp(argv[i], "-angle") && i + 1 < argc)
            angle = atof(argv[++i]);
        else if (!strcmp(argv[i], "-acc")) acc_only = 1;
        else if (!strcmp(argv[i], "-noskip")) noskip = 1;
        else if (!strcmp(argv[i], "-cg")) cg_only = 1;
        else if (argv[i][0] != '-') den = argv[i];
        else if (!strcmp(argv[i], "-v")) ;
        else {
            fprintf(stderr, "usage: bench_raycast [-n reps] [-csv file] "
                    "[-svg file] [-step d] [-angle deg] [-acc] [-noskip] "
                    "[-cg] [brainsmall.den]\n");
            return 2;
        }
    }
    if (reps < 1 || cg_only) reps = 1;
#ifdef __GLIBC__
    /* Every render allocates its classified volume (up to 12 MB here).
     * glibc's adaptive threshold would hand the first of them fresh
     * zero pages and later ones recycled memory to clear, so that costs
     * depended on the order of the renders: keep all of them on the heap,
     * cleared on every render, as in a program that renders repeatedly. */
    mallopt(M_MMAP_THRESHOLD, 32 * 1024 * 1024);
    mallopt(M_TRIM_THRESHOLD, 256 * 1024 * 1024);
#endif
    if (den == NULL) {
        const char *dir = getenv("VP_TEST_DATA");
        snprintf(denbuf, sizeof(denbuf), "%s/brainsmall.den",
                 dir != NULL && dir[0] != '\0' ? dir : "test-data");
        den = denbuf;
    }
    for (v = 0; v < 2; v++) {
        unsigned char *s;
        Voxel *vox;
        vpContext *vpc;
        if (v == 0) {
            s = field(66);
            set_density_field();
            vpc = make_context(s, 66, 66, 66, &vox);
        } else {
            s = load_den(den);
            if (s == NULL) {
                fprintf(stderr, "bench_raycast: no brainsmall.den (%s): "
                        "field only\n", den ? den : "unset");
                break;
            }
            set_density_brain();
            vpc = make_context(s, 128, 128, 84, &vox);
        }
        cur_vol = vname[v];
        CHECK(vpSetd(vpc, VP_RAYCAST_STEP, step));
        CHECK(vpSeti(vpc, VP_RAYCAST_SKIP_EMPTY, !noskip));
        CHECK(vpSetd(vpc, VP_STEREO_ANGLE, angle));
        for (o = 0; o < NOP; o++)
            run(vpc, opacities[o], reps, &rows[v][o]);
        vpDestroyContext(vpc);
        free(vox);
        free(s);
        nvol++;
    }

    csv = fopen(csv_path, "w");
    if (csv != NULL)
        fprintf(csv, "volume,max_opacity,method,reps,t_left_ms,t_right_ms,"
                "t_separate_ms,t_prep_ms,t_pair_ms,V,V_noprep,"
                "terminated_share,right_composites,left_composites,"
                "psnr_db,ssim,max_error,copy_left_psnr_db,"
                "t_left_noskip_ms\n");
    printf("ray-cast stereo, %dx%d, %g degree, VP_MAX_RAY_OPACITY 0.95, "
           "medians of %d\n", IMG, IMG, angle, reps);
    printf("%-10s %4s %-8s %8s %8s %8s %8s %8s %6s %6s %5s %8s %7s %4s\n",
           "volume", "O", "method", "T_left", "T_right", "T_sep", "T_prep",
           "T_pair", "V", "V-prep", "term", "PSNR", "SSIM", "max");
    for (v = 0; v < nvol; v++)
        for (o = 0; o < NOP; o++) {
            const Row *w = &rows[v][o];
            for (m = 0; m < NMETH; m++) {
                double V = vsave(w->tpair[m], w->tl, w->tr);
                double V2 = vsave(w->tpair[m], w->tl, w->tr - w->tprep);
                printf("%-10s %4.1f %-8s %8.2f %8.2f %8.2f %8.2f %8.2f %6.3f "
                       "%6.3f %5.3f %8.2f %7.4f %4d\n", vname[v],
                       opacities[o], mnames[m], w->tl, w->tr, w->tsep,
                       w->tprep, w->tpair[m], V, V2, w->term, w->psnr[m],
                       w->ssim[m], w->maxerr[m]);
                if (csv != NULL)
                    fprintf(csv, "%s,%.1f,%s,%d,%.4f,%.4f,%.4f,%.4f,%.4f,"
                            "%.4f,%.4f,%.4f,%.0f,%.0f,%.3f,%.5f,%d,%.3f,"
                            "%.4f\n",
                            vname[v], opacities[o], mnames[m], reps, w->tl,
                            w->tr, w->tsep, w->tprep, w->tpair[m], V, V2,
                            w->term, w->rcomp[m], w->lcomp, w->psnr[m],
                            w->ssim[m], w->maxerr[m], w->copy_psnr,
                            w->tl_noskip);
            }
            printf("%-10s %4.1f %-8s %44s copy-left %.2f dB; T_left "
                   "without empty-space skipping %.2f (x%.2f)\n", vname[v],
                   opacities[o], "", "", w->copy_psnr, w->tl_noskip,
                   w->tl_noskip / w->tl);
        }
    if (csv != NULL)
        fclose(csv);

    /* the chart: pair time relative to two separate casts vs PSNR */
    svg = fopen(svg_path, "w");
    if (svg != NULL) {
        const double W = 640, H = 420, L0 = 70, R0 = 170, T0 = 40, B0 = 50;
        double pmin = 1e9, pmax = -1e9;
        static const char *col[NMETH] = { "#d62728", "#1f77b4", "#2ca02c" };
        static const char *shape[2] = { "circle", "rect" };
        for (v = 0; v < nvol; v++)
            for (o = 0; o < NOP; o++)
                for (m = 0; m < NMETH; m++) {
                    if (rows[v][o].psnr[m] < pmin) pmin = rows[v][o].psnr[m];
                    if (rows[v][o].psnr[m] > pmax) pmax = rows[v][o].psnr[m];
                }
        pmin = floor(pmin - 1);
        pmax = ceil(pmax + 1);
#define SX(x) (L0 + ((x) - 0.4) / (1.1 - 0.4) * (W - L0 - R0))
#define SY(y) (H - B0 - ((y) - pmin) / (pmax - pmin) * (H - T0 - B0))
        fprintf(svg, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\""
                " height=\"%.0f\" font-family=\"sans-serif\" font-size=\"12\">"
                "\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                W, H);
        fprintf(svg, "<text x=\"%.0f\" y=\"22\">ray-cast stereo pair, 256x256,"
                " 1 degree: time vs right-eye accuracy</text>\n", L0);
        for (i = 4; i <= 11; i++) {
            double x = i / 10.0;
            fprintf(svg, "<line x1=\"%.1f\" y1=\"%.0f\" x2=\"%.1f\" y2=\"%.0f\""
                    " stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.0f\" "
                    "text-anchor=\"middle\">%.1f</text>\n", SX(x), T0, SX(x),
                    H - B0, SX(x), H - B0 + 15, x);
        }
        for (i = (int)pmin; i <= (int)pmax; i += 2)
            fprintf(svg, "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\""
                    " stroke=\"#ddd\"/><text x=\"%.0f\" y=\"%.1f\" "
                    "text-anchor=\"end\">%d</text>\n", L0, SY(i), W - R0,
                    SY(i), L0 - 5, SY(i) + 4, i);
        fprintf(svg, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">"
                "T_pair / T_separate</text>\n", (L0 + W - R0) / 2, H - 15);
        fprintf(svg, "<text x=\"15\" y=\"%.0f\" transform=\"rotate(-90 15 "
                "%.0f)\" text-anchor=\"middle\">right-eye PSNR vs separate "
                "(dB)</text>\n", (T0 + H - B0) / 2, (T0 + H - B0) / 2);
        for (v = 0; v < nvol; v++)
            for (o = 0; o < NOP; o++)
                for (m = 0; m < NMETH; m++) {
                    const Row *w = &rows[v][o];
                    double x = SX(w->tpair[m] / w->tsep), y = SY(w->psnr[m]);
                    if (v == 0)
                        fprintf(svg, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"5\""
                                " fill=\"%s\" fill-opacity=\"%.1f\"/>\n", x, y,
                                col[m], o == 0 ? 0.4 : 1.0);
                    else
                        fprintf(svg, "<rect x=\"%.1f\" y=\"%.1f\" width=\"9\""
                                " height=\"9\" fill=\"%s\" fill-opacity="
                                "\"%.1f\"/>\n", x - 4.5, y - 4.5, col[m],
                                o == 0 ? 0.4 : 1.0);
                }
        for (m = 0; m < NMETH; m++)
            fprintf(svg, "<circle cx=\"%.0f\" cy=\"%.0f\" r=\"5\" fill=\"%s\"/>"
                    "<text x=\"%.0f\" y=\"%.0f\">%s</text>\n", W - R0 + 20,
                    T0 + 10 + 18.0 * m, col[m], W - R0 + 30,
                    T0 + 14 + 18.0 * m, mnames[m]);
        fprintf(svg, "<text x=\"%.0f\" y=\"%.0f\" fill=\"#555\">%s field66,"
                "</text><text x=\"%.0f\" y=\"%.0f\" fill=\"#555\">%s "
                "brainsmall;</text><text x=\"%.0f\" y=\"%.0f\" fill=\"#555\">"
                "pale: O 0.1, solid: O 0.5</text>\n", W - R0 + 10, T0 + 80.0,
                shape[0], W - R0 + 10, T0 + 96.0, shape[1], W - R0 + 10,
                T0 + 112.0);
        fputs("</svg>\n", svg);
        fclose(svg);
#undef SX
#undef SY
    }
    printf("wrote %s and %s\n", csv_path, svg_path);
    return 0;
}
