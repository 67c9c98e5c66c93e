/*
 * bench_render.c: rendering benchmark for volpack-stereo and the real
 * VolPack 1.0, side by side.  It uses only the VolPack 1.0 API; our
 * extensions are guarded by #ifdef VP_STEREO_ANGLE (defined only by
 * volpack-stereo's volpack.h).
 *
 * It renders brainsmall at the reference settings (shared/reference/
 * README.md, opacity O = 1.0): 4-byte voxels through vpVolumeNormals,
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
 *   The volume defaults to $VOLPACK_SHARED/data/brainsmall.den.
 *
 * Side-by-side build (from the top of the source tree):
 *
 *   # the real VolPack (apt-get install libvolpack1-dev): system header
 *   gcc -O2 examples/bench_render.c -o /tmp/bench_vp -lvolpack -lm
 *   # volpack-stereo (libtool build in the top directory)
 *   gcc -O2 -Iinclude examples/bench_render.c -o /tmp/bench_ours \
 *       .libs/libvolpack.so -Wl,-rpath,$PWD/.libs -lm
 *   # or straight from the sources
 *   gcc -std=c11 -O2 -Iinclude -Isrc examples/bench_render.c src/?*.c \
 *       -o /tmp/bench_ours -lm
 *
 *   VOLPACK_SHARED=../shared /tmp/bench_vp   -csv /tmp/vp.csv
 *   VOLPACK_SHARED=../shared /tmp/bench_ours -csv /tmp/ours.csv
 *
 * `bench_render -build` prints these commands.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <volpack.h>

#ifdef VP_STEREO_ANGLE
#define IMPL_NAME "volpack-stereo"
#else
#define IMPL_NAME "volpack-1.0"
#endif

#define XLEN 128
#define YLEN 128
#define ZLEN 84
#define DEN_HEADER 62
#define IMG 256

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

static const int yaws[] = { 30, 45, 60, 130, 200, 300 };
#define NYAWS ((int)(sizeof(yaws) / sizeof(yaws[0])))
static const double thresholds[] = { 0.95, 1.0 };
#define NTHR 2

static float density_ramp[256];
static float gradient_ramp[VP_GRAD_MAX + 1];
static float shade_table[VP_NORM_MAX + 1];
static unsigned char image[IMG * IMG];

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

static void check(vpContext *vpc, vpResult r, const char *what)
{
    if (r != VP_OK) {
        const char *s = vpGetErrorString(r);
        fprintf(stderr, "bench_render: %s failed: %s (%u)\n", what,
                s ? s : "?", r);
        (void)vpc;
        exit(1);
    }
}
#define CHECK(call) check(vpc, (call), #call)

static void usage(void)
{
    fprintf(stderr, "usage: bench_render [-n reps] [-csv file] [-w dir] "
            "[-build] [brainsmall.den]\n");
    exit(2);
}

static void print_build(void)
{
    printf("# the real VolPack (system header and library):\n"
           "gcc -O2 examples/bench_render.c -o /tmp/bench_vp -lvolpack -lm\n"
           "# volpack-stereo, libtool build in the top directory:\n"
           "gcc -O2 -Iinclude examples/bench_render.c -o /tmp/bench_ours "
           ".libs/libvolpack.so -Wl,-rpath,$PWD/.libs -lm\n"
           "# volpack-stereo from the sources:\n"
           "gcc -std=c11 -O2 -Iinclude -Isrc examples/bench_render.c "
           "src/*.c -o /tmp/bench_ours -lm\n");
}

static unsigned char *load_den(const char *path)
{
    size_t n = (size_t)XLEN * YLEN * ZLEN;
    unsigned char *d = malloc(n);
    FILE *fp = fopen(path, "rb");

    if (fp == NULL || d == NULL || fseek(fp, DEN_HEADER, SEEK_SET) != 0 ||
        fread(d, 1, n, fp) != n) {
        fprintf(stderr, "bench_render: cannot read %s: %s\n", path,
                fp == NULL ? strerror(errno) : "short file");
        exit(1);
    }
    fclose(fp);
    return d;
}

static void set_model(vpContext *vpc, double yaw)
{
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpRotate(vpc, VP_Y_AXIS, yaw));
    CHECK(vpRotate(vpc, VP_X_AXIS, -15.0));
}

int main(int argc, char **argv)
{
    static int density_x[3] = { 0, 24, 255 };
    static float density_y[3] = { 0.0f, 1.0f, 1.0f };
    static int gradient_x[4] = { 0, 5, 20, 221 };
    static float gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    const char *den = NULL, *csv_path = NULL, *img_dir = NULL;
    char den_buf[4096];
    int reps = 31, i, t, y, r;
    unsigned char *scalars;
    Voxel *voxels;
    int nvox = XLEN * YLEN * ZLEN;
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
    if (den == NULL) {
        const char *sh = getenv("VOLPACK_SHARED");
        if (sh == NULL || sh[0] == '\0') {
            fprintf(stderr, "bench_render: give the path of brainsmall.den "
                    "or set VOLPACK_SHARED\n");
            return 2;
        }
        snprintf(den_buf, sizeof(den_buf), "%s/data/brainsmall.den", sh);
        den = den_buf;
    }

    scalars = load_den(den);
    voxels = calloc((size_t)nvox, sizeof(Voxel));
    times = malloc(sizeof(double) * (size_t)reps);
    for (t = 0; t < NTHR; t++)
        all[t] = malloc(sizeof(double) * (size_t)reps * NYAWS);
    if (voxels == NULL || times == NULL || all[0] == NULL || all[1] == NULL) {
        fprintf(stderr, "bench_render: out of memory\n");
        return 1;
    }
    if (csv_path != NULL && (csv = fopen(csv_path, "w")) == NULL) {
        fprintf(stderr, "bench_render: cannot write %s\n", csv_path);
        return 1;
    }

    /* ---- the reference pipeline ---- */
    t0 = now_ms();
    vpc = vpCreateContext();
    if (vpc == NULL) {
        fprintf(stderr, "bench_render: vpCreateContext failed\n");
        return 1;
    }
    CHECK(vpSetVolumeSize(vpc, XLEN, YLEN, ZLEN));
    CHECK(vpSetVoxelSize(vpc, (int)sizeof(Voxel), 3, 2, 2));
    CHECK(vpSetVoxelField(vpc, 0, (int)sizeof(short),
                          (int)offsetof(Voxel, normal), VP_NORM_MAX));
    CHECK(vpSetVoxelField(vpc, 1, 1, (int)offsetof(Voxel, density), 255));
    CHECK(vpSetVoxelField(vpc, 2, 1, (int)offsetof(Voxel, gradient),
                          VP_GRAD_MAX));
    CHECK(vpSetRawVoxels(vpc, voxels, nvox * (int)sizeof(Voxel),
                         (int)sizeof(Voxel), XLEN * (int)sizeof(Voxel),
                         XLEN * YLEN * (int)sizeof(Voxel)));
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
    CHECK(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(vpCurrentMatrix(vpc, VP_PROJECT));
    CHECK(vpIdentityMatrix(vpc));
    CHECK(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    CHECK(vpCurrentMatrix(vpc, VP_MODEL));
    CHECK(vpSetImage(vpc, image, IMG, IMG, IMG, VP_LUMINANCE));
    setup_ms = now_ms() - t0;

    printf("# %s: brainsmall %dx%dx%d, O = 1.0, %dx%d VP_LUMINANCE, "
           "vpRenderClassifiedVolume, %d reps per yaw after 1 warm-up\n",
           IMPL_NAME, XLEN, YLEN, ZLEN, IMG, IMG, reps);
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

            set_model(vpc, yaws[y]);
            vpClearTimer(vpc, VPTIMER_SHADE);
            t0 = now_ms();
            CHECK(vpShadeTable(vpc));
            shade_ms = now_ms() - t0;
            vpGetTimer(vpc, VPTIMER_SHADE, &shade_us);
            CHECK(vpRenderClassifiedVolume(vpc));       /* warm-up */
            for (i = 1; i < 5; i++)
                vpClearTimer(vpc, timer_ids[i]);
            for (r = 0; r < reps; r++) {
                t0 = now_ms();
                CHECK(vpRenderClassifiedVolume(vpc));
                times[r] = now_ms() - t0;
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
            md = median(times, reps);
            med[t][y] = md;
            sum_img = fnv1a(image, sizeof(image));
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
        double mm = median(all[t], reps * NYAWS);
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
    vpDestroyContext(vpc);
    free(voxels);
    free(scalars);
    free(times);
    free(all[0]);
    free(all[1]);
    return 0;
}
