/*
 * threads.c: run a task split into parts on POSIX threads.
 *
 * Threads are created per call and joined before it returns: a render is
 * milliseconds long and thread creation microseconds, and nothing is left
 * running between calls, so contexts stay independent and a program that
 * never sets VP_NUM_THREADS never creates a thread.  If a thread cannot be
 * created its part runs on the calling thread: the result is the same,
 * only slower, because every part writes disjoint data and the split does
 * not depend on how many threads actually ran.
 */
#include <pthread.h>
#include "vp_internal.h"

typedef struct {
    vpTaskFunc fn;
    void *arg;
    int index, count;
} vpTaskPart;

static void *run_part(void *p)
{
    vpTaskPart *t = p;
    t->fn(t->arg, t->index, t->count);
    return NULL;
}

void vp_parallel(int count, vpTaskFunc fn, void *arg)
{
    pthread_t tid[VP_MAX_THREADS];
    vpTaskPart part[VP_MAX_THREADS];
    int started[VP_MAX_THREADS];
    int i;

    if (count > VP_MAX_THREADS)
        count = VP_MAX_THREADS;
    if (count <= 1) {
        fn(arg, 0, 1);
        return;
    }
    for (i = 1; i < count; i++) {
        part[i].fn = fn;
        part[i].arg = arg;
        part[i].index = i;
        part[i].count = count;
        started[i] = pthread_create(&tid[i], NULL, run_part, &part[i]) == 0;
    }
    fn(arg, 0, count);
    for (i = 1; i < count; i++) {
        if (started[i])
            pthread_join(tid[i], NULL);
        else
            fn(arg, i, count);
    }
}
