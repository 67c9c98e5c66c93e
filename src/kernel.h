/*
 * kernel.h: what the mono (composite.c) and stereo (composite_stereo.c)
 * kernels share: the chunk and run helpers and the resample-and-"over" of
 * the directly composited image, so that the rendered eye of a stereo
 * pair has the arithmetic of a mono render.  Included by those two files
 * only, before composite_body.h.
 */
#ifndef VP_KERNEL_H
#define VP_KERNEL_H

#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <string.h>
#include "vp_internal.h"
#if defined(__SSE2__)
#include <xmmintrin.h>
#endif

/* The first voxel from p on where the top scanline's mask bit is not
 * tnz or the bottom one's not bnz (nw * 64 if none): the end of a chunk,
 * found a word at a time where a walk over the runs would end a chunk at
 * every run end of either scanline and branch on which one ended. */
static inline int vp_mask_change(const uint64_t *tm, const uint64_t *bm,
                                 size_t nw, int p, unsigned tnz, unsigned bnz)
{
    const uint64_t ft = 0 - (uint64_t)tnz, fb = 0 - (uint64_t)bnz;
    size_t w = (size_t)p >> 6;
    uint64_t x = ((tm[w] ^ ft) | (bm[w] ^ fb)) & (~UINT64_C(0) << (p & 63));
    while (x == 0) {
        if (++w >= nw)
            return (int)(nw * 64);
        x = (tm[w] ^ ft) | (bm[w] ^ fb);
    }
    return (int)(w * 64) + vp_ctz64(x);
}

/* Length of the run of opaque pixels starting at p, following and then
 * compressing the links so that later scanlines jump in one step.  Every
 * pixel on the chain gets the run's end, not only p: a slice's row starts
 * where the shear puts it, and where that moves right from slice to slice
 * a walk starting one pixel past the last one's start found p's shortcut
 * behind it and followed the short links of the pixels after it, one by
 * one (brainsmall at yaws 190-210 and 330-350: 15 % more instructions per
 * render and half as much time again as at the mirrored yaws). */
#define OPAQUE_RUN_MONO(p) opaque_run(lnk, (p), lnk_end)

static inline int opaque_run(uint32_t *lnk, int p, int end)
{
    uint32_t s = lnk[p], q, n;
    if (p + (int)s >= end || lnk[p + s] == 0)
        return (int)s;
    do
        s += lnk[p + s];
    while (p + (int)s < end && lnk[p + s] != 0);
    for (q = 0; q < s; q += n) {
        n = lnk[p + q];
        lnk[p + q] = s - q;
    }
    return (int)s;
}

/* Resample the four voxels around pixel p (aa_, cc_) and composite it
 * "over" the pixel.  Shared by every kernel, so that the directly
 * composited image has the same arithmetic in mono and stereo. */
#define RESAMPLE()                                                         \
    float aa_ = wTL * pta + wTR * cta + wBL * pba + wBR * cba;              \
    float cc_[KCH];                                                        \
    int c_;                                                                \
    for (c_ = 0; c_ < KCH; c_++)                                           \
        cc_[c_] = wTL * ptc[c_] + wTR * ctc[c_] + wBL * pbc[c_] +           \
                  wBR * cbc[c_]

/* COMPOSITE_OVER: the sample over pixel p; at opacity THR or more, the
 * statement on_full runs (px_ is the pixel).  COMPOSITE_DIRECT: at the
 * ray cutoff the pixel is marked opaque, then on_opaque. */
#define COMPOSITE_OVER(p, THR, on_full)                                    \
    do {                                                                   \
        float *px_ = row + (size_t)(p) * PS;                               \
        float t_ = 1.0f - px_[KCH];                                        \
        for (c_ = 0; c_ < KCH; c_++)                                       \
            px_[c_] += cc_[c_] * t_;                                       \
        px_[KCH] += aa_ * t_;                                              \
        ncomp++;                                                           \
        if (px_[KCH] >= (THR)) {                                           \
            on_full;                                                       \
        }                                                                  \
    } while (0)
#define COMPOSITE_DIRECT(p, on_opaque)                                     \
    COMPOSITE_OVER(p, maxop, lnk[p] = 1; on_opaque)

typedef void (*vpKernel)(vpKArgs *);

/* Threads for compositing into ib (composite.c). */
int vp_band_threads(const vpContext *vpc, const vpIntImage *ib);
/* The record layout of the fixed-layout kernels: 4 bytes, colour at 0. */
int vp_rec4(const vpContext *vpc);

#endif /* VP_KERNEL_H */
