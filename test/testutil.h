/*
 * testutil.h: helpers shared by the volpack-stereo tests.
 *
 *  - 8-bit binary PGM (P5) reading and writing;
 *  - image metrics: PSNR, maximum absolute error, mean, SSIM;
 *  - locating the test data folder and the test output folder;
 *  - loading brainsmall.den and building the exact brainsmall pipeline
 *    VolPack used for the reference images (test/data/README, "The
 *    stereo references").
 *
 * Environment:
 *   VP_TEST_DATA    the test data folder that "make check" makes in the
 *                   build tree (default "test-data"): brainsmall.den,
 *                   unpacked from test/data/brainsmall.den.gz, and what
 *                   test/mkref (built against the original VolPack) made
 *                   from it: volpack-files/ and volpack-images/
 *   VP_TEST_OUTDIR  where tests write files (default ".")
 *   VP_TEST_KEEP    if set (non-empty, not "0"), tests keep their images
 */
#ifndef VP_TESTUTIL_H
#define VP_TESTUTIL_H

#include <stddef.h>
#include <stdio.h>
#include <stdint.h>
#include "volpack.h"

/* lets the helpers also build against the real VolPack 1.0 header */
#ifndef VPERROR_NO_MEMORY
#define VPERROR_NO_MEMORY 1013
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- images ---- */

typedef struct {
    int width, height;
    unsigned char *pix;         /* width*height bytes, row 0 first */
} tu_image;

/* Reads an 8-bit binary PGM (P5, maxval 1..255, comments allowed, at most
 * TU_PGM_MAX_PIXELS pixels; the pixels are the width*height bytes after
 * the one white-space byte that ends the header, anything after them is
 * ignored).  Returns 0 on success, -1 if the file cannot be opened, -2 if
 * it is not a valid 8-bit P5 file.  On success img->pix is malloc'd; on
 * failure img is empty (NULL, 0 x 0). */
/* The seed corpus folder: $VP_TOP_SRCDIR/test/corpus (set by "make
 * check"), else the compile-time VP_TOP_SRCDIR, else ./test/corpus. */
const char *tu_corpus_dir(void);

/* The whole of file name in folder dir (one more byte allocated, so an
 * empty file gives a valid block): malloc()ed, or NULL if it cannot be
 * read. */
unsigned char *tu_read_file(const char *dir, const char *name, size_t *size);

int tu_read_pgm(const char *path, tu_image *img);
/* The same from an open stream (read from its current position, which is
 * left after the pixels; not closed); no -1.  test/fuzz/fuzz_pgm.c. */
int tu_read_pgm_stream(FILE *fp, tu_image *img);
#define TU_PGM_MAX_PIXELS (1 << 28)
/* Writes an 8-bit P5 PGM ("P5\n<w> <h>\n255\n" + data).  0 on success. */
int tu_write_pgm(const char *path, const unsigned char *pix, int width,
                 int height);
void tu_image_free(tu_image *img);

/* PSNR in dB (peak 255) over n bytes; INFINITY for identical inputs. */
double tu_psnr(const unsigned char *a, const unsigned char *b, size_t n);
/* Largest |a[i] - b[i]|. */
int tu_max_abs_error(const unsigned char *a, const unsigned char *b,
                     size_t n);
/* Number of pixels where a and b differ. */
size_t tu_count_diff(const unsigned char *a, const unsigned char *b,
                     size_t n);
double tu_mean(const unsigned char *a, size_t n);
/* Mean SSIM of two grey images (Wang et al. 2004: 11x11 Gaussian window,
 * sigma 1.5, K1 = 0.01, K2 = 0.03, L = 255, windows fully inside the
 * image).  1.0 for identical images. */
double tu_ssim(const unsigned char *a, const unsigned char *b, int width,
               int height);

/* ---- folders ---- */

/* The test data folder: $VP_TEST_DATA or "test-data" (static string;
 * whether it exists is the caller's to check). */
const char *tu_data_dir(void);
/* malloc'd "<data folder>/<rel>" (NULL only when out of memory). */
char *tu_data_path(const char *rel);
int tu_file_exists(const char *path);
/* The output folder: $VP_TEST_OUTDIR or "." (static string). */
const char *tu_outdir(void);
/* malloc'd "<outdir>/<name>". */
char *tu_out_path(const char *name);
/* 1 if VP_TEST_KEEP is set to something other than "" or "0". */
int tu_keep_outputs(void);

/* ---- brainsmall ---- */

#define TU_BRAIN_HEADER 62
#define TU_BRAIN_XLEN   128
#define TU_BRAIN_YLEN   128
#define TU_BRAIN_ZLEN   84
#define TU_IMAGE_SIZE   256

/* Reads the scalars of a .den file (62-byte header, then xlen*ylen*zlen
 * bytes, x fastest).  Returns a malloc'd buffer of
 * TU_BRAIN_XLEN*TU_BRAIN_YLEN*TU_BRAIN_ZLEN bytes, or NULL. */
unsigned char *tu_load_den(const char *path);

/* The voxel of the VolPack examples (volume.h). */
typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} tu_voxel;

/*
 * Everything the reference pipeline needs.  The library keeps pointers to
 * the tables, the voxels and the image, so they live here until
 * tu_brain_free().
 */
typedef struct {
    vpContext *vpc;
    double opacity;                         /* O */
    unsigned char *scalars;                 /* the .den data */
    tu_voxel *voxels;                       /* 128x128x84 raw voxels */
    int voxels_size;
    float density_ramp[256];
    float gradient_ramp[VP_GRAD_MAX + 1];
    float shade_table[VP_NORM_MAX + 1];
    unsigned char image[TU_IMAGE_SIZE * TU_IMAGE_SIZE];
    char step[256];                         /* the call that failed */
} tu_brain;

/*
 * Builds the reference context for opacity O from den_path (NULL: the
 * data folder's brainsmall.den): 4-byte voxels through
 * vpVolumeNormals, the density and gradient ramps, VP_MIN_VOXEL_OPACITY
 * 0.05*O, vpClassifyVolume, lookup shader (1 channel, 1 material), the
 * material, VP_LIGHT0, depth cueing, VP_MAX_RAY_OPACITY 0.95,
 * VP_CONCAT_LEFT, PROJECT = identity then vpWindow, a 256x256 LUMINANCE
 * image.  MODEL and VIEW are identity; call tu_brain_set_model() before
 * rendering.
 *
 * Returns VP_OK with *out set, a VolPack error code (the failing call is
 * named in (*out)->step and *out is still set, so tu_brain_free() it), or
 * -1 if the .den file is missing or unreadable (*out is NULL).  Either
 * way tu_brain_failure() then says what failed (the call and its error
 * string, or the file that cannot be read).
 */
int tu_brain_create(double opacity, const char *den_path, tu_brain **out);
/* Why the last tu_brain_create() failed ("" after a success). */
const char *tu_brain_failure(void);

/* In a CMocka test: *pb = the reference context for opacity O, or the
 * test fails with tu_brain_failure() as its message. */
#define TU_BRAIN_OR_FAIL(opacity, pb)                                    \
    do {                                                                  \
        if (tu_brain_create((opacity), NULL, (pb)) != VP_OK) {            \
            tu_brain_free(*(pb));                                         \
            *(pb) = NULL;                                                 \
            fail_msg("%s", tu_brain_failure());                           \
        }                                                                 \
    } while (0)
/* MODEL = identity, vpRotate(Y, yaw), vpRotate(X, -15); vpShadeTable. */
vpResult tu_brain_set_model(tu_brain *b, double yaw_degrees);
/* VIEW = identity (view_yaw == 0) or vpRotate(Y, view_yaw).  The left eye
 * is +A/2, the right eye -A/2. */
vpResult tu_brain_set_view(tu_brain *b, double view_yaw_degrees);
/* vpRenderClassifiedVolume into b->image (pre-filled with 0xA5). */
vpResult tu_brain_render(tu_brain *b);
/* Destroys the context and frees all buffers; NULL is fine. */
void tu_brain_free(tu_brain *b);

/* ---- a small synthetic scene, for random views ---- */

#define TU_SMALL_X 23
#define TU_SMALL_Y 19
#define TU_SMALL_Z 15
#define TU_SMALL_N (TU_SMALL_X * TU_SMALL_Y * TU_SMALL_Z)

/* What the library keeps pointers to; lives until the contexts made from
 * it are destroyed (several may share one). */
typedef struct {
    uint32_t vox[TU_SMALL_N];
    unsigned char scalars[TU_SMALL_N];
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[(VP_NORM_MAX + 1) * 3];
    float shadow[(VP_NORM_MAX + 1) * 3];
} tu_small;

/*
 * A classified and shaded 23x19x15 blob with a sine texture: 4-byte raw
 * voxels (normal, density, gradient) through vpVolumeNormals, density and
 * gradient ramps, VP_MIN_VOXEL_OPACITY 0.05, a shadow lookup shader of
 * `channels` (1 or 3) channels (shadows off), one material, VP_LIGHT0
 * (the shadow light).  The same d always gives the same scene.  NULL on
 * any failure.
 */
vpContext *tu_small_scene(tu_small *d, int channels);

/* One random view of the small scene: what tu_random_view draws. */
typedef struct {
    double rot[3];              /* degrees about X, then Y, then Z */
    double angle;               /* a stereo angle in [0, VP_STEREO_ANGLE_MAX) */
    double cutoff;              /* VP_MAX_RAY_OPACITY: 0.95, 1.0 or 0.6 */
    int depth_cue;              /* VP_DEPTH_CUE on (every other view) */
    int shadow;                 /* VP_SHADOW on (every seventh view) */
    int w, h;                   /* image size, 24 .. max_size */
    int type, bpp;              /* a pixel type of the channel count */
    char text[200];             /* the view, for failure messages */
} tu_rview;

/* View number `index` from *seed: any orientation, angle and size; every
 * pixel type of `channels` (1 or 3) channels; the cutoff, depth cueing
 * and shadows by index. */
void tu_random_view(unsigned *seed, int index, int channels, int max_size,
                    tu_rview *v);

/* MODEL = identity, then the view's rotations; its VP_MAX_RAY_OPACITY,
 * VP_STEREO_ANGLE, depth cueing, shadows (and vpShadeTable) and image
 * (img, packed rows); VP_NUM_THREADS. */
vpResult tu_rview_apply(vpContext *vpc, const tu_rview *v,
                        unsigned char *img, int threads);

/* A 24-bit linear congruential generator: the same seed, the same views
 * on every platform.  tu_rand_unit is in [0, 1). */
unsigned tu_rand_next(unsigned *seed);
double tu_rand_unit(unsigned *seed);

/* ---- a reference ray caster ---- */

/* The voxel (x, y, z) of a scene, classified by the test itself from its
 * own voxels and tables: *opacity is the product of the classifier
 * lookups (the opacity of one voxel of path), colour[0..channels-1] the
 * shaded colour (the lookup shader's table entry). */
typedef void (*tu_ref_voxel_fn)(void *client, int x, int y, int z,
                                double *opacity, double *colour);

typedef struct {
    int xlen, ylen, zlen;
    int channels;               /* 1 (VP_LUMINANCE) or 3 (VP_RGB) */
    tu_ref_voxel_fn voxel;
    void *client;
} tu_ref_scene;

/*
 * A plain ray caster in double precision, written from the conventions of
 * vpRenderRayCast(3) and doc/raycast.md, sharing no code with the
 * library: it reads only the options of vpc (vpGetMatrix MODEL, VIEW and
 * PROJECT, VP_IMAGE_WIDTH/HEIGHT, VP_RAYCAST_STEP, VP_MIN_VOXEL_OPACITY,
 * VP_MAX_RAY_OPACITY, VP_DEPTH_CUE and its front factor and density).
 *  - geometry: the screen mapping Viewport.PROJECT.VIEW.MODEL.Pre of
 *    VolPack (Pre centres the volume and scales its longest side to 1;
 *    Viewport maps x, y from [-1, 1] to [0, size] and z to the depth
 *    s = (1 - z)/2), one ray through each pixel (x, y) of row y, column x;
 *  - samples on the depth grid shared by all rays, s_n = s0 - n ds, s0 the
 *    nearest depth of the box [-1, len] of voxel positions (the volume and
 *    its transparent border), ds the depth step that moves the ray
 *    VP_RAYCAST_STEP voxels;
 *  - each voxel classified (transparent at or below VP_MIN_VOXEL_OPACITY,
 *    opacity clamped to 1), opacity corrected for the step,
 *    a = 1 - (1 - o)^step, colour premultiplied by a; samples interpolate
 *    colour and opacity trilinearly, transparent outside the volume;
 *  - depth cue: colour times front * exp(-density (1 - max(s, 0)));
 *  - front-to-back "over" of the samples above VP_MIN_VOXEL_OPACITY,
 *    every sample to the back of the box when VP_MAX_RAY_OPACITY is 1 or
 *    more, else stopping once the opacity reaches it;
 *  - colour truncated and clamped to 0..255 into out (width * height *
 *    channels bytes, rows packed).
 * Returns VP_OK, or the error of the option read that failed (-1 when out
 * of memory or the matrices are singular).
 */
int tu_ref_raycast(vpContext *vpc, const tu_ref_scene *s,
                   unsigned char *out);

/* "VPERROR_BAD_OPTION (1009: ...)": a static buffer. */
const char *tu_error_name(vpResult code);

#ifdef __cplusplus
}
#endif

#endif /* VP_TESTUTIL_H */
