/*
 * fuzz_pgm.c: tu_read_pgm_stream (test/testutil.c), the tests' reader of
 * the reference PGM images, on arbitrary bytes through fmemopen (libFuzzer
 * target).
 *
 * The answer is known from the bytes: a second, independent parse of the
 * header below (P5, three decimal numbers with white space and '#'
 * comments before each and one white-space byte after each, 1 <= maxval
 * <= 255, w * h <= TU_PGM_MAX_PIXELS) says whether the file is valid and
 * where the pixels start.  An accepted file must be a valid one, its size
 * the header's and its pixels exactly the w * h bytes after the header
 * (the block is read in full, so a short one faults under ASan); a refused
 * one must be invalid or too short, and leave the image empty.  A header
 * that claims more than the file holds must not make the reader allocate
 * it (libFuzzer's -malloc_limit_mb catches that).
 */
#include "fuzz_common.h"
#include <ctype.h>
#include "../testutil.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

/* One header number from data[*at]: white space and comments, digits (no
 * more once the value exceeds 10^8, so it stays below 2^30), one
 * white-space byte or the end.  0 and the value in *v, or -1. */
static int fz_pgm_number(const uint8_t *data, size_t size, size_t *at,
                         long *v)
{
    size_t i = *at;
    int digits = 0;
    for (;;) {
        if (i < size && data[i] == '#') {
            while (i < size && data[i] != '\n')
                i++;
        } else if (i < size && isspace(data[i])) {
            i++;
        } else {
            break;
        }
    }
    *v = 0;
    while (i < size && isdigit(data[i])) {
        if (*v > 100000000)
            return -1;
        *v = *v * 10 + (data[i] - '0');
        digits++;
        i++;
    }
    if (digits == 0)
        return -1;
    if (i < size) {
        if (!isspace(data[i]))
            return -1;
        i++;
    }
    *at = i;
    return 0;
}

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    /* fmemopen does not write in "r" mode; a size of 0 is an empty file */
    FILE *fp = fmemopen((void *)(uintptr_t)data, size, "rb");
    tu_image img = { -7, -7, (unsigned char *)1 };
    size_t at = 2, need = 0;
    long w = 0, h = 0, maxval = 0;
    int valid, r;

    FZ_CHECK(fp != NULL, "setup");
    valid = size >= 2 && data[0] == 'P' && data[1] == '5' &&
            fz_pgm_number(data, size, &at, &w) == 0 &&
            fz_pgm_number(data, size, &at, &h) == 0 &&
            fz_pgm_number(data, size, &at, &maxval) == 0 && w > 0 &&
            h > 0 && maxval >= 1 && maxval <= 255 &&
            w * h <= TU_PGM_MAX_PIXELS;
    if (valid) {
        need = (size_t)w * (size_t)h;
        valid = size - at >= need;
    }
    r = tu_read_pgm_stream(fp, &img);
    fclose(fp);
    FZ_CHECK(r == 0 || r == -2, "tu_read_pgm_stream: not 0 or -2");
    if (r == 0) {
        FZ_CHECK(valid, "tu_read_pgm_stream accepted an invalid file");
        FZ_CHECK(img.width == w && img.height == h && img.pix != NULL,
                 "tu_read_pgm_stream's size is not the header's");
        if (valid)
            FZ_CHECK(memcmp(img.pix, data + at, need) == 0,
                     "tu_read_pgm_stream's pixels are not the file's");
        tu_image_free(&img);
    } else {
        FZ_CHECK(!valid, "tu_read_pgm_stream refused a valid file");
        FZ_CHECK(img.width == 0 && img.height == 0 && img.pix == NULL,
                 "tu_read_pgm_stream refused a file but left an image");
    }
    return 0;
}
