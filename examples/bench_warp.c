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
 *   The volume defaults to $VOLPACK_SHARED/data/brainsmall.den.
 */
#define _POSIX_C_SOURCE 200809L

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <volpack.h>
#include "phantom.h"

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

static float density_ramp[256];
static float gradient_ramp[VP_GRAD_MAX + 1];
static float shade_table[VP_NORM_MAX + 1];
static unsigned char image[512 * 512];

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

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static unsigned long fnv1a(const unsigned char *p, size_t n)
{
    unsigned long h = 2166136261UL;
    size_t i;
    for (i = 0; i < n; i++) {
        h ^= p[i];
        h = (h * 16777619UL) & 0xffffffffUL;
    }
    return h;
}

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

int main(int argc, char **argv)
{
    static int density_x[3] = { 0, 24, 255 };
    static float density_y[3] = { 0.0f, 1.0f, 1.0f };
    static int gradient_x[4] = { 0, 5, 20, 221 };
    static float gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    static const int yaws[] = { 30, 130 }, sizes[] = { 256, 512 };
    const char *den = NULL;
    char den_buf[4096];
    int reps = 41, i, xl, yl, zl, nvox, y, s, t;
    unsigned char *scalars;
    Voxel *voxels;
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
    if (den == NULL) {
        const char *sh = getenv("VOLPACK_SHARED");
        if (sh == NULL || sh[0] == '\0') {
            fprintf(stderr, "bench_warp: give the path of brainsmall.den "
                    "or set VOLPACK_SHARED\n");
            return 2;
        }
        snprintf(den_buf, sizeof(den_buf), "%s/data/brainsmall.den", sh);
        den = den_buf;
    }
    scalars = den_load(den, &xl, &yl, &zl);
    if (scalars == NULL) {
        fprintf(stderr, "bench_warp: cannot read %s\n", den);
        return 1;
    }
    nvox = xl * yl * zl;
    voxels = calloc((size_t)nvox, sizeof(Voxel));
    frame = malloc(sizeof(double) * (size_t)reps);
    warp = malloc(sizeof(double) * (size_t)reps);
    vpc = vpCreateContext();
    if (voxels == NULL || frame == NULL || warp == NULL || vpc == NULL) {
        fprintf(stderr, "bench_warp: out of memory\n");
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
    CHECK(vpRamp(density_ramp, (int)sizeof(float), 3, density_x, density_y));
    CHECK(vpSetClassifierTable(vpc, 0, 1, density_ramp,
                               (int)sizeof(density_ramp)));
    CHECK(vpRamp(gradient_ramp, (int)sizeof(float), 4, gradient_x,
                 gradient_y));
    CHECK(vpSetClassifierTable(vpc, 1, 2, gradient_ramp,
                               (int)sizeof(gradient_ramp)));
    CHECK(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
    CHECK(vpClassifyVolume(vpc));
    CHECK(vpSetLookupShader(vpc, 1, 1, 0, shade_table,
                            (int)sizeof(shade_table), 0, NULL, 0));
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
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));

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
            CHECK(vpCurrentMatrix(vpc, VP_MODEL));
            CHECK(vpIdentityMatrix(vpc));
            CHECK(vpRotate(vpc, VP_Y_AXIS, yaws[y]));
            CHECK(vpRotate(vpc, VP_X_AXIS, -15.0));
            CHECK(vpShadeTable(vpc));
            for (t = 0; t < 2; t++) {
                CHECK(vpSeti(vpc, VP_NUM_THREADS, t + 1));
                CHECK(vpRenderClassifiedVolume(vpc));     /* warm-up */
                for (i = 0; i < reps; i++) {
                    int w0, w1;
                    double t0;
                    CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w0));
                    t0 = now_ms();
                    CHECK(vpRenderClassifiedVolume(vpc));
                    frame[i] = now_ms() - t0;
                    CHECK(vpGetTimer(vpc, VPTIMER_WARP, &w1));
                    warp[i] = (w1 - w0) * 1e-3;
                }
                fm[t] = median(frame, reps);
                wm[t] = median(warp, reps);
                sum[t] = fnv1a(image, (size_t)n * n);
            }
            printf("%5d %4d | %9.3f %9.3f %6.2f | %9.3f %9.3f %6.2f | %s\n",
                   n, yaws[y], fm[0], fm[1], fm[0] / fm[1], wm[0], wm[1],
                   wm[1] > 0 ? wm[0] / wm[1] : 0.0,
                   sum[0] == sum[1] ? "yes" : "NO");
            if (sum[0] != sum[1])
                return 1;
        }
    }
    vpDestroyContext(vpc);
    free(scalars);
    free(voxels);
    free(frame);
    free(warp);
    return 0;
}
