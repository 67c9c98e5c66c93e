/*
 * matrix.c: the MODEL/VIEW/PROJECT matrix stack calls, the projection
 * windows and the small linear-algebra helpers of VolPack 1.0.
 *
 * Matrices are row-major and act on column vectors (v' = M v), as in
 * VolPack, so a translation lives in column 3.
 */
#include <math.h>
#include <string.h>
#include "vp_internal.h"

/* strict C11 <math.h> has no M_PI */
#define VP_PI 3.14159265358979323846

/* ---------------------------------------------------------------------
 * Local helpers.
 * ------------------------------------------------------------------- */

static int finite3(double a, double b, double c)
{
    return isfinite(a) && isfinite(b) && isfinite(c);
}

static int finite_matrix(vpMatrix4 m)
{
    int i, j;

    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            if (!isfinite(m[i][j]))
                return 0;
    return 1;
}

static int finite_vector3(const double *v)
{
    return finite3(v[0], v[1], v[2]);
}

/* m3 = m2 * m1, correct even when m3 is one of the operands. */
/* (Static helpers take unqualified matrices: C11 does not convert
 * double (*)[4] to const double (*)[4] implicitly.) */
static void mult4(vpMatrix4 m3, vpMatrix4 m2, vpMatrix4 m1)
{
    vpMatrix4 t;
    int i, j;

    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            t[i][j] = m2[i][0] * m1[0][j] + m2[i][1] * m1[1][j] +
                      m2[i][2] * m1[2][j] + m2[i][3] * m1[3][j];
    memcpy(m3, t, sizeof(t));
}

/* Concatenates t into matrix slot `which` in the context's concat mode. */
static void concat(vpContext *vpc, int which, vpMatrix4 t)
{
    double (*m)[4] = vpc->transforms[which];

    if (vpc->concat_left)
        mult4(m, t, m);
    else
        mult4(m, m, t);
    vp_invalidate_view(vpc);
}

static void identity4(vpMatrix4 m)
{
    int i, j;

    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            m[i][j] = (i == j) ? 1.0 : 0.0;
}

/* ---------------------------------------------------------------------
 * Internal helpers shared with other files.
 * ------------------------------------------------------------------- */

void vp_matrix_copy(vpMatrix4 dst, const vpMatrix4 src)
{
    if ((const void *)dst != (const void *)src)
        memmove(dst, src, sizeof(vpMatrix4));
}

void vp_rotation_matrix(vpMatrix4 m, int axis, double degrees)
{
    /* VolPack's rotation is the transpose of the OpenGL one:
     * a positive angle turns clockwise looking toward +axis.  The angle
     * is not snapped at multiples of 90 degrees, because the principal
     * axis choice downstream depends on the exact cos/sin values. */
    double r = degrees * (VP_PI / 180.0);
    double c = cos(r), s = sin(r);

    identity4(m);
    switch (axis) {
    case VP_X_AXIS:
        m[1][1] = c;  m[1][2] = s;
        m[2][1] = -s; m[2][2] = c;
        break;
    case VP_Y_AXIS:
        m[0][0] = c;  m[0][2] = -s;
        m[2][0] = s;  m[2][2] = c;
        break;
    case VP_Z_AXIS:
        m[0][0] = c;  m[0][1] = s;
        m[1][0] = -s; m[1][1] = c;
        break;
    default:
        break;                  /* callers validate the axis */
    }
}

vpResult vp_matrix_invert(vpMatrix4 inv, const vpMatrix4 m)
{
    vpMatrix4 a;
    double cols[4][4];
    double *b[4];
    vpResult r;
    int i, j;

    memcpy(a, m, sizeof(a));
    for (j = 0; j < 4; j++) {
        for (i = 0; i < 4; i++)
            cols[j][i] = (i == j) ? 1.0 : 0.0;
        b[j] = cols[j];
    }
    r = vpSolveSystem4(a, b, 4);
    if (r != VP_OK)
        return r;
    /* the solution for right-hand side e_j is column j of the inverse */
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            inv[i][j] = cols[j][i];
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * The current-matrix calls.
 * ------------------------------------------------------------------- */

vpResult vpCurrentMatrix(vpContext *vpc, int option)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (option != VP_MODEL && option != VP_VIEW && option != VP_PROJECT)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    vpc->current_matrix = option;
    return VP_OK;
}

vpResult vpIdentityMatrix(vpContext *vpc)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    identity4(vpc->transforms[vpc->current_matrix]);
    vp_invalidate_view(vpc);
    return VP_OK;
}

vpResult vpSetMatrix(vpContext *vpc, vpMatrix4 matrix)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (matrix == NULL || !finite_matrix(matrix))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vp_matrix_copy(vpc->transforms[vpc->current_matrix],
                   (const double (*)[4])matrix);
    vp_invalidate_view(vpc);
    return VP_OK;
}

vpResult vpGetMatrix(vpContext *vpc, int matrix_code, vpMatrix4 matrix)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (matrix == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    switch (matrix_code) {
    case VP_MODEL:
    case VP_VIEW:
    case VP_PROJECT:
        vp_matrix_copy(matrix,
                       (const double (*)[4])vpc->transforms[matrix_code]);
        return VP_OK;
    case VP_SCREEN:
        vp_screen_matrix(vpc, (const double (*)[4])vpc->transforms[VP_VIEW],
                         matrix);
        return VP_OK;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
}

vpResult vpMultMatrix(vpContext *vpc, vpMatrix4 matrix)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (matrix == NULL || !finite_matrix(matrix))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    concat(vpc, vpc->current_matrix, matrix);
    return VP_OK;
}

vpResult vpTranslate(vpContext *vpc, double tx, double ty, double tz)
{
    vpMatrix4 t;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!finite3(tx, ty, tz))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    identity4(t);
    t[0][3] = tx;
    t[1][3] = ty;
    t[2][3] = tz;
    concat(vpc, vpc->current_matrix, t);
    return VP_OK;
}

vpResult vpRotate(vpContext *vpc, int axis, double degrees)
{
    vpMatrix4 t;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (axis != VP_X_AXIS && axis != VP_Y_AXIS && axis != VP_Z_AXIS)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (!isfinite(degrees))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vp_rotation_matrix(t, axis, degrees);
    concat(vpc, vpc->current_matrix, t);
    return VP_OK;
}

vpResult vpScale(vpContext *vpc, double sx, double sy, double sz)
{
    vpMatrix4 t;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!finite3(sx, sy, sz))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    identity4(t);
    t[0][0] = sx;
    t[1][1] = sy;
    t[2][2] = sz;
    concat(vpc, vpc->current_matrix, t);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Projection windows.  Both multiply into VP_PROJECT whatever the current
 * matrix is, in the context's concatenation mode.
 * ------------------------------------------------------------------- */

/* VolPack's parallel window; z = near maps to clip z = -1. */
static void parallel_window(vpMatrix4 w, double left, double right,
                            double bottom, double top, double near,
                            double far)
{
    identity4(w);
    w[0][0] = 2.0 / (right - left);
    w[1][1] = 2.0 / (top - bottom);
    w[2][2] = 2.0 / (far - near);
    w[0][3] = (left + right) / (left - right);
    w[1][3] = (bottom + top) / (bottom - top);
    w[2][3] = (near + far) / (near - far);
}

vpResult vpWindow(vpContext *vpc, int type, double left, double right,
                  double bottom, double top, double near, double far)
{
    vpMatrix4 w;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!finite3(left, right, bottom) || !finite3(top, near, far))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* VolPack 1.0 compiled its perspective code out, so only PARALLEL */
    if (type != VP_PARALLEL)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (left >= right || bottom >= top || near >= far)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    parallel_window(w, left, right, bottom, top, near, far);
    concat(vpc, VP_PROJECT, w);
    return VP_OK;
}

/*
 * PHIGS view orientation plus parallel view mapping.
 *
 * Choices (VolPack 1.0's manual does not give its exact PHIGS mapping):
 *  - View reference coordinates: n = vpn/|vpn|, u = vup x n normalized,
 *    v = n x u; the orientation matrix has rows u, v, n and moves vrp to
 *    the origin.
 *  - The view plane is n = 0 (the API has no view-plane distance).  The
 *    direction of projection runs from prp to the window centre
 *    cw = ((umin+umax)/2, (vmin+vmax)/2, 0), and a shear makes it parallel
 *    to n: x += shx*n, y += shy*n with shx = -(prp.x - cw.x)/prp.z and
 *    shy = -(prp.y - cw.y)/prp.z.  The shear leaves the view plane fixed.
 *  - The window umin..umax, vmin..vmax maps to -1..1.  PHIGS puts the
 *    viewer on the +n side with front > back, so front maps to clip
 *    z = -1 and back to +1: the front plane plays vpWindow's `near`, which
 *    keeps the front plane nearest the viewer in the screen depth.
 */
vpResult vpWindowPHIGS(vpContext *vpc, vpVector3 vrp, vpVector3 vpn,
                       vpVector3 vup, vpVector3 prp, double umin,
                       double umax, double vmin, double vmax, double front,
                       double back, int projection_type)
{
    vpVector3 n, u, v;
    vpMatrix4 orient, shear, win, t;
    double cu, cv;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (vrp == NULL || vpn == NULL || vup == NULL || prp == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (!finite_vector3(vrp) || !finite_vector3(vpn) ||
        !finite_vector3(vup) || !finite_vector3(prp) ||
        !finite3(umin, umax, vmin) || !finite3(vmax, front, back))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (projection_type != VP_PARALLEL)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (umax <= umin || vmax <= vmin || front <= back)
        return vp_error(vpc, VPERROR_BAD_VALUE);

    n[0] = vpn[0]; n[1] = vpn[1]; n[2] = vpn[2];
    if (vpNormalize3(n) != VP_OK)
        return vp_error(vpc, VPERROR_SINGULAR);
    vpCrossProduct(u, vup, n);
    if (vpNormalize3(u) != VP_OK)
        return vp_error(vpc, VPERROR_SINGULAR);     /* vup parallel to vpn */
    vpCrossProduct(v, n, u);
    if (fabs(prp[2]) < VP_EPS)
        return vp_error(vpc, VPERROR_SINGULAR);

    identity4(orient);
    orient[0][0] = u[0]; orient[0][1] = u[1]; orient[0][2] = u[2];
    orient[1][0] = v[0]; orient[1][1] = v[1]; orient[1][2] = v[2];
    orient[2][0] = n[0]; orient[2][1] = n[1]; orient[2][2] = n[2];
    orient[0][3] = -(u[0] * vrp[0] + u[1] * vrp[1] + u[2] * vrp[2]);
    orient[1][3] = -(v[0] * vrp[0] + v[1] * vrp[1] + v[2] * vrp[2]);
    orient[2][3] = -(n[0] * vrp[0] + n[1] * vrp[1] + n[2] * vrp[2]);

    cu = 0.5 * (umin + umax);
    cv = 0.5 * (vmin + vmax);
    identity4(shear);
    shear[0][2] = -(prp[0] - cu) / prp[2];
    shear[1][2] = -(prp[1] - cv) / prp[2];

    parallel_window(win, umin, umax, vmin, vmax, -front, -back);
    /* parallel_window wants near < far, so it is given z' = -n (front,
     * the larger n, becomes near); negating the z coefficient then makes
     * the matrix act on n itself */
    win[2][2] = -win[2][2];

    mult4(t, shear, orient);
    mult4(t, win, t);
    concat(vpc, VP_PROJECT, t);
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Linear algebra (no context: errors are returned, never recorded).
 * ------------------------------------------------------------------- */

void vpIdentity3(vpMatrix3 m)
{
    int i, j;

    if (m == NULL)
        return;
    for (i = 0; i < 3; i++)
        for (j = 0; j < 3; j++)
            m[i][j] = (i == j) ? 1.0 : 0.0;
}

void vpIdentity4(vpMatrix4 m)
{
    if (m != NULL)
        identity4(m);
}

vpResult vpNormalize3(vpVector3 v)
{
    double len2, s;

    if (v == NULL || !finite_vector3(v))
        return VPERROR_BAD_VALUE;
    len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (len2 < VP_EPS)
        return VPERROR_SINGULAR;
    s = 1.0 / sqrt(len2);
    v[0] *= s;
    v[1] *= s;
    v[2] *= s;
    return VP_OK;
}

void vpMatrixVectorMult4(vpVector4 v2, vpMatrix4 m, vpVector4 v1)
{
    double t[4];
    int i;

    if (v2 == NULL || m == NULL || v1 == NULL)
        return;
    for (i = 0; i < 4; i++)
        t[i] = m[i][0] * v1[0] + m[i][1] * v1[1] + m[i][2] * v1[2] +
               m[i][3] * v1[3];
    memcpy(v2, t, sizeof(t));
}

void vpMatrixMult4(vpMatrix4 m3, vpMatrix4 m2, vpMatrix4 m1)
{
    if (m3 == NULL || m2 == NULL || m1 == NULL)
        return;
    mult4(m3, m2, m1);
}

void vpCrossProduct(vpVector3 p, vpVector3 v, vpVector3 w)
{
    double t0, t1, t2;

    if (p == NULL || v == NULL || w == NULL)
        return;
    t0 = v[1] * w[2] - v[2] * w[1];
    t1 = v[2] * w[0] - v[0] * w[2];
    t2 = v[0] * w[1] - v[1] * w[0];
    p[0] = t0;
    p[1] = t1;
    p[2] = t2;
}

/*
 * Gauss-Jordan elimination with scaled partial pivoting: each row's pivot
 * candidate is judged relative to that row's largest original entry, so a
 * row that is merely small is not mistaken for a dependent one.  A pivot
 * below VP_EPS times its row scale counts as singular.
 */
vpResult vpSolveSystem4(vpMatrix4 a, double **b, int m)
{
    double scale[4];
    int row[4];                 /* row[k]: physical row used as pivot k */
    double x[4];
    int i, j, k, r;

    if (a == NULL || m < 0 || (m > 0 && b == NULL))
        return VPERROR_BAD_VALUE;
    for (r = 0; r < m; r++)
        if (b[r] == NULL)
            return VPERROR_BAD_VALUE;
    if (!finite_matrix(a))
        return VPERROR_BAD_VALUE;

    for (i = 0; i < 4; i++) {
        double s = 0.0;
        for (j = 0; j < 4; j++)
            if (fabs(a[i][j]) > s)
                s = fabs(a[i][j]);
        if (s == 0.0)
            return VPERROR_SINGULAR;
        scale[i] = s;
        row[i] = i;
    }

    for (k = 0; k < 4; k++) {
        int best = k;
        double best_ratio = -1.0, piv;

        for (i = k; i < 4; i++) {
            double ratio = fabs(a[row[i]][k]) / scale[row[i]];
            if (ratio > best_ratio) {
                best_ratio = ratio;
                best = i;
            }
        }
        if (!(best_ratio >= VP_EPS))
            return VPERROR_SINGULAR;
        if (best != k) {
            int t = row[k];
            row[k] = row[best];
            row[best] = t;
        }
        piv = a[row[k]][k];
        /* normalize the pivot row, then clear column k in every other row */
        for (j = k; j < 4; j++)
            a[row[k]][j] /= piv;
        for (r = 0; r < m; r++)
            b[r][row[k]] /= piv;
        for (i = 0; i < 4; i++) {
            double f;
            if (i == k)
                continue;
            f = a[row[i]][k];
            if (f == 0.0)
                continue;
            for (j = k; j < 4; j++)
                a[row[i]][j] -= f * a[row[k]][j];
            for (r = 0; r < m; r++)
                b[r][row[i]] -= f * b[r][row[k]];
        }
    }

    /* the solution component k sits in the physical row chosen as pivot k */
    for (r = 0; r < m; r++) {
        for (k = 0; k < 4; k++)
            x[k] = b[r][row[k]];
        for (k = 0; k < 4; k++)
            b[r][k] = x[k];
    }
    return VP_OK;
}
