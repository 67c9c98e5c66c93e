/*
 * test_matrix.c: the matrix stack calls, the projection windows and the
 * linear-algebra helpers (src/matrix.c).
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "volpack.h"
#include "vp_internal.h"

#define EPS 1e-12
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static int near(double a, double b, double eps)
{
    return fabs(a - b) <= eps;
}

static void assert_matrix_near(vpMatrix4 a, vpMatrix4 b, double eps)
{
    int i, j;

    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            if (!near(a[i][j], b[i][j], eps))
                print_error("[%d][%d]: %.17g vs %.17g\n", i, j, a[i][j],
                            b[i][j]);
            assert_true(near(a[i][j], b[i][j], eps));
        }
}

static void assert_identity(vpMatrix4 m, double eps)
{
    vpMatrix4 id;

    vpIdentity4(id);
    assert_matrix_near(m, id, eps);
}

/* A deterministic generator (no global state in the tests either). */
static double rnd(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xFFFFFF) / (double)0x1000000 * 2.0 - 1.0;
}

static void random_matrix(vpMatrix4 m, unsigned *state)
{
    int i, j;

    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            m[i][j] = rnd(state);
}

static int setup_ctx(void **state)
{
    vpContext *vpc = vpCreateContext();

    if (vpc == NULL)
        return -1;
    *state = vpc;
    return 0;
}

static int teardown_ctx(void **state)
{
    vpDestroyContext(*state);
    return 0;
}

/* ---------------------------------------------------------------------
 * Defaults and the current matrix.
 * ------------------------------------------------------------------- */

static void test_defaults(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 m, want;
    int cur = -1;

    assert_int_equal(vpGetMatrix(vpc, VP_MODEL, m), VP_OK);
    assert_identity(m, 0.0);
    assert_int_equal(vpGetMatrix(vpc, VP_VIEW, m), VP_OK);
    assert_identity(m, 0.0);
    /* vpWindow(PARALLEL, -.5,.5, -.5,.5, -.5,.5) on an identity PROJECT */
    assert_int_equal(vpGetMatrix(vpc, VP_PROJECT, m), VP_OK);
    vpIdentity4(want);
    want[0][0] = want[1][1] = want[2][2] = 2.0;
    assert_matrix_near(m, want, 0.0);
    assert_int_equal(vpGeti(vpc, VP_CURRENT_MATRIX, &cur), VP_OK);
    assert_int_equal(cur, VP_MODEL);
}

static void test_current_matrix(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 m;

    assert_int_equal(vpCurrentMatrix(vpc, VP_VIEW), VP_OK);
    assert_int_equal(vpTranslate(vpc, 1.0, 2.0, 3.0), VP_OK);
    vpGetMatrix(vpc, VP_VIEW, m);
    assert_true(near(m[0][3], 1.0, 0) && near(m[1][3], 2.0, 0) &&
                near(m[2][3], 3.0, 0));
    /* MODEL untouched */
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_identity(m, 0.0);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    vpGetMatrix(vpc, VP_VIEW, m);
    assert_identity(m, 0.0);

    assert_int_equal(vpGetError(vpc), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, 3), VPERROR_BAD_OPTION);
    assert_int_equal(vpCurrentMatrix(vpc, VP_SCREEN), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VP_OK);
}

static void test_set_get_matrix(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 a, b;
    unsigned seed = 7;

    random_matrix(a, &seed);
    vpCurrentMatrix(vpc, VP_PROJECT);
    assert_int_equal(vpSetMatrix(vpc, a), VP_OK);
    assert_int_equal(vpGetMatrix(vpc, VP_PROJECT, b), VP_OK);
    assert_matrix_near(a, b, 0.0);
    assert_int_equal(vpGetMatrix(vpc, 5, b), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
}

/* ---------------------------------------------------------------------
 * Rotation signs (facts 1.6) and concatenation order.
 * ------------------------------------------------------------------- */

static void test_rotation_signs(void **state)
{
    vpContext *vpc = *state;
    const double c = cos(30.0 * M_PI / 180.0), s = sin(30.0 * M_PI / 180.0);
    vpMatrix4 m;

    /* the measured Rx(90): row 1 = (0,0,1), row 2 = (0,-1,0) */
    vpRotate(vpc, VP_X_AXIS, 90.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_true(near(m[1][1], 0, EPS) && near(m[1][2], 1, EPS));
    assert_true(near(m[2][1], -1, EPS) && near(m[2][2], 0, EPS));
    assert_true(near(m[0][0], 1, 0) && near(m[3][3], 1, 0));

    vpIdentityMatrix(vpc);
    vpRotate(vpc, VP_X_AXIS, 30.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_true(near(m[1][1], c, EPS) && near(m[1][2], s, EPS) &&
                near(m[2][1], -s, EPS) && near(m[2][2], c, EPS));

    vpIdentityMatrix(vpc);
    vpRotate(vpc, VP_Y_AXIS, 30.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_true(near(m[0][0], c, EPS) && near(m[0][2], -s, EPS) &&
                near(m[2][0], s, EPS) && near(m[2][2], c, EPS));
    assert_true(near(m[1][1], 1, 0));

    vpIdentityMatrix(vpc);
    vpRotate(vpc, VP_Z_AXIS, 30.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_true(near(m[0][0], c, EPS) && near(m[0][1], s, EPS) &&
                near(m[1][0], -s, EPS) && near(m[1][1], c, EPS));
    assert_true(near(m[2][2], 1, 0));

    assert_int_equal(vpRotate(vpc, 3, 10.0), VPERROR_BAD_OPTION);
    assert_int_equal(vpRotate(vpc, VP_NO_AXIS, 10.0), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
}

static void test_rotation_matrix_helper(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 r, m;
    int axis;

    for (axis = VP_X_AXIS; axis <= VP_Z_AXIS; axis++) {
        vpIdentityMatrix(vpc);
        vpRotate(vpc, axis, -37.5);
        vpGetMatrix(vpc, VP_MODEL, m);
        vp_rotation_matrix(r, axis, -37.5);
        assert_matrix_near(r, m, 0.0);
    }
}

/* Applies m to p (w = 1). */
static void apply(vpMatrix4 m, double x, double y, double z, vpVector4 out)
{
    vpVector4 p;

    p[0] = x; p[1] = y; p[2] = z; p[3] = 1.0;
    vpMatrixVectorMult4(out, m, p);
}

static void test_concat_right_and_left(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 m;
    vpVector4 q;
    int mode;

    /* right (default): M = T * S, so S acts first: (1,1,1) -> (12,3,4) */
    vpTranslate(vpc, 10.0, 0.0, 0.0);
    vpScale(vpc, 2.0, 3.0, 4.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    apply(m, 1, 1, 1, q);
    assert_true(near(q[0], 12, EPS) && near(q[1], 3, EPS) &&
                near(q[2], 4, EPS) && near(q[3], 1, EPS));

    /* left: M = S * T, so T acts first: (1,1,1) -> (22,3,4) */
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpGeti(vpc, VP_CONCAT_MODE, &mode), VP_OK);
    assert_int_equal(mode, VP_CONCAT_LEFT);
    vpIdentityMatrix(vpc);
    vpTranslate(vpc, 10.0, 0.0, 0.0);
    vpScale(vpc, 2.0, 3.0, 4.0);
    vpGetMatrix(vpc, VP_MODEL, m);
    apply(m, 1, 1, 1, q);
    assert_true(near(q[0], 22, EPS) && near(q[1], 3, EPS) &&
                near(q[2], 4, EPS));
}

static void test_mult_matrix(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 a, b, ab, ba, m;
    unsigned seed = 99;

    random_matrix(a, &seed);
    random_matrix(b, &seed);
    vpMatrixMult4(ab, a, b);
    vpMatrixMult4(ba, b, a);

    vpSetMatrix(vpc, a);
    vpMultMatrix(vpc, b);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_matrix_near(m, ab, 1e-15);

    vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT);
    vpSetMatrix(vpc, a);
    vpMultMatrix(vpc, b);
    vpGetMatrix(vpc, VP_MODEL, m);
    assert_matrix_near(m, ba, 1e-15);
}

/* ---------------------------------------------------------------------
 * vpWindow.
 * ------------------------------------------------------------------- */

static void test_window_matrix(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 m, model;
    vpVector4 q;

    vpCurrentMatrix(vpc, VP_PROJECT);
    vpIdentityMatrix(vpc);
    /* whatever the current matrix, the window goes into PROJECT */
    vpCurrentMatrix(vpc, VP_MODEL);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1.0, 3.0, 2.0, 4.0, -2.0,
                              6.0), VP_OK);
    vpGetMatrix(vpc, VP_MODEL, model);
    assert_identity(model, 0.0);
    vpGetMatrix(vpc, VP_PROJECT, m);
    assert_true(near(m[0][0], 2.0 / 4.0, EPS));
    assert_true(near(m[1][1], 2.0 / 2.0, EPS));
    assert_true(near(m[2][2], 2.0 / 8.0, EPS));
    assert_true(near(m[0][3], 2.0 / -4.0, EPS));
    assert_true(near(m[1][3], 6.0 / -2.0, EPS));
    assert_true(near(m[2][3], 4.0 / -8.0, EPS));
    /* the corners map to the clip cube, near to z = -1 */
    apply(m, -1.0, 2.0, -2.0, q);
    assert_true(near(q[0], -1, EPS) && near(q[1], -1, EPS) &&
                near(q[2], -1, EPS));
    apply(m, 3.0, 4.0, 6.0, q);
    assert_true(near(q[0], 1, EPS) && near(q[1], 1, EPS) &&
                near(q[2], 1, EPS));
}

static void test_window_concatenates(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 m;

    /* the default PROJECT is already the +-0.5 window: once more gives 4 */
    vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5);
    vpGetMatrix(vpc, VP_PROJECT, m);
    assert_true(near(m[0][0], 4.0, EPS) && near(m[1][1], 4.0, EPS) &&
                near(m[2][2], 4.0, EPS) && near(m[3][3], 1.0, EPS));
}

static void test_window_errors(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 before, after;

    vpGetMatrix(vpc, VP_PROJECT, before);
    assert_int_equal(vpWindow(vpc, VP_PERSPECTIVE, -1, 1, -1, 1, -1, 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpWindow(vpc, 0, -1, 1, -1, 1, -1, 1),
                     VPERROR_BAD_OPTION);
    vpGetError(vpc);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, 1, 1, -1, 1, -1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1, 1, 2, 1, -1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1, 1, -1, 1, 1, -1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1, NAN, -1, 1, -1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpWindow(vpc, VP_PARALLEL, -1, 1, -1, 1, -INFINITY, 1),
                     VPERROR_BAD_VALUE);
    vpGetError(vpc);
    vpGetMatrix(vpc, VP_PROJECT, after);
    assert_matrix_near(before, after, 0.0);
}

/* ---------------------------------------------------------------------
 * vpWindowPHIGS.
 * ------------------------------------------------------------------- */

static void test_phigs_axis_aligned(void **state)
{
    vpContext *vpc = *state;
    vpVector3 vrp = { 0, 0, 0 }, vpn = { 0, 0, 1 }, vup = { 0, 1, 0 };
    vpVector3 prp = { 0, 0, 1 };
    vpMatrix4 m;
    vpVector4 q;

    vpCurrentMatrix(vpc, VP_PROJECT);
    vpIdentityMatrix(vpc);
    vpCurrentMatrix(vpc, VP_MODEL);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -0.5, 0.5, -0.5,
                                   0.5, 0.5, -0.5, VP_PARALLEL), VP_OK);
    vpGetMatrix(vpc, VP_PROJECT, m);
    /* u,v -> x,y; the front plane (n = 0.5, toward the viewer) -> -1 */
    apply(m, 0.5, -0.5, 0.5, q);
    assert_true(near(q[0], 1, EPS) && near(q[1], -1, EPS) &&
                near(q[2], -1, EPS));
    apply(m, 0.0, 0.0, -0.5, q);
    assert_true(near(q[0], 0, EPS) && near(q[1], 0, EPS) &&
                near(q[2], 1, EPS));
}

static void test_phigs_orientation_and_shear(void **state)
{
    vpContext *vpc = *state;
    vpVector3 vrp = { 1, 2, 3 }, vpn = { 2, 0, 0 }, vup = { 0, 5, 0 };
    vpVector3 prp = { 1, 0, 2 };
    vpMatrix4 m;
    vpVector4 q, dop, r;

    vpCurrentMatrix(vpc, VP_PROJECT);
    vpIdentityMatrix(vpc);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1,
                                   1, -1, VP_PARALLEL), VP_OK);
    vpGetMatrix(vpc, VP_PROJECT, m);
    /* vrp is the centre of the view plane */
    apply(m, 1, 2, 3, q);
    assert_true(near(q[0], 0, EPS) && near(q[1], 0, EPS) &&
                near(q[2], 0, EPS));
    /* vup (world +y) is screen up */
    apply(m, 1, 3, 3, q);
    assert_true(near(q[0], 0, EPS) && q[1] > 0.5);
    /* vpn points toward the viewer: a point along +vpn is in front */
    apply(m, 1.5, 2, 3, q);
    assert_true(q[2] < 0.0);
    /* the projection direction, from prp to the window centre, expressed
     * in world space (u = (0,0,-1), v = (0,1,0), n = (1,0,0)): it must
     * project to a single screen point, i.e. have no x or y component */
    dop[0] = -prp[2];                /* n component -2 -> world x */
    dop[1] = -prp[1];                /* v component  0 -> world y */
    dop[2] = prp[0];                 /* u component -1 -> world z (u=-z) */
    dop[3] = 0.0;
    vpMatrixVectorMult4(r, m, dop);
    assert_true(near(r[0], 0, EPS) && near(r[1], 0, EPS));
    assert_true(fabs(r[2]) > 0.1);
}

static void test_phigs_errors(void **state)
{
    vpContext *vpc = *state;
    vpVector3 vrp = { 0, 0, 0 }, vpn = { 0, 0, 1 }, vup = { 0, 1, 0 };
    vpVector3 prp = { 0, 0, 1 }, zero = { 0, 0, 0 }, par = { 0, 0, 3 };
    vpVector3 flat = { 0, 0, 0 }, nanv = { 0, NAN, 0 };
    vpMatrix4 before, after;

    vpGetMatrix(vpc, VP_PROJECT, before);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, 1, -1, -1, 1, 1,
                                   -1, VP_PARALLEL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, 1, 1, 1,
                                   -1, VP_PARALLEL), VPERROR_BAD_VALUE);
    /* front must be in front of back */
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1,
                                   -1, 1, VP_PARALLEL), VPERROR_BAD_VALUE);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1,
                                   1, 1, VP_PARALLEL), VPERROR_BAD_VALUE);
    vpGetError(vpc);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1, 1,
                                   -1, VP_PERSPECTIVE), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, zero, vup, prp, -1, 1, -1, 1,
                                   1, -1, VP_PARALLEL), VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, par, prp, -1, 1, -1, 1, 1,
                                   -1, VP_PARALLEL), VPERROR_SINGULAR);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, flat, -1, 1, -1, 1,
                                   1, -1, VP_PARALLEL), VPERROR_SINGULAR);
    vpGetError(vpc);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, nanv, vup, prp, -1, 1, -1, 1,
                                   1, -1, VP_PARALLEL), VPERROR_BAD_VALUE);
    assert_int_equal(vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1,
                                   INFINITY, -1, VP_PARALLEL),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpWindowPHIGS(vpc, NULL, vpn, vup, prp, -1, 1, -1, 1,
                                   1, -1, VP_PARALLEL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    vpGetMatrix(vpc, VP_PROJECT, after);
    assert_matrix_near(before, after, 0.0);
}

/* Every matrix change must drop the factored view. */
static void test_changes_invalidate_view(void **state)
{
    vpContext *vpc = *state;
    vpVector3 vrp = { 0, 0, 0 }, vpn = { 0, 0, 1 }, vup = { 0, 1, 0 };
    vpVector3 prp = { 0, 0, 1 };
    vpMatrix4 m;
    int step;

    vpIdentity4(m);
    for (step = 0; step < 8; step++) {
        vpResult r = VP_OK;
        vpc->view_valid = 1;
        switch (step) {
        case 0: r = vpIdentityMatrix(vpc); break;
        case 1: r = vpSetMatrix(vpc, m); break;
        case 2: r = vpMultMatrix(vpc, m); break;
        case 3: r = vpTranslate(vpc, 0, 0, 0); break;
        case 4: r = vpRotate(vpc, VP_Z_AXIS, 0); break;
        case 5: r = vpScale(vpc, 1, 1, 1); break;
        case 6: r = vpWindow(vpc, VP_PARALLEL, -1, 1, -1, 1, -1, 1); break;
        case 7: r = vpWindowPHIGS(vpc, vrp, vpn, vup, prp, -1, 1, -1, 1, 1,
                                  -1, VP_PARALLEL); break;
        }
        assert_int_equal(r, VP_OK);
        assert_int_equal(vpc->view_valid, 0);
    }
    /* reading does not */
    vpc->view_valid = 1;
    vpGetMatrix(vpc, VP_MODEL, m);
    vpCurrentMatrix(vpc, VP_VIEW);
    assert_int_equal(vpc->view_valid, 1);
    assert_int_equal(vpGetMatrix(vpc, VP_MODEL, NULL), VPERROR_BAD_VALUE);
}

/* ---------------------------------------------------------------------
 * NaN rejection and NULL contexts.
 * ------------------------------------------------------------------- */

static void test_nan_rejected(void **state)
{
    vpContext *vpc = *state;
    vpMatrix4 before, after, bad;

    vpTranslate(vpc, 1, 2, 3);
    vpGetMatrix(vpc, VP_MODEL, before);
    assert_int_equal(vpTranslate(vpc, NAN, 0, 0), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpScale(vpc, 1, INFINITY, 1), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, NAN), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    vpIdentity4(bad);
    bad[2][1] = NAN;
    assert_int_equal(vpSetMatrix(vpc, bad), VPERROR_BAD_VALUE);
    bad[2][1] = -INFINITY;
    assert_int_equal(vpMultMatrix(vpc, bad), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMatrix(vpc, NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    vpGetMatrix(vpc, VP_MODEL, after);
    assert_matrix_near(before, after, 0.0);
}

static void test_null_context(void **state)
{
    vpMatrix4 m;
    vpVector3 v = { 0, 0, 1 };

    (void)state;
    vpIdentity4(m);
    assert_int_equal(vpCurrentMatrix(NULL, VP_MODEL), VPERROR_BAD_VALUE);
    assert_int_equal(vpIdentityMatrix(NULL), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMatrix(NULL, m), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetMatrix(NULL, VP_MODEL, m), VPERROR_BAD_VALUE);
    assert_int_equal(vpMultMatrix(NULL, m), VPERROR_BAD_VALUE);
    assert_int_equal(vpTranslate(NULL, 1, 2, 3), VPERROR_BAD_VALUE);
    assert_int_equal(vpRotate(NULL, VP_X_AXIS, 3), VPERROR_BAD_VALUE);
    assert_int_equal(vpScale(NULL, 1, 2, 3), VPERROR_BAD_VALUE);
    assert_int_equal(vpWindow(NULL, VP_PARALLEL, -1, 1, -1, 1, -1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpWindowPHIGS(NULL, v, v, v, v, -1, 1, -1, 1, 1, -1,
                                   VP_PARALLEL), VPERROR_BAD_VALUE);
}

/* ---------------------------------------------------------------------
 * VP_SCREEN (facts 4.2 example).
 * ------------------------------------------------------------------- */

static void test_screen_matrix(void **state)
{
    vpContext *vpc = *state;
    static unsigned char image[256 * 256];
    vpMatrix4 m, want;

    vpSetVolumeSize(vpc, 128, 128, 84);
    assert_int_equal(vpSetImage(vpc, image, 256, 256, 256, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpGetMatrix(vpc, VP_SCREEN, m), VP_OK);
    vpIdentity4(want);
    want[0][0] = 2.0;
    want[1][1] = 2.0;
    want[2][2] = -0.0078125;
    want[2][3] = 0.828125;
    assert_matrix_near(m, want, 1e-12);
}

/* ---------------------------------------------------------------------
 * Linear algebra.
 * ------------------------------------------------------------------- */

static void test_identity_and_normalize(void **state)
{
    vpMatrix3 m3;
    vpVector3 v = { 3, 0, 4 }, tiny = { 1e-6, 0, 0 }, nanv = { NAN, 0, 0 };
    int i, j;

    (void)state;
    memset(m3, 0x55, sizeof(m3));
    vpIdentity3(m3);
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            assert_true(m3[i][j] == (i == j ? 1.0 : 0.0));

    assert_int_equal(vpNormalize3(v), VP_OK);
    assert_true(near(v[0], 0.6, EPS) && near(v[1], 0, 0) &&
                near(v[2], 0.8, EPS));
    /* |v|^2 = 1e-12 < VP_EPS */
    assert_int_equal(vpNormalize3(tiny), VPERROR_SINGULAR);
    assert_true(tiny[0] == 1e-6);
    assert_int_equal(vpNormalize3(nanv), VPERROR_BAD_VALUE);
}

static void test_mult_aliasing(void **state)
{
    vpMatrix4 a, b, ref, x;
    vpVector4 v = { 1, -2, 3, 1 }, w, vref;
    unsigned seed = 3;

    (void)state;
    random_matrix(a, &seed);
    random_matrix(b, &seed);
    vpMatrixMult4(ref, a, b);
    /* ref[i][j] is the sum over k of a[i][k] b[k][j] */
    assert_true(near(ref[1][2], a[1][0] * b[0][2] + a[1][1] * b[1][2] +
                                a[1][2] * b[2][2] + a[1][3] * b[3][2], 1e-15));

    memcpy(x, a, sizeof(x));
    vpMatrixMult4(x, x, b);              /* m3 aliases m2 */
    assert_matrix_near(x, ref, 0.0);
    memcpy(x, b, sizeof(x));
    vpMatrixMult4(x, a, x);              /* m3 aliases m1 */
    assert_matrix_near(x, ref, 0.0);

    vpMatrixVectorMult4(vref, a, v);
    memcpy(w, v, sizeof(w));
    vpMatrixVectorMult4(w, a, w);
    assert_true(memcmp(w, vref, sizeof(w)) == 0);
    assert_true(near(vref[0], a[0][0] - 2 * a[0][1] + 3 * a[0][2] +
                              a[0][3], 1e-15));
}

static void test_cross_product(void **state)
{
    vpVector3 x = { 1, 0, 0 }, y = { 0, 1, 0 }, p;
    vpVector3 v = { 1, 2, 3 }, w = { -4, 5, 0.5 };

    (void)state;
    vpCrossProduct(p, x, y);
    assert_true(p[0] == 0 && p[1] == 0 && p[2] == 1);
    vpCrossProduct(p, v, w);
    /* orthogonal to both */
    assert_true(near(p[0] * v[0] + p[1] * v[1] + p[2] * v[2], 0, 1e-12));
    assert_true(near(p[0] * w[0] + p[1] * w[1] + p[2] * w[2], 0, 1e-12));
    {
        vpVector3 a = { 1, 2, 3 };
        vpCrossProduct(a, a, w);         /* p aliases v */
        assert_true(near(a[0], p[0], 0) && near(a[1], p[1], 0) &&
                    near(a[2], p[2], 0));
    }
    {
        vpVector3 b = { -4, 5, 0.5 };
        vpCrossProduct(b, v, b);         /* p aliases w */
        assert_true(near(b[0], p[0], 0) && near(b[1], p[1], 0) &&
                    near(b[2], p[2], 0));
    }
}

static void test_solve_system(void **state)
{
    unsigned seed = 12345;
    int trial;

    (void)state;
    for (trial = 0; trial < 200; trial++) {
        vpMatrix4 a, a0;
        double x1[4], x2[4], b1[4], b2[4];
        double *rhs[2];
        int i, j;

        random_matrix(a, &seed);
        for (i = 0; i < 4; i++)
            a[i][i] += 3.0;                 /* well conditioned */
        if (trial % 3 == 0) {
            /* a zero leading pivot forces a row exchange */
            a[0][0] = 0.0;
        }
        memcpy(a0, a, sizeof(a));
        for (i = 0; i < 4; i++) {
            x1[i] = rnd(&seed) * 10;
            x2[i] = rnd(&seed);
        }
        for (i = 0; i < 4; i++) {
            b1[i] = b2[i] = 0;
            for (j = 0; j < 4; j++) {
                b1[i] += a0[i][j] * x1[j];
                b2[i] += a0[i][j] * x2[j];
            }
        }
        rhs[0] = b1;
        rhs[1] = b2;
        assert_int_equal(vpSolveSystem4(a, rhs, 2), VP_OK);
        for (i = 0; i < 4; i++) {
            assert_true(near(b1[i], x1[i], 1e-9));
            assert_true(near(b2[i], x2[i], 1e-9));
        }
    }
}

static void test_solve_scaled_rows(void **state)
{
    /* rows of very different scale: scaled pivoting must still solve */
    vpMatrix4 a = { { 1e-8, 2e-8, 0, 0 }, { 1, 1, 0, 0 },
                    { 0, 0, 1e6, 0 }, { 0, 0, 0, 1e-6 } };
    double b[4] = { 5e-8, 3, 2e6, 4e-6 };
    double *rhs[1] = { b };

    (void)state;
    assert_int_equal(vpSolveSystem4(a, rhs, 1), VP_OK);
    /* x + 2y = 5, x + y = 3 -> x = 1, y = 2 */
    assert_true(near(b[0], 1, 1e-9) && near(b[1], 2, 1e-9) &&
                near(b[2], 2, 1e-9) && near(b[3], 4, 1e-9));
}

static void test_solve_singular(void **state)
{
    vpMatrix4 a = { { 1, 2, 3, 4 }, { 2, 4, 6, 8 }, { 0, 1, 0, 0 },
                    { 0, 0, 1, 1 } };
    vpMatrix4 z;
    double b[4] = { 1, 2, 3, 4 };
    double *rhs[1] = { b };

    (void)state;
    assert_int_equal(vpSolveSystem4(a, rhs, 1), VPERROR_SINGULAR);
    memset(z, 0, sizeof(z));
    assert_int_equal(vpSolveSystem4(z, rhs, 1), VPERROR_SINGULAR);
    vpIdentity4(z);
    assert_int_equal(vpSolveSystem4(z, NULL, 1), VPERROR_BAD_VALUE);
    /* zero right-hand sides is fine and solves nothing */
    assert_int_equal(vpSolveSystem4(z, NULL, 0), VP_OK);
}

static void test_invert_round_trip(void **state)
{
    unsigned seed = 4242;
    vpMatrix4 sing = { { 1, 0, 0, 0 }, { 0, 1, 0, 0 }, { 1, 1, 0, 0 },
                       { 0, 0, 0, 1 } };
    vpMatrix4 inv, prod;
    int trial;

    (void)state;
    for (trial = 0; trial < 100; trial++) {
        vpMatrix4 m, copy;
        int i;
        random_matrix(m, &seed);
        for (i = 0; i < 4; i++)
            m[i][i] += 2.5;
        memcpy(copy, m, sizeof(m));
        assert_int_equal(vp_matrix_invert(inv, m), VP_OK);
        /* the input is not destroyed (unlike vpSolveSystem4's) */
        assert_true(memcmp(copy, m, sizeof(m)) == 0);
        vpMatrixMult4(prod, m, inv);
        assert_identity(prod, 1e-12);
        vpMatrixMult4(prod, inv, m);
        assert_identity(prod, 1e-12);
    }
    /* a rotation's inverse is its transpose */
    {
        vpMatrix4 r;
        int i, j;
        vp_rotation_matrix(r, VP_Y_AXIS, 33.0);
        assert_int_equal(vp_matrix_invert(inv, r), VP_OK);
        for (i = 0; i < 4; i++)
            for (j = 0; j < 4; j++)
                assert_true(near(inv[i][j], r[j][i], 1e-15));
    }
    assert_int_equal(vp_matrix_invert(inv, sing), VPERROR_SINGULAR);
    {
        vpMatrix4 m;
        vpIdentity4(m);
        vp_matrix_copy(inv, m);
        assert_identity(inv, 0.0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_defaults, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_current_matrix, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_set_get_matrix, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_rotation_signs, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_rotation_matrix_helper,
                                        setup_ctx, teardown_ctx),
        cmocka_unit_test_setup_teardown(test_concat_right_and_left,
                                        setup_ctx, teardown_ctx),
        cmocka_unit_test_setup_teardown(test_mult_matrix, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_window_matrix, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_window_concatenates, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_window_errors, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_phigs_axis_aligned, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_phigs_orientation_and_shear,
                                        setup_ctx, teardown_ctx),
        cmocka_unit_test_setup_teardown(test_phigs_errors, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test_setup_teardown(test_changes_invalidate_view,
                                        setup_ctx, teardown_ctx),
        cmocka_unit_test_setup_teardown(test_nan_rejected, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test(test_null_context),
        cmocka_unit_test_setup_teardown(test_screen_matrix, setup_ctx,
                                        teardown_ctx),
        cmocka_unit_test(test_identity_and_normalize),
        cmocka_unit_test(test_mult_aliasing),
        cmocka_unit_test(test_cross_product),
        cmocka_unit_test(test_solve_system),
        cmocka_unit_test(test_solve_scaled_rows),
        cmocka_unit_test(test_solve_singular),
        cmocka_unit_test(test_invert_round_trip),
    };

    return cmocka_run_group_tests(tests, NULL, NULL);
}
