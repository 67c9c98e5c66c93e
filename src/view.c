/*
 * view.c: from the matrices to the shear-warp factorization of one view.
 */
#include <math.h>
#include <string.h>
#include "vp_internal.h"

void vp_invalidate_view(vpContext *vpc)
{
    if (vpc != NULL)
        vpc->view_valid = 0;
}

/* vm = Viewport * PROJECT * VIEW * MODEL * Pre.  Pre maps voxel indices
 * into a unit box centred at the origin (the largest dimension spans 1);
 * Viewport maps clip space to pixels and depth 1 (near) .. 0 (far). */
void vp_screen_matrix(const vpContext *vpc, const vpMatrix4 view,
                      vpMatrix4 vm)
{
    vpMatrix4 pre, port, t1, t2;
    int maxlen = vpc->xlen;
    double s;

    if (vpc->ylen > maxlen) maxlen = vpc->ylen;
    if (vpc->zlen > maxlen) maxlen = vpc->zlen;
    s = maxlen > 0 ? 1.0 / maxlen : 1.0;

    vpIdentity4(pre);
    pre[0][0] = pre[1][1] = pre[2][2] = s;
    pre[0][3] = -vpc->xlen * s * 0.5;
    pre[1][3] = -vpc->ylen * s * 0.5;
    pre[2][3] = -vpc->zlen * s * 0.5;

    vpIdentity4(port);
    port[0][0] = port[0][3] = vpc->image_width * 0.5;
    port[1][1] = port[1][3] = vpc->image_height * 0.5;
    port[2][2] = -0.5;
    port[2][3] = 0.5;

    vpMatrixMult4(t1, (double (*)[4])vpc->transforms[VP_MODEL], pre);
    vpMatrixMult4(t2, (double (*)[4])view, t1);
    vpMatrixMult4(t1, (double (*)[4])vpc->transforms[VP_PROJECT], t2);
    vpMatrixMult4(vm, port, t1);
}

/* Which object axis each of i, j, k is, per principal axis. */
const int vp_axis_perm[3][3] = {
    { VP_Y_AXIS, VP_Z_AXIS, VP_X_AXIS },    /* X: i=y j=z k=x */
    { VP_Z_AXIS, VP_X_AXIS, VP_Y_AXIS },    /* Y: i=z j=x k=y */
    { VP_X_AXIS, VP_Y_AXIS, VP_Z_AXIS },    /* Z: i=x j=y k=z */
};

static double axis_alignment(const vpMatrix4 vm, int a)
{
    double x = vm[0][a], y = vm[1][a], z = vm[2][a];
    double len = sqrt(x * x + y * y + z * z);
    return len > 0.0 ? fabs(z) / len : 0.0;
}

vpResult vp_factor_view(const vpContext *vpc, const vpMatrix4 vm, int axis,
                        vpView *v)
{
    double ax, ay, az, den, L;
    int dims[3], c, r, q;
    const double (*p)[4];

    for (r = 0; r < 4; r++)
        for (c = 0; c < 4; c++)
            if (!isfinite(vm[r][c]))
                return VPERROR_SINGULAR;
    if (fabs(vm[3][0]) > VP_EPS || fabs(vm[3][1]) > VP_EPS ||
        fabs(vm[3][2]) > VP_EPS || fabs(vm[3][3] - 1.0) > VP_EPS)
        return VPERROR_BAD_OPTION;          /* perspective: unsupported */

    ax = axis_alignment(vm, VP_X_AXIS);
    ay = axis_alignment(vm, VP_Y_AXIS);
    az = axis_alignment(vm, VP_Z_AXIS);
    if (axis < 0)
        axis = vpc->axis_override;
    if (axis < 0) {
        /* X wins ties with Y and Z, Y wins ties with Z (as VolPack) */
        axis = ax >= ay ? (ax >= az ? VP_X_AXIS : VP_Z_AXIS)
                        : (ay >= az ? VP_Y_AXIS : VP_Z_AXIS);
    } else {
        double a = axis == VP_X_AXIS ? ax : axis == VP_Y_AXIS ? ay : az;
        if (a < VP_EPS)
            return VPERROR_SINGULAR;
    }

    memset(v, 0, sizeof(*v));
    v->axis = axis;
    for (r = 0; r < 4; r++) {
        for (c = 0; c < 3; c++)
            v->pvm[r][c] = vm[r][vp_axis_perm[axis][c]];
        v->pvm[r][3] = vm[r][3];
    }
    dims[VP_X_AXIS] = vpc->xlen;
    dims[VP_Y_AXIS] = vpc->ylen;
    dims[VP_Z_AXIS] = vpc->zlen;
    v->icount = dims[vp_axis_perm[axis][0]];
    v->jcount = dims[vp_axis_perm[axis][1]];
    v->kcount = dims[vp_axis_perm[axis][2]];

    p = (const double (*)[4])v->pvm;
    den = p[0][0] * p[1][1] - p[0][1] * p[1][0];
    if (fabs(den) < VP_EPS)
        return VPERROR_SINGULAR;
    v->shear_i = (p[0][2] * p[1][1] - p[0][1] * p[1][2]) / den;
    v->shear_j = (p[0][0] * p[1][2] - p[1][0] * p[0][2]) / den;
    if (!isfinite(v->shear_i) || !isfinite(v->shear_j))
        return VPERROR_SINGULAR;
    v->k_ascending =
        (p[2][0] * v->shear_i + p[2][1] * v->shear_j - p[2][2]) > 0.0;

    {
        double wi = ceil((v->kcount - 1) * fabs(v->shear_i));
        double wj = ceil((v->kcount - 1) * fabs(v->shear_j));
        /* the intermediate image must fit VolPack's short-sized fields */
        if (v->icount + 1 + wi > 32767.0 || v->jcount + 1 + wj > 32767.0)
            return VPERROR_LIMIT_EXCEEDED;
        v->int_width = v->icount + 1 + (int)wi;
        v->int_height = v->jcount + 1 + (int)wj;
    }
    v->trans_i = v->shear_i >= 0.0 ? 1.0 : 1.0 - v->shear_i * (v->kcount - 1);
    v->trans_j = v->shear_j >= 0.0 ? 1.0 : 1.0 - v->shear_j * (v->kcount - 1);

    v->depth_000 = p[2][3];
    v->depth_di = p[2][0];
    v->depth_dj = p[2][1];
    v->depth_dk = p[2][2];

    v->warp[0][0] = p[0][0];
    v->warp[0][1] = p[0][1];
    v->warp[0][2] = p[0][3] - p[0][0] * v->trans_i - p[0][1] * v->trans_j;
    v->warp[1][0] = p[1][0];
    v->warp[1][1] = p[1][1];
    v->warp[1][2] = p[1][3] - p[1][0] * v->trans_i - p[1][1] * v->trans_j;
    v->warp[2][0] = 0.0;
    v->warp[2][1] = 0.0;
    v->warp[2][2] = 1.0;

    /* A ray crosses L slice spacings' worth of material per slice. */
    L = sqrt(1.0 + v->shear_i * v->shear_i + v->shear_j * v->shear_j);
    for (q = 0; q < 256; q++)
        v->opac_correct[q] = (float)(1.0 - pow(1.0 - q / 255.0, L));
    return VP_OK;
}

vpResult vp_update_view(vpContext *vpc)
{
    vpMatrix4 vm;
    vpResult r;

    if (vpc->view_valid)
        return VP_OK;
    vp_screen_matrix(vpc, vpc->transforms[VP_VIEW], vm);
    r = vp_factor_view(vpc, vm, -1, &vpc->view);
    if (r != VP_OK)
        return vp_error(vpc, r);
    vpc->view_valid = 1;
    return VP_OK;
}

/* Moves the intermediate image's origin by (du, dv) pixels: the warp
 * absorbs the move, and the image grows by a pixel to keep every slice
 * inside it.  The origin of an intermediate image is arbitrary; stereo
 * uses this to line a target eye's grid up with the rendered eye's. */
void vp_view_shift(vpView *v, double du, double dv)
{
    const double (*p)[4] = (const double (*)[4])v->pvm;
    if (du == 0.0 && dv == 0.0)
        return;
    v->trans_i += du;
    v->trans_j += dv;
    v->warp[0][2] = p[0][3] - p[0][0] * v->trans_i - p[0][1] * v->trans_j;
    v->warp[1][2] = p[1][3] - p[1][0] * v->trans_i - p[1][1] * v->trans_j;
    v->int_width += 1;
    v->int_height += 1;
}
