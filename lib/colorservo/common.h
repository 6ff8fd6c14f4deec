/* colorservo — common definitions shared by every module of libcolorservo.
 *
 * Conventions (see each header):
 *  - Opaque handles: cs_<thing>_create(const cs_<thing>_config *cfg, cs_<thing> **out)
 *    returns a cs_status; cs_<thing>_destroy(NULL) is a no-op.
 *  - Every function that can fail returns a cs_status: CS_OK (0) or a negative code.
 *    cs_strerror() gives a static English text for any code.
 *  - The library never prints. Modules that have something to say take a cs_log_fn.
 *  - Angles are degrees in public structures unless a name says _rad; distances metres;
 *    times seconds; pixel coordinates are full-frame, origin top-left, x right, y down.
 */
#ifndef COLORSERVO_COMMON_H
#define COLORSERVO_COMMON_H

#include <stddef.h>
#include <stdint.h>
#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
  CS_OK = 0,
  CS_ERR_ARG = -1,         /* an argument or configuration value is invalid */
  CS_ERR_NOMEM = -2,       /* allocation failed */
  CS_ERR_IO = -3,          /* a file or device operation failed (see errno) */
  CS_ERR_FORMAT = -4,      /* input is malformed, truncated or corrupt */
  CS_ERR_VERSION = -5,     /* input is of an unsupported version */
  CS_ERR_NUMERIC = -6,     /* a numeric failure: singular matrix, NaN, no convergence */
  CS_ERR_TIMEOUT = -7,     /* a bounded wait ran out */
  CS_ERR_STATE = -8,       /* the call is not valid in the object's current state */
  CS_ERR_UNSUPPORTED = -9, /* the request is valid but not supported here */
  CS_ERR_LINK = -10,       /* a transport is down or was closed by the peer */
  CS_ERR_NODATA = -11,     /* not enough data yet (e.g. too few samples to learn) */
} cs_status;

/* Static English description of a cs_status; never NULL. */
const char *cs_strerror (int status);

/* Log levels for the optional log callback of modules that report progress. */
typedef enum {
  CS_LOG_ERROR = 0,
  CS_LOG_WARNING = 1,
  CS_LOG_INFO = 2,
  CS_LOG_DEBUG = 3,
} cs_log_level;

/* Optional log callback: `msg` is a complete line without trailing newline. */
typedef void (*cs_log_fn) (cs_log_level level, const char *msg, void *user_data);

/* Packed 8-bit RGB pixel layouts, as GStreamer delivers them (GST_VIDEO_FORMAT_*). */
typedef enum {
  CS_PIX_RGB = 0,   /* 3 bytes: R G B */
  CS_PIX_BGR,       /* 3 bytes: B G R */
  CS_PIX_RGBX,      /* 4 bytes: R G B x */
  CS_PIX_BGRX,      /* 4 bytes: B G R x */
  CS_PIX_XRGB,      /* 4 bytes: x R G B */
  CS_PIX_XBGR,      /* 4 bytes: x B G R */
  CS_PIX_RGBA,      /* 4 bytes: R G B A */
  CS_PIX_BGRA,      /* 4 bytes: B G R A */
  CS_PIX_N_FORMATS
} cs_pixfmt;

/* Byte layout of a packed format: bytes per pixel and offsets of R, G, B. */
typedef struct {
  int bpp;
  int r, g, b;
} cs_pixlayout;

/* Fills *out for fmt; CS_ERR_ARG for an unknown format. */
cs_status cs_pixfmt_layout (cs_pixfmt fmt, cs_pixlayout *out);

/* A view of an 8-bit packed RGB image; the caller keeps the memory alive. */
typedef struct {
  const uint8_t *data;
  int width, height;
  int stride;         /* bytes per row, >= width * bpp */
  cs_pixfmt format;
} cs_image;

/* Checks that an image view is usable: non-NULL data, positive size, stride >= row. */
cs_status cs_image_validate (const cs_image *img);

/* Frame memory: image and mask buffers on transparent huge pages where the system
 * has them (Linux, /sys/kernel/mm/transparent_hugepage/enabled "always" or
 * "madvise"). A search window touches a few hundred bytes of each of ~200 rows, each
 * row on another 4 KiB page, so after other work (a decoder writing the next frame)
 * much of its cost is TLB misses and page walks, not its pixels (bench/window,
 * in-process A/B, the same code on 2 MiB against 4 KiB pages: the cold windowed
 * pass 9–15 % faster; the full frame, which streams, unchanged). Blocks of at least CS_FRAME_HUGE_MIN bytes are 2 MiB-aligned, rounded up to
 * whole 2 MiB pages and advised MADV_HUGEPAGE; smaller ones are 64-byte aligned. The
 * memory is zeroed (and so already faulted in). The colorclassify element gives
 * upstream a buffer pool of such memory and keeps its own masks in it. */
#define CS_FRAME_HUGE_PAGE ((size_t) 2 << 20)
#define CS_FRAME_HUGE_MIN ((size_t) 1 << 20)

/* Allocates size (> 0) bytes of zeroed frame memory; NULL when out of memory or for
 * size 0. *huge (may be NULL) is set to true when the huge-page advice was taken
 * (the kernel may still back parts with small pages). Free with cs_frame_free. */
void *cs_frame_alloc (size_t size, bool *huge);
/* The size cs_frame_alloc really reserves for a request of size bytes (≥ size). */
size_t cs_frame_alloc_size (size_t size);
/* Frees memory from cs_frame_alloc; NULL is a no-op. */
void cs_frame_free (void *p);

/* Integer rectangle in full-frame pixels. */
typedef struct {
  int x, y, width, height;
} cs_rect;

/* The columns [x0, x1) of one row; empty when x1 <= x0. */
typedef struct {
  int x0, x1;
} cs_span;

/* Clips r to a width x height frame; an empty result has width == height == 0. */
cs_rect cs_rect_clip (cs_rect r, int width, int height);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_COMMON_H */
