/*
 * bench_warp.c: the 2-D warp stage of a mono render, on 1 and 2 threads.
 *
 * Renders brainsmall at the reference settings (as bench_render: O = 1.0,
 * VP_MAX_RAY_OPACITY 0.95, MODEL = Rx(-15) Ry(yaw), VP_LUMINANCE) at yaws
 * 30 and 130 into 256x256 and 512x512 images, with VP_NUM_THREADS 1 and 2,
 * and prints per frame the median wall time of vpRenderClassifiedVolume
 * and the median warp time (the VPTIMER_WARP microseconds it added), over
 * -n repetitions (default 41) after one warm-up render, and their ratios
 * 1 thread / 2 threads.  A checksum shows the images of 1 and 2 threads
 * are the same.  It uses the public API only.
 *
 * Usage: bench_warp [-n reps] [brainsmall.den]
 *   The volume defaults to $VP_TEST_DATA/brainsmall.den, else
 *   test-data/brainsmall.den (scene.h, ref_default_den).
 */
#define _POSIX_C_SOURCE 200809L

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <volpack.h>
#include "scene.h"

static unsigned char image[512 * 512];

static void check(vpResult r, const char *what)
{
    if (r != VP_OK) {
        const char *s = vpGetErrorString(r);
        fprintf(stderr, "bench_warp: %s failed: %s (%u)\n", what,
                s ? s : "?", r);
        exit(1);
    }
}
#define CHECK(call) check((call), #call)
/* a scene.c step: the failing call is in scene.step */
#define SCENE(call) do { vpResult r_ = (call); check(r_, scene.step); } \
    while (0)

int main(int argc, char **argv)
{
    static const int yaws[] = { 30, 130 }, sizes[] = { 256, 512 };
    static RefScene scene;
    const char *den = NULL;
    int reps = 41, i, y, s, t;
    double *frame, *warp;
    vpContext *vpc;

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) {
            reps = atoi(argv[++i]);
            if (reps < 1)
                reps = 1;
        } else if ((!strcmp(argv[i], "-csv") || !strcmp(argv[i], "-w")) &&
                   i + 1 < argc) {
            i++;    /* bench_render's options (BENCH_ARGS): not used here */
        } else if (argv[i][0] == '-') {
            fprintf(stderr, "usage: bench_warp [-n reps] [brainsmall.den]\n");
            return 2;
        } else {
            den = argv[i];
        }
    }
    if ((i = ref_load_den(&scene, den, "bench_warp")) != 0)
        return i;
    frame = malloc(sizeof(double) * (size_t)reps);
    warp = malloc(sizeof(double) * (size_t)reps);
    if (frame == NULL || warp == NULL) {
        fprintf(stderr, "bench_warp: out of memory\n");
        return 1;
    }
    SCENE(ref_layout(&scene, 2));
    vpc = scene.vpc;
    SCENE(ref_normals(&scene));
    SCENE(ref_classifier(&scene, 1.0));
    CHECK(vpClassifyVolume(vpc));
    SCENE(ref_shading(&scene));
    SCENE(ref_view(&scene));

    printf("bench_warp: brainsmall, VP_LUMINANCE, %d reps, medians in ms\n",
           reps);
    printf("%5s %4s | %9s %9s %6s | %9s %9s %6s | %s\n", "size", "yaw",
           "frame 1t", "frame 2t", "ratio", "warp 1t", "warp 2t",
           "ratio", "same");
    for (s = 0; s < 2; s++) {
        const int n = sizes[s];
        CHECK(vpSetImage(vpc, image, n, n, n, VP_LUMINANCE));
        for (y = 0; y < 2; y++) {
            double fm[2], wm[2];
            unsigned long sum[2];
            SCENE(ref_model(&scene, yaws[y], -15.0));
            CHECK(vpShadeTable(vpc));
            for (t = 0; t < 2; t++) {
                CHECK(vpSeti(vpc, VP_NUM_THREADS, t + 1));
                CHECK(vpRenderClassifiedVolume(vpc));     /* warm-up */
                for (i = 0; i < reps; i++) {
                    int w0, w1;
                    double t0;
                    CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w0));
                    t0 = ref_now_ms();
                    CHECK(vpRenderClassifiedVolume(vpc));
                    frame[i] = ref_now_ms() - t0;
                    CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w1));
                    warp[i] = (w1 - w0) * 1e-3;
                }
                fm[t] = ref_median(frame, reps);
                wm[t] = ref_median(warp, reps);
                sum[t] = ref_fnv1a(image, (size_t)n * n);
            }
            printf("%5d %4d | %9.3f %9.3f %6.2f | %9.3f %9.3f %6.2f | %s\n",
                   n, yaws[y], fm[0], fm[1], fm[0] / fm[1], wm[0], wm[1],
                   wm[1] > 0 ? wm[0] / wm[1] : 0.0,
                   sum[0] == sum[1] ? "yes" : "NO");
            if (sum[0] != sum[1])
                return 1;
        }
    }
    ref_free(&scene);
    free(frame);
    free(warp);
    return 0;
}
