/*
 * test_context.c: contexts, defaults, options, errors, callbacks, timers.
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

static void test_defaults(void **state)
{
    vpContext *vpc = vpCreateContext();
    double d;
    int i;
    vpMatrix4 m;
    (void)state;
    assert_non_null(vpc);
    assert_int_equal(vpGetd(vpc, VP_MAX_RAY_OPACITY, &d), VP_OK);
    assert_true(d == 1.0);
    assert_int_equal(vpGetd(vpc, VP_MIN_VOXEL_OPACITY, &d), VP_OK);
    assert_true(d == 0.0);
    assert_int_equal(vpGetd(vpc, VP_DEPTH_CUE_FRONT, &d), VP_OK);
    assert_true(d == 1.0);
    assert_int_equal(vpGetd(vpc, VP_DEPTH_CUE_DENSITY, &d), VP_OK);
    assert_true(d == 1.0);
    assert_int_equal(vpGetd(vpc, VP_DEPTH_CUE_QUANTIZATION, &d), VP_OK);
    assert_true(fabs(d - 1.0 / 255.0) < 1e-15);
    assert_int_equal(vpGeti(vpc, VP_CONCAT_MODE, &i), VP_OK);
    assert_int_equal(i, VP_CONCAT_RIGHT);
    assert_int_equal(vpGeti(vpc, VP_LIGHT0, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpGeti(vpc, VP_LIGHT1, &i), VP_OK);
    assert_int_equal(i, 0);
    assert_int_equal(vpGeti(vpc, VP_CLAMP_SHADE_TABLE, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpGeti(vpc, VP_COLOR_CHANNELS, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpGeti(vpc, VP_MATERIAL_COUNT, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpGeti(vpc, VP_DEPTH_CUE, &i), VP_OK);
    assert_int_equal(i, 0);
    assert_int_equal(vpGeti(vpc, VP_SHADOW, &i), VP_OK);
    assert_int_equal(i, 0);
    assert_int_equal(vpGeti(vpc, VP_VIEW_X_AXIS, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpGetMatrix(vpc, VP_PROJECT, m), VP_OK);
    assert_true(m[0][0] == 2 && m[1][1] == 2 && m[2][2] == 2 && m[3][3] == 1);
    assert_true(m[0][3] == 0 && m[1][3] == 0 && m[2][3] == 0);
    assert_int_equal(vpGetMatrix(vpc, VP_MODEL, m), VP_OK);
    assert_true(m[0][0] == 1 && m[0][1] == 0 && m[3][3] == 1);
    {
        double r, g, b;
        assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT,
                                       VP_EXTERIOR, &r, &g, &b), VP_OK);
        assert_true(fabs(r - 0.1) < 1e-12 && fabs(b - 0.1) < 1e-12);
        assert_int_equal(vpGetLight(vpc, VP_LIGHT0, VP_DIRECTION, &r, &g, &b),
                         VP_OK);
        assert_true(fabs(r - 0.57735) < 1e-5 && fabs(g - 0.57735) < 1e-5);
    }
    /* the stereo defaults */
    assert_int_equal(vpGetd(vpc, VP_STEREO_ANGLE, &d), VP_OK);
    assert_true(d == 4.0);
    assert_int_equal(vpGeti(vpc, VP_STEREO_MODE, &i), VP_OK);
    assert_int_equal(i, VP_STEREO_LEFT_EYE);
    assert_int_equal(vpGeti(vpc, VP_STEREO_REPROJECTION, &i), VP_OK);
    assert_int_equal(i, VP_REPROJECT_NEAREST);
    /* one thread by default; the limits are enforced and leave it alone */
    assert_int_equal(vpGeti(vpc, VP_NUM_THREADS, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, VP_MAX_THREADS + 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, -3), VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(vpc, VP_NUM_THREADS, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, VP_MAX_THREADS), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_NUM_THREADS, &i), VP_OK);
    assert_int_equal(i, VP_MAX_THREADS);
    vpDestroyContext(vpc);
    vpDestroyContext(NULL);     /* harmless */
}

static void test_errors(void **state)
{
    vpContext *vpc = vpCreateContext();
    int code;
    (void)state;
    assert_int_equal(vpGetError(vpc), VP_OK);
    /* the first error sticks until read, then is cleared */
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 2.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, 999, 0), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VP_OK);
    /* vpEnable's unknown option is BAD_VALUE, as in VolPack 1.0 */
    assert_int_equal(vpEnable(vpc, 999, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    /* VP_VIEW_X_AXIS is a vpEnable option, not a vpSeti one */
    assert_int_equal(vpSeti(vpc, VP_VIEW_X_AXIS, 0), VPERROR_BAD_OPTION);
    vpGetError(vpc);
    assert_string_equal(vpGetErrorString(VP_OK), "no error");
    assert_string_equal(vpGetErrorString(VPERROR_LIMIT_EXCEEDED),
                        "limit exceeded");
    assert_string_equal(vpGetErrorString(VPERROR_SINGULAR),
                        "singular matrix or vector");
    assert_string_equal(vpGetErrorString(VPERROR_BAD_VALUE),
                        "argument out of range");
    assert_string_equal(vpGetErrorString(VPERROR_BAD_SHADOW),
                        "cannot compute shadow buffer");
    assert_string_equal(vpGetErrorString(VPERROR_NO_MEMORY), "out of memory");
    for (code = VPERROR_FIRST; code <= VPERROR_NOT_IMPLEMENTED; code++)
        assert_non_null(vpGetErrorString(code));
    assert_null(vpGetErrorString(999));
    assert_null(vpGetErrorString(VPERROR_NOT_IMPLEMENTED + 1));
    /* NULL contexts are refused, never dereferenced */
    assert_int_equal(vpSeti(NULL, VP_CONCAT_MODE, VP_CONCAT_LEFT),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(NULL, VP_XLEN, &code), VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(vpc, VP_XLEN, NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(NULL), VPERROR_BAD_VALUE);
    vpGetError(vpc);
    vpDestroyContext(vpc);
}

static void test_option_ranges(void **state)
{
    vpContext *vpc = vpCreateContext();
    double d;
    int i;
    (void)state;
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, NAN), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, -0.1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.0), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, -1.0), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, -0.5),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, INFINITY),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetd(vpc, VP_MIN_VOXEL_OPACITY, &d), VP_OK);
    assert_true(d == -1.0);
    assert_int_equal(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 0.0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 1.0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetd(vpc, VP_DEPTH_CUE_QUANTIZATION, 0.01), VP_OK);
    assert_int_equal(vpSetd(vpc, 4242, 0.5), VPERROR_BAD_OPTION);
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, 17), VPERROR_BAD_OPTION);
    assert_int_equal(vpSeti(vpc, VP_INT_WIDTH_HINT, -1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSeti(vpc, VP_SHADOW_LIGHT, VP_LIGHT5 + 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpSeti(vpc, VP_AXIS_OVERRIDE, 3), VPERROR_BAD_OPTION);
    assert_int_equal(vpSeti(vpc, VP_AXIS_OVERRIDE, VP_Y_AXIS), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_SHADOW_BIAS, -2), VPERROR_BAD_VALUE);
    assert_int_equal(vpGeti(vpc, 4242, &i), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetd(vpc, VP_SHADOW_BIAS, &d), VPERROR_BAD_OPTION);
    assert_int_equal(vpEnable(vpc, VP_LIGHT3, 1), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_LIGHT3, &i), VP_OK);
    assert_int_equal(i, 1);
    assert_int_equal(vpEnable(vpc, VP_VIEW_Y_AXIS, 0), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_VIEW_Y_AXIS, &i), VP_OK);
    assert_int_equal(i, 0);
    vpGetError(vpc);
    vpDestroyContext(vpc);
}

/* Allocation logging sees every allocation freed again. */
static int live_allocs;
static void log_alloc(void *p, int size, char *use, int line, char *file,
                      void *client)
{
    (void)p; (void)size; (void)use; (void)line; (void)file;
    assert_ptr_equal(client, &live_allocs);
    live_allocs++;
}
static void log_free(void *p, void *client)
{
    (void)p;
    assert_ptr_equal(client, &live_allocs);
    live_allocs--;
}

static void test_callbacks(void **state)
{
    vpContext *vpc = vpCreateContext();
    void *p;
    (void)state;
    assert_int_equal(vpSetClientData(vpc, &live_allocs), VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_LOG_ALLOC_FUNC, (void *)log_alloc),
                     VP_OK);
    assert_int_equal(vpSetCallback(vpc, VP_LOG_FREE_FUNC, (void *)log_free),
                     VP_OK);
    assert_int_equal(vpGetp(vpc, VP_LOG_ALLOC_FUNC, &p), VP_OK);
    assert_ptr_equal(p, (void *)log_alloc);
    assert_int_equal(vpGetp(vpc, VP_CLIENT_DATA, &p), VP_OK);
    assert_ptr_equal(p, &live_allocs);
    p = vp_alloc(vpc, 100, "test");
    assert_non_null(p);
    assert_int_equal(live_allocs, 1);
    p = vp_realloc(vpc, p, 1000, "test");
    assert_int_equal(live_allocs, 1);
    vp_free(vpc, p);
    assert_int_equal(live_allocs, 0);
    /* NULL read/write restore libc's; unknown options are refused */
    assert_int_equal(vpSetCallback(vpc, VP_READ_FUNC, NULL), VP_OK);
    assert_int_equal(vpGetp(vpc, VP_READ_FUNC, &p), VP_OK);
    assert_non_null(p);
    assert_int_equal(vpSetCallback(vpc, VP_SHADE_FUNC, NULL),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpSetCallback(vpc, VP_CLIENT_FUNC, NULL),
                     VPERROR_BAD_OPTION);
    vpGetError(vpc);
    vpDestroyContext(vpc);
}

static void test_timers_debug(void **state)
{
    vpContext *vpc = vpCreateContext();
    int t, i;
    (void)state;
    for (t = 0; t < VPTIMER_COUNT; t++) {
        assert_int_equal(vpGetTimer(vpc, t, &i), VP_OK);
        assert_int_equal(i, 0);
    }
    assert_int_equal(vpGetTimer(vpc, VPTIMER_COUNT, &i), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetDebug(vpc, VPDEBUG_COUNT, 1), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetDebug(vpc, VPDEBUG_VIEW, 1), VP_OK);
    assert_int_equal(vpTracePixel(vpc, 3, 4), VP_OK);
    vpGetError(vpc);
    vpDestroyContext(vpc);
}

/* Two contexts are independent. */
static void test_independent(void **state)
{
    vpContext *a = vpCreateContext(), *b = vpCreateContext();
    double d;
    (void)state;
    assert_int_equal(vpSetd(a, VP_MAX_RAY_OPACITY, 0.5), VP_OK);
    assert_int_equal(vpGetd(b, VP_MAX_RAY_OPACITY, &d), VP_OK);
    assert_true(d == 1.0);
    assert_int_equal(vpSeti(a, 999, 0), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(b), VP_OK);
    assert_int_equal(vpGetError(a), VPERROR_BAD_OPTION);
    vpDestroyContext(a);
    vpDestroyContext(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_option_ranges),
        cmocka_unit_test(test_callbacks),
        cmocka_unit_test(test_timers_debug),
        cmocka_unit_test(test_independent),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
