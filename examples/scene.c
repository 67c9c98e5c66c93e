/*
 * scene.c: the reference scene of the example programs (scene.h).
 */
#define _POSIX_C_SOURCE 200809L

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "scene.h"
#include "phantom.h"

/* (VolPack 1.0 has no code for it) */
#ifndef VPERROR_NO_MEMORY
#define VPERROR_NO_MEMORY 1013
#endif

/* Runs one VolPack call; on failure names it in s->step and returns. */
#define STEP(call) \
    do { \
        vpResult r_ = (call); \
        if (r_ != VP_OK) { \
            s->step = #call; \
            return r_; \
        } \
    } while (0)

const char *ref_default_den(char *buf, size_t size)
{
    const char *dir = getenv("VP_TEST_DATA");

    if (dir == NULL || dir[0] == '\0')
        dir = "test-data";
    snprintf(buf, size, "%s/brainsmall.den", dir);
    return buf;
}

int ref_load(RefScene *s, const char *den, int phantom_n)
{
    memset(s, 0, sizeof *s);
    if (den != NULL)
        s->scalars = den_load(den, &s->xlen, &s->ylen, &s->zlen);
    else
        s->scalars = phantom_make(phantom_n, &s->xlen, &s->ylen, &s->zlen);
    if (s->scalars == NULL)
        return -1;
    s->voxels = calloc((size_t)s->xlen * (size_t)s->ylen * (size_t)s->zlen,
                       sizeof(RefVoxel));
    if (s->voxels == NULL) {
        free(s->scalars);
        s->scalars = NULL;
        return -1;
    }
    return 0;
}

int ref_load_den(RefScene *s, const char *den, const char *prog)
{
    char buf[4096];
    if (den == NULL && (den = ref_default_den(buf, sizeof buf)) == NULL) {
        fprintf(stderr, "%s: give the path of brainsmall.den\n", prog);
        return 2;
    }
    if (ref_load(s, den, 0) != 0) {
        fprintf(stderr, "%s: cannot read %s (give the path of brainsmall.den"
                ", or run \"make bench\", which unpacks it from "
                "test/data into test-data/)\n", prog, den);
        return 1;
    }
    return 0;
}

vpResult ref_layout(RefScene *s, int num_shade_fields)
{
    const int vsize = (int)sizeof(RefVoxel);
    const int nvox = s->xlen * s->ylen * s->zlen;

    if (s->vpc == NULL && (s->vpc = vpCreateContext()) == NULL) {
        s->step = "vpCreateContext()";
        return VPERROR_NO_MEMORY;
    }
    STEP(vpSetVolumeSize(s->vpc, s->xlen, s->ylen, s->zlen));
    STEP(vpSetVoxelSize(s->vpc, vsize, 3, num_shade_fields, 2));
    STEP(vpSetVoxelField(s->vpc, REF_NORMAL_FIELD, (int)sizeof(short),
                         (int)offsetof(RefVoxel, normal), VP_NORM_MAX));
    STEP(vpSetVoxelField(s->vpc, REF_DENSITY_FIELD, 1,
                         (int)offsetof(RefVoxel, density), VP_SCALAR_MAX));
    STEP(vpSetVoxelField(s->vpc, REF_GRADIENT_FIELD, 1,
                         (int)offsetof(RefVoxel, gradient), VP_GRAD_MAX));
    STEP(vpSetRawVoxels(s->vpc, s->voxels, nvox * vsize, vsize,
                        s->xlen * vsize, s->xlen * s->ylen * vsize));
    return VP_OK;
}

vpResult ref_normals(RefScene *s)
{
    STEP(vpVolumeNormals(s->vpc, s->scalars,
                         s->xlen * s->ylen * s->zlen, REF_DENSITY_FIELD,
                         REF_GRADIENT_FIELD, REF_NORMAL_FIELD));
    return VP_OK;
}

vpResult ref_classifier(RefScene *s, double opacity)
{
    int density_x[3] = { 0, 24, 255 };
    float density_y[3] = { 0.0f, (float)opacity, (float)opacity };
    int gradient_x[4] = { 0, 5, 20, 221 };
    float gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };

    STEP(vpRamp(s->density_ramp, (int)sizeof(float), 3, density_x,
                density_y));
    STEP(vpRamp(s->gradient_ramp, (int)sizeof(float), 4, gradient_x,
                gradient_y));
    STEP(vpSetClassifierTable(s->vpc, 0, REF_DENSITY_FIELD, s->density_ramp,
                              (int)sizeof(s->density_ramp)));
    STEP(vpSetClassifierTable(s->vpc, 1, REF_GRADIENT_FIELD,
                              s->gradient_ramp, (int)sizeof(s->gradient_ramp)));
    STEP(vpSetd(s->vpc, VP_MIN_VOXEL_OPACITY, 0.05 * opacity));
    return VP_OK;
}

vpResult ref_shading(RefScene *s)
{
    STEP(vpSetLookupShader(s->vpc, 1, 1, REF_NORMAL_FIELD, s->shade_table,
                           (int)sizeof(s->shade_table), 0, NULL, 0));
    STEP(vpSetMaterial(s->vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                       0.18, 0.18, 0.18));
    STEP(vpSetMaterial(s->vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                       0.35, 0.35, 0.35));
    STEP(vpSetMaterial(s->vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                       0.39, 0.39, 0.39));
    STEP(vpSetMaterial(s->vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                       10.0, 0.0, 0.0));
    /* (MODEL is still the identity: the direction is the eye's) */
    STEP(vpSetLight(s->vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    STEP(vpSetLight(s->vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    STEP(vpEnable(s->vpc, VP_LIGHT0, 1));
    STEP(vpSetDepthCueing(s->vpc, 1.4, 1.5));
    STEP(vpEnable(s->vpc, VP_DEPTH_CUE, 1));
    return VP_OK;
}

vpResult ref_view(RefScene *s)
{
    STEP(vpSetd(s->vpc, VP_MAX_RAY_OPACITY, 0.95));
    STEP(vpSeti(s->vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    STEP(vpCurrentMatrix(s->vpc, VP_PROJECT));
    STEP(vpIdentityMatrix(s->vpc));
    STEP(vpWindow(s->vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    STEP(vpCurrentMatrix(s->vpc, VP_MODEL));
    return VP_OK;
}

vpResult ref_model(RefScene *s, double yaw, double pitch)
{
    STEP(vpCurrentMatrix(s->vpc, VP_MODEL));
    STEP(vpIdentityMatrix(s->vpc));
    STEP(vpRotate(s->vpc, VP_Y_AXIS, yaw));
    STEP(vpRotate(s->vpc, VP_X_AXIS, pitch));
    return VP_OK;
}

void ref_free(RefScene *s)
{
    if (s->vpc != NULL)
        vpDestroyContext(s->vpc);
    free(s->voxels);
    free(s->scalars);
    s->vpc = NULL;
    s->voxels = NULL;
    s->scalars = NULL;
}

double ref_now_ms(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

double ref_median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

unsigned long ref_fnv1a(const unsigned char *p, size_t n)
{
    unsigned long h = 2166136261UL;
    for (size_t i = 0; i < n; i++) {
        h ^= p[i];
        h = (h * 16777619UL) & 0xffffffffUL;
    }
    return h;
}
