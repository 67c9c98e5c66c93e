/*
 * composite.c: the mono compositing kernels, generated from
 * composite_body.h by the preprocessor, and the table that picks one for
 * a render.  The stereo kernels are in composite_stereo.c.
 */
#include "kernel.h"

/* ---- the mono kernels: one directly composited image ---- */

#define PIXEL_OPAQUE(p) (lnk[p] != 0)
#define OPAQUE_RUN(p) OPAQUE_RUN_MONO(p)

#define SAMPLE_AND_COMPOSITE(p)                                            \
    do {                                                                   \
        RESAMPLE();                                                        \
        if (aa_ > minop && lnk[p] == 0)                                    \
            COMPOSITE_DIRECT(p, (void)0);                                  \
    } while (0)
/* (after PIXEL_OPAQUE at p: the same here) */
#define SAMPLE_AND_COMPOSITE_CHECKED(p) SAMPLE_AND_COMPOSITE(p)

#define KNAME comp_g1
#define KCH 1
#define KSHADE 0
#define KSTEREO 0
#include "composite_body.h"

#define KNAME comp_g1_r4
#define KCH 1
#define KSHADE 0
#define KSTEREO 0
#define KREC4 1
#include "composite_body.h"

#define KNAME comp_gn
#define KCH 1
#define KSHADE 1
#define KSTEREO 0
#include "composite_body.h"

#define KNAME comp_gp
#define KCH 1
#define KSHADE 2
#define KSTEREO 0
#include "composite_body.h"

#define KNAME comp_c1
#define KCH 3
#define KSHADE 0
#define KSTEREO 0
#include "composite_body.h"

#define KNAME comp_cn
#define KCH 3
#define KSHADE 1
#define KSTEREO 0
#include "composite_body.h"

#define KNAME comp_cp
#define KCH 3
#define KSHADE 2
#define KSTEREO 0
#include "composite_body.h"

/* shadowed lookup shading (a callback shader has no shadow term) */
#define KNAME comp_g1s
#define KCH 1
#define KSHADE 0
#define KSTEREO 0
#define KSHADOW 1
#include "composite_body.h"

#define KNAME comp_gns
#define KCH 1
#define KSHADE 1
#define KSTEREO 0
#define KSHADOW 1
#include "composite_body.h"

#define KNAME comp_c1s
#define KCH 3
#define KSHADE 0
#define KSTEREO 0
#define KSHADOW 1
#include "composite_body.h"

#define KNAME comp_cns
#define KCH 3
#define KSHADE 1
#define KSTEREO 0
#define KSHADOW 1
#include "composite_body.h"

#undef PIXEL_OPAQUE
#undef OPAQUE_RUN
#undef SAMPLE_AND_COMPOSITE
#undef SAMPLE_AND_COMPOSITE_CHECKED

/* [shading: 1 material, several, callback][gray, rgb] */
static const vpKernel mono_kernels[3][2] = {
    { comp_g1, comp_c1 },
    { comp_gn, comp_cn },
    { comp_gp, comp_cp },
};
static const vpKernel shadow_kernels[2][2] = {
    { comp_g1s, comp_c1s },
    { comp_gns, comp_cns },
};

int vp_kernel_shading(const vpContext *vpc)
{
    if (vpc->shading_mode == VP_SHADE_CALLBACK)
        return 2;
    return vpc->num_materials > 1 ? 1 : 0;
}

void vp_kargs_init(vpContext *vpc, const vpView *v, const vpRLE *rle,
                   vpIntImage *ib, vpKArgs *ka)
{
    memset(ka, 0, sizeof(*ka));
    ka->vpc = vpc;
    ka->v = v;
    ka->rle = rle;
    ka->ib = ib;
    ka->direct = 1;
    ka->bpv = vpc->cv->rle_bpv;
    ka->opc = v->opac_correct;
    ka->color_table = vpc->shade_color_table;
    ka->weight_table = vpc->shade_weight_table;
    ka->color_off = vpc->field_offset[vpc->color_field];
    ka->weight_off = vpc->num_materials > 1
                         ? vpc->field_offset[vpc->weight_field] : 0;
    ka->nm = vpc->num_materials;
    ka->color_max = vpc->field_max[vpc->color_field] > 0
                        ? (unsigned)vpc->field_max[vpc->color_field] : 0;
    ka->weight_max = vpc->num_materials > 1 &&
                             vpc->field_max[vpc->weight_field] > 0
                         ? (unsigned)vpc->field_max[vpc->weight_field] : 0;
    ka->band = 0;
    ka->band_count = 1;
    ka->min_opacity = (float)vpc->min_opacity;
    ka->max_opacity = vp_ray_cutoff(vpc->max_opacity);
    ka->dc = vpc->dc_enable;
    if (vpc->dc_enable) {
        /* Along a ray depth changes by the same step every slice, so the
         * fog factor relative to the first slice is exp(density*delta*n);
         * the first slice's factor is applied per pixel afterwards. */
        double delta = v->depth_dk - v->depth_di * v->shear_i -
                       v->depth_dj * v->shear_j;
        if (!v->k_ascending)
            delta = -delta;
        ka->dc_step = vpc->dc_density * delta;
        ka->dc_scale = 1.0;
    }
}

typedef struct {
    vpKArgs ka[VP_MAX_THREADS];
    vpKernel kernel;
} vpBands;

static void composite_band(void *arg, int index, int count)
{
    vpBands *b = arg;
    (void)count;
    b->kernel(&b->ka[index]);
}

/* Threads for compositing into ib: a band per thread is pointless below
 * a few bands of rows; the callback shader runs application code, which
 * may not be reentrant. */
int vp_band_threads(const vpContext *vpc, const vpIntImage *ib)
{
    int n = vpc->num_threads;
    if (n > ib->height / (2 * VP_BAND_ROWS))
        n = ib->height / (2 * VP_BAND_ROWS);
    if (vpc->shading_mode == VP_SHADE_CALLBACK || n < 1)
        n = 1;
    return n;
}

/* A shadowed pass: one thread, since every slice reads the buffer all
 * the slices before it wrote. */
static vpResult composite_shadowed(vpContext *vpc, const vpView *v,
                                   const vpRLE *rle, vpIntImage *ib,
                                   vpShadow *sh)
{
    vpKArgs ka;
    vp_kargs_init(vpc, v, rle, ib, &ka);
    ka.sh = sh;
    ka.shadow_table = vpc->shadow_color_table;
    shadow_kernels[vp_kernel_shading(vpc)][vpc->color_channels == 3](&ka);
    vpc->stereo_left_composites = ka.composites;
    vp_shadow_end(vpc, sh);
    return VP_OK;
}

int vp_rec4(const vpContext *vpc)
{
    return vpc->cv->rle_bpv == 4 && vpc->field_offset[vpc->color_field] == 0;
}

vpResult vp_composite(vpContext *vpc, const vpView *v, const vpRLE *rle,
                      vpIntImage *ib)
{
    vpKernel kernel =
        mono_kernels[vp_kernel_shading(vpc)][vpc->color_channels == 3];
    const int n = vp_band_threads(vpc, ib);
    vpShadow sh;
    vpResult r;
    int i;
    if (kernel == comp_g1 && vp_rec4(vpc))
        kernel = comp_g1_r4;
    if ((r = vp_rle_masks(vpc, (vpRLE *)rle)) != VP_OK)
        return vp_error(vpc, r);
    if ((r = vp_shadow_begin(vpc, v, &sh)) != VP_OK) {
        vp_shadow_end(vpc, &sh);
        return r;
    }
    if (sh.on)
        return composite_shadowed(vpc, v, rle, ib, &sh);
    if (n == 1) {
        vpKArgs ka;
        vp_kargs_init(vpc, v, rle, ib, &ka);
        kernel(&ka);
        vpc->stereo_left_composites = ka.composites;
    } else {
        vpBands *b = vp_alloc(vpc, sizeof(*b), "thread bands");
        if (b == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        b->kernel = kernel;
        for (i = 0; i < n; i++) {
            vp_kargs_init(vpc, v, rle, ib, &b->ka[i]);
            b->ka[i].band = i;
            b->ka[i].band_count = n;
        }
        vp_parallel_pool(vpc, n, composite_band, b);
        vpc->stereo_left_composites = 0;
        for (i = 0; i < n; i++)
            vpc->stereo_left_composites += b->ka[i].composites;
        vp_free(vpc, b);
    }
    return VP_OK;
}

