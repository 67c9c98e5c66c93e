/*
 * bench_stereo.c: speed and accuracy of vpRenderStereo's modes.
 *
 * The reference pipeline of shared/reference/README.md, as bench_render.c
 * sets it up, with VP_MAX_RAY_OPACITY 0.95, for maximum voxel opacity O in
 * {1.0, 0.2} (density ramp {0,O,O}, VP_MIN_VOXEL_OPACITY 0.05*O, volume
 * reclassified), eye angles A in {1, 2} degrees and yaws {30, 45, 60, 130,
 * 200, 300}.  Timed: vpRenderStereo in SEPARATE, LEFT_EYE and MIDDLE_EYE
 * modes (NEAREST and LINEAR re-projection), and each eye alone with
 * vpRenderClassifiedVolume (VIEW = Ry(+A/2) left, Ry(-A/2) right).  One
 * untimed pass warms up and gives the images and counters; then, -n times
 * (default 21), every configuration of an O is rendered once, in an order
 * rotated each time so machine noise hits all alike; times are medians.
 *   V    = 1 - (T_pair - T_left) / T_right  (stereo-notes.md section 0)
 *   V_nw = the same with each time less its warp: VP_STEREO_LEFT_ and
 *          _RIGHT_WARP_TIME for pairs, VPTIMER_WARP deltas for singles.
 * PSNR (full image; "fg": pixels non-zero in either image), SSIM and max
 * error are against VP_STEREO_SEPARATE; "copy" is right := exact left.
 * Summaries are medians over the off-axis yaws (max error: the worst; V
 * computed from the median times);
 * yaw 45, where the eyes may fall on different axes, is shown on its own.
 *
 * Usage: bench_stereo [-n reps] [-v] [-csv file] [-svg file] [-den path]
 * Defaults: bench_stereo.csv, bench_stereo.svg (current directory) and
 * $VOLPACK_SHARED/data/brainsmall.den (else the built-in phantom).
 */
#define _POSIX_C_SOURCE 200809L

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <volpack.h>

#include "bench_metrics.h"
#include "phantom.h"

#define IMG 256
#define NOPAC 2
#define NANG 2
#define NYAW 6
#define NCFG (NANG * NYAW)
#define NPAIR 5                 /* pair configurations */
#define NSLOT (NPAIR + 2)       /* ... and the two single-eye renders */
#define S_LEFT NPAIR
#define S_RIGHT (NPAIR + 1)
#define YAW_SPLIT 45

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

static const double opacities[NOPAC] = { 1.0, 0.2 };
static const double angles[NANG] = { 1.0, 2.0 };
static const int yaws[NYAW] = { 30, 45, 60, 130, 200, 300 };
static const struct {
    const char *name, *tag;
    int mode, reproj;
} pairs[NPAIR] = {
    { "SEPARATE", "SEP", VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST },
    { "LEFT+NEAR", "L-N", VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST },
    { "LEFT+LIN", "L-L", VP_STEREO_LEFT_EYE, VP_REPROJECT_LINEAR },
    { "MID+NEAR", "M-N", VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST },
    { "MID+LIN", "M-L", VP_STEREO_MIDDLE_EYE, VP_REPROJECT_LINEAR },
};

/* One (O, A, yaw): its samples, images' metrics and summary values. */
typedef struct {
    double angle;
    int yaw;
    double *t[NSLOT], *tnw[NSLOT];      /* ms per repetition */
    int failed[NSLOT];
    unsigned long hash[NSLOT];          /* of the warm-up images */
    int unstable[NSLOT];                /* later images differed */
    int policy[NPAIR], cnt[NPAIR][3], warp_mismatch[NPAIR];
    double psnr[NPAIR][2], fg[NPAIR][2], ssim[NPAIR][2];
    int maxe[NPAIR][2];
    double copy_psnr, copy_fg, copy_ssim;
    int single_diff[2];                 /* max |single - SEPARATE| */
    double med[NSLOT], mednw[NSLOT], v[NPAIR], vnw[NPAIR];
} Cfg;

static vpContext *vpc;
static int verbose;
static unsigned char img_l[IMG * IMG], img_r[IMG * IMG];
static unsigned char ref_l[IMG * IMG], ref_r[IMG * IMG];
static unsigned char one_l[IMG * IMG], one_r[IMG * IMG];
static float density_ramp[256], gradient_ramp[VP_GRAD_MAX + 1];
static float shade_table[VP_NORM_MAX + 1];

static double now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Median of the non-NaN values of v[0..n-1] (v is left untouched). */
static double median(const double *v, int n)
{
    double *buf = malloc(sizeof(double) * (size_t)(n > 0 ? n : 1)), r;
    int i, m = 0;

    if (buf == NULL)
        return NAN;
    for (i = 0; i < n; i++)
        if (!isnan(v[i]))
            buf[m++] = v[i];
    qsort(buf, (size_t)m, sizeof(double), cmp_double);
    r = m == 0 ? NAN : m % 2 ? buf[m / 2] : 0.5 * (buf[m / 2 - 1] + buf[m / 2]);
    free(buf);
    return r;
}

static unsigned long fnv1a(const unsigned char *a, const unsigned char *b)
{
    unsigned long h = 2166136261UL;
    size_t i;
    for (i = 0; i < 2 * (size_t)IMG * IMG; i++) {
        h ^= i < (size_t)IMG * IMG ? a[i] : b[i - (size_t)IMG * IMG];
        h = (h * 16777619UL) & 0xffffffffUL;
    }
    return h;
}

/* Report a failed call; returns nonzero on failure. */
static int failed_call(vpResult r, const char *what)
{
    const char *s;
    if (r == VP_OK)
        return 0;
    s = vpGetErrorString(r);
    fprintf(stderr, "bench_stereo: %s failed: %s (%d)\n", what,
            s ? s : "unknown error", (int)r);
    if (vpc != NULL)
        (void)vpGetError(vpc);      /* clear the context's first error */
    return 1;
}
/* setup calls: a failure ends the program (cleanly) */
#define CHECK(call) do { if (failed_call((call), #call)) exit(1); } while (0)

static void usage(void)
{
    fprintf(stderr, "usage: bench_stereo [-n reps] [-v] [-csv file] "
            "[-svg file] [-den path] [brainsmall.den]\n");
    exit(2);
}

static void set_model(int yaw)
{
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_Y_AXIS, (double)yaw));
    CHECK(vpRotate(vpc, VP_X_AXIS, -15.0));
    CHECK(vpShadeTable(vpc));
}

static void set_view(double degrees)
{
    CHECK(vpCurrentMatrix(vpc, VP_VIEW));
    CHECK(vpIdentityMatrix(vpc));
    if (degrees != 0.0)
        CHECK(vpRotate(vpc, VP_Y_AXIS, degrees));
}

/*
 * Render one slot of c into (l, r) (singles: into l); *ms and *nw get the
 * wall time and the time less the warp.  Returns nonzero on failure, which
 * is reported and remembered in c->failed.
 */
static int render_slot(Cfg *c, int s, double op, unsigned char *l,
                       unsigned char *r, double *ms, double *nw)
{
    char what[160];
    vpResult res;
    double t0, t1;
    int w0 = 0, w1 = 0, wl = 0, wr = 0, bad;

    snprintf(what, sizeof(what), "%s (%s, O=%.1f, A=%g, yaw=%d)",
             s < NPAIR ? "vpRenderStereo" : "vpRenderClassifiedVolume",
             s < NPAIR ? pairs[s].name : s == S_LEFT ? "left eye"
             : "right eye", op, c->angle, c->yaw);
    if (s < NPAIR) {
        set_view(0.0);
        CHECK(vpSetd(vpc, VP_STEREO_ANGLE, c->angle));
        CHECK(vpSeti(vpc, VP_STEREO_MODE, pairs[s].mode));
        CHECK(vpSeti(vpc, VP_STEREO_REPROJECTION, pairs[s].reproj));
        CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w0));
        t0 = now_ms();
        res = vpRenderStereo(vpc, l, r);
        t1 = now_ms();
        bad = failed_call(res, what);
        if (!bad) {
            CHECK(vpGeti(vpc, VP_STEREO_LEFT_WARP_TIME, &wl));
            CHECK(vpGeti(vpc, VP_STEREO_RIGHT_WARP_TIME, &wr));
            CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w1));
            if (w1 - w0 != wl + wr)
                c->warp_mismatch[s] = 1;
            w1 = w0 + wl + wr;
        }
    } else {
        set_view(s == S_LEFT ? 0.5 * c->angle : -0.5 * c->angle);
        CHECK(vpSetImage(vpc, l, IMG, IMG, IMG, VP_LUMINANCE));
        CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w0));
        t0 = now_ms();
        res = vpRenderClassifiedVolume(vpc);
        t1 = now_ms();
        bad = failed_call(res, what);
        if (!bad)
            CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w1));
        set_view(0.0);
    }
    if (bad) {
        c->failed[s] = 1;
        return 1;
    }
    *ms = t1 - t0;
    *nw = *ms - (w1 - w0) * 1e-3;
    return 0;
}

static void eye_metrics(Cfg *c, int m, int e, const unsigned char *im,
                        const unsigned char *ref)
{
    c->psnr[m][e] = bm_psnr(im, ref, IMG, IMG, IMG);
    c->fg[m][e] = bm_psnr_fg(im, ref, IMG, IMG, IMG);
    c->ssim[m][e] = bm_ssim(im, ref, IMG, IMG, IMG);
    c->maxe[m][e] = bm_max_error(im, ref, IMG, IMG, IMG);
}

/* The untimed pass: warm-up, images, metrics, counters, policies. */
static void quality_pass(Cfg *c, double op)
{
    double ms, nw;
    int m, e, have_ref;

    for (m = 0; m < NPAIR; m++)
        for (e = 0; e < 2; e++) {
            c->psnr[m][e] = c->fg[m][e] = c->ssim[m][e] = NAN;
            c->maxe[m][e] = -1;
        }
    c->copy_psnr = c->copy_fg = c->copy_ssim = NAN;
    c->single_diff[0] = c->single_diff[1] = -1;
    have_ref = render_slot(c, 0, op, ref_l, ref_r, &ms, &nw) == 0;
    for (m = 0; m < NPAIR; m++) {
        unsigned char *l = m ? img_l : ref_l, *r = m ? img_r : ref_r;
        if (m > 0 && render_slot(c, m, op, l, r, &ms, &nw))
            continue;
        if (m == 0 && !have_ref)
            continue;
        CHECK(vpGeti(vpc, VP_STEREO_AXIS_POLICY, &c->policy[m]));
        CHECK(vpGeti(vpc, VP_STEREO_LEFT_COMPOSITES, &c->cnt[m][0]));
        CHECK(vpGeti(vpc, VP_STEREO_RIGHT_COMPOSITES, &c->cnt[m][1]));
        CHECK(vpGeti(vpc, VP_STEREO_SEGMENT_COMPOSITES, &c->cnt[m][2]));
        c->hash[m] = fnv1a(l, r);
        if (have_ref) {
            eye_metrics(c, m, 0, l, ref_l);
            eye_metrics(c, m, 1, r, ref_r);
        }
    }
    if (render_slot(c, S_LEFT, op, one_l, NULL, &ms, &nw) == 0 &&
        render_slot(c, S_RIGHT, op, one_r, NULL, &ms, &nw) == 0) {
        c->hash[S_LEFT] = fnv1a(one_l, one_r);
        c->hash[S_RIGHT] = c->hash[S_LEFT];
        if (have_ref) {
            c->single_diff[0] = bm_max_error(one_l, ref_l, IMG, IMG, IMG);
            c->single_diff[1] = bm_max_error(one_r, ref_r, IMG, IMG, IMG);
        }
    }
    if (have_ref) {
        c->copy_psnr = bm_psnr(ref_l, ref_r, IMG, IMG, IMG);
        c->copy_fg = bm_psnr_fg(ref_l, ref_r, IMG, IMG, IMG);
        c->copy_ssim = bm_ssim(ref_l, ref_r, IMG, IMG, IMG);
    }
}

static void summarize(Cfg *c, int reps)
{
    int s;
    for (s = 0; s < NSLOT; s++) {
        c->med[s] = c->failed[s] ? NAN : median(c->t[s], reps);
        c->mednw[s] = c->failed[s] ? NAN : median(c->tnw[s], reps);
    }
    for (s = 0; s < NPAIR; s++) {
        c->v[s] = 1.0 - (c->med[s] - c->med[S_LEFT]) / c->med[S_RIGHT];
        c->vnw[s] = 1.0 - (c->mednw[s] - c->mednw[S_LEFT]) /
                    c->mednw[S_RIGHT];
    }
}

/* The numbers reported for one (configuration, mode), in CSV order. */
enum { N_TP, N_TL, N_TR, N_WP, N_WL, N_WR, N_V, N_VNW, N_PSL, N_PSR, N_FGL,
       N_FGR, N_SSL, N_SSR, N_MEL, N_MER, N_CL, N_CR, N_CS, N_CPS, N_CFG,
       N_CSS, N_SDL, N_SDR, N_UNST, N_WMIS, N_FAIL, NNUM };

static const char *csv_header =
    "volume,opacity,angle,yaw,mode,axes,reps,t_pair_ms,t_left_ms,"
    "t_right_ms,warp_pair_ms,warp_left_ms,warp_right_ms,V,V_nowarp,"
    "psnr_left,psnr_right,psnr_fg_left,psnr_fg_right,ssim_left,ssim_right,"
    "maxerr_left,maxerr_right,left_composites,right_composites,"
    "segment_composites,copy_psnr,copy_psnr_fg,copy_ssim,"
    "single_vs_separate_left,single_vs_separate_right,unstable,"
    "warp_mismatch,failed\n";

static void cfg_numbers(const Cfg *c, int m, double *s)
{
    double v[NNUM] = {
        c->med[m], c->med[S_LEFT], c->med[S_RIGHT],
        c->med[m] - c->mednw[m], c->med[S_LEFT] - c->mednw[S_LEFT],
        c->med[S_RIGHT] - c->mednw[S_RIGHT], c->v[m], c->vnw[m],
        c->psnr[m][0], c->psnr[m][1], c->fg[m][0], c->fg[m][1],
        c->ssim[m][0], c->ssim[m][1], c->maxe[m][0], c->maxe[m][1],
        c->cnt[m][0], c->cnt[m][1], c->cnt[m][2], c->copy_psnr, c->copy_fg,
        c->copy_ssim, c->single_diff[0], c->single_diff[1],
        c->unstable[m] || c->unstable[S_LEFT], c->warp_mismatch[m],
        c->failed[m] || c->failed[S_LEFT] || c->failed[S_RIGHT] };
    memcpy(s, v, sizeof(v));
}

/* Medians over the off-axis yaws (max errors and flags: the worst). */
static void offaxis_numbers(const Cfg *cfg, int m, double *out)
{
    double col[NYAW], s[NYAW][NNUM];
    int i, y, n = 0;
    for (y = 0; y < NYAW; y++)
        if (yaws[y] != YAW_SPLIT)
            cfg_numbers(&cfg[y], m, s[n++]);
    for (i = 0; i < NNUM; i++) {
        for (y = 0; y < n; y++)
            col[y] = s[y][i];
        out[i] = median(col, n);
        if (i == N_MEL || i == N_MER || i >= N_SDL)
            for (y = 0, out[i] = col[0]; y < n; y++)
                out[i] = col[y] > out[i] ? col[y] : out[i];
    }
    /* V from the summary times themselves, so each row is consistent */
    out[N_V] = 1.0 - (out[N_TP] - out[N_TL]) / out[N_TR];
    out[N_VNW] = 1.0 - ((out[N_TP] - out[N_WP]) - (out[N_TL] - out[N_WL])) /
                 (out[N_TR] - out[N_WR]);
}

static const char *policy_name(int p)
{
    return p == VP_STEREO_SHARED_AXIS ? "shared"
         : p == VP_STEREO_FELL_BACK ? "FELL_BACK" : "";
}

static void print_row(const char *label, const double *s, int policy)
{
    char me[16];
    if (s[N_FAIL] > 0) {
        printf("  %-10s FAILED (see the messages above)\n", label);
        return;
    }
    snprintf(me, sizeof(me), "%.0f/%.0f", s[N_MEL], s[N_MER]);
    printf("  %-10s %7.3f %7.3f %7.3f %6.1f %6.1f %6.1f %6.1f %6.1f %7.4f "
           "%7.4f %7s %9.0f %9.0f %9.0f  %s\n", label, s[N_TP], s[N_TL],
           s[N_TR], 100 * s[N_V], 100 * s[N_VNW], s[N_PSL], s[N_PSR],
           s[N_FGR], s[N_SSL], s[N_SSR], me, s[N_CL], s[N_CR], s[N_CS],
           policy_name(policy));
}

static void csv_row(FILE *f, const char *vol, double op, double ang,
                    const char *yaw, int m, int reps, int policy,
                    const double *s)
{
    int i;
    fprintf(f, "%s,%.1f,%g,%s,%s,%s,%d", vol, op, ang, yaw, pairs[m].name,
            policy_name(policy), reps);
    for (i = 0; i < NNUM; i++)
        if (isnan(s[i]))
            fputc(',', f);
        else
            fprintf(f, ",%.6g", s[i]);
    fputc('\n', f);
}

/* Print and write out one (O, A); cfg holds its NYAW configurations. */
static void report(Cfg *cfg, double op, double ang, const char *vol,
                   int reps, FILE *csv, double (*pt)[2], double *copy)
{
    double s[NNUM];
    char yawbuf[16];
    int y, m;

    printf("\n## O = %.1f, A = %g deg: medians over yaws 30, 60, 130, 200, "
           "300 (maxE L/R: worst)\n  %-10s %7s %7s %7s %6s %6s %6s %6s %6s "
           "%7s %7s %7s %9s %9s %9s  %s\n", op, ang, "mode", "Tpair",
           "Tleft", "Tright", "V%", "Vnw%", "PSNR_L", "PSNR_R", "fg_R",
           "SSIM_L", "SSIM_R", "maxE", "comp_L", "comp_R", "segs", "axes");
    for (m = 0; m < NPAIR; m++) {
        offaxis_numbers(cfg, m, s);
        pt[m][0] = s[N_TP];
        pt[m][1] = s[N_PSR];
        print_row(pairs[m].name, s, 0);
        csv_row(csv, vol, op, ang, "offaxis", m, reps, 0, s);
    }
    *copy = s[N_CPS];
    printf("  copy (right := left): PSNR %.1f dB, fg %.1f dB, SSIM %.4f\n",
           s[N_CPS], s[N_CFG], s[N_CSS]);
    for (y = 0; y < NYAW; y++) {
        Cfg *c = &cfg[y];
        int split = c->yaw == YAW_SPLIT;
        snprintf(yawbuf, sizeof(yawbuf), "%d", c->yaw);
        if (split || verbose)
            printf("  yaw %d%s: copy PSNR %.1f dB (fg %.1f), SSIM %.4f\n",
                   c->yaw, split ? " (the eyes may use different principal "
                   "axes)" : "", c->copy_psnr, c->copy_fg, c->copy_ssim);
        for (m = 0; m < NPAIR; m++) {
            cfg_numbers(c, m, s);
            csv_row(csv, vol, op, ang, yawbuf, m, reps, c->policy[m], s);
            if (split || verbose)
                print_row(pairs[m].name, s, c->policy[m]);
            /* anything odd, whether or not -v */
            if (s[N_UNST] > 0)
                printf("  ! yaw %d: %s or the single renders gave different"
                       " images in different repetitions\n", c->yaw,
                       pairs[m].name);
            if (s[N_WMIS] > 0)
                printf("  ! yaw %d: %s: VPTIMER_WARP delta != LEFT+RIGHT_"
                       "WARP_TIME\n", c->yaw, pairs[m].name);
        }
        if (c->single_diff[0] > 0 || c->single_diff[1] > 0)
            printf("  ! yaw %d: SEPARATE differs from the single renders by "
                   "up to %d/%d (L/R)\n", c->yaw, c->single_diff[0],
                   c->single_diff[1]);
    }
}

/* A 1, 2 or 5 times a power of ten step giving about 6 ticks. */
static double nice_step(double lo, double hi)
{
    double raw = (hi - lo) / 6, p = pow(10, floor(log10(raw)));
    return raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p
         : 10 * p;
}

static int write_svg(const char *path, double pt[NOPAC][NANG][NPAIR][2],
                     double copy[NOPAC][NANG], const char *vol)
{
    static const char *colours[4] = { "#1f77b4", "#d62728", "#2ca02c",
                                      "#9467bd" };
    const double W = 760, H = 500, L = 70, R = 170, T = 50, B = 60;
    double xmax = 0, ylo = 1e9, yhi = -1e9, step, v, top;
    int o, a, m, k;
    FILE *f = fopen(path, "w");

    if (f == NULL)
        return 1;
    for (o = 0; o < NOPAC; o++)
        for (a = 0; a < NANG; a++)
            for (m = -1; m < NPAIR; m++) {
                v = m < 0 ? copy[o][a] : pt[o][a][m][1];
                if (m >= 0 && isfinite(pt[o][a][m][0]))
                    xmax = fmax(xmax, pt[o][a][m][0]);
                if (isfinite(v)) {
                    ylo = fmin(ylo, v);
                    yhi = fmax(yhi, v);
                }
            }
    xmax = xmax > 0 ? 1.1 * xmax : 1;
    if (ylo > yhi)                          /* nothing finite */
        ylo = yhi = 40;
    ylo = floor(ylo - 2);
    yhi = ceil(yhi + 2);
    top = yhi + (yhi - ylo) * 0.16;         /* band for "exact" (inf) */
#define SX(x) (L + (x) / xmax * (W - L - R))
#define SY(y) (H - B - ((y) - ylo) / (top - ylo) * (H - T - B))
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
            "height=\"%.0f\" font-family=\"sans-serif\" font-size=\"11\">\n"
            "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n", W, H);
    fprintf(f, "<text x=\"%.0f\" y=\"22\" font-size=\"14\">vpRenderStereo "
            "on %s 256x256: pair time vs right-eye PSNR</text>\n<text x=\"%.0f"
            "\" y=\"38\" fill=\"#555\">medians over yaws 30, 60, 130, 200, "
            "300; PSNR against VP_STEREO_SEPARATE; dashed: copy left as "
            "right</text>\n", L, vol, L);
    fprintf(f, "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" "
            "fill=\"none\" stroke=\"black\"/>\n", L, (double)T, W - L - R,
            H - T - B);
    step = nice_step(0, xmax);
    for (v = 0; v <= xmax + 1e-9; v += step)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" text-anchor="
                "\"middle\">%g</text>\n", SX(v), (double)T, SX(v), H - B,
                SX(v), H - B + 15, v);
    step = nice_step(ylo, yhi);
    for (v = ceil(ylo / step) * step; v <= yhi + 1e-9; v += step)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" text-anchor="
                "\"end\">%g</text>\n", L, SY(v), W - R, SY(v), L - 5,
                SY(v) + 4, v);
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">exact"
            "</text><line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
            "stroke=\"#999\"/>\n", L - 5, SY(yhi + 0.7 * (top - yhi)) + 4, L,
            SY(yhi), W - R, SY(yhi));
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">time of "
            "the pair (ms, median)</text>\n<text transform=\"translate(18,"
            "%.1f) rotate(-90)\" text-anchor=\"middle\">right-eye PSNR (dB)"
            "</text>\n", (L + W - R) / 2, H - 20, (T + H - B) / 2);
    for (o = 0, k = 0; o < NOPAC; o++)
        for (a = 0; a < NANG; a++, k++) {
            const char *col = colours[k];
            if (isfinite(copy[o][a]))
                fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\""
                        "%.1f\" stroke=\"%s\" stroke-dasharray=\"5,4\"/>\n",
                        L, SY(copy[o][a]), W - R, SY(copy[o][a]), col);
            for (m = 0; m < NPAIR; m++) {
                double x = pt[o][a][m][0], y = pt[o][a][m][1];
                if (!isfinite(x) || isnan(y))
                    continue;
                if (!isfinite(y))
                    y = yhi + 0.7 * (top - yhi);    /* exact: the top band */
                fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\""
                        "%s\"/><text x=\"%.1f\" y=\"%.1f\" fill=\"%s\">%s"
                        "</text>\n", SX(x), SY(y), col, SX(x) + 6,
                        SY(y) - 4 + (isfinite(pt[o][a][m][1]) ? 0 : 9 * k),
                        col, pairs[m].tag);
            }
            fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\""
                    "/><text x=\"%.1f\" y=\"%.1f\">O = %.1f, A = %g deg"
                    "</text>\n", W - R + 15, T + 10 + 18.0 * k, col,
                    W - R + 24, T + 14 + 18.0 * k, opacities[o], angles[a]);
        }
    for (k = 0; k < 3; k++)
        fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" fill=\"#555\">%s</text>\n",
                W - R + 10, T + 100 + 14.0 * k, (const char *[]){ "SEP "
                "separate, L left eye,", "M middle eye; -N nearest,",
                "-L linear re-projection" }[k]);
#undef SX
#undef SY
    fputs("</svg>\n", f);
    return fclose(f) != 0;
}

int main(int argc, char **argv)
{
    static int density_x[3] = { 0, 24, 255 };
    static float density_y[3] = { 0.0f, 1.0f, 1.0f };
    static int gradient_x[4] = { 0, 5, 20, 221 };
    static float gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    static const struct { int prop; double v; } material[3] = {
        { VP_AMBIENT, 0.18 }, { VP_DIFFUSE, 0.35 }, { VP_SPECULAR, 0.39 } };
    const char *den = NULL, *csv_path = "bench_stereo.csv";
    const char *svg_path = "bench_stereo.svg", *vol = "brainsmall";
    char den_buf[4096];
    int reps = 21, i, o, a, y, s, r, k, xl, yl, zl, nvox;
    unsigned char *scalars;
    Voxel *voxels;
    Cfg cfg[NCFG];
    double pt[NOPAC][NANG][NPAIR][2];
    double copy[NOPAC][NANG], *block, t0;
    FILE *csv;

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) {
            reps = atoi(argv[++i]);
            if (reps < 1)
                usage();
        } else if (!strcmp(argv[i], "-csv") && i + 1 < argc) {
            csv_path = argv[++i];
        } else if (!strcmp(argv[i], "-svg") && i + 1 < argc) {
            svg_path = argv[++i];
        } else if (!strcmp(argv[i], "-den") && i + 1 < argc) {
            den = argv[++i];
        } else if (!strcmp(argv[i], "-v")) {
            verbose = 1;
        } else if (argv[i][0] == '-') {
            usage();
        } else {
            den = argv[i];
        }
    }
    if (den == NULL) {
        snprintf(den_buf, sizeof(den_buf), "%s/data/brainsmall.den",
                 getenv("VOLPACK_SHARED") ? getenv("VOLPACK_SHARED") : "");
        den = den_buf;
    }
    if ((scalars = den_load(den, &xl, &yl, &zl)) == NULL) {
        printf("# NOTE: cannot read %s (VOLPACK_SHARED %s): using the "
               "built-in phantom, not brainsmall\n", den,
               getenv("VOLPACK_SHARED") ? "is set" : "is not set");
        scalars = phantom_make(PHANTOM_DEFAULT_SIZE, &xl, &yl, &zl);
        vol = "phantom";
        if (scalars == NULL) {
            fprintf(stderr, "bench_stereo: out of memory\n");
            return 1;
        }
    }
    nvox = xl * yl * zl;
    voxels = calloc((size_t)nvox, sizeof(Voxel));
    block = malloc(sizeof(double) * (size_t)reps * NCFG * NSLOT * 2);
    if (voxels == NULL || block == NULL) {
        fprintf(stderr, "bench_stereo: out of memory\n");
        return 1;
    }
    if ((csv = fopen(csv_path, "w")) == NULL) {
        fprintf(stderr, "bench_stereo: cannot write %s\n", csv_path);
        return 1;
    }
    fputs(csv_header, csv);

    /* ---- the reference pipeline (bench_render.c) ---- */
    if ((vpc = vpCreateContext()) == NULL) {
        fprintf(stderr, "bench_stereo: vpCreateContext failed\n");
        return 1;
    }
    CHECK(vpSetVolumeSize(vpc, xl, yl, zl));
    CHECK(vpSetVoxelSize(vpc, (int)sizeof(Voxel), 3, 2, 2));
    CHECK(vpSetVoxelField(vpc, 0, (int)sizeof(short),
                          (int)offsetof(Voxel, normal), VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, (int)offsetof(Voxel, density), 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, (int)offsetof(Voxel, gradient),
                          VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, voxels, nvox * (int)sizeof(Voxel),
                         (int)sizeof(Voxel), xl * (int)sizeof(Voxel),
                         xl * yl * (int)sizeof(Voxel)));
    CHECK(vpVolumeNormals(vpc, scalars, nvox, 1, 2, 0));
    CHECK(vpSetClassifierTable(vpc, 0, 1, density_ramp,
                               (int)sizeof(density_ramp)));
    CHECK(vpRamp(gradient_ramp, (int)sizeof(float), 4, gradient_x,
                 gradient_y));
    CHECK(vpSetClassifierTable(vpc, 1, 2, gradient_ramp,
                               (int)sizeof(gradient_ramp)));
    CHECK(vpSetLookupShader(vpc, 1, 1, 0, shade_table,
                            (int)sizeof(shade_table), 0, NULL, 0));
    for (i = 0; i < 3; i++)
        CHECK(vpSetMaterial(vpc, VP_MATERIAL0, material[i].prop,
                            VP_BOTH_SIDES, material[i].v, material[i].v,
                            material[i].v));
    CHECK(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                        10.0, 0.0, 0.0));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    CHECK(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    CHECK(vpEnable(vpc, VP_LIGHT0, 1));
    CHECK(vpSetDepthCueing(vpc, 1.4, 1.5));
    CHECK(vpEnable(vpc, VP_DEPTH_CUE, 1));
    CHECK(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    CHECK(vpSetImage(vpc, one_l, IMG, IMG, IMG, VP_LUMINANCE));

    printf("# bench_stereo: %s %dx%dx%d, %dx%d VP_LUMINANCE, "
           "VP_MAX_RAY_OPACITY 0.95, %d timed reps after 1 warm-up, "
           "configurations interleaved\n# times in ms (medians), V = 1 - "
           "(Tpair - Tleft)/Tright, Vnw the same without warp time; "
           "quality vs VP_STEREO_SEPARATE\n", vol, xl, yl, zl, IMG, IMG, reps);

    for (o = 0; o < NOPAC; o++) {
        double op = opacities[o];
        density_y[1] = density_y[2] = (float)op;
        CHECK(vpRamp(density_ramp, (int)sizeof(float), 3, density_x,
                     density_y));
        CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05 * op));
        t0 = now_ms();
        CHECK(vpClassifyVolume(vpc));
        printf("\n# O = %.1f (min voxel opacity %.3f): vpClassifyVolume "
               "%.1f ms\n", op, 0.05 * op, now_ms() - t0);
        memset(cfg, 0, sizeof(cfg));
        for (k = 0; k < NCFG; k++) {
            cfg[k].angle = angles[k / NYAW];
            cfg[k].yaw = yaws[k % NYAW];
            for (s = 0; s < NSLOT; s++) {
                cfg[k].t[s] = block + ((size_t)k * NSLOT + s) * 2 * reps;
                cfg[k].tnw[s] = cfg[k].t[s] + reps;
            }
        }
        /* configurations are yaw-major so the shade table changes rarely */
        for (y = 0; y < NYAW; y++) {
            set_model(yaws[y]);
            for (a = 0; a < NANG; a++)
                quality_pass(&cfg[a * NYAW + y], op);
        }
        for (r = 0; r < reps; r++) {
            CHECK(vpClearTimer(vpc, VPTIMER_WARP));
            for (y = 0; y < NYAW; y++) {
                set_model(yaws[y]);
                for (a = 0; a < NANG; a++) {
                    Cfg *c = &cfg[a * NYAW + y];
                    for (i = 0; i < NSLOT; i++) {
                        double ms, nw;
                        s = (i + r) % NSLOT;
                        if (c->failed[s] || render_slot(c, s, op,
                                s < NPAIR ? img_l : s == S_LEFT ? one_l
                                : one_r, img_r, &ms, &nw)) {
                            c->t[s][r] = c->tnw[s][r] = NAN;
                            continue;
                        }
                        c->t[s][r] = ms;
                        c->tnw[s][r] = nw;
                        if (s < NPAIR && fnv1a(img_l, img_r) != c->hash[s])
                            c->unstable[s] = 1;
                    }
                    if (!c->failed[S_LEFT] && !c->failed[S_RIGHT] &&
                        fnv1a(one_l, one_r) != c->hash[S_LEFT])
                        c->unstable[S_LEFT] = c->unstable[S_RIGHT] = 1;
                }
            }
        }

        for (k = 0; k < NCFG; k++)
            summarize(&cfg[k], reps);
        for (a = 0; a < NANG; a++)
            report(&cfg[a * NYAW], op, angles[a], vol, reps, csv, pt[o][a],
                   &copy[o][a]);
    }
    fflush(stdout);

    if ((i = fclose(csv) != 0))
        fprintf(stderr, "bench_stereo: error writing %s\n", csv_path);
    if (write_svg(svg_path, pt, copy, vol)) {
        fprintf(stderr, "bench_stereo: cannot write %s\n", svg_path);
        i = 1;
    }
    printf("\n# wrote %s and %s\n", csv_path, svg_path);
    vpDestroyContext(vpc);
    free(voxels);
    free(scalars);
    free(block);
    return i;
}
