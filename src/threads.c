/*
 * threads.c: run a task split into parts on POSIX threads.
 *
 * vp_parallel and vp_parallel_all create their threads per call and join
 * them before returning.  A render is under a millisecond on small scenes
 * and a thread's creation and join some 35 microseconds here, two or three
 * times a render, so a context's renders use vp_parallel_pool(_all)
 * instead: the context keeps the threads it has needed, idle on a
 * condition variable between calls, until vpDestroyContext joins them.
 * Each context has its own, so contexts stay independent, and a program
 * that never sets VP_NUM_THREADS never creates a thread.  If the threads
 * cannot all be had, the parts run one after another on the calling
 * thread: the result is the same, only slower, because every part writes
 * disjoint data and the split does not depend on how many threads ran.
 */
#include <pthread.h>
#include <string.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include "vp_internal.h"

/* How long a kept thread, or the poster waiting for the parts, polls
 * before it sleeps on its condition variable.  Waking a sleeping thread
 * costs 25 to 50 microseconds on this 2-core VM (a task of 6 us on two
 * threads took 29 to 54 us a call, 14.5 us with polling), and tasks come
 * a few tens of microseconds apart when a program renders frame after
 * frame (or a large image posts the warp rows after the compositing
 * bands); the poster's wait for the parts is as short.  Every poll takes the pool's mutex, so
 * the shared state is only ever read under it (and a thread checker sees
 * no unordered access).  A worker burns at most this long after a task. */
#define VP_SPIN_US 150

static inline void spin_pause(void)
{
#if defined(__SSE2__)
    _mm_pause();
#endif
}

/* With mu held: while waiting(obj, arg) holds, for at most VP_SPIN_US,
 * lets go of mu for a pause and takes it again.  Returns with mu held;
 * the caller then sleeps on its condition if need be.  (The pool's
 * threads and the barrier below poll so.) */
static void poll_while(pthread_mutex_t *mu,
                       int (*waiting)(const void *, const unsigned long *),
                       const void *obj, const unsigned long *arg)
{
    long long t0;
    if (!waiting(obj, arg))
        return;
    t0 = vp_now_us();
    do {
        pthread_mutex_unlock(mu);
        spin_pause();
        pthread_mutex_lock(mu);
    } while (waiting(obj, arg) && vp_now_us() - t0 < VP_SPIN_US);
}

/* vp_parallel_all's start gate: threads wait until all exist */
typedef struct {
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int state;                  /* 0 wait, 1 run, -1 give up */
} vpGate;

typedef struct {
    vpTaskFunc fn;
    void *arg;
    int index, count;
    vpGate *gate;
} vpTaskPart;

static void *run_gated(void *p)
{
    vpTaskPart *t = p;
    int state;
    pthread_mutex_lock(&t->gate->mu);
    while (t->gate->state == 0)
        pthread_cond_wait(&t->gate->cv, &t->gate->mu);
    state = t->gate->state;
    pthread_mutex_unlock(&t->gate->mu);
    if (state > 0)
        t->fn(t->arg, t->index, t->count);
    return NULL;
}

static void open_gate(vpGate *g, int state)
{
    pthread_mutex_lock(&g->mu);
    g->state = state;
    pthread_cond_broadcast(&g->cv);
    pthread_mutex_unlock(&g->mu);
}

int vp_parallel_all(int count, vpTaskFunc fn, void *arg)
{
    pthread_t tid[VP_MAX_THREADS];
    vpTaskPart part[VP_MAX_THREADS];
    vpGate gate;
    int i, made;

    if (count < 2 || count > VP_MAX_THREADS)
        return -1;
    if (pthread_mutex_init(&gate.mu, NULL) != 0)
        return -1;
    if (pthread_cond_init(&gate.cv, NULL) != 0) {
        pthread_mutex_destroy(&gate.mu);
        return -1;
    }
    gate.state = 0;
    for (made = 1; made < count; made++) {
        part[made].fn = fn;
        part[made].arg = arg;
        part[made].index = made;
        part[made].count = count;
        part[made].gate = &gate;
        if (pthread_create(&tid[made], NULL, run_gated, &part[made]) != 0)
            break;
    }
    open_gate(&gate, made == count ? 1 : -1);
    if (made == count)
        fn(arg, 0, count);
    for (i = 1; i < made; i++)
        pthread_join(tid[i], NULL);
    pthread_cond_destroy(&gate.cv);
    pthread_mutex_destroy(&gate.mu);
    return made == count ? 0 : -1;
}

void vp_parallel(int count, vpTaskFunc fn, void *arg)
{
    int i;
    if (count > VP_MAX_THREADS)
        count = VP_MAX_THREADS;
    if (count > 1 && vp_parallel_all(count, fn, arg) == 0)
        return;
    /* one part, or threads could not be had: the same parts, here */
    if (count < 1)
        count = 1;
    for (i = 0; i < count; i++)
        fn(arg, i, count);
}

/* ---- a barrier that polls before it sleeps ---- */

/* The stereo bands meet at a barrier each time a target's row offset
 * changes: up to 61 times a pair (LEFT+LINEAR, brainsmall yaw 300), and
 * the bands arrive microseconds apart.  pthread_barrier_wait puts the
 * first one to sleep, and waking it cost more than the bands saved: on
 * 2 threads both waited 550-600 us of a 1.34 ms pass, slower than one
 * thread.  This one polls, as the pool does, for at most VP_SPIN_US,
 * taking its mutex at every poll so that a thread checker sees every
 * access ordered; then it sleeps on its condition. */
int vp_barrier_init(vpBarrier *b, int count)
{
    if (pthread_mutex_init(&b->mu, NULL) != 0)
        return -1;
    if (pthread_cond_init(&b->cv, NULL) != 0) {
        pthread_mutex_destroy(&b->mu);
        return -1;
    }
    b->count = count;
    b->arrived = 0;
    b->gen = 0;
    return 0;
}

/* (b->mu held) the others have not all arrived in generation *g */
static int same_gen(const void *barrier, const unsigned long *g)
{
    const vpBarrier *b = barrier;
    return b->gen == *g;
}

void vp_barrier_wait(vpBarrier *b)
{
    unsigned long g;
    pthread_mutex_lock(&b->mu);
    g = b->gen;
    if (++b->arrived == b->count) {
        b->arrived = 0;
        b->gen++;
        pthread_cond_broadcast(&b->cv);
        pthread_mutex_unlock(&b->mu);
        return;
    }
    poll_while(&b->mu, same_gen, b, &g);
    while (b->gen == g)
        pthread_cond_wait(&b->cv, &b->mu);
    pthread_mutex_unlock(&b->mu);
}

void vp_barrier_destroy(vpBarrier *b)
{
    pthread_cond_destroy(&b->cv);
    pthread_mutex_destroy(&b->mu);
}

/* ---- the context's own threads ---- */

typedef struct {
    struct vpPool *pool;
    int index;                  /* the part it runs, 1..count-1 */
} vpWorker;

struct vpPool {
    pthread_mutex_t mu;
    pthread_cond_t work, done;
    pthread_t tid[VP_MAX_THREADS];
    vpWorker w[VP_MAX_THREADS];
    int nworkers;               /* threads running: parts 1..nworkers */
    unsigned long gen;          /* tasks posted */
    vpTaskFunc fn;
    void *arg;
    int count, remaining, quit;
    pid_t pid;                  /* a forked child has none of the threads */
};

/* The conditions polled for (P->mu held): a worker waits for a task newer
 * than the one it has seen, the poster for the other parts. */
static int no_task(const void *pool, const unsigned long *seen)
{
    const struct vpPool *P = pool;
    return !P->quit && P->gen == *seen;
}

static int parts_left(const void *pool, const unsigned long *unused)
{
    const struct vpPool *P = pool;
    (void)unused;
    return P->remaining > 0;
}

static void *pool_worker(void *p)
{
    vpWorker *w = p;
    struct vpPool *P = w->pool;
    unsigned long seen = 0;
    pthread_mutex_lock(&P->mu);
    for (;;) {
        poll_while(&P->mu, no_task, P, &seen);
        while (!P->quit && P->gen == seen)
            pthread_cond_wait(&P->work, &P->mu);
        if (P->quit)
            break;
        /* the poster waits for every part below count, so no task of
         * those is missed; a later task may be the first one seen */
        seen = P->gen;
        if (w->index < P->count) {
            const vpTaskFunc fn = P->fn;
            void *const arg = P->arg;
            const int count = P->count;
            pthread_mutex_unlock(&P->mu);
            fn(arg, w->index, count);
            pthread_mutex_lock(&P->mu);
            if (--P->remaining == 0)
                pthread_cond_signal(&P->done);
        }
    }
    pthread_mutex_unlock(&P->mu);
    return NULL;
}

static struct vpPool *pool_get(vpContext *vpc)
{
    struct vpPool *P = vpc->pool, *old = NULL;
    if (P != NULL && P->pid != getpid()) {
        /* forked: the threads are the parent's; start afresh (the old
         * mutex may be held by a thread that does not exist here).  The
         * old block goes after the new one is had, so that the new one's
         * mutex and conditions are not at the old one's addresses (where
         * a thread checker still sees the parent's threads waiting). */
        old = P;
        vpc->pool = P = NULL;
    }
    if (P != NULL)
        return P;
    P = vp_alloc(vpc, sizeof(*P), "thread pool");
    vp_free(vpc, old);
    if (P == NULL)
        return NULL;
    memset(P, 0, sizeof(*P));
    if (pthread_mutex_init(&P->mu, NULL) != 0) {
        vp_free(vpc, P);
        return NULL;
    }
    if (pthread_cond_init(&P->work, NULL) != 0) {
        pthread_mutex_destroy(&P->mu);
        vp_free(vpc, P);
        return NULL;
    }
    if (pthread_cond_init(&P->done, NULL) != 0) {
        pthread_cond_destroy(&P->work);
        pthread_mutex_destroy(&P->mu);
        vp_free(vpc, P);
        return NULL;
    }
    P->pid = getpid();
    vpc->pool = P;
    return P;
}

/* Runs parts 0..count-1 at once, part 0 here; 0 when done, -1 when the
 * threads could not all be had (nothing ran). */
static int pool_run(vpContext *vpc, int count, vpTaskFunc fn, void *arg)
{
    struct vpPool *P;
    if (vpc == NULL || count < 2 || count > VP_MAX_THREADS ||
        (P = pool_get(vpc)) == NULL)
        return -1;
    /* workers are only added between tasks, so none is busy now */
    while (P->nworkers < count - 1) {
        vpWorker *w = &P->w[P->nworkers];
        w->pool = P;
        w->index = P->nworkers + 1;
        if (pthread_create(&P->tid[P->nworkers], NULL, pool_worker, w) != 0)
            return -1;
        P->nworkers++;
    }
    pthread_mutex_lock(&P->mu);
    P->fn = fn;
    P->arg = arg;
    P->count = count;
    P->remaining = count - 1;
    P->gen++;
    pthread_cond_broadcast(&P->work);
    pthread_mutex_unlock(&P->mu);
    fn(arg, 0, count);
    pthread_mutex_lock(&P->mu);
    poll_while(&P->mu, parts_left, P, NULL);
    while (P->remaining > 0)
        pthread_cond_wait(&P->done, &P->mu);
    pthread_mutex_unlock(&P->mu);
    return 0;
}

void vp_pool_destroy(vpContext *vpc)
{
    struct vpPool *P = vpc->pool;
    int i;
    if (P == NULL)
        return;
    if (P->pid == getpid()) {
        pthread_mutex_lock(&P->mu);
        P->quit = 1;
        pthread_cond_broadcast(&P->work);
        pthread_mutex_unlock(&P->mu);
        for (i = 0; i < P->nworkers; i++)
            pthread_join(P->tid[i], NULL);
        pthread_cond_destroy(&P->done);
        pthread_cond_destroy(&P->work);
        pthread_mutex_destroy(&P->mu);
    }
    vp_free(vpc, P);
    vpc->pool = NULL;
}

int vp_parallel_pool_all(vpContext *vpc, int count, vpTaskFunc fn, void *arg)
{
    if (pool_run(vpc, count, fn, arg) == 0)
        return 0;
    return vp_parallel_all(count, fn, arg);
}

void vp_parallel_pool(vpContext *vpc, int count, vpTaskFunc fn, void *arg)
{
    if (count > VP_MAX_THREADS)
        count = VP_MAX_THREADS;
    if (count > 1 && pool_run(vpc, count, fn, arg) == 0)
        return;
    vp_parallel(count, fn, arg);
}
