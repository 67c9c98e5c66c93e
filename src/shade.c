/*
 * shade.c: lookup-table shading (materials, lights, depth-cueing
 * parameters) and vpShadeTable, which fills the application's colour table
 * with Phong shading over every normal code.
 *
 * Tables are the application's: they are kept by pointer and written only
 * by vpShadeTable (AMIDE edits them in place; AFNI shares one table
 * between contexts).
 */
#include <math.h>
#include <string.h>
#include "vp_internal.h"

#define NORM_N 44               /* the octahedron subdivision of normals.c */

static int finite3(double a, double b, double c)
{
    return isfinite(a) && isfinite(b) && isfinite(c);
}

static int valid_field(const vpContext *vpc, int field)
{
    return field >= 0 && field < vpc->num_voxel_fields;
}

/* ---------------------------------------------------------------------
 * Shader selection.
 * ------------------------------------------------------------------- */

vpResult vpSetLookupShader(vpContext *vpc, int color_channels,
                           int num_materials, int color_field,
                           float *color_table, int color_table_size,
                           int weight_field, float *weight_table,
                           int weight_table_size)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (color_channels != 1 && color_channels != 3)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (num_materials <= 0 || num_materials >= VP_MAX_MATERIAL)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    if (!valid_field(vpc, color_field) || color_table == NULL ||
        color_table_size <= 0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* one material needs no weights, so they are not checked then */
    if (num_materials > 1 &&
        (!valid_field(vpc, weight_field) || weight_table == NULL ||
         weight_table_size <= 0))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* the exact table sizes are checked at use (vp_check_shader), as in
     * VolPack, because the fields may be redeclared in between */
    vpc->shading_mode = VP_SHADE_LOOKUP;
    vpc->color_channels = color_channels;
    vpc->num_materials = num_materials;
    vpc->color_field = color_field;
    vpc->shade_color_table = color_table;
    vpc->shade_color_table_size = color_table_size;
    vpc->weight_field = weight_field;
    vpc->shade_weight_table = weight_table;
    vpc->shade_weight_table_size = weight_table_size;
    return VP_OK;
}

/* The lookup shader plus the shadow light's table (same shape as the
 * colour table: the shadow light's diffuse and specular terms, scaled at
 * each voxel by how much light the shadow buffer lets through). */
vpResult vpSetShadowLookupShader(vpContext *vpc, int color_channels,
    int num_materials, int color_field, float *color_table,
    int color_table_size, int weight_field, float *weight_table,
    int weight_table_size, float *shadow_table, int shadow_table_size)
{
    vpResult r;
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (shadow_table == NULL || shadow_table_size != color_table_size)
        return vp_error(vpc, shadow_table == NULL ? VPERROR_BAD_VALUE
                                                  : VPERROR_BAD_SIZE);
    r = vpSetLookupShader(vpc, color_channels, num_materials, color_field,
                          color_table, color_table_size, weight_field,
                          weight_table, weight_table_size);
    if (r != VP_OK)
        return r;
    vpc->shadow_color_table = shadow_table;
    vpc->shadow_color_table_size = shadow_table_size;
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Materials.
 * ------------------------------------------------------------------- */

/* Slot of the red component of a colour property, or -1. */
static int colour_slot(int property)
{
    switch (property) {
    case VP_AMBIENT:  return VP_MP_AMB_R;
    case VP_DIFFUSE:  return VP_MP_DIFF_R;
    case VP_SPECULAR: return VP_MP_SPEC_R;
    default:          return -1;
    }
}

/* The green and blue slots follow red at strides of 3 (VP_MP_* order). */
#define MP_G(slot) ((slot) + 3)
#define MP_B(slot) ((slot) + 6)

vpResult vpSetMaterial(vpContext *vpc, int material, int property,
                       int surface_side, double r, double g, double b)
{
    int m, slot, side;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* compare before subtracting: INT_MIN - VP_MATERIAL0 would overflow */
    m = material < VP_MATERIAL0 || material > VP_MATERIAL5
            ? -1 : material - VP_MATERIAL0;
    /* against the current count: the shader must be set first */
    if (m < 0 || m >= vpc->num_materials)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (surface_side != VP_EXTERIOR && surface_side != VP_INTERIOR &&
        surface_side != VP_BOTH_SIDES)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    slot = colour_slot(property);
    if (slot < 0 && property != VP_SHINYNESS)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (property == VP_SHINYNESS) {
        /* only r is used, so only r must be a number; not scaled */
        if (!isfinite(r))
            return vp_error(vpc, VPERROR_BAD_VALUE);
    } else if (!finite3(r, g, b) || r < 0.0 || g < 0.0 || b < 0.0) {
        return vp_error(vpc, VPERROR_BAD_VALUE);
    }
    for (side = 0; side < 2; side++) {
        double *p;
        if (!(surface_side & (side == VP_SIDE_EXTERIOR ? VP_EXTERIOR
                                                        : VP_INTERIOR)))
            continue;
        p = vpc->matl_props[m][side];
        if (property == VP_SHINYNESS) {
            p[VP_MP_SHINY] = r;
        } else {
            /* stored x255 so shade-table values come out on 0..255 */
            p[slot] = r * 255.0;
            p[MP_G(slot)] = g * 255.0;
            p[MP_B(slot)] = b * 255.0;
        }
    }
    return VP_OK;
}

vpResult vpGetMaterial(vpContext *vpc, int material, int property,
                       int surface_side, double *r, double *g, double *b)
{
    int m, slot, side;
    const double *p;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* compare before subtracting: INT_MIN - VP_MATERIAL0 would overflow */
    m = material < VP_MATERIAL0 || material > VP_MATERIAL5
            ? -1 : material - VP_MATERIAL0;
    if (m < 0 || m >= vpc->num_materials)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    /* one side only: BOTH_SIDES could name two different values */
    if (surface_side == VP_EXTERIOR)
        side = VP_SIDE_EXTERIOR;
    else if (surface_side == VP_INTERIOR)
        side = VP_SIDE_INTERIOR;
    else
        return vp_error(vpc, VPERROR_BAD_OPTION);
    slot = colour_slot(property);
    if (slot < 0 && property != VP_SHINYNESS)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (r == NULL || (property != VP_SHINYNESS && (g == NULL || b == NULL)))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    p = vpc->matl_props[m][side];
    if (property == VP_SHINYNESS) {
        *r = p[VP_MP_SHINY];
        return VP_OK;
    }
    *r = p[slot] / 255.0;
    *g = p[MP_G(slot)] / 255.0;
    *b = p[MP_B(slot)] / 255.0;
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Lights.
 * ------------------------------------------------------------------- */

vpResult vpSetLight(vpContext *vpc, int light_num, int property, double n0,
                    double n1, double n2)
{
    int l;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* compare before subtracting: INT_MIN - VP_LIGHT0 would overflow */
    l = light_num < VP_LIGHT0 || light_num > VP_LIGHT5
            ? -1 : light_num - VP_LIGHT0;
    if (l < 0 || l >= VP_MAX_LIGHTS)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    if (property != VP_DIRECTION && property != VP_COLOR)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (!finite3(n0, n1, n2))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (property == VP_DIRECTION) {
        vpVector4 d;
        vpVector3 v;
        vpSetVector3(v, n0, n1, n2);
        if (vpNormalize3(v) != VP_OK)
            return vp_error(vpc, VPERROR_SINGULAR);
        /* the light is fixed to the object as it is placed now: later
         * MODEL changes move the object but not the light (vpShadeTable
         * undoes the MODEL current at its own call) */
        vpSetVector4(d, v[0], v[1], v[2], 1.0);
        vpMatrixVectorMult4(vpc->light_vector[l], vpc->transforms[VP_MODEL],
                            d);
    } else {
        if (n0 < 0.0 || n0 > 1.0 || n1 < 0.0 || n1 > 1.0 || n2 < 0.0 ||
            n2 > 1.0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpSetVector3(vpc->light_color[l], n0, n1, n2);
    }
    return VP_OK;
}

vpResult vpGetLight(vpContext *vpc, int light_num, int property, double *n0,
                    double *n1, double *n2)
{
    const double *src;
    int l;

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    /* compare before subtracting: INT_MIN - VP_LIGHT0 would overflow */
    l = light_num < VP_LIGHT0 || light_num > VP_LIGHT5
            ? -1 : light_num - VP_LIGHT0;
    if (l < 0 || l >= VP_MAX_LIGHTS)
        return vp_error(vpc, VPERROR_LIMIT_EXCEEDED);
    if (property == VP_DIRECTION)
        src = vpc->light_vector[l];
    else if (property == VP_COLOR)
        src = vpc->light_color[l];
    else
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (n0 == NULL || n1 == NULL || n2 == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    *n0 = src[0];
    *n1 = src[1];
    *n2 = src[2];
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Depth cueing.
 * ------------------------------------------------------------------- */

vpResult vpSetDepthCueing(vpContext *vpc, double front_factor,
                          double density)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (!isfinite(front_factor) || !isfinite(density) ||
        front_factor <= 0.0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->dc_front_factor = front_factor;
    vpc->dc_density = density;
    /* the renderer rebuilds the table on demand from the new values */
    vp_free(vpc, vpc->dc_table);
    vpc->dc_table = NULL;
    vpc->dc_table_len = 0;
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * vpShadeTable.
 * ------------------------------------------------------------------- */

typedef struct {
    int count;                          /* enabled lights */
    vpVector3 l[VP_MAX_LIGHTS];         /* object-space light vectors */
    vpVector3 h[VP_MAX_LIGHTS];         /* half vectors */
    vpVector3 colour[VP_MAX_LIGHTS];
    int is_shadow[VP_MAX_LIGHTS];       /* goes into the shadow table */
} light_set;

typedef struct {
    const vpContext *vpc;
    vpVector3 v;                        /* object-space eye vector */
    light_set lights;
    int channels, materials, stride;
    float *colour, *shadow;             /* shadow may be NULL */
    int clamp, both_sides, reverse;
} shade_job;

/* Object-space xyz of inv * p, normalized; zero if it has no direction
 * (then its dot products vanish, which is the only sane reading). */
void vp_to_object(vpVector3 out, vpMatrix4 inv, const double *p)
{
    vpVector4 in, o;

    vpSetVector4(in, p[0], p[1], p[2], p[3]);
    vpMatrixVectorMult4(o, inv, in);
    vpSetVector3(out, o[0], o[1], o[2]);
    if (vpNormalize3(out) != VP_OK) {
        /* braces: vpSetVector3 is several statements */
        vpSetVector3(out, 0.0, 0.0, 0.0);
    }
}

static double dot3(const double *a, const double *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Writes the table rows of one code for normal n (zero for codes 0/1). */
static void shade_code(const shade_job *j, int code, const double *n,
                       int zero_side)
{
    const vpContext *vpc = j->vpc;
    float *crow = j->colour + (size_t)code * j->stride;
    float *srow = j->shadow ? j->shadow + (size_t)code * j->stride : NULL;
    double sign = j->reverse ? -1.0 : 1.0;
    double nv = sign * dot3(n, j->v);
    int side, m, c, i;

    if (zero_side >= 0)
        side = zero_side;
    else
        side = nv >= 0.0 ? VP_SIDE_EXTERIOR : VP_SIDE_INTERIOR;

    for (m = 0; m < j->materials; m++) {
        const double *p = vpc->matl_props[m][side];
        for (c = 0; c < j->channels; c++) {
            /* slots per channel: AMB, DIFF, SPEC at 3c, 3c+1, 3c+2 */
            double amb = p[VP_MP_AMB_R + 3 * c];
            double diff = p[VP_MP_DIFF_R + 3 * c];
            double spec = p[VP_MP_SPEC_R + 3 * c];
            double value = amb, shadow = 0.0;

            if (zero_side < 0) {
                for (i = 0; i < j->lights.count; i++) {
                    double nl = sign * dot3(n, j->lights.l[i]);
                    double nh = sign * dot3(n, j->lights.h[i]);
                    double term;
                    if (j->both_sides) {
                        nl = fabs(nl);
                        nh = fabs(nh);
                    } else if (side == VP_SIDE_EXTERIOR) {
                        nl = nl > 0.0 ? nl : 0.0;
                        nh = nh > 0.0 ? nh : 0.0;
                    } else {
                        nl = nl < 0.0 ? -nl : 0.0;
                        nh = nh < 0.0 ? -nh : 0.0;
                    }
                    term = j->lights.colour[i][c] *
                           (diff * nl + spec * pow(nh, p[VP_MP_SHINY]));
                    if (j->lights.is_shadow[i])
                        shadow += term;
                    else
                        value += term;
                }
            }
            if (j->clamp) {
                /* colour first; the shadow term gets what is left */
                if (value > 255.0)
                    value = 255.0;
                if (shadow > 255.0 - value)
                    shadow = 255.0 - value;
            }
            crow[m * j->channels + c] = (float)value;
            if (srow != NULL)
                srow[m * j->channels + c] = (float)shadow;
        }
    }
}

/* The shadow checks VolPack 1.0 makes before a render:
 * on success *use_shadow says whether to split. */
vpResult vp_check_shadow(vpContext *vpc, int *use_shadow)
{
    int l;

    *use_shadow = 0;
    if (!vpc->enable_shadows)
        return VP_OK;
    l = vpc->shadow_light_num - VP_LIGHT0;
    if (l < 0 || l >= VP_MAX_LIGHTS)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    if (!vpc->light_enable[l]) {
        /* VolPack turns shadows off, silently, for a disabled light */
        vpc->enable_shadows = 0;
        return VP_OK;
    }
    if (vpc->shadow_color_table == NULL ||
        vpc->shadow_color_table_size != vpc->shade_color_table_size)
        return vp_error(vpc, VPERROR_BAD_SIZE);
    *use_shadow = 1;
    return VP_OK;
}

vpResult vpShadeTable(vpContext *vpc)
{
    static const double eye[4] = { 0.0, 0.0, 1.0, 1.0 };
    long long t0 = vp_now_us();
    shade_job j;
    vpMatrix4 inv;
    vpResult r;
    int use_shadow, rows, l, x, y;
    const double zero[3] = { 0.0, 0.0, 0.0 };

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (vpc->shading_mode == VP_SHADE_CALLBACK)
        return VP_OK;           /* a callback shader has no table */
    if ((r = vp_check_shader(vpc)) != VP_OK)
        return r;
    if ((r = vp_check_shadow(vpc, &use_shadow)) != VP_OK)
        return r;
    /* VolPack returns this one without recording it (test_shade checks it) */
    if (vp_matrix_invert(inv, (const double (*)[4])
                         vpc->transforms[VP_MODEL]) != VP_OK)
        return VPERROR_SINGULAR;

    memset(&j, 0, sizeof(j));
    j.vpc = vpc;
    j.channels = vpc->color_channels;
    j.materials = vpc->num_materials;
    j.stride = j.channels * j.materials;
    j.colour = vpc->shade_color_table;
    j.shadow = use_shadow ? vpc->shadow_color_table : NULL;
    j.clamp = vpc->clamp_shade_table;
    j.both_sides = vpc->light_both_sides;
    j.reverse = vpc->reverse_surface_sides;

    /*
     * Object space, through the inverse of MODEL only (VIEW is ignored,
     * as in VolPack).  Signs: n is the gradient direction, toward denser
     * material; the eye vector (0,0,1) points along the viewing direction
     * (the viewer sits on the -z side) and the light vector points from
     * the light.  All three are the negatives of the textbook vectors, so
     * every dot product, and h = normalize(l + v), comes out the same.
     */
    vp_to_object(j.v, inv, eye);
    for (l = 0; l < VP_MAX_LIGHTS; l++) {
        int k = j.lights.count;
        vpVector3 h;
        if (!vpc->light_enable[l])
            continue;
        vp_to_object(j.lights.l[k], inv, vpc->light_vector[l]);
        vpSetVector3(h, j.lights.l[k][0] + j.v[0],
                     j.lights.l[k][1] + j.v[1], j.lights.l[k][2] + j.v[2]);
        if (vpNormalize3(h) != VP_OK) {
            vpSetVector3(h, 0.0, 0.0, 0.0);   /* light straight at us */
        }
        memcpy(j.lights.h[k], h, sizeof(h));
        memcpy(j.lights.colour[k], vpc->light_color[l], sizeof(vpVector3));
        j.lights.is_shadow[k] = use_shadow &&
                                l == vpc->shadow_light_num - VP_LIGHT0;
        j.lights.count++;
    }

    /* the table may be shorter than the normal codes (a small colour
     * field maximum) or longer (codes above VP_NORM_MAX are left alone) */
    rows = vpc->field_max[vpc->color_field] + 1;
    if (rows > VP_NORM_MAX + 1)
        rows = VP_NORM_MAX + 1;

    /* codes 0 and 1, the zero normal: ambient only */
    if (rows > 0)
        shade_code(&j, 0, zero, VP_SIDE_EXTERIOR);
    if (rows > 1)
        shade_code(&j, 1, zero, VP_SIDE_INTERIOR);

    /* the code points in encoding order: 2p for +z, 2p+1 for -z */
    {
        int code = 2;
        for (y = -NORM_N; y <= NORM_N && code < rows; y++) {
            int half = NORM_N - (y < 0 ? -y : y);
            for (x = -half; x <= half && code < rows; x++) {
                int z = half - (x < 0 ? -x : x);
                double len = sqrt((double)(x * x + y * y + z * z));
                vpVector3 n;
                vpSetVector3(n, x / len, y / len, z / len);
                shade_code(&j, code, n, -1);
                if (code + 1 < rows) {
                    n[2] = -n[2];
                    shade_code(&j, code + 1, n, -1);
                }
                code += 2;
            }
        }
    }

    vpc->timer_us[VPTIMER_SHADE] += vp_now_us() - t0;
    return VP_OK;
}
