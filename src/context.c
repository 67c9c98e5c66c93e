/*
 * context.c: contexts, options (vpSeti, vpGeti, vpEnable, vpSetCallback
 * and the rest), errors, allocation, timers.
 */
#define _POSIX_C_SOURCE 200809L
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include "vp_internal.h"

/* ---------------------------------------------------------------------
 * Errors and allocation.
 * ------------------------------------------------------------------- */

vpResult vp_error(vpContext *vpc, vpResult code)
{
    /* VolPack keeps the first error until vpGetError reads it. */
    if (vpc != NULL && code != VP_OK && vpc->error_code == VP_OK)
        vpc->error_code = code;
    return code;
}

long vp_test_fail_alloc;
int vp_test_explicit_segments;

/* The allocation a test chose fails (vp_test_fail_alloc in vp_internal.h);
 * otherwise only a read of a zero. */
static int fail_injected(void)
{
    return vp_test_fail_alloc > 0 && --vp_test_fail_alloc == 0;
}

void *vp_alloc(vpContext *vpc, size_t bytes, const char *use)
{
    void *p = fail_injected() ? NULL : malloc(bytes ? bytes : 1);
    if (p != NULL && vpc != NULL && vpc->log_alloc_func != NULL)
        vpc->log_alloc_func(p, bytes > INT_MAX ? INT_MAX : (int)bytes,
                            (char *)use, 0, (char *)"volpack",
                            vpc->client_data);
    return p;
}

void *vp_calloc(vpContext *vpc, size_t bytes, const char *use)
{
    void *p = fail_injected() ? NULL : calloc(1, bytes ? bytes : 1);
    if (p != NULL && vpc != NULL && vpc->log_alloc_func != NULL)
        vpc->log_alloc_func(p, bytes > INT_MAX ? INT_MAX : (int)bytes,
                            (char *)use, 0, (char *)"volpack",
                            vpc->client_data);
    return p;
}

void *vp_realloc(vpContext *vpc, void *ptr, size_t bytes, const char *use)
{
    void *p;
    if (fail_injected())
        return NULL;        /* as realloc fails, ptr untouched */
    /* log the release first: the old pointer must not be used after */
    if (vpc != NULL && ptr != NULL && vpc->log_free_func != NULL)
        vpc->log_free_func(ptr, vpc->client_data);
    p = realloc(ptr, bytes ? bytes : 1);
    if (vpc != NULL && vpc->log_alloc_func != NULL) {
        void *live = p != NULL ? p : ptr;   /* on failure ptr lives on */
        if (live != NULL)
            vpc->log_alloc_func(live, bytes > INT_MAX ? INT_MAX : (int)bytes,
                                (char *)use, 0, (char *)"volpack",
                                vpc->client_data);
    }
    return p;
}

void vp_free(vpContext *vpc, void *ptr)
{
    if (ptr == NULL)
        return;
    if (vpc != NULL && vpc->log_free_func != NULL)
        vpc->log_free_func(ptr, vpc->client_data);
    free(ptr);
}

long long vp_now_us(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000LL + ts.tv_nsec / 1000;
}

void vp_status(vpContext *vpc, double fraction)
{
    if (vpc != NULL && vpc->status_func != NULL)
        vpc->status_func(fraction, vpc->client_data);
}

/* libc read/write behind VolPack's int-returning callback type. */
static int default_read(int fd, void *buf, unsigned nbytes)
{
    return (int)read(fd, buf, nbytes);
}

static int default_write(int fd, void *buf, unsigned nbytes)
{
    return (int)write(fd, buf, nbytes);
}

/* ---------------------------------------------------------------------
 * Contexts.
 * ------------------------------------------------------------------- */

vpContext *vpCreateContext(void)
{
    vpContext *vpc = calloc(1, sizeof(*vpc));
    int m, s, l, i;

    if (vpc == NULL)
        return NULL;            /* VolPack exited here; we report it */

    vpc->max_opacity = 1.0;
    vpc->min_opacity = 0.0;
    vpc->color_channels = 1;
    vpc->shading_mode = VP_SHADE_LOOKUP;
    vpc->num_materials = 1;
    for (m = 0; m < VP_MAX_MATERIAL; m++)
        for (s = 0; s < 2; s++) {
            double *p = vpc->matl_props[m][s];
            p[VP_MP_AMB_R] = p[VP_MP_AMB_G] = p[VP_MP_AMB_B] = 0.1 * 255.;
            p[VP_MP_DIFF_R] = p[VP_MP_DIFF_G] = p[VP_MP_DIFF_B] = 0.4 * 255.;
            p[VP_MP_SPEC_R] = p[VP_MP_SPEC_G] = p[VP_MP_SPEC_B] = 0.5 * 255.;
            p[VP_MP_SHINY] = 10.0;
        }
    for (l = 0; l < VP_MAX_LIGHTS; l++) {
        vpc->light_enable[l] = (l == 0);
        vpc->light_vector[l][0] = 0.57735;
        vpc->light_vector[l][1] = 0.57735;
        vpc->light_vector[l][2] = 0.57735;
        vpc->light_vector[l][3] = 1.0;
        vpc->light_color[l][0] = 1.0;
        vpc->light_color[l][1] = 1.0;
        vpc->light_color[l][2] = 1.0;
    }
    vpc->dc_front_factor = 1.0;
    vpc->dc_density = 1.0;
    vpc->dc_quantization = 1.0 / 255.0;
    for (i = 0; i < 3; i++)
        vpIdentity4(vpc->transforms[i]);
    /* the default window: vpWindow(VP_PARALLEL, -.5,.5, -.5,.5, -.5,.5) */
    vpc->transforms[VP_PROJECT][0][0] = 2.0;
    vpc->transforms[VP_PROJECT][1][1] = 2.0;
    vpc->transforms[VP_PROJECT][2][2] = 2.0;
    vpc->current_matrix = VP_MODEL;
    vpc->axis_override = VP_NO_AXIS;
    vpc->shadow_light_num = VP_LIGHT0;
    vpc->shadow_bias = 4;
    vpc->clamp_shade_table = 1;
    vpc->read_func = default_read;
    vpc->write_func = default_write;
    vpc->pixel_type = VP_LUMINANCE;
    vpc->stereo_angle = 4.0;
    vpc->stereo_mode = VP_STEREO_LEFT_EYE;
    vpc->num_threads = 1;
    vpc->stereo_reprojection = VP_REPROJECT_NEAREST;
    vpc->stereo_axis_policy = VP_STEREO_SHARED_AXIS;
    vpc->stereo_renderer = VP_RENDERER_SHEAR_WARP;
    vpc->raycast_method = VP_RAYCAST_SEGMENT;
    vpc->raycast_step = 1.0;
    vpc->raycast_skip_empty = 1;
    return vpc;
}

void vpDestroyContext(vpContext *vpc)
{
    int i;
    if (vpc == NULL)
        return;
    /* Application arrays (voxels, tables, images) are not ours to free. */
    vp_destroy_classified(vpc);
    vp_destroy_octree(vpc);
    vp_free(vpc, vpc->dc_table);
    vp_ibuf_free(vpc, &vpc->ibuf);
    vp_ibuf_free(vpc, &vpc->ibuf_right);
    vp_ibuf_free(vpc, &vpc->ibuf_middle);
    vp_free(vpc, vpc->shadow_buf);
    for (i = 0; i < VP_STEREO_NBUF; i++)
        vp_free(vpc, vpc->stereo_buf[i]);
    vp_pool_destroy(vpc);
    free(vpc);
}

/* ---------------------------------------------------------------------
 * Errors.
 * ------------------------------------------------------------------- */

vpResult vpGetError(vpContext *vpc)
{
    vpResult code;
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    code = vpc->error_code;
    vpc->error_code = VP_OK;
    return code;
}

char *vpGetErrorString(vpResult code)
{
    static const char *const strings[] = {
        "limit exceeded",
        "singular matrix or vector",
        "I/O error",
        "invalid buffer size",
        "invalid image definition",
        "invalid shader definition",
        "invalid classifier definition",
        "invalid volume definition",
        "invalid voxel definition",
        "invalid option",
        "argument out of range",
        "invalid file",
        "cannot compute shadow buffer",
        "out of memory",
        "not implemented in this version",
    };
    if (code == VP_OK)
        return (char *)"no error";
    if (code < VPERROR_FIRST || code > VPERROR_NOT_IMPLEMENTED)
        return NULL;
    return (char *)strings[code - VPERROR_FIRST];
}

/* ---------------------------------------------------------------------
 * Options.
 * ------------------------------------------------------------------- */

static int is_light(int option)
{
    return option >= VP_LIGHT0 && option <= VP_LIGHT5;
}

vpResult vpEnable(vpContext *vpc, int option, int value)
{
    int on = (value != 0);

    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (is_light(option)) {
        vpc->light_enable[option - VP_LIGHT0] = on;
        return VP_OK;
    }
    switch (option) {
    case VP_LIGHT_BOTH_SIDES:       vpc->light_both_sides = on; break;
    case VP_REVERSE_SURFACE_SIDES:  vpc->reverse_surface_sides = on; break;
    case VP_DEPTH_CUE:              vpc->dc_enable = on; break;
    case VP_VIEW_X_AXIS:            vpc->skip_rle[VP_X_AXIS] = !on; break;
    case VP_VIEW_Y_AXIS:            vpc->skip_rle[VP_Y_AXIS] = !on; break;
    case VP_VIEW_Z_AXIS:            vpc->skip_rle[VP_Z_AXIS] = !on; break;
    case VP_SHADOW:
        vpc->enable_shadows = on;
        vp_invalidate_view(vpc);
        break;
    case VP_CLAMP_SHADE_TABLE:      vpc->clamp_shade_table = on; break;
    default:
        /* VolPack 1.0 answers an unknown vpEnable option with BAD_VALUE */
        return vp_error(vpc, VPERROR_BAD_VALUE);
    }
    return VP_OK;
}

vpResult vpSeti(vpContext *vpc, int option, int value)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    switch (option) {
    case VP_CONCAT_MODE:
        if (value != VP_CONCAT_LEFT && value != VP_CONCAT_RIGHT)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        vpc->concat_left = (value == VP_CONCAT_LEFT);
        break;
    case VP_DEPTH_CUE_SIZE_HINT:
        if (value < 0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->dc_table_len_hint = value;
        break;
    case VP_INT_WIDTH_HINT:
    case VP_INT_HEIGHT_HINT:
    case VP_SHADOW_WIDTH_HINT:
    case VP_SHADOW_HEIGHT_HINT:
        if (value < 0 || value > 32767)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        if (option == VP_INT_WIDTH_HINT) vpc->int_width_hint = value;
        else if (option == VP_INT_HEIGHT_HINT) vpc->int_height_hint = value;
        else if (option == VP_SHADOW_WIDTH_HINT) vpc->shadow_width_hint = value;
        else vpc->shadow_height_hint = value;
        break;
    case VP_SHADOW_LIGHT:
        if (!is_light(value))
            return vp_error(vpc, VPERROR_BAD_OPTION);
        vpc->shadow_light_num = value;
        break;
    case VP_SHADOW_BIAS:
        if (value < 0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->shadow_bias = value;
        vp_invalidate_view(vpc);
        break;
    case VP_AXIS_OVERRIDE:
        if (value != VP_X_AXIS && value != VP_Y_AXIS && value != VP_Z_AXIS &&
            value != VP_NO_AXIS)
            return vp_error(vpc, VPERROR_BAD_OPTION);
        vpc->axis_override = value;
        vp_invalidate_view(vpc);
        break;
    case VP_TRACE_SHADOW_K:
        vpc->trace_shadow_k = value;
        break;
    case VP_STEREO_MODE:
        if (value != VP_STEREO_SEPARATE && value != VP_STEREO_LEFT_EYE &&
            value != VP_STEREO_MIDDLE_EYE)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->stereo_mode = value;
        break;
    case VP_STEREO_REPROJECTION:
        if (value != VP_REPROJECT_NEAREST && value != VP_REPROJECT_LINEAR &&
            value != VP_REPROJECT_SUBPIXEL)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->stereo_reprojection = value;
        break;
    case VP_STEREO_RENDERER:
        if (value != VP_RENDERER_SHEAR_WARP && value != VP_RENDERER_RAYCAST)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->stereo_renderer = value;
        break;
    case VP_RAYCAST_METHOD:
        if (value != VP_RAYCAST_POINT && value != VP_RAYCAST_SEGMENT &&
            value != VP_RAYCAST_LINEAR)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->raycast_method = value;
        break;
    case VP_RAYCAST_SKIP_EMPTY:
        if (value != 0 && value != 1)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->raycast_skip_empty = value;
        break;
    case VP_NUM_THREADS:
        if (value < 1 || value > VP_MAX_THREADS)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->num_threads = value;
        break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

vpResult vpSetd(vpContext *vpc, int option, double value)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (isnan(value))
        return vp_error(vpc, VPERROR_BAD_VALUE);
    switch (option) {
    case VP_DEPTH_CUE_QUANTIZATION:
        if (value <= 0.0 || value >= 1.0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->dc_quantization = value;
        vp_free(vpc, vpc->dc_table);
        vpc->dc_table = NULL;
        vpc->dc_table_len = 0;
        break;
    case VP_MAX_RAY_OPACITY:
        if (value < 0.0 || value > 1.0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->max_opacity = value;
        break;
    case VP_MIN_VOXEL_OPACITY:
        if ((value < 0.0 || value > 1.0) && value != -1.0)
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->min_opacity = value;
        break;
    case VP_STEREO_ANGLE:
        if (!(value >= 0.0 && value <= VP_STEREO_ANGLE_MAX))
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->stereo_angle = value;
        break;
    case VP_RAYCAST_STEP:
        if (!(value >= VP_RAYCAST_STEP_LOWEST &&
              value <= VP_RAYCAST_STEP_HIGHEST))
            return vp_error(vpc, VPERROR_BAD_VALUE);
        vpc->raycast_step = value;
        break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

vpResult vpSetCallback(vpContext *vpc, int option, void *func)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    switch (option) {
    case VP_LOG_ALLOC_FUNC:
        vpc->log_alloc_func = (vpLogAllocFunc)func;
        break;
    case VP_LOG_FREE_FUNC:
        vpc->log_free_func = (vpLogFreeFunc)func;
        break;
    case VP_STATUS_FUNC:
        vpc->status_func = (vpStatusFunc)func;
        break;
    case VP_READ_FUNC:
        vpc->read_func = func ? (vpIOFunc)func : default_read;
        break;
    case VP_WRITE_FUNC:
        vpc->write_func = func ? (vpIOFunc)func : default_write;
        break;
    case VP_MMAP_FUNC:
        vpc->mmap_func = (vpMmapFunc)func;
        break;
    case VP_GRAY_SHADE_FUNC:
        vpc->gray_shade_func = (vpGrayShadeFunc)func;
        vpc->rgb_shade_func = NULL;
        vpc->color_channels = 1;
        vpc->shading_mode = func ? VP_SHADE_CALLBACK : VP_SHADE_LOOKUP;
        break;
    case VP_RGB_SHADE_FUNC:
        vpc->rgb_shade_func = (vpRGBShadeFunc)func;
        vpc->gray_shade_func = NULL;
        vpc->color_channels = 3;
        vpc->shading_mode = func ? VP_SHADE_CALLBACK : VP_SHADE_LOOKUP;
        break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

vpResult vpSetClientData(vpContext *vpc, void *client_data)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vpc->client_data = client_data;
    return VP_OK;
}

static int clamp_int(long long v)
{
    return v > INT_MAX ? INT_MAX : (v < INT_MIN ? INT_MIN : (int)v);
}

/* Bytes of one axis copy, counted as VolPack reports VP_VIEW_?_SIZE. */
static int rle_size(const vpContext *vpc, int axis)
{
    const vpRLE *r;
    size_t bytes;
    if (vpc->cv == NULL || (r = vpc->cv->axis[axis]) == NULL)
        return 0;
    bytes = sizeof(*r) + r->num_runs + r->num_voxels * (size_t)vpc->cv->rle_bpv
            + ((size_t)r->klen * r->jlen + 1) * 2 * sizeof(size_t);
    return clamp_int((long long)bytes);
}

vpResult vpGeti(vpContext *vpc, int option, int *iptr)
{
    int i;
    vpResult r;

    if (vpc == NULL || iptr == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (is_light(option)) {
        *iptr = vpc->light_enable[option - VP_LIGHT0];
        return VP_OK;
    }
    switch (option) {
    case VP_XLEN: *iptr = vpc->xlen; break;
    case VP_YLEN: *iptr = vpc->ylen; break;
    case VP_ZLEN: *iptr = vpc->zlen; break;
    case VP_BYTES_PER_VOXEL: *iptr = vpc->raw_bytes_per_voxel; break;
    case VP_VOXEL_FIELD_COUNT: *iptr = vpc->num_voxel_fields; break;
    case VP_SHADE_FIELD_COUNT: *iptr = vpc->num_shade_fields; break;
    case VP_FIELD_SIZES:
        for (i = 0; i < vpc->num_voxel_fields; i++)
            iptr[i] = vpc->field_size[i];
        break;
    case VP_FIELD_OFFSETS:
        for (i = 0; i < vpc->num_voxel_fields; i++)
            iptr[i] = vpc->field_offset[i];
        break;
    case VP_FIELD_MAXES:
        for (i = 0; i < vpc->num_voxel_fields; i++)
            iptr[i] = vpc->field_max[i];
        break;
    case VP_VOXEL_DATA_SIZE: *iptr = vpc->raw_voxels_size; break;
    case VP_VOXEL_XSTRIDE: *iptr = vpc->xstride; break;
    case VP_VOXEL_YSTRIDE: *iptr = vpc->ystride; break;
    case VP_VOXEL_ZSTRIDE: *iptr = vpc->zstride; break;
    case VP_CLASSIFY_FIELD_COUNT: *iptr = vpc->num_clsfy_params; break;
    case VP_CLASSIFY_FIELDS:
        for (i = 0; i < vpc->num_clsfy_params; i++)
            iptr[i] = vpc->param_field[i];
        break;
    case VP_CLASSIFY_TABLE_SIZES:
        for (i = 0; i < vpc->num_clsfy_params; i++)
            iptr[i] = vpc->clsfy_table_size[i];
        break;
    case VP_COLOR_CHANNELS: *iptr = vpc->color_channels; break;
    case VP_SHADE_COLOR_SIZE: *iptr = vpc->shade_color_table_size; break;
    case VP_SHADE_WEIGHT_SIZE: *iptr = vpc->shade_weight_table_size; break;
    case VP_MATERIAL_COUNT: *iptr = vpc->num_materials; break;
    case VP_SHADE_COLOR_FIELD: *iptr = vpc->color_field; break;
    case VP_SHADE_WEIGHT_FIELD: *iptr = vpc->weight_field; break;
    case VP_LIGHT_BOTH_SIDES: *iptr = vpc->light_both_sides; break;
    case VP_REVERSE_SURFACE_SIDES: *iptr = vpc->reverse_surface_sides; break;
    case VP_DEPTH_CUE: *iptr = vpc->dc_enable; break;
    case VP_DEPTH_CUE_TABLE_SIZE: *iptr = vpc->dc_table_len; break;
    case VP_DEPTH_CUE_SIZE_HINT: *iptr = vpc->dc_table_len_hint; break;
    case VP_CURRENT_MATRIX: *iptr = vpc->current_matrix; break;
    case VP_CONCAT_MODE:
        *iptr = vpc->concat_left ? VP_CONCAT_LEFT : VP_CONCAT_RIGHT;
        break;
    case VP_IMAGE_WIDTH: *iptr = vpc->image_width; break;
    case VP_IMAGE_HEIGHT: *iptr = vpc->image_height; break;
    case VP_IMAGE_SCAN_SIZE: *iptr = vpc->image_bytes_per_scan; break;
    case VP_VIEW_AXIS:
    case VP_INTERMEDIATE_WIDTH:
    case VP_INTERMEDIATE_HEIGHT:
    case VP_COMPOSITE_ORDER:
        /* these run the factorization, as in VolPack */
        if ((r = vp_update_view(vpc)) != VP_OK)
            return r;
        if (option == VP_VIEW_AXIS) *iptr = vpc->view.axis;
        else if (option == VP_INTERMEDIATE_WIDTH) *iptr = vpc->view.int_width;
        else if (option == VP_INTERMEDIATE_HEIGHT)
            *iptr = vpc->view.int_height;
        else *iptr = vpc->view.k_ascending ? 1 : -1;
        break;
    case VP_INTERMEDIATE_COLOR: *iptr = vpc->color_channels; break;
    case VP_INT_WIDTH_HINT: *iptr = vpc->int_width_hint; break;
    case VP_INT_HEIGHT_HINT: *iptr = vpc->int_height_hint; break;
    case VP_VIEW_X_AXIS: *iptr = !vpc->skip_rle[VP_X_AXIS]; break;
    case VP_VIEW_Y_AXIS: *iptr = !vpc->skip_rle[VP_Y_AXIS]; break;
    case VP_VIEW_Z_AXIS: *iptr = !vpc->skip_rle[VP_Z_AXIS]; break;
    case VP_VIEW_X_SIZE: *iptr = rle_size(vpc, VP_X_AXIS); break;
    case VP_VIEW_Y_SIZE: *iptr = rle_size(vpc, VP_Y_AXIS); break;
    case VP_VIEW_Z_SIZE: *iptr = rle_size(vpc, VP_Z_AXIS); break;
    case VP_MMOCTREE_THRESHOLDS:
        for (i = 0; i < vpc->num_clsfy_params; i++)
            iptr[i] = vpc->param_maxrange[i];
        break;
    case VP_MMOCTREE_SIZE: *iptr = vp_octree_size(vpc); break;
    case VP_SHADOW: *iptr = vpc->enable_shadows; break;
    case VP_SHADOW_LIGHT: *iptr = vpc->shadow_light_num; break;
    case VP_SHADOW_WIDTH_HINT: *iptr = vpc->shadow_width_hint; break;
    case VP_SHADOW_HEIGHT_HINT: *iptr = vpc->shadow_height_hint; break;
    case VP_SHADOW_WIDTH:
    case VP_SHADOW_HEIGHT: {
        /* as VolPack: factor the view (and the light's) now */
        vpShadowView sv;
        vpResult r = vp_update_view(vpc);
        if (r != VP_OK)
            return r;
        if (!vpc->enable_shadows) {
            *iptr = 0;
            break;
        }
        if ((r = vp_shadow_view(vpc, &vpc->view, &sv)) != VP_OK)
            return r == VPERROR_BAD_SHADOW ? r : vp_error(vpc, r);
        *iptr = option == VP_SHADOW_WIDTH ? sv.width : sv.height;
        break;
    }
    case VP_SHADOW_COLOR_SIZE: *iptr = vpc->shadow_color_table_size; break;
    case VP_SHADOW_BIAS: *iptr = vpc->shadow_bias; break;
    case VP_PIXEL_TYPE: *iptr = vpc->pixel_type; break;
    case VP_CLAMP_SHADE_TABLE: *iptr = vpc->clamp_shade_table; break;
    case VP_STEREO_MODE: *iptr = vpc->stereo_mode; break;
    case VP_NUM_THREADS: *iptr = vpc->num_threads; break;
    case VP_STEREO_REPROJECTION: *iptr = vpc->stereo_reprojection; break;
    case VP_STEREO_AXIS_POLICY: *iptr = vpc->stereo_axis_policy; break;
    case VP_STEREO_LEFT_COMPOSITES:
        *iptr = clamp_int(vpc->stereo_left_composites);
        break;
    case VP_STEREO_RIGHT_COMPOSITES:
        *iptr = clamp_int(vpc->stereo_right_composites);
        break;
    case VP_STEREO_SEGMENT_COMPOSITES:
        *iptr = clamp_int(vpc->stereo_segment_composites);
        break;
    case VP_STEREO_LEFT_WARP_TIME:
        *iptr = clamp_int(vpc->stereo_left_warp_us);
        break;
    case VP_STEREO_RIGHT_WARP_TIME:
        *iptr = clamp_int(vpc->stereo_right_warp_us);
        break;
    case VP_STEREO_RENDERER: *iptr = vpc->stereo_renderer; break;
    case VP_RAYCAST_METHOD: *iptr = vpc->raycast_method; break;
    case VP_RAYCAST_SKIP_EMPTY: *iptr = vpc->raycast_skip_empty; break;
    case VP_RAYCAST_LEFT_COMPOSITES:
        *iptr = clamp_int(vpc->rc_left_composites);
        break;
    case VP_RAYCAST_RIGHT_COMPOSITES:
        *iptr = clamp_int(vpc->rc_right_composites);
        break;
    case VP_RAYCAST_RAYS: *iptr = clamp_int(vpc->rc_rays); break;
    case VP_RAYCAST_TERMINATED_RAYS: *iptr = clamp_int(vpc->rc_terminated); break;
    case VP_RAYCAST_SAMPLES: *iptr = clamp_int(vpc->rc_samples); break;
    case VP_RAYCAST_SKIPPED_SEGMENTS: *iptr = clamp_int(vpc->rc_skipped); break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

vpResult vpGetd(vpContext *vpc, int option, double *dptr)
{
    if (vpc == NULL || dptr == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    switch (option) {
    case VP_MIN_VOXEL_OPACITY: *dptr = vpc->min_opacity; break;
    case VP_DEPTH_CUE_FRONT: *dptr = vpc->dc_front_factor; break;
    case VP_DEPTH_CUE_DENSITY: *dptr = vpc->dc_density; break;
    case VP_DEPTH_CUE_QUANTIZATION: *dptr = vpc->dc_quantization; break;
    case VP_MAX_RAY_OPACITY: *dptr = vpc->max_opacity; break;
    case VP_STEREO_ANGLE: *dptr = vpc->stereo_angle; break;
    case VP_STEREO_MAX_ANGLE: *dptr = VP_STEREO_ANGLE_MAX; break;
    case VP_RAYCAST_STEP: *dptr = vpc->raycast_step; break;
    case VP_RAYCAST_STEP_MIN: *dptr = VP_RAYCAST_STEP_LOWEST; break;
    case VP_RAYCAST_STEP_MAX: *dptr = VP_RAYCAST_STEP_HIGHEST; break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

vpResult vpGetp(vpContext *vpc, int option, void **pptr)
{
    int i;
    if (vpc == NULL || pptr == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    switch (option) {
    case VP_VOXEL_DATA: *pptr = vpc->raw_voxels; break;
    case VP_CLASSIFY_TABLES:
        for (i = 0; i < vpc->num_clsfy_params; i++)
            pptr[i] = vpc->clsfy_table[i];
        break;
    case VP_SHADE_FUNC:
        *pptr = vpc->gray_shade_func ? (void *)vpc->gray_shade_func
                                     : (void *)vpc->rgb_shade_func;
        break;
    case VP_SHADE_COLOR_TABLE: *pptr = vpc->shade_color_table; break;
    case VP_SHADE_WEIGHT_TABLE: *pptr = vpc->shade_weight_table; break;
    case VP_SHADOW_COLOR_TABLE: *pptr = vpc->shadow_color_table; break;
    case VP_IMAGE: *pptr = vpc->image; break;
    case VP_LOG_ALLOC_FUNC: *pptr = (void *)vpc->log_alloc_func; break;
    case VP_LOG_FREE_FUNC: *pptr = (void *)vpc->log_free_func; break;
    case VP_STATUS_FUNC: *pptr = (void *)vpc->status_func; break;
    case VP_READ_FUNC: *pptr = (void *)vpc->read_func; break;
    case VP_WRITE_FUNC: *pptr = (void *)vpc->write_func; break;
    case VP_MMAP_FUNC: *pptr = (void *)vpc->mmap_func; break;
    case VP_CLIENT_DATA: *pptr = vpc->client_data; break;
    default:
        return vp_error(vpc, VPERROR_BAD_OPTION);
    }
    return VP_OK;
}

/* ---------------------------------------------------------------------
 * Timers and debugging.
 * ------------------------------------------------------------------- */

vpResult vpGetTimer(vpContext *vpc, int option, int *iptr)
{
    if (vpc == NULL || iptr == NULL)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    if (option < 0 || option >= VPTIMER_COUNT)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    *iptr = clamp_int(vpc->timer_us[option]);
    return VP_OK;
}

vpResult vpClearTimer(vpContext *vpc, int option)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (option < 0 || option >= VPTIMER_COUNT)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    vpc->timer_us[option] = 0;
    return VP_OK;
}

vpResult vpSetDebug(vpContext *vpc, int flag, int value)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (flag < 0 || flag >= VPDEBUG_COUNT)
        return vp_error(vpc, VPERROR_BAD_OPTION);
    vpc->debug_enable[flag] = value;
    return VP_OK;
}

vpResult vpTracePixel(vpContext *vpc, int trace_u, int trace_v)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    vpc->trace_u = trace_u;
    vpc->trace_v = trace_v;
    return VP_OK;
}
