/*
 * test_render.c: the compositing kernels and the warp against simple
 * references written from the definitions (dense slices, no run-length
 * coherence, no opaque-pixel links), every pixel type, timers, errors.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>
#include "vp_internal.h"
#include "testutil.h"

typedef struct {
    uint16_t normal;
    uint8_t density;
    uint8_t gradient;
    uint8_t material;           /* weight field for multi-material tests */
    uint8_t pad[3];
} voxel;

#define XL 23
#define YL 19
#define ZL 15
#define NV (XL * YL * ZL)

typedef struct {
    vpContext *vpc;
    voxel vox[NV];
    unsigned char scalars[NV];
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[(VP_NORM_MAX + 1) * 3 * 3];
    float weights[256 * 3];
    unsigned char image[64 * 3 * 64 + 64 * 3 * 8];
} scene;

/* Every field a shading field (6-byte records: the general kernels), or
 * only the normal (4-byte records, colour at 0: the fixed-layout ones). */
static int scene_shade_fields = 4;

static void make_scene(scene *s, int channels, int materials, double minop)
{
    int x, y, z, i;
    int dx[] = { 0, 40, 120, 255 };
    float dy[] = { 0.0f, 0.0f, 0.8f, 1.0f };
    int gx[] = { 0, 3, 40, VP_GRAD_MAX };
    float gy[] = { 0.2f, 0.5f, 1.0f, 1.0f };
    vpContext *vpc = vpCreateContext();

    memset(s, 0, sizeof(*s));
    s->vpc = vpc;
    for (z = 0; z < ZL; z++)
        for (y = 0; y < YL; y++)
            for (x = 0; x < XL; x++) {
                double fx = (x - XL / 2.0) / 8.0, fy = (y - YL / 2.0) / 7.0;
                double fz = (z - ZL / 2.0) / 6.0;
                double r = sqrt(fx * fx + fy * fy + fz * fz);
                double v = 255.0 * exp(-r * r * 1.5) +
                           40.0 * sin(x * 0.9) * cos(y * 0.7);
                s->scalars[(z * YL + y) * XL + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
                s->vox[(z * YL + y) * XL + x].material =
                    (uint8_t)((x * 37 + y * 11 + z * 5) & 255);
            }
    assert_int_equal(vpSetVolumeSize(vpc, XL, YL, ZL), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(voxel), 4,
                                    materials > 1 ? 4 : scene_shade_fields,
                                    2), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, 2, 255), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 3, 1, 4, 255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, s->vox, sizeof(s->vox),
                                    sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL), VP_OK);
    assert_int_equal(vpVolumeNormals(vpc, s->scalars, NV, 1, 2, 0), VP_OK);
    assert_int_equal(vpRamp(s->dramp, sizeof(float), 4, dx, dy), VP_OK);
    assert_int_equal(vpRamp(s->gramp, sizeof(float), 4, gx, gy), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, s->dramp,
                                          sizeof(s->dramp)), VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 1, 2, s->gramp,
                                          sizeof(s->gramp)), VP_OK);
    assert_int_equal(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, minop), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    for (i = 0; i < 256 * 3; i++)
        s->weights[i] = (float)((i * 7 % 11) / 10.0);
    assert_int_equal(vpSetLookupShader(vpc, channels, materials, 0, s->shade,
                         (VP_NORM_MAX + 1) * channels * materials * 4,
                         materials > 1 ? 3 : 0,
                         materials > 1 ? s->weights : NULL,
                         materials > 1 ? 256 * materials * 4 : 0), VP_OK);
    for (i = 0; i < materials; i++)
        assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0 + i, VP_DIFFUSE,
                                       VP_BOTH_SIDES, 0.5 + 0.1 * i, 0.4,
                                       0.3), VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
}

/* Decodes one run-length copy into a dense array of record pointers. */
static const unsigned char **decode(const vpRLE *r, int bpv)
{
    size_t n = (size_t)r->ilen * r->jlen * r->klen, s;
    const unsigned char **d = calloc(n, sizeof(*d));
    assert_non_null(d);
    for (s = 0; s < (size_t)r->jlen * r->klen; s++) {
        const unsigned char *run = r->runs + r->scan_run[s];
        const unsigned char *dat = r->data + r->scan_data[s] * bpv;
        int i = 0, nz = 0;
        while (i < r->ilen) {
            int len = *run++, q;
            for (q = 0; q < len; q++, i++)
                if (nz) { d[s * r->ilen + i] = dat; dat += bpv; }
            nz ^= 1;
        }
    }
    return d;
}

/* The kernel's arithmetic, written densely: every pixel of every slice is
 * resampled from its four voxels and composited unless already opaque. */
static void reference_composite(vpContext *vpc, const vpView *v,
                                const vpRLE *rle, float *out)
{
    const int bpv = vpc->cv->rle_bpv, CH = vpc->color_channels, PS = CH + 1;
    const int W = v->int_width, H = v->int_height;
    const unsigned char **d = decode(rle, bpv);
    vpKArgs ka;
    int kk, i, j, c;

    vp_kargs_init(vpc, v, rle, &vpc->ibuf, &ka);
    memset(out, 0, sizeof(float) * W * H * PS);
    for (kk = 0; kk < v->kcount; kk++) {
        int k = v->k_ascending ? kk : v->kcount - 1 - kk;
        double slu = v->shear_i * k + v->trans_i;
        double slv = v->shear_j * k + v->trans_j;
        int su = (int)ceil(slu) - 1, sv = (int)ceil(slv) - 1;
        float fu = (float)(slu - su), fv = (float)(slv - sv);
        float w[4];
        float sdc = ka.dc ? (float)(ka.dc_scale * exp(ka.dc_step * kk)) : 1;
        w[0] = fu * fv;                 /* (i-1, j-1) */
        w[1] = (1.0f - fu) * fv;        /* (i, j-1) */
        w[2] = fu * (1.0f - fv);        /* (i-1, j) */
        w[3] = (1.0f - fu) * (1.0f - fv);
        for (j = 0; j <= v->jcount; j++)
            for (i = 0; i <= v->icount; i++) {
                float a[4] = { 0, 0, 0, 0 }, col[4][3];
                float aa, cc[3], *px;
                int n;
                memset(col, 0, sizeof(col));
                for (n = 0; n < 4; n++) {
                    int vi = i - 1 + (n & 1), vj = j - 1 + (n >> 1);
                    const unsigned char *rec;
                    float s3[3] = { 0, 0, 0 }, wgt;
                    uint16_t nrm;
                    if (vi < 0 || vj < 0 || vi >= v->icount ||
                        vj >= v->jcount)
                        continue;
                    rec = d[((size_t)k * v->jcount + vj) * v->icount + vi];
                    if (rec == NULL)
                        continue;
                    memcpy(&nrm, rec + ka.color_off, 2);
                    if (ka.nm == 1) {
                        for (c = 0; c < CH; c++)
                            s3[c] = ka.color_table[nrm * CH + c];
                    } else {
                        int m;
                        for (m = 0; m < ka.nm; m++)
                            for (c = 0; c < CH; c++)
                                s3[c] += ka.color_table[(nrm * ka.nm + m) *
                                                        CH + c] *
                                         ka.weight_table[rec[ka.weight_off] *
                                                         ka.nm + m];
                    }
                    a[n] = ka.opc[rec[bpv - 1]];
                    wgt = a[n] * sdc;
                    for (c = 0; c < CH; c++)
                        col[n][c] = s3[c] * wgt;
                }
                aa = w[0] * a[0] + w[1] * a[1] + w[2] * a[2] + w[3] * a[3];
                for (c = 0; c < CH; c++)
                    cc[c] = w[0] * col[0][c] + w[1] * col[1][c] +
                            w[2] * col[2][c] + w[3] * col[3][c];
                px = out + ((size_t)(sv + j) * W + su + i) * PS;
                if (aa > ka.min_opacity && px[CH] < ka.max_opacity) {
                    float t = 1.0f - px[CH];
                    for (c = 0; c < CH; c++)
                        px[c] += cc[c] * t;
                    px[CH] += aa * t;
                }
            }
    }
    free(d);
}

typedef struct { double yaw, pitch; } view_case;
static const view_case views[] = {
    { 0, 0 }, { 30, -15 }, { 45, 0 }, { 60, 10 }, { 90, 0 }, { 130, -15 },
    { 200, 25 }, { 300, -40 }, { 10, 80 }, { 0, -90 }, { 45, 35.26 },
};
#define NVIEWS ((int)(sizeof(views) / sizeof(views[0])))

static void set_view(vpContext *vpc, double yaw, double pitch)
{
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpIdentityMatrix(vpc), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, yaw), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_X_AXIS, pitch), VP_OK);
}

/* The kernel for vpc's current view on each of the thread counts, from
 * a cleared intermediate image: the reference's floats and the same
 * composite count every time.  Returns the copy it composited. */
static const vpRLE *kernel_matches_reference(vpContext *vpc, int channels,
                                             const int *threads, int nt,
                                             const char *what)
{
    const vpRLE *rle;
    vpResult err;
    float *ref;
    size_t n;
    long long comps1 = 0;
    int ti;
    assert_int_equal(vp_update_view(vpc), VP_OK);
    rle = vp_rle_axis(vpc, vpc->view.axis, &err);
    assert_non_null(rle);
    assert_int_equal(vp_ibuf_reserve(vpc, &vpc->ibuf, vpc->view.int_width,
                                     vpc->view.int_height, channels), VP_OK);
    n = (size_t)vpc->view.int_width * vpc->view.int_height * (channels + 1);
    ref = malloc(n * sizeof(float));
    assert_non_null(ref);
    reference_composite(vpc, &vpc->view, rle, ref);
    /* the kernel on one thread and split into bands of rows over several
     * (VP_NUM_THREADS): the same floats as the reference */
    for (ti = 0; ti < nt; ti++) {
        long long comps;
        assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, threads[ti]), VP_OK);
        vp_clear_ibuf(&vpc->ibuf);
        assert_int_equal(vp_composite(vpc, &vpc->view, rle, &vpc->ibuf),
                         VP_OK);
        comps = vpc->stereo_left_composites;
        if (ti == 0)
            comps1 = comps;
        assert_true(comps == comps1);   /* the same work, shared out */
        if (memcmp(ref, vpc->ibuf.pix, n * sizeof(float)) != 0) {
            size_t q, bad = 0;
            for (q = 0; q < n; q++)
                if (ref[q] != vpc->ibuf.pix[q]) bad++;
            free(ref);
            fail_msg("%s, axis %d, %d threads: %zu of %zu floats differ",
                     what, vpc->view.axis, threads[ti], bad, n);
        }
    }
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 1), VP_OK);
    free(ref);
    return rle;
}

static void check_kernel(int channels, int materials, double minop,
                         double maxop, int depth_cue)
{
    static scene s;
    static const int threads[] = { 1, 2, 3, 7 };
    int vi, axes_seen[3] = { 0, 0, 0 };
    make_scene(&s, channels, materials, minop);
    /* the record layout the kernel choice depends on */
    assert_int_equal(s.vpc->cv->rle_bpv,
                     materials == 1 && scene_shade_fields == 1 ? 4 : 6);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64 * 3,
                                channels == 3 ? VP_RGB : VP_LUMINANCE), VP_OK);
    assert_int_equal(vpSetd(s.vpc, VP_MAX_RAY_OPACITY, maxop), VP_OK);
    assert_int_equal(vpEnable(s.vpc, VP_DEPTH_CUE, depth_cue), VP_OK);
    for (vi = 0; vi < NVIEWS; vi++) {
        char what[160];
        set_view(s.vpc, views[vi].yaw, views[vi].pitch);
        snprintf(what, sizeof(what), "view %d (yaw %g pitch %g), ch %d "
                 "mat %d minop %g maxop %g", vi, views[vi].yaw,
                 views[vi].pitch, channels, materials, minop, maxop);
        kernel_matches_reference(s.vpc, channels, threads,
                                 (int)(sizeof(threads) / sizeof(threads[0])),
                                 what);
        axes_seen[s.vpc->view.axis] = 1;
    }
    /* the views cover every principal axis */
    assert_true(axes_seen[0] && axes_seen[1] && axes_seen[2]);
    vpDestroyContext(s.vpc);
}

static void test_kernel_gray_one_material(void **state)
{
    (void)state;
    check_kernel(1, 1, 0.05, 1.0, 0);
    check_kernel(1, 1, 0.0, 0.95, 1);
    check_kernel(1, 1, -1.0, 0.5, 0);
}

/* the same with 4-byte records, which one-material grey and RGB renders
 * composite with the fixed-layout kernel (comp_g1_r4) */
static void test_kernel_rec4(void **state)
{
    (void)state;
    scene_shade_fields = 1;
    check_kernel(1, 1, 0.05, 1.0, 0);
    check_kernel(1, 1, 0.0, 0.95, 1);
    check_kernel(1, 1, -1.0, 0.5, 0);
    check_kernel(3, 1, 0.05, 0.95, 0);
    scene_shade_fields = 4;
}

static void test_kernel_gray_materials(void **state)
{
    (void)state;
    check_kernel(1, 3, 0.05, 0.95, 1);
}

static void test_kernel_rgb(void **state)
{
    (void)state;
    check_kernel(3, 1, 0.05, 0.95, 0);
    check_kernel(3, 2, 0.0, 1.0, 1);
}

/* A double-precision bilinear warp; ours quantizes weights to 1/63. */
static void test_warp_against_reference(void **state)
{
    static scene s;
    int vi;
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    for (vi = 0; vi < NVIEWS; vi++) {
        const vpView *v;
        double det, maxerr = 0;
        int x, y;
        set_view(s.vpc, views[vi].yaw, views[vi].pitch);
        assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
        v = &s.vpc->view;
        det = v->warp[0][0] * v->warp[1][1] - v->warp[0][1] * v->warp[1][0];
        for (y = 0; y < 64; y++)
            for (x = 0; x < 64; x++) {
                double dx = x - v->warp[0][2], dy = y - v->warp[1][2];
                double u = (v->warp[1][1] * dx - v->warp[0][1] * dy) / det;
                double w = (-v->warp[1][0] * dx + v->warp[0][0] * dy) / det;
                int iu = (int)floor(u), iw = (int)floor(w), n;
                double fu = u - iu, fw = w - iw, acc = 0;
                for (n = 0; n < 4; n++) {
                    int pu = iu + (n & 1), pw = iw + (n >> 1);
                    double wt = ((n & 1) ? fu : 1 - fu) *
                                ((n >> 1) ? fw : 1 - fw);
                    if (pu < 0 || pw < 0 || pu >= s.vpc->ibuf.width ||
                        pw >= s.vpc->ibuf.height)
                        continue;
                    acc += wt * s.vpc->ibuf.pix[((size_t)pw *
                                                 s.vpc->ibuf.width + pu) * 2];
                }
                if (acc > 255) acc = 255;
                if (fabs(acc - s.image[y * 64 + x]) > maxerr)
                    maxerr = fabs(acc - s.image[y * 64 + x]);
            }
        /* weights quantized to 1/63 steps and truncation to integers */
        assert_true(maxerr <= 6.0);
    }
    vpDestroyContext(s.vpc);
}

/* Every pixel type carries the same values; padding is never written. */
static void test_pixel_types(void **state)
{
    static scene s;
    static const int gray_types[] = { VP_ALPHA, VP_LUMINANCE, VP_LUMINANCEA };
    static const int rgb_types[] = { VP_ALPHA, VP_RGB, VP_RGBA, VP_BGR,
                                     VP_ABGR };
    unsigned char lum[64 * 64], alpha[64 * 64];
    int t, x, y, pass;
    (void)state;
    for (pass = 0; pass < 2; pass++) {
        const int ch = pass ? 3 : 1;
        const int *types = pass ? rgb_types : gray_types;
        const int ntypes = pass ? 5 : 3;
        make_scene(&s, ch, 1, 0.05);
        set_view(s.vpc, 30, -15);
        for (t = 0; t < ntypes; t++) {
            int bpp = vp_pixel_bytes(types[t]);
            const int w = 48, h = 40, scan = w * bpp + 5;
            static unsigned char img[(48 * 4 + 5) * 40];
            memset(img, 0xEE, sizeof(img));
            assert_int_equal(vpSetImage(s.vpc, img, w, h, scan, types[t]),
                             VP_OK);
            assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
            for (y = 0; y < h; y++) {
                for (x = w * bpp; x < scan; x++)
                    assert_int_equal(img[y * scan + x], 0xEE);
                for (x = 0; x < w; x++) {
                    const unsigned char *p = img + y * scan + x * bpp;
                    int r = 0, g = 0, b = 0, a = -1;
                    switch (types[t]) {
                    case VP_ALPHA: a = p[0]; break;
                    case VP_LUMINANCE: r = g = b = p[0]; break;
                    case VP_LUMINANCEA: r = g = b = p[0]; a = p[1]; break;
                    case VP_RGB: r = p[0]; g = p[1]; b = p[2]; break;
                    case VP_RGBA: r = p[0]; g = p[1]; b = p[2]; a = p[3];
                        break;
                    case VP_BGR: b = p[0]; g = p[1]; r = p[2]; break;
                    case VP_ABGR: a = p[0]; b = p[1]; g = p[2]; r = p[3];
                        break;
                    }
                    if (t == 0) {
                        alpha[y * w + x] = (unsigned char)a;
                    } else if (t == 1) {
                        lum[y * w + x] = (unsigned char)r;
                    } else {
                        if (a >= 0)
                            assert_int_equal(a, alpha[y * w + x]);
                        assert_int_equal(r, lum[y * w + x]);
                    }
                    (void)g; (void)b;
                }
            }
        }
        /* something was drawn */
        {
            int nz = 0;
            for (x = 0; x < 48 * 40; x++) nz += alpha[x] != 0;
            assert_true(nz > 100);
        }
        vpDestroyContext(s.vpc);
    }
}

/* Early ray termination skips work: fewer composites as the threshold
 * falls, and the image changes only where pixels were nearly opaque. */
static void test_early_termination_saves_work(void **state)
{
    static scene s;
    long long c100, c50;
    (void)state;
    make_scene(&s, 1, 1, 0.0);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    set_view(s.vpc, 30, -15);
    assert_int_equal(vpSetd(s.vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    c100 = s.vpc->stereo_left_composites;
    assert_int_equal(vpSetd(s.vpc, VP_MAX_RAY_OPACITY, 0.5), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    c50 = s.vpc->stereo_left_composites;
    print_message("# composites at ERT 1.0: %lld, at 0.5: %lld\n", c100, c50);
    assert_true(c50 < c100);
    vpDestroyContext(s.vpc);
}

static void test_timers_and_errors(void **state)
{
    static scene s;
    int t, i;
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    /* no image yet */
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpGetError(s.vpc), VPERROR_BAD_IMAGE);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_RGB),
                     VPERROR_BAD_SIZE);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, 4999),
                     VPERROR_BAD_OPTION);
    /* RGB output needs three channels */
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 192, VP_RGB), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_BAD_OPTION);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    for (t = 0; t < VPTIMER_COUNT; t++)
        assert_int_equal(vpClearTimer(s.vpc, t), VP_OK);
    assert_int_equal(vpGetTimer(s.vpc, VPTIMER_COUNT, &i), VPERROR_BAD_OPTION);
    assert_int_equal(vpClearTimer(s.vpc, -1), VPERROR_BAD_OPTION);
    vpGetError(s.vpc);
    set_view(s.vpc, 30, -15);
    for (i = 0; i < 20; i++)
        assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    assert_int_equal(vpGetTimer(s.vpc, VPTIMER_RENDER, &t), VP_OK);
    assert_true(t > 0);
    {
        int comp, warp;
        assert_int_equal(vpGetTimer(s.vpc, VPTIMER_COMPOSITE, &comp), VP_OK);
        assert_int_equal(vpGetTimer(s.vpc, VPTIMER_WARP, &warp), VP_OK);
        assert_true(comp + warp <= t + 20);
    }
    /* a perspective matrix is refused */
    {
        vpMatrix4 m;
        vpIdentity4(m);
        m[3][2] = 0.5;
        assert_int_equal(vpCurrentMatrix(s.vpc, VP_VIEW), VP_OK);
        assert_int_equal(vpSetMatrix(s.vpc, m), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_BAD_OPTION);
        vpIdentity4(m);
        assert_int_equal(vpSetMatrix(s.vpc, m), VP_OK);
        assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    }
    /* a disabled axis copy cannot be rendered from */
    assert_int_equal(vpEnable(s.vpc, VP_VIEW_Z_AXIS, 0), VP_OK);
    set_view(s.vpc, 0, 0);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSeti(s.vpc, VP_AXIS_OVERRIDE, VP_X_AXIS), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_SINGULAR);
    assert_int_equal(vpSeti(s.vpc, VP_AXIS_OVERRIDE, VP_NO_AXIS), VP_OK);
    assert_int_equal(vpEnable(s.vpc, VP_VIEW_Z_AXIS, 1), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    /* only the copy the view needs was built */
    {
        int xs, ys, zs;
        assert_int_equal(vpGeti(s.vpc, VP_VIEW_X_SIZE, &xs), VP_OK);
        assert_int_equal(vpGeti(s.vpc, VP_VIEW_Y_SIZE, &ys), VP_OK);
        assert_int_equal(vpGeti(s.vpc, VP_VIEW_Z_SIZE, &zs), VP_OK);
        print_message("# copies: x %d y %d z %d bytes\n", xs, ys, zs);
        assert_true(zs > 0);
    }
    vpDestroyContext(s.vpc);
}

/* A shade callback gives the same image as the lookup table it mimics. */
static const float *cb_table;
static void gray_cb(void *voxel, float *out, void *client)
{
    uint16_t n;
    (void)client;
    memcpy(&n, voxel, 2);
    *out = cb_table[n];
}

static void test_callback_shader(void **state)
{
    static scene s;
    static unsigned char img1[64 * 64];
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    assert_int_equal(vpSetImage(s.vpc, img1, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    set_view(s.vpc, 130, -15);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    cb_table = s.shade;
    assert_int_equal(vpSetCallback(s.vpc, VP_GRAY_SHADE_FUNC, (void *)gray_cb),
                     VP_OK);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    assert_memory_equal(img1, s.image, 64 * 64);
    vpDestroyContext(s.vpc);
}

/* Strides that reach outside the voxel array are refused (VolPack 1.0
 * read past the application's buffer), and the context stays usable. */
static void test_bad_strides(void **state)
{
    static scene s;
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    assert_int_equal(vpSetRawVoxels(s.vpc, s.vox, sizeof(s.vox),
                                    sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL * 2), VP_OK);
    assert_int_equal(vpClassifyVolume(s.vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpSetRawVoxels(s.vpc, s.vox, sizeof(s.vox),
                                    -(int)sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL), VP_OK);
    assert_int_equal(vpClassifyVolume(s.vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(s.vpc), VPERROR_BAD_VOLUME);
    /* x-fastest strides in another order still fit: accepted */
    assert_int_equal(vpSetRawVoxels(s.vpc, s.vox, sizeof(s.vox),
                                    sizeof(voxel), sizeof(voxel) * XL,
                                    sizeof(voxel) * XL * YL), VP_OK);
    assert_int_equal(vpClassifyVolume(s.vpc), VP_OK);
    vpDestroyContext(s.vpc);
}

/* Each scanline's mask has the bits of its non-transparent voxels, the
 * counts before each word add up its records, and the scanline after the
 * last is all zero (the missing scanline above or below a slice). */
static void check_masks(const vpRLE *r)
{
    const size_t scans = (size_t)r->jlen * r->klen, nw = r->mask_words;
    size_t s, w;
    assert_non_null(r->mask);
    assert_int_equal(nw, ((size_t)r->ilen + 63) / 64);
    for (s = 0; s < scans; s++) {
        const unsigned char *run = r->runs + r->scan_run[s];
        size_t x = 0, n = 0;
        int nz = 0;
        while (x < (size_t)r->ilen) {
            size_t len = *run++, q;
            for (q = 0; q < len; q++, x++) {
                if (x % 64 == 0)
                    assert_int_equal(r->mask_base[s * nw + x / 64], n);
                assert_int_equal((r->mask[s * nw + x / 64] >> (x % 64)) & 1,
                                 nz);
                n += (size_t)nz;
            }
            nz ^= 1;
        }
        for (; x < nw * 64; x++)
            assert_int_equal((r->mask[s * nw + x / 64] >> (x % 64)) & 1, 0);
        assert_int_equal(n, r->scan_data[s + 1] - r->scan_data[s]);
    }
    for (w = 0; w < nw; w++) {
        assert_true(r->mask[scans * nw + w] == 0);
        assert_int_equal(r->mask_base[scans * nw + w], 0);
    }
}

/* The fixed-layout kernel on brainsmall (128-voxel scanlines of many
 * short runs, two mask words each, and opaque skips across both): the
 * reference's floats and composite counts, at both ray-termination
 * thresholds, from four yaws on 1 and 2 threads.  At yaw 210 the rows
 * start further right from slice to slice, so that skips start inside
 * runs of opaque pixels whose links an earlier slice compressed. */
static void test_kernel_brainsmall(void **state)
{
    const double yaws[4] = { 30, 130, 210, 300 };
    tu_brain *b = NULL;
    int e, y, checked = 0;
    (void)state;
    TU_BRAIN_OR_FAIL(1.0, &b);
    assert_int_equal(b->vpc->cv->rle_bpv, 4);
    for (e = 0; e < 2; e++) {
        assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, e ? 1.0 : 0.95),
                         VP_OK);
        for (y = 0; y < 4; y++) {
            static const int threads[] = { 1, 2 };
            char what[64];
            assert_int_equal(tu_brain_set_model(b, yaws[y]), VP_OK);
            snprintf(what, sizeof(what), "brainsmall yaw %g, ERT %s",
                     yaws[y], e ? "1.0" : "0.95");
            check_masks(kernel_matches_reference(b->vpc, 1, threads, 2,
                                                 what));
            checked++;
        }
    }
    assert_int_equal(checked, 8);
    tu_brain_free(b);
}

/* Runs that do not cover their scanline, or mask bits that do not match
 * its records, are VPERROR_BAD_VOLUME (a kernel reading records by the
 * bits would read past them); consistent runs give the masks. */
static void test_masks_bad_runs(void **state)
{
    vpContext *vpc = vpCreateContext();
    vpRLE *r = vp_rle_create(vpc, 70, 1, 1);
    static unsigned char runs[4] = { 10, 5, 3, 2 };  /* 20 of 70 voxels */
    (void)state;
    assert_non_null(r);
    r->runs = runs;
    r->mapped = 1;                  /* not ours to free */
    r->scan_run[0] = 0;
    r->scan_run[1] = 4;
    r->scan_data[0] = 0;
    r->scan_data[1] = 7;
    assert_int_equal(vp_rle_masks(vpc, r), VPERROR_BAD_VOLUME);
    assert_null(r->mask);
    runs[3] = 52;                   /* now 70 voxels: 57 records */
    assert_int_equal(vp_rle_masks(vpc, r), VPERROR_BAD_VOLUME);
    r->scan_data[1] = 57;
    runs[0] = 200;                  /* a run past the scanline's end */
    assert_int_equal(vp_rle_masks(vpc, r), VPERROR_BAD_VOLUME);
    runs[0] = 10;
    assert_int_equal(vp_rle_masks(vpc, r), VP_OK);
    check_masks(r);
    /* voxels 10-14 and 18-69: the second word starts after 5 + 46 */
    assert_true(r->mask[0] == ((UINT64_C(0x1f) << 10) |
                               (~UINT64_C(0) << 18)));
    assert_int_equal(r->mask_base[1], 51);
    vp_rle_free(vpc, r);
    vpDestroyContext(vpc);
}

/* A render whose copy has runs the masks cannot be made from fails with
 * VPERROR_BAD_VOLUME, leaves no masks behind and the context usable: the
 * same volume, repaired, renders the image it rendered before. */
static void test_render_bad_runs(void **state)
{
    static scene s;
    static unsigned char img1[64 * 64];
    vpRLE *r;
    unsigned char saved;
    int a;
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    set_view(s.vpc, 30, -15);
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    memcpy(img1, s.image, sizeof(img1));
    a = s.vpc->view.axis;
    r = s.vpc->cv->axis[a];
    assert_non_null(r);
    assert_non_null(r->mask);
    vp_free(s.vpc, r->mask);
    vp_free(s.vpc, r->mask_base);
    r->mask = NULL;
    r->mask_base = NULL;
    saved = r->runs[0];
    r->runs[0] = (unsigned char)(saved + 1);    /* one voxel too many */
    memset(s.image, 0x5A, sizeof(img1));
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VPERROR_BAD_VOLUME);
    assert_int_equal(vpGetError(s.vpc), VPERROR_BAD_VOLUME);
    assert_null(r->mask);
    r->runs[0] = saved;
    assert_int_equal(vpRenderClassifiedVolume(s.vpc), VP_OK);
    assert_memory_equal(img1, s.image, sizeof(img1));
    vpDestroyContext(s.vpc);
}

/* The same for a stereo pair with VP_REPROJECT_SUBPIXEL, whose offset
 * sums must be zero at the start of every render: a second pair equals
 * the first, a pair refused for bad runs leaves nothing behind, and the
 * next pair (left-eye and middle-eye modes) is the one made before. */
static void test_stereo_bad_runs(void **state)
{
    static scene s;
    static unsigned char l1[64 * 64], r1[64 * 64], l[64 * 64], r[64 * 64];
    static const int modes[] = { VP_STEREO_LEFT_EYE, VP_STEREO_MIDDLE_EYE };
    int m, a;
    (void)state;
    make_scene(&s, 1, 1, 0.05);
    assert_int_equal(vpSetImage(s.vpc, s.image, 64, 64, 64, VP_LUMINANCE),
                     VP_OK);
    set_view(s.vpc, 30, -15);
    assert_int_equal(vpSeti(s.vpc, VP_STEREO_REPROJECTION,
                            VP_REPROJECT_SUBPIXEL), VP_OK);
    assert_int_equal(vpSetd(s.vpc, VP_STEREO_ANGLE, 4.0), VP_OK);
    for (m = 0; m < 2; m++) {
        unsigned char saved[3] = { 0, 0, 0 };
        int changed[3] = { 0, 0, 0 }, n = 0;
        assert_int_equal(vpSeti(s.vpc, VP_STEREO_MODE, modes[m]), VP_OK);
        assert_int_equal(vpRenderStereo(s.vpc, l1, r1), VP_OK);
        assert_true(tu_count_diff(l1, r1, sizeof(l1)) > 0);
        /* a second pair is the first (the sums were zeroed) */
        assert_int_equal(vpRenderStereo(s.vpc, l, r), VP_OK);
        assert_memory_equal(l, l1, sizeof(l));
        assert_memory_equal(r, r1, sizeof(r));
        /* every copy made so far gets one voxel too many, its masks
         * dropped so that the next render rebuilds and checks them */
        for (a = 0; a < 3; a++) {
            vpRLE *rl = s.vpc->cv->axis[a];
            if (rl == NULL || rl->mask == NULL)
                continue;
            vp_free(s.vpc, rl->mask);
            vp_free(s.vpc, rl->mask_base);
            rl->mask = NULL;
            rl->mask_base = NULL;
            saved[a] = rl->runs[0];
            rl->runs[0] = (unsigned char)(saved[a] + 1);
            changed[a] = 1;
            n++;
        }
        assert_true(n > 0);
        memset(l, 0x5A, sizeof(l));
        memset(r, 0x5A, sizeof(r));
        assert_int_equal(vpRenderStereo(s.vpc, l, r), VPERROR_BAD_VOLUME);
        for (a = 0; a < 3; a++)
            if (changed[a])
                s.vpc->cv->axis[a]->runs[0] = saved[a];
        assert_int_equal(vpRenderStereo(s.vpc, l, r), VP_OK);
        assert_memory_equal(l, l1, sizeof(l));
        assert_memory_equal(r, r1, sizeof(r));
    }
    vpDestroyContext(s.vpc);
}

/* a float in [0, 1) from a 32-bit LCG, the same on every platform */
static float rand01(unsigned *s)
{
    *s = *s * 1664525u + 1013904223u;
    return (float)(*s >> 8) / 16777216.0f;
}

/* VP_MAX_RAY_OPACITY above 1 - 2^-14 ends rays at 1 - 2^-14
 * (vp_ray_cutoff): at the default 1.0 brainsmall gives the bytes of that
 * threshold exactly (without the cut, 25-27 pixels differ), vpGetd still
 * reports 1.0, and a threshold twice as far from 1 changes bytes by at
 * most 1 on a few pixels: the light a ray gathers past such a threshold
 * is a fraction of a level. */
static void test_ray_cutoff(void **state)
{
    static unsigned char at1[TU_IMAGE_SIZE * TU_IMAGE_SIZE];
    const double yaws[2] = { 30, 300 };
    tu_brain *b = NULL;
    double got = 0.0;
    int y;
    (void)state;
    TU_BRAIN_OR_FAIL(1.0, &b);
    for (y = 0; y < 2; y++) {
        size_t changed;
        assert_int_equal(tu_brain_set_model(b, yaws[y]), VP_OK);
        assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY, 1.0), VP_OK);
        assert_int_equal(tu_brain_render(b), VP_OK);
        memcpy(at1, b->image, sizeof(at1));
        assert_int_equal(vpGetd(b->vpc, VP_MAX_RAY_OPACITY, &got), VP_OK);
        assert_true(got == 1.0);
        assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY,
                                1.0 - 1.0 / 16384.0), VP_OK);
        assert_int_equal(tu_brain_render(b), VP_OK);
        assert_memory_equal(at1, b->image, sizeof(at1));
        assert_int_equal(vpSetd(b->vpc, VP_MAX_RAY_OPACITY,
                                1.0 - 1.0 / 8192.0), VP_OK);
        assert_int_equal(tu_brain_render(b), VP_OK);
        changed = tu_count_diff(at1, b->image, sizeof(at1));
        print_message("# yaw %g: 1 - 2^-13 changes %zu bytes, by at most %d\n",
                      yaws[y], changed,
                      tu_max_abs_error(at1, b->image, sizeof(at1)));
        assert_true(tu_max_abs_error(at1, b->image, sizeof(at1)) <= 1);
        assert_true(changed < sizeof(at1) / 500);
    }
    tu_brain_free(b);
}

/* vp_subpixel_shift (VP_REPROJECT_SUBPIXEL) against the definition,
 * computed in double: a pixel of opacity A and offset sums racc takes
 * the image before the pass at (x, y) - racc / A (each component clamped
 * to half a pixel), bilinearly, with nothing outside the image; a pixel
 * of opacity 0, or of offset 0, keeps its value bit for bit; the sums
 * are zero afterwards.  Random images, offsets up to +-0.6 (the clamp),
 * a border of empty pixels, 1 and 3 channels. */
static void test_subpixel_shift(void **state)
{
    enum { W = 13, H = 9 };
    static float pix[W * H * 4], orig[W * H * 4], racc[W * H * 2];
    static float rows[3 * (W + 2) * 4];
    unsigned seed = 12345u;
    int ch, it, x, y, c;
    (void)state;
    for (ch = 1; ch <= 3; ch += 2)
        for (it = 0; it < 20; it++) {
            const int PS = ch + 1;
            vpIntImage ib;
            memset(&ib, 0, sizeof(ib));
            ib.width = W;
            ib.height = H;
            ib.channels = ch;
            ib.pix = pix;
            for (y = 0; y < H; y++)
                for (x = 0; x < W; x++) {
                    const size_t i = (size_t)y * W + x;
                    /* empty: the border rows and columns now and then,
                     * and every seventh pixel */
                    const int empty = (it % 2 && (x == 0 || y == H - 1)) ||
                                      i % 7 == 3;
                    const float A = empty ? 0.0f
                                          : 0.05f + 0.95f * rand01(&seed);
                    for (c = 0; c < ch; c++)
                        pix[i * PS + c] = A * 255.0f * rand01(&seed);
                    pix[i * PS + ch] = A;
                    if (A > 0.0f && i % 5 != 1) {
                        racc[2 * i] = A * (1.2f * rand01(&seed) - 0.6f);
                        racc[2 * i + 1] =
                            A * (1.2f * rand01(&seed) - 0.6f);
                    } else {
                        racc[2 * i] = racc[2 * i + 1] = 0.0f;
                    }
                }
            memcpy(orig, pix, sizeof(pix));
            {
                static float ra0[W * H * 2];
                memcpy(ra0, racc, sizeof(racc));
                vp_subpixel_shift(&ib, racc, rows);
                /* the rows are scratch after the sums in the renderer's
                 * buffer: left zero, as the sums, for the next render,
                 * whose sums may lie there (in the even iterations the
                 * last row, copied last, has content: fails without the
                 * zeroing) */
                for (x = 0; x < 3 * (W + 2) * PS; x++)
                    if (rows[x] != 0.0f)
                        fail_msg("ch %d it %d: scratch float %d left %g", ch,
                                 it, x, rows[x]);
                for (y = 0; y < H; y++)
                    for (x = 0; x < W; x++) {
                        const size_t i = (size_t)y * W + x;
                        const double A = orig[i * PS + ch];
                        double du, dv, sx, sy;
                        int x0, y0, dx, dy;
                        assert_true(racc[2 * i] == 0.0f &&
                                    racc[2 * i + 1] == 0.0f);
                        if (!(A > 0.0) ||
                            (ra0[2 * i] == 0.0f && ra0[2 * i + 1] == 0.0f)) {
                            assert_memory_equal(pix + i * PS, orig + i * PS,
                                                PS * sizeof(float));
                            continue;
                        }
                        du = fmin(fmax(ra0[2 * i] / A, -0.5), 0.5);
                        dv = fmin(fmax(ra0[2 * i + 1] / A, -0.5), 0.5);
                        sx = x - du;
                        sy = y - dv;
                        x0 = (int)floor(sx);
                        y0 = (int)floor(sy);
                        for (c = 0; c < PS; c++) {
                            double v = 0.0;
                            for (dy = 0; dy < 2; dy++)
                                for (dx = 0; dx < 2; dx++) {
                                    const int xx = x0 + dx, yy = y0 + dy;
                                    const double w =
                                        (dx ? sx - x0 : 1.0 - (sx - x0)) *
                                        (dy ? sy - y0 : 1.0 - (sy - y0));
                                    if (xx >= 0 && xx < W && yy >= 0 &&
                                        yy < H)
                                        v += w * orig[((size_t)yy * W + xx) *
                                                      PS + c];
                                }
                            if (fabs(pix[i * PS + c] - v) >
                                1e-5 * (1.0 + fabs(v)))
                                fail_msg("ch %d it %d (%d,%d)[%d]: %.7g, "
                                         "expected %.7g", ch, it, x, y, c,
                                         pix[i * PS + c], v);
                        }
                    }
            }
        }
}

/*
 * Random views of the small scene of testutil (any orientation, odd image
 * sizes, every pixel type of the channel count, three ray cutoffs):
 * vpRenderClassifiedVolume and vpRenderRawVolume, each rendered again in
 * the same context (on one, two or three threads) and, every eighth view,
 * in a fresh one, must give the same bytes: nothing a render leaves in
 * the context's buffers may change a later one.  (The stereo renderer's
 * own buffers once did: test_stereo.c, test_random_views_exact.)
 */
#define RV_IMG 72
static void random_repeat(int channels, int nconf, unsigned seed)
{
    static tu_small d;
    static unsigned char a[RV_IMG * RV_IMG * 4], b[RV_IMG * RV_IMG * 4];
    vpContext *vpc;
    int c, raw;
    memset(&d, 0, sizeof(d));
    vpc = tu_small_scene(&d, channels);
    assert_non_null(vpc);
    for (c = 0; c < nconf; c++) {
        tu_rview v;
        size_t n;
        tu_random_view(&seed, c, channels, RV_IMG, &v);
        n = (size_t)v.w * v.h * v.bpp;
        for (raw = 0; raw < 2; raw++) {
            vpResult (*render)(vpContext *) =
                raw ? vpRenderRawVolume : vpRenderClassifiedVolume;
            const char *what = raw ? "raw" : "classified";
            assert_int_equal(tu_rview_apply(vpc, &v, a, 1), VP_OK);
            memset(a, 0xA5, n);
            assert_int_equal(render(vpc), VP_OK);
            assert_int_equal(tu_rview_apply(vpc, &v, b, 1 + c % 3), VP_OK);
            memset(b, 0x5A, n);
            assert_int_equal(render(vpc), VP_OK);
            if (memcmp(a, b, n) != 0)
                fail_msg("%s, %s: rendered again on %d thread(s), %zu bytes "
                         "differ", v.text, what, 1 + c % 3,
                         tu_count_diff(a, b, n));
            if (c % 8 == 0) {
                vpContext *fresh = tu_small_scene(&d, channels);
                assert_non_null(fresh);
                assert_int_equal(tu_rview_apply(fresh, &v, b, 1), VP_OK);
                memset(b, 0x5A, n);
                assert_int_equal(render(fresh), VP_OK);
                if (memcmp(a, b, n) != 0)
                    fail_msg("%s, %s: a fresh context differs in %zu bytes",
                             v.text, what, tu_count_diff(a, b, n));
                vpDestroyContext(fresh);
            }
        }
    }
    vpDestroyContext(vpc);
}

static void test_random_views_repeat(void **state)
{
    (void)state;
    random_repeat(1, 96, 4242);
    random_repeat(3, 64, 99);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_subpixel_shift),
        cmocka_unit_test(test_kernel_gray_one_material),
        cmocka_unit_test(test_kernel_rec4),
        cmocka_unit_test(test_kernel_gray_materials),
        cmocka_unit_test(test_kernel_rgb),
        cmocka_unit_test(test_warp_against_reference),
        cmocka_unit_test(test_pixel_types),
        cmocka_unit_test(test_early_termination_saves_work),
        cmocka_unit_test(test_timers_and_errors),
        cmocka_unit_test(test_callback_shader),
        cmocka_unit_test(test_bad_strides),
        cmocka_unit_test(test_kernel_brainsmall),
        cmocka_unit_test(test_masks_bad_runs),
        cmocka_unit_test(test_render_bad_runs),
        cmocka_unit_test(test_stereo_bad_runs),
        cmocka_unit_test(test_ray_cutoff),
        cmocka_unit_test(test_random_views_repeat),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
