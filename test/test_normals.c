/*
 * test_normals.c: the 13-bit normal encoding and the scalar, gradient and
 * normal fields computed from 8-bit scalars (src/normals.c).
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "volpack.h"
#include "vp_internal.h"
#include "testutil.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

static double rnd(unsigned *state)
{
    *state = *state * 1103515245u + 12345u;
    return ((*state >> 8) & 0xFFFFFF) / (double)0x1000000 * 2.0 - 1.0;
}

static unsigned get_u16(const unsigned char *p)
{
    uint16_t v;
    memcpy(&v, p, sizeof(v));
    return v;
}

/* ---------------------------------------------------------------------
 * Encoding and decoding.
 * ------------------------------------------------------------------- */

static void test_measured_indices(void **state)
{
    (void)state;
    /* facts 4.10, measured on VolPack */
    assert_int_equal(vpNormalIndex(0, 0, 1), 3962);
    assert_int_equal(vpNormalIndex(0, 0, -1), 3963);
    assert_int_equal(vpNormalIndex(1, 0, 0), 4050);
    assert_int_equal(vpNormalIndex(0, 1, 0), 7922);
    assert_int_equal(vpNormalIndex(0, -1, 0), 2);
    /* the largest code: the top row with z < 0 */
    assert_int_equal(vpNormalIndex(0, 1, -1e-9), VP_NORM_MAX);
    assert_int_equal(vpNormalIndex(-1, 0, 0), 3962 - 88);
    /* the index does not depend on the length */
    assert_int_equal(vpNormalIndex(0, 0, 17), 3962);
    /* no direction: the zero-normal code */
    assert_int_equal(vpNormalIndex(0, 0, 0), 0);
    assert_int_equal(vpNormalIndex(NAN, 0, 1), 0);
}

static void test_all_codes_round_trip(void **state)
{
    int n, seen_even = 0, seen_odd = 0;

    (void)state;
    for (n = 2; n <= VP_NORM_MAX; n++) {
        double x, y, z;
        int back;
        assert_int_equal(vpNormal(n, &x, &y, &z), VP_OK);
        assert_true(fabs(x * x + y * y + z * z - 1.0) < 1e-12);
        /* even codes are the z >= 0 half, odd codes z <= 0 */
        if (n & 1) {
            assert_true(z <= 0.0);
            seen_odd++;
        } else {
            assert_true(z >= 0.0);
            seen_even++;
        }
        back = vpNormalIndex(x, y, z);
        /* on the equator both codes of a point decode to one vector */
        if ((n & 1) && z == 0.0)
            assert_int_equal(back, n - 1);
        else
            assert_int_equal(back, n);
    }
    assert_int_equal(seen_even, 3961);
    assert_int_equal(seen_odd, 3961);
}

static void test_random_round_trip(void **state)
{
    unsigned seed = 2024;
    double worst = 0.0, sum = 0.0;
    const int count = 50000;
    int i;

    (void)state;
    for (i = 0; i < count; i++) {
        double v[3], len2, len, x, y, z, d, ang;
        int n;
        do {
            v[0] = rnd(&seed);
            v[1] = rnd(&seed);
            v[2] = rnd(&seed);
            len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        } while (len2 > 1.0 || len2 < 1e-4);
        len = sqrt(len2);
        v[0] /= len; v[1] /= len; v[2] /= len;
        n = vpNormalIndex(v[0], v[1], v[2]);
        assert_true(n >= 2 && n <= VP_NORM_MAX);
        assert_int_equal(n & 1, v[2] < 0.0);
        assert_int_equal(vpNormal(n, &x, &y, &z), VP_OK);
        d = x * v[0] + y * v[1] + z * v[2];
        ang = acos(d > 1.0 ? 1.0 : d) * 180.0 / M_PI;
        if (ang > worst)
            worst = ang;
        sum += ang;
    }
    /* 44 subdivisions: the grid is about 2.3 degrees apart at worst */
    assert_true(worst < 3.0);
    assert_true(sum / count < 1.2);
}

static void test_normal_errors(void **state)
{
    double x = 5, y = 5, z = 5;

    (void)state;
    assert_int_equal(vpNormal(-1, &x, &y, &z), VPERROR_BAD_VALUE);
    assert_int_equal(vpNormal(VP_NORM_MAX + 1, &x, &y, &z),
                     VPERROR_BAD_VALUE);
    assert_true(x == 5 && y == 5 && z == 5);
    assert_int_equal(vpNormal(3962, NULL, &y, &z), VPERROR_BAD_VALUE);
    /* codes 0 and 1 are the zero normal */
    assert_int_equal(vpNormal(0, &x, &y, &z), VP_OK);
    assert_true(x == 0 && y == 0 && z == 0);
    assert_int_equal(vpNormal(1, &x, &y, &z), VP_OK);
    assert_true(x == 0 && y == 0 && z == 0);
}

/* ---------------------------------------------------------------------
 * Gradients.
 * ------------------------------------------------------------------- */

/* A context with {short normal; uchar scalar; uchar gradient} voxels. */
static vpContext *voxel_context(int x, int y, int z, unsigned char *vox,
                                int xs, int ys, int zs)
{
    vpContext *vpc = vpCreateContext();

    assert_non_null(vpc);
    vpSetVolumeSize(vpc, x, y, z);
    assert_int_equal(vpSetVoxelSize(vpc, 4, 3, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    if (vox != NULL)
        vpSetRawVoxels(vpc, vox, 4 * x * y * z, xs, ys, zs);
    return vpc;
}

/* Sets minus/plus so that plus - minus = g, within 0..255 (|g| <= 155). */
static void pair(int g, unsigned char *minus, unsigned char *plus)
{
    *minus = (unsigned char)(g < 0 ? 100 - g : 100);
    *plus = (unsigned char)(g < 0 ? 100 : 100 + g);
}

/* Computes the fields of the voxel at x = 1 of a 3-voxel scanline whose
 * neighbours give the gradient (gx,gy,gz); |g| components <= 155. */
static void one_gradient(vpContext *vpc, int gx, int gy, int gz,
                         unsigned *grad, unsigned *norm)
{
    unsigned char s[3] = { 100, 100, 100 }, ym[3] = { 100, 100, 100 };
    unsigned char yp[3] = { 100, 100, 100 }, zm[3] = { 100, 100, 100 };
    unsigned char zp[3] = { 100, 100, 100 };
    unsigned char out[12];

    pair(gx, &s[0], &s[2]);
    pair(gy, &ym[1], &yp[1]);
    pair(gz, &zm[1], &zp[1]);
    memset(out, 0xEE, sizeof(out));
    assert_int_equal(vpScanlineNormals(vpc, 3, s, ym, yp, zm, zp, out, 1, 2,
                                       0), VP_OK);
    *norm = get_u16(out + 4);
    *grad = out[4 + 3];
    assert_int_equal(out[4 + 2], 100);
    /* the scanline ends are boundary voxels */
    assert_int_equal(get_u16(out), 0);
    assert_int_equal(out[3], 0);
    assert_int_equal(get_u16(out + 8), 0);
    assert_int_equal(out[11], 0);
}

static void test_gradient_rounding(void **state)
{
    vpContext *vpc = voxel_context(3, 1, 1, NULL, 0, 0, 0);
    unsigned g, n;

    (void)state;
    /* |g|/2 = 0.5, 1.5, 2.5, 2: VolPack rounds to nearest, ties to even
     * (its brainsmall.rv shows this, although truncation would be the
     * obvious reading of its code) */
    one_gradient(vpc, 1, 0, 0, &g, &n);
    assert_int_equal(g, 0);
    assert_int_equal(n, 4050);
    one_gradient(vpc, 3, 0, 0, &g, &n);
    assert_int_equal(g, 2);
    one_gradient(vpc, 5, 0, 0, &g, &n);
    assert_int_equal(g, 2);
    one_gradient(vpc, 0, -4, 0, &g, &n);
    assert_int_equal(g, 2);
    assert_int_equal(n, 2);
    one_gradient(vpc, 0, 0, -150, &g, &n);
    assert_int_equal(g, 75);
    assert_int_equal(n, 3963);
    /* |g| = sqrt(3*150^2)/2 = 129.9 */
    one_gradient(vpc, 150, -150, 150, &g, &n);
    assert_int_equal(g, 130);
    vpDestroyContext(vpc);
}

static void test_codes_from_volpack_file(void **state)
{
    /* (gradient, code) pairs read from VolPack's own brainsmall.rv; most
     * are projections that land exactly on a half-integer, where only
     * VolPack's arithmetic (normalize, then rint(n * 44/L1)) decides */
    static const int cases[][4] = {
        { -3, -3, 2, 1594 },  { -3, -2, -3, 2215 }, { -2, 3, -3, 6277 },
        { 2, 3, -3, 6321 },   { -2, -3, -3, 1605 }, { -3, 3, 2, 6266 },
        { 8, 5, 51, 4488 },   { -18, -9, 45, 2944 }, { 2, 1, -5, 4981 },
        { 1, 2, -5, 5691 },   { -1, -2, -5, 2235 }, { -1, 2, -5, 5667 },
        { -81, -7, 0, 3366 }, { 1, -5, -2, 559 },   { 4, 3, 1, 6342 },
        { 2, 2, 0, 6954 },    { 1, 3, 1, 7256 },    { 1, 1, -1, 6213 },
        { -1, 2, 0, 7412 },   { 2, 0, -1, 4021 },
    };
    vpContext *vpc = voxel_context(3, 1, 1, NULL, 0, 0, 0);
    size_t i;

    (void)state;
    for (i = 0; i < sizeof(cases) / sizeof(cases[0]); i++) {
        unsigned g, n;
        double len;
        one_gradient(vpc, cases[i][0], cases[i][1], cases[i][2], &g, &n);
        if ((int)n != cases[i][3])
            print_error("g=(%d,%d,%d): %u, want %d\n", cases[i][0],
                        cases[i][1], cases[i][2], n, cases[i][3]);
        assert_int_equal(n, cases[i][3]);
        /* vpNormalIndex on the normalized gradient agrees */
        len = sqrt((double)(cases[i][0] * cases[i][0] +
                            cases[i][1] * cases[i][1] +
                            cases[i][2] * cases[i][2]));
        assert_int_equal(vpNormalIndex(cases[i][0] / len, cases[i][1] / len,
                                       cases[i][2] / len), cases[i][3]);
    }
    vpDestroyContext(vpc);
}

/* All integer gradients in a cube: the fast path equals the reference
 * (normalize, then vpNormalIndex) everywhere, ties included. */
static void test_fast_path_matches_reference(void **state)
{
    vpContext *vpc = voxel_context(3, 1, 1, NULL, 0, 0, 0);
    int gx, gy, gz, bad = 0;

    (void)state;
    for (gx = -20; gx <= 20; gx++)
        for (gy = -20; gy <= 20; gy++)
            for (gz = -20; gz <= 20; gz++) {
                unsigned g, n;
                double len = sqrt((double)(gx * gx + gy * gy + gz * gz));
                int want = len > 0 ? vpNormalIndex(gx / len, gy / len,
                                                   gz / len) : 0;
                int wantg = (int)rint(0.5 * len);
                one_gradient(vpc, gx, gy, gz, &g, &n);
                bad += ((int)n != want) + ((int)g != wantg);
            }
    assert_int_equal(bad, 0);
    vpDestroyContext(vpc);
}

/* s = 2x + 3y + 5z: interior gradient (4, 6, 10), |g|/2 = 6.16 */
static unsigned char ramp(int x, int y, int z)
{
    return (unsigned char)(2 * x + 3 * y + 5 * z);
}

static void check_ramp(const unsigned char *vox, int X, int Y, int Z,
                       int xs, int ys, int zs)
{
    const double len = sqrt(16.0 + 36.0 + 100.0);
    const int code = vpNormalIndex(4 / len, 6 / len, 10 / len);
    int x, y, z;

    assert_int_equal(code, vpNormalIndex(2, 3, 5));
    for (z = 0; z < Z; z++)
        for (y = 0; y < Y; y++)
            for (x = 0; x < X; x++) {
                const unsigned char *v = vox + x * xs + y * ys + z * zs;
                int edge = x == 0 || y == 0 || z == 0 || x == X - 1 ||
                           y == Y - 1 || z == Z - 1;
                assert_int_equal(v[2], ramp(x, y, z));
                assert_int_equal(v[3], edge ? 0 : 6);
                assert_int_equal(get_u16(v), edge ? 0 : (unsigned)code);
            }
}

static void test_volume_ramp(void **state)
{
    enum { X = 6, Y = 5, Z = 4 };
    unsigned char scal[X * Y * Z], vox[4 * X * Y * Z];
    vpContext *vpc;
    int x, y, z;

    (void)state;
    for (z = 0; z < Z; z++)
        for (y = 0; y < Y; y++)
            for (x = 0; x < X; x++)
                scal[x + X * (y + Y * z)] = ramp(x, y, z);

    memset(vox, 0xCD, sizeof(vox));
    vpc = voxel_context(X, Y, Z, vox, 4, 4 * X, 4 * X * Y);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0), VP_OK);
    check_ramp(vox, X, Y, Z, 4, 4 * X, 4 * X * Y);
    vpDestroyContext(vpc);

    /* a transposed layout (z fastest): results follow the strides */
    memset(vox, 0xCD, sizeof(vox));
    vpc = voxel_context(X, Y, Z, vox, 4 * Z * Y, 4 * Z, 4);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0), VP_OK);
    check_ramp(vox, X, Y, Z, 4 * Z * Y, 4 * Z, 4);
    vpDestroyContext(vpc);
}

/* vpVolumeNormals (with its lookup tables) against the reference rule on
 * noisy volumes of small and of large gradients. */
static void test_volume_random_matches_reference(void **state)
{
    enum { X = 24, Y = 20, Z = 16, N = X * Y * Z };
    static unsigned char scal[N], vox[4 * N];
    unsigned seed = 77;
    int amp, x, y, z, bad = 0;

    (void)state;
    for (amp = 8; amp <= 256; amp *= 2) {
        vpContext *vpc = voxel_context(X, Y, Z, vox, 4, 4 * X, 4 * X * Y);
        for (x = 0; x < N; x++) {
            int v = (int)((rnd(&seed) + 1.0) * 0.5 * amp);
            scal[x] = (unsigned char)(v > 255 ? 255 : v);
        }
        assert_int_equal(vpVolumeNormals(vpc, scal, N, 1, 2, 0), VP_OK);
        for (z = 1; z < Z - 1; z++)
            for (y = 1; y < Y - 1; y++)
                for (x = 1; x < X - 1; x++) {
                    int i = x + X * (y + Y * z);
                    int gx = scal[i + 1] - scal[i - 1];
                    int gy = scal[i + X] - scal[i - X];
                    int gz = scal[i + X * Y] - scal[i - X * Y];
                    double len = sqrt((double)(gx * gx + gy * gy + gz * gz));
                    int code = len > 0 ? vpNormalIndex(gx / len, gy / len,
                                                       gz / len) : 0;
                    bad += (int)get_u16(vox + 4 * i) != code;
                    bad += vox[4 * i + 3] != (int)rint(0.5 * len);
                }
        vpDestroyContext(vpc);
    }
    assert_int_equal(bad, 0);
}

static void test_skip_fields(void **state)
{
    enum { X = 5, Y = 4, Z = 3 };
    unsigned char scal[X * Y * Z], vox[4 * X * Y * Z];
    vpContext *vpc;
    int i;

    (void)state;
    for (i = 0; i < X * Y * Z; i++)
        scal[i] = (unsigned char)(i * 7);
    memset(vox, 0xAB, sizeof(vox));
    vpc = voxel_context(X, Y, Z, vox, 4, 4 * X, 4 * X * Y);
    /* only the gradient: normal and scalar bytes untouched */
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, VP_SKIP_FIELD, 2,
                                     VP_SKIP_FIELD), VP_OK);
    for (i = 0; i < X * Y * Z; i++) {
        assert_int_equal(vox[4 * i], 0xAB);
        assert_int_equal(vox[4 * i + 1], 0xAB);
        assert_int_equal(vox[4 * i + 2], 0xAB);
    }
    assert_int_equal(vox[4 * 0 + 3], 0);          /* a boundary voxel */
    /* only the scalar */
    memset(vox, 0xAB, sizeof(vox));
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, VP_SKIP_FIELD,
                                     VP_SKIP_FIELD), VP_OK);
    for (i = 0; i < X * Y * Z; i++) {
        assert_int_equal(vox[4 * i + 2], scal[i]);
        assert_int_equal(vox[4 * i + 3], 0xAB);
        assert_int_equal(get_u16(vox + 4 * i), 0xABAB);
    }
    vpDestroyContext(vpc);
}

static void test_scanline_boundaries(void **state)
{
    vpContext *vpc = voxel_context(4, 1, 1, NULL, 0, 0, 0);
    unsigned char s[4] = { 10, 50, 90, 130 }, n0[4] = { 0, 0, 0, 0 };
    unsigned char n1[4] = { 40, 40, 40, 40 }, out[16];
    int x;

    (void)state;
    /* a NULL neighbour row makes the whole scanline boundary */
    memset(out, 0xEE, sizeof(out));
    assert_int_equal(vpScanlineNormals(vpc, 4, s, n0, n1, NULL, n1, out, 1,
                                       2, 0), VP_OK);
    for (x = 0; x < 4; x++) {
        assert_int_equal(out[4 * x + 2], s[x]);
        assert_int_equal(out[4 * x + 3], 0);
        assert_int_equal(get_u16(out + 4 * x), 0);
    }
    /* with all neighbours, inner voxels get gradients (80, 40, 40) */
    assert_int_equal(vpScanlineNormals(vpc, 4, s, n0, n1, n0, n1, out, 1,
                                       2, 0), VP_OK);
    assert_int_equal(out[4 * 1 + 3], (int)rint(0.5 * sqrt(6400.0 + 3200)));
    assert_int_equal(get_u16(out + 4), vpNormalIndex(2, 1, 1));
    assert_int_equal(out[4 * 0 + 3], 0);
    assert_int_equal(out[4 * 3 + 3], 0);
    /* a flat neighbourhood: zero gradient, zero normal */
    assert_int_equal(vpScanlineNormals(vpc, 4, n1, n1, n1, n1, n1, out, 1,
                                       2, 0), VP_OK);
    assert_int_equal(out[4 * 1 + 3], 0);
    assert_int_equal(get_u16(out + 4), 0);
    vpDestroyContext(vpc);
}

static void test_thin_volume_is_all_boundary(void **state)
{
    enum { X = 5, Y = 2, Z = 4 };
    unsigned char scal[X * Y * Z], vox[4 * X * Y * Z];
    vpContext *vpc;
    int i;

    (void)state;
    for (i = 0; i < X * Y * Z; i++)
        scal[i] = (unsigned char)(i * 13);
    vpc = voxel_context(X, Y, Z, vox, 4, 4 * X, 4 * X * Y);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0), VP_OK);
    for (i = 0; i < X * Y * Z; i++) {
        assert_int_equal(vox[4 * i + 3], 0);
        assert_int_equal(get_u16(vox + 4 * i), 0);
    }
    vpDestroyContext(vpc);
}

static void test_errors(void **state)
{
    enum { X = 4, Y = 4, Z = 4 };
    unsigned char scal[X * Y * Z], vox[4 * X * Y * Z], out[16];
    vpContext *vpc;

    (void)state;
    memset(scal, 1, sizeof(scal));
    assert_int_equal(vpVolumeNormals(NULL, scal, X * Y * Z, 1, 2, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpScanlineNormals(NULL, 4, scal, scal, scal, scal, scal,
                                       out, 1, 2, 0), VPERROR_BAD_VALUE);

    /* no voxel layout at all */
    vpc = vpCreateContext();
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0),
                     VPERROR_BAD_VOXEL);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOXEL);
    assert_int_equal(vpScanlineNormals(vpc, 4, scal, scal, scal, scal, scal,
                                       out, 1, 2, 0), VPERROR_BAD_VOXEL);
    vpDestroyContext(vpc);

    /* a layout but no voxel array */
    vpc = voxel_context(X, Y, Z, NULL, 0, 0, 0);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0),
                     VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VOLUME);
    vpSetRawVoxels(vpc, vox, sizeof(vox), 4, 4 * X, 4 * X * Y);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z - 1, 1, 2, 0),
                     VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SIZE);
    /* wrong field sizes: scalar must be 1 byte, normal 2, gradient 1 */
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 0, 2, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 0, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 1),
                     VPERROR_BAD_VALUE);
    /* field numbers out of range */
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 3, 2, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, -5, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpScanlineNormals(vpc, 4, scal, scal, scal, scal, scal,
                                       out, 1, 2, 7), VPERROR_BAD_VALUE);
    assert_int_equal(vpScanlineNormals(vpc, 4, NULL, scal, scal, scal, scal,
                                       out, 1, 2, 0), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VP_OK);
    /* and a good call after all that */
    assert_int_equal(vpVolumeNormals(vpc, scal, X * Y * Z, 1, 2, 0), VP_OK);
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * The real thing: VolPack's makevolume output for brainsmall.
 * ------------------------------------------------------------------- */

/* <data folder>/<rel>, opened for reading; the test fails when it cannot
 * be opened. */
static FILE *open_data(const char *rel)
{
    char path[4096];
    FILE *f;

    snprintf(path, sizeof(path), "%s/%s", tu_data_dir(), rel);
    if ((f = fopen(path, "rb")) == NULL)
        fail_msg("cannot open %s (\"make check\" makes it)", path);
    return f;
}

static void test_brainsmall_matches_volpack(void **state)
{
    enum { X = 128, Y = 128, Z = 84, N = X * Y * Z };
    FILE *den = open_data("brainsmall.den");
    FILE *rv = open_data("volpack-files/brainsmall.rv");
    unsigned char *scal = NULL, *want = NULL, *vox = NULL;
    vpContext *vpc;
    long diff = 0;
    size_t i;

    (void)state;
    scal = malloc(N);
    want = malloc(4 * (size_t)N);
    vox = malloc(4 * (size_t)N);
    assert_non_null(scal);
    assert_non_null(want);
    assert_non_null(vox);
    /* .den: 62-byte header; .rv: 80-byte header for 3 fields */
    assert_int_equal(fseek(den, 62, SEEK_SET), 0);
    assert_int_equal(fread(scal, 1, N, den), N);
    assert_int_equal(fseek(rv, 80, SEEK_SET), 0);
    assert_int_equal(fread(want, 1, 4 * (size_t)N, rv), 4 * (size_t)N);
    fclose(den);
    fclose(rv);

    memset(vox, 0, 4 * (size_t)N);
    vpc = voxel_context(X, Y, Z, vox, 4, 4 * X, 4 * X * Y);
    assert_int_equal(vpVolumeNormals(vpc, scal, N, 1, 2, 0), VP_OK);
    for (i = 0; i < 4 * (size_t)N; i++)
        diff += vox[i] != want[i];
    if (diff != 0)
        print_error("%ld bytes differ from VolPack's brainsmall.rv\n", diff);
    assert_int_equal(diff, 0);
    vpDestroyContext(vpc);
    free(scal);
    free(want);
    free(vox);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_measured_indices),
        cmocka_unit_test(test_all_codes_round_trip),
        cmocka_unit_test(test_random_round_trip),
        cmocka_unit_test(test_normal_errors),
        cmocka_unit_test(test_gradient_rounding),
        cmocka_unit_test(test_codes_from_volpack_file),
        cmocka_unit_test(test_fast_path_matches_reference),
        cmocka_unit_test(test_volume_ramp),
        cmocka_unit_test(test_volume_random_matches_reference),
        cmocka_unit_test(test_skip_fields),
        cmocka_unit_test(test_scanline_boundaries),
        cmocka_unit_test(test_thin_volume_is_all_boundary),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_brainsmall_matches_volpack),
    };

    return cmocka_run_group_tests(tests, NULL, NULL);
}
