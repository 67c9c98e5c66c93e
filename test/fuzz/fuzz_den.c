/*
 * fuzz_den.c: den_load (examples/phantom.c), the .den reader of the
 * example programs, on arbitrary bytes (libFuzzer target).  An accepted
 * file gives the dimensions its header states, each in 1..32767, and
 * exactly that many voxels, the bytes after the header; a refused one
 * gives NULL and leaves the dimensions alone.  A
 * header that claims more voxels than the file holds is refused before
 * anything that size is allocated.
 */
#include "fuzz_common.h"
#include "phantom.h"

#ifndef FUZZ_NAME
#define FUZZ_NAME LLVMFuzzerTestOneInput
#endif

int FUZZ_NAME(const uint8_t *data, size_t size)
{
    char path[64];
    int fd = fz_memfd(data, size), x = -1, y = -1, z = -1;
    unsigned char *vol;
    FZ_CHECK(fd >= 0, "setup");
    snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
    vol = den_load(path, &x, &y, &z);
    close(fd);
    if (vol != NULL) {
        const size_t n = (size_t)x * (size_t)y * (size_t)z;
        FZ_CHECK(x >= 1 && x <= 32767 && y >= 1 && y <= 32767 && z >= 1 &&
                 z <= 32767, "den_load accepted a bad size");
        FZ_CHECK(size >= 62 && n <= size - 62,
                 "den_load gave more voxels than the file holds");
        /* the voxels are the bytes after the 62-byte header */
        FZ_CHECK(memcmp(vol, data + 62, n) == 0,
                 "den_load's voxels differ from the file's");
        free(vol);
    } else {
        FZ_CHECK(x == -1 && y == -1 && z == -1,
                 "a refused .den file set dimensions");
    }
    return 0;
}
