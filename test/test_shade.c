/*
 * test_shade.c: lookup shaders, materials, lights, depth-cueing parameters
 * and the Phong shade table (src/shade.c).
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

#define NCODES (VP_NORM_MAX + 1)

/* Defaults (facts 4.12), x255. */
#define AMB (0.1 * 255.0)
#define DIFF (0.4 * 255.0)
#define SPEC (0.5 * 255.0)

static int near(double a, double b, double eps)
{
    return fabs(a - b) <= eps;
}

/* {short normal; uchar weight} voxels, both shading fields. */
static vpContext *shade_context(void)
{
    vpContext *vpc = vpCreateContext();

    assert_non_null(vpc);
    vpSetVolumeSize(vpc, 4, 4, 4);
    assert_int_equal(vpSetVoxelSize(vpc, 3, 2, 2, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    return vpc;
}

typedef struct {
    vpContext *vpc;
    float table[NCODES];
} gray_fixture;

static int setup_gray(void **state)
{
    gray_fixture *f = calloc(1, sizeof(*f));

    if (f == NULL)
        return -1;
    f->vpc = shade_context();
    if (vpSetLookupShader(f->vpc, 1, 1, 0, f->table, sizeof(f->table), 0,
                          NULL, 0) != VP_OK)
        return -1;
    *state = f;
    return 0;
}

static int teardown_gray(void **state)
{
    gray_fixture *f = *state;

    vpDestroyContext(f->vpc);
    free(f);
    return 0;
}

/* An independent Phong for one light (l, v unit; n unit), exterior side
 * given, factors clamped at zero: the rule of facts 4.9. */
static double phong(const double n[3], const double l[3], const double v[3],
                    double amb, double diff, double spec, double shiny,
                    int exterior)
{
    double h[3] = { l[0] + v[0], l[1] + v[1], l[2] + v[2] };
    double hl = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
    double nl = n[0] * l[0] + n[1] * l[1] + n[2] * l[2];
    double nh = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl;

    if (!exterior) {
        nl = -nl;
        nh = -nh;
    }
    return amb + diff * (nl > 0 ? nl : 0) +
           spec * pow(nh > 0 ? nh : 0, shiny);
}

/* ---------------------------------------------------------------------
 * vpShadeTable values.
 * ------------------------------------------------------------------- */

static void test_hand_values(void **state)
{
    gray_fixture *f = *state;
    const double k = 1.0 / sqrt(3.0);
    const double l[3] = { k, k, k }, v[3] = { 0, 0, 1 };
    int codes[5];
    const double normals[5][3] = {
        { 0, 0, 1 }, { 0, 0, -1 }, { 1, 0, 0 }, { -1, 0, 0 }, { 0, 1, 0 },
    };
    int i;

    codes[0] = 3962; codes[1] = 3963; codes[2] = 4050; codes[3] = 3874;
    codes[4] = 7922;
    assert_int_equal(vpShadeTable(f->vpc), VP_OK);

    /* worked by hand for n = (0,0,1), the default light and material:
     * n.l = 0.57735, h = norm(l + v), n.h = 1.57735/1.77615 = 0.888074,
     * 25.5 + 102*0.57735 + 127.5*0.888074^10 = 123.29 */
    assert_true(near(f->table[3962], 123.29, 0.01));
    /* n = (-1,0,0) faces away from the light: ambient only */
    assert_true(near(f->table[3874], AMB, 1e-4));
    /* n = (0,0,-1) is the interior side, lit by the reflected factors */
    assert_true(near(f->table[3963], 123.29, 0.01));

    for (i = 0; i < 5; i++) {
        int ext = normals[i][2] >= 0.0;
        double want = phong(normals[i], l, v, AMB, DIFF, SPEC, 10.0, ext);
        if (!near(f->table[codes[i]], want, 1e-3))
            print_error("code %d: %g, want %g\n", codes[i],
                        f->table[codes[i]], want);
        assert_true(near(f->table[codes[i]], want, 1e-3));
    }
    /* the zero normal: ambient only */
    assert_true(near(f->table[0], AMB, 1e-4));
    assert_true(near(f->table[1], AMB, 1e-4));
}

/* The viewer is on the -z side looking toward +z (smaller z in front), so
 * a surface facing the viewer has denser material behind it: its
 * gradient, the normal of the table, points to +z.  With the default
 * light it must be lit well above ambient, and more than the surface
 * facing the other way with the same light side. */
static void test_viewer_facing_surface_is_lit(void **state)
{
    gray_fixture *f = *state;
    int all_lit = 1, n;

    assert_int_equal(vpShadeTable(f->vpc), VP_OK);
    assert_true(f->table[3962] > AMB + 60.0);
    /* every normal with positive x, y and z components (toward the light
     * and the viewer) is lit by diffuse light */
    for (n = 2; n <= VP_NORM_MAX; n += 2) {
        double x, y, z;
        vpNormal(n, &x, &y, &z);
        if (x > 0.1 && y > 0.1 && z > 0.1 && f->table[n] < AMB + 10.0)
            all_lit = 0;
    }
    assert_true(all_lit);
}

static void test_full_table_matches_rule(void **state)
{
    gray_fixture *f = *state;
    const double k = 1.0 / sqrt(3.0);
    const double l[3] = { k, k, k }, v[3] = { 0, 0, 1 };
    int n, bad = 0;

    assert_int_equal(vpShadeTable(f->vpc), VP_OK);
    for (n = 2; n <= VP_NORM_MAX; n++) {
        double nv[3], want;
        vpNormal(n, &nv[0], &nv[1], &nv[2]);
        want = phong(nv, l, v, AMB, DIFF, SPEC, 10.0, nv[2] >= 0.0);
        if (!near(f->table[n], want, 1e-3))
            bad++;
        if (f->table[n] > 255.0f)
            bad++;
    }
    assert_int_equal(bad, 0);
}

static void test_light_follows_model(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double x, y, z;

    /* the light is set under MODEL = Ry(90): stored as MODEL * (0,0,1,1) */
    vpRotate(vpc, VP_Y_AXIS, 90.0);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 5),
                     VP_OK);
    assert_int_equal(vpGetLight(vpc, VP_LIGHT0, VP_DIRECTION, &x, &y, &z),
                     VP_OK);
    assert_true(near(x, -1, 1e-12) && near(y, 0, 1e-12) &&
                near(z, 0, 1e-12));

    /* shading under the same MODEL: in object space l = (0,0,1) and the
     * eye vector is Ry(90)^-1 (0,0,1) = (1,0,0); for n = (0,0,1):
     * n.v = 0 (exterior), n.l = 1, n.h = 0.7071, so 25.5 + 102 + 127.5/32 */
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], 25.5 + 102.0 + 127.5 / 32.0, 1e-3));
    /* n = (1,0,0) faces the viewer but not the light: n.h = 0.7071 */
    assert_true(near(f->table[4050], 25.5 + 127.5 / 32.0, 1e-3));

    /* the same light with MODEL reset: l = (-1,0,0) and v = (0,0,1) */
    vpIdentityMatrix(vpc);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], 25.5 + 127.5 / 32.0, 1e-3));
    assert_true(near(f->table[3874], 25.5 + 102.0 + 127.5 / 32.0, 1e-3));

    /* the VIEW matrix plays no part */
    vpCurrentMatrix(vpc, VP_VIEW);
    vpRotate(vpc, VP_X_AXIS, 40.0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], 25.5 + 127.5 / 32.0, 1e-3));
}

static void test_light_colour_and_extra_lights(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double r, g, b;
    float one_light;

    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 1),
                     VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    /* n = l = v = (0,0,1): everything at full strength */
    assert_true(near(f->table[3962], AMB + DIFF + SPEC, 1e-3));
    one_light = f->table[3962];

    /* a half-strength light (gray tables use the red component) */
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 0.5, 0.2, 0.1),
                     VP_OK);
    assert_int_equal(vpGetLight(vpc, VP_LIGHT0, VP_COLOR, &r, &g, &b),
                     VP_OK);
    assert_true(r == 0.5 && g == 0.2 && b == 0.1);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], AMB + 0.5 * (DIFF + SPEC), 1e-3));

    /* a second light adds its terms; a disabled one adds nothing */
    vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, 1, 1);
    vpSetLight(vpc, VP_LIGHT3, VP_DIRECTION, 0, 0, 1);
    vpSetLight(vpc, VP_LIGHT3, VP_COLOR, 0.25, 0.25, 0.25);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], one_light, 1e-3));
    vpEnable(vpc, VP_LIGHT3, 1);
    vpEnable(vpc, VP_CLAMP_SHADE_TABLE, 0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], AMB + 1.25 * (DIFF + SPEC), 1e-3));
}

static void test_clamping(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;

    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT,
                                   VP_BOTH_SIDES, 0.9, 0.9, 0.9), VP_OK);
    vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 1);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(f->table[3962] == 255.0f);
    assert_true(near(f->table[0], 0.9 * 255.0, 1e-3));

    vpEnable(vpc, VP_CLAMP_SHADE_TABLE, 0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(f->table[3962], 0.9 * 255 + DIFF + SPEC, 1e-3));
}

static void test_sides(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    const double k = 1.0 / sqrt(3.0);
    const double l[3] = { k, k, k }, v[3] = { 0, 0, 1 };
    const double back[3] = { -1, 0, 0 }, front[3] = { 0, 0, 1 };
    double both;

    /* a black interior shows which codes use the interior material */
    vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_INTERIOR, 0, 0, 0);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_INTERIOR, 0, 0, 0);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_INTERIOR, 0, 0, 0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(f->table[3963] == 0.0f);          /* n.v < 0: interior */
    assert_true(f->table[1] == 0.0f);             /* zero normal, interior */
    assert_true(near(f->table[0], AMB, 1e-4));
    assert_true(near(f->table[3962], 123.29, 0.01));

    /* reversed sides swap the materials */
    vpEnable(vpc, VP_REVERSE_SURFACE_SIDES, 1);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(f->table[3962] == 0.0f);
    assert_true(near(f->table[3963], 123.29, 0.01));
    vpEnable(vpc, VP_REVERSE_SURFACE_SIDES, 0);

    /* two-sided lighting: |n.l| and |n.h|, so a surface facing away from
     * the light is lit as if it faced it */
    vpEnable(vpc, VP_LIGHT_BOTH_SIDES, 1);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    /* n = (-1,0,0): |n.l| = k, |n.h| = k/|l + v| = k/sqrt(2 + 2k) */
    both = AMB + DIFF * k + SPEC * pow(k / sqrt(2.0 + 2.0 * k), 10.0);
    assert_true(near(f->table[3874], both, 1e-3));
    assert_true(f->table[3874] > AMB + 50.0);
    assert_true(near(f->table[3962], phong(front, l, v, AMB, DIFF, SPEC, 10,
                                           1), 1e-3));
    (void)back;
}

static void test_short_table(void **state)
{
    vpContext *vpc = shade_context();
    float table[102];

    (void)state;
    /* a colour field with a small maximum: only its rows are written */
    vpSetVoxelField(vpc, 0, 2, 0, 100);
    table[101] = -7.0f;
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, table,
                                       101 * sizeof(float), 0, NULL, 0),
                     VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(table[101] == -7.0f);
    assert_true(near(table[0], AMB, 1e-4));
    assert_true(table[100] >= AMB - 1e-4);
    vpDestroyContext(vpc);
}

/* 3 channels, 2 materials: layout table[n][material][channel]. */
static void test_rgb_materials_layout(void **state)
{
    vpContext *vpc = shade_context();
    float *table = calloc((size_t)NCODES * 2 * 3, sizeof(float));
    float weights[256 * 2];
    int m, c;

    (void)state;
    assert_non_null(table);
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, table,
                                       NCODES * 2 * 3 * sizeof(float), 1,
                                       weights, sizeof(weights)), VP_OK);
    /* material 1: ambient only, a distinct value per channel */
    vpSetMaterial(vpc, VP_MATERIAL1, VP_AMBIENT, VP_BOTH_SIDES, 0.1, 0.2,
                  0.3);
    vpSetMaterial(vpc, VP_MATERIAL1, VP_DIFFUSE, VP_BOTH_SIDES, 0, 0, 0);
    vpSetMaterial(vpc, VP_MATERIAL1, VP_SPECULAR, VP_BOTH_SIDES, 0, 0, 0);
    /* material 0: a red light on a white diffuse surface */
    vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, 0, 0, 0);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, 1, 1, 1);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, 0, 0, 0);
    vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 1);
    vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, 0, 0.5);
    assert_int_equal(vpShadeTable(vpc), VP_OK);

    for (m = 0; m < 2; m++)
        for (c = 0; c < 3; c++) {
            float got = table[(3962 * 2 + m) * 3 + c];
            double want = m == 1 ? 0.1 * (c + 1) * 255.0
                                 : (c == 0 ? 255.0 : c == 1 ? 0.0 : 127.5);
            assert_true(near(got, want, 1e-3));
        }
    /* code 0 (zero normal): ambient only, so material 0 is black */
    for (c = 0; c < 3; c++) {
        assert_true(table[(0 * 2 + 0) * 3 + c] == 0.0f);
        assert_true(near(table[(0 * 2 + 1) * 3 + c], 0.1 * (c + 1) * 255.0,
                         1e-3));
    }
    free(table);
    vpDestroyContext(vpc);
}

static void gray_callback(void *voxel, float *i, void *client)
{
    (void)voxel;
    (void)client;
    *i = 1.0f;
}

static void test_shade_table_checks(void **state)
{
    vpContext *vpc = shade_context();
    vpMatrix4 flat;
    float table[NCODES];
    long long t0;

    (void)state;
    /* the table must be exactly (max+1) entries */
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, table,
                                       sizeof(table) - 4, 0, NULL, 0), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VPERROR_BAD_SHADER);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SHADER);
    /* the colour field must be 2 bytes (field 1 is 1 byte) */
    vpSetLookupShader(vpc, 1, 1, 1, table, 256 * 4, 0, NULL, 0);
    assert_int_equal(vpShadeTable(vpc), VPERROR_BAD_SHADER);
    vpGetError(vpc);

    vpSetLookupShader(vpc, 1, 1, 0, table, sizeof(table), 0, NULL, 0);
    /* a singular MODEL: returned, not recorded */
    memset(flat, 0, sizeof(flat));
    vpSetMatrix(vpc, flat);
    assert_int_equal(vpShadeTable(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VP_OK);
    vpIdentityMatrix(vpc);

    /* the timer accumulates */
    vpClearTimer(vpc, VPTIMER_SHADE);
    t0 = vpc->timer_us[VPTIMER_SHADE];
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(vpc->timer_us[VPTIMER_SHADE] > t0);

    /* a callback shader has no table: OK, table untouched */
    table[3962] = -1.0f;
    assert_int_equal(vpSetCallback(vpc, VP_GRAY_SHADE_FUNC,
                                   (void *)gray_callback), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(table[3962] == -1.0f);
    vpDestroyContext(vpc);

    assert_int_equal(vpShadeTable(NULL), VPERROR_BAD_VALUE);
}

static void test_shadow_split(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    static float shadow[NCODES];

    vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 1);
    vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, 0.5, 0.5,
                  0.5);
    vpEnable(vpc, VP_SHADOW, 1);
    /* no shadow table */
    assert_int_equal(vpShadeTable(vpc), VPERROR_BAD_SIZE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_SIZE);

    vpc->shadow_color_table = shadow;
    vpc->shadow_color_table_size = sizeof(shadow);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    /* the shadow light's terms (102 + 127.5) go to the shadow table, the
     * ambient 127.5 stays; clamped so that the two stay within 255 */
    assert_true(near(f->table[3962], 127.5, 1e-4));
    assert_true(near(shadow[3962], 127.5, 1e-3));
    assert_true(shadow[0] == 0.0f);
    assert_true(near(f->table[0], 127.5, 1e-4));
    vpEnable(vpc, VP_CLAMP_SHADE_TABLE, 0);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_true(near(shadow[3962], DIFF + SPEC, 1e-3));
    assert_true(near(f->table[3962], 127.5, 1e-4));

    /* a disabled shadow light turns shadows off, silently */
    vpEnable(vpc, VP_LIGHT0, 0);
    vpc->shadow_color_table_size = 4;
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    assert_int_equal(vpc->enable_shadows, 0);
    assert_true(near(f->table[3962], 127.5, 1e-4));     /* no lights on */
    vpc->shadow_color_table = NULL;
}

/* ---------------------------------------------------------------------
 * vpSetLookupShader.
 * ------------------------------------------------------------------- */

static void test_lookup_shader(void **state)
{
    vpContext *vpc = shade_context();
    float table[16], weights[16];
    void *p = NULL;
    int i = 0;

    (void)state;
    assert_int_equal(vpSetLookupShader(vpc, 2, 1, 0, table, 64, 0, NULL, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 1, 0, 0, table, 64, 0, NULL, 0),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpGetError(vpc), VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpSetLookupShader(vpc, 1, VP_MAX_MATERIAL, 0, table,
                                       64, 0, weights, 64),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 2, table, 64, 0, NULL, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, -1, table, 64, 0, NULL, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, NULL, 64, 0, NULL, 0),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, table, 0, 0, NULL, 0),
                     VPERROR_BAD_VALUE);
    /* several materials need the weights */
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, table, 64, 1, NULL, 64),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, table, 64, 9, weights,
                                       64), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, table, 64, 1, weights,
                                       0), VPERROR_BAD_VALUE);
    vpGetError(vpc);
    assert_int_equal(vpSetLookupShader(NULL, 1, 1, 0, table, 64, 0, NULL, 0),
                     VPERROR_BAD_VALUE);

    /* a good call: the pointers are kept, the tables are not copied */
    assert_int_equal(vpSetLookupShader(vpc, 3, 2, 0, table, 64, 1, weights,
                                       32), VP_OK);
    assert_int_equal(vpGetp(vpc, VP_SHADE_COLOR_TABLE, &p), VP_OK);
    assert_ptr_equal(p, table);
    assert_int_equal(vpGetp(vpc, VP_SHADE_WEIGHT_TABLE, &p), VP_OK);
    assert_ptr_equal(p, weights);
    vpGeti(vpc, VP_COLOR_CHANNELS, &i);
    assert_int_equal(i, 3);
    vpGeti(vpc, VP_MATERIAL_COUNT, &i);
    assert_int_equal(i, 2);
    vpGeti(vpc, VP_SHADE_COLOR_SIZE, &i);
    assert_int_equal(i, 64);
    vpGeti(vpc, VP_SHADE_WEIGHT_FIELD, &i);
    assert_int_equal(i, 1);
    assert_int_equal(vpc->shading_mode, VP_SHADE_LOOKUP);
    vpDestroyContext(vpc);
}

/* ---------------------------------------------------------------------
 * Materials and lights.
 * ------------------------------------------------------------------- */

static void test_material_round_trip(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double r, g, b;

    /* defaults */
    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_INTERIOR, &r, &g, &b), VP_OK);
    assert_true(near(r, 0.4, 1e-12) && near(g, 0.4, 1e-12) &&
                near(b, 0.4, 1e-12));
    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                   VP_EXTERIOR, &r, NULL, NULL), VP_OK);
    assert_true(r == 10.0);

    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR,
                                   VP_EXTERIOR, 0.25, 0.5, 2.0), VP_OK);
    /* stored x255 */
    assert_true(near(vpc->matl_props[0][VP_SIDE_EXTERIOR][VP_MP_SPEC_R],
                     0.25 * 255, 1e-9));
    assert_true(near(vpc->matl_props[0][VP_SIDE_EXTERIOR][VP_MP_SPEC_B],
                     2.0 * 255, 1e-9));
    vpGetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_EXTERIOR, &r, &g, &b);
    assert_true(near(r, 0.25, 1e-12) && near(g, 0.5, 1e-12) &&
                near(b, 2.0, 1e-12));
    /* the interior side is untouched */
    vpGetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_INTERIOR, &r, &g, &b);
    assert_true(near(r, 0.5, 1e-12));

    /* shininess is not scaled, and both sides get it */
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                   VP_BOTH_SIDES, 33.0, 0, 0), VP_OK);
    assert_true(vpc->matl_props[0][VP_SIDE_INTERIOR][VP_MP_SHINY] == 33.0);
    vpGetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_INTERIOR, &r, &g, &b);
    assert_true(r == 33.0);
}

static void test_material_errors(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double r, g, b;

    /* one material so far: MATERIAL1 does not exist yet */
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL1, VP_AMBIENT,
                                   VP_BOTH_SIDES, 1, 1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMaterial(vpc, 0, VP_AMBIENT, VP_BOTH_SIDES, 1, 1,
                                   1), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, 0, 1, 1, 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);  /* first kept */
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, 4, 1, 1, 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_COLOR,
                                   VP_BOTH_SIDES, 1, 1, 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 1, -0.1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 1, 1, NAN),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                   VP_BOTH_SIDES, INFINITY, 0, 0),
                     VPERROR_BAD_VALUE);
    vpGetError(vpc);
    /* nothing changed */
    vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_EXTERIOR, &r, &g, &b);
    assert_true(near(r, 0.4, 1e-12) && near(b, 0.4, 1e-12));

    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, &r, &g, &b),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL2, VP_DIFFUSE,
                                   VP_EXTERIOR, &r, &g, &b),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, 1234, VP_EXTERIOR, &r,
                                   &g, &b), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_EXTERIOR, &r, NULL, &b),
                     VPERROR_BAD_VALUE);
    vpGetError(vpc);
    assert_int_equal(vpSetMaterial(NULL, VP_MATERIAL0, VP_AMBIENT,
                                   VP_BOTH_SIDES, 1, 1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetMaterial(NULL, VP_MATERIAL0, VP_AMBIENT,
                                   VP_EXTERIOR, &r, &g, &b),
                     VPERROR_BAD_VALUE);
}

static void test_light_set_get(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double x, y, z;

    /* the default direction */
    assert_int_equal(vpGetLight(vpc, VP_LIGHT5, VP_DIRECTION, &x, &y, &z),
                     VP_OK);
    assert_true(near(x, 0.57735, 1e-12) && near(y, 0.57735, 1e-12) &&
                near(z, 0.57735, 1e-12));
    assert_true(vpc->light_vector[5][3] == 1.0);

    /* normalized; w = 1; a translation in MODEL moves it (a point) */
    assert_int_equal(vpSetLight(vpc, VP_LIGHT2, VP_DIRECTION, 3, 0, 4),
                     VP_OK);
    vpGetLight(vpc, VP_LIGHT2, VP_DIRECTION, &x, &y, &z);
    assert_true(near(x, 0.6, 1e-12) && near(y, 0, 0) && near(z, 0.8, 1e-12));
    assert_true(vpc->light_vector[2][3] == 1.0);
    vpTranslate(vpc, 1, 0, 0);
    vpSetLight(vpc, VP_LIGHT2, VP_DIRECTION, 0, 0, 2);
    vpGetLight(vpc, VP_LIGHT2, VP_DIRECTION, &x, &y, &z);
    assert_true(near(x, 1, 1e-12) && near(y, 0, 0) && near(z, 1, 1e-12));
    /* the current matrix does not matter: MODEL does */
    vpIdentityMatrix(vpc);
    vpCurrentMatrix(vpc, VP_VIEW);
    vpScale(vpc, 5, 5, 5);
    vpSetLight(vpc, VP_LIGHT2, VP_DIRECTION, 0, 0, 2);
    vpGetLight(vpc, VP_LIGHT2, VP_DIRECTION, &x, &y, &z);
    assert_true(near(x, 0, 0) && near(z, 1, 1e-12));
}

static void test_light_errors(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double x, y, z;

    assert_int_equal(vpSetLight(vpc, VP_LIGHT5 + 1, VP_COLOR, 1, 1, 1),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpGetError(vpc), VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpSetLight(vpc, 0, VP_COLOR, 1, 1, 1),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 0),
                     VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpGetError(vpc), VP_OK);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0, 0, 0),
                     VPERROR_SINGULAR);
    assert_int_equal(vpGetError(vpc), VPERROR_SINGULAR);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.01, 1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, -0.01, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, NAN, 0, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_AMBIENT, 1, 1, 1),
                     VPERROR_BAD_OPTION);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpGetLight(vpc, VP_LIGHT0 - 1, VP_COLOR, &x, &y, &z),
                     VPERROR_LIMIT_EXCEEDED);
    assert_int_equal(vpGetLight(vpc, VP_LIGHT0, VP_SHINYNESS, &x, &y, &z),
                     VPERROR_BAD_OPTION);
    vpGetError(vpc);
    /* nothing changed */
    vpGetLight(vpc, VP_LIGHT0, VP_DIRECTION, &x, &y, &z);
    assert_true(near(x, 0.57735, 1e-12));
    vpGetLight(vpc, VP_LIGHT0, VP_COLOR, &x, &y, &z);
    assert_true(x == 1.0 && y == 1.0 && z == 1.0);
    assert_int_equal(vpSetLight(NULL, VP_LIGHT0, VP_COLOR, 1, 1, 1),
                     VPERROR_BAD_VALUE);
    assert_int_equal(vpGetLight(NULL, VP_LIGHT0, VP_COLOR, &x, &y, &z),
                     VPERROR_BAD_VALUE);
}

/* ---------------------------------------------------------------------
 * Depth cueing parameters.
 * ------------------------------------------------------------------- */

static void test_depth_cueing(void **state)
{
    gray_fixture *f = *state;
    vpContext *vpc = f->vpc;
    double d;

    vpc->dc_table = vp_alloc(vpc, 16 * sizeof(float), "test dc table");
    assert_non_null(vpc->dc_table);
    vpc->dc_table_len = 16;
    assert_int_equal(vpSetDepthCueing(vpc, 1.4, 1.5), VP_OK);
    assert_null(vpc->dc_table);
    assert_int_equal(vpc->dc_table_len, 0);
    vpGetd(vpc, VP_DEPTH_CUE_FRONT, &d);
    assert_true(d == 1.4);
    vpGetd(vpc, VP_DEPTH_CUE_DENSITY, &d);
    assert_true(d == 1.5);
    /* density is not checked; a negative one brightens with depth */
    assert_int_equal(vpSetDepthCueing(vpc, 2.0, -0.5), VP_OK);

    assert_int_equal(vpSetDepthCueing(vpc, 0.0, 1.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpGetError(vpc), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetDepthCueing(vpc, -1.0, 1.0), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetDepthCueing(vpc, 1.0, NAN), VPERROR_BAD_VALUE);
    assert_int_equal(vpSetDepthCueing(vpc, INFINITY, 1.0), VPERROR_BAD_VALUE);
    vpGetError(vpc);
    vpGetd(vpc, VP_DEPTH_CUE_FRONT, &d);
    assert_true(d == 2.0);
    assert_int_equal(vpSetDepthCueing(NULL, 1.0, 1.0), VPERROR_BAD_VALUE);
}

#define GRAY(t) cmocka_unit_test_setup_teardown(t, setup_gray, teardown_gray)

int main(void)
{
    const struct CMUnitTest tests[] = {
        GRAY(test_hand_values),
        GRAY(test_viewer_facing_surface_is_lit),
        GRAY(test_full_table_matches_rule),
        GRAY(test_light_follows_model),
        GRAY(test_light_colour_and_extra_lights),
        GRAY(test_clamping),
        GRAY(test_sides),
        cmocka_unit_test(test_short_table),
        cmocka_unit_test(test_rgb_materials_layout),
        cmocka_unit_test(test_shade_table_checks),
        GRAY(test_shadow_split),
        cmocka_unit_test(test_lookup_shader),
        GRAY(test_material_round_trip),
        GRAY(test_material_errors),
        GRAY(test_light_set_get),
        GRAY(test_light_errors),
        GRAY(test_depth_cueing),
    };

    return cmocka_run_group_tests(tests, NULL, NULL);
}
