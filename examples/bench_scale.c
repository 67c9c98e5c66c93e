/*
 * bench_scale.c: how the cost of classification and rendering grows with
 * the work, volpack-stereo side by side with the real VolPack 1.0 in the
 * same run.
 *
 * The real VolPack is loaded with dlopen from VOLPACK_LIB (default
 * /usr/lib/x86_64-linux-gnu/libvolpack.so.1) and called through function
 * pointers; our library is linked normally.  Both export the same names,
 * so the real one is opened with RTLD_DEEPBIND: its internal calls of its
 * own public functions (vpClassifyScalars calls vpScanlineNormals, ...)
 * must reach its own code, not ours.  Without the library the VolPack
 * columns are skipped with a message.
 *
 * Sections (times are wall-clock medians, CLOCK_MONOTONIC):
 *  0. reference settings, side by side: bench_render's scene (brainsmall,
 *     O = 1.0, 256 x 256, yaws 30 45 60 130 200 300, VP_MAX_RAY_OPACITY
 *     0.95 and 1.0) rendered by VolPack, by ours on 1 and 2 threads, and
 *     ours' stereo pair (LEFT_EYE + NEAREST, 1 degree) on 1 and 2 threads,
 *     interleaved within each of 4 x -reps + 1 repetitions; ratios to
 *     VolPack, pair / (2 x VolPack), the 1 -> 2 thread speed-ups and the
 *     images' PSNR (ours against VolPack; the pair's eyes against ours'
 *     renders of each eye alone);
 *  1. classification: vpClassifyVolume and vpClassifyScalars on brainsmall
 *     and on generated volumes; ours with 1 and 2 threads, VolPack,
 *     interleaved; and the 1 -> 2 thread speed-ups;
 *  2. render time against volume size: generated smooth fields and
 *     brainsmall resampled (trilinear) to 64^3 .. 512^3 (brainsmall keeps
 *     its 128:128:84 aspect), image N x N, MODEL Ry(30) Rx(-15);
 *  3. render time against image size: brainsmall, 128^2 .. 1024^2; the
 *     volume fills the image (vpWindow -0.5..0.5), so only the warp and
 *     the image work grow;
 *  4. render time against the number of non-transparent voxels:
 *     VP_MIN_VOXEL_OPACITY swept on brainsmall and on a generated 256^3;
 *  5. 512^3: classification and render in child processes, one per
 *     configuration, with the child's peak RSS (getrusage ru_maxrss):
 *     ours with a Z-axis view (one run-length copy), ours with an X-axis
 *     view (the X copy is transposed from the Z copy, which is then freed:
 *     two copies only while transposing, so the peak holds both), ours on
 *     2 threads, and VolPack.
 * Results go to bench_scale.csv and bench_scale.svg (render time against
 * voxel count, log-log) in the current directory unless -csv / -svg say
 * otherwise.  In the CSV's *_speedup rows the last column is the speed-up
 * (1-thread time / 2-thread time), in the *_psnr_db rows the ms column is
 * the PSNR in dB (inf: the same bytes), and the load_average rows give
 * the 1-minute load average (getloadavg) in it at the start and the end:
 * the machine may be shared, and 2-thread times mean little when another
 * job keeps the second core busy.
 *
 * Usage: bench_scale [-quick] [-reps n] [-only section] [-csv file]
 *                    [-svg file] [brainsmall.den]
 *   brainsmall defaults to $VP_TEST_DATA/brainsmall.den, else
 *   test-data/brainsmall.den of the current directory (a build tree after
 *   "make check" or "make bench"); without it the brainsmall rows are
 *   left out.  -quick: small sizes, few
 *   repetitions (a smoke run of a few seconds).  -only 0 .. 5: that
 *   section alone.
 */
#define _GNU_SOURCE             /* RTLD_DEEPBIND */

#include <dlfcn.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "volpack.h"

#define DEFAULT_VOLPACK "/usr/lib/x86_64-linux-gnu/libvolpack.so.1"

/* ---------------------------------------------------------------------
 * The two libraries behind one table of function pointers.
 * ------------------------------------------------------------------- */

#define VP_FUNCS(X) \
    X(CreateContext) X(DestroyContext) X(SetVolumeSize) X(SetVoxelSize) \
    X(SetVoxelField) X(SetRawVoxels) X(SetClassifierTable) X(Setd) \
    X(Seti) X(Enable) X(ClassifyVolume) X(ClassifyScalars) \
    X(SetLookupShader) X(SetMaterial) X(SetLight) X(SetDepthCueing) \
    X(CurrentMatrix) X(IdentityMatrix) X(Rotate) X(Window) X(SetImage) \
    X(ShadeTable) X(RenderClassifiedVolume) X(GetErrorString) \
    X(DestroyClassifiedVolume) X(VolumeNormals)

typedef struct {
    const char *name;
    int ours;
#define X(f) __typeof__(vp##f) *f;
    VP_FUNCS(X)
#undef X
} Lib;

static Lib ours_lib = {
    "ours", 1,
#define X(f) vp##f,
    VP_FUNCS(X)
#undef X
};
static Lib vp_lib;
static int have_vp;

static void load_volpack(void)
{
    const char *path = getenv("VOLPACK_LIB");
    void *h;

    if (path == NULL || path[0] == '\0')
        path = DEFAULT_VOLPACK;
    h = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_DEEPBIND);
    if (h == NULL) {
        printf("# VolPack not loaded (%s): VolPack columns skipped\n",
               dlerror());
        return;
    }
    vp_lib.name = "volpack";
    vp_lib.ours = 0;
#define X(f) \
    if ((*(void **)&vp_lib.f = dlsym(h, "vp" #f)) == NULL) { \
        printf("# %s lacks vp" #f ": VolPack columns skipped\n", path); \
        return; \
    }
    VP_FUNCS(X)
#undef X
    have_vp = 1;
    printf("# VolPack: %s (RTLD_LOCAL|RTLD_DEEPBIND)\n", path);
}

/* ---------------------------------------------------------------------
 * Helpers.
 * ------------------------------------------------------------------- */

static int quick;
static int only = -1;           /* -only N: just section N */
static int base_reps = 15;
static FILE *csv;

static double now_ms(void)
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

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

static void die(const char *what, const Lib *L, vpResult r)
{
    fprintf(stderr, "bench_scale: %s (%s) failed: %s (%u)\n", what, L->name,
            L->GetErrorString(r), r);
    exit(1);
}
#define CHECK(L, call) \
    do { vpResult r_ = (L)->call; if (r_ != VP_OK) die(#call, (L), r_); } \
    while (0)

/* Sleeps about us microseconds (nanosleep; interrupted sleeps resume). */
static void pause_us(long us)
{
    struct timespec ts = { 0, us * 1000L }, rem;
    while (nanosleep(&ts, &rem) != 0)
        ts = rem;
}

static void *xmalloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    if (p == NULL) {
        fprintf(stderr, "bench_scale: out of memory (%zu bytes)\n", n);
        exit(1);
    }
    return p;
}

/* Repetitions for a task of about voxels voxels: fewer for big ones. */
static int reps_for(double voxels)
{
    int r = base_reps;
    if (voxels > 3e7)
        r = 3;
    else if (voxels > 4e6)
        r = base_reps / 3;
    return r < 3 ? 3 : r;
}

static long maxrss_kib(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

/* The load averages, printed and in the CSV: on a shared 2-core machine
 * they say how far the 2-thread times can be trusted. */
static void note_load(const char *when)
{
    double la[3];
    if (getloadavg(la, 3) != 3)
        return;
    printf("# load average (%s): %.2f %.2f %.2f\n", when, la[0], la[1],
           la[2]);
    if (csv != NULL)
        fprintf(csv, "load_average,%s,0,-,0,1,%.2f,\n", when, la[0]);
}

/* ---------------------------------------------------------------------
 * Volumes: 8-bit scalars, then the raw voxels of VolPack's examples.
 * ------------------------------------------------------------------- */

typedef struct {
    short normal;
    unsigned char density;
    unsigned char gradient;
} Voxel;

typedef struct {
    char name[48];
    int n[3];
    size_t count;
    Voxel *voxels;
    int brain;          /* reference 2-parameter classifier, else density */
} Volume;

static unsigned char *brain;    /* brainsmall scalars, or NULL */
#define BX 128
#define BY 128
#define BZ 84

static unsigned char *load_den(const char *path)
{
    FILE *f = fopen(path, "rb");
    unsigned char *s;
    size_t n = (size_t)BX * BY * BZ;

    if (f == NULL)
        return NULL;
    s = xmalloc(n);
    if (fseek(f, 62, SEEK_SET) != 0 || fread(s, 1, n, f) != n) {
        free(s);
        s = NULL;
    }
    fclose(f);
    return s;
}

/*
 * The generated field: a wavy ball with a soft surface and a modulated
 * interior, resolution independent (the same object at every size).  It is
 * a sum and a product of per-axis tables, so a 512^3 field costs a few
 * table lookups per voxel.
 */
typedef struct {
    int n;
    float *a, *b, *c, *p, *q, *r;
    unsigned char shell[4097];
} Field;

static void field_init(Field *f, int n)
{
    f->n = n;
    f->a = xmalloc(6 * sizeof(float) * (size_t)n);
    f->b = f->a + n;
    f->c = f->b + n;
    f->p = f->c + n;
    f->q = f->p + n;
    f->r = f->q + n;
    for (int i = 0; i < n; i++) {
        double u = (2.0 * i + 1.0) / n - 1.0;
        f->a[i] = (float)(u * u + 0.05 * sin(9.0 * u));
        f->b[i] = (float)(u * u + 0.05 * sin(7.0 * u + 1.0));
        f->c[i] = (float)(u * u + 0.05 * sin(8.0 * u + 2.0));
        f->p[i] = (float)(0.8 + 0.2 * cos(10.0 * u));
        f->q[i] = (float)(0.8 + 0.2 * cos(11.0 * u + 0.5));
        f->r[i] = (float)(0.8 + 0.2 * cos(12.0 * u + 1.0));
    }
    /* squared radius 0..3.2 in 4096 steps: 255 inside 0.45, 0 beyond 0.8 */
    for (int i = 0; i <= 4096; i++) {
        double r2 = 3.2 * i / 4096.0, t = (0.8 - r2) / 0.35;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        f->shell[i] = (unsigned char)lrint(255.0 * t * t * (3 - 2 * t));
    }
}

static void field_slice(const Field *f, int z, unsigned char *out)
{
    int n = f->n;
    for (int y = 0; y < n; y++)
        for (int x = 0; x < n; x++) {
            float r2 = f->a[x] + f->b[y] + f->c[z];
            int k = (int)(r2 * (4096.0f / 3.2f));
            float m = f->p[x] * f->q[y] * f->r[z];
            k = k < 0 ? 0 : k > 4096 ? 4096 : k;
            *out++ = (unsigned char)(f->shell[k] * m);
        }
}

static void field_free(Field *f)
{
    free(f->a);
}

/* Our vpScanlineNormals fills the raw voxels slice by slice from a
 * three-slice window, so no full scalar array is held (that keeps the
 * peak-memory figures of section 5 about classification). */
static void make_voxels(Volume *v, const Field *f, const unsigned char *full)
{
    int nx = v->n[0], ny = v->n[1], nz = v->n[2];
    size_t slice = (size_t)nx * ny;
    unsigned char *win[3] = { NULL, NULL, NULL };
    vpContext *vpc = vpCreateContext();
    const Lib *L = &ours_lib;

    v->count = slice * (size_t)nz;
    v->voxels = xmalloc(v->count * sizeof(Voxel));
    CHECK(L, SetVolumeSize(vpc, nx, ny, nz));
    CHECK(L, SetVoxelSize(vpc, (int)sizeof(Voxel), 3, 1, 1));
    CHECK(L, SetVoxelField(vpc, 0, 2, (int)offsetof(Voxel, normal),
                           VP_NORM_MAX));
    CHECK(L, SetVoxelField(vpc, 1, 1, (int)offsetof(Voxel, density), 255));
    CHECK(L, SetVoxelField(vpc, 2, 1, (int)offsetof(Voxel, gradient),
                           VP_GRAD_MAX));
    if (f != NULL)
        for (int i = 0; i < 3; i++)
            win[i] = xmalloc(slice);
    for (int z = 0; z < nz; z++) {
        const unsigned char *s0, *sm, *sp;
        if (f != NULL) {
            if (z == 0) {
                field_slice(f, 0, win[1]);
                if (nz > 1)
                    field_slice(f, 1, win[2]);
            } else {
                unsigned char *t = win[0];
                win[0] = win[1];
                win[1] = win[2];
                win[2] = t;
                if (z + 1 < nz)
                    field_slice(f, z + 1, win[2]);
            }
            s0 = win[1];
            sm = win[0];
            sp = win[2];
        } else {
            s0 = full + (size_t)z * slice;
            /* (only used for inner scanlines) */
            sm = z > 0 ? s0 - slice : s0;
            sp = z + 1 < nz ? s0 + slice : s0;
        }
        for (int y = 0; y < ny; y++) {
            size_t o = (size_t)y * nx;
            int inner = y > 0 && y < ny - 1 && z > 0 && z < nz - 1;
            vpResult r = vpScanlineNormals(vpc, nx, (unsigned char *)s0 + o,
                inner ? (unsigned char *)s0 + o - nx : NULL,
                inner ? (unsigned char *)s0 + o + nx : NULL,
                inner ? (unsigned char *)sm + o : NULL,
                inner ? (unsigned char *)sp + o : NULL,
                v->voxels + (size_t)z * slice + o, 1, 2, 0);
            if (r != VP_OK)
                die("vpScanlineNormals", L, r);
        }
    }
    for (int i = 0; i < 3; i++)
        free(win[i]);
    vpDestroyContext(vpc);
}

static void volume_generated(Volume *v, int n)
{
    Field f;

    memset(v, 0, sizeof *v);
    snprintf(v->name, sizeof v->name, "generated %d^3", n);
    v->n[0] = v->n[1] = v->n[2] = n;
    field_init(&f, n);
    make_voxels(v, &f, NULL);
    field_free(&f);
}

/* brainsmall resampled trilinearly to n x n x round(n*84/128) */
static void volume_brain(Volume *v, int n)
{
    int nz = n == BX ? BZ : (int)lrint(n * (double)BZ / BX);
    unsigned char *s;

    memset(v, 0, sizeof *v);
    v->brain = 1;
    v->n[0] = v->n[1] = n;
    v->n[2] = nz;
    snprintf(v->name, sizeof v->name, "brainsmall %dx%dx%d", n, n, nz);
    if (n == BX) {
        make_voxels(v, NULL, brain);
        return;
    }
    s = xmalloc((size_t)n * n * nz);
    for (int z = 0; z < nz; z++) {
        double fz = (z + 0.5) * BZ / nz - 0.5;
        int z0 = fz < 0 ? 0 : (int)fz, z1 = z0 + 1 < BZ ? z0 + 1 : BZ - 1;
        double wz = fz < 0 ? 0 : fz - z0;
        for (int y = 0; y < n; y++) {
            double fy = (y + 0.5) * BY / n - 0.5;
            int y0 = fy < 0 ? 0 : (int)fy, y1 = y0 + 1 < BY ? y0 + 1 : BY - 1;
            double wy = fy < 0 ? 0 : fy - y0;
            unsigned char *o = s + ((size_t)z * n + y) * n;
            for (int x = 0; x < n; x++) {
                double fx = (x + 0.5) * BX / n - 0.5;
                int x0 = fx < 0 ? 0 : (int)fx;
                int x1 = x0 + 1 < BX ? x0 + 1 : BX - 1;
                double wx = fx < 0 ? 0 : fx - x0;
#define B(i, j, k) brain[((size_t)(k) * BY + (j)) * BX + (i)]
                double c00 = B(x0, y0, z0) + wx * (B(x1, y0, z0) - B(x0, y0, z0));
                double c10 = B(x0, y1, z0) + wx * (B(x1, y1, z0) - B(x0, y1, z0));
                double c01 = B(x0, y0, z1) + wx * (B(x1, y0, z1) - B(x0, y0, z1));
                double c11 = B(x0, y1, z1) + wx * (B(x1, y1, z1) - B(x0, y1, z1));
#undef B
                double c0 = c00 + wy * (c10 - c00), c1 = c01 + wy * (c11 - c01);
                o[x] = (unsigned char)lrint(c0 + wz * (c1 - c0));
            }
        }
    }
    make_voxels(v, NULL, s);
    free(s);
}

static void volume_free(Volume *v)
{
    free(v->voxels);
    v->voxels = NULL;
}

/* ---------------------------------------------------------------------
 * A render context of either library for a volume.
 * ------------------------------------------------------------------- */

typedef struct {
    const Lib *L;
    vpContext *vpc;
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[VP_NORM_MAX + 1];
    unsigned char *image;
    int img;
} Scene;

/* The classifier: brainsmall's reference ramps (density {0,24,255} ->
 * {0,1,1} times gradient {0,5,20,221} -> {0,0,1,1}); for the generated
 * field a translucent density ramp {0,100,255} -> {0,0,0.03} (the gradient
 * table is all ones), so rays cross the small volumes whole and early ray
 * termination only starts to matter from 256^3 on. */
static void classifier_tables(const Volume *v, float *dramp, float *gramp)
{
    int bx[] = { 0, 24, 255 }, gx[] = { 0, 5, 20, 221 };
    float by[] = { 0.0f, 1.0f, 1.0f }, gy[] = { 0.0f, 0.0f, 1.0f, 1.0f };
    int dx[] = { 0, 100, 255 };
    float dy[] = { 0.0f, 0.0f, 0.03f };

    if (v->brain) {
        vpRamp(dramp, (int)sizeof(float), 3, bx, by);
        vpRamp(gramp, (int)sizeof(float), 4, gx, gy);
    } else {
        vpRamp(dramp, (int)sizeof(float), 3, dx, dy);
        for (int i = 0; i <= VP_GRAD_MAX; i++)
            gramp[i] = 1.0f;
    }
}

static double default_min_opacity(const Volume *v)
{
    return v->brain ? 0.05 : 0.002;
}

/* The reference scene's material, light, depth cue, threshold and
 * matrices (examples/scene.c's settings), through L's function table. */
static void ref_lights_view(const Lib *L, vpContext *vpc)
{
    CHECK(L, SetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES,
                         0.18, 0.18, 0.18));
    CHECK(L, SetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES,
                         0.35, 0.35, 0.35));
    CHECK(L, SetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES,
                         0.39, 0.39, 0.39));
    CHECK(L, SetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES,
                         10.0, 0.0, 0.0));
    CHECK(L, SetLight(vpc, VP_LIGHT0, VP_DIRECTION, 0.3, 0.3, 1.0));
    CHECK(L, SetLight(vpc, VP_LIGHT0, VP_COLOR, 1.0, 1.0, 1.0));
    CHECK(L, Enable(vpc, VP_LIGHT0, 1));
    CHECK(L, SetDepthCueing(vpc, 1.4, 1.5));
    CHECK(L, Enable(vpc, VP_DEPTH_CUE, 1));
    CHECK(L, Setd(vpc, VP_MAX_RAY_OPACITY, 0.95));
    CHECK(L, Seti(vpc, VP_CONCAT_MODE, VP_CONCAT_LEFT));
    CHECK(L, CurrentMatrix(vpc, VP_PROJECT));
    CHECK(L, IdentityMatrix(vpc));
    CHECK(L, Window(vpc, VP_PARALLEL, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5));
    CHECK(L, CurrentMatrix(vpc, VP_MODEL));
}

/* Everything but classification; threads only for ours. */
static void scene_init(Scene *s, const Lib *L, const Volume *v, int img,
                       int threads, double min_opacity)
{
    vpContext *vpc;
    size_t bytes = v->count * sizeof(Voxel);

    memset(s, 0, sizeof *s);
    s->L = L;
    s->img = img;
    s->image = xmalloc((size_t)img * img);
    vpc = s->vpc = L->CreateContext();
    if (vpc == NULL) {
        fprintf(stderr, "bench_scale: vpCreateContext (%s) failed\n", L->name);
        exit(1);
    }
    if (bytes > 0x7fffffff) {
        fprintf(stderr, "bench_scale: %s too big for vpSetRawVoxels\n",
                v->name);
        exit(1);
    }
    CHECK(L, SetVolumeSize(vpc, v->n[0], v->n[1], v->n[2]));
    CHECK(L, SetVoxelSize(vpc, (int)sizeof(Voxel), 3, 1, 2));
    CHECK(L, SetVoxelField(vpc, 0, 2, (int)offsetof(Voxel, normal),
                           VP_NORM_MAX));
    CHECK(L, SetVoxelField(vpc, 1, 1, (int)offsetof(Voxel, density), 255));
    CHECK(L, SetVoxelField(vpc, 2, 1, (int)offsetof(Voxel, gradient),
                           VP_GRAD_MAX));
    CHECK(L, SetRawVoxels(vpc, v->voxels, (int)bytes, (int)sizeof(Voxel),
                          (int)sizeof(Voxel) * v->n[0],
                          (int)sizeof(Voxel) * v->n[0] * v->n[1]));
    classifier_tables(v, s->dramp, s->gramp);
    CHECK(L, SetClassifierTable(vpc, 0, 1, s->dramp, (int)sizeof(s->dramp)));
    CHECK(L, SetClassifierTable(vpc, 1, 2, s->gramp, (int)sizeof(s->gramp)));
    CHECK(L, Setd(vpc, VP_MIN_VOXEL_OPACITY, min_opacity));
    if (L->ours)
        CHECK(L, Seti(vpc, VP_NUM_THREADS, threads));
    CHECK(L, SetLookupShader(vpc, 1, 1, 0, s->shade, (int)sizeof(s->shade),
                             0, NULL, 0));
    ref_lights_view(L, vpc);
    CHECK(L, SetImage(vpc, s->image, img, img, img, VP_LUMINANCE));
}

/* MODEL = Rx(-15) Ry(yaw) (concat-left): yaw 30 views along Z, yaw 80
 * along X. */
static void scene_view(Scene *s, double yaw)
{
    const Lib *L = s->L;
    CHECK(L, IdentityMatrix(s->vpc));
    CHECK(L, Rotate(s->vpc, VP_Y_AXIS, yaw));
    CHECK(L, Rotate(s->vpc, VP_X_AXIS, -15.0));
    CHECK(L, ShadeTable(s->vpc));
}

static void scene_free(Scene *s)
{
    if (s->vpc != NULL)
        s->L->DestroyContext(s->vpc);
    free(s->image);
    memset(s, 0, sizeof *s);
}

static double time_classify(Scene *s, int reps)
{
    double t[64];
    if (reps > 64)
        reps = 64;
    for (int r = 0; r < reps; r++) {
        double t0 = now_ms();
        CHECK(s->L, ClassifyVolume(s->vpc));
        t[r] = now_ms() - t0;
    }
    return median(t, reps);
}

/* One untimed warm-up render (it may build a run-length copy). */
static double time_render(Scene *s, int reps)
{
    double t[64];
    if (reps > 64)
        reps = 64;
    CHECK(s->L, RenderClassifiedVolume(s->vpc));
    for (int r = 0; r < reps; r++) {
        double t0 = now_ms();
        CHECK(s->L, RenderClassifiedVolume(s->vpc));
        t[r] = now_ms() - t0;
    }
    return median(t, reps);
}

/* Voxels the classifier keeps (the same float product and comparison as
 * both libraries make). */
static size_t count_kept(const Volume *v, double min_opacity)
{
    float dr[256], gr[VP_GRAD_MAX + 1], th = (float)min_opacity;
    size_t kept = 0;

    classifier_tables(v, dr, gr);
    for (size_t i = 0; i < v->count; i++) {
        float o = 1.0f * dr[v->voxels[i].density];
        o *= gr[v->voxels[i].gradient];
        kept += o > th;
    }
    return kept;
}

static void csv_row(const char *section, const char *volume, double x,
                    const char *impl, int threads, int reps, double ms,
                    double ratio)
{
    if (csv == NULL)
        return;
    fprintf(csv, "%s,%s,%.0f,%s,%d,%d,%.3f,", section, volume, x, impl,
            threads, reps, ms);
    if (ratio > 0)
        fprintf(csv, "%.3f\n", ratio);
    else
        fprintf(csv, "\n");
}

/* The configurations compared: ours on 1 and 2 threads, VolPack. */
typedef struct {
    const Lib *L;
    int threads;
    const char *label;
} Config;

static Config configs[3];
static int nconfigs;

static void configs_init(void)
{
    configs[0] = (Config){ &ours_lib, 1, "ours-1t" };
    configs[1] = (Config){ &ours_lib, 2, "ours-2t" };
    nconfigs = 2;
    if (have_vp)
        configs[nconfigs++] = (Config){ &vp_lib, 1, "volpack" };
}

/* Prints one row: the configurations' times and ours/VolPack ratios. */
static void print_row(const char *label, const double *ms)
{
    printf("%-34s", label);
    for (int c = 0; c < nconfigs; c++)
        printf(" %10.2f", ms[c]);
    if (have_vp)
        for (int c = 0; c < nconfigs - 1; c++)
            printf(" %8.3f", ms[c] / ms[nconfigs - 1]);
    printf("\n");
}

static void print_header(const char *title)
{
    printf("\n# %s\n%-34s", title, "case");
    for (int c = 0; c < nconfigs; c++)
        printf(" %10s", configs[c].label);
    if (have_vp)
        for (int c = 0; c < nconfigs - 1; c++)
            printf(" %8s", c == 0 ? "1t/vp" : "2t/vp");
    printf("   (ms, medians)\n");
}

static void csv_rows(const char *section, const char *volume, double x,
                     const double *ms, int reps)
{
    for (int c = 0; c < nconfigs; c++)
        csv_row(section, volume, x, configs[c].L->name, configs[c].threads,
                reps, ms[c], have_vp && c < nconfigs - 1 ?
                             ms[c] / ms[nconfigs - 1] : 0.0);
}

/* ---- 0. reference settings, side by side ---- */

/*
 * bench_render's scene (scene.c's steps, mirrored through the function
 * table so that both libraries run the same calls): brainsmall, voxels
 * from vpVolumeNormals, O = 1.0, 256 x 256, the six reference yaws at
 * VP_MAX_RAY_OPACITY 0.95 and 1.0.  Five contexts, one per
 * configuration, all set up alike: VolPack, ours on 1 and on 2 threads
 * (vpRenderClassifiedVolume), and ours' stereo pair (vpRenderStereo,
 * VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST, 1 degree) on 1 and 2 threads.
 * Each repetition renders every configuration once, starting one further
 * along each time, so that the machine's noise falls on all of them alike.
 */
#define REF_IMG 256
#define REF_ANGLE 1.0
static const int ref_yaws[] = { 30, 45, 60, 130, 200, 300 };
#define REF_NYAW ((int)(sizeof ref_yaws / sizeof ref_yaws[0]))
static const double ref_erts[] = { 0.95, 1.0 };
#define REF_NERT 2

enum { R_VP, R_1T, R_2T, R_P1, R_P2, R_N };
static const char *const ref_label[R_N] = { "vp", "1t", "2t", "pair1t",
                                            "pair2t" };

typedef struct {
    const Lib *L;
    vpContext *vpc;
    int threads, stereo;
    Voxel *voxels;
    float dramp[256], gramp[VP_GRAD_MAX + 1];
    float shade[VP_NORM_MAX + 1];
    unsigned char image[REF_IMG * REF_IMG], right[REF_IMG * REF_IMG];
} RefCtx;

/* ref_layout(2), ref_normals, ref_classifier(1.0), vpClassifyVolume,
 * ref_shading, ref_view and vpSetImage, in bench_render's order. */
static void ref_ctx_init(RefCtx *r, const Lib *L, int threads, int stereo)
{
    const int vsize = (int)sizeof(Voxel), nvox = BX * BY * BZ;
    int density_x[3] = { 0, 24, 255 }, gradient_x[4] = { 0, 5, 20, 221 };
    float density_y[3] = { 0.0f, 1.0f, 1.0f };
    float gradient_y[4] = { 0.0f, 0.0f, 1.0f, 1.0f };
    vpContext *vpc;

    r->L = L;
    r->threads = threads;
    r->stereo = stereo;
    r->voxels = xmalloc((size_t)nvox * sizeof(Voxel));
    memset(r->voxels, 0, (size_t)nvox * sizeof(Voxel));
    if ((vpc = r->vpc = L->CreateContext()) == NULL) {
        fprintf(stderr, "bench_scale: vpCreateContext (%s) failed\n", L->name);
        exit(1);
    }
    CHECK(L, SetVolumeSize(vpc, BX, BY, BZ));
    CHECK(L, SetVoxelSize(vpc, vsize, 3, 2, 2));
    CHECK(L, SetVoxelField(vpc, 0, (int)sizeof(short),
                           (int)offsetof(Voxel, normal), VP_NORM_MAX));
    CHECK(L, SetVoxelField(vpc, 1, 1, (int)offsetof(Voxel, density),
                           VP_SCALAR_MAX));
    CHECK(L, SetVoxelField(vpc, 2, 1, (int)offsetof(Voxel, gradient),
                           VP_GRAD_MAX));
    CHECK(L, SetRawVoxels(vpc, r->voxels, nvox * vsize, vsize, BX * vsize,
                          BX * BY * vsize));
    CHECK(L, VolumeNormals(vpc, brain, nvox, 1, 2, 0));
    vpRamp(r->dramp, (int)sizeof(float), 3, density_x, density_y);
    vpRamp(r->gramp, (int)sizeof(float), 4, gradient_x, gradient_y);
    CHECK(L, SetClassifierTable(vpc, 0, 1, r->dramp, (int)sizeof(r->dramp)));
    CHECK(L, SetClassifierTable(vpc, 1, 2, r->gramp, (int)sizeof(r->gramp)));
    CHECK(L, Setd(vpc, VP_MIN_VOXEL_OPACITY, 0.05));
    if (L->ours)
        CHECK(L, Seti(vpc, VP_NUM_THREADS, threads));
    CHECK(L, ClassifyVolume(vpc));
    CHECK(L, SetLookupShader(vpc, 1, 1, 0, r->shade, (int)sizeof(r->shade),
                             0, NULL, 0));
    ref_lights_view(L, vpc);
    CHECK(L, SetImage(vpc, r->image, REF_IMG, REF_IMG, REF_IMG,
                      VP_LUMINANCE));
    if (stereo) {
        CHECK(L, Setd(vpc, VP_STEREO_ANGLE, REF_ANGLE));
        CHECK(L, Seti(vpc, VP_STEREO_MODE, VP_STEREO_LEFT_EYE));
        CHECK(L, Seti(vpc, VP_STEREO_REPROJECTION, VP_REPROJECT_NEAREST));
    }
}

static void ref_ctx_free(RefCtx *r)
{
    if (r->vpc != NULL)
        r->L->DestroyContext(r->vpc);
    free(r->voxels);
    r->vpc = NULL;
    r->voxels = NULL;
}

/* ref_model, then vpShadeTable (once per yaw, as bench_render does) */
static void ref_ctx_model(RefCtx *r, double yaw)
{
    const Lib *L = r->L;
    CHECK(L, CurrentMatrix(r->vpc, VP_MODEL));
    CHECK(L, IdentityMatrix(r->vpc));
    CHECK(L, Rotate(r->vpc, VP_Y_AXIS, yaw));
    CHECK(L, Rotate(r->vpc, VP_X_AXIS, -15.0));
    CHECK(L, ShadeTable(r->vpc));
}

static void ref_ctx_render(RefCtx *r)
{
    if (r->stereo) {
        vpResult e = vpRenderStereo(r->vpc, r->image, r->right);
        if (e != VP_OK)
            die("vpRenderStereo", r->L, e);
    } else {
        CHECK(r->L, RenderClassifiedVolume(r->vpc));
    }
}

/* One eye alone, VIEW = Ry(degrees) (vpRenderStereo's eyes: +A/2 left,
 * -A/2 right), into out; VIEW and the image are put back. */
static void ref_ctx_eye(RefCtx *r, double degrees, unsigned char *out)
{
    const Lib *L = r->L;
    CHECK(L, CurrentMatrix(r->vpc, VP_VIEW));
    CHECK(L, IdentityMatrix(r->vpc));
    CHECK(L, Rotate(r->vpc, VP_Y_AXIS, degrees));
    CHECK(L, SetImage(r->vpc, out, REF_IMG, REF_IMG, REF_IMG, VP_LUMINANCE));
    CHECK(L, RenderClassifiedVolume(r->vpc));
    CHECK(L, IdentityMatrix(r->vpc));
    CHECK(L, CurrentMatrix(r->vpc, VP_MODEL));
    CHECK(L, SetImage(r->vpc, r->image, REF_IMG, REF_IMG, REF_IMG,
                      VP_LUMINANCE));
}

/* PSNR of a against b (peak 255), INFINITY when they are the same */
static double psnr(const unsigned char *a, const unsigned char *b, size_t n)
{
    double se = 0.0;
    for (size_t i = 0; i < n; i++) {
        double d = (double)a[i] - (double)b[i];
        se += d * d;
    }
    return se == 0.0 ? INFINITY : 10.0 * log10(255.0 * 255.0 * n / se);
}

static void print_db(double db)
{
    if (isinf(db))
        printf(" %6s", "same");
    else
        printf(" %6.1f", db);
}

/* The ratios of one row from the configurations' times m[R_N]: ours /
 * VolPack on 1 and 2 threads, pair / two VolPack renders on 1 and 2
 * threads, then the 1 -> 2 thread speed-ups of mono and of the pair. */
enum { Q_1T, Q_2T, Q_P1, Q_P2, Q_SM, Q_SP, Q_N };
static void ref_ratios(const double *m, double *q)
{
    q[Q_1T] = have_vp ? m[R_1T] / m[R_VP] : NAN;
    q[Q_2T] = have_vp ? m[R_2T] / m[R_VP] : NAN;
    q[Q_P1] = have_vp ? m[R_P1] / (2.0 * m[R_VP]) : NAN;
    q[Q_P2] = have_vp ? m[R_P2] / (2.0 * m[R_VP]) : NAN;
    q[Q_SM] = m[R_1T] / m[R_2T];
    q[Q_SP] = m[R_P1] / m[R_P2];
}

static void ref_print_row(const char *ert, const char *yaw, const double *m,
                          const double *q)
{
    printf("%-5s %-6s", ert, yaw);
    for (int k = 0; k < R_N; k++)
        if (k == R_VP && !have_vp)
            printf(" %7s", "-");
        else
            printf(" %7.3f", m[k]);
    for (int k = 0; k < Q_N; k++)
        if (isnan(q[k]))
            printf(" %6s", "-");
        else
            printf(" %6.3f", q[k]);
}

static void ref_csv(const char *vol, double x, const double *m,
                    const double *q, int reps)
{
    if (csv == NULL)
        return;
    if (have_vp)
        csv_row("ref_mono", vol, x, "volpack", 1, reps, m[R_VP], 0);
    csv_row("ref_mono", vol, x, "ours", 1, reps, m[R_1T], q[Q_1T]);
    csv_row("ref_mono", vol, x, "ours", 2, reps, m[R_2T], q[Q_2T]);
    csv_row("ref_stereo_pair", vol, x, "ours", 1, reps, m[R_P1], q[Q_P1]);
    csv_row("ref_stereo_pair", vol, x, "ours", 2, reps, m[R_P2], q[Q_P2]);
    csv_row("ref_mono_speedup", vol, x, "ours", 2, reps, m[R_2T], q[Q_SM]);
    csv_row("ref_stereo_speedup", vol, x, "ours", 2, reps, m[R_P2],
            q[Q_SP]);
}

static void section_reference(void)
{
    const int reps = quick ? 3 : 4 * base_reps + 1;
    static RefCtx ctx[R_N];
    static unsigned char eye[2][REF_IMG * REF_IMG];
    const size_t npix = (size_t)REF_IMG * REF_IMG;
    double *t[R_N], *all[R_N];
    double worst[Q_N];
    int mismatches = 0;

    printf("\n# 0. reference settings, side by side: brainsmall %dx%dx%d, "
           "O = 1.0, %dx%d, MODEL Ry(yaw) Rx(-15);\n#    %d repetitions "
           "per (ERT, yaw), every configuration once in each (rotated "
           "order), after a warm-up;\n#    ms: medians; pair: "
           "vpRenderStereo LEFT_EYE + NEAREST, %.0f degree; ratios: "
           "1t/vp, 2t/vp, pair/(2 vp), speed-ups 1t/2t\n", BX, BY, BZ,
           REF_IMG, REF_IMG, reps, REF_ANGLE);
    if (brain == NULL) {
        printf("# brainsmall not found: skipped\n");
        return;
    }
    for (int k = 0; k < R_N; k++) {
        t[k] = xmalloc(sizeof(double) * (size_t)reps);
        all[k] = xmalloc(sizeof(double) * (size_t)reps * REF_NYAW);
    }
    if (have_vp)
        ref_ctx_init(&ctx[R_VP], &vp_lib, 1, 0);
    ref_ctx_init(&ctx[R_1T], &ours_lib, 1, 0);
    ref_ctx_init(&ctx[R_2T], &ours_lib, 2, 0);
    ref_ctx_init(&ctx[R_P1], &ours_lib, 1, 1);
    ref_ctx_init(&ctx[R_P2], &ours_lib, 2, 1);
    if (have_vp && memcmp(ctx[R_VP].voxels, ctx[R_1T].voxels,
                          (size_t)BX * BY * BZ * sizeof(Voxel)) != 0)
        printf("# note: the libraries' vpVolumeNormals voxels differ\n");
    /* image checks: "vp_dB" is ours' mono image against VolPack's (the
     * same picture?); "L_dB" and "R_dB" the pair's eyes against ours'
     * own render of each eye alone (LEFT_EYE: the left is exact, the
     * right re-projected); 2 threads must give the 1-thread bytes */
    printf("%-5s %-6s", "ERT", "yaw");
    for (int k = 0; k < R_N; k++)
        printf(" %7s", ref_label[k]);
    printf(" %6s %6s %6s %6s %6s %6s %6s %6s %6s %4s\n", "1t/vp", "2t/vp",
           "p1/2vp", "p2/2vp", "sp_m", "sp_p", "vp_dB", "L_dB", "R_dB",
           "axes");
    for (int e = 0; e < REF_NERT; e++) {
        char ert[16], vol[96];
        double m[R_N], q[Q_N];
        snprintf(ert, sizeof ert, "%.2f", ref_erts[e]);
        for (int k = 0; k < Q_N; k++)
            worst[k] = k < Q_SM ? 0.0 : INFINITY;
        for (int k = 0; k < R_N; k++)
            if (ctx[k].vpc != NULL)
                CHECK(ctx[k].L, Setd(ctx[k].vpc, VP_MAX_RAY_OPACITY,
                                     ref_erts[e]));
        for (int y = 0; y < REF_NYAW; y++) {
            double db_vp = NAN, db_l, db_r;
            int policy = 0;
            char yaw[16];
            for (int k = 0; k < R_N; k++)
                if (ctx[k].vpc != NULL) {
                    ref_ctx_model(&ctx[k], ref_yaws[y]);
                    ref_ctx_render(&ctx[k]);            /* warm-up */
                }
            if (have_vp)
                db_vp = psnr(ctx[R_1T].image, ctx[R_VP].image, npix);
            if (memcmp(ctx[R_1T].image, ctx[R_2T].image, npix) != 0 ||
                memcmp(ctx[R_P1].image, ctx[R_P2].image, npix) != 0 ||
                memcmp(ctx[R_P1].right, ctx[R_P2].right, npix) != 0)
                mismatches++;
            ref_ctx_eye(&ctx[R_1T], 0.5 * REF_ANGLE, eye[0]);
            ref_ctx_eye(&ctx[R_1T], -0.5 * REF_ANGLE, eye[1]);
            db_l = psnr(ctx[R_P1].image, eye[0], npix);
            db_r = psnr(ctx[R_P1].right, eye[1], npix);
            vpGeti(ctx[R_P1].vpc, VP_STEREO_AXIS_POLICY, &policy);
            for (int r = 0; r < reps; r++)
                for (int j = 0; j < R_N; j++) {
                    int k = (r + j) % R_N;
                    double t0;
                    if (ctx[k].vpc == NULL) {
                        t[k][r] = NAN;
                        continue;
                    }
                    t0 = now_ms();
                    ref_ctx_render(&ctx[k]);
                    t[k][r] = now_ms() - t0;
                    all[k][y * reps + r] = t[k][r];
                    /* untimed: a context's kept threads poll for up to
                     * 150 us after a task (src/threads.c); the next
                     * configuration must not share the cores with them,
                     * as no program rendering one context would */
                    pause_us(300);
                }
            for (int k = 0; k < R_N; k++)
                m[k] = ctx[k].vpc != NULL ? median(t[k], reps) : NAN;
            ref_ratios(m, q);
            for (int k = 0; k < Q_N; k++)
                if (k < Q_SM ? q[k] > worst[k] : q[k] < worst[k])
                    worst[k] = q[k];
            snprintf(yaw, sizeof yaw, "%d", ref_yaws[y]);
            ref_print_row(ert, yaw, m, q);
            print_db(db_vp);
            print_db(db_l);
            print_db(db_r);
            printf(" %4s\n", policy == VP_STEREO_SHARED_AXIS ? "one" :
                   policy == VP_STEREO_FELL_BACK ? "two" : "?");
            snprintf(vol, sizeof vol, "brainsmall %dx%d ERT %.2f yaw %d",
                     REF_IMG, REF_IMG, ref_erts[e], ref_yaws[y]);
            ref_csv(vol, ref_yaws[y], m, q, reps);
            if (csv != NULL) {
                if (have_vp)
                    csv_row("ref_image_psnr_db_vs_volpack", vol, ref_yaws[y],
                            "ours", 1, 1, db_vp, 0);
                csv_row("ref_pair_left_psnr_db", vol, ref_yaws[y], "ours", 1,
                        1, db_l, 0);
                csv_row("ref_pair_right_psnr_db", vol, ref_yaws[y], "ours",
                        1, 1, db_r, 0);
            }
        }
        /* over all yaws: the medians of every sample; then the least
         * favourable yaw's: the largest ratio, the smallest speed-up */
        for (int k = 0; k < R_N; k++)
            m[k] = ctx[k].vpc != NULL ? median(all[k], reps * REF_NYAW) : NAN;
        ref_ratios(m, q);
        ref_print_row(ert, "all", m, q);
        printf("\n");
        snprintf(vol, sizeof vol, "brainsmall %dx%d ERT %.2f all yaws",
                 REF_IMG, REF_IMG, ref_erts[e]);
        ref_csv(vol, 0, m, q, reps * REF_NYAW);
        printf("%-5s %-6s", ert, "worst");
        for (int k = 0; k < R_N; k++)
            printf(" %7s", "");
        for (int k = 0; k < Q_N; k++)
            if (!have_vp && k < Q_SM)
                printf(" %6s", "-");
            else
                printf(" %6.3f", worst[k]);
        printf("\n");
    }
    printf("# \"worst\": the largest per-yaw ratio, the smallest per-yaw "
           "speed-up\n");
    if (mismatches)
        printf("# WARNING: %d (ERT, yaw) where 2 threads did not give the "
               "1-thread image\n", mismatches);
    else
        printf("# 2 threads gave the 1-thread images byte for byte "
               "(mono and both eyes of the pair)\n");
    for (int k = 0; k < R_N; k++) {
        ref_ctx_free(&ctx[k]);
        free(t[k]);
        free(all[k]);
    }
}

/* ---- 1. classification ---- */

/* ms[c]: the median time of vpClassifyVolume (scalars NULL) or
 * vpClassifyScalars on scene c, each repetition classifying with every
 * configuration once, starting one further along each time (as section
 * 0 renders), after one untimed call each. */
static void time_classify_all(Scene *sc, const unsigned char *scalars,
                              int nvox, int reps, double *ms)
{
    double *t = xmalloc(sizeof(double) * (size_t)reps * (size_t)nconfigs);

    for (int c = 0; c < nconfigs; c++)
        if (scalars != NULL)
            CHECK(sc[c].L, ClassifyScalars(sc[c].vpc, (unsigned char *)scalars,
                                           nvox, 1, 2, 0));
        else
            CHECK(sc[c].L, ClassifyVolume(sc[c].vpc));
    for (int r = 0; r < reps; r++)
        for (int j = 0; j < nconfigs; j++) {
            int c = (r + j) % nconfigs;
            double t0 = now_ms();
            if (scalars != NULL)
                CHECK(sc[c].L, ClassifyScalars(sc[c].vpc,
                                               (unsigned char *)scalars,
                                               nvox, 1, 2, 0));
            else
                CHECK(sc[c].L, ClassifyVolume(sc[c].vpc));
            t[c * reps + r] = now_ms() - t0;
        }
    for (int c = 0; c < nconfigs; c++)
        ms[c] = median(t + c * reps, reps);
    free(t);
}

/* ours-1t / ours-2t, printed after the row and written to the CSV (the
 * ratio column holds the speed-up) */
static void classify_speedup(const char *what, const char *section,
                             const Volume *v, const double *ms, int reps)
{
    printf("%-34s %10.3f   (threads' speed-up 1->2: ours-1t/ours-2t)\n",
           what, ms[0] / ms[1]);
    csv_row(section, v->name, (double)v->count, "ours", 2, reps, ms[1],
            ms[0] / ms[1]);
}

static void section_classify(void)
{
    Scene sc[3];

    print_header("1. classification: vpClassifyVolume / vpClassifyScalars "
                 "(configurations interleaved)");
    if (brain != NULL) {
        Volume v;
        double mv[3], ms[3];
        int reps = quick ? 3 : 2 * base_reps + 1;
        int n = BX * BY * BZ;
        volume_brain(&v, BX);
        for (int c = 0; c < nconfigs; c++)
            scene_init(&sc[c], configs[c].L, &v, 64, configs[c].threads,
                       0.05);
        time_classify_all(sc, NULL, n, reps, mv);
        time_classify_all(sc, brain, n, reps, ms);
        for (int c = 0; c < nconfigs; c++)
            scene_free(&sc[c]);
        print_row("brainsmall vpClassifyVolume", mv);
        csv_rows("classify_volume", v.name, (double)v.count, mv, reps);
        print_row("brainsmall vpClassifyScalars", ms);
        csv_rows("classify_scalars", v.name, (double)v.count, ms, reps);
        classify_speedup("  vpClassifyVolume speed-up",
                         "classify_volume_speedup", &v, mv, reps);
        classify_speedup("  vpClassifyScalars speed-up",
                         "classify_scalars_speedup", &v, ms, reps);
        volume_free(&v);
    } else {
        printf("# brainsmall not found: its rows are skipped\n");
    }
    for (int n = 128; n <= (quick ? 128 : 256); n *= 2) {
        Volume v;
        double mv[3];
        int reps;
        char label[96];
        volume_generated(&v, n);
        reps = quick ? 3 : reps_for((double)v.count);
        for (int c = 0; c < nconfigs; c++)
            scene_init(&sc[c], configs[c].L, &v, 64, configs[c].threads,
                       default_min_opacity(&v));
        time_classify_all(sc, NULL, 0, reps, mv);
        for (int c = 0; c < nconfigs; c++)
            scene_free(&sc[c]);
        snprintf(label, sizeof label, "%s vpClassifyVolume", v.name);
        print_row(label, mv);
        csv_rows("classify_volume", v.name, (double)v.count, mv, reps);
        classify_speedup("  vpClassifyVolume speed-up",
                         "classify_volume_speedup", &v, mv, reps);
        volume_free(&v);
    }
}

/* ---- 2. render time against volume size (also the chart) ---- */

#define MAXPTS 8
typedef struct {
    char label[48];
    int n;
    double x[MAXPTS], y[MAXPTS];
} Series;
static Series series[6];
static int nseries;

static void section_volume_size(void)
{
    static const int sizes[] = { 64, 128, 256, 512 };
    int nsizes = quick ? 2 : 4;

    print_header("2. render time against volume size (image N x N, "
                 "yaw 30, Z-axis view)");
    for (int kind = 0; kind < 2; kind++) {
        Series *sr = &series[nseries];
        if (kind == 1 && brain == NULL) {
            printf("# brainsmall not found: resampled rows skipped\n");
            break;
        }
        for (int c = 0; c < nconfigs; c++) {
            snprintf(sr[c].label, sizeof sr[c].label, "%s %s",
                     kind ? "brainsmall" : "generated", configs[c].label);
            sr[c].n = 0;
        }
        nseries += nconfigs;
        for (int i = 0; i < nsizes; i++) {
            Volume v;
            double ms[3], cl[3];
            int reps;
            char label[96];
            if (kind == 0)
                volume_generated(&v, sizes[i]);
            else
                volume_brain(&v, sizes[i]);
            reps = quick ? 3 : reps_for((double)v.count);
            for (int c = 0; c < nconfigs; c++) {
                Scene s;
                scene_init(&s, configs[c].L, &v, sizes[i], configs[c].threads,
                           default_min_opacity(&v));
                cl[c] = time_classify(&s, 1);
                scene_view(&s, 30.0);
                ms[c] = time_render(&s, reps);
                scene_free(&s);
                sr[c].x[sr[c].n] = (double)v.count;
                sr[c].y[sr[c].n++] = ms[c];
            }
            snprintf(label, sizeof label, "%s render", v.name);
            print_row(label, ms);
            csv_rows("render_volume_size", v.name, (double)v.count, ms, reps);
            snprintf(label, sizeof label, "%s classify (1 run)", v.name);
            print_row(label, cl);
            csv_rows("classify_volume_size", v.name, (double)v.count, cl, 1);
            volume_free(&v);
        }
    }
}

/* ---- 3. render time against image size ---- */

static void section_image_size(void)
{
    static const int sizes[] = { 128, 256, 512, 1024 };
    int nsizes = quick ? 2 : 4, big = sizes[nsizes - 1];
    double ms[4][3];
    Volume v;

    print_header("3. render time against image size (brainsmall, volume "
                 "fills the image)");
    if (brain == NULL) {
        printf("# brainsmall not found: skipped\n");
        return;
    }
    volume_brain(&v, BX);
    for (int c = 0; c < nconfigs; c++) {
        Scene s;
        scene_init(&s, configs[c].L, &v, big, configs[c].threads, 0.05);
        CHECK(s.L, ClassifyVolume(s.vpc));
        scene_view(&s, 30.0);
        for (int i = 0; i < nsizes; i++) {
            CHECK(s.L, SetImage(s.vpc, s.image, sizes[i], sizes[i], sizes[i],
                                VP_LUMINANCE));
            ms[i][c] = time_render(&s, quick ? 3 : base_reps);
        }
        scene_free(&s);
    }
    for (int i = 0; i < nsizes; i++) {
        char label[96];
        snprintf(label, sizeof label, "image %dx%d", sizes[i], sizes[i]);
        print_row(label, ms[i]);
        csv_rows("render_image_size", "brainsmall",
                 (double)sizes[i] * sizes[i], ms[i], quick ? 3 : base_reps);
    }
    volume_free(&v);
}

/* ---- 4. render time against the number of non-transparent voxels ---- */

static void section_opacity(void)
{
    static const double brain_t[] = { 0.0, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7 };
    static const double gen_t[] = { 0.0, 0.002, 0.005, 0.01, 0.015, 0.02,
                                    0.025 };
    print_header("4. render time against non-transparent voxels "
                 "(VP_MIN_VOXEL_OPACITY swept; brainsmall, image 256, and "
                 "generated 256^3, image 512; label: threshold, voxels kept)");
    for (int kind = 0; kind < 2; kind++) {
        const double *th = kind ? gen_t : brain_t;
        int nt = quick ? 3 : 7;
        Volume v;
        if (kind == 0) {
            if (brain == NULL) {
                printf("# brainsmall not found: skipped\n");
                continue;
            }
            volume_brain(&v, BX);
        } else {
            volume_generated(&v, quick ? 64 : 256);
        }
        for (int t = 0; t < nt; t++) {
            double ms[3];
            size_t kept = count_kept(&v, th[t]);
            int reps = quick ? 3 : reps_for((double)kept * 8);
            char label[80];
            for (int c = 0; c < nconfigs; c++) {
                Scene s;
                scene_init(&s, configs[c].L, &v, v.n[0] * 2,
                           configs[c].threads, th[t]);
                CHECK(s.L, ClassifyVolume(s.vpc));
                scene_view(&s, 30.0);
                ms[c] = time_render(&s, reps);
                scene_free(&s);
            }
            snprintf(label, sizeof label, "%s min %.3f: %zu",
                     kind ? "gen" : "brain", th[t], kept);
            print_row(label, ms);
            csv_rows(kind ? "render_kept_generated" : "render_kept_brainsmall",
                     v.name, (double)kept, ms, reps);
        }
        volume_free(&v);
    }
}

/* ---- 5. the big volume in child processes: time and peak memory ---- */

typedef struct {
    const Lib *L;
    int threads;
    double yaw;
    const char *label;
} BigCase;

static void section_big(void)
{
    int n = quick ? 128 : 512;
    BigCase cases[4] = {
        { &ours_lib, 1, 30.0, "ours-1t Z view" },
        { &ours_lib, 1, 80.0, "ours-1t X view" },
        { &ours_lib, 2, 30.0, "ours-2t Z view" },
        { &vp_lib, 1, 30.0, "volpack Z view" },
    };
    int ncases = have_vp ? 4 : 3;
    char vname[32];

    snprintf(vname, sizeof vname, "generated %d^3", n);
    printf("\n# 5. %s in a child process per case: vpClassifyVolume once, "
           "render median of 3;\n#    peak = child's ru_maxrss, raw = its "
           "RSS with only the raw voxels (%zu MiB)\n", vname,
           (size_t)n * n * n * sizeof(Voxel) >> 20);
    printf("%-18s %5s %12s %10s %10s %10s %12s\n", "case", "axis",
           "classify_ms", "render_ms", "peak_MiB", "raw_MiB", "peak-raw_MiB");
    fflush(stdout);
    for (int i = 0; i < ncases; i++) {
        int fd[2];
        pid_t pid;
        double res[5] = { 0, 0, 0, 0, -1 };
        if (pipe(fd) != 0) {
            perror("pipe");
            return;
        }
        pid = fork();
        if (pid < 0) {
            perror("fork");
            return;
        }
        if (pid == 0) {
            Volume v;
            Scene s;
            double t0, t[3];
            int axis = -1;
            close(fd[0]);
            volume_generated(&v, n);
            res[3] = (double)maxrss_kib();
            scene_init(&s, cases[i].L, &v, n, cases[i].threads,
                       default_min_opacity(&v));
            t0 = now_ms();
            CHECK(s.L, ClassifyVolume(s.vpc));
            res[0] = now_ms() - t0;
            scene_view(&s, cases[i].yaw);
            for (int r = 0; r < 3; r++) {
                t0 = now_ms();
                CHECK(s.L, RenderClassifiedVolume(s.vpc));
                t[r] = now_ms() - t0;
            }
            res[1] = median(t, 3);
            res[2] = (double)maxrss_kib();
            if (s.L->ours)
                vpGeti(s.vpc, VP_VIEW_AXIS, &axis);
            res[4] = axis;
            if (write(fd[1], res, sizeof res) != (ssize_t)sizeof res)
                _exit(1);
            _exit(0);
        }
        close(fd[1]);
        {
            ssize_t got = read(fd[0], res, sizeof res);
            int st = 0;
            close(fd[0]);
            waitpid(pid, &st, 0);
            if (got != (ssize_t)sizeof res || !WIFEXITED(st) ||
                WEXITSTATUS(st) != 0) {
                printf("%-18s failed (status %d)\n", cases[i].label, st);
                continue;
            }
        }
        printf("%-18s %5s %12.1f %10.1f %10.1f %10.1f %12.1f\n",
               cases[i].label,
               res[4] == VP_X_AXIS ? "X" : res[4] == VP_Y_AXIS ? "Y" :
               res[4] == VP_Z_AXIS ? "Z" : "-", res[0], res[1],
               res[2] / 1024.0, res[3] / 1024.0, (res[2] - res[3]) / 1024.0);
        fflush(stdout);
        if (csv != NULL) {
            csv_row("big_classify", vname, (double)n * n * n,
                    cases[i].L->name, cases[i].threads, 1, res[0], 0);
            csv_row("big_render", vname, (double)n * n * n,
                    cases[i].L->name, cases[i].threads, 3, res[1], 0);
            fprintf(csv, "big_peak_rss_mib,%s yaw %.0f,%.0f,%s,%d,1,%.1f,\n",
                    vname, cases[i].yaw, (double)n * n * n, cases[i].L->name,
                    cases[i].threads, res[2] / 1024.0);
            fprintf(csv, "big_rss_over_raw_mib,%s yaw %.0f,%.0f,%s,%d,1,"
                    "%.1f,\n", vname, cases[i].yaw, (double)n * n * n,
                    cases[i].L->name, cases[i].threads,
                    (res[2] - res[3]) / 1024.0);
        }
    }
}

/* ---- the chart: render time against voxel count, log-log ---- */

static void write_svg(const char *path)
{
    static const char *colour[6] = { "#1f77b4", "#2ca02c", "#d62728",
                                     "#17becf", "#98df8a", "#ff9896" };
    const double W = 720, H = 480, L = 70, R = 200, T = 40, B = 50;
    double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0;
    FILE *f;

    for (int s = 0; s < nseries; s++)
        for (int i = 0; i < series[s].n; i++) {
            xmin = fmin(xmin, series[s].x[i]);
            xmax = fmax(xmax, series[s].x[i]);
            ymin = fmin(ymin, series[s].y[i]);
            ymax = fmax(ymax, series[s].y[i]);
        }
    if (nseries == 0 || !(xmax > 0) || !(ymax > 0))
        return;
    xmin = pow(10, floor(log10(xmin)));
    xmax = pow(10, ceil(log10(xmax)));
    ymin = pow(10, floor(log10(ymin)));
    ymax = pow(10, ceil(log10(ymax)));
    if ((f = fopen(path, "w")) == NULL) {
        fprintf(stderr, "bench_scale: cannot write %s\n", path);
        return;
    }
#define PX(x) (L + (W - L - R) * (log10(x) - log10(xmin)) / \
               (log10(xmax) - log10(xmin)))
#define PY(y) (H - B - (H - T - B) * (log10(y) - log10(ymin)) / \
               (log10(ymax) - log10(ymin)))
    fprintf(f, "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" "
            "height=\"%.0f\" font-family=\"sans-serif\" font-size=\"12\">\n"
            "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n"
            "<text x=\"%.0f\" y=\"22\" font-size=\"15\">Render time against "
            "volume size (log-log; image N x N)</text>\n", W, H, L);
    for (double x = xmin; x <= xmax * 1.001; x *= 10)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                "text-anchor=\"middle\">1e%.0f</text>\n", PX(x), T, PX(x),
                H - B, PX(x), H - B + 16, log10(x));
    for (double y = ymin; y <= ymax * 1.001; y *= 10)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                "stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%.1f\" "
                "text-anchor=\"end\">%g</text>\n", L, PY(y), W - R, PY(y),
                L - 6, PY(y) + 4, y);
    fprintf(f, "<rect x=\"%.0f\" y=\"%.0f\" width=\"%.0f\" height=\"%.0f\" "
            "fill=\"none\" stroke=\"black\"/>\n", L, T, W - L - R, H - T - B);
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">voxels"
            "</text>\n<text x=\"16\" y=\"%.0f\" transform=\"rotate(-90 16 "
            "%.0f)\" text-anchor=\"middle\">ms per frame (median)</text>\n",
            (L + W - R) / 2, H - 12, (T + H - B) / 2, (T + H - B) / 2);
    /* a slope-1 guide: cost proportional to the voxel count */
    if (series[0].n > 0)
        fprintf(f, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" "
                "stroke=\"#999\" stroke-dasharray=\"4 4\"/>\n",
                PX(series[0].x[0]), PY(series[0].y[0]),
                PX(xmax), PY(series[0].y[0] * xmax / series[0].x[0]));
    for (int s = 0; s < nseries; s++) {
        const Series *sr = &series[s];
        fprintf(f, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\""
                "%s points=\"", colour[s % 6],
                strstr(sr->label, "brainsmall") ? " stroke-dasharray=\"6 3\""
                                                : "");
        for (int i = 0; i < sr->n; i++)
            fprintf(f, "%.1f,%.1f ", PX(sr->x[i]), PY(sr->y[i]));
        fprintf(f, "\"/>\n");
        for (int i = 0; i < sr->n; i++)
            fprintf(f, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>"
                    "\n", PX(sr->x[i]), PY(sr->y[i]), colour[s % 6]);
        fprintf(f, "<line x1=\"%.0f\" y1=\"%.0f\" x2=\"%.0f\" y2=\"%.0f\" "
                "stroke=\"%s\" stroke-width=\"2\"/><text x=\"%.0f\" "
                "y=\"%.0f\">%s</text>\n", W - R + 12, T + 12 + 18.0 * s,
                W - R + 36, T + 12 + 18.0 * s, colour[s % 6], W - R + 42,
                T + 16 + 18.0 * s, sr->label);
    }
    fprintf(f, "<text x=\"%.0f\" y=\"%.0f\" fill=\"#666\">dashed grey: "
            "slope 1</text>\n</svg>\n", W - R + 12, T + 12 + 18.0 * nseries);
#undef PX
#undef PY
    fclose(f);
}

int main(int argc, char **argv)
{
    const char *den = NULL, *csv_path = "bench_scale.csv",
               *svg_path = "bench_scale.svg";
    char den_buf[4096];
    double t0 = now_ms();

    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-quick")) {
            quick = 1;
        } else if (!strcmp(argv[i], "-reps") && i + 1 < argc) {
            base_reps = atoi(argv[++i]);
            if (base_reps < 3)
                base_reps = 3;
        } else if (!strcmp(argv[i], "-only") && i + 1 < argc) {
            only = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "-csv") && i + 1 < argc) {
            csv_path = argv[++i];
        } else if (!strcmp(argv[i], "-svg") && i + 1 < argc) {
            svg_path = argv[++i];
        } else if (argv[i][0] != '-' && den == NULL) {
            den = argv[i];
        } else {
            fprintf(stderr, "usage: bench_scale [-quick] [-reps n] "
                    "[-only section] [-csv file] [-svg file] "
                    "[brainsmall.den]\n");
            return 2;
        }
    }
    if (quick)
        base_reps = 3;
    if (den == NULL) {
        const char *dir = getenv("VP_TEST_DATA");
        snprintf(den_buf, sizeof den_buf, "%s/brainsmall.den",
                 dir != NULL && dir[0] != '\0' ? dir : "test-data");
        den = den_buf;
    }
    if (den != NULL)
        brain = load_den(den);
    printf("# bench_scale%s: %s\n", quick ? " -quick" : "",
           brain ? den : "brainsmall not found");
    load_volpack();
    configs_init();
    if ((csv = fopen(csv_path, "w")) == NULL) {
        fprintf(stderr, "bench_scale: cannot write %s\n", csv_path);
        return 1;
    }
    fprintf(csv, "section,volume,x,impl,threads,reps,ms,ratio_to_volpack\n");
    setvbuf(stdout, NULL, _IOLBF, 0);
    note_load("start");

    if (only < 0 || only == 0)
        section_reference();
    if (only < 0 || only == 1)
        section_classify();
    if (only < 0 || only == 2)
        section_volume_size();
    if (only < 0 || only == 3)
        section_image_size();
    if (only < 0 || only == 4)
        section_opacity();
    /* the children of section 5 would inherit unwritten CSV output */
    fclose(csv);
    csv = fopen(csv_path, "a");
    if (only < 0 || only == 5)
        section_big();
    note_load("end");
    if (csv != NULL)
        fclose(csv);
    write_svg(svg_path);
    printf("\n# wrote %s and %s; total %.1f s\n", csv_path, svg_path,
           (now_ms() - t0) / 1e3);
    free(brain);
    return 0;
}
