/*
 * test_filediff.c: the reverse file differential.  Files our library
 * writes (.rv, .cv, .oct, .vpc) must load in the real VolPack 1.0 and
 * render there the same image as the real VolPack renders from the same
 * data in memory; and the other way round, files the real VolPack writes
 * for the same scene must load in ours and render what ours renders from
 * memory.  Both directions are exact equalities (the same renderer sees
 * the same data); ours against the real VolPack is a measured PSNR bar.
 * The files themselves are also compared byte for byte with the real
 * VolPack's files of the same scene (as far as the format defines bytes).
 *
 * The real library is /usr/lib/x86_64-linux-gnu/libvolpack.so.1 (Debian
 * libvolpack1; VOLPACK_LIB overrides), opened with dlopen(RTLD_NOW |
 * RTLD_LOCAL | RTLD_DEEPBIND) so that its calls of its own public
 * functions reach its own code, not ours, and called through dlsym'd
 * pointers (the 1.0 prototypes are ours).  Without it every test fails
 * with a message (libvolpack1-dev, which the README's test command
 * installs, brings it).  Under AddressSanitizer, which refuses
 * RTLD_DEEPBIND, it is opened without that flag, which is safe only
 * because this program links our library statically and exports no vp*
 * symbol (checked: dlsym(RTLD_DEFAULT, "vpCreateContext") == NULL); when
 * it does, the real VolPack cannot be loaded safely and the tests are
 * skipped with that reason.
 *
 * The scene: a 32x28x24 volume of VolPack's example voxel {short normal;
 * uchar density; uchar gradient}, normals and the shade table computed
 * once by our library and given to both (so only the files and the
 * renderers differ), the example classifier, depth cueing, MODEL =
 * Ry(yaw) Rx(-15), a 72x60 VP_LUMINANCE image.  Files go to the test
 * output folder (tu_out_path), and are removed unless VP_TEST_KEEP is set.
 *
 * Measured (Debian libvolpack1 1.0b3-9): all four kinds load both ways
 * and render identically; our .rv and .cv equal VolPack's byte for byte,
 * our .oct equals VolPack's in every defined byte (VolPack leaves the
 * node status/padding bytes uninitialised), our .vpc equals VolPack's
 * but for the pointer members.  On this scene ours and VolPack render
 * identical images from memory too.
 */
#define _GNU_SOURCE             /* RTLD_DEEPBIND */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <cmocka.h>

#include <dlfcn.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "volpack.h"
#include "testutil.h"

/* The real VolPack's vpStoreMinMaxOctree writes its nodes' status and
 * padding bytes uninitialised (valgrind: "write(buf) points to
 * uninitialised byte(s)").  That is its own bug, not ours: valgrind's
 * error reporting is switched off around that one call of the real
 * library (header-only client requests; no-ops outside valgrind). */
#if defined(__has_include)
#if __has_include(<valgrind/valgrind.h>)
#include <valgrind/valgrind.h>
#endif
#endif
#ifndef VALGRIND_DISABLE_ERROR_REPORTING
#define VALGRIND_DISABLE_ERROR_REPORTING do { } while (0)
#define VALGRIND_ENABLE_ERROR_REPORTING do { } while (0)
#endif

#define DEFAULT_VOLPACK "/usr/lib/x86_64-linux-gnu/libvolpack.so.1"

/* ------------------------------------------------------------------ */
/* the two libraries behind one table of function pointers              */
/* ------------------------------------------------------------------ */

#define VP_FUNCS(X) \
    X(CreateContext) X(DestroyContext) X(SetVolumeSize) X(SetVoxelSize) \
    X(SetVoxelField) X(SetRawVoxels) X(SetClassifierTable) X(Setd) \
    X(Seti) X(Enable) X(SetDepthCueing) X(ClassifyVolume) \
    X(SetLookupShader) X(CurrentMatrix) X(IdentityMatrix) X(Rotate) \
    X(Window) X(SetImage) X(RenderClassifiedVolume) X(RenderRawVolume) \
    X(MinMaxOctreeThreshold) X(CreateMinMaxOctree) X(LoadRawVolume) \
    X(StoreRawVolume) X(LoadClassifiedVolume) X(StoreClassifiedVolume) \
    X(LoadMinMaxOctree) X(StoreMinMaxOctree) X(LoadContext) \
    X(StoreContext) X(Getp) X(GetErrorString)

typedef struct {
    const char *name;
#define X(f) __typeof__(vp##f) *f;
    VP_FUNCS(X)
#undef X
} Lib;

static Lib ours = {
    "ours",
#define X(f) vp##f,
    VP_FUNCS(X)
#undef X
};
static Lib real;
static int have_real = -1;      /* -1: not tried yet */
static char no_real[512];
static int real_unloadable;     /* a sanitizer build: skip, not fail */
static void *real_handle;

static void load_real(void)
{
    const char *path = getenv("VOLPACK_LIB");
    int flags = RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND;

    if (have_real >= 0)
        return;
    have_real = 0;
    if (path == NULL || path[0] == '\0')
        path = DEFAULT_VOLPACK;
#if defined(__SANITIZE_ADDRESS__)
    if (dlsym(RTLD_DEFAULT, "vpCreateContext") != NULL) {
        snprintf(no_real, sizeof no_real, "AddressSanitizer refuses "
                 "RTLD_DEEPBIND and our vp* symbols are global: the real "
                 "VolPack cannot be loaded safely");
        real_unloadable = 1;
        return;
    }
    flags &= ~RTLD_DEEPBIND;
#endif
    if (access(path, R_OK) != 0) {
        snprintf(no_real, sizeof no_real, "the real VolPack (%s) is not "
                 "installed (Debian package libvolpack1)", path);
        return;
    }
    real_handle = dlopen(path, flags);
    if (real_handle == NULL) {
        snprintf(no_real, sizeof no_real, "cannot dlopen %s: %s", path,
                 dlerror());
        return;
    }
    real.name = "VolPack";
#define X(f) \
    if ((*(void **)&real.f = dlsym(real_handle, "vp" #f)) == NULL) { \
        snprintf(no_real, sizeof no_real, "%s lacks vp" #f, path); \
        return; \
    } \
    if ((void *)real.f == (void *)vp##f) { \
        snprintf(no_real, sizeof no_real, "vp" #f " of %s resolves to " \
                 "our library", path); \
        return; \
    }
    VP_FUNCS(X)
#undef X
    have_real = 1;
    printf("# real VolPack: %s%s\n", path,
           flags & RTLD_DEEPBIND ? " (RTLD_DEEPBIND)" : "");
}

#define NEED_REAL() \
    do { \
        load_real(); \
        if (have_real != 1 && real_unloadable) { \
            printf("# SKIP: %s\n", no_real); \
            skip(); \
        } \
        if (have_real != 1) \
            fail_msg("%s", no_real); \
    } while (0)

#define CHECK(L, call) \
    do { \
        vpResult r_ = (L)->call; \
        if (r_ != VP_OK) \
            fail_msg("%s: %s: %u (%s)", (L)->name, #call, r_, \
                     (L)->GetErrorString(r_) ? (L)->GetErrorString(r_) \
                                             : "?"); \
    } while (0)

/* ------------------------------------------------------------------ */
/* the scene                                                            */
/* ------------------------------------------------------------------ */

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} voxel;

#define NX 32
#define NY 28
#define NZ 24
#define NVOX (NX * NY * NZ)
#define IW 72
#define IH 60
#define NPIX (IW * IH)

static voxel vox[NVOX];
static float density_ramp[256];
static float gradient_ramp[VP_GRAD_MAX + 1];
static float shade_table[VP_NORM_MAX + 1];
static int scene_ready;

/* An asymmetric smooth field: two blobs and a bar. */
static void make_scalars(unsigned char *s)
{
    for (int z = 0; z < NZ; z++)
        for (int y = 0; y < NY; y++)
            for (int x = 0; x < NX; x++) {
                double u = (x + 0.5) / NX * 2 - 1;
                double v = (y + 0.5) / NY * 2 - 1;
                double w = (z + 0.5) / NZ * 2 - 1;
                double d1 = ((u + 0.3) * (u + 0.3) + (v - 0.15) * (v - 0.15) +
                             w * w) / 0.25;
                double d2 = ((u - 0.35) * (u - 0.35) + (v + 0.3) * (v + 0.3) +
                             (w - 0.2) * (w - 0.2)) / 0.09;
                double val = 0.0;
                if (d1 < 1.0)
                    val += 230.0 * (1.0 - d1);
                if (d2 < 1.0)
                    val += 160.0 * (1.0 - d2 * d2);
                if (fabs(u - 0.45) < 0.12 && fabs(v - 0.5) < 0.12 &&
                    fabs(w) < 0.7)
                    val += 120.0;
                s[((size_t)z * NY + y) * NX + x] =
                    (unsigned char)(val > 255.0 ? 255.0 : val);
            }
}

static void setup_layout(const Lib *L, vpContext *vpc)
{
    CHECK(L, SetVolumeSize(vpc, NX, NY, NZ));
    CHECK(L, SetVoxelSize(vpc, sizeof(voxel), 3, 2, 2));
    CHECK(L, SetVoxelField(vpc, 0, 2, offsetof(voxel, normal), VP_NORM_MAX));
    CHECK(L, SetVoxelField(vpc, 1, 1, offsetof(voxel, density), 255));
    CHECK(L, SetVoxelField(vpc, 2, 1, offsetof(voxel, gradient),
                           VP_GRAD_MAX));
}

static void setup_voxels(const Lib *L, vpContext *vpc)
{
    CHECK(L, SetRawVoxels(vpc, vox, sizeof vox, sizeof(voxel),
                          sizeof(voxel) * NX, sizeof(voxel) * NX * NY));
}

static void setup_classifier(const Lib *L, vpContext *vpc)
{
    CHECK(L, SetClassifierTable(vpc, 0, 1, density_ramp,
                                sizeof density_ramp));
    CHECK(L, SetClassifierTable(vpc, 1, 2, gradient_ramp,
                                sizeof gradient_ramp));
    CHECK(L, Setd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
}

static void setup_shader(const Lib *L, vpContext *vpc)
{
    CHECK(L, SetLookupShader(vpc, 1, 1, 0, shade_table, sizeof shade_table,
                             0, NULL, 0));
}

static void setup_view(const Lib *L, vpContext *vpc, unsigned char *img,
                       double yaw)
{
    CHECK(L, Setd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(L, SetDepthCueing(vpc, 1.4, 1.5));
    CHECK(L, Enable(vpc, VP_DEPTH_CUE, 1));
    CHECK(L, Seti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(L, CurrentMatrix(vpc, VP_PROJECT));
    CHECK(L, IdentityMatrix(vpc));
    CHECK(L, Window(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    CHECK(L, CurrentMatrix(vpc, VP_MODEL));
    CHECK(L, IdentityMatrix(vpc));
    CHECK(L, Rotate(vpc, VP_Y_AXIS, yaw));
    CHECK(L, Rotate(vpc, VP_X_AXIS, -15.0));
    CHECK(L, SetImage(vpc, img, IW, IH, IW, VP_LUMINANCE));
}

/* The whole in-memory scene in a new context of library L. */
static vpContext *scene_context(const Lib *L, unsigned char *img,
                                double yaw)
{
    vpContext *vpc = L->CreateContext();
    assert_non_null(vpc);
    setup_layout(L, vpc);
    setup_voxels(L, vpc);
    setup_classifier(L, vpc);
    setup_shader(L, vpc);
    setup_view(L, vpc, img, yaw);
    return vpc;
}

/* The voxels, ramps and shade table, computed once by our library. */
static void make_scene(void)
{
    unsigned char *s;
    vpContext *vpc;
    int dx[3] = {0, 40, 255}, gx[4] = {0, 5, 20, VP_GRAD_MAX};
    float dy[3] = {0.0f, 1.0f, 1.0f}, gy[4] = {0.0f, 0.0f, 1.0f, 1.0f};

    if (scene_ready)
        return;
    s = malloc(NVOX);
    assert_non_null(s);
    make_scalars(s);
    assert_int_equal(vpRamp(density_ramp, sizeof(float), 3, dx, dy), VP_OK);
    assert_int_equal(vpRamp(gradient_ramp, sizeof(float), 4, gx, gy), VP_OK);
    vpc = vpCreateContext();
    assert_non_null(vpc);
    setup_layout(&ours, vpc);
    setup_voxels(&ours, vpc);
    assert_int_equal(vpVolumeNormals(vpc, s, NVOX, 1, 2, 0), VP_OK);
    setup_shader(&ours, vpc);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT,
                                   VP_BOTH_SIDES, 0.18, 0.18, 0.18), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE,
                                   VP_BOTH_SIDES, 0.35, 0.35, 0.35), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR,
                                   VP_BOTH_SIDES, 0.39, 0.39, 0.39), VP_OK);
    assert_int_equal(vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS,
                                   VP_BOTH_SIDES, 10.0, 0.0, 0.0), VP_OK);
    assert_int_equal(vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0),
                     VP_OK);
    assert_int_equal(vpShadeTable(vpc), VP_OK);
    vpDestroyContext(vpc);
    free(s);
    scene_ready = 1;
}

/* ------------------------------------------------------------------ */
/* files and images                                                     */
/* ------------------------------------------------------------------ */

static char *out_file(const char *name)
{
    char *p = tu_out_path(name);
    assert_non_null(p);
    return p;
}

static void store(const Lib *L, vpContext *vpc,
                  vpResult (*fn)(vpContext *, int), const char *path,
                  const char *what)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    vpResult r;
    if (fd < 0)
        fail_msg("cannot create %s", path);
    r = fn(vpc, fd);
    close(fd);
    if (r != VP_OK)
        fail_msg("%s: %s of %s: %u", L->name, what, path, r);
}

static vpResult load(vpContext *vpc, vpResult (*fn)(vpContext *, int),
                     const char *path)
{
    int fd = open(path, O_RDONLY);
    vpResult r;
    if (fd < 0)
        fail_msg("cannot open %s", path);
    r = fn(vpc, fd);
    close(fd);
    return r;
}

static unsigned char *slurp(const char *path, size_t *len)
{
    struct stat st;
    unsigned char *buf;
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    assert_int_equal(fstat(fileno(fp), &st), 0);
    buf = malloc((size_t)st.st_size + 1);
    assert_non_null(buf);
    assert_true(fread(buf, 1, (size_t)st.st_size, fp) == (size_t)st.st_size);
    fclose(fp);
    *len = (size_t)st.st_size;
    return buf;
}

static void remove_file(const char *path)
{
    if (!tu_keep_outputs())
        unlink(path);
}

static void render(const Lib *L, vpContext *vpc, unsigned char *img,
                   int classified)
{
    memset(img, 0xA5, NPIX);
    if (classified)
        CHECK(L, RenderClassifiedVolume(vpc));
    else
        CHECK(L, RenderRawVolume(vpc));
}

static void assert_nonblank(const unsigned char *img)
{
    size_t k = 0;
    for (size_t i = 0; i < NPIX; i++)
        k += img[i] > 60;
    assert_true(k >= 300);
}

static void assert_same(const char *what, const unsigned char *a,
                        const unsigned char *b)
{
    size_t d = tu_count_diff(a, b, NPIX);
    if (d != 0)
        fail_msg("%s: %zu of %d pixels differ (max error %d)", what, d, NPIX,
                 tu_max_abs_error(a, b, NPIX));
}

/* Ours against the real VolPack.  Measured over yaw 0, 35, 100, raw,
 * octree and classified: identical images.  The bounds allow what the
 * brainsmall reference tests see (a few pixels one grey level apart):
 * max error 1 on at most 1 % of the pixels. */
#define MAX_ERR       1
#define MAX_DIFF_FRAC 0.01

static void compare_libs(const char *what, const unsigned char *a,
                         const unsigned char *b)
{
    double p = tu_psnr(a, b, NPIX);
    int e = tu_max_abs_error(a, b, NPIX);
    size_t d = tu_count_diff(a, b, NPIX);
    printf("# %s: PSNR %.2f dB, max error %d, %zu of %d pixels differ\n",
           what, p, e, d, NPIX);
    assert_true(e <= MAX_ERR);
    assert_true(d <= MAX_DIFF_FRAC * NPIX);
}

static const double yaws[3] = {0.0, 35.0, 100.0};

/* Frees the tables a real vpLoadContext allocated (the application owns
 * them). */
static void free_loaded_tables(const Lib *L, vpContext *vpc)
{
    void *p = NULL;
    void *cl[VP_MAX_FIELDS] = {NULL};
    CHECK(L, Getp(vpc, VP_SHADE_COLOR_TABLE, &p));
    free(p);
    p = NULL;
    CHECK(L, Getp(vpc, VP_SHADE_WEIGHT_TABLE, &p));
    free(p);
    CHECK(L, Getp(vpc, VP_CLASSIFY_TABLES, cl));
    for (int i = 0; i < VP_MAX_FIELDS; i++)
        free(cl[i]);
}

static uint32_t rd32(const unsigned char *p)
{
    uint32_t v;
    memcpy(&v, p, 4);
    return v;
}

/* Marks the bytes of one .oct node (and, recursively, its children) that
 * carry meaning: the min/max values and the child offset.  Returns the
 * number of nodes visited, -1 if the tree leaves the data. */
static long oct_mark(const unsigned char *f, size_t len, unsigned char *mask,
                     size_t node, int level)
{
    size_t data = 56 + 12 * (size_t)rd32(f + 16);
    int ncp = (int)rd32(f + 16), levels = (int)rd32(f + 20);
    size_t base = rd32(f + 36), nonbase = rd32(f + 40);
    size_t child_at = rd32(f + 48);
    size_t size = level == levels - 1 ? base : nonbase;
    long count = 1;

    if (data + node + size > len)
        return -1;
    for (int p = 0; p < ncp; p++) {
        size_t psize = rd32(f + 56 + 4 * p);
        size_t off = rd32(f + 56 + 8 * ncp + 4 * p);
        memset(mask + data + node + off, 1, 2 * psize);
    }
    if (level < levels - 1) {
        uint32_t child = rd32(f + data + node + child_at);
        memset(mask + data + node + child_at, 1, 4);
        if (child != 0) {
            size_t csize = level + 1 == levels - 1 ? base : nonbase;
            for (int c = 0; c < 8; c++) {
                long n = oct_mark(f, len, mask, child + c * csize,
                                  level + 1);
                if (n < 0)
                    return -1;
                count += n;
            }
        }
    }
    return count;
}

/* The .oct files a and b are equal in every byte the format defines:
 * the header, the parameter tables and each node's min, max and child
 * offset.  The status byte and the padding are left out (recomputed at
 * every use; VolPack leaves them uninitialised). */
static void assert_oct_equal(const unsigned char *a, const unsigned char *b,
                             size_t len)
{
    unsigned char *mask = calloc(len, 1);
    size_t data, meaningful = 0;
    long nodes;

    assert_non_null(mask);
    assert_true(len >= 56);
    data = 56 + 12 * (size_t)rd32(a + 16);
    assert_true(data <= len);
    memset(mask, 1, data);
    nodes = oct_mark(a, len, mask, 0, 0);
    assert_true(nodes > 0);
    for (size_t i = 0; i < len; i++) {
        if (!mask[i])
            continue;
        meaningful++;
        if (a[i] != b[i])
            fail_msg(".oct byte %zu differs: %u vs %u", i, a[i], b[i]);
    }
    printf("# .oct: %ld nodes, %zu of %zu bytes compared, all equal\n",
           nodes, meaningful, len);
    free(mask);
}

/* The .vpc files a and b (x86-64 layout, facts 3.4) are equal but for the
 * pointer members, which only mean something in the writing process. */
static void assert_vpc_equal(const unsigned char *a, const unsigned char *b,
                             size_t len)
{
    /* raw_voxels, clsfy_table[6], shade_color_table, shade_weight_table,
     * image, shadow_color_table: offsets in the struct prefix */
    static const size_t ptr_at[][2] = {
        {72, 8}, {136, 48}, {216, 8}, {232, 8}, {2016, 8}, {2104, 8}
    };
    size_t ndiff = 0;
    for (size_t i = 0; i < len; i++) {
        int is_ptr = 0;
        for (size_t k = 0; k < sizeof ptr_at / sizeof ptr_at[0]; k++)
            if (i >= 24 + ptr_at[k][0] && i < 24 + ptr_at[k][0] + ptr_at[k][1])
                is_ptr = 1;
        if (is_ptr) {
            ndiff += a[i] != b[i];
            continue;
        }
        if (a[i] != b[i])
            fail_msg(".vpc byte %zu (struct offset %zd) differs: %u vs %u",
                     i, (ptrdiff_t)i - 24, a[i], b[i]);
    }
    printf("# .vpc: equal but for %zu pointer bytes\n", ndiff);
}

/* ------------------------------------------------------------------ */
/* tests                                                                */
/* ------------------------------------------------------------------ */

/* The baseline: both libraries render the in-memory scene alike. */
static void test_memory_baseline(void **state)
{
    (void)state;
    static unsigned char a[NPIX], b[NPIX];
    NEED_REAL();
    make_scene();
    for (int v = 0; v < 3; v++) {
        vpContext *co = scene_context(&ours, a, yaws[v]);
        vpContext *cr = scene_context(&real, b, yaws[v]);
        char what[80];
        for (int cls = 0; cls < 2; cls++) {
            if (cls) {
                CHECK(&ours, ClassifyVolume(co));
                CHECK(&real, ClassifyVolume(cr));
            }
            render(&ours, co, a, cls);
            render(&real, cr, b, cls);
            assert_nonblank(a);
            assert_nonblank(b);
            snprintf(what, sizeof what, "memory, yaw %.0f, %s: ours vs "
                     "VolPack", yaws[v], cls ? "classified" : "raw");
            compare_libs(what, a, b);
        }
        ours.DestroyContext(co);
        real.DestroyContext(cr);
    }
}

/* .rv: ours writes what VolPack writes, byte for byte; VolPack loads ours
 * and renders what it renders from memory; and the reverse. */
static void test_rv(void **state)
{
    (void)state;
    static unsigned char mem_o[NPIX], mem_r[NPIX], img[NPIX];
    char *po = out_file("filediff_ours.rv"), *pr = out_file("filediff_vp.rv");
    size_t lo, lr;
    NEED_REAL();
    make_scene();
    vpContext *co = scene_context(&ours, mem_o, yaws[1]);
    vpContext *cr = scene_context(&real, mem_r, yaws[1]);
    store(&ours, co, ours.StoreRawVolume, po, "vpStoreRawVolume");
    store(&real, cr, real.StoreRawVolume, pr, "vpStoreRawVolume");
    unsigned char *fo = slurp(po, &lo), *fr = slurp(pr, &lr);
    assert_int_equal(lo, lr);
    assert_memory_equal(fo, fr, lo);
    free(fo);
    free(fr);
    render(&ours, co, mem_o, 0);
    render(&real, cr, mem_r, 0);

    /* ours -> VolPack */
    vpContext *c = real.CreateContext();
    assert_int_equal(load(c, real.LoadRawVolume, po), VP_OK);
    setup_classifier(&real, c);
    setup_shader(&real, c);
    setup_view(&real, c, img, yaws[1]);
    render(&real, c, img, 0);
    assert_nonblank(img);
    assert_same("our .rv in VolPack vs VolPack from memory", img, mem_r);
    compare_libs("our .rv in VolPack vs ours from memory", img, mem_o);
    void *data = NULL;
    CHECK(&real, Getp(c, VP_VOXEL_DATA, &data));
    real.DestroyContext(c);
    free(data);

    /* VolPack -> ours */
    c = vpCreateContext();
    assert_int_equal(load(c, vpLoadRawVolume, pr), VP_OK);
    setup_classifier(&ours, c);
    setup_shader(&ours, c);
    setup_view(&ours, c, img, yaws[1]);
    render(&ours, c, img, 0);
    assert_same("VolPack's .rv in ours vs ours from memory", img, mem_o);
    data = NULL;
    CHECK(&ours, Getp(c, VP_VOXEL_DATA, &data));
    vpDestroyContext(c);
    free(data);

    ours.DestroyContext(co);
    real.DestroyContext(cr);
    remove_file(po);
    remove_file(pr);
    free(po);
    free(pr);
}

/* .cv: the classified volume, for three views (all three run-length
 * copies exist after vpClassifyVolume). */
static void test_cv(void **state)
{
    (void)state;
    static unsigned char mem_o[NPIX], mem_r[NPIX], img[NPIX];
    char *po = out_file("filediff_ours.cv"), *pr = out_file("filediff_vp.cv");
    size_t lo, lr;
    NEED_REAL();
    make_scene();
    vpContext *co = scene_context(&ours, mem_o, yaws[0]);
    vpContext *cr = scene_context(&real, mem_r, yaws[0]);
    CHECK(&ours, ClassifyVolume(co));
    CHECK(&real, ClassifyVolume(cr));
    store(&ours, co, ours.StoreClassifiedVolume, po,
          "vpStoreClassifiedVolume");
    store(&real, cr, real.StoreClassifiedVolume, pr,
          "vpStoreClassifiedVolume");
    unsigned char *fo = slurp(po, &lo), *fr = slurp(pr, &lr);
    printf("# .cv: ours %zu bytes, VolPack %zu bytes, %s\n", lo, lr,
           lo == lr && memcmp(fo, fr, lo) == 0 ? "identical" : "different");
    assert_int_equal(lo, lr);
    assert_memory_equal(fo, fr, lo);
    free(fo);
    free(fr);

    vpContext *cro = real.CreateContext();      /* ours -> VolPack */
    vpContext *cor = vpCreateContext();         /* VolPack -> ours */
    assert_int_equal(load(cro, real.LoadClassifiedVolume, po), VP_OK);
    assert_int_equal(load(cor, vpLoadClassifiedVolume, pr), VP_OK);
    setup_shader(&real, cro);
    setup_shader(&ours, cor);
    for (int v = 0; v < 3; v++) {
        char what[80];
        setup_view(&ours, co, mem_o, yaws[v]);
        setup_view(&real, cr, mem_r, yaws[v]);
        render(&ours, co, mem_o, 1);
        render(&real, cr, mem_r, 1);
        setup_view(&real, cro, img, yaws[v]);
        render(&real, cro, img, 1);
        assert_nonblank(img);
        snprintf(what, sizeof what, "our .cv in VolPack vs VolPack from "
                 "memory, yaw %.0f", yaws[v]);
        assert_same(what, img, mem_r);
        snprintf(what, sizeof what, "our .cv in VolPack vs ours, yaw %.0f",
                 yaws[v]);
        compare_libs(what, img, mem_o);
        setup_view(&ours, cor, img, yaws[v]);
        render(&ours, cor, img, 1);
        snprintf(what, sizeof what, "VolPack's .cv in ours vs ours from "
                 "memory, yaw %.0f", yaws[v]);
        assert_same(what, img, mem_o);
    }
    real.DestroyContext(cro);
    vpDestroyContext(cor);
    ours.DestroyContext(co);
    real.DestroyContext(cr);
    remove_file(po);
    remove_file(pr);
    free(po);
    free(pr);
}

/* .oct: the min-max octree.  Loading needs the raw volume and the
 * classifier fields already set. */
static void test_oct(void **state)
{
    (void)state;
    static unsigned char mem_o[NPIX], mem_r[NPIX], img[NPIX];
    char *po = out_file("filediff_ours.oct");
    char *pr = out_file("filediff_vp.oct");
    size_t lo, lr;
    NEED_REAL();
    make_scene();
    vpContext *co = scene_context(&ours, mem_o, yaws[2]);
    vpContext *cr = scene_context(&real, mem_r, yaws[2]);
    render(&ours, co, mem_o, 0);        /* no octree yet */
    render(&real, cr, mem_r, 0);
    for (int k = 0; k < 2; k++) {
        const Lib *L = k ? &real : &ours;
        vpContext *c = k ? cr : co;
        CHECK(L, MinMaxOctreeThreshold(c, 0, 4));
        CHECK(L, MinMaxOctreeThreshold(c, 1, 4));
        CHECK(L, CreateMinMaxOctree(c, 0, 4));
    }
    store(&ours, co, ours.StoreMinMaxOctree, po, "vpStoreMinMaxOctree");
    VALGRIND_DISABLE_ERROR_REPORTING;
    store(&real, cr, real.StoreMinMaxOctree, pr, "vpStoreMinMaxOctree");
    VALGRIND_ENABLE_ERROR_REPORTING;
    unsigned char *fo = slurp(po, &lo), *fr = slurp(pr, &lr);
    printf("# .oct: ours %zu bytes, VolPack %zu bytes, %s\n", lo, lr,
           lo == lr && memcmp(fo, fr, lo) == 0 ? "identical" : "different");
    assert_int_equal(lo, lr);
    assert_oct_equal(fo, fr, lo);
    free(fo);
    free(fr);

    for (int k = 0; k < 2; k++) {
        /* k 0: ours -> VolPack, k 1: VolPack -> ours */
        const Lib *L = k ? &ours : &real;
        const char *path = k ? pr : po;
        unsigned char *want = k ? mem_o : mem_r;
        vpContext *c = scene_context(L, img, yaws[2]);
        assert_int_equal(load(c, L->LoadMinMaxOctree, path), VP_OK);
        render(L, c, img, 0);
        assert_nonblank(img);
        assert_same(k ? "VolPack's .oct in ours (raw) vs ours without"
                      : "our .oct in VolPack (raw) vs VolPack without",
                    img, want);
        /* vpClassifyVolume uses the octree too */
        CHECK(L, ClassifyVolume(c));
        render(L, c, img, 1);
        assert_same(k ? "VolPack's .oct in ours (classified) vs raw"
                      : "our .oct in VolPack (classified) vs raw",
                    img, want);
        L->DestroyContext(c);
    }
    compare_libs("octree scene, ours vs VolPack", mem_o, mem_r);
    ours.DestroyContext(co);
    real.DestroyContext(cr);
    remove_file(po);
    remove_file(pr);
    free(po);
    free(pr);
}

/* .vpc: a raw dump of the context struct (ABI-specific, facts 3.4) plus
 * the shade, weight and classifier tables.  The loading library allocates
 * the tables (the application frees them) and clears the voxel and image
 * pointers, so they are set again before rendering. */
static void test_vpc(void **state)
{
    (void)state;
    static unsigned char mem_o[NPIX], mem_r[NPIX], img[NPIX];
    char *po = out_file("filediff_ours.vpc");
    char *pr = out_file("filediff_vp.vpc");
    size_t lo, lr;
    NEED_REAL();
    make_scene();
    vpContext *co = scene_context(&ours, mem_o, yaws[1]);
    vpContext *cr = scene_context(&real, mem_r, yaws[1]);
    store(&ours, co, ours.StoreContext, po, "vpStoreContext");
    store(&real, cr, real.StoreContext, pr, "vpStoreContext");
    unsigned char *fo = slurp(po, &lo), *fr = slurp(pr, &lr);
    printf("# .vpc: ours %zu bytes, VolPack %zu bytes\n", lo, lr);
    assert_int_equal(lo, lr);
#if defined(__x86_64__) && defined(__LP64__)
    assert_vpc_equal(fo, fr, lo);
    /* VolPack's vpLoadContext keeps shadow_color_table as the file has it
     * (facts 5.2, bug 7): without shadows ours must store NULL there */
    for (int i = 0; i < 8; i++)
        assert_int_equal(fo[24 + 2104 + i], 0);
#endif
    free(fo);
    free(fr);
    CHECK(&ours, ClassifyVolume(co));
    CHECK(&real, ClassifyVolume(cr));
    render(&ours, co, mem_o, 1);
    render(&real, cr, mem_r, 1);

    for (int k = 0; k < 2; k++) {
        /* k 0: ours -> VolPack, k 1: VolPack -> ours */
        const Lib *L = k ? &ours : &real;
        const char *path = k ? pr : po;
        unsigned char *want = k ? mem_o : mem_r;
        vpContext *c = L->CreateContext();
        vpResult r = load(c, L->LoadContext, path);
        if (r != VP_OK)
            fail_msg("%s cannot load %s: %u", L->name, path, r);
        setup_voxels(L, c);
        CHECK(L, SetImage(c, img, IW, IH, IW, VP_LUMINANCE));
        CHECK(L, ClassifyVolume(c));
        render(L, c, img, 1);
        assert_nonblank(img);
        assert_same(k ? "VolPack's .vpc in ours vs ours"
                      : "our .vpc in VolPack vs VolPack", img, want);
        free_loaded_tables(L, c);
        L->DestroyContext(c);
    }
    ours.DestroyContext(co);
    real.DestroyContext(cr);
    remove_file(po);
    remove_file(pr);
    free(po);
    free(pr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_memory_baseline),
        cmocka_unit_test(test_rv),
        cmocka_unit_test(test_cv),
        cmocka_unit_test(test_oct),
        cmocka_unit_test(test_vpc),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    if (real_handle != NULL)
        dlclose(real_handle);
    return rc;
}
