/*
 * fuzz_image.c: vp_image_read and vp_image_read_gray (examples/vp_image.cpp,
 * the example programs' image reader over OpenImageIO) on arbitrary files
 * (libFuzzer target).
 *
 * Byte 0 chooses the file's name and the error buffer: its low 5 bits one
 * of the extensions below (0: none, so OpenImageIO goes by the contents;
 * a wrong one makes it do the same after the named reader refuses), its
 * top 3 bits the length handed as errlen (NULL, 0, 1, 2, 5, 40, 200, 512).
 * The other bytes are the file.
 *
 * Invariants: each call returns 0 or -1.  On failure *pixels is NULL, the
 * sizes are left alone, and a message is written within errlen bytes and
 * terminated (non-empty when there is room), nothing past errlen.  On
 * success the sizes are positive with w * h <= VP_IMAGE_MAX_PIXELS, 1 to 4
 * channels, the block has exactly w * h * channels readable bytes
 * (exactly: under ASan malloc_usable_size is the requested size), and
 * vp_image_read_gray on the same file succeeds too, with the same size
 * and, pixel by pixel, channel 0 or the Rec. 601 luma of what
 * vp_image_read gave (the same invariants on its block and message).
 * ASan/UBSan/LSan see the rest; OpenImageIO and its codecs are not
 * instrumented, so only crashes, hangs and leaks show there.
 */
#define _GNU_SOURCE
#include <malloc.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "vp_image.h"

#include "fuzz_check.h"

/* Reads every byte of [p, p+n): a short block faults here. */
static unsigned fz_image_touch(const unsigned char *p, size_t n)
{
    const volatile unsigned char *b = p;
    unsigned s = 0;
    for (size_t i = 0; i < n; i++)
        s += b[i];
    return s;
}

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

#if defined(__SANITIZE_ADDRESS__)
#define FZ_EXACT_USABLE_SIZE 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define FZ_EXACT_USABLE_SIZE 1
#endif
#endif

/* LeakSanitizer: not the blocks OpenImageIO leaks itself.  Its PNG
 * reader (2.4.7) leaks an error string on every cut file: PngReadCallback
 * copies geterror() into a string, then png_error longjmps past its
 * destructor.  ASan's fast unwinder stops in the uninstrumented library,
 * so such a stack is just operator new and libstdc++'s string assign;
 * frames of OpenImageIO show with ASAN_OPTIONS=fast_unwind_on_malloc=0.
 * Our own blocks are allocated from our (instrumented) frames and still
 * count, and the one OIIO object we own, the ImageInput, is a
 * unique_ptr. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libOpenImageIO.so\n"
           "leak:std::__cxx11::basic_string*::_M_assign\n";
}

static const char *const fz_image_ext[32] = {
    "",     ".png", ".pgm", ".ppm", ".pnm", ".pbm", ".pfm", ".tif",
    ".bmp", ".tga", ".jpg", ".gif", ".hdr", ".exr", ".dds", ".psd",
    ".sgi", ".ico", ".webp", ".jp2", ".heic", ".dpx", ".cin", ".fits",
    ".iff", ".rla", ".pic", ".zfile", ".dcm", ".rgb", ".tiff", ".bw",
};
static const int fz_image_errlen[8] = { -1, 0, 1, 2, 5, 40, 200, 512 };

/* A directory of our own for the input file, removed at exit. */
static char fz_image_dir[4096];

static void fz_image_rmdir(void)
{
    if (fz_image_dir[0] != '\0')
        rmdir(fz_image_dir);
}

static int fz_image_file(char *path, size_t len, const char *ext,
                         const uint8_t *data, size_t size)
{
    FILE *f;
    if (fz_image_dir[0] == '\0') {
        const char *tmp = getenv("TMPDIR");
        snprintf(fz_image_dir, sizeof(fz_image_dir), "%s/fuzz_image.XXXXXX",
                 tmp != NULL && *tmp != '\0' ? tmp : "/tmp");
        if (mkdtemp(fz_image_dir) == NULL) {
            fz_image_dir[0] = '\0';
            return -1;
        }
        atexit(fz_image_rmdir);
    }
    snprintf(path, len, "%s/in%s", fz_image_dir, ext);
    f = fopen(path, "wb");
    if (f == NULL)
        return -1;
    if (size > 0 && fwrite(data, 1, size, f) != size) {
        fclose(f);
        unlink(path);
        return -1;
    }
    return fclose(f) == 0 ? 0 : -1;
}

/* The error buffer after a call: untouched past errlen; on failure
 * terminated within errlen and not empty if there was room. */
static void fz_image_check_err(const char *err, int errlen, int r)
{
    for (int i = errlen > 0 ? errlen : 0; i < 520; i++)
        FZ_CHECK(err[i] == (char)0x5a, "message written past errlen");
    if (r != 0 && errlen > 0) {
        FZ_CHECK(memchr(err, '\0', (size_t)errlen) != NULL,
                 "message not terminated");
        FZ_CHECK(errlen == 1 || err[0] != '\0', "empty message");
    }
}

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    char path[4200], errbuf[520], *err;
    unsigned char *px = (unsigned char *)1, *gray = (unsigned char *)1;
    int w = -7, h = -7, nc = -7, gw = -7, gh = -7, errlen, r, rg;
    if (size < 1)
        return 0;
    errlen = fz_image_errlen[data[0] >> 5];
    err = errlen < 0 ? NULL : errbuf;
    if (errlen < 0)
        errlen = (int)sizeof(errbuf) - 8;  /* ignored with a NULL buffer */
    FZ_CHECK(fz_image_file(path, sizeof(path), fz_image_ext[data[0] & 31],
                           data + 1, size - 1) == 0, "setup");

    memset(errbuf, 0x5a, sizeof(errbuf));
    r = vp_image_read(path, &px, &w, &h, &nc, err, errlen);
    FZ_CHECK(r == 0 || r == -1, "vp_image_read: not 0 or -1");
    if (err != NULL)
        fz_image_check_err(errbuf, errlen, r);
    if (r != 0) {
        FZ_CHECK(px == NULL, "vp_image_read failed but gave pixels");
        FZ_CHECK(w == -7 && h == -7 && nc == -7,
                 "vp_image_read failed but set the sizes");
    } else {
        FZ_CHECK(px != NULL, "vp_image_read gave no pixels");
        FZ_CHECK(w > 0 && h > 0 && (long)w * h <= VP_IMAGE_MAX_PIXELS,
                 "vp_image_read gave a bad size");
        FZ_CHECK(nc >= 1 && nc <= 4, "vp_image_read gave a bad channel count");
#ifdef FZ_EXACT_USABLE_SIZE
        FZ_CHECK(malloc_usable_size(px) == (size_t)w * h * nc,
                 "vp_image_read's block is not w*h*channels bytes");
#else
        FZ_CHECK(malloc_usable_size(px) >= (size_t)w * h * nc,
                 "vp_image_read's block is shorter than w*h*channels bytes");
#endif
        (void)fz_image_touch(px, (size_t)w * h * nc);
    }

    /* vp_image_read_gray reads through vp_image_read: on a refused file
     * it only returns, and the reader is too slow to read twice */
    if (r != 0) {
        unlink(path);
        return 0;
    }
    memset(errbuf, 0x5a, sizeof(errbuf));
    rg = vp_image_read_gray(path, &gray, &gw, &gh, err, errlen);
    FZ_CHECK(rg == 0 || rg == -1, "vp_image_read_gray: not 0 or -1");
    if (err != NULL)
        fz_image_check_err(errbuf, errlen, rg);
    /* the same file read twice: the same answer */
    FZ_CHECK(rg == r, "vp_image_read_gray and vp_image_read disagree");
    if (rg != 0) {
        FZ_CHECK(gray == NULL, "vp_image_read_gray failed but gave pixels");
        FZ_CHECK(gw == -7 && gh == -7,
                 "vp_image_read_gray failed but set the sizes");
    } else {
        FZ_CHECK(gray != NULL && gw == w && gh == h,
                 "vp_image_read_gray's size differs from vp_image_read's");
#ifdef FZ_EXACT_USABLE_SIZE
        FZ_CHECK(malloc_usable_size(gray) == (size_t)w * h,
                 "vp_image_read_gray's block is not w*h bytes");
#endif
        for (size_t i = 0; i < (size_t)w * h; i++) {
            const unsigned char *p = px + i * (size_t)nc;
            unsigned want = nc < 3 ? p[0]
                                   : (299u * p[0] + 587u * p[1] +
                                      114u * p[2] + 500u) / 1000u;
            if (gray[i] != want) {
                FZ_FAIL("vp_image_read_gray is not the luma of vp_image_read");
                break;
            }
        }
    }
    free(px);
    if (rg == 0)
        free(gray);
    unlink(path);
    return 0;
}

#ifdef FZ_IMAGE_SEEDS
/*
 * The seeds (test/fuzz/build.sh seeds): "img-NAME.img" in the folder given,
 * each the selector byte and a file: small images written by
 * vp_image_write in every format OpenImageIO writes here, with 1 to 4
 * channels, and edited ones (cut short, absurd sizes, a 5-channel TIFF,
 * 16-bit and float PNM, junk).
 */
#include <zlib.h>

static const char *seed_dir;
static char seed_tmp[4096];

static int seed_ext(const char *ext)
{
    for (int i = 0; i < 32; i++)
        if (strcmp(fz_image_ext[i], ext) == 0)
            return i;
    fprintf(stderr, "mkseeds: no extension %s\n", ext);
    exit(1);
}

/* errsel: index into fz_image_errlen */
static void seed_put(const char *name, const char *ext, int errsel,
                     const void *bytes, size_t n)
{
    char path[4200];
    unsigned char sel = (unsigned char)(seed_ext(ext) | (errsel << 5));
    FILE *f;
    snprintf(path, sizeof(path), "%s/img-%s.img", seed_dir, name);
    f = fopen(path, "wb");
    if (f == NULL || fwrite(&sel, 1, 1, f) != 1 ||
        (n > 0 && fwrite(bytes, 1, n, f) != n) || fclose(f) != 0) {
        fprintf(stderr, "mkseeds: cannot write %s\n", path);
        exit(1);
    }
}

/* Writes a w x h image of nc channels as ext, returns its bytes. */
static unsigned char *seed_write(const char *ext, int w, int h, int nc,
                                 size_t *n)
{
    char path[4200], err[256];
    unsigned char px[16 * 16 * 4], *b;
    FILE *f;
    long len;
    for (int i = 0; i < w * h * nc; i++)
        px[i] = (unsigned char)(i * 37 + 11);
    snprintf(path, sizeof(path), "%s/s%s", seed_tmp, ext);
    if (vp_image_write(path, w, h, nc, px, 0, err, (int)sizeof(err)) != 0) {
        fprintf(stderr, "mkseeds: %s: %s\n", ext, err);
        return NULL;
    }
    f = fopen(path, "rb");
    if (f == NULL || fseek(f, 0, SEEK_END) != 0 || (len = ftell(f)) < 0)
        exit(1);
    rewind(f);
    b = malloc((size_t)len + 1);
    if (b == NULL || fread(b, 1, (size_t)len, f) != (size_t)len)
        exit(1);
    fclose(f);
    unlink(path);
    *n = (size_t)len;
    return b;
}

static void seed_format(const char *name, const char *ext, int w, int h,
                        int nc, int errsel)
{
    size_t n;
    unsigned char *b = seed_write(ext, w, h, nc, &n);
    if (b != NULL) {
        seed_put(name, ext, errsel, b, n);
        free(b);
    }
}

static void put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

static void put_le(unsigned char *p, uint32_t v, int bytes)
{
    for (int i = 0; i < bytes; i++)
        p[i] = (unsigned char)(v >> (8 * i));
}

/* A little-endian TIFF: 2 x 2 pixels, 5 channels (RGB and two extra
 * samples), 8 bits, one uncompressed strip. */
static void seed_tiff5(void)
{
    unsigned char t[256];
    static const uint16_t tags[][4] = {
        /* tag, type (3 short, 4 long), count, value */
        { 256, 3, 1, 2 },  { 257, 3, 1, 2 },   { 258, 3, 5, 0 },
        { 259, 3, 1, 1 },  { 262, 3, 1, 2 },   { 273, 4, 1, 0 },
        { 277, 3, 1, 5 },  { 278, 3, 1, 2 },   { 279, 4, 1, 20 },
        { 284, 3, 1, 1 },  { 338, 3, 2, 0 },
    };
    const int ntags = (int)(sizeof(tags) / sizeof(tags[0]));
    const int ifd = 8, bits = ifd + 2 + 12 * ntags + 4, strip = bits + 10;
    memset(t, 0, sizeof(t));
    memcpy(t, "II*\0", 4);
    put_le(t + 4, (uint32_t)ifd, 4);
    put_le(t + ifd, (uint32_t)ntags, 2);
    for (int i = 0; i < ntags; i++) {
        unsigned char *e = t + ifd + 2 + 12 * i;
        uint32_t v = tags[i][3];
        put_le(e, tags[i][0], 2);
        put_le(e + 2, tags[i][1], 2);
        put_le(e + 4, tags[i][2], 4);
        if (tags[i][0] == 258)
            v = (uint32_t)bits;          /* five 8s, stored apart */
        if (tags[i][0] == 273)
            v = (uint32_t)strip;
        put_le(e + 8, v, tags[i][1] == 3 && tags[i][2] == 1 ? 2 : 4);
    }
    for (int i = 0; i < 5; i++)
        put_le(t + bits + 2 * i, 8, 2);
    for (int i = 0; i < 20; i++)
        t[strip + i] = (unsigned char)(i * 13);
    seed_put("tiff-5-channels", ".tif", 7, t, (size_t)strip + 20);
}

int main(int argc, char **argv)
{
    size_t n;
    unsigned char *b;
    const char *tmp = getenv("TMPDIR");
    if (argc != 2) {
        fprintf(stderr, "usage: mkseeds FOLDER\n");
        return 2;
    }
    seed_dir = argv[1];
    snprintf(seed_tmp, sizeof(seed_tmp), "%s/mkseeds.XXXXXX",
             tmp != NULL && *tmp != '\0' ? tmp : "/tmp");
    if (mkdtemp(seed_tmp) == NULL)
        return 1;

    /* every format written here, a few channel counts */
    seed_format("png-1", ".png", 4, 3, 1, 7);
    seed_format("png-2", ".png", 4, 3, 2, 6);
    seed_format("png-3", ".png", 4, 3, 3, 5);
    seed_format("png-4", ".png", 4, 3, 4, 7);
    seed_format("pgm", ".pgm", 4, 3, 1, 7);
    seed_format("ppm", ".ppm", 4, 3, 3, 7);
    seed_format("tif-1", ".tif", 4, 3, 1, 7);
    seed_format("tif-2", ".tif", 4, 3, 2, 4);
    seed_format("tif-4", ".tif", 4, 3, 4, 7);
    seed_format("bmp-3", ".bmp", 4, 3, 3, 7);
    seed_format("bmp-4", ".bmp", 4, 3, 4, 3);
    seed_format("tga-3", ".tga", 4, 3, 3, 7);
    seed_format("tga-4", ".tga", 4, 3, 4, 2);
    seed_format("jpg-1", ".jpg", 4, 3, 1, 7);
    seed_format("jpg-3", ".jpg", 4, 3, 3, 7);
    seed_format("gif", ".gif", 4, 3, 3, 7);
    seed_format("hdr", ".hdr", 4, 3, 3, 7);
    seed_format("exr", ".exr", 4, 3, 4, 7);
    seed_format("sgi", ".sgi", 4, 3, 3, 7);
    seed_format("ico", ".ico", 4, 3, 4, 7);
    seed_format("webp", ".webp", 4, 3, 3, 7);
    /* OpenImageIO 2.4.7 writes the boxes and no code stream: a header */
    seed_format("jp2", ".jp2", 4, 3, 3, 7);
    seed_format("dpx", ".dpx", 4, 3, 3, 7);
    seed_format("fits", ".fits", 4, 3, 1, 7);
    seed_format("iff", ".iff", 4, 3, 4, 7);
    seed_format("rla", ".rla", 4, 3, 4, 7);
    seed_format("zfile", ".zfile", 4, 3, 1, 7);
    seed_format("tiff-16x16", ".tiff", 16, 16, 3, 7);

    /* found by their contents: no extension, a wrong one */
    if ((b = seed_write(".png", 4, 3, 3, &n)) != NULL) {
        seed_put("png-noext", "", 7, b, n);
        seed_put("png-as-jpg", ".jpg", 1, b, n);
        /* no cut PNG: OpenImageIO leaks a string on it (see
         * __lsan_default_suppressions), which the sanitizer and memcheck
         * runs of "make check" would count against test_vp_image */
        /* IHDR: 100000 x 100000, the CRC made right */
        put_be32(b + 16, 100000);
        put_be32(b + 20, 100000);
        put_be32(b + 29, (uint32_t)crc32(0, b + 12, 17));
        seed_put("png-huge", ".png", 7, b, n);
        /* 2^14 x 2^14 + 1: just over VP_IMAGE_MAX_PIXELS */
        put_be32(b + 16, 16384);
        put_be32(b + 20, 16385);
        put_be32(b + 29, (uint32_t)crc32(0, b + 12, 17));
        seed_put("png-over-limit", "", 7, b, n);
        free(b);
    }
    if ((b = seed_write(".bmp", 4, 3, 3, &n)) != NULL) {
        put_le(b + 18, 100000, 4);
        put_le(b + 22, 100000, 4);
        seed_put("bmp-huge", ".bmp", 7, b, n);
        put_le(b + 18, 0x7fffffff, 4);
        put_le(b + 22, 0x80000001u, 4);     /* negative: top-down */
        seed_put("bmp-int-max", ".bmp", 7, b, n);
        free(b);
    }
    if ((b = seed_write(".tga", 4, 3, 3, &n)) != NULL) {
        put_le(b + 12, 65535, 2);
        put_le(b + 14, 65535, 2);
        seed_put("tga-huge", ".tga", 7, b, n);
        free(b);
    }
    if ((b = seed_write(".jpg", 4, 3, 3, &n)) != NULL) {
        seed_put("jpg-cut", ".jpg", 7, b, n * 2 / 3);
        free(b);
    }
    {
        static const char pgm_huge[] = "P5\n100000 100000\n255\n\1\2\3\4";
        static const char ppm16[] =
            "P6\n# 16 bits\n2 1\n65535\n\1\2\3\4\5\6\7\10\11\12\13\14";
        static const char pgm_maxval0[] = "P5\n2 1\n0\nAB";
        static const char pbm[] = "P4\n9 2\n\xff\x80\x55\x00";
        static const char pgm_ascii[] = "P2\n3 1\n# c\n255\n0 128 255\n";
        static const char junk[] = "this is not an image at all\n";
        unsigned char pfm[64];
        const float one = 1.0f, half = 0.5f;
        int h;
        seed_put("pgm-huge", ".pgm", 7, pgm_huge, sizeof(pgm_huge) - 1);
        seed_put("pgm-huge-noext", "", 5, pgm_huge, sizeof(pgm_huge) - 1);
        seed_put("ppm-16bit", ".ppm", 7, ppm16, sizeof(ppm16) - 1);
        seed_put("pgm-maxval0", ".pgm", 7, pgm_maxval0,
                 sizeof(pgm_maxval0) - 1);
        seed_put("pbm", ".pbm", 7, pbm, sizeof(pbm) - 1);
        seed_put("pgm-ascii", ".pgm", 7, pgm_ascii, sizeof(pgm_ascii) - 1);
        seed_put("junk", ".png", 7, junk, sizeof(junk) - 1);
        seed_put("junk-noext", "", 0, junk, sizeof(junk) - 1);
        seed_put("empty", ".png", 7, "", 0);
        /* a grey PFM, 2 x 1, little-endian (negative scale) */
        h = snprintf((char *)pfm, sizeof(pfm), "Pf\n2 1\n-1.0\n");
        memcpy(pfm + h, &one, 4);
        memcpy(pfm + h + 4, &half, 4);
        seed_put("pfm", ".pfm", 7, pfm, (size_t)h + 8);
    }
    seed_tiff5();
    rmdir(seed_tmp);
    return 0;
}
#endif /* FZ_IMAGE_SEEDS */
