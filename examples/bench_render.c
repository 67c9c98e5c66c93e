/*
 * bench_render.c: rendering benchmark for volpack-stereo and the real
 * VolPack 1.0, side by side.  It uses only the VolPack 1.0 API; our
 * extensions are guarded by #ifdef VP_STEREO_ANGLE (defined only by
 * volpack-stereo's volpack.h).
 *
 * It renders brainsmall at the reference settings (test/data/README,
 * opacity O = 1.0): 4-byte voxels through vpVolumeNormals,
 * density ramp {0,24,255} -> {0,1,1}, gradient ramp {0,5,20,221} ->
 * {0,0,1,1}, min voxel opacity 0.05, vpClassifyVolume, 1-channel lookup
 * shader, depth cueing 1.4/1.5, MODEL = Rx(-15) Ry(yaw) (concat-left),
 * PROJECT = vpWindow(-.5,.5,...), into a 256x256 VP_LUMINANCE image, with
 * vpRenderClassifiedVolume, for the non-axis-aligned reference yaws 30,
 * 45, 60, 130, 200, 300, at VP_MAX_RAY_OPACITY 0.95 and 1.0.  Each
 * (threshold, yaw) is rendered once to warm up, then -n times (default
 * 31); the median, minimum and mean wall time per frame are printed
 * (clock_gettime(CLOCK_MONOTONIC)).  vpShadeTable runs once per yaw,
 * outside the timed loop, and is timed separately.  With volpack-stereo
 * the per-frame average of the timers SHADE, COMPOSITE, WARP, RENDER and
 * CLEAR (vpGetTimer, microseconds) is printed too; VolPack 1.0 in Debian
 * has no timers (they read 0), so they are not printed for it.
 * A checksum of each image (FNV-1a) lets the two libraries' images be
 * compared; -w DIR writes them as PGM files.
 *
 * Usage: bench_render [-n reps] [-csv file] [-w dir] [brainsmall.den]
 *   The volume defaults to $VP_TEST_DATA/brainsmall.den, else
 *   test-data/brainsmall.den (scene.h, ref_default_den).
 *
 * Side-by-side build (from the top of the source tree; the scene set-up
 * in scene.c uses only the VolPack 1.0 interface):
 *
 *   # the real VolPack (apt-get install libvolpack1-dev): system header
 *   gcc -O2 examples/bench_render.c examples/scene.c examples/phantom.c \
 *       -o /tmp/bench_vp -lvolpack -lm
 *   # volpack-stereo (libtool build in the top directory)
 *   gcc -O2 -Iinclude examples/bench_render.c examples/scene.c \
 *       examples/phantom.c -o /tmp/bench_ours .libs/libvolpack.so \
 *       -Wl,-rpath,$PWD/.libs -lm
 *   # or straight from the sources
 *   gcc -std=c11 -O2 -Iinclude -Isrc examples/bench_render.c \
 *       examples/scene.c examples/phantom.c src/?*.c -lpthread \
 *       -o /tmp/bench_ours -lm
 *
 *   gzip -dc test/data/brainsmall.den.gz >/tmp/brainsmall.den
 *   /tmp/bench_vp   -csv /tmp/vp.csv   /tmp/brainsmall.den
 *   /tmp/bench_ours -csv /tmp/ours.csv /tmp/brainsmall.den
 *
 * `bench_render -build` prints these commands.
 */
#define _POSIX_C_SOURCE 200809L

#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <volpack.h>
#include "scene.h"

#ifdef VP_STEREO_ANGLE
#define IMPL_NAME "volpack-stereo"
#else
#define IMPL_NAME "volpack-1.0"
#endif

#define IMG 256

static const int yaws[] = { 30, 45, 60, 130, 200, 300 };
#define NYAWS ((int)(sizeof(yaws) / sizeof(yaws[0])))
static const double thresholds[] = { 0.95, 1.0 };
#define NTHR 2

static unsigned char image[IMG * IMG];

static void check(vpResult r, const char *what)
{
    if (r != VP_OK) {
        const char *s = vpGetErrorString(r);
        fprintf(stderr, "bench_render: %s failed: %s (%u)\n", what,
                s ? s : "?", r);
        exit(1);
    }
}
#define CHECK(call) check((call), #call)
/* a scene.c step: the failing call is in scene.step */
#define SCENE(call) do { vpResult r_ = (call); check(r_, scene.step); } \
    while (0)

static void usage(void)
{
    fprintf(stderr, "usage: bench_render [-n reps] [-csv file] [-w dir] "
            "[-build] [brainsmall.den]\n");
    exit(2);
}

static void print_build(void)
{
    printf("# the real VolPack (system header and library):\n"
           "gcc -O2 examples/bench_render.c examples/scene.c "
           "examples/phantom.c -o /tmp/bench_vp -lvolpack -lm\n"
           "# volpack-stereo, libtool build in the top directory:\n"
           "gcc -O2 -Iinclude examples/bench_render.c examples/scene.c "
           "examples/phantom.c -o /tmp/bench_ours .libs/libvolpack.so "
           "-Wl,-rpath,$PWD/.libs -lm\n"
           "# volpack-stereo from the sources:\n"
           "gcc -std=c11 -O2 -Iinclude -Isrc examples/bench_render.c "
           "examples/scene.c examples/phantom.c src/*.c -lpthread "
           "-o /tmp/bench_ours -lm\n");
}

int main(int argc, char **argv)
{
    static RefScene scene;
    const char *den = NULL, *csv_path = NULL, *img_dir = NULL;
    int reps = 31, i, t, y, r;
    vpContext *vpc;
    FILE *csv = NULL;
    double *times, *all[NTHR];
    double t0, setup_ms, med[NTHR][NYAWS];

    for (i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-n") && i + 1 < argc) {
            reps = atoi(argv[++i]);
            if (reps < 1)
                usage();
        } else if (!strcmp(argv[i], "-csv") && i + 1 < argc) {
            csv_path = argv[++i];
        } else if (!strcmp(argv[i], "-w") && i + 1 < argc) {
            img_dir = argv[++i];
        } else if (!strcmp(argv[i], "-build")) {
            print_build();
            return 0;
        } else if (argv[i][0] == '-') {
            usage();
        } else {
            den = argv[i];
        }
    }
    if ((i = ref_load_den(&scene, den, "bench_render")) != 0)
        return i;
    times = malloc(sizeof(double) * (size_t)reps);
    for (t = 0; t < NTHR; t++)
        all[t] = malloc(sizeof(double) * (size_t)reps * NYAWS);
    if (times == NULL || all[0] == NULL || all[1] == NULL) {
        fprintf(stderr, "bench_render: out of memory\n");
        return 1;
    }
    if (csv_path != NULL && (csv = fopen(csv_path, "w")) == NULL) {
        fprintf(stderr, "bench_render: cannot write %s\n", csv_path);
        return 1;
    }

    /* ---- the reference pipeline (scene.h), O = 1.0 ---- */
    t0 = ref_now_ms();
    SCENE(ref_layout(&scene, 2));
    vpc = scene.vpc;
    SCENE(ref_normals(&scene));
    SCENE(ref_classifier(&scene, 1.0));
    CHECK(vpClassifyVolume(vpc));
    SCENE(ref_shading(&scene));
    SCENE(ref_view(&scene));
    CHECK(vpSetImage(vpc, image, IMG, IMG, IMG, VP_LUMINANCE));
    setup_ms = ref_now_ms() - t0;

    printf("# %s: brainsmall %dx%dx%d, O = 1.0, %dx%d VP_LUMINANCE, "
           "vpRenderClassifiedVolume, %d reps per yaw after 1 warm-up\n",
           IMPL_NAME, scene.xlen, scene.ylen, scene.zlen, IMG, IMG, reps);
    printf("# setup (vpVolumeNormals + vpClassifyVolume + state): %.1f ms\n",
           setup_ms);
#ifdef VP_STEREO_ANGLE
    printf("%-5s %4s %9s %9s %9s %9s  %9s %9s %9s %9s %9s  %s\n", "thr",
           "yaw", "median_ms", "min_ms", "mean_ms", "shade_ms", "SHADE_us",
           "COMP_us", "WARP_us", "RENDER_us", "CLEAR_us", "checksum");
#else
    printf("%-5s %4s %9s %9s %9s %9s  %s\n", "thr", "yaw", "median_ms",
           "min_ms", "mean_ms", "shade_ms", "checksum");
#endif
    if (csv != NULL)
        fprintf(csv, "impl,max_ray_opacity,yaw,reps,median_ms,min_ms,"
                "mean_ms,shade_table_ms,timer_shade_us,timer_composite_us,"
                "timer_warp_us,timer_render_us,timer_clear_us,checksum\n");

    for (t = 0; t < NTHR; t++) {
        CHECK(vpSetd(vpc, VP_MAX_RAY_OPACITY, thresholds[t]));
        for (y = 0; y < NYAWS; y++) {
            double sum = 0.0, mn = 1e30, shade_ms, md;
            static const int timer_ids[5] = { VPTIMER_SHADE,
                VPTIMER_COMPOSITE, VPTIMER_WARP, VPTIMER_RENDER,
                VPTIMER_CLEAR };
            double timer_avg[5] = { 0, 0, 0, 0, 0 };
            unsigned long sum_img;
            int shade_us = 0;

            SCENE(ref_model(&scene, yaws[y], -15.0));
            vpClearTimer(vpc, VPTIMER_SHADE);
            t0 = ref_now_ms();
            CHECK(vpShadeTable(vpc));
            shade_ms = ref_now_ms() - t0;
            vpGetTimer(vpc, VPTIMER_SHADE, &shade_us);
            CHECK(vpRenderClassifiedVolume(vpc));       /* warm-up */
            for (i = 1; i < 5; i++)
                vpClearTimer(vpc, timer_ids[i]);
            for (r = 0; r < reps; r++) {
                t0 = ref_now_ms();
                CHECK(vpRenderClassifiedVolume(vpc));
                times[r] = ref_now_ms() - t0;
                all[t][y * reps + r] = times[r];
                sum += times[r];
                if (times[r] < mn)
                    mn = times[r];
            }
            /* SHADE: the one vpShadeTable call; the others: per frame */
            timer_avg[0] = shade_us;
            for (i = 1; i < 5; i++) {
                int us = 0;
                vpGetTimer(vpc, timer_ids[i], &us);
                timer_avg[i] = (double)us / reps;
            }
            md = ref_median(times, reps);
            med[t][y] = md;
            sum_img = ref_fnv1a(image, sizeof(image));
#ifdef VP_STEREO_ANGLE
            printf("%-5.2f %4d %9.3f %9.3f %9.3f %9.3f  %9.0f %9.1f %9.1f "
                   "%9.1f %9.1f  %08lx\n", thresholds[t], yaws[y], md, mn,
                   sum / reps, shade_ms, timer_avg[0], timer_avg[1],
                   timer_avg[2], timer_avg[3], timer_avg[4], sum_img);
#else
            (void)timer_avg;
            printf("%-5.2f %4d %9.3f %9.3f %9.3f %9.3f  %08lx\n",
                   thresholds[t], yaws[y], md, mn, sum / reps, shade_ms,
                   sum_img);
#endif
            if (csv != NULL) {
#ifdef VP_STEREO_ANGLE
                fprintf(csv, "%s,%.2f,%d,%d,%.4f,%.4f,%.4f,%.4f,%.0f,%.1f,"
                        "%.1f,%.1f,%.1f,%08lx\n", IMPL_NAME, thresholds[t],
                        yaws[y], reps, md, mn, sum / reps, shade_ms,
                        timer_avg[0], timer_avg[1], timer_avg[2],
                        timer_avg[3], timer_avg[4], sum_img);
#else
                fprintf(csv, "%s,%.2f,%d,%d,%.4f,%.4f,%.4f,%.4f,,,,,,%08lx\n",
                        IMPL_NAME, thresholds[t], yaws[y], reps, md, mn,
                        sum / reps, shade_ms, sum_img);
#endif
            }
            if (img_dir != NULL) {
                char path[4096];
                FILE *fp;
                snprintf(path, sizeof(path), "%s/bench_%s_thr%.2f_yaw%d.pgm",
                         img_dir, IMPL_NAME, thresholds[t], yaws[y]);
                if ((fp = fopen(path, "wb")) != NULL) {
                    fprintf(fp, "P5\n%d %d\n255\n", IMG, IMG);
                    fwrite(image, 1, sizeof(image), fp);
                    fclose(fp);
                } else {
                    fprintf(stderr, "bench_render: cannot write %s\n", path);
                }
            }
        }
    }

    printf("# summary (%s): median ms/frame over all %d yaws x %d reps\n",
           IMPL_NAME, NYAWS, reps);
    for (t = 0; t < NTHR; t++) {
        double mm = ref_median(all[t], reps * NYAWS);
        double worst = 0;
        for (y = 0; y < NYAWS; y++)
            if (med[t][y] > worst)
                worst = med[t][y];
        printf("#   VP_MAX_RAY_OPACITY %.2f: median %.3f ms, slowest yaw "
               "median %.3f ms\n", thresholds[t], mm, worst);
        if (csv != NULL)
            fprintf(csv, "%s,%.2f,all,%d,%.4f,,,,,,,,,\n", IMPL_NAME,
                    thresholds[t], reps * NYAWS, mm);
    }

    if (csv != NULL)
        fclose(csv);
    ref_free(&scene);
    free(times);
    free(all[0]);
    free(all[1]);
    return 0;
}
