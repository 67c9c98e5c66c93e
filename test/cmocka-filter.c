/* test/cmocka-filter.c: an LD_PRELOAD shim that runs only some of the
 * tests of a CMocka test program, chosen from outside the program.
 *
 *   VP_TEST_FILTER='test_render:test_kernel_* test_soak:test_threads'
 *
 * Words are PROGRAM:PATTERN (fnmatch); a program runs the tests that match
 * one of its patterns, and all of its tests if no word names it.  .ci/run
 * uses it to keep helgrind on the tests that start threads: under helgrind
 * the single-threaded tests cost minutes and cannot race.  CMocka 1.1.5
 * has cmocka_set_test_filter, but only for one pattern, set by the
 * program itself, and no environment variable for it.
 *
 *   VP_TEST_ORDER=reverse
 *
 * runs the tests (those the filter keeps) last first, to show that no
 * test depends on what an earlier one left behind (test/test_order.sh,
 * "make check-order").  Any other value, or none, keeps the order.
 *
 * Build: cc -shared -fPIC -o cmocka-filter.so test/cmocka-filter.c */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fnmatch.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

typedef int (*run_fn)(const char *, const struct CMUnitTest *const,
                      const size_t, CMFixtureFunction, CMFixtureFunction);

/* Does word (PROGRAM:PATTERN, len bytes) name this program, and does the
 * pattern match test name? *named is set when the program part matches. */
static int word_matches(const char *word, size_t len, const char *prog,
                        const char *name, int *named)
{
    char buf[512];
    const char *colon;
    if (len >= sizeof buf)
        return 0;
    memcpy(buf, word, len);
    buf[len] = '\0';
    colon = strchr(buf, ':');
    if (colon == NULL)
        return 0;
    buf[colon - buf] = '\0';
    if (strcmp(buf, prog) != 0)
        return 0;
    *named = 1;
    return fnmatch(colon + 1, name, 0) == 0;
}

int _cmocka_run_group_tests(const char *group_name,
                            const struct CMUnitTest *const tests,
                            const size_t num_tests,
                            CMFixtureFunction group_setup,
                            CMFixtureFunction group_teardown)
{
    run_fn real = (run_fn)(uintptr_t)dlsym(RTLD_NEXT,
                                           "_cmocka_run_group_tests");
    const char *filter = getenv("VP_TEST_FILTER");
    const char *prog = program_invocation_short_name;
    struct CMUnitTest *keep;
    size_t i, n = 0;
    int named = 0, rc;

    if (real == NULL) {
        fprintf(stderr, "cmocka-filter: no _cmocka_run_group_tests\n");
        return 1;
    }
    /* libtool wrappers run lt-NAME */
    if (strncmp(prog, "lt-", 3) == 0)
        prog += 3;
    const char *order = getenv("VP_TEST_ORDER");
    const int reverse = order != NULL && strcmp(order, "reverse") == 0;

    if ((filter == NULL || *filter == '\0') && !reverse)
        return real(group_name, tests, num_tests, group_setup,
                    group_teardown);
    keep = malloc((num_tests ? num_tests : 1) * sizeof *keep);
    if (keep == NULL)
        return 1;
    for (i = 0; i < num_tests; i++) {
        const char *w = filter != NULL ? filter : "";
        int hit = 0;
        while (*w != '\0' && !hit) {
            size_t len = strcspn(w, " \t\n");
            if (len > 0)
                hit = word_matches(w, len, prog, tests[i].name, &named);
            w += len;
            w += strspn(w, " \t\n");
        }
        if (hit)
            keep[n++] = tests[i];
    }
    if (!named) {
        memcpy(keep, tests, num_tests * sizeof *keep);
        n = num_tests;
    }
    if (reverse)
        for (i = 0; i < n / 2; i++) {
            struct CMUnitTest t = keep[i];
            keep[i] = keep[n - 1 - i];
            keep[n - 1 - i] = t;
        }
    rc = real(group_name, keep, n, group_setup, group_teardown);
    free(keep);
    return rc;
}
