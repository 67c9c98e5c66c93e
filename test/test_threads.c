/*
 * test_threads.c: the parts runner of threads.c, and the threads a
 * context keeps between calls (vp_parallel_pool): every part runs once
 * per call, parts of vp_parallel_pool_all run at once, the threads are
 * reused and joined by vpDestroyContext, contexts do not share them, and
 * a forked child that uses a context of its parent still gets its parts
 * run.  Renders and classification on the kept threads give the one-thread
 * results byte for byte, whatever VP_NUM_THREADS was set to between calls,
 * in the parent and in a forked child.
 */
#include <dirent.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <sys/wait.h>
#include <unistd.h>
#include <cmocka.h>
#include "vp_internal.h"

#define NPARTS_MAX 8

typedef struct {
    int runs[NPARTS_MAX];       /* per part: how often it ran */
    int count_seen[NPARTS_MAX];
    pthread_t who[NPARTS_MAX];
    pthread_barrier_t *barrier; /* parts that must meet */
} Job;

static void part(void *arg, int index, int count)
{
    Job *j = arg;
    j->runs[index]++;
    j->count_seen[index] = count;
    j->who[index] = pthread_self();
    if (j->barrier != NULL)
        pthread_barrier_wait(j->barrier);
}

/* threads of this process from /proc, or -1 where there is no /proc */
static int thread_count(void)
{
    DIR *d = opendir("/proc/self/task");
    struct dirent *e;
    int n = 0;
    if (d == NULL)
        return -1;
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] != '.')
            n++;
    closedir(d);
    return n;
}

/* thread_count() once two listings in a row give want, or after 5 s.  A
 * joined thread's task can still be listed for a moment: pthread_join
 * returns when the kernel clears the thread's id, on its way out, and
 * under valgrind the rest of the exit takes longer (the helgrind run of
 * CI saw one thread too many right after vpDestroyContext).  And a
 * listing made while a task leaves can also miss one that stays (readdir
 * of a directory that changes meanwhile: make distcheck, its tests run
 * two at a time, once counted 2 threads where 3 were left).  A test's
 * base count is taken settled too (want 1: the test program's own
 * thread), lest a thread of the test before it still be listed. */
static int thread_count_settled(int want)
{
    int n = thread_count(), same = n == want;
    for (int i = 0; i < 5000 && same < 2; i++) {
        usleep(1000);
        n = thread_count();
        same = n == want ? same + 1 : 0;
    }
    return n;
}

static void check_ran_once(const Job *j, int count)
{
    for (int i = 0; i < count; i++) {
        assert_int_equal(j->runs[i], 1);
        assert_int_equal(j->count_seen[i], count);
    }
    for (int i = count; i < NPARTS_MAX; i++)
        assert_int_equal(j->runs[i], 0);
    /* part 0 is the caller's */
    assert_true(pthread_equal(j->who[0], pthread_self()));
}

static void test_parts_run_once(void **state)
{
    vpContext *vpc = vpCreateContext();
    (void)state;
    assert_non_null(vpc);
    for (int rep = 0; rep < 50; rep++)
        for (int count = 1; count <= NPARTS_MAX; count++) {
            Job j;
            memset(&j, 0, sizeof j);
            vp_parallel_pool(vpc, count, part, &j);
            check_ran_once(&j, count);
            memset(&j, 0, sizeof j);
            vp_parallel(count, part, &j);
            check_ran_once(&j, count);
        }
    vpDestroyContext(vpc);
}

/* all parts at once: a barrier of count parts is passed */
static void test_all_at_once(void **state)
{
    vpContext *vpc = vpCreateContext();
    (void)state;
    assert_non_null(vpc);
    for (int count = 2; count <= NPARTS_MAX; count++) {
        pthread_barrier_t b;
        Job j;
        memset(&j, 0, sizeof j);
        assert_int_equal(pthread_barrier_init(&b, NULL, (unsigned)count), 0);
        j.barrier = &b;
        assert_int_equal(vp_parallel_pool_all(vpc, count, part, &j), 0);
        check_ran_once(&j, count);
        for (int i = 1; i < count; i++)
            assert_false(pthread_equal(j.who[i], pthread_self()));
        pthread_barrier_destroy(&b);
    }
    /* one part cannot be "all at once" with itself on another thread */
    {
        Job j;
        memset(&j, 0, sizeof j);
        assert_int_equal(vp_parallel_pool_all(vpc, 1, part, &j), -1);
        assert_int_equal(j.runs[0], 0);
    }
    vpDestroyContext(vpc);
}

/* vp_barrier: in every round each part writes its slot, meets the
 * others, and must then see every slot of that round; a round where one
 * part dawdles past the barrier's polling (VP_SPIN_US) makes the others
 * sleep on its condition instead. */
#define BARRIER_ROUNDS 200
typedef struct {
    vpBarrier b;
    int slot[NPARTS_MAX];
    int bad;
    pthread_mutex_t mu;
} BarrierJob;

static void barrier_part(void *arg, int index, int count)
{
    BarrierJob *j = arg;
    int round, i;
    for (round = 1; round <= BARRIER_ROUNDS; round++) {
        if (round % 50 == index)
            usleep(400);        /* longer than the polling */
        j->slot[index] = round;
        vp_barrier_wait(&j->b);
        for (i = 0; i < count; i++)
            if (j->slot[i] != round) {
                pthread_mutex_lock(&j->mu);
                j->bad++;
                pthread_mutex_unlock(&j->mu);
            }
        vp_barrier_wait(&j->b);
    }
}

static void test_barrier(void **state)
{
    vpContext *vpc = vpCreateContext();
    (void)state;
    assert_non_null(vpc);
    for (int count = 2; count <= 3; count++) {
        BarrierJob j;
        memset(&j, 0, sizeof j);
        assert_int_equal(pthread_mutex_init(&j.mu, NULL), 0);
        assert_int_equal(vp_barrier_init(&j.b, count), 0);
        assert_int_equal(vp_parallel_pool_all(vpc, count, barrier_part, &j),
                         0);
        assert_int_equal(j.bad, 0);
        for (int i = 0; i < count; i++)
            assert_int_equal(j.slot[i], BARRIER_ROUNDS);
        vp_barrier_destroy(&j.b);
        pthread_mutex_destroy(&j.mu);
    }
    vpDestroyContext(vpc);
}

/* The threads stay between calls, one per part beyond the first, are
 * not added to by later calls, and vpDestroyContext joins them. */
static void test_threads_kept_and_joined(void **state)
{
    const int base = thread_count_settled(1);
    vpContext *a, *b;
    Job j;
    (void)state;
    if (base < 0)
        skip();
    a = vpCreateContext();
    b = vpCreateContext();
    assert_non_null(a);
    assert_non_null(b);
    assert_int_equal(thread_count(), base);     /* none until needed */
    for (int rep = 0; rep < 20; rep++) {
        memset(&j, 0, sizeof j);
        vp_parallel_pool(a, 4, part, &j);
        check_ran_once(&j, 4);
        assert_int_equal(thread_count(), base + 3);
    }
    memset(&j, 0, sizeof j);
    vp_parallel_pool(a, 2, part, &j);       /* fewer: the same threads */
    check_ran_once(&j, 2);
    assert_int_equal(thread_count(), base + 3);
    memset(&j, 0, sizeof j);
    vp_parallel_pool(b, 3, part, &j);       /* another context: its own */
    check_ran_once(&j, 3);
    assert_int_equal(thread_count(), base + 5);
    vpDestroyContext(a);
    assert_int_equal(thread_count_settled(base + 2), base + 2);
    vpDestroyContext(b);
    assert_int_equal(thread_count_settled(base), base);
}

/* two contexts running parts at the same time from two threads */
typedef struct {
    vpContext *vpc;
    int ok;
} Racer;

static void *racer(void *arg)
{
    Racer *r = arg;
    r->ok = 1;
    for (int rep = 0; rep < 200; rep++) {
        Job j;
        memset(&j, 0, sizeof j);
        vp_parallel_pool(r->vpc, 3, part, &j);
        for (int i = 0; i < 3; i++)
            if (j.runs[i] != 1)
                r->ok = 0;
    }
    return NULL;
}

static void test_contexts_at_once(void **state)
{
    Racer r[2];
    pthread_t t[2];
    (void)state;
    for (int i = 0; i < 2; i++) {
        r[i].vpc = vpCreateContext();
        assert_non_null(r[i].vpc);
        assert_int_equal(pthread_create(&t[i], NULL, racer, &r[i]), 0);
    }
    for (int i = 0; i < 2; i++) {
        assert_int_equal(pthread_join(t[i], NULL), 0);
        assert_true(r[i].ok);
        vpDestroyContext(r[i].vpc);
    }
}

/* Runs body(arg) in a forked child, which exits with its result (1:
 * passed), and asserts in the parent that it passed; a hang ends the
 * child, and so fails. */
static void in_child(int (*body)(void *), void *arg)
{
    pid_t pid;
    int status;
    fflush(NULL);
    pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        alarm(20);
        _exit(body(arg) ? 0 : 1);
    }
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    assert_int_equal(WEXITSTATUS(status), 0);
}

/* test_fork's child: every part runs, ten times over, then the context
 * goes without waiting for the parent's threads */
static int fork_child(void *arg)
{
    vpContext *vpc = arg;
    int ok = 1;
    for (int rep = 0; rep < 10; rep++) {
        Job c;
        memset(&c, 0, sizeof c);
        vp_parallel_pool(vpc, 3, part, &c);
        for (int i = 0; i < 3; i++)
            ok &= c.runs[i] == 1;
    }
    vpDestroyContext(vpc);
    return ok;
}

/* A child forked after its parent's context made threads has none of
 * them; its calls must still run every part, and destroying the context
 * there must not wait for threads that do not exist. */
static void test_fork(void **state)
{
    vpContext *vpc = vpCreateContext();
    Job j;
    (void)state;
    assert_non_null(vpc);
    memset(&j, 0, sizeof j);
    vp_parallel_pool(vpc, 3, part, &j);
    check_ran_once(&j, 3);
    in_child(fork_child, vpc);
    /* the parent's threads are untouched */
    memset(&j, 0, sizeof j);
    vp_parallel_pool(vpc, 3, part, &j);
    check_ran_once(&j, 3);
    vpDestroyContext(vpc);
}

/* renders on the kept threads give the one-thread image, call after call */
typedef struct {
    uint16_t normal;
    uint8_t density, pad;
} Vox;

static void test_render_reuses_threads(void **state)
{
    enum { N = 24 };
    static Vox vox[N * N * N];
    static unsigned char img1[96 * 96], img[96 * 96];
    static float ramp[256], shade[VP_NORM_MAX + 1];
    const int base = thread_count_settled(1);
    vpContext *vpc = vpCreateContext();
    (void)state;
    assert_non_null(vpc);
    for (int z = 0; z < N; z++)
        for (int y = 0; y < N; y++)
            for (int x = 0; x < N; x++) {
                const int dx = x - N / 2, dy = y - N / 2, dz = z - N / 2;
                Vox *v = &vox[(z * N + y) * N + x];
                v->density = (unsigned char)(dx * dx + dy * dy + dz * dz < 70
                                             ? 200 : 3 * (x + y));
                v->normal = (uint16_t)((x * 131 + y * 71 + z * 17) %
                                       (VP_NORM_MAX + 1));
            }
    for (int i = 0; i < 256; i++)
        ramp[i] = i / 255.0f;
    for (int i = 0; i <= VP_NORM_MAX; i++)
        shade[i] = (float)(i % 251) / 250.0f;
    assert_int_equal(vpSetVolumeSize(vpc, N, N, N), VP_OK);
    assert_int_equal(vpSetVoxelSize(vpc, sizeof(Vox), 2, 1, 1), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 0, 2, offsetof(Vox, normal),
                                     VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(vpc, 1, 1, offsetof(Vox, density),
                                     255), VP_OK);
    assert_int_equal(vpSetRawVoxels(vpc, vox, sizeof vox, sizeof(Vox),
                                    N * sizeof(Vox), N * N * sizeof(Vox)),
                     VP_OK);
    assert_int_equal(vpSetClassifierTable(vpc, 0, 1, ramp, sizeof ramp),
                     VP_OK);
    assert_int_equal(vpSetLookupShader(vpc, 1, 1, 0, shade, sizeof shade, 0,
                                       NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(vpc, img1, 96, 96, 96, VP_LUMINANCE), VP_OK);
    assert_int_equal(vpClassifyVolume(vpc), VP_OK);
    assert_int_equal(vpCurrentMatrix(vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpRotate(vpc, VP_Y_AXIS, 25.0), VP_OK);
    assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
    assert_int_equal(vpSeti(vpc, VP_NUM_THREADS, 3), VP_OK);
    assert_int_equal(vpSetImage(vpc, img, 96, 96, 96, VP_LUMINANCE), VP_OK);
    for (int rep = 0; rep < 10; rep++) {
        memset(img, 0x55, sizeof img);
        assert_int_equal(vpRenderClassifiedVolume(vpc), VP_OK);
        assert_memory_equal(img, img1, sizeof img);
        if (base >= 0)
            assert_true(thread_count() <= base + 2);
    }
    if (base >= 0)
        assert_true(thread_count() > base);     /* it did use threads */
    vpDestroyContext(vpc);
    if (base >= 0)
        assert_int_equal(thread_count_settled(base), base);
}

/* ---- classification on the kept threads ---- */

typedef struct {
    uint16_t normal;
    uint8_t density, gradient;
} CVox;

enum { CX = 40, CY = 28, CZ = 36, CIMG = 80 };

typedef struct {
    vpContext *vpc;
    unsigned char scalars[CX * CY * CZ];
    CVox vox[CX * CY * CZ];
    float dramp[256], gramp[VP_GRAD_MAX + 1], shade[VP_NORM_MAX + 1];
    unsigned char img[CIMG * CIMG];
    pthread_t caller;
    int reports, elsewhere;     /* status reports; from another thread */
} CScene;

static void status_seen(double fraction, void *client)
{
    CScene *c = client;
    (void)fraction;
    c->reports++;
    if (!pthread_equal(pthread_self(), c->caller))
        c->elsewhere = 1;
}

/* A ball with a noisy shell and a gradient of density across x: runs of
 * every length, kept and dropped voxels, one chunk per slice (CY
 * scanlines of CX voxels are fewer voxels than classify.c's smallest
 * chunk), so up to CZ chunks for the threads to share. */
static void cscene_init(CScene *c)
{
    int dx[3] = { 0, 60, 255 }, gx[3] = { 0, 4, VP_GRAD_MAX };
    float dy[3] = { 0.0f, 0.3f, 1.0f }, gy[3] = { 0.0f, 0.6f, 1.0f };
    uint32_t seed = 12345u;
    const int n = CX * CY * CZ;

    memset(c, 0, sizeof *c);
    for (int z = 0; z < CZ; z++)
        for (int y = 0; y < CY; y++)
            for (int x = 0; x < CX; x++) {
                const int ddx = x - CX / 2, ddy = y - CY / 2, ddz = z - CZ / 2;
                const int r2 = ddx * ddx + ddy * ddy + ddz * ddz;
                int v = r2 < 100 ? 180 : r2 < 160 ? 90 : 2 * x;
                seed = seed * 1103515245u + 12345u;
                if (r2 >= 80 && r2 < 200)
                    v += (int)(seed >> 27) * 6 - 90;
                c->scalars[(z * CY + y) * CX + x] =
                    (unsigned char)(v < 0 ? 0 : v > 255 ? 255 : v);
            }
    assert_int_equal(vpRamp(c->dramp, sizeof(float), 3, dx, dy), VP_OK);
    assert_int_equal(vpRamp(c->gramp, sizeof(float), 3, gx, gy), VP_OK);
    for (int i = 0; i <= VP_NORM_MAX; i++)
        c->shade[i] = (float)(i % 241) / 240.0f;
    c->vpc = vpCreateContext();
    assert_non_null(c->vpc);
    assert_int_equal(vpSetVolumeSize(c->vpc, CX, CY, CZ), VP_OK);
    assert_int_equal(vpSetVoxelSize(c->vpc, sizeof(CVox), 3, 2, 2), VP_OK);
    assert_int_equal(vpSetVoxelField(c->vpc, 0, 2, offsetof(CVox, normal),
                                     VP_NORM_MAX), VP_OK);
    assert_int_equal(vpSetVoxelField(c->vpc, 1, 1, offsetof(CVox, density),
                                     255), VP_OK);
    assert_int_equal(vpSetVoxelField(c->vpc, 2, 1, offsetof(CVox, gradient),
                                     VP_GRAD_MAX), VP_OK);
    assert_int_equal(vpSetRawVoxels(c->vpc, c->vox, sizeof c->vox,
                                    sizeof(CVox), CX * sizeof(CVox),
                                    CX * CY * sizeof(CVox)), VP_OK);
    assert_int_equal(vpVolumeNormals(c->vpc, c->scalars, n, 1, 2, 0), VP_OK);
    assert_int_equal(vpSetClassifierTable(c->vpc, 0, 1, c->dramp,
                                          sizeof c->dramp), VP_OK);
    assert_int_equal(vpSetClassifierTable(c->vpc, 1, 2, c->gramp,
                                          sizeof c->gramp), VP_OK);
    assert_int_equal(vpSetd(c->vpc, VP_MIN_VOXEL_OPACITY, 0.05), VP_OK);
    assert_int_equal(vpSetLookupShader(c->vpc, 1, 1, 0, c->shade,
                                       sizeof c->shade, 0, NULL, 0), VP_OK);
    assert_int_equal(vpSetImage(c->vpc, c->img, CIMG, CIMG, CIMG,
                                VP_LUMINANCE), VP_OK);
    assert_int_equal(vpCurrentMatrix(c->vpc, VP_MODEL), VP_OK);
    assert_int_equal(vpRotate(c->vpc, VP_X_AXIS, 20.0), VP_OK);
    assert_int_equal(vpRotate(c->vpc, VP_Y_AXIS, 35.0), VP_OK);
    assert_int_equal(vpSetClientData(c->vpc, c), VP_OK);
    assert_int_equal(vpSetCallback(c->vpc, VP_STATUS_FUNC,
                                   (void *)status_seen), VP_OK);
    c->caller = pthread_self();
}

/* The classified volume's Z copy as bytes (the copy classification makes;
 * NULL if there is none), its length in *len. */
static unsigned char *zcopy_bytes(const vpContext *vpc, size_t *len)
{
    const vpRLE *z;
    size_t scans, bpv, n;
    unsigned char *b, *p;

    if (vpc->cv == NULL || (z = vpc->cv->axis[VP_Z_AXIS]) == NULL)
        return NULL;
    scans = (size_t)z->jlen * (size_t)z->klen + 1;
    bpv = (size_t)vpc->cv->rle_bpv;
    n = 2 * sizeof(size_t) + z->num_runs + z->num_voxels * bpv +
        2 * scans * sizeof(size_t);
    if ((b = p = malloc(n)) == NULL)
        return NULL;
    memcpy(p, &z->num_runs, sizeof(size_t));
    p += sizeof(size_t);
    memcpy(p, &z->num_voxels, sizeof(size_t));
    p += sizeof(size_t);
    memcpy(p, z->runs, z->num_runs);
    p += z->num_runs;
    if (z->num_voxels != 0)
        memcpy(p, z->data, z->num_voxels * bpv);
    p += z->num_voxels * bpv;
    memcpy(p, z->scan_run, scans * sizeof(size_t));
    p += scans * sizeof(size_t);
    memcpy(p, z->scan_data, scans * sizeof(size_t));
    *len = n;
    return b;
}

/* 1 if the context's Z copy is ref's bytes */
static int zcopy_is(const vpContext *vpc, const unsigned char *ref,
                    size_t ref_len)
{
    size_t len = 0;
    unsigned char *b = zcopy_bytes(vpc, &len);
    int same = b != NULL && len == ref_len && memcmp(b, ref, len) == 0;
    free(b);
    return same;
}

/* the thread counts set between calls: up, down, repeated, back to one */
static const int cthreads[] = { 2, 3, 3, 1, 2, 3, 1, 1, 2, 3, 2 };
#define NCTHREADS ((int)(sizeof cthreads / sizeof cthreads[0]))

/* The scene classified on one thread (no worker ever made) and its Z
 * copy as bytes: the reference the threaded classifications must equal. */
static unsigned char *cscene_reference(CScene *c, size_t *len)
{
    unsigned char *ref;
    cscene_init(c);
    assert_int_equal(vpClassifyVolume(c->vpc), VP_OK);
    ref = zcopy_bytes(c->vpc, len);
    assert_non_null(ref);
    return ref;
}

static void test_classify_reuses_threads(void **state)
{
    static CScene c;
    static unsigned char img1[CIMG * CIMG];
    const int base = thread_count_settled(1), n = CX * CY * CZ;
    unsigned char *ref;
    size_t ref_len = 0;
    int most = 0;
    (void)state;
    /* the references: one thread, no worker ever made */
    ref = cscene_reference(&c, &ref_len);
    /* a volume worth the test: some voxels kept, some dropped */
    assert_true(c.vpc->cv->axis[VP_Z_AXIS]->num_voxels > (size_t)n / 20);
    assert_true(c.vpc->cv->axis[VP_Z_AXIS]->num_voxels < (size_t)n / 2);
    assert_int_equal(vpRenderClassifiedVolume(c.vpc), VP_OK);
    memcpy(img1, c.img, sizeof img1);
    if (base >= 0)
        assert_int_equal(thread_count(), base);
    for (int rep = 0; rep < 2; rep++)
        for (int i = 0; i < NCTHREADS; i++) {
            const int t = cthreads[i];
            if (t > most)
                most = t;
            assert_int_equal(vpSeti(c.vpc, VP_NUM_THREADS, t), VP_OK);
            c.reports = c.elsewhere = 0;
            assert_int_equal(vpClassifyVolume(c.vpc), VP_OK);
            assert_true(zcopy_is(c.vpc, ref, ref_len));
            assert_int_equal(vpClassifyScalars(c.vpc, c.scalars, n, 1, 2, 0),
                             VP_OK);
            assert_true(zcopy_is(c.vpc, ref, ref_len));
            /* the application's callback only ever on its own thread */
            assert_true(c.reports >= 4);
            assert_false(c.elsewhere);
            /* classification keeps its threads (one per part beyond the
             * caller's, as many as the most parts asked for yet) and adds
             * none per call: checked before any render has made some */
            if (base >= 0)
                assert_int_equal(thread_count(), base + most - 1);
            /* and renders share them with classification */
            memset(c.img, 0x55, sizeof c.img);
            assert_int_equal(vpRenderClassifiedVolume(c.vpc), VP_OK);
            assert_memory_equal(c.img, img1, sizeof img1);
            if (base >= 0)
                assert_int_equal(thread_count(), base + most - 1);
        }
    vpDestroyContext(c.vpc);
    if (base >= 0)
        assert_int_equal(thread_count_settled(base), base);
    free(ref);
}

/* test_classify_fork's child: the same bytes with every thread count */
typedef struct {
    CScene *c;
    const unsigned char *ref;
    size_t ref_len;
} ClassifyChild;

static int classify_child(void *arg)
{
    const ClassifyChild *k = arg;
    CScene *c = k->c;
    int ok = 1;
    for (int i = 0; i < NCTHREADS; i++) {
        ok &= vpSeti(c->vpc, VP_NUM_THREADS, cthreads[i]) == VP_OK;
        ok &= vpClassifyScalars(c->vpc, c->scalars, CX * CY * CZ, 1, 2, 0) ==
              VP_OK;
        ok &= zcopy_is(c->vpc, k->ref, k->ref_len);
        ok &= vpClassifyVolume(c->vpc) == VP_OK;
        ok &= zcopy_is(c->vpc, k->ref, k->ref_len);
    }
    ok &= !c->elsewhere;
    vpDestroyContext(c->vpc);
    return ok;
}

/* A child forked after classification made threads classifies with none
 * of them (its context's pool starts afresh) to the same bytes. */
static void test_classify_fork(void **state)
{
    static CScene c;
    const int n = CX * CY * CZ;
    unsigned char *ref;
    size_t ref_len = 0;
    (void)state;
    ref = cscene_reference(&c, &ref_len);
    assert_int_equal(vpSeti(c.vpc, VP_NUM_THREADS, 3), VP_OK);
    assert_int_equal(vpClassifyVolume(c.vpc), VP_OK);
    assert_true(zcopy_is(c.vpc, ref, ref_len));
    {
        ClassifyChild cc = { &c, ref, ref_len };
        in_child(classify_child, &cc);
    }
    /* the parent's threads are untouched */
    assert_int_equal(vpSeti(c.vpc, VP_NUM_THREADS, 2), VP_OK);
    assert_int_equal(vpClassifyScalars(c.vpc, c.scalars, n, 1, 2, 0), VP_OK);
    assert_true(zcopy_is(c.vpc, ref, ref_len));
    assert_false(c.elsewhere);
    vpDestroyContext(c.vpc);
    free(ref);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parts_run_once),
        cmocka_unit_test(test_all_at_once),
        cmocka_unit_test(test_barrier),
        cmocka_unit_test(test_threads_kept_and_joined),
        cmocka_unit_test(test_contexts_at_once),
        cmocka_unit_test(test_fork),
        cmocka_unit_test(test_render_reuses_threads),
        cmocka_unit_test(test_classify_reuses_threads),
        cmocka_unit_test(test_classify_fork),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
