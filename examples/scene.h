/*
 * scene.h: the reference scene the example programs render, set up once.
 *
 * The settings are those of the VolPack stereo references
 * (test/data/README): VolPack's example voxel {normal, density,
 * gradient} filled by vpVolumeNormals, opacity = density ramp {0,24,255}
 * -> {0,O,O} times gradient ramp {0,5,20,221} -> {0,0,1,1} with
 * VP_MIN_VOXEL_OPACITY 0.05*O, a one-channel lookup shader with one
 * material (ambient 0.18, diffuse 0.35, specular 0.39, shininess 10),
 * light 0 from (0.3, 0.3, 1), depth cueing 1.4/1.5, VP_MAX_RAY_OPACITY
 * 0.95, VP_CONCAT_LEFT, PROJECT = vpWindow(-0.5..0.5 on every axis) and
 * MODEL = Ry(yaw) then Rx(pitch).
 *
 * The steps are separate so that each program keeps its own order, its
 * own timings and its own classification passes.  They use the VolPack
 * 1.0 interface only, so the programs that also build against the real
 * VolPack still do.  Each returns VP_OK or the first failing call's code,
 * with that call's name in s->step; nothing here prints or exits.
 */
#ifndef VP_SCENE_H
#define VP_SCENE_H

#include <stddef.h>

#include "volpack.h"

#ifdef __cplusplus
extern "C" {
#endif

/* the voxel of VolPack's example programs */
typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} RefVoxel;

#define REF_NORMAL_FIELD   0
#define REF_DENSITY_FIELD  1
#define REF_GRADIENT_FIELD 2

/* The library keeps pointers to the voxels and the tables: they live here
 * until ref_free(). */
typedef struct {
    vpContext *vpc;
    unsigned char *scalars;     /* xlen*ylen*zlen, x fastest */
    RefVoxel *voxels;           /* the raw volume, zeroed by ref_load */
    int xlen, ylen, zlen;
    float density_ramp[VP_SCALAR_MAX + 1];
    float gradient_ramp[VP_GRAD_MAX + 1];
    float shade_table[VP_NORM_MAX + 1];
    const char *step;           /* the call that failed */
} RefScene;

/* The default brainsmall.den in buf: $VP_TEST_DATA/brainsmall.den, else
 * test-data/brainsmall.den of the working directory (a build tree after
 * "make check", "make bench" or "make demo", which unpack it from
 * test/data/brainsmall.den.gz).  Never NULL. */
const char *ref_default_den(char *buf, size_t size);

/* Zeroes *s, then reads den (a .den file) or, when den is NULL, builds
 * the phantom of edge phantom_n (phantom.h), and allocates the voxels.
 * 0 on success, -1 if the file cannot be read or memory runs out. */
int ref_load(RefScene *s, const char *den, int phantom_n);

/* ref_load of den, or of ref_default_den()'s brainsmall when den is NULL,
 * saying on stderr (as program prog) why it could not: 0, else the exit
 * status for main (2: no path given, 1: the file cannot be read). */
int ref_load_den(RefScene *s, const char *den, const char *prog);

/* Creates the context unless s->vpc is already set, then declares the
 * volume, the voxel fields (num_shade_fields of them shade fields) and the
 * raw voxels. */
vpResult ref_layout(RefScene *s, int num_shade_fields);

/* vpVolumeNormals: fills the voxels from the scalars. */
vpResult ref_normals(RefScene *s);

/* The ramps for maximum opacity O, the classifier tables and
 * VP_MIN_VOXEL_OPACITY 0.05*O (classification is the caller's). */
vpResult ref_classifier(RefScene *s, double opacity);

/* Lookup shader, material, light 0 and depth cueing. */
vpResult ref_shading(RefScene *s);

/* VP_MAX_RAY_OPACITY 0.95, VP_CONCAT_LEFT, PROJECT = identity then
 * vpWindow; MODEL is left the current matrix. */
vpResult ref_view(RefScene *s);

/* MODEL = identity, Ry(yaw), Rx(pitch) (VP_CONCAT_LEFT: the pitch is
 * applied after the yaw); MODEL stays current.  No vpShadeTable. */
vpResult ref_model(RefScene *s, double yaw, double pitch);

/* Destroys the context and frees the volume; s may be half set up. */
void ref_free(RefScene *s);

/* CLOCK_MONOTONIC in milliseconds. */
double ref_now_ms(void);
/* The median of v[0..n-1] (n >= 1); sorts v. */
double ref_median(double *v, int n);
/* FNV-1a (32-bit) of n bytes: the image checksums the programs print. */
unsigned long ref_fnv1a(const unsigned char *p, size_t n);

#ifdef __cplusplus
}
#endif

#endif /* VP_SCENE_H */
