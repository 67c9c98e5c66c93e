/*
 * threads.c: run a task split into parts on POSIX threads.
 *
 * Threads are created per call and joined before it returns: a render is
 * milliseconds long and thread creation microseconds, and nothing is left
 * running between calls, so contexts stay independent and a program that
 * never sets VP_NUM_THREADS never creates a thread.  If the threads cannot
 * all be created, vp_parallel runs the parts one after another on the
 * calling thread: the result is the same, only slower, because every part
 * writes disjoint data and the split does not depend on how many threads
 * actually ran.
 */
#include <pthread.h>
#include "vp_internal.h"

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
