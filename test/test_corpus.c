/*
 * test_corpus.c: replays the seed corpus test/corpus/ in "make check"
 * through the same code the fuzz targets run (test/fuzz/fuzz_*.c are
 * included here): .rv through vpLoadRawVolume, .cv through
 * vpLoadClassifiedVolume, .vpc through vpLoadContext, .oct through
 * vpLoadMinMaxOctree, .den through the example programs' den_load,
 * .pgm through the tests' tu_read_pgm_stream and .rnd through the
 * fuzzed-parameter pipeline.  (The .img seeds of fuzz_image need
 * OpenImageIO: test/test_vp_image.c replays them.)
 *
 * For every file: no crash; every result VP_OK or a VolPack error code,
 * recorded in the context; a refused file leaves the context as it was;
 * an accepted one renders and survives a store/load round trip; and no
 * memory is leaked (every block the library allocates through the
 * context's logging callbacks is freed again; the valgrind and
 * LeakSanitizer runs of CI check the rest).
 */
#define FZ_FAIL(what) fz_fail_((what), __FILE__, __LINE__)
static void fz_fail_(const char *what, const char *file, int line);

#define FUZZ_NAME fuzz_rv_one
#include "fuzz/fuzz_rv.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_cv_one
#include "fuzz/fuzz_cv.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_vpc_one
#include "fuzz/fuzz_vpc.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_render_one
#include "fuzz/fuzz_render.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_oct_one
#include "fuzz/fuzz_oct.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_den_one
#include "fuzz/fuzz_den.c"
#undef FUZZ_NAME
#define FUZZ_NAME fuzz_pgm_one
#include "fuzz/fuzz_pgm.c"
#undef FUZZ_NAME

#include <dirent.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
#include "testutil.h"

static const char *current;     /* the file being replayed */
static int failures;

static void fz_fail_(const char *what, const char *file, int line)
{
    print_error("%s: %s (%s:%d)\n", current ? current : "?", what, file,
                line);
    failures++;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The corpus files with this extension, sorted. */
static char **list(const char *ext, int *count)
{
    DIR *d = opendir(tu_corpus_dir());
    struct dirent *e;
    char **names = NULL;
    int n = 0, cap = 0;
    size_t el = strlen(ext);

    assert_non_null(d);
    while ((e = readdir(d)) != NULL) {
        size_t l = strlen(e->d_name);
        if (l <= el || strcmp(e->d_name + l - el, ext) != 0)
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            names = realloc(names, (size_t)cap * sizeof(*names));
            assert_non_null(names);
        }
        names[n++] = strdup(e->d_name);
    }
    closedir(d);
    if (n > 0)
        qsort(names, (size_t)n, sizeof(*names), by_name);
    *count = n;
    return names;
}

static unsigned char *read_file(const char *name, size_t *size)
{
    unsigned char *b = tu_read_file(tu_corpus_dir(), name, size);
    assert_non_null(b);
    return b;
}


typedef int (*replay_fn)(const uint8_t *, size_t);

static int replay(const char *ext, replay_fn fn)
{
    int n, i;
    char **names = list(ext, &n);
    for (i = 0; i < n; i++) {
        size_t size;
        unsigned char *b = read_file(names[i], &size);
        current = names[i];
        fn(b, size);
        free(b);
        current = NULL;
    }
    for (i = 0; i < n; i++)
        free(names[i]);
    free(names);
    return n;
}

static void run_kind(const char *ext, replay_fn fn)
{
    int n;
    failures = 0;
    n = replay(ext, fn);
    print_message("# corpus %s: %d files, %d broken invariants\n", ext, n,
                  failures);
    assert_true(n > 0);
    assert_int_equal(failures, 0);
}

static void test_rv(void **state) { (void)state; run_kind(".rv", fuzz_rv_one); }
static void test_cv(void **state) { (void)state; run_kind(".cv", fuzz_cv_one); }
static void test_vpc(void **state)
{
    (void)state;
    run_kind(".vpc", fuzz_vpc_one);
}
static void test_oct(void **state)
{
    (void)state;
    run_kind(".oct", fuzz_oct_one);
}
static void test_den(void **state)
{
    (void)state;
    run_kind(".den", fuzz_den_one);
}
static void test_pgm(void **state)
{
    (void)state;
    run_kind(".pgm", fuzz_pgm_one);
}
static void test_rnd(void **state)
{
    (void)state;
    run_kind(".rnd", fuzz_render_one);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rv),
        cmocka_unit_test(test_cv),
        cmocka_unit_test(test_vpc),
        cmocka_unit_test(test_oct),
        cmocka_unit_test(test_den),
        cmocka_unit_test(test_pgm),
        cmocka_unit_test(test_rnd),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
