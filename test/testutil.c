/*
 * testutil.c: helpers shared by the volpack-stereo tests (see testutil.h).
 */
#define _POSIX_C_SOURCE 200809L

#include "testutil.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ------------------------------------------------------------------ */
/* PGM                                                                  */
/* ------------------------------------------------------------------ */

/* Reads one header integer, skipping white space and '#' comments. */
static int pgm_int(FILE *fp, int *value)
{
    int c, v = 0, digits = 0;

    for (;;) {
        c = getc(fp);
        if (c == '#') {
            while (c != '\n' && c != EOF)
                c = getc(fp);
        } else if (c == EOF || !isspace(c)) {
            break;
        }
    }
    while (c != EOF && isdigit(c)) {
        if (v > 100000000)
            return -1;
        v = v * 10 + (c - '0');
        digits++;
        c = getc(fp);
    }
    if (digits == 0)
        return -1;
    /* exactly one white-space byte ends the header's last number */
    if (c != EOF && !isspace(c))
        return -1;
    *value = v;
    return 0;
}

#ifndef VP_TOP_SRCDIR
#define VP_TOP_SRCDIR "."
#endif

const char *tu_corpus_dir(void)
{
    static char path[4096];
    const char *top = getenv("VP_TOP_SRCDIR");
    snprintf(path, sizeof(path), "%s/test/corpus",
             top != NULL && *top != '\0' ? top : VP_TOP_SRCDIR);
    return path;
}

unsigned char *tu_read_file(const char *dir, const char *name, size_t *size)
{
    char path[4400];
    FILE *f;
    unsigned char *b = NULL;
    long len;

    *size = 0;
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    if (fseek(f, 0, SEEK_END) == 0 && (len = ftell(f)) >= 0 &&
        fseek(f, 0, SEEK_SET) == 0 &&
        (b = malloc((size_t)len + 1)) != NULL) {
        if (fread(b, 1, (size_t)len, f) == (size_t)len) {
            *size = (size_t)len;
        } else {
            free(b);
            b = NULL;
        }
    }
    fclose(f);
    return b;
}

int tu_read_pgm_stream(FILE *fp, tu_image *img)
{
    int w, h, maxval;
    size_t n, have = 0, cap = 0;
    unsigned char *pix = NULL;

    img->width = img->height = 0;
    img->pix = NULL;
    if (getc(fp) != 'P' || getc(fp) != '5' || pgm_int(fp, &w) ||
        pgm_int(fp, &h) || pgm_int(fp, &maxval) || w <= 0 || h <= 0 ||
        maxval <= 0 || maxval > 255 || w > TU_PGM_MAX_PIXELS / h)
        return -2;
    n = (size_t)w * (size_t)h;
    /* The block grows with what the file holds (at most twice that), not
     * with what the header claims: a 20-byte file can claim 10^18 bytes. */
    while (have < n) {
        size_t got;
        if (have == cap) {
            size_t ncap = cap == 0 ? 65536 : 2 * cap;
            unsigned char *p;
            if (ncap > n)
                ncap = n;
            p = realloc(pix, ncap);
            if (p == NULL)
                break;
            pix = p;
            cap = ncap;
        }
        got = fread(pix + have, 1, cap - have, fp);
        have += got;
        if (got == 0)
            break;
    }
    if (have < n) {
        free(pix);
        return -2;
    }
    img->pix = pix;
    img->width = w;
    img->height = h;
    return 0;
}

int tu_read_pgm(const char *path, tu_image *img)
{
    FILE *fp;
    int r;

    img->width = img->height = 0;
    img->pix = NULL;
    fp = fopen(path, "rb");
    if (fp == NULL)
        return -1;
    r = tu_read_pgm_stream(fp, img);
    fclose(fp);
    return r;
}

int tu_write_pgm(const char *path, const unsigned char *pix, int width,
                 int height)
{
    FILE *fp = fopen(path, "wb");
    size_t n = (size_t)width * (size_t)height;
    int ok;

    if (fp == NULL)
        return -1;
    ok = fprintf(fp, "P5\n%d %d\n255\n", width, height) > 0 &&
         fwrite(pix, 1, n, fp) == n;
    if (fclose(fp) != 0)
        ok = 0;
    return ok ? 0 : -1;
}

void tu_image_free(tu_image *img)
{
    if (img != NULL) {
        free(img->pix);
        img->pix = NULL;
        img->width = img->height = 0;
    }
}

/* ------------------------------------------------------------------ */
/* metrics                                                              */
/* ------------------------------------------------------------------ */

double tu_psnr(const unsigned char *a, const unsigned char *b, size_t n)
{
    double sse = 0.0, mse;
    size_t i;

    for (i = 0; i < n; i++) {
        double d = (double)a[i] - (double)b[i];
        sse += d * d;
    }
    if (sse == 0.0 || n == 0)
        return INFINITY;
    mse = sse / (double)n;
    return 10.0 * log10(255.0 * 255.0 / mse);
}

int tu_max_abs_error(const unsigned char *a, const unsigned char *b,
                     size_t n)
{
    int m = 0;
    size_t i;

    for (i = 0; i < n; i++) {
        int d = abs((int)a[i] - (int)b[i]);
        if (d > m)
            m = d;
    }
    return m;
}

size_t tu_count_diff(const unsigned char *a, const unsigned char *b,
                     size_t n)
{
    size_t i, c = 0;

    for (i = 0; i < n; i++)
        c += a[i] != b[i];
    return c;
}

double tu_mean(const unsigned char *a, size_t n)
{
    double s = 0.0;
    size_t i;

    if (n == 0)
        return 0.0;
    for (i = 0; i < n; i++)
        s += a[i];
    return s / (double)n;
}

#define SSIM_R 5   /* 11x11 window */

double tu_ssim(const unsigned char *a, const unsigned char *b, int width,
               int height)
{
    const double c1 = (0.01 * 255.0) * (0.01 * 255.0);
    const double c2 = (0.03 * 255.0) * (0.03 * 255.0);
    double g[2 * SSIM_R + 1], gsum = 0.0, total = 0.0;
    long count = 0;
    int x, y, i, j;

    for (i = -SSIM_R; i <= SSIM_R; i++) {
        g[i + SSIM_R] = exp(-(double)(i * i) / (2.0 * 1.5 * 1.5));
        gsum += g[i + SSIM_R];
    }
    for (i = 0; i <= 2 * SSIM_R; i++)
        g[i] /= gsum;

    if (width < 2 * SSIM_R + 1 || height < 2 * SSIM_R + 1) {
        /* too small for a window: one global window */
        double ma = tu_mean(a, (size_t)width * height);
        double mb = tu_mean(b, (size_t)width * height);
        double va = 0, vb = 0, cov = 0;
        size_t n = (size_t)width * height, k;
        if (n == 0)
            return 1.0;
        for (k = 0; k < n; k++) {
            va += (a[k] - ma) * (a[k] - ma);
            vb += (b[k] - mb) * (b[k] - mb);
            cov += (a[k] - ma) * (b[k] - mb);
        }
        va /= n; vb /= n; cov /= n;
        return ((2 * ma * mb + c1) * (2 * cov + c2)) /
               ((ma * ma + mb * mb + c1) * (va + vb + c2));
    }

    for (y = SSIM_R; y < height - SSIM_R; y++) {
        for (x = SSIM_R; x < width - SSIM_R; x++) {
            double ma = 0, mb = 0, saa = 0, sbb = 0, sab = 0;
            double va, vb, cov;
            for (j = -SSIM_R; j <= SSIM_R; j++) {
                const unsigned char *ra = a + (size_t)(y + j) * width + x;
                const unsigned char *rb = b + (size_t)(y + j) * width + x;
                double gj = g[j + SSIM_R];
                for (i = -SSIM_R; i <= SSIM_R; i++) {
                    double w = gj * g[i + SSIM_R];
                    double pa = ra[i], pb = rb[i];
                    ma += w * pa;
                    mb += w * pb;
                    saa += w * pa * pa;
                    sbb += w * pb * pb;
                    sab += w * pa * pb;
                }
            }
            va = saa - ma * ma;
            vb = sbb - mb * mb;
            cov = sab - ma * mb;
            total += ((2 * ma * mb + c1) * (2 * cov + c2)) /
                     ((ma * ma + mb * mb + c1) * (va + vb + c2));
            count++;
        }
    }
    return total / (double)count;
}

/* ------------------------------------------------------------------ */
/* folders                                                              */
/* ------------------------------------------------------------------ */

int tu_file_exists(const char *path)
{
    struct stat st;
    return path != NULL && stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static char *str_join(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    char *s = malloc(la + lb + 2);

    if (s == NULL)
        return NULL;
    memcpy(s, a, la);
    s[la] = '/';
    memcpy(s + la + 1, b, lb + 1);
    return s;
}

const char *tu_data_dir(void)
{
    const char *env = getenv("VP_TEST_DATA");
    return (env != NULL && env[0] != '\0') ? env : "test-data";
}

char *tu_data_path(const char *rel)
{
    return str_join(tu_data_dir(), rel);
}

const char *tu_outdir(void)
{
    const char *env = getenv("VP_TEST_OUTDIR");
    return (env != NULL && env[0] != '\0') ? env : ".";
}

char *tu_out_path(const char *name)
{
    return str_join(tu_outdir(), name);
}

int tu_keep_outputs(void)
{
    const char *env = getenv("VP_TEST_KEEP");
    return env != NULL && env[0] != '\0' && strcmp(env, "0") != 0;
}

/* ------------------------------------------------------------------ */
/* brainsmall                                                           */
/* ------------------------------------------------------------------ */

unsigned char *tu_load_den(const char *path)
{
    const size_t n = (size_t)TU_BRAIN_XLEN * TU_BRAIN_YLEN * TU_BRAIN_ZLEN;
    unsigned char *data;
    FILE *fp = fopen(path, "rb");

    if (fp == NULL)
        return NULL;
    data = malloc(n);
    if (data == NULL || fseek(fp, TU_BRAIN_HEADER, SEEK_SET) != 0 ||
        fread(data, 1, n, fp) != n) {
        free(data);
        fclose(fp);
        return NULL;
    }
    fclose(fp);
    return data;
}

const char *tu_error_name(vpResult code)
{
    static char buf[160];
    static const char *names[] = {
        "VPERROR_LIMIT_EXCEEDED", "VPERROR_SINGULAR", "VPERROR_IO",
        "VPERROR_BAD_SIZE", "VPERROR_BAD_IMAGE", "VPERROR_BAD_SHADER",
        "VPERROR_BAD_CLASSIFIER", "VPERROR_BAD_VOLUME", "VPERROR_BAD_VOXEL",
        "VPERROR_BAD_OPTION", "VPERROR_BAD_VALUE", "VPERROR_BAD_FILE",
        "VPERROR_BAD_SHADOW", "VPERROR_NO_MEMORY",
        "VPERROR_NOT_IMPLEMENTED"
    };
    const char *name = "?";
    const char *str = vpGetErrorString(code);

    if (code == VP_OK)
        name = "VP_OK";
    else if (code >= 1000 && code <= 1014)
        name = names[code - 1000];
    snprintf(buf, sizeof(buf), "%s (%u: %s)", name, code,
             str != NULL ? str : "no string");
    return buf;
}

#define TRY(call)                                                   \
    do {                                                            \
        vpResult r_ = (call);                                       \
        if (r_ != VP_OK) {                                          \
            snprintf(b->step, sizeof(b->step), "%s", #call);        \
            return (int)r_;                                         \
        }                                                           \
    } while (0)

static int brain_build(tu_brain *b)
{
    static int density_x[3] = { 0, 24, 255 };
    static int gradient_x[4] = { 0, 5, 20, 221 };
    float density_y[3], gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    const int bpv = (int)sizeof(tu_voxel);
    const int n = TU_BRAIN_XLEN * TU_BRAIN_YLEN * TU_BRAIN_ZLEN;
    vpContext *vpc = b->vpc;

    density_y[0] = 0.0f;
    density_y[1] = (float)b->opacity;
    density_y[2] = (float)b->opacity;

    /* the volume: 4-byte voxels {normal, density, gradient} */
    TRY(vpSetVolumeSize(vpc, TU_BRAIN_XLEN, TU_BRAIN_YLEN, TU_BRAIN_ZLEN));
    TRY(vpSetVoxelSize(vpc, bpv, 3, 2, 2));
    TRY(vpSetVoxelField(vpc, 0, (int)sizeof(short),
                        vpFieldOffset(b->voxels, normal), VP_NORM_MAX));
    TRY(vpSetVoxelField(vpc, 1, 1, vpFieldOffset(b->voxels, density), 255));
    TRY(vpSetVoxelField(vpc, 2, 1, vpFieldOffset(b->voxels, gradient),
                        VP_GRAD_MAX));
    TRY(vpSetRawVoxels(vpc, b->voxels, b->voxels_size, bpv,
                       TU_BRAIN_XLEN * bpv,
                       TU_BRAIN_XLEN * TU_BRAIN_YLEN * bpv));
    TRY(vpVolumeNormals(vpc, b->scalars, n, 1, 2, 0));

    /* classification */
    TRY(vpRamp(b->density_ramp, (int)sizeof(float), 3, density_x,
               density_y));
    TRY(vpSetClassifierTable(vpc, 0, 1, b->density_ramp,
                             (int)sizeof(b->density_ramp)));
    TRY(vpRamp(b->gradient_ramp, (int)sizeof(float), 4, gradient_x,
               gradient_y));
    TRY(vpSetClassifierTable(vpc, 1, 2, b->gradient_ramp,
                             (int)sizeof(b->gradient_ramp)));
    TRY(vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05 * b->opacity));
    TRY(vpClassifyVolume(vpc));

    /* shading (MODEL is identity here, as in rendervolume.c, so the light
       direction is stored untransformed) */
    TRY(vpSetLookupShader(vpc, 1, 1, 0, b->shade_table,
                          (int)sizeof(b->shade_table), 0, NULL, 0));
    TRY(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                      0.18, 0.18, 0.18));
    TRY(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                      0.35, 0.35, 0.35));
    TRY(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                      0.39, 0.39, 0.39));
    TRY(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                      10.0, 0.0, 0.0));
    TRY(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    TRY(vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    TRY(vpEnable(vpc, VP_LIGHT0, 1));
    TRY(vpSetDepthCueing(vpc, 1.4, 1.5));
    TRY(vpEnable(vpc, VP_DEPTH_CUE, 1));

    /* view */
    TRY(vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    TRY(vpCurrentMatrix(vpc, VP_PROJECT));
    TRY(vpIdentityMatrix(vpc));
    TRY(vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    TRY(vpCurrentMatrix(vpc, VP_VIEW));
    TRY(vpIdentityMatrix(vpc));
    TRY(vpCurrentMatrix(vpc, VP_MODEL));
    TRY(vpIdentityMatrix(vpc));

    /* image */
    TRY(vpSetImage(vpc, b->image, TU_IMAGE_SIZE, TU_IMAGE_SIZE,
                   TU_IMAGE_SIZE, VP_LUMINANCE));
    TRY(vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    return VP_OK;
}

static char brain_failure[4608];

const char *tu_brain_failure(void)
{
    return brain_failure;
}

int tu_brain_create(double opacity, const char *den_path, tu_brain **out)
{
    tu_brain *b;
    char *path = NULL;
    const size_t n = (size_t)TU_BRAIN_XLEN * TU_BRAIN_YLEN * TU_BRAIN_ZLEN;
    int r;

    *out = NULL;
    if (den_path == NULL) {
        path = tu_data_path("brainsmall.den");
        if (path == NULL) {
            snprintf(brain_failure, sizeof(brain_failure),
                     "tu_brain_create: out of memory");
            return -1;
        }
        den_path = path;
    }
    b = calloc(1, sizeof(*b));
    if (b == NULL) {
        snprintf(brain_failure, sizeof(brain_failure),
                 "tu_brain_create: out of memory");
        free(path);
        return -1;
    }
    b->opacity = opacity;
    b->scalars = tu_load_den(den_path);
    if (b->scalars == NULL) {
        snprintf(brain_failure, sizeof(brain_failure),
                 "tu_brain_create(%g): cannot read %s (\"make check\" "
                 "unpacks it from test/data/brainsmall.den.gz into the "
                 "folder VP_TEST_DATA names, test-data/ of the build tree)",
                 opacity, den_path);
        free(path);
        free(b);
        return -1;
    }
    free(path);
    b->voxels_size = (int)(n * sizeof(tu_voxel));
    b->voxels = calloc(n, sizeof(tu_voxel));
    b->vpc = vpCreateContext();
    *out = b;
    if (b->voxels == NULL || b->vpc == NULL) {
        snprintf(b->step, sizeof(b->step), "%s",
                 b->vpc == NULL ? "vpCreateContext()" : "calloc(voxels)");
        r = VPERROR_NO_MEMORY;
    } else {
        r = brain_build(b);
    }
    if (r != VP_OK)
        snprintf(brain_failure, sizeof(brain_failure),
                 "tu_brain_create(%g): %s failed: %s", opacity, b->step,
                 tu_error_name((vpResult)r));
    else
        brain_failure[0] = '\0';
    return r;
}

vpResult tu_brain_set_model(tu_brain *b, double yaw_degrees)
{
    vpResult r;

    if ((r = vpCurrentMatrix(b->vpc, VP_MODEL)) != VP_OK ||
        (r = vpIdentityMatrix(b->vpc)) != VP_OK ||
        (r = vpRotate(b->vpc, VP_Y_AXIS, yaw_degrees)) != VP_OK ||
        (r = vpRotate(b->vpc, VP_X_AXIS, -15.0)) != VP_OK) {
        snprintf(b->step, sizeof(b->step), "setting MODEL (yaw %g)",
                 yaw_degrees);
        return r;
    }
    if ((r = vpShadeTable(b->vpc)) != VP_OK)
        snprintf(b->step, sizeof(b->step), "vpShadeTable (yaw %g)",
                 yaw_degrees);
    return r;
}

vpResult tu_brain_set_view(tu_brain *b, double view_yaw_degrees)
{
    vpResult r;

    if ((r = vpCurrentMatrix(b->vpc, VP_VIEW)) == VP_OK &&
        (r = vpIdentityMatrix(b->vpc)) == VP_OK && view_yaw_degrees != 0.0)
        r = vpRotate(b->vpc, VP_Y_AXIS, view_yaw_degrees);
    if (r == VP_OK)
        r = vpCurrentMatrix(b->vpc, VP_MODEL);
    if (r != VP_OK)
        snprintf(b->step, sizeof(b->step), "setting VIEW (%g)",
                 view_yaw_degrees);
    return r;
}

vpResult tu_brain_render(tu_brain *b)
{
    vpResult r;

    /* VolPack writes every pixel (background included): a sentinel makes
       a renderer that leaves pixels alone fail the comparisons */
    memset(b->image, 0xA5, sizeof(b->image));
    r = vpRenderClassifiedVolume(b->vpc);
    if (r != VP_OK)
        snprintf(b->step, sizeof(b->step), "vpRenderClassifiedVolume");
    return r;
}

void tu_brain_free(tu_brain *b)
{
    if (b == NULL)
        return;
    if (b->vpc != NULL)
        vpDestroyContext(b->vpc);
    free(b->voxels);
    free(b->scalars);
    free(b);
}

/* ---- the small synthetic scene ---- */

unsigned tu_rand_next(unsigned *seed)
{
    *seed = *seed * 1103515245u + 12345u;
    return (*seed >> 8) & 0xffffffu;
}

double tu_rand_unit(unsigned *seed)
{
    return tu_rand_next(seed) / (double)0x1000000;
}

vpContext *tu_small_scene(tu_small *d, int channels)
{
    vpContext *vpc = vpCreateContext();
    int x, y, z, ok;
    int dx[] = { 0, 40, 120, 255 };
    float dy[] = { 0.0f, 0.0f, 0.8f, 1.0f };
    int gx[] = { 0, 3, 40, VP_GRAD_MAX };
    float gy[] = { 0.2f, 0.5f, 1.0f, 1.0f };
    if (vpc == NULL)
        return NULL;
    for (z = 0; z < TU_SMALL_Z; z++)
        for (y = 0; y < TU_SMALL_Y; y++)
            for (x = 0; x < TU_SMALL_X; x++) {
                double fx = (x - TU_SMALL_X / 2.0) / 8.0;
                double fy = (y - TU_SMALL_Y / 2.0) / 7.0;
                double fz = (z - TU_SMALL_Z / 2.0) / 6.0;
                double r2 = fx * fx + fy * fy + fz * fz;
                double v = 255.0 * exp(-r2 * 1.5) +
                           40.0 * sin(x * 0.9) * cos(y * 0.7 + z * 0.3);
                d->scalars[(z * TU_SMALL_Y + y) * TU_SMALL_X + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    /* 4-byte voxels: normal (2 bytes), density, gradient */
    ok = vpSetVolumeSize(vpc, TU_SMALL_X, TU_SMALL_Y, TU_SMALL_Z) == VP_OK &&
         vpSetVoxelSize(vpc, 4, 3, 1, 2) == VP_OK &&
         vpSetVoxelField(vpc, 0, 2, 0, VP_NORM_MAX) == VP_OK &&
         vpSetVoxelField(vpc, 1, 1, 2, 255) == VP_OK &&
         vpSetVoxelField(vpc, 2, 1, 3, VP_GRAD_MAX) == VP_OK &&
         vpSetRawVoxels(vpc, d->vox, sizeof(d->vox), 4, 4 * TU_SMALL_X,
                        4 * TU_SMALL_X * TU_SMALL_Y) == VP_OK &&
         vpVolumeNormals(vpc, d->scalars, TU_SMALL_N, 1, 2, 0) == VP_OK &&
         vpRamp(d->dramp, sizeof(float), 4, dx, dy) == VP_OK &&
         vpRamp(d->gramp, sizeof(float), 4, gx, gy) == VP_OK &&
         vpSetClassifierTable(vpc, 0, 1, d->dramp, sizeof(d->dramp)) == VP_OK &&
         vpSetClassifierTable(vpc, 1, 2, d->gramp, sizeof(d->gramp)) == VP_OK &&
         vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05) == VP_OK &&
         vpClassifyVolume(vpc) == VP_OK &&
         vpSetShadowLookupShader(vpc, channels, 1, 0, d->shade,
                                 (VP_NORM_MAX + 1) * channels *
                                 sizeof(float), 0, NULL, 0, d->shadow,
                                 (VP_NORM_MAX + 1) * channels *
                                 sizeof(float)) == VP_OK &&
         vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, 0.6,
                       0.5, 0.4) == VP_OK &&
         vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.2, 1.0) == VP_OK &&
         vpEnable(vpc, VP_LIGHT0, 1) == VP_OK &&
         vpShadeTable(vpc) == VP_OK;
    if (!ok) {
        vpDestroyContext(vpc);
        return NULL;
    }
    return vpc;
}

/* The random views use the stereo options, which VolPack 1.0 lacks:
   without them (test/mkref.c is built against VolPack 1.0's header) the
   rest of this file still builds. */
#ifdef VP_STEREO_ANGLE
void tu_random_view(unsigned *seed, int index, int channels, int max_size,
                    tu_rview *v)
{
    static const double cutoffs[] = { 0.95, 1.0, 0.6 };
    static const int grey[] = { VP_LUMINANCE, VP_LUMINANCEA, VP_ALPHA };
    static const int grey_bpp[] = { 1, 2, 1 };
    static const int colour[] = { VP_RGB, VP_RGBA, VP_BGR, VP_ABGR };
    static const int colour_bpp[] = { 3, 4, 3, 4 };
    int pt;
    v->rot[0] = 360.0 * tu_rand_unit(seed);
    v->rot[1] = 360.0 * tu_rand_unit(seed);
    v->rot[2] = 360.0 * tu_rand_unit(seed);
    v->angle = VP_STEREO_ANGLE_MAX * tu_rand_unit(seed);
    v->w = 24 + (int)(tu_rand_next(seed) % (unsigned)(max_size - 23));
    v->h = 24 + (int)(tu_rand_next(seed) % (unsigned)(max_size - 23));
    pt = (int)(tu_rand_next(seed) % (channels == 1 ? 3u : 4u));
    v->type = channels == 1 ? grey[pt] : colour[pt];
    v->bpp = channels == 1 ? grey_bpp[pt] : colour_bpp[pt];
    v->cutoff = cutoffs[index % 3];
    v->depth_cue = index % 2;
    v->shadow = index % 7 == 3;
    snprintf(v->text, sizeof(v->text), "%d channel(s), view %d (rotations "
             "%.1f %.1f %.1f, %.2f deg, %dx%d type %d, cutoff %.2f%s%s)",
             channels, index, v->rot[0], v->rot[1], v->rot[2], v->angle,
             v->w, v->h, v->type, v->cutoff,
             v->depth_cue ? ", depth cue" : "", v->shadow ? ", shadows" : "");
}

vpResult tu_rview_apply(vpContext *vpc, const tu_rview *v,
                        unsigned char *img, int threads)
{
    vpResult r;
    if ((r = vpSetd(vpc, VP_MAX_RAY_OPACITY, v->cutoff)) != VP_OK ||
        (r = vpSetd(vpc, VP_STEREO_ANGLE, v->angle)) != VP_OK ||
        (r = vpSetDepthCueing(vpc, 1.4, 1.5)) != VP_OK ||
        (r = vpEnable(vpc, VP_DEPTH_CUE, v->depth_cue)) != VP_OK ||
        (r = vpCurrentMatrix(vpc, VP_MODEL)) != VP_OK ||
        (r = vpIdentityMatrix(vpc)) != VP_OK ||
        (r = vpRotate(vpc, VP_X_AXIS, v->rot[0])) != VP_OK ||
        (r = vpRotate(vpc, VP_Y_AXIS, v->rot[1])) != VP_OK ||
        (r = vpRotate(vpc, VP_Z_AXIS, v->rot[2])) != VP_OK ||
        /* (the shade table depends on MODEL, and with shadows on puts
         * the shadow light apart) */
        (r = vpEnable(vpc, VP_SHADOW, v->shadow)) != VP_OK ||
        (r = vpShadeTable(vpc)) != VP_OK ||
        (r = vpSetImage(vpc, img, v->w, v->h, v->w * v->bpp, v->type)) !=
            VP_OK)
        return r;
    return vpSeti(vpc, VP_NUM_THREADS, threads);
}
#endif /* VP_STEREO_ANGLE */

#ifdef VP_RAYCAST_STEP
/* ---- the reference ray caster (testutil.h) ---- */

static void ref_mult(double r[4][4], const double a[4][4],
                     const double b[4][4])
{
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++) {
            double t = 0.0;
            for (k = 0; k < 4; k++)
                t += a[i][k] * b[k][j];
            r[i][j] = t;
        }
}

/* Gauss-Jordan with partial pivoting; -1 if singular. */
static int ref_invert(double inv[4][4], const double m[4][4])
{
    double a[4][8];
    int i, j, k;
    for (i = 0; i < 4; i++)
        for (j = 0; j < 8; j++)
            a[i][j] = j < 4 ? m[i][j] : (j - 4 == i);
    for (k = 0; k < 4; k++) {
        int p = k;
        for (i = k + 1; i < 4; i++)
            if (fabs(a[i][k]) > fabs(a[p][k]))
                p = i;
        if (fabs(a[p][k]) < 1e-300)
            return -1;
        for (j = 0; j < 8; j++) {
            double t = a[k][j];
            a[k][j] = a[p][j];
            a[p][j] = t;
        }
        for (j = 7; j >= k; j--)
            a[k][j] /= a[k][k];
        for (i = 0; i < 4; i++)
            if (i != k)
                for (j = 7; j >= k; j--)
                    a[i][j] -= a[i][k] * a[k][j];
    }
    for (i = 0; i < 4; i++)
        for (j = 0; j < 4; j++)
            inv[i][j] = a[i][j + 4];
    return 0;
}

int tu_ref_raycast(vpContext *vpc, const tu_ref_scene *s,
                   unsigned char *out)
{
    const int X = s->xlen, Y = s->ylen, Z = s->zlen, CH = s->channels;
    const int PS = CH + 1;
    vpMatrix4 model, view, proj;
    double pre[4][4] = { { 0 } }, port[4][4] = { { 0 } }, t1[4][4],
           t2[4][4], vm[4][4], inv[4][4];
    double step, minop, maxop, front = 1.0, density = 0.0, s_hi = -INFINITY,
           s_lo = INFINITY, len, ds, maxlen, *vol;
    int w, h, dc, x, y, q, r;
    size_t i;

    if ((r = vpGetMatrix(vpc, VP_MODEL, model)) != VP_OK ||
        (r = vpGetMatrix(vpc, VP_VIEW, view)) != VP_OK ||
        (r = vpGetMatrix(vpc, VP_PROJECT, proj)) != VP_OK ||
        (r = vpGeti(vpc, VP_IMAGE_WIDTH, &w)) != VP_OK ||
        (r = vpGeti(vpc, VP_IMAGE_HEIGHT, &h)) != VP_OK ||
        (r = vpGetd(vpc, VP_RAYCAST_STEP, &step)) != VP_OK ||
        (r = vpGetd(vpc, VP_MIN_VOXEL_OPACITY, &minop)) != VP_OK ||
        (r = vpGetd(vpc, VP_MAX_RAY_OPACITY, &maxop)) != VP_OK ||
        (r = vpGeti(vpc, VP_DEPTH_CUE, &dc)) != VP_OK)
        return r;
    if (dc && ((r = vpGetd(vpc, VP_DEPTH_CUE_FRONT, &front)) != VP_OK ||
               (r = vpGetd(vpc, VP_DEPTH_CUE_DENSITY, &density)) != VP_OK))
        return r;

    /* the screen mapping */
    maxlen = X > Y ? X : Y;
    if (Z > maxlen)
        maxlen = Z;
    pre[0][0] = pre[1][1] = pre[2][2] = 1.0 / maxlen;
    pre[0][3] = -0.5 * X / maxlen;
    pre[1][3] = -0.5 * Y / maxlen;
    pre[2][3] = -0.5 * Z / maxlen;
    pre[3][3] = 1.0;
    port[0][0] = port[0][3] = 0.5 * w;
    port[1][1] = port[1][3] = 0.5 * h;
    port[2][2] = -0.5;
    port[2][3] = 0.5;
    port[3][3] = 1.0;
    ref_mult(t1, (const double (*)[4])model, (const double (*)[4])pre);
    ref_mult(t2, (const double (*)[4])view, (const double (*)[4])t1);
    ref_mult(t1, (const double (*)[4])proj, (const double (*)[4])t2);
    ref_mult(vm, (const double (*)[4])port, (const double (*)[4])t1);
    if (ref_invert(inv, (const double (*)[4])vm) != 0)
        return -1;

    /* the depth grid: from the nearest corner of the box [-1, len] */
    for (q = 0; q < 8; q++) {
        const double p[3] = { q & 1 ? X : -1.0, q & 2 ? Y : -1.0,
                              q & 4 ? Z : -1.0 };
        const double d = vm[2][0] * p[0] + vm[2][1] * p[1] +
                         vm[2][2] * p[2] + vm[2][3];
        if (d > s_hi) s_hi = d;
        if (d < s_lo) s_lo = d;
    }
    len = sqrt(inv[0][2] * inv[0][2] + inv[1][2] * inv[1][2] +
               inv[2][2] * inv[2][2]);
    if (!(len > 0.0))
        return -1;
    ds = step / len;

    /* the classified, step-corrected, premultiplied volume */
    vol = malloc((size_t)X * Y * Z * PS * sizeof(double));
    if (vol == NULL)
        return -1;
    for (i = 0; i < (size_t)X * Y * Z; i++) {
        double o, c[3] = { 0, 0, 0 }, a, *v = vol + i * PS;
        int k;
        s->voxel(s->client, (int)(i % X), (int)(i / X % Y),
                 (int)(i / X / Y), &o, c);
        if (!(o > minop) || !(o > 0.0))
            o = 0.0;
        if (o > 1.0)
            o = 1.0;
        a = 1.0 - pow(1.0 - o, step);
        for (k = 0; k < CH; k++)
            v[k] = c[k] * a;
        v[CH] = a;
    }

    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double acc[4] = { 0, 0, 0, 0 };
            int n, k;
            for (n = 0;; n++) {
                const double sd = s_hi - n * ds;
                double p[3], smp[4] = { 0, 0, 0, 0 };
                int a, lo[3], inside = 1;
                if (sd < s_lo)
                    break;
                for (a = 0; a < 3; a++) {
                    p[a] = inv[a][0] * x + inv[a][1] * y + inv[a][2] * sd +
                           inv[a][3];
                    lo[a] = (int)floor(p[a]);
                }
                if (!(p[0] > -1.0 && p[0] < X && p[1] > -1.0 && p[1] < Y &&
                      p[2] > -1.0 && p[2] < Z))
                    inside = 0;
                if (inside) {
                    int dx, dy, dz;
                    for (dz = 0; dz < 2; dz++)
                        for (dy = 0; dy < 2; dy++)
                            for (dx = 0; dx < 2; dx++) {
                                const int vx = lo[0] + dx, vy = lo[1] + dy,
                                          vz = lo[2] + dz;
                                const double wt =
                                    (dx ? p[0] - lo[0] : 1.0 - (p[0] - lo[0])) *
                                    (dy ? p[1] - lo[1] : 1.0 - (p[1] - lo[1])) *
                                    (dz ? p[2] - lo[2] : 1.0 - (p[2] - lo[2]));
                                const double *v;
                                if (vx < 0 || vx >= X || vy < 0 || vy >= Y ||
                                    vz < 0 || vz >= Z)
                                    continue;
                                v = vol + (((size_t)vz * Y + vy) * X + vx) * PS;
                                for (k = 0; k < PS; k++)
                                    smp[k] += wt * v[k];
                            }
                }
                if (!(smp[CH] > minop))
                    continue;
                if (dc) {
                    const double f = front *
                                     exp(-density * (1.0 - (sd > 0.0 ? sd : 0.0)));
                    for (k = 0; k < CH; k++)
                        smp[k] *= f;
                }
                for (k = 0; k < PS; k++)
                    acc[k] += (1.0 - acc[CH]) * smp[k];
                if (maxop < 1.0 && acc[CH] >= maxop)
                    break;
            }
            for (k = 0; k < CH; k++) {
                const double c = acc[k];
                out[((size_t)y * w + x) * CH + k] =
                    !(c > 0.0) ? 0 : c >= 255.0 ? 255 : (unsigned char)c;
            }
        }
    free(vol);
    return VP_OK;
}
#endif /* VP_RAYCAST_STEP */
