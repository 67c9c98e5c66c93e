/*
 * normals.c: VolPack's 13-bit normal encoding and the precomputation of
 * scalar, gradient-magnitude and normal fields from 8-bit scalars.
 *
 * The encoding subdivides an octahedron: a direction (nx,ny,nz) is
 * projected onto |x|+|y|+|z| = 44 and the integer point (x,y), |x|+|y| <=
 * 44, is numbered row by row (y = -44..44, x increasing).  Point p takes
 * the codes 2+2p (z >= 0) and 3+2p (z < 0); codes 0 and 1 are the zero
 * normal.
 *
 * Rounding.  Truncating the projected coordinates and taking the gradient
 * magnitude as (int)(0.5*|g|) looks natural, but the brainsmall.rv that
 * VolPack's own makevolume wrote disagrees: all 1 376 256 voxels match
 * only when both are rounded to nearest, ties to even (rint), with
 * x = rint(nx * (44/L1)) on the normalized gradient.  VolPack's file is
 * the ground truth, so that is what is done here.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "vp_internal.h"

#define NORM_N 44               /* octahedron subdivision */
#define NORM_POINTS 3961        /* 44^2 + 45^2 integer points */

/* Points in the rows before row y (rows run from -44 to 44). */
static int points_before(int y)
{
    return y <= 0 ? (NORM_N + y) * (NORM_N + y)
                  : NORM_POINTS - (NORM_N + 1 - y) * (NORM_N + 1 - y);
}

/* Code of the point (0,y), the centre of row y, for y = -44..44: 2 +
 * 2*(points_before(y) + 44 - |y|).  A table, so that encoding a voxel has
 * no branch on the (unpredictable) sign of y. */
static const int row_centre[2 * NORM_N + 1] = {
    2, 6, 14, 26, 42, 62, 86, 114,
    146, 182, 222, 266, 314, 366, 422, 482,
    546, 614, 686, 762, 842, 926, 1014, 1106,
    1202, 1302, 1406, 1514, 1626, 1742, 1862, 1986,
    2114, 2246, 2382, 2522, 2666, 2814, 2966, 3122,
    3282, 3446, 3614, 3786, 3962, 4138, 4310, 4478,
    4642, 4802, 4958, 5110, 5258, 5402, 5542, 5678,
    5810, 5938, 6062, 6182, 6298, 6410, 6518, 6622,
    6722, 6818, 6910, 6998, 7082, 7162, 7238, 7310,
    7378, 7442, 7502, 7558, 7610, 7658, 7702, 7742,
    7778, 7810, 7838, 7862, 7882, 7898, 7910, 7918,
    7922,
};

/* Code of the point (x,y); x must already be within its row. */
static int code_of(int x, int y, int negative_z)
{
    return row_centre[y + NORM_N] + 2 * x + negative_z;
}

/* The projected, rounded (x,y) of a direction, with x clamped to its row:
 * rounding can push |x|+|y| to 45. */
static int encode(double nx, double ny, double nz)
{
    double l1 = fabs(nx) + fabs(ny) + fabs(nz);
    double f;
    int x, y, half;

    if (!(l1 > 0.0) || !isfinite(l1))
        return 0;
    f = NORM_N / l1;
    if (!isfinite(f))
        return 0;               /* a subnormal length: no usable direction */
    x = (int)rint(nx * f);
    y = (int)rint(ny * f);
    if (y > NORM_N) y = NORM_N;
    if (y < -NORM_N) y = -NORM_N;
    half = NORM_N - (y < 0 ? -y : y);
    if (x > half) x = half;
    if (x < -half) x = -half;
    return code_of(x, y, nz < 0.0);
}

int vpNormalIndex(double nx, double ny, double nz)
{
    return encode(nx, ny, nz);
}

vpResult vpNormal(int n, double *nx, double *ny, double *nz)
{
    int q, y, x, z;
    double len;

    if (nx == NULL || ny == NULL || nz == NULL || n < 0 || n > VP_NORM_MAX)
        return VPERROR_BAD_VALUE;       /* no context to record it in */
    if (n < 2) {
        /* codes 0 and 1 stand for "no gradient": there is no direction */
        *nx = *ny = *nz = 0.0;
        return VP_OK;
    }
    q = (n - 2) >> 1;
    for (y = -NORM_N; y < NORM_N; y++)
        if (points_before(y + 1) > q)
            break;
    x = q - points_before(y) - (NORM_N - (y < 0 ? -y : y));
    z = NORM_N - (x < 0 ? -x : x) - (y < 0 ? -y : y);
    if ((n - 2) & 1)
        z = -z;
    len = sqrt((double)(x * x + y * y + z * z));
    *nx = x / len;
    *ny = y / len;
    *nz = z / len;
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Gradients.
 * ------------------------------------------------------------------- */

typedef struct {
    int scalar_off, grad_off, norm_off;     /* byte offsets, -1: skip */
} field_offsets;

/* rint(0.5*|g|) for |g|^2 = s.  sqrt(s)/2 is a tie only when s is an
 * odd perfect square, and rint sends those ties to even; elsewhere it is
 * at least 1e-3 from a tie, far above float error, so float sqrt (cheaper
 * than double) gives the same integer. */
static int gradient_magnitude(int s)
{
    int m = (int)(0.5f * sqrtf((float)s) + 0.5f);
    int t = 2 * m - 1;

    m -= (t * t == s) & m;      /* a tie at an odd m goes down to even */
    return m > VP_GRAD_MAX ? VP_GRAD_MAX : m;
}

/* The reference path: normalize, then encode, as VolPack does. */
static int direct_code(int gx, int gy, int gz)
{
    double len = sqrt((double)gx * gx + (double)gy * gy + (double)gz * gz);

    if (len < VP_EPS)
        return 0;
    return encode(gx / len, gy / len, gz / len);
}

/*
 * The same code as direct_code for a nonzero integer gradient, cheaper.
 * The projected coordinate is the rational 44*|g_x|/L1 (L1 <= 765), which
 * is either a tie (exactly k + 1/2) or at least 1/1530 away from one.  The
 * error of the direct path is below 1e-13 and that of this float path
 * below 1e-5, so away from ties both round the same way.  Only at ties
 * does the exact arithmetic of VolPack decide, so those (a few percent of
 * voxels) take the direct path.  The encoding is odd in gx and gy, which
 * lets us work with magnitudes; the signs are applied without branches
 * because they are as good as random in real data.
 * recip[l] = 1/l (recip[0] unused), or NULL to divide.
 */
static int gradient_code(int gx, int gy, int gz, const float *recip)
{
    int ax = abs(gx), ay = abs(gy), az = abs(gz);
    int l1 = ax + ay + az;
    float inv = recip != NULL ? recip[l1] : 1.0f / (float)l1;
    float tx = (float)(NORM_N * ax) * inv + 0.5f;
    float ty = (float)(NORM_N * ay) * inv + 0.5f;
    int x = (int)tx, y = (int)ty;
    float dx = tx - (float)x, dy = ty - (float)y;
    int sx = -(gx < 0), sy = -(gy < 0);     /* 0 or -1 */

    if ((dx < 1e-5f) | (dx > 1.0f - 1e-5f) | (dy < 1e-5f) |
        (dy > 1.0f - 1e-5f))
        return direct_code(gx, gy, gz);
    x = x < NORM_N - y ? x : NORM_N - y;
    x = (x ^ sx) - sx;
    y = (y ^ sy) - sy;
    return code_of(x, y, gz < 0);
}

/*
 * Small gradients are looked up instead of computed.  Most voxels of real
 * data (80% of brainsmall) have all components below SMALL_G; for each
 * (|gx|,|gy|,|gz|) this table, filled per volume (12 KiB, so it stays in
 * L1), holds the magnitude and the rounded (|x|,|y|) of the direction;
 * the signs are applied as in gradient_code.  It saves about a quarter of
 * the time of vpVolumeNormals.
 */
#define SMALL_G 16

typedef struct {
    uint16_t xy[SMALL_G][SMALL_G][SMALL_G];     /* |x| + (|y| << 8) */
    uint8_t mag[SMALL_G][SMALL_G][SMALL_G];
} small_table;

static void small_table_fill(small_table *t)
{
    int ax, ay, az;

    for (ax = 0; ax < SMALL_G; ax++)
        for (ay = 0; ay < SMALL_G; ay++)
            for (az = 0; az < SMALL_G; az++) {
                int code = direct_code(ax, ay, az), x, y;
                t->mag[ax][ay][az] = (uint8_t)gradient_magnitude(
                    ax * ax + ay * ay + az * az);
                if (code < 2) {
                    t->xy[ax][ay][az] = 0;      /* masked by the caller */
                    continue;
                }
                /* codes of nonnegative (x,y) are row_centre[y+44] + 2x */
                for (y = NORM_N; row_centre[y + NORM_N] > code; y--)
                    ;
                x = (code - row_centre[y + NORM_N]) >> 1;
                t->xy[ax][ay][az] = (uint16_t)(x | y << 8);
            }
}

static int small_code(const small_table *t, int gx, int gy, int gz)
{
    unsigned e = t->xy[abs(gx)][abs(gy)][abs(gz)];
    int x = (int)(e & 0xFF), y = (int)(e >> 8);
    int sx = -(gx < 0), sy = -(gy < 0);

    x = (x ^ sx) - sx;
    y = (y ^ sy) - sy;
    return code_of(x, y, gz < 0);
}

static void put_u16(unsigned char *p, unsigned v)
{
    uint16_t s = (uint16_t)v;
    memcpy(p, &s, sizeof(s));
}

/*
 * One x-scanline.  The neighbour rows may be NULL, which makes the whole
 * scanline boundary; the first and last voxel always are.  Boundary
 * voxels get gradient 0 and normal 0 (VolPack does not extrapolate), and
 * so do voxels with a zero gradient.
 */
static void scanline(const unsigned char *s, const unsigned char *ym,
                     const unsigned char *yp, const unsigned char *zm,
                     const unsigned char *zp, int len, unsigned char *out,
                     ptrdiff_t xstride, const field_offsets *f,
                     const float *recip, const small_table *small)
{
    /* locals, so the stores through out cannot make the compiler reload
     * them every voxel */
    const int so = f->scalar_off, go = f->grad_off, no = f->norm_off;
    int boundary = (ym == NULL || yp == NULL || zm == NULL || zp == NULL);
    unsigned char *o;
    int x;

    if (so >= 0)
        for (x = 0, o = out; x < len; x++, o += xstride)
            o[so] = s[x];
    if (go < 0 && no < 0)
        return;
    if (boundary || len < 3) {
        for (x = 0, o = out; x < len; x++, o += xstride) {
            if (go >= 0)
                o[go] = 0;
            if (no >= 0)
                put_u16(o + no, 0);
        }
        return;
    }
    for (x = 0; x < len; x += len - 1) {
        o = out + (ptrdiff_t)x * xstride;
        if (go >= 0)
            o[go] = 0;
        if (no >= 0)
            put_u16(o + no, 0);
    }
    for (x = 1, o = out + xstride; x < len - 1; x++, o += xstride) {
        /* central differences without halving, as VolPack */
        int gx = (int)s[x + 1] - (int)s[x - 1];
        int gy = (int)yp[x] - (int)ym[x];
        int gz = (int)zp[x] - (int)zm[x];
        const unsigned span = 2 * SMALL_G - 1;
        if (small != NULL && (unsigned)(gx + SMALL_G - 1) < span &&
            (unsigned)(gy + SMALL_G - 1) < span &&
            (unsigned)(gz + SMALL_G - 1) < span) {
            int ax = abs(gx), ay = abs(gy), az = abs(gz);
            if (go >= 0)
                o[go] = small->mag[ax][ay][az];
            if (no >= 0) {
                /* a zero gradient is looked up like any other, then
                 * masked to code 0: a branch on it would be random */
                int code = small_code(small, gx, gy, gz);
                put_u16(o + no, (unsigned)(code & -((ax | ay | az) != 0)));
            }
        } else {
            int sq = gx * gx + gy * gy + gz * gz;
            if (go >= 0)
                o[go] = (unsigned char)gradient_magnitude(sq);  /* 0 for 0 */
            if (no >= 0) {
                /* the same masking; the dummy L1 of 1 avoids 1/0 */
                int code = gradient_code(gx + (sq == 0), gy, gz, recip);
                put_u16(o + no, (unsigned)(code & -(sq != 0)));
            }
        }
    }
}

/* The field checks shared by both entry points (VolPack 1.0's errors). */
static vpResult check_fields(vpContext *vpc, int scalar_field,
                             int grad_field, int norm_field,
                             field_offsets *f)
{
    const int fields[3] = { scalar_field, grad_field, norm_field };
    const int sizes[3] = { VP_SCALAR_SIZE, VP_GRAD_SIZE, VP_NORM_SIZE };
    int offs[3];
    int i;

    for (i = 0; i < 3; i++) {
        int fld = fields[i];
        if (fld == VP_SKIP_FIELD) {
            offs[i] = -1;
            continue;
        }
        if (fld < 0 || fld >= vpc->num_voxel_fields ||
            vpc->field_size[fld] != sizes[i])
            return vp_error(vpc, VPERROR_BAD_VALUE);
        offs[i] = vpc->field_offset[fld];
    }
    f->scalar_off = offs[0];
    f->grad_off = offs[1];
    f->norm_off = offs[2];
    return VP_OK;
}

vpResult vpScanlineNormals(vpContext *vpc, int length,
                           unsigned char *scalar_data,
                           unsigned char *scalar_minus_y,
                           unsigned char *scalar_plus_y,
                           unsigned char *scalar_minus_z,
                           unsigned char *scalar_plus_z, void *voxel_data,
                           int scalar_field, int grad_field, int norm_field)
{
    field_offsets f;
    vpResult r;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_voxel_fields(vpc)) != VP_OK)
        return r;
    if ((r = check_fields(vpc, scalar_field, grad_field, norm_field, &f)) !=
        VP_OK)
        return r;
    if (length < 0 || (length > 0 &&
                       (scalar_data == NULL || voxel_data == NULL)))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    scanline(scalar_data, scalar_minus_y, scalar_plus_y, scalar_minus_z,
             scalar_plus_z, length, voxel_data, vpc->raw_bytes_per_voxel,
             &f, NULL, NULL);
    return VP_OK;
}

/* What the fast scanline path needs, built once per volume. */
struct vpNormalsPlan {
    field_offsets f;
    /* a division per voxel costs more than this table per volume */
    float recip[3 * 255 + 1];
    small_table small;
};

static void plan_tables(vpNormalsPlan *np)
{
    np->recip[0] = 0.0f;
    for (int l = 1; l <= 3 * 255; l++)
        np->recip[l] = 1.0f / (float)l;
    small_table_fill(&np->small);
}

vpNormalsPlan *vp_normals_plan(vpContext *vpc, int scalar_field,
                               int grad_field, int norm_field, vpResult *err)
{
    vpNormalsPlan *np;
    field_offsets f;
    vpResult r;

    /* the checks of vpScanlineNormals, in its order */
    if ((r = vp_check_voxel_fields(vpc)) != VP_OK ||
        (r = check_fields(vpc, scalar_field, grad_field, norm_field, &f)) !=
            VP_OK) {
        *err = r;
        return NULL;
    }
    if ((np = vp_alloc(vpc, sizeof *np, "normals tables")) == NULL) {
        *err = vp_error(vpc, VPERROR_NO_MEMORY);
        return NULL;
    }
    np->f = f;
    plan_tables(np);
    *err = VP_OK;
    return np;
}

void vp_normals_plan_free(vpContext *vpc, vpNormalsPlan *np)
{
    vp_free(vpc, np);
}

void vp_normals_scanline(const vpNormalsPlan *np, const unsigned char *s,
                         const unsigned char *ym, const unsigned char *yp,
                         const unsigned char *zm, const unsigned char *zp,
                         int len, unsigned char *out, ptrdiff_t xstride)
{
    scanline(s, ym, yp, zm, zp, len, out, xstride, &np->f, np->recip,
             &np->small);
}

vpResult vpVolumeNormals(vpContext *vpc, unsigned char *scalar_data,
                         int length, int scalar_field, int gradient_field,
                         int normal_field)
{
    vpResult r;
    int xlen, ylen, zlen, y, z;
    size_t slice, done = 0, total;
    vpNormalsPlan np;
    vpProgress pg;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if ((r = vp_check_raw_volume(vpc)) != VP_OK)
        return r;
    xlen = vpc->xlen;
    ylen = vpc->ylen;
    zlen = vpc->zlen;
    if (length < 0 || (size_t)length != vp_voxel_count(xlen, ylen, zlen))
        return vp_error(vpc, VPERROR_BAD_SIZE);
    if ((r = check_fields(vpc, scalar_field, gradient_field, normal_field,
                          &np.f)) != VP_OK)
        return r;
    if (scalar_data == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);

    plan_tables(&np);
    slice = (size_t)xlen * (size_t)ylen;
    total = (size_t)ylen * (size_t)zlen;
    vp_progress_begin(vpc, &pg, total);
    for (z = 0; z < zlen; z++) {
        for (y = 0; y < ylen; y++) {
            size_t row = (size_t)z * slice + (size_t)y * (size_t)xlen;
            const unsigned char *s = scalar_data + row;
            int inner = (y > 0 && y < ylen - 1 && z > 0 && z < zlen - 1);
            unsigned char *out = (unsigned char *)vpc->raw_voxels +
                                 (ptrdiff_t)z * vpc->zstride +
                                 (ptrdiff_t)y * vpc->ystride;
            scanline(s, inner ? s - xlen : NULL, inner ? s + xlen : NULL,
                     inner ? s - slice : NULL, inner ? s + slice : NULL,
                     xlen, out, vpc->xstride, &np.f, np.recip, &np.small);
        }
        done += (size_t)ylen;
        vp_progress_update(&pg, done);
    }
    vp_progress_end(&pg);
    return VP_OK;
}
