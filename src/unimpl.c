/*
 * unimpl.c: VolPack 1.0 functions this version does not implement yet
 * (min-max octrees, raw rendering, shadows).  Each one exists, so programs link, and fails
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

vpResult vpRenderRawVolume(vpContext *vpc) { NOT_YET(vpc); }
vpResult vpLoadMinMaxOctree(vpContext *vpc, int fd) { (void)fd; NOT_YET(vpc); }
vpResult vpStoreMinMaxOctree(vpContext *vpc, int fd)
{
    (void)fd;
    NOT_YET(vpc);
}


