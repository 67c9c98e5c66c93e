/*
 * phantom.h: volumes for the example programs, with no files needed.
 *
 * phantom_make builds an analytic test volume in memory; den_load reads the
 * .den scalar volumes of VolPack's examples (brainsmall.den).  Both return
 * 8-bit scalars, x fastest, then y, then z, in a malloc()ed block that the
 * caller free()s, or NULL on any error.  Neither ever exits or prints.
 */
#ifndef VP_PHANTOM_H
#define VP_PHANTOM_H

#ifdef __cplusplus
extern "C" {
#endif

/* The default edge length of the phantom. */
#define PHANTOM_DEFAULT_SIZE 96

/*
 * An n x n x n phantom (4 <= n <= 1024; NULL otherwise): two nested
 * ellipsoid shells cut open on the -z side (the side the default view
 * looks from), four spheres at different depths, and a cylinder along z,
 * with smooth edges about two voxels wide so the gradients are meaningful.
 * Values: background 0, outer shell 200, inner shell 120, spheres 160..250,
 * cylinder 150.  The same n always gives the same bytes.
 * The sizes are stored in *xlen, *ylen, *zlen when those are not NULL.
 */
unsigned char *phantom_make(int n, int *xlen, int *ylen, int *zlen);

/*
 * Reads a .den file: a 62-byte header (i16 version, 27 x i16 with the
 * original, extracted and mapped min/max/len triples, i16 warps, i32
 * length, in the writer's byte order; version 1, or 0x0100 when byte
 * swapped) followed by xlen*ylen*zlen unsigned bytes.  The sizes are the
 * "map len" triple.  NULL on a missing or short file, a bad header, or no
 * memory.
 */
unsigned char *den_load(const char *path, int *xlen, int *ylen, int *zlen);

#ifdef __cplusplus
}
#endif

#endif /* VP_PHANTOM_H */
