/*
 * vp_image.cpp: the C interface of vp_image.h over OpenImageIO.
 *
 * OpenImageIO has no C API, so this is the one C++ file of the examples.
 * Every entry point catches all exceptions: nothing C++ crosses into C.
 * Everything a file states is checked before it is used: OpenImageIO
 * reports the header's sizes as they are (a 20-byte PNM can claim
 * 100000 x 100000 pixels), and the decoders are not ours, so the reader
 * must not allocate or index anything from them unchecked
 * (test/fuzz/fuzz_image.c).
 */
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include <OpenImageIO/imageio.h>

#include "vp_image.h"

using namespace OIIO;

namespace {

void set_err(char *err, int errlen, const std::string &msg)
{
    if (err == nullptr || errlen <= 0)
        return;
    std::snprintf(err, (size_t)errlen, "%s",
                  msg.empty() ? "unknown OpenImageIO error" : msg.c_str());
}

/* owns a malloc()ed block until it is handed to the caller, so an
 * exception on the way cannot leak it */
struct FreeBlock {
    void operator()(unsigned char *p) const { std::free(p); }
};
typedef std::unique_ptr<unsigned char, FreeBlock> Block;

/* true if the last path component has a '.' that is not its first byte */
bool has_extension(const char *path)
{
    const char *base = std::strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = std::strrchr(base, '.');
    return dot != nullptr && dot != base && dot[1] != '\0';
}

/* w * h within VP_IMAGE_MAX_PIXELS, computed without overflow */
bool size_ok(long long w, long long h)
{
    return w > 0 && h > 0 && w <= VP_IMAGE_MAX_PIXELS &&
           h <= VP_IMAGE_MAX_PIXELS / w;
}

int write_image(const char *path, int w, int h, int channels,
                const unsigned char *pixels, int stride_bytes, char *err,
                int errlen)
{
    /* in 64 bits: w * channels overflows int for w near INT_MAX */
    if (path == nullptr || pixels == nullptr || !size_ok(w, h) ||
        channels < 1 || channels > 4 || stride_bytes < 0 ||
        (stride_bytes != 0 &&
         (long long)stride_bytes < (long long)w * channels)) {
        set_err(err, errlen, "vp_image_write: bad arguments");
        return -1;
    }
    std::string name(path);
    auto out = ImageOutput::create(has_extension(path) ? name
                                                       : std::string("png"));
    if (!out) {
        set_err(err, errlen, OIIO::geterror());
        return -1;
    }
    ImageSpec spec(w, h, channels, TypeDesc::UINT8);
    /* the caller's alpha is stored as it is: without this the PNG and
     * Targa writers divide colour by alpha (OpenImageIO takes pixels in
     * memory as premultiplied), and 8 bits do not survive the trip */
    spec.attribute("oiio:UnassociatedAlpha", 1);
    if (!out->open(name, spec)) {
        set_err(err, errlen, out->geterror());
        return -1;
    }
    stride_t ystride = stride_bytes ? (stride_t)stride_bytes
                                    : (stride_t)w * channels;
    if (!out->write_image(TypeDesc::UINT8, pixels, (stride_t)channels,
                          ystride)) {
        set_err(err, errlen, out->geterror());
        out->close();
        return -1;
    }
    if (!out->close()) {
        set_err(err, errlen, out->geterror());
        return -1;
    }
    return 0;
}

int refuse(std::unique_ptr<ImageInput> &in, char *err, int errlen,
           const std::string &msg)
{
    set_err(err, errlen, msg);
    in->close();
    return -1;
}

int read_image(const char *path, unsigned char **pixels, int *w, int *h,
               int *channels, char *err, int errlen)
{
    if (pixels != nullptr)
        *pixels = nullptr;
    if (path == nullptr || pixels == nullptr || w == nullptr ||
        h == nullptr || channels == nullptr) {
        set_err(err, errlen, "vp_image_read: bad arguments");
        return -1;
    }
    /* the file's values, not multiplied by alpha (as written above) */
    ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = ImageInput::open(std::string(path), &config);
    if (!in) {
        set_err(err, errlen, OIIO::geterror());
        return -1;
    }
    const ImageSpec &spec = in->spec();
    const std::string name(path);
    if (spec.nchannels <= 0)
        return refuse(in, err, errlen, "no channels in " + name);
    if (spec.depth != 1 || spec.deep)
        return refuse(in, err, errlen,
                      "volume or deep image (not supported) in " + name);
    if (!size_ok(spec.width, spec.height))
        return refuse(in, err, errlen,
                      "image too large or empty (" +
                          std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) + " pixels; at most " +
                          std::to_string(VP_IMAGE_MAX_PIXELS) + ") in " +
                          name);
    /* more channels than RGBA: the first four (colour, then alpha) */
    const int nc = spec.nchannels < 4 ? spec.nchannels : 4;
    /* copies: close() may reset the spec */
    const int iw = spec.width, ih = spec.height;
    /* below 2^30: size_ok bounds w * h by 2^28 */
    const size_t n = (size_t)iw * (size_t)ih * (size_t)nc;
    Block buf((unsigned char *)std::malloc(n));
    if (!buf)
        return refuse(in, err, errlen, "out of memory");
    if (!in->read_image(0, 0, 0, nc, TypeDesc::UINT8, buf.get())) {
        set_err(err, errlen, in->geterror());
        in->close();
        return -1;
    }
    in->close();
    *w = iw;
    *h = ih;
    *channels = nc;
    *pixels = buf.release();
    return 0;
}

} // namespace

extern "C" int vp_image_write(const char *path, int w, int h, int channels,
                              const unsigned char *pixels, int stride_bytes,
                              char *err, int errlen)
{
    try {
        return write_image(path, w, h, channels, pixels, stride_bytes, err,
                           errlen);
    } catch (const std::exception &e) {
        set_err(err, errlen, e.what());
    } catch (...) {
        set_err(err, errlen, "unknown C++ exception while writing an image");
    }
    return -1;
}

extern "C" int vp_image_read(const char *path, unsigned char **pixels,
                             int *w, int *h, int *channels, char *err,
                             int errlen)
{
    try {
        return read_image(path, pixels, w, h, channels, err, errlen);
    } catch (const std::exception &e) {
        set_err(err, errlen, e.what());
    } catch (...) {
        set_err(err, errlen, "unknown C++ exception while reading an image");
    }
    /* read_image hands the block over only as its last step */
    if (pixels != nullptr)
        *pixels = nullptr;
    return -1;
}

extern "C" int vp_image_read_gray(const char *path, unsigned char **pixels,
                                  int *w, int *h, char *err, int errlen)
{
    unsigned char *src = nullptr;
    int iw = 0, ih = 0, nc = 0;
    if (pixels != nullptr)
        *pixels = nullptr;
    if (path == nullptr || pixels == nullptr || w == nullptr ||
        h == nullptr) {
        set_err(err, errlen, "vp_image_read_gray: bad arguments");
        return -1;
    }
    if (vp_image_read(path, &src, &iw, &ih, &nc, err, errlen) != 0)
        return -1;
    if (nc == 1) {
        *pixels = src;
    } else {
        size_t n = (size_t)iw * (size_t)ih;
        unsigned char *dst = (unsigned char *)std::malloc(n);
        if (dst == nullptr) {
            set_err(err, errlen, "out of memory");
            std::free(src);
            return -1;
        }
        for (size_t i = 0; i < n; i++) {
            const unsigned char *p = src + i * (size_t)nc;
            if (nc < 3)
                dst[i] = p[0];
            else
                dst[i] = (unsigned char)((299 * p[0] + 587 * p[1] +
                                          114 * p[2] + 500) / 1000);
        }
        std::free(src);
        *pixels = dst;
    }
    *w = iw;
    *h = ih;
    return 0;
}
