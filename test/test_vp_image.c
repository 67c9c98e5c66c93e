/*
 * test_vp_image.c: the example programs' image reader and writer
 * (examples/vp_image.cpp over OpenImageIO; built only with OpenImageIO).
 *
 *  - the image seeds test/corpus/img-*.img replayed through the code of
 *    the fuzz target test/fuzz/fuzz_image.c (included here), with its
 *    invariants, and the images written by vp_image_write must read back
 *    while the absurd, junk and empty ones must be refused;
 *  - write/read round trips for 1 to 4 channels, with and without a
 *    stride, and without an extension (PNG);
 *  - the gray conversion against values worked out by hand;
 *  - an image of more than 4 channels gives its first 4;
 *  - missing, empty and junk files; a 30-byte PGM claiming 100000 x 100000
 *    pixels is refused by the size check, before any allocation;
 *  - NULL arguments, bad sizes and strides, errlen 0 and 1.
 *
 * Needs no shared data: every file is made here or in test/corpus/.
 */
#define FZ_FAIL(what) fz_fail_((what), __FILE__, __LINE__)
static void fz_fail_(const char *what, const char *file, int line);

#define FUZZ_NAME fuzz_image_one
#include "fuzz/fuzz_image.c"
#undef FUZZ_NAME

#include <dirent.h>
#include <limits.h>
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <cmocka.h>
#include "testutil.h"

static const char *current;     /* the seed being replayed */
static int failures;
static char dir[4096];          /* this run's files */

static void fz_fail_(const char *what, const char *file, int line)
{
    print_error("%s: %s (%s:%d)\n", current ? current : "?", what, file,
                line);
    failures++;
}

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof(dir), "%s/vp_image.XXXXXX", tu_outdir());
    return mkdtemp(dir) == NULL ? -1 : 0;
}

static int teardown(void **state)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    char path[4400];
    (void)state;
    if (d != NULL) {
        while ((e = readdir(d)) != NULL) {
            if (e->d_name[0] == '.')
                continue;
            snprintf(path, sizeof(path), "%s/%s", dir, e->d_name);
            unlink(path);
        }
        closedir(d);
    }
    rmdir(dir);
    return 0;
}

static const char *in_dir(const char *name)
{
    static char path[4400];
    snprintf(path, sizeof(path), "%s/%s", dir, name);
    return path;
}

static void put_file(const char *name, const void *bytes, size_t n)
{
    FILE *f = fopen(in_dir(name), "wb");
    assert_non_null(f);
    if (n > 0)
        assert_int_equal(fwrite(bytes, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static unsigned char *read_seed(const char *name, size_t *size)
{
    unsigned char *b = tu_read_file(tu_corpus_dir(), name, size);
    assert_non_null(b);
    return b;
}

/* A seed's file under its own extension; vp_image_read's result. */
static int read_seed_image(const unsigned char *b, size_t size, int *nc)
{
    char name[64];
    unsigned char *px = NULL;
    int w, h, r;
    assert_true(size >= 1);
    snprintf(name, sizeof(name), "seed%s", fz_image_ext[b[0] & 31]);
    put_file(name, b + 1, size - 1);
    r = vp_image_read(in_dir(name), &px, &w, &h, nc, NULL, 0);
    free(px);
    unlink(in_dir(name));
    return r;
}

static int contains(const char *s, const char *word)
{
    return strstr(s, word) != NULL;
}

static void test_corpus_images(void **state)
{
    DIR *d = opendir(tu_corpus_dir());
    struct dirent *e;
    int n = 0, accepted = 0, refused = 0;
    (void)state;
    assert_non_null(d);
    failures = 0;
    while ((e = readdir(d)) != NULL) {
        size_t l = strlen(e->d_name), size;
        unsigned char *b;
        int r, nc = 0;
        if (l <= 4 || strcmp(e->d_name + l - 4, ".img") != 0)
            continue;
        b = read_seed(e->d_name, &size);
        current = e->d_name;
        fuzz_image_one(b, size);
        current = NULL;
        n++;
        /* what each kind of seed must give (the cut ones may go either
         * way: some decoders fill in what is missing; so may maxval 0,
         * which OpenImageIO reads as all white, and the JPEG 2000 one:
         * OpenImageIO 2.4.7's writer stored only its header boxes) */
        if (size == 0)
            continue;
        r = read_seed_image(b, size, &nc);
        if (contains(e->d_name, "huge") || contains(e->d_name, "limit") ||
            contains(e->d_name, "int-max") || contains(e->d_name, "junk") ||
            contains(e->d_name, "empty")) {
            if (r != -1)
                print_error("%s: accepted\n", e->d_name);
            assert_int_equal(r, -1);
            refused++;
        } else if (!contains(e->d_name, "cut") &&
                   !contains(e->d_name, "jp2")) {
            if (r != 0)
                print_error("%s: refused\n", e->d_name);
            assert_int_equal(r, 0);
            assert_true(nc >= 1 && nc <= 4);
            accepted++;
        }
        free(b);
    }
    closedir(d);
    print_message("# corpus .img: %d files (%d must read, %d must not), %d "
                  "broken invariants\n", n, accepted, refused, failures);
    assert_true(n > 0 && accepted > 0 && refused > 0);
    assert_int_equal(failures, 0);
}

/* pixels of w x h x nc with rows stride bytes apart; the gaps hold 0xEE */
static unsigned char *pattern(int w, int h, int nc, int stride)
{
    unsigned char *p = malloc((size_t)stride * h);
    assert_non_null(p);
    memset(p, 0xee, (size_t)stride * h);
    for (int y = 0; y < h; y++)
        for (int i = 0; i < w * nc; i++)
            p[(size_t)y * stride + i] = (unsigned char)(y * 71 + i * 23 + 5);
    return p;
}

static void round_trip(const char *name, int w, int h, int nc, int stride)
{
    char err[256];
    unsigned char *src = pattern(w, h, nc, stride ? stride : w * nc), *px;
    int rw = -1, rh = -1, rc = -1;
    assert_int_equal(vp_image_write(in_dir(name), w, h, nc, src, stride, err,
                                    (int)sizeof(err)), 0);
    assert_int_equal(vp_image_read(in_dir(name), &px, &rw, &rh, &rc, err,
                                   (int)sizeof(err)), 0);
    assert_int_equal(rw, w);
    assert_int_equal(rh, h);
    assert_int_equal(rc, nc);
    for (int y = 0; y < h; y++)
        assert_memory_equal(px + (size_t)y * w * nc,
                            src + (size_t)y * (stride ? stride : w * nc),
                            (size_t)w * nc);
    free(px);
    free(src);
}

static void test_round_trip(void **state)
{
    (void)state;
    for (int nc = 1; nc <= 4; nc++) {
        char name[32];
        snprintf(name, sizeof(name), "rt%d.png", nc);
        round_trip(name, 7, 5, nc, 0);
        /* rows 3 bytes longer than the pixels */
        snprintf(name, sizeof(name), "rt%d-stride.png", nc);
        round_trip(name, 7, 5, nc, 7 * nc + 3);
        snprintf(name, sizeof(name), "rt%d.tif", nc);
        round_trip(name, 3, 4, nc, 0);
    }
    round_trip("rt.pgm", 6, 2, 1, 9);
    round_trip("rt.ppm", 6, 2, 3, 0);
    round_trip("rt1x1.png", 1, 1, 1, 0);
}

/* A name without an extension is written as PNG, and read back by its
 * contents. */
static void test_no_extension(void **state)
{
    unsigned char head[8];
    FILE *f;
    (void)state;
    round_trip("noext", 4, 4, 3, 0);
    f = fopen(in_dir("noext"), "rb");
    assert_non_null(f);
    assert_int_equal(fread(head, 1, 8, f), 8);
    fclose(f);
    assert_memory_equal(head, "\x89PNG\r\n\x1a\n", 8);
}

static void test_gray(void **state)
{
    /* RGB pixels and their luma 0.299 R + 0.587 G + 0.114 B, worked out by
     * hand and rounded to nearest, halves up:
     *   (255,0,0) 76.245 -> 76      (0,255,0) 149.685 -> 150
     *   (0,0,255) 29.07 -> 29       (255,255,255) 255
     *   (10,20,30) 18.15 -> 18      (1,123,0) 72.5 -> 73
     *   (200,100,50) 59.8 + 58.7 + 5.7 = 124.2 -> 124
     *   (0,0,0) 0 */
    static const unsigned char rgb[8][3] = {
        { 255, 0, 0 }, { 0, 255, 0 },  { 0, 0, 255 },    { 255, 255, 255 },
        { 10, 20, 30 }, { 1, 123, 0 }, { 200, 100, 50 }, { 0, 0, 0 },
    };
    static const unsigned char luma[8] = { 76, 150, 29, 255, 18, 73, 124, 0 };
    unsigned char rgba[8 * 4], ga[8 * 2], g1[8], *px;
    char err[256];
    int w, h;
    (void)state;
    for (int i = 0; i < 8; i++) {
        memcpy(rgba + 4 * i, rgb[i], 3);
        rgba[4 * i + 3] = (unsigned char)(i * 30);   /* alpha: ignored */
        ga[2 * i] = (unsigned char)(i * 31 + 1);
        ga[2 * i + 1] = (unsigned char)(255 - i);
        g1[i] = (unsigned char)(i * 17);
    }
    /* 3 channels (rows 2 bytes apart more than needed) */
    {
        unsigned char s[2 * 14];
        memset(s, 0x55, sizeof(s));
        for (int i = 0; i < 8; i++)
            memcpy(s + (i / 4) * 14 + (i % 4) * 3, rgb[i], 3);
        assert_int_equal(vp_image_write(in_dir("g3.png"), 4, 2, 3, s, 14,
                                        err, (int)sizeof(err)), 0);
    }
    assert_int_equal(vp_image_read_gray(in_dir("g3.png"), &px, &w, &h, err,
                                        (int)sizeof(err)), 0);
    assert_int_equal(w, 4);
    assert_int_equal(h, 2);
    assert_memory_equal(px, luma, 8);
    free(px);
    /* 4 channels: the same luma, alpha left out */
    assert_int_equal(vp_image_write(in_dir("g4.png"), 4, 2, 4, rgba, 0, err,
                                    (int)sizeof(err)), 0);
    assert_int_equal(vp_image_read_gray(in_dir("g4.png"), &px, &w, &h, err,
                                        (int)sizeof(err)), 0);
    assert_memory_equal(px, luma, 8);
    free(px);
    /* 2 channels: channel 0 */
    assert_int_equal(vp_image_write(in_dir("g2.png"), 8, 1, 2, ga, 0, err,
                                    (int)sizeof(err)), 0);
    assert_int_equal(vp_image_read_gray(in_dir("g2.png"), &px, &w, &h, err,
                                        (int)sizeof(err)), 0);
    assert_int_equal(w, 8);
    assert_int_equal(h, 1);
    for (int i = 0; i < 8; i++)
        assert_int_equal(px[i], ga[2 * i]);
    free(px);
    /* 1 channel: as it is */
    assert_int_equal(vp_image_write(in_dir("g1.pgm"), 2, 4, 1, g1, 0, err,
                                    (int)sizeof(err)), 0);
    assert_int_equal(vp_image_read_gray(in_dir("g1.pgm"), &px, &w, &h, err,
                                        (int)sizeof(err)), 0);
    assert_int_equal(w, 2);
    assert_int_equal(h, 4);
    assert_memory_equal(px, g1, 8);
    free(px);
}

/* The 5-channel TIFF seed (RGB and two extra samples, made by
 * build.sh seeds): its first 4 channels. */
static void test_five_channels(void **state)
{
    size_t size;
    unsigned char *b = read_seed("img-tiff-5-channels.img", &size), *px;
    unsigned char *t;
    int w = 0, h = 0, nc = 0;
    char err[256];
    (void)state;
    put_file("five.tif", b + 1, size - 1);
    assert_int_equal(vp_image_read(in_dir("five.tif"), &px, &w, &h, &nc, err,
                                   (int)sizeof(err)), 0);
    assert_int_equal(w, 2);
    assert_int_equal(h, 2);
    assert_int_equal(nc, 4);
    /* the strip is the last 20 bytes: 4 pixels of 5 samples */
    t = b + size - 20;
    for (int i = 0; i < 4; i++)
        assert_memory_equal(px + 4 * i, t + 5 * i, 4);
    free(px);
    free(b);
}

static void expect_refused(const char *path, const char *word)
{
    char err[256];
    unsigned char *px = (unsigned char *)err;
    int w = -7, h = -7, nc = -7;
    assert_int_equal(vp_image_read(path, &px, &w, &h, &nc, err,
                                   (int)sizeof(err)), -1);
    assert_null(px);
    assert_true(w == -7 && h == -7 && nc == -7);
    assert_true(err[0] != '\0' && strlen(err) < sizeof(err));
    if (word != NULL && strstr(err, word) == NULL) {
        print_error("%s: \"%s\" has no \"%s\"\n", path, err, word);
        fail();
    }
    px = (unsigned char *)err;
    assert_int_equal(vp_image_read_gray(path, &px, &w, &h, err,
                                        (int)sizeof(err)), -1);
    assert_null(px);
    assert_true(w == -7 && h == -7);
    assert_true(err[0] != '\0');
}

static void test_bad_files(void **state)
{
    static const char junk[] = "junk\0junk\377\376 not an image";
    static const char p7[] = "P7 junk junk junk junk junk junk junk";
    (void)state;
    expect_refused(in_dir("missing.png"), NULL);
    expect_refused(in_dir("missing"), NULL);
    put_file("empty.png", "", 0);
    expect_refused(in_dir("empty.png"), NULL);
    put_file("empty", "", 0);
    expect_refused(in_dir("empty"), NULL);
    put_file("junk.png", junk, sizeof(junk) - 1);
    expect_refused(in_dir("junk.png"), NULL);
    put_file("junk", p7, sizeof(p7) - 1);
    expect_refused(in_dir("junk"), NULL);
    expect_refused(dir, NULL);          /* a folder */
}

/* 31 bytes claiming 10^10 pixels: refused by the size check, whose
 * message names the limit (an attempt to allocate would say "out of
 * memory" or fail reading). */
static void test_huge_claim(void **state)
{
    static const char pgm[] = "P5\n100000 100000\n255\n\1\2\3\4\5\6\7\10\11";
    static const char over[] = "P6\n16384 16385\n255\n\1\2\3";
    (void)state;
    put_file("huge.pgm", pgm, sizeof(pgm) - 1);
    expect_refused(in_dir("huge.pgm"), "too large");
    put_file("huge", pgm, sizeof(pgm) - 1);
    expect_refused(in_dir("huge"), "too large");
    /* one row over VP_IMAGE_MAX_PIXELS */
    put_file("over.ppm", over, sizeof(over) - 1);
    expect_refused(in_dir("over.ppm"), "too large");
}

static void test_null_arguments(void **state)
{
    char err[256];
    unsigned char *px = (unsigned char *)err, one[16] = { 0 };
    int w = -7, h = -7, nc = -7;
    (void)state;
    round_trip("ok.png", 2, 2, 1, 0);
    assert_int_equal(vp_image_read(NULL, &px, &w, &h, &nc, err, 256), -1);
    assert_null(px);
    assert_non_null(strstr(err, "bad arguments"));
    assert_int_equal(vp_image_read(in_dir("ok.png"), NULL, &w, &h, &nc, err,
                                   256), -1);
    assert_int_equal(vp_image_read(in_dir("ok.png"), &px, NULL, &h, &nc, err,
                                   256), -1);
    assert_int_equal(vp_image_read(in_dir("ok.png"), &px, &w, NULL, &nc, err,
                                   256), -1);
    assert_int_equal(vp_image_read(in_dir("ok.png"), &px, &w, &h, NULL, err,
                                   256), -1);
    assert_true(w == -7 && h == -7 && nc == -7);
    assert_int_equal(vp_image_read_gray(NULL, &px, &w, &h, err, 256), -1);
    assert_int_equal(vp_image_read_gray(in_dir("ok.png"), NULL, &w, &h, err,
                                        256), -1);
    assert_int_equal(vp_image_read_gray(in_dir("ok.png"), &px, NULL, &h, err,
                                        256), -1);
    assert_int_equal(vp_image_read_gray(in_dir("ok.png"), &px, &w, NULL, err,
                                        256), -1);
    assert_true(w == -7 && h == -7);

    /* the writer: nothing written for bad arguments; the sizes are refused
     * before the pixels are read (one[] is far too small for them) */
    assert_int_equal(vp_image_write(NULL, 2, 2, 1, one, 0, err, 256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, 2, 1, NULL, 0, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 0, 2, 1, one, 0, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, -1, 1, one, 0, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, 2, 0, one, 0, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, 2, 5, one, 0, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, 2, 3, one, 5, err,
                                    256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 2, 2, 1, one, -4, err,
                                    256), -1);
    /* w * channels overflows int; w * h over the limit */
    assert_int_equal(vp_image_write(in_dir("w.png"), INT_MAX, 1, 4, one,
                                    16, err, 256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), 16384, 16385, 1, one,
                                    0, err, 256), -1);
    assert_int_equal(vp_image_write(in_dir("w.png"), INT_MAX, INT_MAX, 1,
                                    one, 0, err, 256), -1);
    assert_non_null(strstr(err, "bad arguments"));
    assert_false(tu_file_exists(in_dir("w.png")));
}

static void test_errlen(void **state)
{
    char err[16];
    unsigned char *px = NULL;
    int w, h, nc;
    (void)state;
    /* errlen 0 and a NULL buffer: nothing written */
    memset(err, 'x', sizeof(err));
    assert_int_equal(vp_image_read(in_dir("none.png"), &px, &w, &h, &nc, err,
                                   0), -1);
    assert_int_equal(vp_image_read_gray(in_dir("none.png"), &px, &w, &h, err,
                                        0), -1);
    assert_int_equal(vp_image_write(NULL, 1, 1, 1, NULL, 0, err, 0), -1);
    assert_int_equal(vp_image_read(in_dir("none.png"), &px, &w, &h, &nc, err,
                                   -5), -1);
    for (size_t i = 0; i < sizeof(err); i++)
        assert_int_equal(err[i], 'x');
    assert_int_equal(vp_image_read(in_dir("none.png"), &px, &w, &h, &nc,
                                   NULL, 100), -1);
    assert_int_equal(vp_image_write(NULL, 1, 1, 1, NULL, 0, NULL, 100), -1);
    /* errlen 1: just the terminator; 5: four bytes of the message */
    assert_int_equal(vp_image_read(in_dir("none.png"), &px, &w, &h, &nc, err,
                                   1), -1);
    assert_int_equal(err[0], '\0');
    assert_int_equal(err[1], 'x');
    memset(err, 'x', sizeof(err));
    assert_int_equal(vp_image_read(NULL, &px, &w, &h, &nc, err, 5), -1);
    assert_memory_equal(err, "vp_i", 5);
    assert_int_equal(err[5], 'x');
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corpus_images),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_no_extension),
        cmocka_unit_test(test_gray),
        cmocka_unit_test(test_five_channels),
        cmocka_unit_test(test_bad_files),
        cmocka_unit_test(test_huge_claim),
        cmocka_unit_test(test_null_arguments),
        cmocka_unit_test(test_errlen),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
