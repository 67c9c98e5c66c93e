/*
 * mkbefore.c: writes test/data/stereo-before.raw, the images
 * test_composite_stereo compares today's nearest re-projection with (see
 * test/data/README).  Not built by make: build it with test/testutil.c
 * against the library whose images are wanted and run it with the path
 * of brainsmall.den and the output file:
 *
 *   cc -std=gnu11 -O1 -ffp-contract=off -Iinclude -Itest test/mkbefore.c \
 *      test/testutil.c -L<that build>/.libs -lvolpack -lm -o mkbefore
 *   LD_LIBRARY_PATH=<that build>/.libs ./mkbefore brainsmall.den out.raw
 *
 * The order is test_composite_stereo's: per opacity (1.0, 0.2) and yaw
 * (30, 90, 130, 300), at 1 degree, the right eye of LEFT_EYE + NEAREST,
 * both eyes of MIDDLE_EYE + NEAREST and the right eye of LEFT_EYE +
 * SUBPIXEL, 256x256 bytes each.
 */
#include <stdio.h>
#include <string.h>
#include "volpack.h"
#include "testutil.h"

#define N (TU_IMAGE_SIZE * TU_IMAGE_SIZE)

static unsigned char L[N], R[N];

static int pair(vpContext *vpc, int mode, int reproj)
{
    return vpSeti(vpc, VP_STEREO_MODE, mode) != VP_OK ||
           vpSeti(vpc, VP_STEREO_REPROJECTION, reproj) != VP_OK ||
           vpSetd(vpc, VP_STEREO_ANGLE, 1.0) != VP_OK ||
           vpRenderStereo(vpc, L, R) != VP_OK;
}

int main(int argc, char **argv)
{
    static const double opac[] = { 1.0, 0.2 };
    static const int yaws[] = { 30, 90, 130, 300 };
    FILE *out;
    int o, y;
    if (argc != 3) {
        fprintf(stderr, "usage: mkbefore brainsmall.den out.raw\n");
        return 2;
    }
    out = fopen(argv[2], "wb");
    if (out == NULL) {
        perror(argv[2]);
        return 1;
    }
    for (o = 0; o < 2; o++) {
        tu_brain *b = NULL;
        if (tu_brain_create(opac[o], argv[1], &b) != VP_OK) {
            fprintf(stderr, "mkbefore: %s\n", tu_brain_failure());
            return 1;
        }
        for (y = 0; y < 4; y++) {
            if (tu_brain_set_model(b, yaws[y]) != VP_OK ||
                pair(b->vpc, VP_STEREO_LEFT_EYE, VP_REPROJECT_NEAREST))
                return 1;
            fwrite(R, 1, N, out);
            if (pair(b->vpc, VP_STEREO_MIDDLE_EYE, VP_REPROJECT_NEAREST))
                return 1;
            fwrite(L, 1, N, out);
            fwrite(R, 1, N, out);
            if (pair(b->vpc, VP_STEREO_LEFT_EYE, VP_REPROJECT_SUBPIXEL))
                return 1;
            fwrite(R, 1, N, out);
        }
        tu_brain_free(b);
    }
    return fclose(out) == 0 ? 0 : 1;
}
