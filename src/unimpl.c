/*
 * unimpl.c: VolPack 1.0 functions this version does not implement yet
 * (min-max octrees, raw and brute-force rendering, files, shadows,
 * extraction, resampling).  Each one exists, so programs link, and fails
 * cleanly with VPERROR_NOT_IMPLEMENTED, recorded in the context.
 */
#include "vp_internal.h"

#define NOT_YET(vpc) return vp_error((vpc), VPERROR_NOT_IMPLEMENTED)

vpResult vpMinMaxOctreeThreshold(vpContext *vpc, int param, int range)
{
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    if (param < 0 || param >= vpc->num_clsfy_params || range < 0)
        return vp_error(vpc, VPERROR_BAD_VALUE);
    vpc->param_maxrange[param] = range;
    return VP_OK;
}

vpResult vpCreateMinMaxOctree(vpContext *vpc, int root, int base)
{
    (void)root; (void)base;
    NOT_YET(vpc);
}

vpResult vpDestroyMinMaxOctree(vpContext *vpc)
{
    /* nothing to destroy: programs call this unconditionally */
    return vpc == NULL ? VPERROR_BAD_VALUE : VP_OK;
}

vpResult vpOctreeMask(vpContext *vpc, unsigned char *array, int size,
                      int max_level)
{
    (void)array; (void)size; (void)max_level;
    /* there is never an octree yet, which VolPack reports as BAD_SIZE */
    if (vpc == NULL)
        return VPERROR_BAD_VALUE;
    return vp_error(vpc, VPERROR_BAD_SIZE);
}

vpResult vpSetShadowLookupShader(vpContext *vpc, int color_channels,
    int num_materials, int color_field, float *color_table,
    int color_table_size, int weight_field, float *weight_table,
    int weight_table_size, float *shadow_table, int shadow_table_size)
{
    (void)color_channels; (void)num_materials; (void)color_field;
    (void)color_table; (void)color_table_size; (void)weight_field;
    (void)weight_table; (void)weight_table_size; (void)shadow_table;
    (void)shadow_table_size;
    NOT_YET(vpc);
}

vpResult vpGetImage(vpContext *vpc, void *image, int width, int height,
                    int scan_bytes, int pixel_type, int image_type)
{
    (void)image; (void)width; (void)height; (void)scan_bytes;
    (void)pixel_type; (void)image_type;
    NOT_YET(vpc);
}

vpResult vpRenderRawVolume(vpContext *vpc) { NOT_YET(vpc); }
vpResult vpBruteForceRender(vpContext *vpc) { NOT_YET(vpc); }
vpResult vpLoadMinMaxOctree(vpContext *vpc, int fd) { (void)fd; NOT_YET(vpc); }
vpResult vpStoreMinMaxOctree(vpContext *vpc, int fd)
{
    (void)fd;
    NOT_YET(vpc);
}

vpResult vpExtract(vpContext *vpc, int volume_type, int x0, int y0, int z0,
                   int x1, int y1, int z1, int field, void *dst,
                   int dst_size, int dst_xstride, int dst_ystride,
                   int dst_zstride)
{
    (void)volume_type; (void)x0; (void)y0; (void)z0; (void)x1; (void)y1;
    (void)z1; (void)field; (void)dst; (void)dst_size; (void)dst_xstride;
    (void)dst_ystride; (void)dst_zstride;
    NOT_YET(vpc);
}

vpResult vpTranspose(vpContext *vpc, int kaxis) { (void)kaxis; NOT_YET(vpc); }

vpResult vpSetFilter(vpContext *vpc, int num_taps, int num_phases,
                     float *weights)
{
    (void)num_taps; (void)num_phases; (void)weights;
    NOT_YET(vpc);
}

vpResult vpResample(vpContext *vpc, int num_dimens, int *src_dimens,
                    int *dst_dimens, int *src_strides, int *dst_strides,
                    int element_type, void *in_array, void *out_array)
{
    (void)num_dimens; (void)src_dimens; (void)dst_dimens;
    (void)src_strides; (void)dst_strides; (void)element_type;
    (void)in_array; (void)out_array;
    NOT_YET(vpc);
}

vpResult vpResample2D(void *in_array, int in_x, int in_y, void *out_array,
                      int out_x, int out_y, int element_type,
                      int filter_type)
{
    (void)in_array; (void)in_x; (void)in_y; (void)out_array; (void)out_x;
    (void)out_y; (void)element_type; (void)filter_type;
    return VPERROR_NOT_IMPLEMENTED;
}

vpResult vpResample3D(void *in_array, int in_x, int in_y, int in_z,
                      void *out_array, int out_x, int out_y, int out_z,
                      int element_type, int filter_type)
{
    (void)in_array; (void)in_x; (void)in_y; (void)in_z; (void)out_array;
    (void)out_x; (void)out_y; (void)out_z; (void)element_type;
    (void)filter_type;
    return VPERROR_NOT_IMPLEMENTED;
}

vpResult vpBoxFilter(int num_taps, int num_phases, float *weights,
                     int weights_bytes)
{
    (void)num_taps; (void)num_phases; (void)weights; (void)weights_bytes;
    return VPERROR_NOT_IMPLEMENTED;
}

vpResult vpLinearFilter(int num_taps, int num_phases, float *weights,
                        int weights_bytes)
{
    (void)num_taps; (void)num_phases; (void)weights; (void)weights_bytes;
    return VPERROR_NOT_IMPLEMENTED;
}

vpResult vpBicubicFilter(double b_value, double c_value, int num_taps,
                         int num_phases, float *weights, int weights_bytes)
{
    (void)b_value; (void)c_value; (void)num_taps; (void)num_phases;
    (void)weights; (void)weights_bytes;
    return VPERROR_NOT_IMPLEMENTED;
}

vpResult vpGaussianFilter(double sigma, int num_taps, int num_phases,
                          float *weights, int weights_bytes)
{
    (void)sigma; (void)num_taps; (void)num_phases; (void)weights;
    (void)weights_bytes;
    return VPERROR_NOT_IMPLEMENTED;
}
