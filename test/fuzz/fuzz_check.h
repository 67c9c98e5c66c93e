/*
 * fuzz_check.h: how a fuzz target reports a broken invariant, FZ_FAIL(what)
 * and FZ_CHECK(cond, what).  By default it prints and aborts (libFuzzer
 * then saves the input); the tests that replay the seed corpus
 * (test/test_corpus.c, test/test_vp_image.c) define FZ_FAIL first to
 * count failures instead.  Shared by fuzz_common.h and by fuzz_image.c,
 * which has nothing to do with libvolpack.
 */
#ifndef VP_FUZZ_CHECK_H
#define VP_FUZZ_CHECK_H

#include <stdio.h>
#include <stdlib.h>

#ifndef FZ_FAIL
#define FZ_FAIL(what)                                                      \
    do {                                                                   \
        fprintf(stderr, "fuzz invariant broken: %s (%s:%d)\n", (what),     \
                __FILE__, __LINE__);                                       \
        abort();                                                           \
    } while (0)
#endif

#define FZ_CHECK(cond, what) do { if (!(cond)) FZ_FAIL(what); } while (0)

#endif /* VP_FUZZ_CHECK_H */
