/* colorservo — status strings and small shared helpers. */
#include "colorservo/common.h"

#include <stdlib.h>
#include <string.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

const char *
cs_strerror (int status)
{
  switch (status) {
    case CS_OK: return "success";
    case CS_ERR_ARG: return "invalid argument";
    case CS_ERR_NOMEM: return "out of memory";
    case CS_ERR_IO: return "input/output error";
    case CS_ERR_FORMAT: return "malformed or corrupt data";
    case CS_ERR_VERSION: return "unsupported version";
    case CS_ERR_NUMERIC: return "numerical failure";
    case CS_ERR_TIMEOUT: return "timed out";
    case CS_ERR_STATE: return "invalid in the current state";
    case CS_ERR_UNSUPPORTED: return "not supported";
    case CS_ERR_LINK: return "link down";
    case CS_ERR_NODATA: return "not enough data";
    default: return "unknown error";
  }
}

cs_status
cs_pixfmt_layout (cs_pixfmt fmt, cs_pixlayout *out)
{
  static const cs_pixlayout layouts[CS_PIX_N_FORMATS] = {
    [CS_PIX_RGB] = {3, 0, 1, 2},
    [CS_PIX_BGR] = {3, 2, 1, 0},
    [CS_PIX_RGBX] = {4, 0, 1, 2},
    [CS_PIX_BGRX] = {4, 2, 1, 0},
    [CS_PIX_XRGB] = {4, 1, 2, 3},
    [CS_PIX_XBGR] = {4, 3, 2, 1},
    [CS_PIX_RGBA] = {4, 0, 1, 2},
    [CS_PIX_BGRA] = {4, 2, 1, 0},
  };
  if (!out || (int) fmt < 0 || fmt >= CS_PIX_N_FORMATS)
    return CS_ERR_ARG;
  *out = layouts[fmt];
  return CS_OK;
}

cs_status
cs_image_validate (const cs_image *img)
{
  cs_pixlayout lay;
  if (!img || !img->data || img->width <= 0 || img->height <= 0)
    return CS_ERR_ARG;
  if (cs_pixfmt_layout (img->format, &lay) != CS_OK)
    return CS_ERR_ARG;
  if (img->stride < img->width * lay.bpp)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_rect
cs_rect_clip (cs_rect r, int width, int height)
{
  int x0 = r.x < 0 ? 0 : r.x;
  int y0 = r.y < 0 ? 0 : r.y;
  long x1 = (long) r.x + r.width, y1 = (long) r.y + r.height;
  if (x1 > width) x1 = width;
  if (y1 > height) y1 = height;
  cs_rect out = {0, 0, 0, 0};
  if (x1 > x0 && y1 > y0) {
    out.x = x0; out.y = y0;
    out.width = (int) (x1 - x0); out.height = (int) (y1 - y0);
  }
  return out;
}

size_t
cs_frame_alloc_size (size_t size)
{
  if (size < CS_FRAME_HUGE_MIN)
    return (size + 63) & ~(size_t) 63;
  return (size + CS_FRAME_HUGE_PAGE - 1) & ~(CS_FRAME_HUGE_PAGE - 1);
}

void *
cs_frame_alloc (size_t size, bool *huge)
{
  if (huge)
    *huge = false;
  const size_t n = cs_frame_alloc_size (size);
  if (size == 0 || n < size)
    return NULL;
  const size_t align = size < CS_FRAME_HUGE_MIN ? 64 : CS_FRAME_HUGE_PAGE;
  void *p = NULL;
  if (posix_memalign (&p, align, n) != 0)
    return NULL;
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  /* before the first touch, so that the faults below take huge pages */
  if (align == CS_FRAME_HUGE_PAGE && madvise (p, n, MADV_HUGEPAGE) == 0 && huge)
    *huge = true;
#endif
  memset (p, 0, n);
  return p;
}

void
cs_frame_free (void *p)
{
  free (p);
}
