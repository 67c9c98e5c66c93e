/*
 * test_stereo.c: vpRenderStereo against two separate renders, against
 * itself at angle 0, and against bad input.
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
#include "volpack.h"
#include "testutil.h"

#define N (TU_IMAGE_SIZE * TU_IMAGE_SIZE)

static const int yaws[] = { 0, 30, 45, 60, 90, 130, 200, 300 };
#define NYAWS ((int)(sizeof(yaws) / sizeof(yaws[0])))

static tu_brain *brain;
static char brain_failure[4608];
static unsigned char L[N], R[N], M[N], L2[N], R2[N];

/* Each test that renders brainsmall gets a context of its own (O 1.0),
 * made before it and destroyed after it, so that no test sees what
 * another left in it and the tests pass alone and in any order. */
static int setup(void **state)
{
    (void)state;
    brain = NULL;
    brain_failure[0] = '\0';
    if (tu_brain_create(1.0, NULL, &brain) != VP_OK) {
        snprintf(brain_failure, sizeof brain_failure, "%s",
                 tu_brain_failure());
        tu_brain_free(brain);
        brain = NULL;
    }
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    tu_brain_free(brain);
    brain = NULL;
    return 0;
}

#define NEED_BRAIN()                                                      \
    do {                                                                  \
        if (brain == NULL)                                                \
            fail_msg("%s", brain_failure);                                \
    } while (0)

static void stereo(int mode, int reproj, double angle)
{
    vpContext *vpc = brain->vpc;
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, reproj), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, angle), VP_OK);
    memset(L, 0xA5, N);
    memset(R, 0x5A, N);
    assert_int_equal(vpRenderStereo(vpc, L, R), VP_OK);
}

static void mono_eye(double view_yaw, unsigned char *out)
{
    assert_int_equal(tu_brain_set_view(brain, view_yaw), VP_OK);
    assert_int_equal(tu_brain_render(brain), VP_OK);
    memcpy(out, brain->image, N);
    assert_int_equal(tu_brain_set_view(brain, 0.0), VP_OK);
}

static const int modes[] = { VP_STEREO_SEPARATE, VP_STEREO_LEFT_EYE,
                             VP_STEREO_MIDDLE_EYE };
static const int reprojs[] = { VP_REPROJECT_NEAREST, VP_REPROJECT_LINEAR,
                               VP_REPROJECT_SUBPIXEL };
#define NREPROJ ((int)(sizeof(reprojs) / sizeof(reprojs[0])))

/* Angle 0: the eyes coincide, so every mode must give the mono image. */
static void test_angle_zero_identical(void **state)
{
    int y, m, r;
    (void)state;
    NEED_BRAIN();
    for (y = 0; y < NYAWS; y++) {
        assert_int_equal(tu_brain_set_model(brain, yaws[y]), VP_OK);
        mono_eye(0.0, M);
        for (m = 0; m < 3; m++)
            for (r = 0; r < NREPROJ; r++) {
                stereo(modes[m], reprojs[r], 0.0);
                if (memcmp(L, M, N) != 0 || memcmp(R, M, N) != 0)
                    fail_msg("yaw %d mode %d reproj %d: L %zu R %zu px differ",
                             yaws[y], modes[m], reprojs[r],
                             tu_count_diff(L, M, N), tu_count_diff(R, M, N));
            }
    }
}

/* SEPARATE is two ordinary renders; LEFT_EYE renders the left eye with
 * the mono arithmetic: both bit-identical to vpRenderClassifiedVolume. */
static void test_exact_eyes_bit_identical(void **state)
{
    int y, r;
    const double a = 2.0;
    (void)state;
    NEED_BRAIN();
    for (y = 0; y < NYAWS; y++) {
        assert_int_equal(tu_brain_set_model(brain, yaws[y]), VP_OK);
        mono_eye(+a / 2, L2);
        mono_eye(-a / 2, R2);
        stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, a);
        assert_memory_equal(L, L2, N);
        assert_memory_equal(R, R2, N);
        for (r = 0; r < NREPROJ; r++) {
            stereo(VP_STEREO_LEFT_EYE, reprojs[r], a);
            assert_memory_equal(L, L2, N);
        }
    }
}

/* LINEAR in both re-projecting modes gives SEPARATE's pair (sl, sr) */
static void expect_linear_exact(double angle, const unsigned char *sl,
                                const unsigned char *sr)
{
    stereo(VP_STEREO_LEFT_EYE, VP_REPROJECT_LINEAR, angle);
    assert_memory_equal(L, sl, N);
    assert_memory_equal(R, sr, N);
    stereo(VP_STEREO_MIDDLE_EYE, VP_REPROJECT_LINEAR, angle);
    assert_memory_equal(L, sl, N);
    assert_memory_equal(R, sr, N);
}

/* The object axis most nearly along the viewing direction of the eye
 * VIEW = Ry(view_yaw) with the current MODEL (the largest component of
 * the third row of VIEW MODEL), from the matrices alone; VIEW is left at
 * identity. */
static int principal_axis(double view_yaw)
{
    vpMatrix4 model, view;
    double d[3];
    int a, best = 0;
    assert_int_equal(tu_brain_set_view(brain, view_yaw), VP_OK);
    assert_int_equal(vpGetMatrix(brain->vpc, VP_MODEL, model), VP_OK);
    assert_int_equal(vpGetMatrix(brain->vpc, VP_VIEW, view), VP_OK);
    assert_int_equal(tu_brain_set_view(brain, 0.0), VP_OK);
    for (a = 0; a < 3; a++)
        d[a] = fabs(view[2][0] * model[0][a] + view[2][1] * model[1][a] +
                    view[2][2] * model[2][a]);
    for (a = 1; a < 3; a++)
        if (d[a] > d[best])
            best = a;
    return best;
}

/* Whether vpRenderStereo at this angle must re-project (the two eyes
 * look along one principal axis) rather than fall back. */
static int eyes_share_axis(double angle)
{
    return principal_axis(angle / 2) == principal_axis(-angle / 2);
}

/*
 * Quality of the re-projected eyes against two separate renders, 1 degree.
 * LINEAR re-samples the shared voxels with the target eye's own weights,
 * opacity correction and depth cue: bit-identical to the separate render
 * whenever the eyes share a principal axis (and the render falls back to
 * separate renders where they do not).  NEAREST misplaces samples by up
 * to half an intermediate pixel: the bars below are measured (doc/stereo.md)
 * and must beat copying the left image into the right eye: bar_nearest
 * for the left-eye mode's right image, bar_mnear for the middle eye's,
 * whose two eyes must be within bar_bal dB of each other at every yaw.
 * SUBPIXEL moves each nearest target pixel by the sub-pixel offset its
 * samples had: each eye at every yaw must score at least NEAREST's same
 * eye + gain_sub dB in the left-eye mode, + gain_msub in the middle-eye
 * mode (negative: at most that far below), and reach bar_sub (left eye's
 * right image) and bar_msub (middle eye).
 */
static void quality_pass(double opacity, double bar_nearest,
                         double bar_mnear, double bar_bal, double max_cost,
                         double bar_sub, double bar_msub, double gain_sub,
                         double gain_msub)
{
    int y;
    double worst_n = INFINITY, worst_m = INFINITY, worst_bal = 0;
    double worst_bal_axis = 0;
    double worst_gain = INFINITY, worst_cost = 0;
    double worst_s = INFINITY, worst_ms = INFINITY, worst_sgain = INFINITY;
    double worst_msgain = INFINITY, worst_sbal_axis = 0;
    double worst_sbal = 0;
    int measured = 0, expected = 0;
    for (y = 0; y < NYAWS; y++) {
        double pn, pml, pmr, pcopy, cost, ps, psml, psmr;
        int lc, rc, pol, shared;
        assert_int_equal(tu_brain_set_model(brain, yaws[y]), VP_OK);
        shared = eyes_share_axis(1.0);
        expected += shared;
        stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1.0);
        memcpy(L2, L, N);
        memcpy(R2, R, N);
        pcopy = tu_psnr(L2, R2, N);

        expect_linear_exact(1.0, L2, R2);

        stereo(VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST, 1.0);
        assert_int_equal(vpGeti(brain->vpc, VP_STEREO_AXIS_POLICY, &pol),
                         VP_OK);
        pn = tu_psnr(R, R2, N);
        assert_int_equal(vpGeti(brain->vpc, VP_STEREO_LEFT_COMPOSITES, &lc),
                         VP_OK);
        assert_int_equal(vpGeti(brain->vpc, VP_STEREO_RIGHT_COMPOSITES, &rc),
                         VP_OK);
        stereo(VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST, 1.0);
        pml = tu_psnr(L, L2, N);
        pmr = tu_psnr(R, R2, N);
        stereo(VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL, 1.0);
        assert_memory_equal(L, L2, N);
        ps = tu_psnr(R, R2, N);
        stereo(VP_STEREO_MIDDLE_EYE, VP_REPROJECT_SUBPIXEL, 1.0);
        psml = tu_psnr(L, L2, N);
        psmr = tu_psnr(R, R2, N);
        print_message("# O %.1f yaw %3d: copy %.2f nearest %.2f middle "
                      "%.2f/%.2f, subpixel %.2f middle %.2f/%.2f dB; "
                      "composites left %d right %d%s\n",
                      opacity, yaws[y], pcopy, pn, pml, pmr, ps, psml, psmr,
                      lc, rc,
                      pol == VP_STEREO_FELL_BACK ? " (fell back)" : "");
        /* the views whose eyes share a principal axis are re-projected
         * and measured; the others are two exact renders (checked equal
         * to SEPARATE's above) */
        if (pol != (shared ? VP_STEREO_SHARED_AXIS : VP_STEREO_FELL_BACK))
            fail_msg("O %.1f yaw %d: axis policy %d, the eyes %s one axis",
                     opacity, yaws[y], pol, shared ? "share" : "do not share");
        if (pol == VP_STEREO_FELL_BACK)
            continue;
        measured++;
        if (ps < worst_s) worst_s = ps;
        if (psml < worst_ms) worst_ms = psml;
        if (psmr < worst_ms) worst_ms = psmr;
        if (ps - pn < worst_sgain) worst_sgain = ps - pn;
        if (psml - pml < worst_msgain) worst_msgain = psml - pml;
        if (psmr - pmr < worst_msgain) worst_msgain = psmr - pmr;
        if (yaws[y] % 90 != 0 && fabs(psml - psmr) > worst_sbal)
            worst_sbal = fabs(psml - psmr);
        if (yaws[y] % 90 == 0 && fabs(psml - psmr) > worst_sbal_axis)
            worst_sbal_axis = fabs(psml - psmr);
        cost = (double)rc / lc;
        if (pn < worst_n) worst_n = pn;
        if (pml < worst_m) worst_m = pml;
        if (pmr < worst_m) worst_m = pmr;
        /* (axis-aligned views, yaw 0 and 90, reported apart: before the
         * middle eye's grid was centred between the eyes, yaw 0 was
         * 1.4-3 dB out of balance) */
        if (yaws[y] % 90 != 0 && fabs(pml - pmr) > worst_bal)
            worst_bal = fabs(pml - pmr);
        if (yaws[y] % 90 == 0 && fabs(pml - pmr) > worst_bal_axis)
            worst_bal_axis = fabs(pml - pmr);
        if (pn - pcopy < worst_gain) worst_gain = pn - pcopy;
        if (cost > worst_cost) worst_cost = cost;
    }
    print_message("# O %.1f worst: nearest %.2f middle %.2f dB, gain over "
                  "copy %.2f dB, middle imbalance %.2f dB (axis-aligned "
                  "%.2f), right/left composites %.3f\n", opacity, worst_n,
                  worst_m, worst_gain, worst_bal, worst_bal_axis, worst_cost);
    print_message("# O %.1f worst: subpixel %.2f middle %.2f dB, gain over "
                  "nearest %.2f dB (middle eye %.2f), middle imbalance "
                  "%.2f dB (axis-aligned %.2f)\n", opacity, worst_s,
                  worst_ms, worst_sgain, worst_msgain, worst_sbal,
                  worst_sbal_axis);
    print_message("# O %.1f: %d of %d views measured (%d expected)\n",
                  opacity, measured, NYAWS, expected);
    assert_int_equal(measured, expected);
    assert_true(measured >= NYAWS - 1);
    assert_true(worst_n >= bar_nearest);
    assert_true(worst_m >= bar_mnear);
    assert_true(worst_s >= bar_sub);
    assert_true(worst_ms >= bar_msub);
    assert_true(worst_sgain >= gain_sub);
    assert_true(worst_msgain >= gain_msub);
    assert_true(worst_sbal <= bar_bal);
    assert_true(worst_bal <= bar_bal);
    assert_true(worst_bal_axis <= bar_bal);
    /* (with the eyes' remainders split equally, sub-pixel's eyes were
     * 3.3-3.6 dB apart at yaw 0: centre_middle weighs their sharpness) */
    assert_true(worst_sbal_axis <= bar_bal);
    /* the re-projected eye costs a fraction of the rendered one */
    assert_true(worst_cost <= max_cost);
}

/* VP_NUM_THREADS splits the pass into bands of rows: the images and the
 * work counts must not depend on it, in any mode. */
static void test_threads_bit_identical(void **state)
{
    static const int tyaws[] = { 30, 130, 300 };
    static const int threads[] = { 2, 3, 5 };
    static const double angles[] = { 1.0, VP_STEREO_ANGLE_MAX };
    vpContext *vpc;
    int y, m, r, t, a;
    (void)state;
    NEED_BRAIN();
    vpc = brain->vpc;
    for (y = 0; y < 3; y++) {
        assert_int_equal(tu_brain_set_model(brain, tyaws[y]), VP_OK);
        for (a = 0; a < 2; a++)
            for (m = 1; m < 3; m++)
                for (r = 0; r < NREPROJ; r++) {
                    int lc, rc, lc2, rc2;
                    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
                    stereo(modes[m], reprojs[r], angles[a]);
                    memcpy(L2, L, N);
                    memcpy(R2, R, N);
                    assert_int_equal(vpGeti(vpc, VP_STEREO_LEFT_COMPOSITES,
                                            &lc), VP_OK);
                    assert_int_equal(vpGeti(vpc, VP_STEREO_RIGHT_COMPOSITES,
                                            &rc), VP_OK);
                    for (t = 0; t < 3; t++) {
                        assert_int_equal(vpSeti(vpc, VP_NUM_THREADS,
                                                threads[t]), VP_OK);
                        stereo(modes[m], reprojs[r], angles[a]);
                        if (memcmp(L, L2, N) != 0 || memcmp(R, R2, N) != 0)
                            fail_msg("yaw %d angle %g mode %d reproj %d: %d "
                                     "threads differ from 1", tyaws[y],
                                     angles[a], modes[m], reprojs[r],
                                     threads[t]);
                        assert_int_equal(vpGeti(vpc,
                                                VP_STEREO_LEFT_COMPOSITES,
                                                &lc2), VP_OK);
                        assert_int_equal(vpGeti(vpc,
                                                VP_STEREO_RIGHT_COMPOSITES,
                                                &rc2), VP_OK);
                        assert_int_equal(lc2, lc);
                        assert_int_equal(rc2, rc);
                    }
                }
    }
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
}

/* Each eye's warp time, and the timers, on one thread (the warps one
 * after the other: the timer is their sum) and on two (the eyes warped
 * at once, each on a thread: each still has its own time). */
static void test_threads_warp_timers(void **state)
{
    vpContext *vpc;
    int m, t;
    (void)state;
    NEED_BRAIN();
    vpc = brain->vpc;
    assert_int_equal(tu_brain_set_model(brain, 30), VP_OK);
    for (t = 1; t <= 2; t++)
        for (m = 1; m < 3; m++) {
            int l = -1, r = -1, w = -1, dc = -1;
            assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, t), VP_OK);
            assert_int_equal(vpClearTimer(vpc, VPTIMER_WARP), VP_OK);
            assert_int_equal(vpClearTimer(vpc, VPTIMER_DEPTHCUE), VP_OK);
            stereo(modes[m], VP_REPROJECT_NEAREST, 1.0);
            assert_int_equal(vpGeti(vpc, VP_STEREO_LEFT_WARP_TIME, &l),
                             VP_OK);
            assert_int_equal(vpGeti(vpc, VP_STEREO_RIGHT_WARP_TIME, &r),
                             VP_OK);
            assert_int_equal(vpGetTimer(vpc, VPTIMER_WARP, &w), VP_OK);
            assert_int_equal(vpGetTimer(vpc, VPTIMER_DEPTHCUE, &dc), VP_OK);
            assert_true(l > 0 && r > 0 && w > 0 && dc >= 0);
            if (t == 1)
                assert_int_equal(w, l + r);
        }
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
}

static void test_quality_against_separate(void **state)
{
    (void)state;
    NEED_BRAIN();
    /* measured: nearest 35.51, middle 38.71 dB worst; middle imbalance
     * 0.33 dB off-axis, 0.71 dB at yaws 0 and 90; right/left composites
     * 0.36; subpixel 38.04, middle 40.94 dB worst, the middle eye's
     * imbalance 0.38 dB off-axis, 0.32 dB at yaws 0 and 90 (3.64 with
     * equal remainders); the left-eye mode's subpixel image at least
     * 1.97 dB above nearest's, the middle eye's at least 1.44 dB */
    quality_pass(1.0, 35.0, 38.5, 1.0, 0.40, 37.5, 40.5, 1.5, 1.0);
}

static void test_quality_translucent(void **state)
{
    (void)state;
    NEED_BRAIN();
    /* this test's context is the O 0.2 one (teardown frees it) */
    tu_brain_free(brain);
    brain = NULL;
    TU_BRAIN_OR_FAIL(0.2, &brain);
    /* measured: nearest 43.08, middle 44.75 dB worst; middle imbalance
     * 0.46 dB off-axis, 0.22 dB at yaws 0 and 90; subpixel 44.00, middle
     * 47.23 dB worst, the middle eye's imbalance 0.70 dB off-axis, 0.92
     * dB at yaws 0 and 90 (3.31 with equal remainders); the left-eye
     * mode's subpixel image at yaw 0 is 0.15 dB below nearest (45.84
     * against 45.99), every other eye 0.6-5.4 dB above (the middle eye's
     * at least 1.14 dB) */
    quality_pass(0.2, 42.5, 44.5, 1.0, 0.15, 43.5, 47.0, -0.5, 1.0);
}

/* At 2 degrees the offsets span several pixels and re-projection is
 * clearly better than copying one eye's image into the other. */
static void test_reprojection_beats_copy(void **state)
{
    int y, m;
    (void)state;
    NEED_BRAIN();
    for (y = 0; y < NYAWS; y++) {
        double pcopy;
        assert_int_equal(tu_brain_set_model(brain, yaws[y]), VP_OK);
        stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 2.0);
        memcpy(L2, L, N);
        memcpy(R2, R, N);
        pcopy = tu_psnr(L2, R2, N);
        for (m = 1; m < 3; m++) {
            int pol;
            stereo(modes[m], VP_REPROJECT_NEAREST, 2.0);
            assert_int_equal(vpGeti(brain->vpc, VP_STEREO_AXIS_POLICY, &pol),
                             VP_OK);
            print_message("# 2 deg yaw %3d mode %d: copy %.2f left %.2f "
                          "right %.2f dB\n", yaws[y], modes[m], pcopy,
                          tu_psnr(L, L2, N), tu_psnr(R, R2, N));
            assert_true(tu_psnr(R, R2, N) >= pcopy + 3.0);
            assert_true(tu_psnr(L, L2, N) >= pcopy + 3.0);
        }
    }
}

/* Sub-pixel re-projection of a colour (3-channel) scene: brainsmall with
 * a 3-channel lookup shader and an RGB image.  Angle 0 gives the mono
 * image in both eyes; at 1 degree the left eye is the separate render's,
 * both modes' re-projected eyes beat nearest, and 2 threads give the
 * bytes of 1. */
static void test_subpixel_rgb(void **state)
{
    enum { NC = 3 * N };
    static float rgb_table[(VP_NORM_MAX + 1) * 3];
    static unsigned char img[NC], l[NC], r[NC], l2[NC], r2[NC], l3[NC],
        r3[NC];
    static const int tyaws[] = { 30, 300 };
    vpContext *vpc;
    int y, m;
    (void)state;
    NEED_BRAIN();
    vpc = brain->vpc;
    assert_int_equal(vpSetLookupShader(vpc, 3, 1, 0, rgb_table,
                                       sizeof(rgb_table), 0, NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(vpc, img, TU_IMAGE_SIZE, TU_IMAGE_SIZE,
                                3 * TU_IMAGE_SIZE, VP_RGB), VP_OK);
    for (y = 0; y < 2; y++) {
        assert_int_equal(tu_brain_set_model(brain, tyaws[y]), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                VP_REPROJECT_SUBPIXEL), VP_OK);
        for (m = 1; m < 3; m++) {
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, modes[m]), VP_OK);
            assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 0.0), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
            assert_memory_equal(l, img, NC);
            assert_memory_equal(r, img, NC);
        }
        assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 1.0), VP_OK);
        assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_SEPARATE),
                         VP_OK);
        assert_int_equal(vpRenderStereo(vpc, l2, r2), VP_OK);
        for (m = 1; m < 3; m++) {
            double pn_l, pn_r, ps_l, ps_r;
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, modes[m]), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                    VP_REPROJECT_NEAREST), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
            pn_l = tu_psnr(l, l2, NC);
            pn_r = tu_psnr(r, r2, NC);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                    VP_REPROJECT_SUBPIXEL), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, l, r), VP_OK);
            ps_l = tu_psnr(l, l2, NC);
            ps_r = tu_psnr(r, r2, NC);
            print_message("# RGB yaw %d mode %d: nearest %.2f/%.2f subpixel "
                          "%.2f/%.2f dB\n", tyaws[y], modes[m], pn_l, pn_r,
                          ps_l, ps_r);
            if (modes[m] == VP_STEREO_LEFT_EYE)
                assert_memory_equal(l, l2, NC);
            else
                assert_true(ps_l >= pn_l + 0.5);
            assert_true(ps_r >= pn_r + 0.5);
            assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 2), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, l3, r3), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
            assert_memory_equal(l3, l, NC);
            assert_memory_equal(r3, r, NC);
        }
    }
    /* back to the grey reference scene */
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, brain->shade_table,
                                       sizeof(brain->shade_table), 0, NULL,
                                       0), VP_OK);
    assert_int_equal(vpSetImage(vpc, brain->image, TU_IMAGE_SIZE,
                                TU_IMAGE_SIZE, TU_IMAGE_SIZE, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                            VP_REPROJECT_NEAREST), VP_OK);
    assert_int_equal(tu_brain_set_model(brain, 0), VP_OK);
}

/* The grey kernels' own paths (the left eye's fused pixel-and-segment
 * composite, the middle eye's two segments at once and its skip test, the
 * 4-byte-record kernels) against the general kernels: the same scene with
 * the grey shade table copied into all three channels of an RGB lookup
 * shader goes through the 3-channel kernels, which take none of those
 * paths, and must give the grey images in every channel, byte for byte
 * (as IEEE single arithmetic is the same lane by lane). */
static void grey_matches_rgb(tu_brain *b)
{
    enum { NC = 3 * N };
    static float rgb_table[(VP_NORM_MAX + 1) * 3];
    static unsigned char g[2][N], c[2][NC];
    static const int tyaws[] = { 30, 300 };
    static const struct { int mode, reproj; } cfg[] = {
        { VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST },
        { VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL },
        { VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST },
        { VP_STEREO_MIDDLE_EYE, VP_REPROJECT_SUBPIXEL },
    };
    vpContext *vpc = b->vpc;
    int y, k, i, e;
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 1.0), VP_OK);
    for (y = 0; y < 2; y++) {
        assert_int_equal(tu_brain_set_model(b, tyaws[y]), VP_OK);
        for (i = 0; i <= VP_NORM_MAX; i++)
            rgb_table[3 * i] = rgb_table[3 * i + 1] = rgb_table[3 * i + 2] =
                b->shade_table[i];
        for (k = 0; k < (int)(sizeof(cfg) / sizeof(cfg[0])); k++) {
            int diff = 0;
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, cfg[k].mode), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                                    cfg[k].reproj), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, g[0], g[1]), VP_OK);
            assert_int_equal(vpSetLookupShader(vpc, 3, 1, 0, rgb_table,
                                               sizeof(rgb_table), 0, NULL,
                                               0), VP_OK);
            assert_int_equal(vpSetImage(vpc, c[0], TU_IMAGE_SIZE,
                                        TU_IMAGE_SIZE, 3 * TU_IMAGE_SIZE,
                                        VP_RGB), VP_OK);
            assert_int_equal(vpRenderStereo(vpc, c[0], c[1]), VP_OK);
            assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, b->shade_table,
                                               sizeof(b->shade_table), 0,
                                               NULL, 0), VP_OK);
            assert_int_equal(vpSetImage(vpc, b->image, TU_IMAGE_SIZE,
                                        TU_IMAGE_SIZE, TU_IMAGE_SIZE,
                                        VP_LUMINANCE), VP_OK);
            for (e = 0; e < 2; e++)
                for (i = 0; i < N; i++)
                    diff += (c[e][3 * i] != g[e][i]) +
                            (c[e][3 * i + 1] != g[e][i]) +
                            (c[e][3 * i + 2] != g[e][i]);
            if (diff != 0)
                print_message("# O=%.1f yaw %d mode %d reproj %d: %d "
                              "bytes differ\n", b->opacity, tyaws[y],
                              cfg[k].mode, cfg[k].reproj, diff);
            assert_int_equal(diff, 0);
            /* not a blank image */
            for (i = 0; i < N && g[1][i] == 0; i++)
                ;
            assert_true(i < N);
        }
    }
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION,
                            VP_REPROJECT_NEAREST), VP_OK);
    assert_int_equal(tu_brain_set_model(b, 0), VP_OK);
}

static void test_grey_kernels_match_rgb(void **state)
{
    tu_brain *t = NULL;
    (void)state;
    NEED_BRAIN();
    grey_matches_rgb(brain);
    assert_int_equal(tu_brain_create(0.2, NULL, &t), VP_OK);
    grey_matches_rgb(t);
    tu_brain_free(t);
}

/* vpRenderStereo into L and R pre-filled with fl and fr */
static void stereo_fill(int mode, int reproj, double angle, int fl, int fr)
{
    vpContext *vpc = brain->vpc;
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, reproj), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, angle), VP_OK);
    memset(L, fl, N);
    memset(R, fr, N);
    assert_int_equal(vpRenderStereo(vpc, L, R), VP_OK);
}

/* Every pixel of both eyes is written: the images rendered into buffers
 * filled with 0xA5 / 0x5A and with 0x00 / 0xFF are the same (a pixel
 * left at its fill value differs).  Where the exact eye (SEPARATE's sl,
 * sr) shows something and the re-projected one is 0, the pixel must be
 * a faint one (*gaps counts them, *gap_max is the brightest exact value
 * among them): nearest and sub-pixel re-projection move samples by up to
 * half a pixel, so a silhouette's faint fringe can move off a pixel, but
 * no part of the object may be missing. */
static void expect_all_written(int mode, int reproj, double angle,
                               const unsigned char *sl,
                               const unsigned char *sr, size_t *gaps,
                               int *gap_max, const char *what)
{
    static unsigned char l1[N], r1[N];
    size_t i;
    stereo_fill(mode, reproj, angle, 0xA5, 0x5A);
    memcpy(l1, L, N);
    memcpy(r1, R, N);
    stereo_fill(mode, reproj, angle, 0x00, 0xFF);
    if (memcmp(l1, L, N) != 0 || memcmp(r1, R, N) != 0)
        fail_msg("%s mode %d reproj %d angle %g: left %zu right %zu pixels "
                 "not written", what, mode, reproj, angle,
                 tu_count_diff(l1, L, N), tu_count_diff(r1, R, N));
    for (i = 0; i < N; i++) {
        if (sl[i] != 0 && L[i] == 0) {
            ++*gaps;
            if (sl[i] > *gap_max) *gap_max = sl[i];
        }
        if (sr[i] != 0 && R[i] == 0) {
            ++*gaps;
            if (sr[i] > *gap_max) *gap_max = sr[i];
        }
    }
}

/* Extremes: the largest angle, a tiny one, full opacity. */
static void test_extremes(void **state)
{
    static unsigned char SL[N], SR[N];
    int m, r, y, gap_max = 0;
    size_t gaps = 0;
    double maxa;
    (void)state;
    NEED_BRAIN();
    assert_int_equal(vpGetd(brain->vpc, VP_STEREO_MAX_ANGLE, &maxa), VP_OK);
    assert_true(maxa == VP_STEREO_ANGLE_MAX);
    for (y = 0; y < NYAWS; y += 2) {
        assert_int_equal(tu_brain_set_model(brain, yaws[y]), VP_OK);
        stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1e-6);
        memcpy(L2, L, N);
        memcpy(R2, R, N);
        for (m = 1; m < 3; m++)
            for (r = 0; r < NREPROJ; r++) {
                /* 1e-6 degrees apart the re-projection is (nearly) exact */
                stereo(modes[m], reprojs[r], 1e-6);
                assert_true(tu_psnr(L, L2, N) >= 60.0);
                assert_true(tu_psnr(R, R2, N) >= 60.0);
                /* at the largest angle the eyes really differ */
                stereo(modes[m], reprojs[r], maxa);
                assert_true(tu_psnr(L, R, N) < 30.0);
                assert_true(tu_count_diff(L, L2, N) > 0);
            }
        /* every pixel written, at 1 degree and at the largest angle */
        for (r = 0; r < 2; r++) {
            const double a = r ? maxa : 1.0;
            int k;
            stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, a);
            memcpy(SL, L, N);
            memcpy(SR, R, N);
            for (m = 1; m < 3; m++)
                for (k = 0; k < NREPROJ; k++)
                    expect_all_written(modes[m], reprojs[k], a, SL, SR,
                                       &gaps, &gap_max,
                                       "VP_MAX_RAY_OPACITY 0.95");
        }
    }
    print_message("# pixels blank in a re-projected eye, not in the exact "
                  "one: %zu, the brightest %d\n", gaps, gap_max);
    /* opacity 1.0 voxels with VP_MAX_RAY_OPACITY 1.0 */
    assert_int_equal(vpSetd(brain->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(tu_brain_set_model(brain, 30), VP_OK);
    stereo(VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST, 0.0);
    mono_eye(0.0, M);
    assert_memory_equal(R, M, N);
    stereo(VP_STEREO_SEPARATE, VP_REPROJECT_LINEAR, 2.0);
    memcpy(SL, L, N);
    memcpy(SR, R, N);
    expect_linear_exact(2.0, SL, SR);
    mono_eye(1.0, M);
    for (r = 0; r < NREPROJ; r++) {
        stereo(VP_STEREO_LEFT_EYE, reprojs[r], 2.0);
        assert_memory_equal(L, M, N);
        for (m = 1; m < 3; m++)
            expect_all_written(modes[m], reprojs[r], 2.0, SL, SR, &gaps,
                               &gap_max, "VP_MAX_RAY_OPACITY 1.0");
    }
    print_message("# and with VP_MAX_RAY_OPACITY 1.0: %zu, the brightest "
                  "%d\n", gaps, gap_max);
    /* Measured (these "#" lines, make check TESTS=test/test_stereo): at
     * most 26 of 255 in the exact eye, at silhouettes; the bar is that
     * maximum */
    assert_true(gap_max <= 26);
    /* yaw 45: the eyes look along different axes, every mode falls back
     * to two exact renders, which are SEPARATE's images */
    assert_int_equal(vpSetd(brain->vpc, VP_MAX_RAY_OPACITY, 0.95), VP_OK);
    assert_int_equal(tu_brain_set_model(brain, 45), VP_OK);
    assert_false(eyes_share_axis(1.0));
    stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1.0);
    memcpy(SL, L, N);
    memcpy(SR, R, N);
    for (m = 1; m < 3; m++)
        for (r = 0; r < NREPROJ; r++) {
            int pol;
            stereo(modes[m], reprojs[r], 1.0);
            assert_int_equal(vpGeti(brain->vpc, VP_STEREO_AXIS_POLICY, &pol),
                             VP_OK);
            assert_int_equal(pol, VP_STEREO_FELL_BACK);
            assert_memory_equal(L, SL, N);
            assert_memory_equal(R, SR, N);
        }
}

/*
 * VP_MIN_VOXEL_OPACITY below 0: voxels of opacity 0 are classified into
 * the runs and their samples (opacity 0) reach the kernels.  The rendered
 * pixel takes them as a mono render does (they change nothing); a nearest
 * segment must not, as a segment of opacity 0 looks empty and would be
 * listed as opening again at every such sample, overflowing the list
 * (fuzz_render found it; the old kernel aborts here).  At angle 0 both
 * eyes equal the mono render; at 2 degrees the left eye does, a second
 * render equals the first (nothing left behind), and the re-projected
 * eyes are as close to the separate renders as with the usual threshold.
 */
static void test_zero_opacity_samples(void **state)
{
    static unsigned char L0[N], R0[N], LS[N], RS[N];
    const double a = 2.0;
    int m;
    double old;
    (void)state;
    NEED_BRAIN();
    assert_int_equal(vpGetd(brain->vpc, VP_MIN_VOXEL_OPACITY, &old), VP_OK);
    assert_int_equal(vpSetd(brain->vpc, VP_MIN_VOXEL_OPACITY, -1.0), VP_OK);
    assert_int_equal(vpClassifyVolume(brain->vpc), VP_OK);
    assert_int_equal(tu_brain_set_model(brain, 30), VP_OK);
    mono_eye(0.0, M);
    stereo(VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, a);
    memcpy(LS, L, N);
    memcpy(RS, R, N);
    for (m = 1; m < 3; m++) {
        double pl, pr;
        stereo(modes[m], VP_REPROJECT_NEAREST, 0.0);
        if (memcmp(L, M, N) != 0 || memcmp(R, M, N) != 0)
            fail_msg("mode %d, angle 0: L %zu R %zu px differ from mono",
                     modes[m], tu_count_diff(L, M, N), tu_count_diff(R, M, N));
        stereo(modes[m], VP_REPROJECT_NEAREST, a);
        memcpy(L0, L, N);
        memcpy(R0, R, N);
        stereo(modes[m], VP_REPROJECT_NEAREST, a);
        assert_memory_equal(L, L0, N);
        assert_memory_equal(R, R0, N);
        if (modes[m] == VP_STEREO_LEFT_EYE)
            assert_memory_equal(L, LS, N);
        pl = tu_psnr(L, LS, N);
        pr = tu_psnr(R, RS, N);
        print_message("# VP_MIN_VOXEL_OPACITY -1, mode %d, 2 deg: left %.2f "
                      "right %.2f dB against separate\n", modes[m], pl, pr);
        /* measured 36.2 (left-eye), 38.1 / 38.2 (middle): the bar of
         * the usual threshold at O 1.0 */
        assert_true(pr >= 35.0 && pl >= 35.0);
    }
    assert_int_equal(vpSetd(brain->vpc, VP_MIN_VOXEL_OPACITY, old), VP_OK);
    assert_int_equal(vpClassifyVolume(brain->vpc), VP_OK);
}

/*
 * Random views of a small synthetic volume: any orientation (so rows of
 * a target can fall outside its image and the eyes on different axes),
 * any angle up to the maximum, odd image sizes, every pixel type of the
 * channel count, three ray cutoffs, depth cueing on every other view,
 * shadows on every seventh.  The exact properties must hold in every
 * one: the left-eye mode's left image and both LINEAR images equal
 * VP_STEREO_SEPARATE's byte for byte, a fall-back render and a shadowed
 * one (two exact renders) equal it in every mode, every fifth view at
 * angle 0 gives the mono render in both
 * eyes in every mode, and rendering again (on one, two or three threads,
 * and every eighth view in a fresh context) gives the same images:
 * nothing a render leaves in the context's buffers may change the next
 * one.
 * (Under the sanitizers of CI this also runs the kernels' edge paths:
 * segments whose target pixel is off the image.)
 */
#define RV_IMG 72
#define RV_BYTES (RV_IMG * RV_IMG * 4)

/* The view, its image and the stereo options in vpc. */
static void rv_set(vpContext *vpc, const tu_rview *v, unsigned char *img,
                   int mode, int reproj, int threads)
{
    assert_int_equal(tu_rview_apply(vpc, v, img, threads), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, mode), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, reproj), VP_OK);
}

/* Fails, saying how many bytes differ, unless image l equals l0 and r
 * equals r0 (a NULL reference is not compared). */
static void rv_expect(const tu_rview *v, int mode, int reproj,
                      const char *what, const unsigned char *l,
                      const unsigned char *l0, const unsigned char *r,
                      const unsigned char *r0, size_t n)
{
    const size_t dl = l0 != NULL ? tu_count_diff(l, l0, n) : 0;
    const size_t dr = r0 != NULL ? tu_count_diff(r, r0, n) : 0;
    if (dl != 0 || dr != 0)
        fail_msg("%s mode %d reproj %d, %s: left %zu and right %zu bytes "
                 "differ", v->text, mode, reproj, what, dl, dr);
}

static void random_views(int channels, int nconf, unsigned seed)
{
    static tu_small d;
    static unsigned char sl[RV_BYTES], sr[RV_BYTES], el[RV_BYTES];
    static unsigned char er[RV_BYTES], tl[RV_BYTES], tr[RV_BYTES];
    vpContext *vpc;
    int c, fell = 0, shared = 0;
    memset(&d, 0, sizeof(d));
    vpc = tu_small_scene(&d, channels);
    assert_non_null(vpc);
    for (c = 0; c < nconf; c++) {
        tu_rview v;
        size_t n;
        const int threads = 1 + c % 3;
        int m, r, pol;
        tu_random_view(&seed, c, channels, RV_IMG, &v);
        n = (size_t)v.w * v.h * v.bpp;
        if (c % 5 == 0) {
            /* at angle 0 every mode gives the mono render in both eyes */
            tu_rview v0 = v;
            v0.angle = 0.0;
            rv_set(vpc, &v0, sl, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1);
            assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
            for (m = 0; m < 3; m++)
                for (r = 0; r < NREPROJ; r++) {
                    rv_set(vpc, &v0, el, modes[m], reprojs[r], 1);
                    assert_int_equal(vpRenderStereo(vpc, el, er), VP_OK);
                    rv_expect(&v, modes[m], reprojs[r],
                              "angle 0 against mono", el, sl, er, sl, n);
                }
        }
        rv_set(vpc, &v, el, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST, 1);
        assert_int_equal(vpRenderStereo(vpc, sl, sr), VP_OK);
        for (m = 1; m < 3; m++)
            for (r = 0; r < NREPROJ; r++) {
                rv_set(vpc, &v, el, modes[m], reprojs[r], 1);
                memset(el, 0xA5, n);
                memset(er, 0x5A, n);
                assert_int_equal(vpRenderStereo(vpc, el, er), VP_OK);
                assert_int_equal(vpGeti(vpc, VP_STEREO_AXIS_POLICY, &pol),
                                 VP_OK);
                if (pol == VP_STEREO_FELL_BACK) fell++; else shared++;
                {
                    /* the eyes that must be exact: the left eye's own
                     * render, LINEAR, and two exact renders (a fall-back,
                     * or shadows on) */
                    const int exact = reprojs[r] == VP_REPROJECT_LINEAR ||
                                      pol == VP_STEREO_FELL_BACK || v.shadow;
                    rv_expect(&v, modes[m], reprojs[r], "against separate",
                              el, exact || modes[m] == VP_STEREO_LEFT_EYE
                                      ? sl : NULL,
                              er, exact ? sr : NULL, n);
                }
                assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, threads), VP_OK);
                assert_int_equal(vpRenderStereo(vpc, tl, tr), VP_OK);
                rv_expect(&v, modes[m], reprojs[r],
                          threads > 1 ? "rendered again on threads"
                                      : "rendered again", tl, el, tr, er, n);
                if (c % 8 == 0) {
                    /* the same view in a context that rendered nothing */
                    vpContext *fresh = tu_small_scene(&d, channels);
                    assert_non_null(fresh);
                    rv_set(fresh, &v, tl, modes[m], reprojs[r], 1);
                    assert_int_equal(vpRenderStereo(fresh, tl, tr), VP_OK);
                    rv_expect(&v, modes[m], reprojs[r], "a fresh context",
                              tl, el, tr, er, n);
                    vpDestroyContext(fresh);
                }
            }
    }
    print_message("# %d channel(s), %d random views: %d renders on one axis, "
                  "%d fell back to separate renders\n", channels, nconf,
                  shared, fell);
    /* both cases must have been exercised */
    assert_true(shared > 0 && fell > 0);
    vpDestroyContext(vpc);
}

static void test_random_views_exact(void **state)
{
    (void)state;
    random_views(1, 160, 12345);
}

static void test_random_views_exact_rgb(void **state)
{
    (void)state;
    random_views(3, 96, 777);
}

static void test_bad_input(void **state)
{
    vpContext *vpc = vpCreateContext();
    unsigned char a[4], b[4];
    double d;
    int i;
    (void)state;
    assert_non_null(vpc);
    assert_int_equal(vpRenderStereo(NULL, a, b), VPERROR_BAD_VALUE);
    assert_int_equal(vpRenderStereo(vpc, NULL, b), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderStereo(vpc, a, NULL), VPERROR_BAD_IMAGE);
    assert_int_equal(vpRenderStereo(vpc, a, a), VPERROR_BAD_IMAGE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, NAN), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, INFINITY),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, -1.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, VP_STEREO_ANGLE_MAX + 1e-9),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, VP_STEREO_ANGLE_MAX), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_STEREO_ANGLE, 0.0), VP_OK);
    assert_int_equal(vpGetd(vpc, VP_STEREO_ANGLE, &d), VP_OK);
    assert_true(d == 0.0);
    assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, 7003), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(vpc, VP_STEREO_MODE, &i), VP_OK);
    assert_int_equal(i, VP_STEREO_LEFT_EYE);
    /* nothing to render yet: a VolPack error, never a crash */
    assert_true(vpRenderStereo(vpc, a, b) != VP_OK);
    vpDestroyContext(vpc);
}

#define BRAIN_TEST(f) cmocka_unit_test_setup_teardown(f, setup, teardown)

int main(void)
{
    const struct CMUnitTest tests[] = {
        BRAIN_TEST(test_zero_opacity_samples),
        cmocka_unit_test(test_bad_input),
        BRAIN_TEST(test_angle_zero_identical),
        BRAIN_TEST(test_exact_eyes_bit_identical),
        BRAIN_TEST(test_threads_bit_identical),
        BRAIN_TEST(test_threads_warp_timers),
        BRAIN_TEST(test_quality_against_separate),
        BRAIN_TEST(test_quality_translucent),
        BRAIN_TEST(test_reprojection_beats_copy),
        BRAIN_TEST(test_extremes),
        BRAIN_TEST(test_subpixel_rgb),
        BRAIN_TEST(test_grey_kernels_match_rgb),
        cmocka_unit_test(test_random_views_exact),
        cmocka_unit_test(test_random_views_exact_rgb),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
