/*
 * test_reference.c: renders brainsmall exactly as the real VolPack did for
 * the reference images (test/data/README, "the stereo references") and
 * compares with them.
 *
 *  - mono: for opacity0.2-angle1.0 and opacity1.0-angle1.0, every yaw in
 *    {0,30,45,60,90,130,200,300}, one test per (folder, yaw): PSNR against
 *    mono_Y.pgm must be >= MIN_PSNR over the full 256x256 image and no
 *    byte may be more than MAX_ERR off;
 *  - stereo: for every angle folder (including opacity1.0-angle2.0), one
 *    test looping over the yaws: VIEW = Ry(+A/2) against left_Y.pgm and
 *    VIEW = Ry(-A/2) against right_Y.pgm, each rendered with
 *    vpRenderClassifiedVolume, the same bars.  Because the eyes differ from
 *    each other and from mono by only 26..48 dB, each eye must also be
 *    closer to its own reference than to the other eye's and to mono (this
 *    catches swapped eyes and an ignored VIEW matrix).
 *
 * PSNR, max error, SSIM are printed as TAP comments ("# ...").  With
 * VP_TEST_KEEP set, our images (and x4 difference images) are written into
 * VP_TEST_OUTDIR.  A missing brainsmall.den or reference image (both in
 * VP_TEST_DATA, made by "make check") is a failure.
 */
#define _POSIX_C_SOURCE 200809L

#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "volpack.h"
#include "testutil.h"

/* The bars.  Measured (the "#" lines of make check
 * TESTS=test/test_reference, test/test_reference.log): the worst of the
 * 64 images is opacity1.0-angle1.0/mono_0.pgm, 61.90 dB with a largest
 * error of 3 levels (2627 pixels differ); every other image is at 64.9 dB
 * or above with errors of at most 1.  MIN_PSNR is 1 dB below the worst, MAX_ERR the
 * largest error measured. */
#ifndef MIN_PSNR
#define MIN_PSNR 60.9   /* dB, over the full image */
#endif
#ifndef MAX_ERR
#define MAX_ERR 3       /* levels, the largest byte error */
#endif
#define NPIX ((size_t)TU_IMAGE_SIZE * TU_IMAGE_SIZE)

static const int yaws[] = { 0, 30, 45, 60, 90, 130, 200, 300 };
#define NYAWS ((int)(sizeof(yaws) / sizeof(yaws[0])))

static const char *mono_folders[] = {
    "opacity0.2-angle1.0", "opacity1.0-angle1.0"
};
static const char *stereo_folders[] = {
    "opacity0.2-angle1.0", "opacity1.0-angle1.0", "opacity1.0-angle2.0"
};

/* ---- one context per opacity, built on first use ---- */

#define MAX_BRAINS 4
static tu_brain *brains[MAX_BRAINS];
static double brain_opacity[MAX_BRAINS];
static int nbrains;

/* Returns the context for opacity O; fails the current test if it cannot
 * be built. */
static tu_brain *get_brain(double opacity)
{
    tu_brain *b = NULL;
    int i;

    for (i = 0; i < nbrains; i++)
        if (brain_opacity[i] == opacity)
            return brains[i];
    TU_BRAIN_OR_FAIL(opacity, &b);
    if (nbrains == MAX_BRAINS) {
        tu_brain_free(b);
        fail_msg("too many contexts");
    }
    brain_opacity[nbrains] = opacity;
    brains[nbrains++] = b;
    return b;
}

static int group_teardown(void **state)
{
    int i;

    (void)state;
    for (i = 0; i < nbrains; i++)
        tu_brain_free(brains[i]);
    nbrains = 0;
    return 0;
}

static void parse_folder(const char *folder, double *opacity, double *angle)
{
    if (sscanf(folder, "opacity%lf-angle%lf", opacity, angle) != 2)
        fail_msg("cannot parse folder name %s", folder);
}

/* malloc'd path of volpack-images/<folder>/<name> in the data folder. */
static char *ref_path(const char *folder, const char *name)
{
    char rel[512];

    snprintf(rel, sizeof(rel), "volpack-images/%s/%s", folder, name);
    return tu_data_path(rel);
}

/* Loads a 256x256 reference, or fails the current test. */
static int load_ref(const char *folder, const char *name, tu_image *img)
{
    char *path = ref_path(folder, name);
    int r;

    if (path == NULL)
        fail_msg("out of memory");
    r = tu_read_pgm(path, img);
    if (r == -1) {
        printf("# reference %s missing (\"make check\" makes it with "
               "test/mkref)\n", path);
        free(path);
        fail_msg("reference image %s/%s missing", folder, name);
    }
    if (r != 0 || img->width != TU_IMAGE_SIZE ||
        img->height != TU_IMAGE_SIZE) {
        tu_image_free(img);
        printf("# reference %s is not a 256x256 8-bit PGM\n", path);
        free(path);
        fail_msg("bad reference image %s/%s", folder, name);
    }
    free(path);
    return 1;
}

static void flip(const unsigned char *src, unsigned char *dst, int fx,
                 int fy)
{
    int x, y, n = TU_IMAGE_SIZE;

    for (y = 0; y < n; y++)
        for (x = 0; x < n; x++)
            dst[y * n + x] = src[(fy ? n - 1 - y : y) * n +
                                 (fx ? n - 1 - x : x)];
}

/* Prints hints about why an image is far from its reference. */
static void diagnose(const unsigned char *ours, const unsigned char *ref)
{
    static unsigned char tmp[NPIX];
    size_t i, nz_ours = 0, nz_ref = 0, sentinel = 0;
    double sum_ours = 0, sum_ref = 0;

    for (i = 0; i < NPIX; i++) {
        nz_ours += ours[i] != 0;
        nz_ref += ref[i] != 0;
        sentinel += ours[i] == 0xA5 && ref[i] != 0xA5;
        if (ours[i] != 0 && ref[i] != 0) {
            sum_ours += ours[i];
            sum_ref += ref[i];
        }
    }
    printf("#   diag: mean ours %.2f ref %.2f; nonzero px ours %zu ref %zu;"
           " ours/ref brightness on common px %.3f; px left at the 0xA5 fill"
           " (likely) %zu\n",
           tu_mean(ours, NPIX), tu_mean(ref, NPIX), nz_ours, nz_ref,
           sum_ref > 0 ? sum_ours / sum_ref : 0.0, sentinel);
    flip(ours, tmp, 1, 0);
    printf("#   diag: PSNR if ours were mirrored: left-right %.2f dB,",
           tu_psnr(tmp, ref, NPIX));
    flip(ours, tmp, 0, 1);
    printf(" up-down %.2f dB,", tu_psnr(tmp, ref, NPIX));
    flip(ours, tmp, 1, 1);
    printf(" both %.2f dB\n", tu_psnr(tmp, ref, NPIX));
}

static void keep_image(const char *folder, const char *name,
                       const unsigned char *ours, const unsigned char *ref)
{
    static unsigned char diff[NPIX];
    char file[512];
    char *path;
    size_t i;

    if (!tu_keep_outputs())
        return;
    snprintf(file, sizeof(file), "ref_%s_%s", folder, name);
    path = tu_out_path(file);
    if (path != NULL && tu_write_pgm(path, ours, TU_IMAGE_SIZE,
                                     TU_IMAGE_SIZE) != 0)
        printf("# could not write %s\n", path);
    free(path);
    if (ref == NULL)
        return;
    for (i = 0; i < NPIX; i++) {
        int d = 4 * abs((int)ours[i] - (int)ref[i]);
        diff[i] = (unsigned char)(d > 255 ? 255 : d);
    }
    snprintf(file, sizeof(file), "ref_%s_diff4_%s", folder, name);
    path = tu_out_path(file);
    if (path != NULL)
        tu_write_pgm(path, diff, TU_IMAGE_SIZE, TU_IMAGE_SIZE);
    free(path);
}

/* Prints the metrics of ours against ref; returns the PSNR. */
static double report(const char *label, const unsigned char *ours,
                     const unsigned char *ref)
{
    double psnr = tu_psnr(ours, ref, NPIX);

    printf("# %-32s PSNR %6.2f dB  max err %3d  differing px %5zu  "
           "SSIM %.4f\n", label, psnr, tu_max_abs_error(ours, ref, NPIX),
           tu_count_diff(ours, ref, NPIX),
           tu_ssim(ours, ref, TU_IMAGE_SIZE, TU_IMAGE_SIZE));
    if (psnr < MIN_PSNR)
        diagnose(ours, ref);
    fflush(stdout);
    return psnr;
}

static void render_or_fail(tu_brain *b, int yaw, double view)
{
    vpResult r;

    if ((r = tu_brain_set_view(b, view)) != VP_OK ||
        (r = tu_brain_set_model(b, yaw)) != VP_OK ||
        (r = tu_brain_render(b)) != VP_OK)
        fail_msg("yaw %d view %g: %s -> %s", yaw, view, b->step,
                 tu_error_name(r));
}

/* ---- mono ---- */

typedef struct {
    const char *folder;
    int yaw;
} mono_case;

#define NMONO (2 * NYAWS)
static mono_case mono_cases[NMONO];

static void test_mono(void **state)
{
    const mono_case *c = *state;
    double opacity, angle, psnr;
    tu_brain *b;
    tu_image ref;
    char name[64], label[96];

    parse_folder(c->folder, &opacity, &angle);
    snprintf(name, sizeof(name), "mono_%d.pgm", c->yaw);
    load_ref(c->folder, name, &ref);
    b = get_brain(opacity);
    render_or_fail(b, c->yaw, 0.0);
    snprintf(label, sizeof(label), "%s/%s", c->folder, name);
    psnr = report(label, b->image, ref.pix);
    keep_image(c->folder, name, b->image, ref.pix);
    if (!(psnr >= MIN_PSNR))
        fail_msg("%s: PSNR %.2f dB < %.1f dB", label, psnr, MIN_PSNR);
    if (tu_max_abs_error(b->image, ref.pix, NPIX) > MAX_ERR)
        fail_msg("%s: max error %d > %d", label,
                 tu_max_abs_error(b->image, ref.pix, NPIX), MAX_ERR);
    tu_image_free(&ref);
}

/* ---- stereo ---- */

static void test_stereo(void **state)
{
    const char *folder = *state;
    double opacity, angle;
    int i, eye, checked = 0, failures = 0;
    tu_brain *b;

    parse_folder(folder, &opacity, &angle);
    b = get_brain(opacity);
    for (i = 0; i < NYAWS; i++) {
        tu_image ref[2], mono;
        char name[2][64], mname[64];

        snprintf(name[0], sizeof(name[0]), "left_%d.pgm", yaws[i]);
        snprintf(name[1], sizeof(name[1]), "right_%d.pgm", yaws[i]);
        snprintf(mname, sizeof(mname), "mono_%d.pgm", yaws[i]);
        load_ref(folder, name[0], &ref[0]);
        load_ref(folder, name[1], &ref[1]);
        load_ref(folder, mname, &mono);
        for (eye = 0; eye < 2; eye++) {
            double view = eye == 0 ? angle / 2.0 : -angle / 2.0;
            double psnr, p_other, p_mono = -INFINITY;
            char label[128];

            render_or_fail(b, yaws[i], view);
            snprintf(label, sizeof(label), "%s/%s", folder, name[eye]);
            psnr = report(label, b->image, ref[eye].pix);
            p_other = tu_psnr(b->image, ref[1 - eye].pix, NPIX);
            if (mono.pix != NULL)
                p_mono = tu_psnr(b->image, mono.pix, NPIX);
            printf("#   vs other eye %.2f dB, vs mono %.2f dB\n", p_other,
                   p_mono);
            keep_image(folder, name[eye], b->image, ref[eye].pix);
            checked++;
            if (!(psnr >= MIN_PSNR)) {
                printf("#   FAIL: below %.1f dB\n", MIN_PSNR);
                failures++;
            } else if (tu_max_abs_error(b->image, ref[eye].pix, NPIX) >
                       MAX_ERR) {
                printf("#   FAIL: max error above %d\n", MAX_ERR);
                failures++;
            } else if (!(psnr > p_other) || !(psnr > p_mono)) {
                printf("#   FAIL: closer to the %s reference than to its "
                       "own (eyes swapped or VIEW ignored?)\n",
                       psnr > p_other ? "mono" : "other eye's");
                failures++;
            }
        }
        tu_image_free(&ref[0]);
        tu_image_free(&ref[1]);
        tu_image_free(&mono);
    }
    /* leave the shared context with VIEW = identity */
    tu_brain_set_view(b, 0.0);
    fflush(stdout);
    if (checked != 2 * NYAWS)
        fail_msg("%s: %d eye images measured, not %d", folder, checked,
                 2 * NYAWS);
    if (failures > 0)
        fail_msg("%s: %d of %d eye images failed", folder, failures,
                 checked);
}

int main(void)
{
    struct CMUnitTest tests[NMONO + 3];
    static char names[NMONO + 3][64];
    int f, i, n = 0;

    for (f = 0; f < 2; f++) {
        for (i = 0; i < NYAWS; i++) {
            mono_case *c = &mono_cases[f * NYAWS + i];
            struct CMUnitTest t = cmocka_unit_test_prestate(test_mono, c);
            c->folder = mono_folders[f];
            c->yaw = yaws[i];
            snprintf(names[n], sizeof(names[n]), "mono_%s_yaw%d",
                     mono_folders[f], yaws[i]);
            t.name = names[n];
            tests[n++] = t;
        }
    }
    for (f = 0; f < 3; f++) {
        struct CMUnitTest t = cmocka_unit_test_prestate(
            test_stereo, (void *)stereo_folders[f]);
        snprintf(names[n], sizeof(names[n]), "stereo_%s", stereo_folders[f]);
        t.name = names[n];
        tests[n++] = t;
    }
    (void)n;
    return cmocka_run_group_tests(tests, NULL, group_teardown);
}
