/*
 * mkref.c: makes the reference files and images of the original VolPack
 * 1.0 that the tests compare against.  "make check" builds it against the
 * installed original library (Debian package libvolpack1-dev: its
 * volpack.h, copied alone into a folder of the build tree, and its
 * libvolpack.a, linked by full path), never against include/volpack.h,
 * and runs it once:
 *
 *   test/mkref BRAINSMALL.DEN OUTDIR
 *
 * OUTDIR/volpack-files/: brainsmall.rv, brainsmall.oct and brainsmall.cv,
 *   made with the calls of VolPack's example programs makevolume,
 *   makeoctree and classifyvolume -octree (the same fields, ramps,
 *   thresholds and order as examples/volume.h of the package).
 * OUTDIR/volpack-images/rendervolume-classified.pgm: the image of the
 *   example rendervolume -classified, from that brainsmall.cv.
 * OUTDIR/volpack-images/opacityO-angleA/{mono,left,right}_Y.pgm: the
 *   stereo references (test/data/README), for yaws Y in 0 30 45 60 90 130
 *   200 300, through the reference pipeline of test/testutil.c.
 *
 * Exit status 0 on success; 1 with a message naming the failed call.
 */
#define _POSIX_C_SOURCE 200809L

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "volpack.h"
#include "testutil.h"

#ifdef VP_STEREO_ANGLE
#error "test/mkref.c must be built against the original VolPack 1.0 header"
#endif

/* examples/volume.h of VolPack */
typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} RawVoxel;

#define XLEN 128
#define YLEN 128
#define ZLEN 84
#define BPV ((int)sizeof(RawVoxel))
#define NORMAL_FIELD 0
#define DENSITY_FIELD 1
#define GRADIENT_FIELD 2
#define DENSITY_PARAM 0
#define GRADIENT_PARAM 1
#define OCTREE_THRESH 4
#define OCTREE_BASE_NODE_SIZE 4
#define IMAGE_SIZE 256

static int density_x[] = { 0, 24, 255 };
static float density_y[] = { 0.0f, 1.0f, 1.0f };
static int gradient_x[] = { 0, 5, 20, 221 };
static float gradient_y[] = { 0.0f, 0.0f, 1.0f, 1.0f };

static const char *outdir;
static RawVoxel *dummy_voxel;

static void die(const char *what, const char *detail)
{
    fprintf(stderr, "mkref: %s: %s\n", what, detail);
    exit(1);
}

#define VP(vpc, call)                                                     \
    do {                                                                  \
        if ((call) != VP_OK)                                              \
            die(#call, vpGetErrorString(vpGetError(vpc)));                \
    } while (0)

static char *path_of(const char *rel)
{
    static char buf[4096];
    snprintf(buf, sizeof buf, "%s/%s", outdir, rel);
    return buf;
}

static void make_dir(const char *rel)
{
    const char *p = path_of(rel);
    if (mkdir(p, 0755) != 0 && errno != EEXIST)
        die(p, strerror(errno));
}

static int open_in(const char *rel)
{
    const char *p = path_of(rel);
    int fd = open(p, O_RDONLY);
    if (fd < 0)
        die(p, strerror(errno));
    return fd;
}

static int open_out(const char *rel)
{
    const char *p = path_of(rel);
    int fd = open(p, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
        die(p, strerror(errno));
    return fd;
}

static void write_pgm(const char *rel, const unsigned char *pix)
{
    if (tu_write_pgm(path_of(rel), pix, IMAGE_SIZE, IMAGE_SIZE) != 0)
        die(path_of(rel), "cannot write");
}

static void layout(vpContext *vpc)
{
    VP(vpc, vpSetVolumeSize(vpc, XLEN, YLEN, ZLEN));
    VP(vpc, vpSetVoxelSize(vpc, BPV, 3, 2, 2));
    VP(vpc, vpSetVoxelField(vpc, NORMAL_FIELD, sizeof(short),
                            vpFieldOffset(dummy_voxel, normal), VP_NORM_MAX));
    VP(vpc, vpSetVoxelField(vpc, DENSITY_FIELD, 1,
                            vpFieldOffset(dummy_voxel, density), 255));
    VP(vpc, vpSetVoxelField(vpc, GRADIENT_FIELD, 1,
                            vpFieldOffset(dummy_voxel, gradient),
                            VP_GRAD_MAX));
}

/* makevolume */
static void make_volume(const char *den)
{
    vpContext *vpc = vpCreateContext();
    unsigned char *density = tu_load_den(den);
    const int n = XLEN * YLEN * ZLEN;
    RawVoxel *volume = malloc((size_t)n * sizeof(RawVoxel));
    int fd;

    if (vpc == NULL || volume == NULL)
        die("makevolume", "out of memory");
    if (density == NULL)
        die(den, "cannot read a 128x128x84 .den file");
    layout(vpc);
    VP(vpc, vpSetRawVoxels(vpc, volume, n * BPV, BPV, XLEN * BPV,
                           XLEN * YLEN * BPV));
    VP(vpc, vpVolumeNormals(vpc, density, n, DENSITY_FIELD, GRADIENT_FIELD,
                            NORMAL_FIELD));
    fd = open_out("volpack-files/brainsmall.rv");
    VP(vpc, vpStoreRawVolume(vpc, fd));
    close(fd);
    vpDestroyContext(vpc);
    free(volume);
    free(density);
}

/* makeoctree */
static void make_octree(void)
{
    vpContext *vpc = vpCreateContext();
    int fd = open_in("volpack-files/brainsmall.rv");

    VP(vpc, vpLoadRawVolume(vpc, fd));
    close(fd);
    VP(vpc, vpSetClassifierTable(vpc, DENSITY_PARAM, DENSITY_FIELD, NULL, 0));
    VP(vpc, vpSetClassifierTable(vpc, GRADIENT_PARAM, GRADIENT_FIELD, NULL,
                                 0));
    VP(vpc, vpMinMaxOctreeThreshold(vpc, DENSITY_PARAM, OCTREE_THRESH));
    VP(vpc, vpMinMaxOctreeThreshold(vpc, GRADIENT_PARAM, OCTREE_THRESH));
    VP(vpc, vpCreateMinMaxOctree(vpc, 0, OCTREE_BASE_NODE_SIZE));
    fd = open_out("volpack-files/brainsmall.oct");
    VP(vpc, vpStoreMinMaxOctree(vpc, fd));
    close(fd);
    vpDestroyContext(vpc);
}

/* classifyvolume -octree */
static void classify_volume(void)
{
    static float density_ramp[256], gradient_ramp[VP_GRAD_MAX + 1];
    vpContext *vpc = vpCreateContext();
    int fd = open_in("volpack-files/brainsmall.rv");

    VP(vpc, vpLoadRawVolume(vpc, fd));
    close(fd);
    VP(vpc, vpRamp(density_ramp, sizeof(float), 3, density_x, density_y));
    VP(vpc, vpSetClassifierTable(vpc, DENSITY_PARAM, DENSITY_FIELD,
                                 density_ramp, sizeof(density_ramp)));
    VP(vpc, vpRamp(gradient_ramp, sizeof(float), 4, gradient_x,
                   gradient_y));
    VP(vpc, vpSetClassifierTable(vpc, GRADIENT_PARAM, GRADIENT_FIELD,
                                 gradient_ramp, sizeof(gradient_ramp)));
    VP(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
    fd = open_in("volpack-files/brainsmall.oct");
    VP(vpc, vpLoadMinMaxOctree(vpc, fd));
    close(fd);
    VP(vpc, vpClassifyVolume(vpc));
    fd = open_out("volpack-files/brainsmall.cv");
    VP(vpc, vpStoreClassifiedVolume(vpc, fd));
    close(fd);
    vpDestroyContext(vpc);
}

/* rendervolume -classified (one frame) */
static void render_classified(void)
{
    static float shade_table[VP_NORM_MAX + 1];
    static unsigned char image[IMAGE_SIZE * IMAGE_SIZE];
    vpContext *vpc = vpCreateContext();
    int fd = open_in("volpack-files/brainsmall.cv");

    VP(vpc, vpLoadClassifiedVolume(vpc, fd));
    close(fd);
    VP(vpc, vpSetLookupShader(vpc, 1, 1, NORMAL_FIELD, shade_table,
                              sizeof(shade_table), 0, NULL, 0));
    VP(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                          0.18, 0.18, 0.18));
    VP(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                          0.35, 0.35, 0.35));
    VP(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                          0.39, 0.39, 0.39));
    VP(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                          10.0, 0.0, 0.0));
    VP(vpc, vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    VP(vpc, vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    VP(vpc, vpEnable(vpc, VP_LIGHT0, 1));
    VP(vpc, vpSetDepthCueing(vpc, 1.4, 1.5));
    VP(vpc, vpEnable(vpc, VP_DEPTH_CUE, 1));
    VP(vpc, vpSeti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    VP(vpc, vpRotate(vpc, VP_Y_AXIS, 130.0));
    VP(vpc, vpRotate(vpc, VP_X_AXIS, -15.0));
    VP(vpc, vpCurrentMatrix(vpc, VP_PROJECT));
    VP(vpc, vpIdentityMatrix(vpc));
    VP(vpc, vpWindow(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    VP(vpc, vpCurrentMatrix(vpc, VP_MODEL));
    VP(vpc, vpSetImage(vpc, image, IMAGE_SIZE, IMAGE_SIZE, IMAGE_SIZE,
                       VP_LUMINANCE));
    VP(vpc, vpSetd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    VP(vpc, vpShadeTable(vpc));
    VP(vpc, vpRenderClassifiedVolume(vpc));
    write_pgm("volpack-images/rendervolume-classified.pgm", image);
    vpDestroyContext(vpc);
}

/* The stereo references: opacity O, eye angle A. */
static void stereo_refs(const char *den, double opacity, double angle)
{
    static const int yaws[] = { 0, 30, 45, 60, 90, 130, 200, 300 };
    char folder[64], rel[128];
    tu_brain *b;
    size_t i;

    snprintf(folder, sizeof folder, "volpack-images/opacity%.1f-angle%.1f",
             opacity, angle);
    make_dir(folder);
    if (tu_brain_create(opacity, den, &b) != VP_OK)
        die("stereo references", tu_brain_failure());
    for (i = 0; i < sizeof yaws / sizeof yaws[0]; i++) {
        static const char *eye[3] = { "mono", "left", "right" };
        const double view[3] = { 0.0, angle / 2, -angle / 2 };
        int e;

        if (tu_brain_set_model(b, yaws[i]) != VP_OK)
            die(b->step, vpGetErrorString(vpGetError(b->vpc)));
        for (e = 0; e < 3; e++) {
            if (tu_brain_set_view(b, view[e]) != VP_OK ||
                tu_brain_render(b) != VP_OK)
                die(b->step, vpGetErrorString(vpGetError(b->vpc)));
            snprintf(rel, sizeof rel, "%s/%s_%d.pgm", folder, eye[e],
                     yaws[i]);
            write_pgm(rel, b->image);
        }
    }
    tu_brain_free(b);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: mkref BRAINSMALL.DEN OUTDIR\n");
        return 2;
    }
    outdir = argv[2];
    make_dir("volpack-files");
    make_dir("volpack-images");
    make_volume(argv[1]);
    make_octree();
    classify_volume();
    render_classified();
    stereo_refs(argv[1], 0.2, 1.0);
    stereo_refs(argv[1], 1.0, 1.0);
    stereo_refs(argv[1], 1.0, 2.0);
    return 0;
}
