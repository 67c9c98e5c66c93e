/*
 * test_composite_stereo.c: nearest re-projection with segments read off
 * the rendered pixel's sums (src/composite_stereo.c), against
 *   - the images the library wrote before it read segments off the sums
 *     (test/data/stereo-before.raw.gz: how they were made is in
 *     test/data/README), which differ from today's by rounding only;
 *   - the same render with every segment an explicit accumulator
 *     (vp_test_explicit_segments), at the extremes: opacity-1 voxels,
 *     VP_MAX_RAY_OPACITY 1.0 (rays to 1 - 2^-14, so pixels pass the guard
 *     1 - 1/32 and their segments become explicit there), angles 0.05, 1
 *     and 20 degrees (20: an offset change every few slices, so segments
 *     open at every opacity, just above and just below the guard), views
 *     exactly at 45 degrees, grey and RGB.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "vp_internal.h"
#include "testutil.h"

#define N (TU_IMAGE_SIZE * TU_IMAGE_SIZE)

static unsigned char L[N], R[N], LS[N], RS[N], LX[N], RX[N];

static void stereo(vpContext *vpc, int mode, int reproj, double angle,
                   unsigned char *l, unsigned char *r)
{
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, reproj), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, angle), VP_OK);
    memset(l, 0xA5, N);
    memset(r, 0x5A, N);
    assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
}

/* ---- against the previous library ---- */

/* the stored images: per opacity (1.0, 0.2) and yaw, the LEFT+NEAREST
 * right eye, the MIDDLE+NEAREST left and right eyes and the
 * LEFT+SUBPIXEL right eye, 256x256 bytes each, at 1 degree */
static const double before_opacity[] = { 1.0, 0.2 };
static const int before_yaws[] = { 30, 90, 130, 300 };
#define NBO 2
#define NBY 4
#define NBI 4

static unsigned char *load_before(void)
{
    char *path = tu_data_path("stereo-before.raw");
    const size_t n = (size_t)NBO * NBY * NBI * N;
    unsigned char *buf = malloc(n);
    FILE *f;
    if (path == NULL || buf == NULL)
        fail_msg("out of memory");
    f = fopen(path, "rb");
    if (f == NULL)
        fail_msg("%s: cannot be read (make check unpacks it from "
                 "test/data/stereo-before.raw.gz)", path);
    if (fread(buf, 1, n, f) != n)
        fail_msg("%s: shorter than %zu bytes", path, n);
    fclose(f);
    free(path);
    return buf;
}

/* LEFT+NEAREST within 0.05 dB (PSNR against SEPARATE) of the previous
 * library's, and sub-pixel images, whose kernels did not change, byte for
 * byte.  Measured ("before" lines): LEFT+NEAREST within 0.016 dB.  The
 * middle eye's previous kernel closed each target's segment on the sample
 * that filled the target pixel; read off the middle pixel's sums, a
 * segment closes at the next offset change or where the middle pixel
 * fills, as the left-eye mode's always did, so a target pixel fuller than
 * the middle one takes a few more samples: measured down to 0.098 dB
 * below (O 0.2, yaw 300), within 0.01 dB at O 1.0; the bar 0.15 below
 * and 0.05 above. */
static void test_against_previous_library(void **state)
{
    unsigned char *before = load_before();
    int o, y, measured = 0;
    (void)state;
    for (o = 0; o < NBO; o++) {
        tu_brain *b = NULL;
        TU_BRAIN_OR_FAIL(before_opacity[o], &b);
        for (y = 0; y < NBY; y++) {
            const unsigned char *old =
                before + ((size_t)(o * NBY + y) * NBI) * N;
            double pn[3], po[3];
            assert_int_equal(tu_brain_set_model(b, before_yaws[y]), VP_OK);
            stereo(b->vpc, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1.0,
                   LS, RS);
            stereo(b->vpc, VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST, 1.0,
                   L, R);
            pn[0] = tu_psnr(R, RS, N);
            po[0] = tu_psnr(old, RS, N);
            stereo(b->vpc, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST, 1.0,
                   L, R);
            pn[1] = tu_psnr(L, LS, N);
            po[1] = tu_psnr(old + N, LS, N);
            pn[2] = tu_psnr(R, RS, N);
            po[2] = tu_psnr(old + 2 * N, RS, N);
            print_message("# before O %.1f yaw %3d: LEFT+NEAREST R %.3f "
                          "(was %.3f), MIDDLE+NEAREST %.3f / %.3f (was %.3f "
                          "/ %.3f) dB\n", before_opacity[o], before_yaws[y],
                          pn[0], po[0], pn[1], pn[2], po[1], po[2]);
            if (fabs(pn[0] - po[0]) > 0.05)
                fail_msg("O %.1f yaw %d: LEFT+NEAREST moved by %.3f dB",
                         before_opacity[o], before_yaws[y], pn[0] - po[0]);
            if (pn[1] < po[1] - 0.15 || pn[2] < po[2] - 0.15 ||
                pn[1] > po[1] + 0.05 || pn[2] > po[2] + 0.05)
                fail_msg("O %.1f yaw %d: MIDDLE+NEAREST moved by %.3f / "
                         "%.3f dB", before_opacity[o], before_yaws[y],
                         pn[1] - po[1], pn[2] - po[2]);
            stereo(b->vpc, VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL, 1.0,
                   L, R);
            if (memcmp(R, old + 3 * N, N) != 0)
                fail_msg("O %.1f yaw %d: LEFT+SUBPIXEL changed in %zu pixels",
                         before_opacity[o], before_yaws[y],
                         tu_count_diff(R, old + 3 * N, N));
            measured++;
        }
        tu_brain_free(b);
    }
    assert_int_equal(measured, NBO * NBY);
    free(before);
}

/* ---- read off the sums against explicit accumulators ---- */

/* One configuration both ways: the largest byte difference of either
 * image (the left eye of LEFT_EYE must be the same bytes), and the lower
 * PSNR of the two, into *maxd and *psnr. */
static void both_ways(vpContext *vpc, int mode, double angle, int *maxd,
                      double *psnr, size_t n)
{
    size_t i;
    int d = 0;
    vp_test_explicit_segments = 1;
    stereo(vpc, mode, VP_REPROJECT_NEAREST, angle, LX, RX);
    vp_test_explicit_segments = 0;
    stereo(vpc, mode, VP_REPROJECT_NEAREST, angle, L, R);
    if (mode == VP_STEREO_LEFT_EYE)
        assert_memory_equal(L, LX, n);
    for (i = 0; i < n; i++) {
        const int a = abs((int)L[i] - (int)LX[i]);
        const int b = abs((int)R[i] - (int)RX[i]);
        if (a > d) d = a;
        if (b > d) d = b;
    }
    *maxd = d;
    {
        const double pl = tu_psnr(L, LX, n), pr = tu_psnr(R, RX, n);
        *psnr = pl < pr ? pl : pr;
    }
}

/* The middle eye both ways against SEPARATE at the angle: how much lower
 * the sums' PSNR is than the explicit one's (the lower of the eyes). */
static double mid_loss(vpContext *vpc, double angle)
{
    double px, pn;
    stereo(vpc, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, angle, LS, RS);
    vp_test_explicit_segments = 1;
    stereo(vpc, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST, angle, LX, RX);
    vp_test_explicit_segments = 0;
    stereo(vpc, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST, angle, L, R);
    px = fmin(tu_psnr(LX, LS, N), tu_psnr(RX, RS, N));
    pn = fmin(tu_psnr(L, LS, N), tu_psnr(R, RS, N));
    return isinf(px) && isinf(pn) ? 0.0 : px - pn;
}

/* brainsmall: O 1.0 and 0.2, ray cutoffs 0.95 and 1.0 (pixels cross the
 * guard and their segments go on explicitly), angles 0.05, 1 and 20, yaws
 * 30, 45 (at 1 and 20 degrees the eyes fall on two axes: both rendered
 * exactly), 90 and 130.  Left-eye mode, against explicit segments:
 * measured at most 1 grey level apart, at least 91.5 dB (the bars: 1
 * level, 55 dB).  Middle eye: its explicit kernel closed each segment on
 * the sample that filled the target pixel, the sums at the next offset
 * change or where the middle pixel fills (test_against_previous_library),
 * so both are held against SEPARATE: measured at most 0.257 dB below the
 * explicit one (the bar 0.35). */
static void test_sums_match_explicit(void **state)
{
    static const double opac[] = { 1.0, 0.2 }, cut[] = { 0.95, 1.0 };
    static const double ang[] = { 0.05, 1.0, 20.0 };
    static const int yaw[] = { 30, 45, 90, 130 };
    static const int mode[] = { VP_STEREO_LEFT_EYE, VP_STEREO_MIDDLE_EYE };
    int o, c, a, y, m, worst = 0, runs = 0;
    double lowest = INFINITY, mid_worst = -INFINITY;
    (void)state;
    for (o = 0; o < 2; o++) {
        tu_brain *b = NULL;
        TU_BRAIN_OR_FAIL(opac[o], &b);
        for (c = 0; c < 2; c++) {
            assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, cut[c]),
                             VP_OK);
            for (y = 0; y < 4; y++) {
                assert_int_equal(tu_brain_set_model(b, yaw[y]), VP_OK);
                for (a = 0; a < 3; a++)
                    for (m = 0; m < 2; m++) {
                        int d, policy;
                        double p;
                        both_ways(b->vpc, mode[m], ang[a], &d, &p, N);
                        assert_int_equal(vpGeti(b->vpc, VP_STEREO_AXIS_POLICY,
                                                &policy), VP_OK);
                        if (yaw[y] == 45 && ang[a] >= 1.0 &&
                            policy != VP_STEREO_FELL_BACK)
                            fail_msg("yaw 45, %g deg: no fall-back", ang[a]);
                        if (policy == VP_STEREO_FELL_BACK && d != 0)
                            fail_msg("fall-back renders differ");
                        if (mode[m] == VP_STEREO_MIDDLE_EYE) {
                            /* against SEPARATE, not against the explicit
                             * middle eye (it closed segments per sample) */
                            const double q = mid_loss(b->vpc, ang[a]);
                            if (q > mid_worst) mid_worst = q;
                            if (q > 0.35)
                                fail_msg("O %.1f cutoff %.2f yaw %d %g deg: "
                                         "middle eye %.3f dB below the "
                                         "explicit one", opac[o], cut[c],
                                         yaw[y], ang[a], q);
                            runs++;
                            continue;
                        }
                        if (d > worst) worst = d;
                        if (p < lowest) lowest = p;
                        if (d > 1 || p < 55.0)
                            fail_msg("O %.1f cutoff %.2f yaw %d %g deg mode "
                                     "%d: %d levels apart, %.2f dB", opac[o],
                                     cut[c], yaw[y], ang[a], mode[m], d, p);
                        runs++;
                    }
            }
        }
        tu_brain_free(b);
    }
    print_message("# sums against explicit segments, brainsmall: %d runs, "
                  "left-eye mode at most %d levels apart, at least %.2f dB; "
                  "middle eye at most %.3f dB below the explicit one "
                  "(against SEPARATE)\n", runs, worst, lowest, mid_worst);
    assert_int_equal(runs, 2 * 2 * 4 * 3 * 2);
}

/* Random views of the small scene, grey and RGB (every pixel type):
 * any orientation and angle up to 20 degrees, cutoffs 0.95, 1.0 and 0.6,
 * depth cueing, odd sizes.  Left-eye mode: measured at most 1 level apart
 * (the bar).  Middle eye against SEPARATE: measured at most 0.67 dB (grey)
 * and 0.40 dB (RGB) below the explicit kernel (the bar 1 dB; the 0.6
 * cutoff lets a target pixel fuller than the middle one take the most).
 * Angle 0 (every fifth view): both eyes the mono render. */
static void random_views(int channels)
{
    tu_small d;
    static unsigned char img[96 * 96 * 4], l[96 * 96 * 4], r[96 * 96 * 4];
    static unsigned char lx[96 * 96 * 4], rx[96 * 96 * 4];
    vpContext *vpc = tu_small_scene(&d, channels);
    unsigned seed = 4242u + (unsigned)channels;
    int i, worst = 0, n = 0, zero = 0;
    double mid_worst = 0.0;
    if (vpc == NULL)
        fail_msg("tu_small_scene failed");
    for (i = 0; i < 120; i++) {
        tu_rview v;
        size_t k, bytes;
        int m;
        tu_random_view(&seed, i, channels, 72, &v);
        if (v.shadow)
            continue;           /* shadows: two exact renders anyway */
        if (i % 5 == 0)
            v.angle = 0.0;
        assert_int_equal(tu_rview_apply(vpc, &v, img, 1), VP_OK);
        bytes = (size_t)v.w * v.h * v.bpp;
        for (m = 0; m < 2; m++) {
            const int mode = m ? VP_STEREO_MIDDLE_EYE : VP_STEREO_LEFT_EYE;
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                    VP_REPROJECT_NEAREST), VP_OK);
            vp_test_explicit_segments = 1;
            assert_int_equal(vpRenderStereo(vpc, lx, rx), VP_OK);
            vp_test_explicit_segments = 0;
            assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
            if (mode == VP_STEREO_MIDDLE_EYE) {
                /* the middle eye against SEPARATE (its explicit kernel
                 * closed segments per sample): the sums' lower PSNR */
                static unsigned char ls[96 * 96 * 4], rs[96 * 96 * 4];
                double px, pn;
                assert_int_equal(vpSeti(vpc, VP_STEREO_MODE,
                                        VP_STEREO_SEPARATE), VP_OK);
                assert_int_equal(vpRenderStereo(vpc, ls, rs), VP_OK);
                px = fmin(tu_psnr(lx, ls, bytes), tu_psnr(rx, rs, bytes));
                pn = fmin(tu_psnr(l, ls, bytes), tu_psnr(r, rs, bytes));
                if (!(isinf(px) && isinf(pn)) && px - pn > mid_worst)
                    mid_worst = px - pn;
                if (!(isinf(px) && isinf(pn)) && px - pn > 1.0)
                    fail_msg("%s: middle eye %.2f dB below the explicit one",
                             v.text, px - pn);
                if (v.angle == 0.0 && (memcmp(l, r, bytes) != 0 ||
                                       memcmp(l, ls, bytes) != 0))
                    fail_msg("%s: middle eye, angle 0: not the mono render",
                             v.text);
                n++;
                continue;
            }
            for (k = 0; k < bytes; k++) {
                const int a = abs((int)l[k] - (int)lx[k]);
                const int b = abs((int)r[k] - (int)rx[k]);
                if (a > worst) worst = a;
                if (b > worst) worst = b;
            }
            if (mode == VP_STEREO_LEFT_EYE && memcmp(l, lx, bytes) != 0)
                fail_msg("%s: the rendered eye differs", v.text);
            if (v.angle == 0.0) {
                if (memcmp(l, r, bytes) != 0)
                    fail_msg("%s: angle 0, eyes differ", v.text);
                zero++;
            }
            if (worst > 1)
                fail_msg("%s: %d levels apart", v.text, worst);
            n++;
        }
    }
    print_message("# sums against explicit segments, %d-channel random "
                  "views: %d renders (%d at angle 0), left-eye mode at most "
                  "%d levels apart, middle eye at most %.2f dB below the "
                  "explicit one (against SEPARATE)\n", channels, n, zero,
                  worst, mid_worst);
    assert_true(n >= 150 && zero >= 20);
    vpDestroyContext(vpc);
}

static void test_random_views_grey(void **state)
{
    (void)state;
    random_views(1);
}

static void test_random_views_rgb(void **state)
{
    (void)state;
    random_views(3);
}

/* A ray cutoff of 0: every pixel is full after its first sample, and an
 * empty target pixel is not full (its opacity 0 reaches the cutoff, but
 * no sample has); at angle 0 both eyes are the mono render in every
 * nearest mode, grey and RGB. */
static void test_cutoff_zero(void **state)
{
    static unsigned char img[48 * 48 * 4], l[48 * 48 * 4], r[48 * 48 * 4];
    int ch, m, checked = 0;
    (void)state;
    for (ch = 1; ch <= 3; ch += 2) {
        tu_small d;
        vpContext *vpc = tu_small_scene(&d, ch);
        const int type = ch == 1 ? VP_LUMINANCE : VP_RGB;
        const size_t bytes = (size_t)48 * 48 * ch;
        if (vpc == NULL)
            fail_msg("tu_small_scene failed");
        assert_int_equal(vpSetImage(vpc, img, 48, 48, 48 * ch, type), VP_OK);
        assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
        assert_int_equal(vpRotate(vpc, VP_Y_AXIS, 30.0), VP_OK);
        assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.0), VP_OK);
        assert_int_equal(vpShadeTable(vpc), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        for (m = 0; m < 2; m++) {
            const int mode = m ? VP_STEREO_MIDDLE_EYE : VP_STEREO_LEFT_EYE;
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                    VP_REPROJECT_NEAREST), VP_OK);
            assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 0.0), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
            if (memcmp(l, img, bytes) != 0 || memcmp(r, img, bytes) != 0)
                fail_msg("%d channel(s), mode %d: not the mono render (%zu / "
                         "%zu bytes differ)", ch, mode,
                         tu_count_diff(l, img, bytes),
                         tu_count_diff(r, img, bytes));
            checked++;
        }
        vpDestroyContext(vpc);
    }
    assert_int_equal(checked, 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_against_previous_library),
        cmocka_unit_test(test_sums_match_explicit),
        cmocka_unit_test(test_random_views_grey),
        cmocka_unit_test(test_random_views_rgb),
        cmocka_unit_test(test_cutoff_zero),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
