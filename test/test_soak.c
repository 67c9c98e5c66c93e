/*
 * test_soak.c: long runs and threads.
 *
 *  - test_soak: 2,000 renders (1,000 mono + 1,000 stereo pairs; 10,000
 *    renders with VP_SOAK=1) on a small volume, changing the view every
 *    render and the classifier, shade table, stereo mode, image size and
 *    lights every few renders.  After a warm-up the resident set size
 *    (/proc/self/statm) must not grow.  Under a sanitizer or valgrind,
 *    whose allocators hold on to freed memory, only the count of live
 *    blocks (through VP_LOG_ALLOC_FUNC / VP_LOG_FREE_FUNC) is checked.
 *  - test_threads: several contexts render at once from several threads
 *    (sharing the raw voxels and the tables read-only) and every image is
 *    byte-identical to the same render done alone in one thread.
 *    Contexts are independent; one context is never used by two threads.
 */
#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "volpack.h"

#if defined(__SANITIZE_ADDRESS__)
#define VP_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || \
    __has_feature(thread_sanitizer)
#define VP_SANITIZED 1
#endif
#endif
#ifndef VP_SANITIZED
#define VP_SANITIZED 0
#endif

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
} voxel;

#define XL 20
#define YL 18
#define ZL 16
#define NV (XL * YL * ZL)
#define NSHADE (VP_NORM_MAX + 1)
#define MAXW 48

/* Read-only data shared by every context. */
static voxel vox[NV];
static unsigned char scalars[NV];
static float gramp[VP_GRAD_MAX + 1];
static float dramps[4][256];

static void make_data(void)
{
    static int done;
    int x, y, z, t;
    if (done)
        return;
    for (z = 0; z < ZL; z++)
        for (y = 0; y < YL; y++)
            for (x = 0; x < XL; x++) {
                double fx = (x - XL / 2.0) / 6.0, fy = (y - YL / 2.0) / 5.0;
                double fz = (z - ZL / 2.0) / 4.5;
                double v = 255.0 * exp(-(fx * fx + fy * fy + fz * fz)) +
                           30.0 * sin(0.8 * x) * cos(0.6 * y + z);
                scalars[(z * YL + y) * XL + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    for (t = 0; t < 4; t++) {
        int dx[] = { 0, 40 + 20 * t, 150, 255 };
        float dy[] = { 0.0f, 0.0f, 0.6f + 0.1f * t, 1.0f };
        assert_int_equal(vpRamp(dramps[t], sizeof(float), 4, dx, dy), VP_OK);
    }
    {
        int gx[] = { 0, 8, VP_GRAD_MAX };
        float gy[] = { 0.2f, 1.0f, 1.0f };
        assert_int_equal(vpRamp(gramp, sizeof(float), 3, gx, gy), VP_OK);
    }
    {
        /* the voxels are computed once, with a scratch context */
        vpContext *c = vpCreateContext();
        assert_non_null(c);
        assert_int_equal(vpSetVolumeSize(c, XL, YL, ZL), VP_OK);
        assert_int_equal(vpSetVoxelSize(c, sizeof(voxel), 3, 2, 2), VP_OK);
        assert_int_equal(vpSetVoxelField(c, 0, 2, 0, VP_NORM_MAX), VP_OK);
        assert_int_equal(vpSetVoxelField(c, 1, 1, 2, 255), VP_OK);
        assert_int_equal(vpSetVoxelField(c, 2, 1, 3, VP_GRAD_MAX), VP_OK);
        assert_int_equal(vpSetRawVoxels(c, vox, sizeof(vox), sizeof(voxel),
                                        XL * sizeof(voxel),
                                        XL * YL * sizeof(voxel)), VP_OK);
        assert_int_equal(vpVolumeNormals(c, scalars, NV, 1, 2, 0), VP_OK);
        vpDestroyContext(c);
    }
    done = 1;
}

/* One context on the shared voxels with its own shade table. */
typedef struct {
    vpContext *vpc;
    float shade[NSHADE];
    unsigned char img[MAXW * MAXW], left[MAXW * MAXW], right[MAXW * MAXW];
} ctx;

static void log_alloc(void *p, int size, char *use, int line, char *file,
                      void *client);
static void log_free(void *p, void *client);

/* Builds without cmocka asserts (also runs in worker threads); with log,
 * every allocation is counted from the start. */
static vpResult ctx_init(ctx *c, int ramp, int log)
{
    vpResult r;
    c->vpc = vpCreateContext();
    if (c->vpc == NULL)
        return VPERROR_NO_MEMORY;
    if (log &&
        ((r = vpSetCallback(c->vpc, VP_LOG_ALLOC_FUNC, (void *)log_alloc)) ||
         (r = vpSetCallback(c->vpc, VP_LOG_FREE_FUNC, (void *)log_free))))
        return r;
    if ((r = vpSetVolumeSize(c->vpc, XL, YL, ZL)) ||
        (r = vpSetVoxelSize(c->vpc, sizeof(voxel), 3, 2, 2)) ||
        (r = vpSetVoxelField(c->vpc, 0, 2, 0, VP_NORM_MAX)) ||
        (r = vpSetVoxelField(c->vpc, 1, 1, 2, 255)) ||
        (r = vpSetVoxelField(c->vpc, 2, 1, 3, VP_GRAD_MAX)) ||
        (r = vpSetRawVoxels(c->vpc, vox, sizeof(vox), sizeof(voxel),
                            XL * sizeof(voxel), XL * YL * sizeof(voxel))) ||
        (r = vpSetClassifierTable(c->vpc, 0, 1, dramps[ramp],
                                  sizeof(dramps[ramp]))) ||
        (r = vpSetClassifierTable(c->vpc, 1, 2, gramp, sizeof(gramp))) ||
        (r = vpSetd(c->vpc, VP_MIN_VOXEL_OPACITY, 0.05)) ||
        (r = vpClassifyVolume(c->vpc)) ||
        (r = vpSetLookupShader(c->vpc, 1, 1, 0, c->shade, sizeof(c->shade), 0,
                               NULL, 0)) ||
        (r = vpSetMaterial(c->vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                           0.5, 0.5, 0.5)) ||
        (r = vpShadeTable(c->vpc)) ||
        (r = vpSetImage(c->vpc, c->img, MAXW, MAXW, MAXW, VP_LUMINANCE)))
        return r;
    return VP_OK;
}

/* The view of render number i: yaw and pitch wander over every axis. */
static vpResult view_of(vpContext *vpc, int i)
{
    vpResult r;
    if ((r = vpCurrentMatrix(vpc, VP_VIEW)) ||
        (r = vpIdentityMatrix(vpc)) ||
        (r = vpRotate(vpc, VP_Y_AXIS, fmod(i * 37.0, 360.0))) ||
        (r = vpRotate(vpc, VP_X_AXIS, fmod(i * 13.0, 360.0) - 180.0)))
        return r;
    return vpCurrentMatrix(vpc, VP_MODEL);
}

/* ---- live-block accounting through the logging callbacks ---- */

static long live_blocks;

static void log_alloc(void *p, int size, char *use, int line, char *file,
                      void *client)
{
    (void)p; (void)size; (void)use; (void)line; (void)file; (void)client;
    live_blocks++;
}

static void log_free(void *p, void *client)
{
    (void)p; (void)client;
    live_blocks--;
}

static long rss_pages(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    long size = 0, rss = -1;
    if (f == NULL)
        return -1;
    if (fscanf(f, "%ld %ld", &size, &rss) != 2)
        rss = -1;
    fclose(f);
    return rss;
}

static int under_valgrind(void)
{
    const char *v = getenv("VP_VALGRIND");
    const char *p = getenv("LD_PRELOAD");
    return (v != NULL && *v != '\0') ||
           (p != NULL && strstr(p, "vgpreload") != NULL);
}

static void test_soak(void **state)
{
    const char *env = getenv("VP_SOAK");
    const int total = (env != NULL && *env != '\0' && strcmp(env, "0") != 0)
                          ? 10000 : 2000;
    const int warmup = 200;
    const int check_rss = !VP_SANITIZED && !under_valgrind();
    ctx *c = calloc(1, sizeof(*c));
    long rss0 = 0, rss1, live0 = 0, peak = 0;
    int i, renders = 0, stereo = 0;
    const int modes[3] = { VP_STEREO_LEFT_EYE, VP_STEREO_MIDDLE_EYE,
                           VP_STEREO_SEPARATE };
    (void)state;

    make_data();
    assert_non_null(c);
    assert_int_equal(ctx_init(c, 0, 1), VP_OK);
    for (i = 0; renders < total; i++) {
        if (i == warmup) {
            rss0 = rss_pages();
            live0 = live_blocks;
        }
        assert_int_equal(view_of(c->vpc, i), VP_OK);
        if (i % 7 == 0) {
            /* a new classification (it is rebuilt from scratch) */
            assert_int_equal(vpSetClassifierTable(c->vpc, 0, 1,
                                                  dramps[(i / 7) % 4],
                                                  sizeof(dramps[0])), VP_OK);
            assert_int_equal(vpClassifyVolume(c->vpc), VP_OK);
        }
        if (i % 5 == 0) {
            assert_int_equal(vpSetLight(c->vpc, VP_LIGHT0, VP_DIRECTION,
                                        sin(i * 0.1), 0.5, 1.0), VP_OK);
            assert_int_equal(vpShadeTable(c->vpc), VP_OK);
        }
        if (i % 11 == 0) {
            /* image sizes change: the buffers grow and shrink */
            int w = 24 + (i / 11) % 25;
            assert_int_equal(vpSetImage(c->vpc, c->img, w, w, MAXW,
                                        VP_LUMINANCE), VP_OK);
            assert_int_equal(vpSetd(c->vpc, VP_STEREO_ANGLE,
                                    fmod(i * 0.7, VP_STEREO_ANGLE_MAX)),
                             VP_OK);
            assert_int_equal(vpSeti(c->vpc, VP_STEREO_MODE,
                                    modes[(i / 11) % 3]), VP_OK);
            /* every re-projection with every mode (period 3 x 3) */
            assert_int_equal(vpSeti(c->vpc, VP_STEREO_REPROJECTION,
                                    VP_REPROJECT_NEAREST + (i / 33) % 3),
                             VP_OK);
            assert_int_equal(vpEnable(c->vpc, VP_DEPTH_CUE, (i / 11) & 1),
                             VP_OK);
        }
        if (i % 13 == 0) {
            /* an error now and then must not leak either */
            assert_int_equal(vpSetd(c->vpc, VP_MAX_RAY_OPACITY, 2.0),
                             VPERROR_BAD_VALUE);
            assert_int_equal(vpRenderStereo(c->vpc, c->left, c->left),
                             VPERROR_BAD_IMAGE);
            assert_int_equal(vpGetError(c->vpc), VPERROR_BAD_VALUE);
        }
        if (i & 1) {
            assert_int_equal(vpRenderStereo(c->vpc, c->left, c->right),
                             VP_OK);
            renders += 2;
            stereo++;
        } else {
            assert_int_equal(vpRenderClassifiedVolume(c->vpc), VP_OK);
            renders++;
        }
        if (live_blocks > peak)
            peak = live_blocks;
    }
    rss1 = rss_pages();
    print_message("# soak: %d renders (%d stereo pairs), live blocks %ld -> "
                  "%ld (peak %ld), RSS %ld -> %ld pages%s\n", renders, stereo,
                  live0, live_blocks, peak, rss0, rss1,
                  check_rss ? "" : " (RSS not checked here)");
    /* the library holds the same blocks as after the warm-up, within
     * the few buffers that depend on the current mode */
    assert_true(live_blocks <= live0 + 8);
    assert_true(peak <= live0 + 16);
    if (check_rss && rss0 > 0 && rss1 > 0)
        assert_true(rss1 - rss0 <= 64);     /* 256 KiB of slack */
    vpDestroyContext(c->vpc);
    assert_int_equal(live_blocks, 0);
    free(c);
}

/* vpDestroyContext frees every block the library allocated, whatever
 * was built: classified volume, octree, intermediate images of every
 * stereo mode, depth-cue table. */
static void test_destroy_frees_all(void **state)
{
    ctx *c = calloc(1, sizeof(*c));
    vpResult r;
    (void)state;

    make_data();
    assert_non_null(c);
    live_blocks = 0;
    assert_int_equal(ctx_init(c, 1, 1), VP_OK);
    assert_int_equal(vpEnable(c->vpc, VP_DEPTH_CUE, 1), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(c->vpc), VP_OK);
    assert_int_equal(vpSeti(c->vpc, VP_STEREO_MODE, VP_STEREO_MIDDLE_EYE),
                     VP_OK);
    assert_int_equal(vpRenderStereo(c->vpc, c->left, c->right), VP_OK);
    r = vpCreateMinMaxOctree(c->vpc, 0, 4);
    assert_int_equal(r, VP_OK);
    r = vpRenderRawVolume(c->vpc);
    assert_int_equal(r, VP_OK);
    (void)vpGetError(c->vpc);
    assert_true(live_blocks > 0);
    vpDestroyContext(c->vpc);
    /* an octree left behind shows up here */
    assert_int_equal(live_blocks, 0);
    free(c);
}

/* ---- threads ---- */

#define THREADS 4
#define PER_THREAD 24

typedef struct {
    int id;
    vpResult result;
    unsigned char mono[PER_THREAD][MAXW * MAXW];
    unsigned char left[PER_THREAD][MAXW * MAXW];
    unsigned char right[PER_THREAD][MAXW * MAXW];
} job;

static vpResult run_job(job *j)
{
    ctx *c = calloc(1, sizeof(*c));
    vpResult r;
    int i;
    if (c == NULL)
        return VPERROR_NO_MEMORY;
    r = ctx_init(c, j->id % 4, 0);
    if (r == VP_OK)
        r = vpSeti(c->vpc, VP_STEREO_MODE,
                   j->id % 2 ? VP_STEREO_MIDDLE_EYE : VP_STEREO_LEFT_EYE);
    for (i = 0; i < PER_THREAD && r == VP_OK; i++) {
        if ((r = view_of(c->vpc, j->id * 100 + i)) != VP_OK ||
            (r = vpRenderClassifiedVolume(c->vpc)) != VP_OK ||
            (r = vpRenderStereo(c->vpc, c->left, c->right)) != VP_OK)
            break;
        memcpy(j->mono[i], c->img, sizeof(c->img));
        memcpy(j->left[i], c->left, sizeof(c->left));
        memcpy(j->right[i], c->right, sizeof(c->right));
    }
    vpDestroyContext(c->vpc);
    free(c);
    return r;
}

static void *thread_main(void *arg)
{
    job *j = arg;
    j->result = run_job(j);
    return NULL;
}

static void test_threads(void **state)
{
    job *alone = calloc(THREADS, sizeof(job));
    job *together = calloc(THREADS, sizeof(job));
    pthread_t th[THREADS];
    int t;
    (void)state;

    make_data();
    assert_non_null(alone);
    assert_non_null(together);
    /* one after the other in this thread */
    for (t = 0; t < THREADS; t++) {
        alone[t].id = t;
        assert_int_equal(run_job(&alone[t]), VP_OK);
    }
    /* all at once */
    for (t = 0; t < THREADS; t++) {
        together[t].id = t;
        assert_int_equal(pthread_create(&th[t], NULL, thread_main,
                                        &together[t]), 0);
    }
    for (t = 0; t < THREADS; t++)
        assert_int_equal(pthread_join(th[t], NULL), 0);
    for (t = 0; t < THREADS; t++) {
        assert_int_equal(together[t].result, VP_OK);
        assert_memory_equal(together[t].mono, alone[t].mono,
                            sizeof(alone[t].mono));
        assert_memory_equal(together[t].left, alone[t].left,
                            sizeof(alone[t].left));
        assert_memory_equal(together[t].right, alone[t].right,
                            sizeof(alone[t].right));
    }
    print_message("# threads: %d contexts x %d mono + %d stereo renders, "
                  "identical to single-threaded\n", THREADS, PER_THREAD,
                  PER_THREAD);
    free(alone);
    free(together);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_soak),
        cmocka_unit_test(test_destroy_frees_all),
        cmocka_unit_test(test_threads),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
