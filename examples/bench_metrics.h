/*
 * bench_metrics.h: image-quality metrics for the benchmarks, header-only.
 *
 * All functions compare two 8-bit, single-channel images of w x h pixels
 * whose rows are `stride` bytes apart (stride >= w).  Nothing is printed.
 *
 *   bm_mse        mean squared error over all pixels
 *   bm_psnr       10 log10(255^2 / MSE) in dB; INFINITY for equal images
 *   bm_psnr_fg    the same over "foreground" pixels only, those where
 *                 either image is non-zero (a black background inflates
 *                 the full-image value); INFINITY if they agree there or
 *                 there is no foreground
 *   bm_max_error  largest absolute pixel difference, 0..255
 *   bm_ssim       mean SSIM (Wang, Bovik, Sheikh and Simoncelli, IEEE
 *                 Trans. Image Processing 13(4), 2004): 11x11 circular
 *                 Gaussian window with sigma 1.5 normalised to sum 1,
 *                 K1 = 0.01, K2 = 0.03, L = 255, averaged over the
 *                 windows that fit inside the image (the "valid" region,
 *                 as in the authors' reference code, without its
 *                 down-sampling).  Returns NAN if the image is smaller
 *                 than the window or memory runs out.
 */
#ifndef BENCH_METRICS_H
#define BENCH_METRICS_H

#include <math.h>
#include <stdlib.h>

#define BM_SSIM_WIN 11
#define BM_SSIM_SIGMA 1.5

static inline double bm_mse(const unsigned char *a, const unsigned char *b,
                            int w, int h, int stride)
{
    double sum = 0.0;
    int x, y;

    if (w <= 0 || h <= 0)
        return 0.0;
    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double d = (double)a[(size_t)y * stride + x] -
                       (double)b[(size_t)y * stride + x];
            sum += d * d;
        }
    return sum / ((double)w * h);
}

static inline double bm_psnr_of_mse(double mse)
{
    return mse <= 0.0 ? INFINITY : 10.0 * log10(255.0 * 255.0 / mse);
}

static inline double bm_psnr(const unsigned char *a, const unsigned char *b,
                             int w, int h, int stride)
{
    return bm_psnr_of_mse(bm_mse(a, b, w, h, stride));
}

static inline double bm_psnr_fg(const unsigned char *a,
                                const unsigned char *b, int w, int h,
                                int stride)
{
    double sum = 0.0;
    long n = 0;
    int x, y;

    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int p = a[(size_t)y * stride + x], q = b[(size_t)y * stride + x];
            if (p != 0 || q != 0) {
                sum += (double)(p - q) * (p - q);
                n++;
            }
        }
    return n == 0 ? INFINITY : bm_psnr_of_mse(sum / (double)n);
}

static inline int bm_max_error(const unsigned char *a,
                               const unsigned char *b, int w, int h,
                               int stride)
{
    int x, y, m = 0;

    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            int d = a[(size_t)y * stride + x] - b[(size_t)y * stride + x];
            if (d < 0)
                d = -d;
            if (d > m)
                m = d;
        }
    return m;
}

/*
 * Separable Gaussian filtering, "valid" region: src is sw x sh doubles,
 * dst is (sw - 10) x (sh - 10); tmp holds (sw - 10) x sh doubles.
 */
static inline void bm_filter_valid(const double *src, int sw, int sh,
                                   const double *g, double *tmp, double *dst)
{
    int ow = sw - BM_SSIM_WIN + 1, oh = sh - BM_SSIM_WIN + 1, x, y, k;

    for (y = 0; y < sh; y++)
        for (x = 0; x < ow; x++) {
            double s = 0.0;
            for (k = 0; k < BM_SSIM_WIN; k++)
                s += g[k] * src[(size_t)y * sw + x + k];
            tmp[(size_t)y * ow + x] = s;
        }
    for (y = 0; y < oh; y++)
        for (x = 0; x < ow; x++) {
            double s = 0.0;
            for (k = 0; k < BM_SSIM_WIN; k++)
                s += g[k] * tmp[(size_t)(y + k) * ow + x];
            dst[(size_t)y * ow + x] = s;
        }
}

static inline double bm_ssim(const unsigned char *a, const unsigned char *b,
                             int w, int h, int stride)
{
    const double c1 = (0.01 * 255) * (0.01 * 255);
    const double c2 = (0.03 * 255) * (0.03 * 255);
    double g[BM_SSIM_WIN], gsum = 0.0, total = 0.0;
    double *in[5], *out[5], *tmp, *block;
    int ow = w - BM_SSIM_WIN + 1, oh = h - BM_SSIM_WIN + 1, i, x, y;
    size_t n = (size_t)w * h, on, j;

    if (ow <= 0 || oh <= 0)
        return NAN;
    on = (size_t)ow * oh;
    /* 5 inputs, 5 outputs and the row-filtered temporary in one block */
    block = malloc(sizeof(double) * (5 * n + 5 * on + (size_t)ow * h));
    if (block == NULL)
        return NAN;
    for (i = 0; i < 5; i++) {
        in[i] = block + (size_t)i * n;
        out[i] = block + 5 * n + (size_t)i * on;
    }
    tmp = block + 5 * n + 5 * on;

    /* the 2D window is the outer product of this normalised 1D kernel */
    for (i = 0; i < BM_SSIM_WIN; i++) {
        double d = i - (BM_SSIM_WIN - 1) / 2.0;
        g[i] = exp(-d * d / (2.0 * BM_SSIM_SIGMA * BM_SSIM_SIGMA));
        gsum += g[i];
    }
    for (i = 0; i < BM_SSIM_WIN; i++)
        g[i] /= gsum;

    for (y = 0; y < h; y++)
        for (x = 0; x < w; x++) {
            double p = a[(size_t)y * stride + x], q = b[(size_t)y * stride + x];
            j = (size_t)y * w + x;
            in[0][j] = p;
            in[1][j] = q;
            in[2][j] = p * p;
            in[3][j] = q * q;
            in[4][j] = p * q;
        }
    for (i = 0; i < 5; i++)
        bm_filter_valid(in[i], w, h, g, tmp, out[i]);

    for (j = 0; j < on; j++) {
        double mx = out[0][j], my = out[1][j];
        double vx = out[2][j] - mx * mx, vy = out[3][j] - my * my;
        double cxy = out[4][j] - mx * my;
        total += ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) /
                 ((mx * mx + my * my + c1) * (vx + vy + c2));
    }
    free(block);
    return total / (double)on;
}

#endif /* BENCH_METRICS_H */
