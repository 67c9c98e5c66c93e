/*
 * vp_image.h: a tiny C interface to OpenImageIO for the example programs.
 *
 * Only the examples and tools link this (examples/libvpimage.la); the
 * library libvolpack never does.  No C++ exception ever reaches the caller.
 * Images come from anywhere, so the reader trusts nothing in a file: its
 * sizes are checked against VP_IMAGE_MAX_PIXELS before anything is
 * allocated (test/fuzz/fuzz_image.c, test/test_vp_image.c).
 *
 * Errors: every call returns 0 on success and -1 on failure; on failure a
 * message is written to err (at most errlen bytes, always terminated) when
 * err is not NULL and errlen > 0.
 */
#ifndef VP_IMAGE_H
#define VP_IMAGE_H

#ifdef __cplusplus
extern "C" {
#endif

/*
 * The largest image, in pixels (width * height), that is read or written:
 * 2^28, e.g. 16384 x 16384, 1 GiB at 4 channels.  Larger images are
 * refused before anything is allocated: a header of a few bytes can claim
 * any size, and sizes up to this limit keep every byte count below 2^31.
 */
#define VP_IMAGE_MAX_PIXELS (1L << 28)

/*
 * Writes an 8-bit image of w x h pixels with channels interleaved channels
 * (1 gray, 2 gray+alpha, 3 RGB, 4 RGBA).  Row 0 (the first row in memory)
 * becomes the top row of the file.  Rows are stride_bytes apart
 * (0 means w * channels).  The format follows the file name's extension
 * (.png .tif .exr .ppm .pgm .jpg ...; anything OpenImageIO can write); a
 * name without an extension is written as PNG.  w * h must be at most
 * VP_IMAGE_MAX_PIXELS and stride_bytes 0 or at least w * channels.
 */
int vp_image_write(const char *path, int w, int h, int channels,
                   const unsigned char *pixels, int stride_bytes,
                   char *err, int errlen);

/*
 * Reads any image OpenImageIO can read as 8 bits per channel: the first
 * subimage, its data window.  The format is found from the extension, or
 * from the contents when there is none or it does not match.  On success
 * *pixels is a malloc()ed block of (*w) * (*h) * (*channels) bytes, row 0
 * first, that the caller free()s; *channels is 1 to 4, and an image with
 * more than 4 channels gives its first 4.  Refused (-1): images without
 * channels, volume (depth > 1) and deep images, and images of more than
 * VP_IMAGE_MAX_PIXELS pixels.  On failure *pixels is NULL and *w, *h and
 * *channels are left alone.
 */
int vp_image_read(const char *path, unsigned char **pixels, int *w, int *h,
                  int *channels, char *err, int errlen);

/*
 * Like vp_image_read, converted to one gray channel: 1- and 2-channel images
 * keep channel 0; images with 3 or more channels give the Rec. 601 luma
 * 0.299 R + 0.587 G + 0.114 B, rounded
 * ((299 R + 587 G + 114 B + 500) / 1000 in integers).
 */
int vp_image_read_gray(const char *path, unsigned char **pixels, int *w,
                       int *h, char *err, int errlen);

#ifdef __cplusplus
}
#endif

#endif /* VP_IMAGE_H */
