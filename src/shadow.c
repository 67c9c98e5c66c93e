/*
 * shadow.c: VolPack's shadows.  The shadow light looks at the volume
 * along its own direction with the camera's principal axis, so its view
 * is a second shear of the same slices: a shadow buffer (opacity only)
 * plays the light's intermediate image.  While slice kk is composited the
 * buffer holds the light-corrected opacity of the slices before
 * kk - VP_SHADOW_BIAS in compositing order, and each voxel of slice kk is
 * shaded with colour + shadow_colour * (1 - buffer opacity under it).
 * The bias keeps a surface from shadowing itself.
 *
 * The buffer's resampling is the compositing kernel's: buffer pixel su+p
 * takes voxels p-1 and p of scanlines j-1 and j with the slice's bilinear
 * weights, and a voxel reads the buffer bilinearly at its own position, so
 * light that passes between voxels is neither lost nor doubled.
 */
#include <math.h>
#include <string.h>
#include "vp_internal.h"


vpResult vp_shadow_view(const vpContext *vpc, const vpView *v,
                        vpShadowView *sv)
{
    vpMatrix4 inv;
    vpVector3 o;
    double d[3], dk, wi, wj, L;
    const int l = vpc->shadow_light_num - VP_LIGHT0;
    int q;

    if (l < 0 || l >= VP_MAX_LIGHTS)
        return VPERROR_BAD_OPTION;
    if (vp_matrix_invert(inv, (const double (*)[4])
                         vpc->transforms[VP_MODEL]) != VP_OK)
        return VPERROR_SINGULAR;
    /* object space, as vpShadeTable sees it: the vector points from the
     * light, so it is the direction the light travels */
    vp_to_object(o, inv, vpc->light_vector[l]);
    if (o[0] == 0.0 && o[1] == 0.0 && o[2] == 0.0)
        return VPERROR_SINGULAR;
    for (q = 0; q < 3; q++)
        d[q] = o[vp_axis_perm[v->axis][q]];
    dk = d[2];
    /* the light must meet the slices in the order the camera composites
     * them (it shines from the viewer's side of the slices) */
    if (fabs(dk) < 1e-6 || (dk > 0.0) != (v->k_ascending != 0))
        return VPERROR_BAD_SHADOW;
    sv->shear_i = -d[0] / dk;
    sv->shear_j = -d[1] / dk;
    wi = ceil((v->kcount - 1) * fabs(sv->shear_i));
    wj = ceil((v->kcount - 1) * fabs(sv->shear_j));
    if (v->icount + 1 + wi > 32767.0 || v->jcount + 1 + wj > 32767.0)
        return VPERROR_LIMIT_EXCEEDED;
    sv->width = v->icount + 1 + (int)wi;
    sv->height = v->jcount + 1 + (int)wj;
    sv->trans_i = sv->shear_i >= 0.0 ? 1.0
                                     : 1.0 - sv->shear_i * (v->kcount - 1);
    sv->trans_j = sv->shear_j >= 0.0 ? 1.0
                                     : 1.0 - sv->shear_j * (v->kcount - 1);
    /* the light crosses its own path length of material per slice */
    L = sqrt(1.0 + sv->shear_i * sv->shear_i + sv->shear_j * sv->shear_j);
    for (q = 0; q < 256; q++)
        sv->opac_correct[q] = (float)(1.0 - pow(1.0 - q / 255.0, L));
    return VP_OK;
}

/* A slice's position in the buffer: first pixel (su, sv), clamped into
 * the buffer as the kernel clamps, and the bilinear fractions. */
static void slice_place(const vpShadow *sh, int k, int *su, int *sv,
                        float *fu, float *fv)
{
    const double u = sh->view.shear_i * k + sh->view.trans_i;
    const double w = sh->view.shear_j * k + sh->view.trans_j;
    int a = (int)ceil(u) - 1, b = (int)ceil(w) - 1;
    *fu = (float)(u - a);
    *fv = (float)(w - b);
    if (a > sh->view.width - 1 - sh->icount) a = sh->view.width - 1 - sh->icount;
    if (b > sh->view.height - 1 - sh->jcount) b = sh->view.height - 1 - sh->jcount;
    if (a < 0) a = 0;
    if (b < 0) b = 0;
    *su = a;
    *sv = b;
}

vpResult vp_shadow_begin(vpContext *vpc, const vpView *v, vpShadow *sh)
{
    size_t n, need;
    vpResult r;
    int use;

    memset(sh, 0, sizeof(*sh));
    if (!vpc->enable_shadows || vpc->shading_mode == VP_SHADE_CALLBACK)
        return VP_OK;   /* VolPack has no shadowed callback kernel either */
    if ((r = vp_check_shadow(vpc, &use)) != VP_OK || !use)
        return r;
    /* VolPack returns a bad light direction without recording it */
    if ((r = vp_shadow_view(vpc, v, &sh->view)) != VP_OK)
        return r == VPERROR_BAD_SHADOW ? r : vp_error(vpc, r);
    sh->icount = v->icount;
    sh->jcount = v->jcount;
    sh->bias = vpc->shadow_bias;
    n = (size_t)sh->view.width * sh->view.height;
    if (n > vpc->shadow_cap) {
        /* the size hints, as for the intermediate image, only make the
         * first allocation big enough for the views to come */
        const size_t hint = (size_t)vpc->shadow_width_hint *
                            (size_t)vpc->shadow_height_hint;
        const size_t cap = hint > n ? hint : n;
        float *b = vp_alloc(vpc, cap * sizeof(float), "shadow buffer");
        if (b == NULL)
            return vp_error(vpc, VPERROR_NO_MEMORY);
        vp_free(vpc, vpc->shadow_buf);
        vpc->shadow_buf = b;
        vpc->shadow_cap = cap;
    }
    memset(vpc->shadow_buf, 0, n * sizeof(float));
    vpc->shadow_width = sh->view.width;
    vpc->shadow_height = sh->view.height;
    sh->buf = vpc->shadow_buf;
    /* the light let through at each voxel of one slice, and the opacity
     * of the slice being added to the buffer */
    need = (size_t)v->icount * v->jcount;
    sh->sf = vp_alloc(vpc, 2 * need * sizeof(float), "shadow slice");
    if (sh->sf == NULL)
        return vp_error(vpc, VPERROR_NO_MEMORY);
    sh->dense = sh->sf + need;
    sh->on = 1;
    return VP_OK;
}

void vp_shadow_end(vpContext *vpc, vpShadow *sh)
{
    vp_free(vpc, sh->sf);
    sh->sf = sh->dense = NULL;
}

/* Adds slice k to the buffer: "over", opacity only, the light's own
 * opacity correction. */
static void accumulate(const vpKArgs *ka, vpShadow *sh, int k)
{
    const vpRLE *rle = ka->rle;
    const int I = sh->icount, J = sh->jcount, bpv = ka->bpv;
    const int W = sh->view.width;
    float *A = sh->dense;
    int su, sv, j, p;
    float fu, fv, wTL, wTR, wBL, wBR;

    for (j = 0; j < J; j++) {
        const size_t s = (size_t)k * J + j;
        const unsigned char *r = rle->runs + rle->scan_run[s];
        const unsigned char *d = rle->data + rle->scan_data[s] * bpv;
        float *row = A + (size_t)j * I;
        int i = 0, nz = 0;
        while (i < I) {
            int len = *r++, n;
            if (len > I - i)
                len = I - i;        /* a corrupt run cannot overrun */
            if (nz)
                for (n = 0; n < len; n++, d += bpv)
                    row[i + n] = sh->view.opac_correct[d[bpv - 1]];
            else
                for (n = 0; n < len; n++)
                    row[i + n] = 0.0f;
            i += len;
            nz ^= 1;
        }
    }
    slice_place(sh, k, &su, &sv, &fu, &fv);
    wTL = fu * fv;
    wBL = fu * (1.0f - fv);
    wTR = (1.0f - fu) * fv;
    wBR = (1.0f - fu) * (1.0f - fv);
    for (j = 0; j <= J; j++) {
        const float *top = j > 0 ? A + (size_t)(j - 1) * I : NULL;
        const float *bot = j < J ? A + (size_t)j * I : NULL;
        float *px = sh->buf + (size_t)(sv + j) * W + su;
        for (p = 0; p <= I; p++) {
            float a = 0.0f;
            if (top != NULL) {
                if (p > 0) a += wTL * top[p - 1];
                if (p < I) a += wTR * top[p];
            }
            if (bot != NULL) {
                if (p > 0) a += wBL * bot[p - 1];
                if (p < I) a += wBR * bot[p];
            }
            if (a > 0.0f)
                px[p] += a * (1.0f - px[p]);
        }
    }
}

void vp_shadow_slice(const vpKArgs *ka, vpShadow *sh, int kk)
{
    const vpView *v = ka->v;
    const int I = sh->icount, J = sh->jcount, W = sh->view.width;
    const int k = vp_view_slice(v, kk);
    int su, sv, i, j;
    float fu, fv;

    if (kk - sh->bias >= 0) {
        const int ks = kk - sh->bias;
        accumulate(ka, sh, vp_view_slice(v, ks));
    }
    /* voxel i of slice k sits fu past buffer pixel su+i (and fv below
     * sv+j): read the buffer there */
    slice_place(sh, k, &su, &sv, &fu, &fv);
    for (j = 0; j < J; j++) {
        const float *b0 = sh->buf + (size_t)(sv + j) * W + su;
        const float *b1 = b0 + W;
        float *out = sh->sf + (size_t)j * I;
        for (i = 0; i < I; i++) {
            const float s0 = b0[i] + fu * (b0[i + 1] - b0[i]);
            const float s1 = b1[i] + fu * (b1[i + 1] - b1[i]);
            out[i] = 1.0f - (s0 + fv * (s1 - s0));
        }
    }
}
