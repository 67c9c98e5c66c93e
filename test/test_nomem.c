/*
 * test_nomem.c: memory running out.  Each call below is repeated in a
 * fresh context with its first, second, third ... allocation made to fail
 * (vp_test_fail_alloc, src/vp_internal.h) until it needs no more.  Every
 * failure must return VPERROR_NO_MEMORY (and record it for vpGetError),
 * or, where the library has a way around the allocation (the warp's row
 * extents), succeed with the very images of a context that never ran
 * out; crash nothing and leak nothing (the sanitizer and valgrind runs of
 * CI check the leaks); and leave the context usable: the same call once
 * memory is back must give, byte for byte, those images.
 */
#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "vp_internal.h"
#include "testutil.h"

#define IMG 64
#define BYTES (IMG * IMG * 4)

enum { C_CLASSIFIED, C_RAW, C_RAYCAST, C_STEREO, C_CLASSIFY, C_OCTREE,
       C_BRUTE, C_SCALARS, C_NORMALS, C_TRANSPOSE, C_FILES, C_RESAMPLE };

typedef struct {
    int call;                   /* C_* */
    int channels;
    int mode, reproj;           /* C_STEREO */
    int renderer, method;       /* C_STEREO: VP_STEREO_RENDERER, method */
    int threads;
    const char *name;
} nm_case;

static tu_small data;
static FILE *cv_file;           /* C_FILES: the scene's classified volume */

/* The scene, view and options of case k in a fresh context. */
static vpContext *nm_context(const nm_case *k, const tu_rview *v,
                             unsigned char *left)
{
    vpContext *vpc = tu_small_scene(&data, k->channels);
    assert_non_null(vpc);
    assert_int_equal(tu_rview_apply(vpc, v, left, k->threads), VP_OK);
    if (k->call == C_FILES && cv_file == NULL) {
        cv_file = tmpfile();
        assert_non_null(cv_file);
        assert_int_equal(vpStoreClassifiedVolume(vpc, fileno(cv_file)),
                         VP_OK);
    }
    if (k->call == C_STEREO) {
        assert_int_equal(vpSeti(vpc, VP_STEREO_RENDERER, k->renderer),
                         VP_OK);
        if (k->renderer == VP_RENDERER_RAYCAST)
            assert_int_equal(vpSeti(vpc, VP_RAYCAST_METHOD, k->method),
                             VP_OK);
        else {
            assert_int_equal(vpSeti(vpc, VP_STEREO_MODE, k->mode), VP_OK);
            assert_int_equal(vpSeti(vpc, VP_STEREO_REPROJECTION, k->reproj),
                             VP_OK);
        }
    }
    return vpc;
}

/* The call of case k; images into left (the context's image) and right. */
static vpResult nm_call(vpContext *vpc, const nm_case *k,
                        unsigned char *left, unsigned char *right)
{
    vpResult r;
    switch (k->call) {
    case C_CLASSIFIED:
        return vpRenderClassifiedVolume(vpc);
    case C_RAW:
        return vpRenderRawVolume(vpc);
    case C_RAYCAST:
        return vpRenderRayCast(vpc);
    case C_STEREO:
        return vpRenderStereo(vpc, left, right);
    case C_CLASSIFY:
        /* classify again (the scene did once), then render from it */
        if ((r = vpClassifyVolume(vpc)) != VP_OK)
            return r;
        return vpRenderClassifiedVolume(vpc);
    case C_OCTREE:
        if ((r = vpMinMaxOctreeThreshold(vpc, 0, 4)) != VP_OK ||
            (r = vpCreateMinMaxOctree(vpc, 0, 4)) != VP_OK)
            return r;
        return vpRenderRawVolume(vpc);
    case C_BRUTE:
        return vpBruteForceRender(vpc);
    case C_SCALARS:
        /* classify straight from the scalars */
        if ((r = vpClassifyScalars(vpc, data.scalars, TU_SMALL_N, 1, 2,
                                   0)) != VP_OK)
            return r;
        return vpRenderClassifiedVolume(vpc);
    case C_NORMALS:
        if ((r = vpVolumeNormals(vpc, data.scalars, TU_SMALL_N, 1, 2,
                                 0)) != VP_OK ||
            (r = vpClassifyVolume(vpc)) != VP_OK)
            return r;
        return vpRenderClassifiedVolume(vpc);
    case C_TRANSPOSE:
        /* the raw voxels transposed and back, then classified again */
        if ((r = vpTranspose(vpc, VP_X_AXIS)) != VP_OK ||
            (r = vpTranspose(vpc, VP_Z_AXIS)) != VP_OK ||
            (r = vpClassifyVolume(vpc)) != VP_OK)
            return r;
        return vpRenderClassifiedVolume(vpc);
    case C_FILES:
        /* the classified volume again from the file nm_context stored (a
         * context file is left out: the tables its load allocates belong
         * to the application, as in VolPack) */
        if ((r = vpDestroyClassifiedVolume(vpc)) != VP_OK)
            return r;
        assert_true(lseek(fileno(cv_file), 0, SEEK_SET) == 0);
        if ((r = vpLoadClassifiedVolume(vpc, fileno(cv_file))) != VP_OK)
            return r;
        return vpRenderClassifiedVolume(vpc);
    default: /* C_RESAMPLE: the scalars, resampled into right */
        return vpResample3D(data.scalars, TU_SMALL_X, TU_SMALL_Y, TU_SMALL_Z,
                            right, 17, 13, 11, VP_UCHAR, VP_GAUSSIAN_FILTER);
    }
}

static void nm_run(const nm_case *k, const tu_rview *v)
{
    static unsigned char rl[BYTES], rr[BYTES], l[BYTES], r[BYTES];
    const size_t n = (size_t)v->w * v->h * v->bpp;
    vpContext *vpc = nm_context(k, v, rl);
    int fail_at, failures = 0, absorbed = 0;
    memset(rl, 0xA5, n);
    memset(rr, 0x5A, n);
    assert_int_equal(nm_call(vpc, k, rl, rr), VP_OK);
    vpDestroyContext(vpc);
    for (fail_at = 1;; fail_at++) {
        vpResult rc;
        int fired, code;
        vpc = nm_context(k, v, l);
        memset(l, 0xA5, n);
        memset(r, 0x5A, n);
        vp_test_fail_alloc = fail_at;
        rc = nm_call(vpc, k, l, r);
        fired = vp_test_fail_alloc == 0;
        vp_test_fail_alloc = 0;
        if (!fired) {
            /* every allocation of the call succeeded */
            assert_int_equal(rc, VP_OK);
            vpDestroyContext(vpc);
            break;
        }
        failures++;
        if (rc == VP_OK) {
            /* a way around the allocation: the same images */
            if (memcmp(l, rl, n) != 0 || memcmp(r, rr, n) != 0)
                fail_msg("%s: allocation %d failed, the call succeeded with "
                         "other images (%zu and %zu bytes)", k->name,
                         fail_at, tu_count_diff(l, rl, n),
                         tu_count_diff(r, rr, n));
            absorbed++;
            vpDestroyContext(vpc);
            continue;
        }
        if (rc != VPERROR_NO_MEMORY)
            fail_msg("%s: allocation %d failed, the call returned %s",
                     k->name, fail_at, tu_error_name(rc));
        /* (vpResample3D has no context to record it in) */
        code = k->call == C_RESAMPLE ? VPERROR_NO_MEMORY : vpGetError(vpc);
        if (code != VPERROR_NO_MEMORY)
            fail_msg("%s: allocation %d failed, vpGetError gave %s",
                     k->name, fail_at, tu_error_name(code));
        memset(l, 0xA5, n);
        memset(r, 0x5A, n);
        rc = nm_call(vpc, k, l, r);
        if (rc != VP_OK)
            fail_msg("%s: after allocation %d failed, the call again "
                     "returned %s", k->name, fail_at, tu_error_name(rc));
        if (memcmp(l, rl, n) != 0 || memcmp(r, rr, n) != 0)
            fail_msg("%s: after allocation %d failed, the images differ "
                     "from a context that never ran out (%zu and %zu "
                     "bytes)", k->name, fail_at, tu_count_diff(l, rl, n),
                     tu_count_diff(r, rr, n));
        vpDestroyContext(vpc);
    }
    print_message("# %s: %d allocations made to fail in turn, %d of them "
                  "worked around\n", k->name, failures, absorbed);
    /* every case allocates: intermediate images at least */
    assert_true(failures > 0);
}

/* A view whose eyes share a principal axis (re-projection runs), from
 * the random views of testutil. */
static void nm_view(int channels, tu_rview *v)
{
    unsigned seed = 2024;
    int i;
    for (i = 0;; i++) {
        tu_random_view(&seed, i, channels, IMG, v);
        v->angle = 2.0;
        v->cutoff = 0.95;
        /* near an axis: 2 degrees apart the eyes keep it */
        if (v->rot[0] < 20.0 && v->rot[1] < 20.0)
            break;
    }
}

static void run_cases(const nm_case *cases, int count)
{
    int i;
    for (i = 0; i < count; i++) {
        tu_rview v;
        nm_view(cases[i].channels, &v);
        nm_run(&cases[i], &v);
    }
}

static void test_renders_nomem(void **state)
{
    static const nm_case cases[] = {
        { C_CLASSIFIED, 1, 0, 0, 0, 0, 1, "vpRenderClassifiedVolume" },
        { C_CLASSIFIED, 3, 0, 0, 0, 0, 2,
          "vpRenderClassifiedVolume, RGB, 2 threads" },
        { C_RAW, 1, 0, 0, 0, 0, 1, "vpRenderRawVolume" },
        { C_RAYCAST, 1, 0, 0, 0, 0, 1, "vpRenderRayCast" },
        { C_CLASSIFY, 1, 0, 0, 0, 0, 1, "vpClassifyVolume" },
        { C_OCTREE, 1, 0, 0, 0, 0, 1, "vpCreateMinMaxOctree" },
        { C_BRUTE, 1, 0, 0, 0, 0, 1, "vpBruteForceRender" },
        { C_SCALARS, 1, 0, 0, 0, 0, 1, "vpClassifyScalars" },
        { C_NORMALS, 3, 0, 0, 0, 0, 1, "vpVolumeNormals, RGB" },
        { C_TRANSPOSE, 1, 0, 0, 0, 0, 1, "vpTranspose" },
        { C_FILES, 1, 0, 0, 0, 0, 1, "vpLoadClassifiedVolume" },
        { C_RESAMPLE, 1, 0, 0, 0, 0, 1, "vpResample3D" },
    };
    (void)state;
    run_cases(cases, (int)(sizeof(cases) / sizeof(cases[0])));
    if (cv_file != NULL)
        fclose(cv_file);
    cv_file = NULL;
}

static void test_stereo_nomem(void **state)
{
    static const nm_case cases[] = {
        { C_STEREO, 1, VP_STEREO_SEPARATE, VP_REPROJECT_NEAREST,
          VP_RENDERER_SHEAR_WARP, 0, 1, "vpRenderStereo SEPARATE" },
        { C_STEREO, 1, VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST,
          VP_RENDERER_SHEAR_WARP, 0, 1, "vpRenderStereo LEFT+NEAREST" },
        { C_STEREO, 1, VP_STEREO_LEFT_EYE, VP_REPROJECT_LINEAR,
          VP_RENDERER_SHEAR_WARP, 0, 1, "vpRenderStereo LEFT+LINEAR" },
        { C_STEREO, 1, VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL,
          VP_RENDERER_SHEAR_WARP, 0, 1, "vpRenderStereo LEFT+SUBPIXEL" },
        { C_STEREO, 1, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST,
          VP_RENDERER_SHEAR_WARP, 0, 1, "vpRenderStereo MIDDLE+NEAREST" },
        { C_STEREO, 3, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_SUBPIXEL,
          VP_RENDERER_SHEAR_WARP, 0, 2,
          "vpRenderStereo MIDDLE+SUBPIXEL, RGB, 2 threads" },
        { C_STEREO, 1, VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST,
          VP_RENDERER_SHEAR_WARP, 0, 3,
          "vpRenderStereo LEFT+NEAREST, 3 threads" },
        { C_STEREO, 1, 0, 0, VP_RENDERER_RAYCAST, VP_RAYCAST_POINT, 1,
          "vpRenderStereo ray cast, point" },
        { C_STEREO, 1, 0, 0, VP_RENDERER_RAYCAST, VP_RAYCAST_SEGMENT, 2,
          "vpRenderStereo ray cast, segment, 2 threads" },
        { C_STEREO, 1, 0, 0, VP_RENDERER_RAYCAST, VP_RAYCAST_LINEAR, 1,
          "vpRenderStereo ray cast, linear" },
    };
    (void)state;
    run_cases(cases, (int)(sizeof(cases) / sizeof(cases[0])));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_renders_nomem),
        cmocka_unit_test(test_stereo_nomem),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
