/*
 * vp_image.cpp: the C interface of vp_image.h over OpenImageIO.
 *
 * OpenImageIO has no C API, so this is the one C++ file of the examples.
 * Every entry point catches all exceptions: nothing C++ crosses into C.
 */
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

/* true if the last path component has a '.' that is not its first byte */
bool has_extension(const char *path)
{
    const char *base = std::strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = std::strrchr(base, '.');
    return dot != nullptr && dot != base && dot[1] != '\0';
}

int write_image(const char *path, int w, int h, int channels,
                const unsigned char *pixels, int stride_bytes, char *err,
                int errlen)
{
    if (path == nullptr || pixels == nullptr || w <= 0 || h <= 0 ||
        channels < 1 || channels > 4 ||
        (stride_bytes != 0 && stride_bytes < w * channels)) {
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

int read_image(const char *path, unsigned char **pixels, int *w, int *h,
               int *channels, char *err, int errlen)
{
    if (path == nullptr || pixels == nullptr || w == nullptr ||
        h == nullptr || channels == nullptr) {
        set_err(err, errlen, "vp_image_read: bad arguments");
        return -1;
    }
    *pixels = nullptr;
    auto in = ImageInput::open(std::string(path));
    if (!in) {
        set_err(err, errlen, OIIO::geterror());
        return -1;
    }
    const ImageSpec &spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 ||
        spec.depth > 1) {
        set_err(err, errlen, std::string("unsupported image layout in ") +
                                 path);
        in->close();
        return -1;
    }
    size_t n = (size_t)spec.width * (size_t)spec.height *
               (size_t)spec.nchannels;
    unsigned char *buf = (unsigned char *)std::malloc(n);
    if (buf == nullptr) {
        set_err(err, errlen, "out of memory");
        in->close();
        return -1;
    }
    if (!in->read_image(0, 0, 0, spec.nchannels, TypeDesc::UINT8, buf)) {
        set_err(err, errlen, in->geterror());
        std::free(buf);
        in->close();
        return -1;
    }
    in->close();
    *pixels = buf;
    *w = spec.width;
    *h = spec.height;
    *channels = spec.nchannels;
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
    if (pixels != nullptr && *pixels != nullptr) {
        std::free(*pixels);
        *pixels = nullptr;
    }
    return -1;
}

extern "C" int vp_image_read_gray(const char *path, unsigned char **pixels,
                                  int *w, int *h, char *err, int errlen)
{
    unsigned char *src = nullptr;
    int iw = 0, ih = 0, nc = 0;
    if (pixels == nullptr || w == nullptr || h == nullptr) {
        set_err(err, errlen, "vp_image_read_gray: bad arguments");
        return -1;
    }
    *pixels = nullptr;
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
