/*
 * bench_stereo.c: speed and accuracy of vpRenderStereo's modes.
 *
 * The reference pipeline of test/data/README, as bench_render.c
 * sets it up, with VP_MAX_RAY_OPACITY 0.95, for maximum voxel opacity O in
 * {1.0, 0.2} (density ramp {0,O,O}, VP_MIN_VOXEL_OPACITY 0.05*O, volume
 * reclassified), eye angles A in {1, 2} degrees and yaws {30, 45, 60, 130,
 * 200, 300}.  Timed: vpRenderStereo in SEPARATE, LEFT_EYE and MIDDLE_EYE
 * modes (NEAREST, LINEAR and SUBPIXEL re-projection), and each eye alone
 * with vpRenderClassifiedVolume (VIEW = Ry(+A/2) left, Ry(-A/2) right).  One
 * untimed pass warms up and gives the images and counters; then, -n times
 * (default 21), every configuration of an O is rendered once, in an order
 * rotated each time so machine noise hits all alike.  A render during
 * which the process was switched out (getrusage ru_nivcsw) is repeated,
 * up to MAX_TRIES times (then the fastest try counts); "ok%" is the share
 * of samples that were not.  Times are medians of CLOCK_MONOTONIC.
 *   V    = 1 - (T_pair - T_left) / T_right  (stereo-notes.md section 0)
 *   Vnw  = the same with each time less its warp: VP_STEREO_LEFT_ and
 *          _RIGHT_WARP_TIME for pairs, VPTIMER_WARP deltas for singles
 *   Vcpu = the same with CLOCK_PROCESS_CPUTIME_ID times (less sensitive
 *          to other processes on a busy machine)
 *   free re-projection: the V and Vnw of a pair costing T_left plus the
 *          right eye's own clear, depth cue and warp (VPTIMER_CLEAR,
 *          _DEPTHCUE and _WARP deltas of its single render), which every
 *          mode has to pay: the ceiling of V for this design
 * PSNR (full image; "fg": pixels non-zero in either image), SSIM and max
 * error are against VP_STEREO_SEPARATE; "copy" is right := exact left.
 * Summaries are medians over the off-axis yaws (max error and ok%: the
 * worst; V from the median times); yaw 45, where the eyes may fall on
 * different axes, is shown on its own.
 *
 * Usage: bench_stereo [-n reps] [-t threads] [-v] [-csv file] [-svg file]
 *                     [-den path]
 * -t sets VP_NUM_THREADS for every render, pairs and single eyes alike
 * (default 1); Vcpu then counts every thread's CPU time, the polling at
 * the stereo pass's barrier included, and means little.
 * Defaults: bench_stereo.csv, bench_stereo.svg (current directory) and
 * $VP_TEST_DATA/brainsmall.den, else test-data/brainsmall.den (scene.h,
 * ref_default_den); else the built-in phantom.
 */
#define _XOPEN_SOURCE 700          /* getrusage */

#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <sys/resource.h>

#include <volpack.h>

#include "bench_metrics.h"
#include "phantom.h"
#include "scene.h"

#define IMG 256
#define NOPAC 2
#define NANG 2
#define NYAW 6
#define NCFG (NANG * NYAW)
#define NPAIR 7                 /* pair configurations */
#define NSLOT (NPAIR + 2)       /* ... and the two single-eye renders */
#define S_LEFT NPAIR
#define S_RIGHT (NPAIR + 1)
#define YAW_SPLIT 45
#define MAX_TRIES 5             /* per timed render, see render_slot */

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
    { "LEFT+SUB", "L-S", VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL },
    { "MID+SUB", "M-S", VP_STEREO_MIDDLE_EYE, VP_REPROJECT_SUBPIXEL },
};

/* The numbers reported for one (configuration, mode), in CSV order. */
enum { N_TP, N_TL, N_TR, N_WP, N_WL, N_WR, N_V, N_VNW, N_PSL, N_PSR, N_FGL,
       N_FGR, N_SSL, N_SSR, N_MEL, N_MER, N_CL, N_CR, N_CS, N_CPS, N_CFG,
       N_CSS, N_SDL, N_SDR, N_FAIL, N_CTP, N_CTL, N_CTR, N_VCPU, N_CLEAN,
       N_FXR, N_VMAX, N_VNWMAX, NNUM };

/* One timed render. */
typedef struct {
    double ms, nw, cpu;     /* wall, wall less the warp, CPU time */
    double fixed;           /* singles: clear + depth cue + warp timers */
    int clean;              /* not switched out meanwhile */
} Sample;

/* One (O, A, yaw): its samples and, per pair mode, its numbers. */
typedef struct {
    double angle;
    int yaw;
    Sample *smp[NSLOT];                 /* per repetition */
    int failed[NSLOT], policy[NPAIR];
    double num[NPAIR][NNUM];
} Cfg;

static RefScene scene;            /* the reference pipeline (scene.h) */
static vpContext *vpc;
static int verbose;
static long nrender, nrepeat, nstill;   /* render_slot's statistics */
static unsigned char img_l[IMG * IMG], img_r[IMG * IMG];
static unsigned char ref_l[IMG * IMG], ref_r[IMG * IMG];
static unsigned char one_l[IMG * IMG], one_r[IMG * IMG];

static double now_ms_clock(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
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

/* Involuntary context switches of this process (all its threads). */
static long ivcsw(void)
{
    struct rusage ru;
    return getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_nivcsw : 0;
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
/* a scene.c step: the failing call is in scene.step */
#define SCENE(call) \
    do { vpResult r_ = (call); if (failed_call(r_, scene.step)) exit(1); } \
    while (0)

static void usage(void)
{
    fprintf(stderr, "usage: bench_stereo [-n reps] [-t threads] [-v] "
            "[-csv file] [-svg file] [-den path] [brainsmall.den]\n");
    exit(2);
}

static void set_model(int yaw)
{
    SCENE(ref_model(&scene, (double)yaw, -15.0));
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
 * Render one slot of c into (l, r) (singles: into l).  *x gets the wall
 * time, the wall time less the warp, the process CPU time (which leaves
 * out the time the process was switched out) and whether it was not
 * switched out.  Returns nonzero on failure, which is reported and
 * remembered in c->failed.
 */
static int render_once(Cfg *c, int s, double op, unsigned char *l,
                       unsigned char *r, Sample *x)
{
    char what[160];
    vpResult res;
    double t0, t1, c0, c1;
    int w0 = 0, w1 = 0, wl = 0, wr = 0, stereo = s < NPAIR;
    int f0[2] = { 0, 0 }, f1[2] = { 0, 0 };
    long cs;

    snprintf(what, sizeof(what), "%s (%s, O=%.1f, A=%g, yaw=%d)",
             stereo ? "vpRenderStereo" : "vpRenderClassifiedVolume",
             stereo ? pairs[s].name : s == S_LEFT ? "left eye"
             : "right eye", op, c->angle, c->yaw);
    if (stereo) {
        set_view(0.0);
        CHECK(vpSetd(vpc, VP_STEREO_ANGLE, c->angle));
        CHECK(vpSeti(vpc, VP_STEREO_MODE, pairs[s].mode));
        CHECK(vpSeti(vpc, VP_STEREO_REPROJECTION, pairs[s].reproj));
    } else {
        set_view(s == S_LEFT ? 0.5 * c->angle : -0.5 * c->angle);
        CHECK(vpSetImage(vpc, l, IMG, IMG, IMG, VP_LUMINANCE));
        CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w0));
        CHECK(vpGetTimer(vpc, VPTIMER_CLEAR, &f0[0]));
        CHECK(vpGetTimer(vpc, VPTIMER_DEPTHCUE, &f0[1]));
    }
    cs = ivcsw();
    c0 = now_ms_clock(CLOCK_PROCESS_CPUTIME_ID);
    t0 = now_ms_clock(CLOCK_MONOTONIC);
    res = stereo ? vpRenderStereo(vpc, l, r) : vpRenderClassifiedVolume(vpc);
    t1 = now_ms_clock(CLOCK_MONOTONIC);
    c1 = now_ms_clock(CLOCK_PROCESS_CPUTIME_ID);
    x->clean = ivcsw() == cs;
    if (failed_call(res, what)) {
        c->failed[s] = 1;
        return 1;
    }
    if (stereo) {
        CHECK(vpGeti(vpc, VP_STEREO_LEFT_WARP_TIME, &wl));
        CHECK(vpGeti(vpc, VP_STEREO_RIGHT_WARP_TIME, &wr));
        w1 = w0 + wl + wr;
    } else {
        CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w1));
        CHECK(vpGetTimer(vpc, VPTIMER_CLEAR, &f1[0]));
        CHECK(vpGetTimer(vpc, VPTIMER_DEPTHCUE, &f1[1]));
        set_view(0.0);
    }
    x->ms = t1 - t0;
    x->nw = x->ms - (w1 - w0) * 1e-3;
    x->cpu = c1 - c0;
    x->fixed = stereo ? NAN
             : (w1 - w0 + f1[0] - f0[0] + f1[1] - f0[1]) * 1e-3;
    return 0;
}

/*
 * render_once, repeated while the render was switched out (on a busy
 * machine that hits the longer renders more often, and medians do not
 * remove it), at most MAX_TRIES times; if every try was, the fastest.
 */
static int render_slot(Cfg *c, int s, double op, unsigned char *l,
                       unsigned char *r, Sample *x)
{
    Sample y;
    int tries = 0;

    x->ms = INFINITY;
    do {
        if (render_once(c, s, op, l, r, &y))
            return 1;
        if (y.clean || y.ms < x->ms)
            *x = y;
    } while (!y.clean && ++tries < MAX_TRIES);
    nrender++;
    nrepeat += tries;
    nstill += !y.clean;
    return 0;
}

/* Quality of im against ref into q[N_PSL + e] ... (e: 0 left, 1 right) */
static void eye_metrics(double *q, int e, const unsigned char *im,
                        const unsigned char *ref)
{
    q[N_PSL + e] = bm_psnr(im, ref, IMG, IMG, IMG);
    q[N_FGL + e] = bm_psnr_fg(im, ref, IMG, IMG, IMG);
    q[N_SSL + e] = bm_ssim(im, ref, IMG, IMG, IMG);
    q[N_MEL + e] = bm_max_error(im, ref, IMG, IMG, IMG);
}

/* The untimed pass: warm-up, images, metrics, counters, policies. */
static void quality_pass(Cfg *c, double op)
{
    Sample x;
    double base[NNUM];
    int m, i, n[3];

    for (i = 0; i < NNUM; i++)
        base[i] = NAN;
    for (m = 0; m < NPAIR; m++) {       /* SEPARATE first: the reference */
        unsigned char *l = m ? img_l : ref_l, *r = m ? img_r : ref_r;
        double *q = c->num[m];
        memcpy(q, base, sizeof(base));
        if (render_slot(c, m, op, l, r, &x))
            continue;
        CHECK(vpGeti(vpc, VP_STEREO_AXIS_POLICY, &c->policy[m]));
        CHECK(vpGeti(vpc, VP_STEREO_LEFT_COMPOSITES, &n[0]));
        CHECK(vpGeti(vpc, VP_STEREO_RIGHT_COMPOSITES, &n[1]));
        CHECK(vpGeti(vpc, VP_STEREO_SEGMENT_COMPOSITES, &n[2]));
        for (i = 0; i < 3; i++)
            q[N_CL + i] = n[i];
        if (!c->failed[0]) {
            eye_metrics(q, 0, l, ref_l);
            eye_metrics(q, 1, r, ref_r);
        }
    }
    if (c->failed[0])
        return;
    /* per configuration: the copy baseline and single vs SEPARATE */
    base[N_CPS] = bm_psnr(ref_l, ref_r, IMG, IMG, IMG);
    base[N_CFG] = bm_psnr_fg(ref_l, ref_r, IMG, IMG, IMG);
    base[N_CSS] = bm_ssim(ref_l, ref_r, IMG, IMG, IMG);
    if (render_slot(c, S_LEFT, op, one_l, NULL, &x) == 0 &&
        render_slot(c, S_RIGHT, op, one_r, NULL, &x) == 0) {
        base[N_SDL] = bm_max_error(one_l, ref_l, IMG, IMG, IMG);
        base[N_SDR] = bm_max_error(one_r, ref_r, IMG, IMG, IMG);
    }
    for (m = 0; m < NPAIR; m++)
        for (i = N_CPS; i <= N_SDR; i++)
            c->num[m][i] = base[i];
}

/* He and Kaufman's timesaving, T_right as the denominator */
static double timesaving(double pair, double left, double right)
{
    return 1.0 - (pair - left) / right;
}

/* The V a pair would have if re-projecting the right eye cost nothing:
 * T_pair = T_left + the right eye's own clear, depth cue and warp, which
 * every mode needs (each eye has its own intermediate image and warp).
 * Vnw's ceiling: the same without either warp. */
static void vmax(double *q)
{
    q[N_VMAX] = timesaving(q[N_TL] + q[N_FXR], q[N_TL], q[N_TR]);
    q[N_VNWMAX] = timesaving(q[N_TL] - q[N_WL] + q[N_FXR] - q[N_WR],
                             q[N_TL] - q[N_WL], q[N_TR] - q[N_WR]);
}

/* The medians of the samples into c->num. */
static void summarize(Cfg *c, int reps)
{
    double md[NSLOT], nw[NSLOT], cp[NSLOT], fx[NSLOT], ok[NSLOT], *v;
    int s, r, k;

    if ((v = malloc(sizeof(double) * 4 * (size_t)reps)) == NULL)
        exit(1);
    for (s = 0; s < NSLOT; s++) {
        for (r = k = 0; r < reps; r++) {
            const Sample *x = &c->smp[s][r];
            v[r] = x->ms;
            v[reps + r] = x->nw;
            v[2 * reps + r] = x->cpu;
            v[3 * reps + r] = x->fixed;
            k += x->clean;
        }
        md[s] = c->failed[s] ? NAN : median(v, reps);
        nw[s] = c->failed[s] ? NAN : median(v + reps, reps);
        cp[s] = c->failed[s] ? NAN : median(v + 2 * reps, reps);
        fx[s] = c->failed[s] ? NAN : median(v + 3 * reps, reps);
        ok[s] = (double)k / reps;
    }
    free(v);
    for (s = 0; s < NPAIR; s++) {
        double *q = c->num[s];
        q[N_TP] = md[s];
        q[N_TL] = md[S_LEFT];
        q[N_TR] = md[S_RIGHT];
        q[N_WP] = md[s] - nw[s];
        q[N_WL] = md[S_LEFT] - nw[S_LEFT];
        q[N_WR] = md[S_RIGHT] - nw[S_RIGHT];
        q[N_V] = timesaving(md[s], md[S_LEFT], md[S_RIGHT]);
        q[N_VNW] = timesaving(nw[s], nw[S_LEFT], nw[S_RIGHT]);
        q[N_FAIL] = c->failed[s] || c->failed[S_LEFT] || c->failed[S_RIGHT];
        q[N_CTP] = cp[s];
        q[N_CTL] = cp[S_LEFT];
        q[N_CTR] = cp[S_RIGHT];
        q[N_VCPU] = timesaving(cp[s], cp[S_LEFT], cp[S_RIGHT]);
        q[N_CLEAN] = fmin(ok[s], fmin(ok[S_LEFT], ok[S_RIGHT]));
        q[N_FXR] = fx[S_RIGHT];
        vmax(q);
    }
}

static const char *csv_header =
    "volume,opacity,angle,yaw,mode,axes,reps,t_pair_ms,t_left_ms,"
    "t_right_ms,warp_pair_ms,warp_left_ms,warp_right_ms,V,V_nowarp,"
    "psnr_left,psnr_right,psnr_fg_left,psnr_fg_right,ssim_left,ssim_right,"
    "maxerr_left,maxerr_right,left_composites,right_composites,"
    "segment_composites,copy_psnr,copy_psnr_fg,copy_ssim,"
    "single_vs_separate_left,single_vs_separate_right,failed,cpu_pair_ms,"
    "cpu_left_ms,cpu_right_ms,V_cpu,clean_fraction,fixed_right_ms,V_max,"
    "V_nowarp_max\n";

/* Medians over the off-axis yaws (max errors and flags: the worst). */
static void offaxis_numbers(const Cfg *cfg, int m, double *out)
{
    double col[NYAW], s[NYAW][NNUM];
    int i, y, n = 0;
    for (y = 0; y < NYAW; y++)
        if (yaws[y] != YAW_SPLIT)
            memcpy(s[n++], cfg[y].num[m], sizeof(s[0]));
    for (i = 0; i < NNUM; i++) {
        for (y = 0; y < n; y++)
            col[y] = s[y][i];
        out[i] = median(col, n);
        if (i == N_MEL || i == N_MER || (i >= N_SDL && i <= N_FAIL))
            for (y = 0, out[i] = NAN; y < n; y++)
                out[i] = fmax(out[i], col[y]);      /* NaNs ignored */
        if (i == N_CLEAN)
            for (y = 0, out[i] = NAN; y < n; y++)
                out[i] = fmin(out[i], col[y]);
    }
    /* V from the summary times themselves, so each row is consistent */
    out[N_V] = timesaving(out[N_TP], out[N_TL], out[N_TR]);
    out[N_VNW] = timesaving(out[N_TP] - out[N_WP], out[N_TL] - out[N_WL],
                            out[N_TR] - out[N_WR]);
    out[N_VCPU] = timesaving(out[N_CTP], out[N_CTL], out[N_CTR]);
    vmax(out);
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
        printf("  %-10s FAILED (see the error messages)\n", label);
        return;
    }
    snprintf(me, sizeof(me), "%.0f/%.0f", s[N_MEL], s[N_MER]);
    printf("  %-10s %6.3f %6.3f %6.3f %6.1f %6.1f %6.1f %4.0f %6.1f %6.1f "
           "%6.1f %7.4f %7.4f %7s %7.0f %7.0f %7.0f  %s\n", label, s[N_TP],
           s[N_TL], s[N_TR], 100 * s[N_V], 100 * s[N_VNW], 100 * s[N_VCPU],
           100 * s[N_CLEAN], s[N_PSL], s[N_PSR], s[N_FGR], s[N_SSL],
           s[N_SSR], me, s[N_CL], s[N_CR], s[N_CS], policy_name(policy));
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
           "300 (maxE L/R: worst; ok%%: lowest)\n  %-10s %6s %6s %6s %6s "
           "%6s %6s %4s %6s %6s %6s %7s %7s %7s %7s %7s %7s  %s\n", op, ang,
           "mode", "Tpair", "Tleft", "Tright", "V%", "Vnw%", "Vcpu%", "ok%",
           "PSNR_L", "PSNR_R", "fg_R", "SSIM_L", "SSIM_R", "maxE", "comp_L",
           "comp_R", "segs", "axes");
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
    printf("  free re-projection (T_pair = Tleft + the right eye's own "
           "clear, depth cue and warp, %.3f ms): V %.1f%%, Vnw %.1f%%\n",
           s[N_FXR], 100 * s[N_VMAX], 100 * s[N_VNWMAX]);
    for (y = 0; y < NYAW; y++) {
        Cfg *c = &cfg[y];
        int split = c->yaw == YAW_SPLIT;
        snprintf(yawbuf, sizeof(yawbuf), "%d", c->yaw);
        if (split || verbose)
            printf("  yaw %d%s: copy PSNR %.1f dB (fg %.1f), SSIM %.4f\n",
                   c->yaw, split ? " (the eyes may use different principal "
                   "axes)" : "", c->num[0][N_CPS], c->num[0][N_CFG],
                   c->num[0][N_CSS]);
        for (m = 0; m < NPAIR; m++) {
            csv_row(csv, vol, op, ang, yawbuf, m, reps, c->policy[m],
                    c->num[m]);
            if (split || verbose)
                print_row(pairs[m].name, c->num[m], c->policy[m]);
        }
        if (c->num[0][N_SDL] > 0 || c->num[0][N_SDR] > 0)
            printf("  ! yaw %d: SEPARATE differs from the single renders by "
                   "up to %.0f/%.0f (L/R)\n", c->yaw, c->num[0][N_SDL],
                   c->num[0][N_SDR]);
    }
}

/* A 1, 2 or 5 times a power of ten step giving about 6 ticks. */
static double nice_step(double lo, double hi)
{
    double raw = (hi - lo) / 6, p = pow(10, floor(log10(raw)));
    return raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p
         : 10 * p;
}

static void svg_text(FILE *f, double x, double y, const char *anchor,
                     const char *fill, const char *text)
{
    fprintf(f, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"%s\" fill=\"%s\">"
            "%s</text>\n", x, y, anchor, fill, text);
}

static void svg_line(FILE *f, double x1, double y1, double x2, double y2,
                     const char *stroke, int dashed)
{
    fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
            "stroke=\"%s\"%s/>\n", x1, y1, x2, y2, stroke,
            dashed ? " stroke-dasharray=\"5,4\"" : "");
}

static int write_svg(const char *path, double pt[NOPAC][NANG][NPAIR][2],
                     double copy[NOPAC][NANG], const char *vol)
{
    static const char *colours[4] = { "#1f77b4", "#d62728", "#2ca02c",
                                      "#9467bd" };
    const double W = 760, H = 500, L = 70, R = 170, T = 50, B = 60;
    double xmax = 0, ylo = 1e9, yhi = -1e9, step, v, top, band;
    char buf[160];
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
    top = yhi + (yhi - ylo) * 0.16;         /* a band for "exact" (inf) */
    band = yhi + 0.7 * (top - yhi);
#define SX(x) (L + (x) / xmax * (W - L - R))
#define SY(y) (H - B - ((y) - ylo) / (top - ylo) * (H - T - B))
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
            "height=\"%.0f\" font-family=\"sans-serif\" font-size=\"11\">\n"
            "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n<rect "
            "x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" fill=\"none"
            "\" stroke=\"black\"/>\n", W, H, L, T, W - L - R, H - T - B);
    snprintf(buf, sizeof(buf), "vpRenderStereo, %s 256x256: time of the "
             "pair against right-eye PSNR", vol);
    svg_text(f, L, 22, "start", "black", buf);
    svg_text(f, L, 38, "start", "#555", "medians over yaws 30, 60, 130, "
             "200, 300; PSNR against VP_STEREO_SEPARATE; dashed: copy left "
             "as right");
    for (step = nice_step(0, xmax), v = 0; v <= xmax + 1e-9; v += step) {
        svg_line(f, SX(v), T, SX(v), H - B, "#ddd", 0);
        snprintf(buf, sizeof(buf), "%g", v);
        svg_text(f, SX(v), H - B + 15, "middle", "black", buf);
    }
    step = nice_step(ylo, yhi);
    for (v = ceil(ylo / step) * step; v <= yhi + 1e-9; v += step) {
        svg_line(f, L, SY(v), W - R, SY(v), "#ddd", 0);
        snprintf(buf, sizeof(buf), "%g", v);
        svg_text(f, L - 5, SY(v) + 4, "end", "black", buf);
    }
    svg_line(f, L, SY(yhi), W - R, SY(yhi), "#999", 0);
    svg_text(f, L - 5, SY(band) + 4, "end", "black", "exact");
    svg_text(f, (L + W - R) / 2, H - 20, "middle", "black",
             "time of the pair (ms, median)");
    fprintf(f, "<text transform=\"translate(18,%.1f) rotate(-90)\" text-"
            "anchor=\"middle\">right-eye PSNR (dB)</text>\n", (T + H - B) / 2);
    for (o = 0, k = 0; o < NOPAC; o++)
        for (a = 0; a < NANG; a++, k++) {
            const char *col = colours[k];
            if (isfinite(copy[o][a]))
                svg_line(f, L, SY(copy[o][a]), W - R, SY(copy[o][a]), col, 1);
            for (m = 0; m < NPAIR; m++) {
                double x = pt[o][a][m][0], y = pt[o][a][m][1];
                int exact = isinf(y) && y > 0;
                if (!isfinite(x) || !(isfinite(y) || exact))
                    continue;
                y = exact ? band : y;
                fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\""
                        "%s\"/>\n", SX(x), SY(y), col);
                /* exact points of all series share a height: stagger */
                svg_text(f, SX(x) + 6, SY(y) - 4 + (exact ? 9 * k : 0),
                         "start", col, pairs[m].tag);
            }
            fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\""
                    "/>\n", W - R + 15, T + 10 + 18.0 * k, col);
            snprintf(buf, sizeof(buf), "O = %.1f, A = %g deg", opacities[o],
                     angles[a]);
            svg_text(f, W - R + 24, T + 14 + 18.0 * k, "start", "black", buf);
        }
    svg_text(f, W - R + 10, T + 100, "start", "#555", "SEP separate,");
    svg_text(f, W - R + 10, T + 114, "start", "#555", "L- left eye, M- middle");
    svg_text(f, W - R + 10, T + 128, "start", "#555", "-N nearest, -L linear");
#undef SX
#undef SY
    fputs("</svg>\n", f);
    return fclose(f) != 0;
}

int main(int argc, char **argv)
{
    const char *den = NULL, *csv_path = "bench_stereo.csv";
    const char *svg_path = "bench_stereo.svg", *vol = "brainsmall";
    char den_buf[4096];
    int reps = 21, threads = 1, i, o, a, y, s, r, k;
    Cfg cfg[NCFG];
    double pt[NOPAC][NANG][NPAIR][2];
    double copy[NOPAC][NANG], t0;
    Sample *block;
    FILE *csv;

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) {
            reps = atoi(argv[++i]);
            if (reps < 1)
                usage();
        } else if (!strcmp(argv[i], "-t") && i + 1 < argc) {
            threads = atoi(argv[++i]);
            if (threads < 1)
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
    if (den == NULL)
        den = ref_default_den(den_buf, sizeof(den_buf));
    if (den == NULL || ref_load(&scene, den, 0) != 0) {
        printf("# NOTE: cannot read %s: using the built-in phantom, not "
               "brainsmall\n", den != NULL ? den : "brainsmall.den");
        vol = "phantom";
        if (ref_load(&scene, NULL, PHANTOM_DEFAULT_SIZE) != 0) {
            fprintf(stderr, "bench_stereo: out of memory\n");
            return 1;
        }
    }
    block = malloc(sizeof(Sample) * (size_t)reps * NCFG * NSLOT);
    if (block == NULL) {
        fprintf(stderr, "bench_stereo: out of memory\n");
        return 1;
    }
    if ((csv = fopen(csv_path, "w")) == NULL) {
        fprintf(stderr, "bench_stereo: cannot write %s\n", csv_path);
        return 1;
    }
    fputs(csv_header, csv);

    /* ---- the reference pipeline (scene.h); classified per O below ---- */
    SCENE(ref_layout(&scene, 2));
    vpc = scene.vpc;
    SCENE(ref_normals(&scene));
    SCENE(ref_shading(&scene));
    SCENE(ref_view(&scene));
    CHECK(vpSetImage(vpc, one_l, IMG, IMG, IMG, VP_LUMINANCE));
    CHECK(vpSeti(vpc, VP_NUM_THREADS, threads));

    printf("# bench_stereo: %s %dx%dx%d, %dx%d VP_LUMINANCE, "
           "VP_MAX_RAY_OPACITY 0.95, %d timed reps after 1 warm-up, "
           "%d thread%s, configurations interleaved\n# times in ms (medians), V = 1 - "
           "(Tpair - Tleft)/Tright, Vnw without warp time, Vcpu from CPU "
           "time; ok%% = share of samples not switched out; quality vs "
           "VP_STEREO_SEPARATE\n", vol, scene.xlen, scene.ylen, scene.zlen,
           IMG, IMG, reps, threads, threads == 1 ? "" : "s");

    for (o = 0; o < NOPAC; o++) {
        double op = opacities[o];
        SCENE(ref_classifier(&scene, op));
        t0 = now_ms_clock(CLOCK_MONOTONIC);
        CHECK(vpClassifyVolume(vpc));
        printf("\n# O = %.1f (min voxel opacity %.3f): vpClassifyVolume "
               "%.1f ms\n", op, 0.05 * op, now_ms_clock(CLOCK_MONOTONIC) - t0);
        memset(cfg, 0, sizeof(cfg));
        for (k = 0; k < NCFG; k++) {
            cfg[k].angle = angles[k / NYAW];
            cfg[k].yaw = yaws[k % NYAW];
            for (s = 0; s < NSLOT; s++) {
                cfg[k].smp[s] = block + ((size_t)k * NSLOT + s) * reps;
            }
        }
        /* configurations are yaw-major so the shade table changes rarely */
        for (y = 0; y < NYAW; y++) {
            set_model(yaws[y]);
            for (a = 0; a < NANG; a++)
                quality_pass(&cfg[a * NYAW + y], op);
        }
        nrender = nrepeat = nstill = 0;
        for (r = 0; r < reps; r++) {
            CHECK(vpClearTimer(vpc, VPTIMER_WARP));
            for (y = 0; y < NYAW; y++) {
                set_model(yaws[y]);
                for (a = 0; a < NANG; a++) {
                    Cfg *c = &cfg[a * NYAW + y];
                    for (i = 0; i < NSLOT; i++) {
                        Sample x = { NAN, NAN, NAN, NAN, 0 };
                        s = (i + r) % NSLOT;
                        if (c->failed[s] || render_slot(c, s, op,
                                s < NPAIR ? img_l : s == S_LEFT ? one_l
                                : one_r, img_r, &x))
                            x.ms = x.nw = x.cpu = NAN;
                        c->smp[s][r] = x;
                    }
                }
            }
        }

        printf("# %ld timed renders; %ld repeated after an involuntary "
               "context switch; %ld still switched out after %d tries\n",
               nrender, nrepeat, nstill, MAX_TRIES);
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
    ref_free(&scene);
    free(block);
    return i;
}
