/*
 * phantom.c: the analytic test volume and the .den reader of phantom.h.
 *
 * The phantom lives in normalised coordinates p in [-1, 1]^3 (voxel centres
 * at -1 + (2 i + 1) / n).  Each object has a "level" function that is < 1
 * inside and > 1 outside, and a smooth step about two voxels wide turns it
 * into a coverage in [0, 1].  Objects are layered by taking the maximum of
 * value * coverage, so the result never exceeds 255.  Everything stays
 * inside |p| < 0.9 on each axis, clear of the volume's faces, where the
 * gradients could not be computed.
 */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "phantom.h"

typedef struct {
    double cx, cy, cz;      /* centre */
    double rx, ry, rz;      /* radii */
    double value;           /* density inside */
} Ellipsoid;

/* 0 for t <= 0, 1 for t >= 1, C1-continuous in between */
static double smoothstep01(double t)
{
    if (t <= 0.0)
        return 0.0;
    if (t >= 1.0)
        return 1.0;
    return t * t * (3.0 - 2.0 * t);
}

/*
 * Coverage of the region "distance d inside the surface": d > 0 inside,
 * d < 0 outside, edge width w, centred on the surface.
 */
static double coverage(double d, double w)
{
    return smoothstep01(0.5 + d / w);
}

/* Approximate signed distance (positive inside) to an ellipsoid. */
static double ellipsoid_depth(const Ellipsoid *e, double x, double y, double z)
{
    double ux = (x - e->cx) / e->rx, uy = (y - e->cy) / e->ry,
           uz = (z - e->cz) / e->rz;
    double q = sqrt(ux * ux + uy * uy + uz * uz);
    double rmin = e->rx < e->ry ? e->rx : e->ry;
    if (e->rz < rmin)
        rmin = e->rz;
    return (1.0 - q) * rmin;
}

static double max2(double a, double b)
{
    return a > b ? a : b;
}

static double min2(double a, double b)
{
    return a < b ? a : b;
}

/* The phantom's density at p, 0..255, for edge width w. */
static double phantom_value(double x, double y, double z, double w)
{
    /* an outer "skull" shell and a thinner inner shell, both cut open on
     * the front (-z, the side VolPack's default view looks from) so the
     * objects inside are seen at several depths */
    static const Ellipsoid outer = { 0.0, 0.0, 0.0, 0.86, 0.80, 0.72, 200.0 };
    static const Ellipsoid inner = { 0.02, -0.03, 0.0, 0.60, 0.56, 0.50,
                                     120.0 };
    const double outer_cut = -0.38, inner_cut = -0.15;
    /* spheres at different depths (z) and places */
    static const Ellipsoid spheres[] = {
        { 0.30, 0.22, -0.42, 0.16, 0.16, 0.16, 250.0 },  /* near, pokes out */
        { -0.25, -0.18, 0.28, 0.13, 0.13, 0.13, 180.0 }, /* far */
        { 0.00, 0.00, 0.00, 0.13, 0.13, 0.13, 230.0 },   /* centre */
        { -0.55, 0.40, 0.00, 0.09, 0.09, 0.09, 160.0 },  /* between shells */
    };
    const double shell = 0.07;       /* outer shell thickness */
    double v = 0.0;
    double d;
    size_t i;

    /* outer shell: inside outer, outside outer shrunk by the thickness,
     * behind the cut plane */
    d = ellipsoid_depth(&outer, x, y, z);
    if (d > -w) {
        double c = coverage(d, w) - coverage(d - shell, w);
        v = max2(v, outer.value * c * coverage(z - outer_cut, w));
    }

    /* inner shell, thinner */
    d = ellipsoid_depth(&inner, x, y, z);
    if (d > -w) {
        double c = coverage(d, w) - coverage(d - 0.6 * shell, w);
        v = max2(v, inner.value * c * coverage(z - inner_cut, w));
    }

    for (i = 0; i < sizeof(spheres) / sizeof(spheres[0]); i++) {
        d = ellipsoid_depth(&spheres[i], x, y, z);
        if (d > -w)
            v = max2(v, spheres[i].value * coverage(d, w));
    }

    /* a cylinder along z, off-centre, with flat smooth ends; it pierces
     * the inner shell and sticks out of the front opening */
    {
        const double ax = 0.26, ay = -0.36, r = 0.08, half = 0.55;
        double dr = r - sqrt((x - ax) * (x - ax) + (y - ay) * (y - ay));
        double dz = half - fabs(z);
        d = min2(dr, dz);
        if (d > -w)
            v = max2(v, 150.0 * coverage(d, w));
    }

    if (v < 0.0)
        v = 0.0;
    if (v > 255.0)
        v = 255.0;
    return v;
}

unsigned char *phantom_make(int n, int *xlen, int *ylen, int *zlen)
{
    unsigned char *vol, *p;
    double w;
    int i, j, k;

    if (n < 4 || n > 1024)
        return NULL;
    vol = malloc((size_t)n * (size_t)n * (size_t)n);
    if (vol == NULL)
        return NULL;
    /* edges about two voxels wide (voxel size is 2/n), never razor-thin */
    w = 2.0 * 2.0 / n;
    if (w < 0.01)
        w = 0.01;
    p = vol;
    for (k = 0; k < n; k++) {
        double z = -1.0 + (2.0 * k + 1.0) / n;
        for (j = 0; j < n; j++) {
            double y = -1.0 + (2.0 * j + 1.0) / n;
            for (i = 0; i < n; i++) {
                double x = -1.0 + (2.0 * i + 1.0) / n;
                *p++ = (unsigned char)(phantom_value(x, y, z, w) + 0.5);
            }
        }
    }
    if (xlen)
        *xlen = n;
    if (ylen)
        *ylen = n;
    if (zlen)
        *zlen = n;
    return vol;
}

/* ---- .den files ---- */

#define DEN_HEADER_BYTES 62

static int16_t den_i16(const unsigned char *b, int swap)
{
    uint16_t u = swap ? (uint16_t)(b[0] << 8 | b[1])
                      : (uint16_t)(b[1] << 8 | b[0]);
    return (int16_t)u;
}

static int32_t den_i32(const unsigned char *b, int swap)
{
    uint32_t u = swap ? ((uint32_t)b[0] << 24 | (uint32_t)b[1] << 16 |
                         (uint32_t)b[2] << 8 | (uint32_t)b[3])
                      : ((uint32_t)b[3] << 24 | (uint32_t)b[2] << 16 |
                         (uint32_t)b[1] << 8 | (uint32_t)b[0]);
    return (int32_t)u;
}

unsigned char *den_load(const char *path, int *xlen, int *ylen, int *zlen)
{
    unsigned char hdr[DEN_HEADER_BYTES];
    unsigned char *vol = NULL;
    FILE *f;
    int swap, version, dims[3], a;
    size_t count;
    long length;

    if (path == NULL)
        return NULL;
    f = fopen(path, "rb");
    if (f == NULL)
        return NULL;
    if (fread(hdr, 1, sizeof(hdr), f) != sizeof(hdr))
        goto fail;

    /* The version is 1; read in the other byte order it is 0x0100.
     * Raw bytes "01 00" are little endian, "00 01" big endian. */
    version = hdr[0] | hdr[1] << 8;
    if (version == 1)
        swap = 0;
    else if (version == 0x0100)
        swap = 1;
    else
        goto fail;

    /* header words: 0 version; 1-9 orig min/max/len; 10-18 extr;
     * 19-27 map min/max/len (len at 25, 26, 27); 28 warps; then i32 */
    for (a = 0; a < 3; a++) {
        dims[a] = den_i16(hdr + 2 * (25 + a), swap);
        if (dims[a] <= 0 || dims[a] > 32767)
            goto fail;
    }
    length = den_i32(hdr + 58, swap);
    count = (size_t)dims[0] * (size_t)dims[1] * (size_t)dims[2];
    if (length != (long)count)
        goto fail;
    /* a header may claim up to 2 GB: allocate only what the file holds */
    {
        long here = ftell(f), end;
        if (here < 0 || fseek(f, 0, SEEK_END) != 0 || (end = ftell(f)) < 0 ||
            fseek(f, here, SEEK_SET) != 0 || (size_t)(end - here) < count)
            goto fail;
    }

    vol = malloc(count);
    if (vol == NULL)
        goto fail;
    if (fread(vol, 1, count, f) != count)
        goto fail;
    fclose(f);
    if (xlen)
        *xlen = dims[0];
    if (ylen)
        *ylen = dims[1];
    if (zlen)
        *zlen = dims[2];
    return vol;

fail:
    free(vol);
    fclose(f);
    return NULL;
}
