/*
 * unimpl.c: the VolPack 1.0 function this version does not implement yet
 * (shadows).  It exists, so programs link, and fails cleanly with
 * VPERROR_NOT_IMPLEMENTED, recorded in the context.
 */
#include "vp_internal.h"

#define NOT_YET(vpc) return vp_error((vpc), VPERROR_NOT_IMPLEMENTED)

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


