/* lib/colour/colour.c — l1l2l3 (eq. 2), chroma, image conversion, gray-world and
 * white-patch baselines, fixed HSV-threshold baseline. See colorservo/colour.h. */
#include "colorservo/colour.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define ABSD(a, b) ((a) > (b) ? (a) - (b) : (b) - (a))

bool
cs_l1l2l3 (double r, double g, double b, double achromatic_threshold, double h[3],
    double *chroma)
{
  h[0] = h[1] = h[2] = 0.0;
  if (!(r >= 0 && g >= 0 && b >= 0) || !isfinite (r) || !isfinite (g)
      || !isfinite (b)) {
    if (chroma)
      *chroma = 0.0;
    return false;
  }
  double d1 = ABSD (r, g), d2 = ABSD (r, b), d3 = ABSD (g, b);
  double d = d1 + d2 + d3, s = r + g + b;
  if (chroma)
    *chroma = s > 0 ? d / s : 0.0;
  if (!(d > 0) || d < achromatic_threshold)
    return false;
  h[0] = d1 / d;
  h[1] = d2 / d;
  h[2] = d3 / d;
  return true;
}

static double
sgn (double x)
{
  return x > 0 ? 1.0 : x < 0 ? -1.0 : 0.0;
}

bool
cs_l1l2l3_jacobian (double r, double g, double b, double achromatic_threshold,
    double jac[3][3])
{
  memset (jac, 0, 9 * sizeof (double));
  double h[3], c;
  if (!cs_l1l2l3 (r, g, b, achromatic_threshold, h, &c))
    return false;
  double s = r + g + b;
  if (!(s > 0))
    return false;
  const double s1 = sgn (r - g), s2 = sgn (r - b), s3 = sgn (g - b);
  const double d1 = fabs (r - g), d3 = fabs (g - b);
  const double d = d1 + fabs (r - b) + d3;
  const double dd[3] = { s1 + s2, -s1 + s3, -s2 - s3 };      /* ∂D */
  const double dd1[3] = { s1, -s1, 0 }, dd3[3] = { 0, s3, -s3 };
  for (int k = 0; k < 3; k++) {
    jac[0][k] = (dd1[k] * d - d1 * dd[k]) / (d * d);
    jac[1][k] = (dd3[k] * d - d3 * dd[k]) / (d * d);
    jac[2][k] = (dd[k] * s - d) / (s * s);
  }
  return true;
}

double
cs_chroma (double r, double g, double b)
{
  double s = r + g + b;
  if (!(s > 0))
    return 0.0;
  return (ABSD (r, g) + ABSD (r, b) + ABSD (g, b)) / s;
}

bool
cs_l1l2l3_u8 (uint8_t r, uint8_t g, uint8_t b, int achromatic_threshold, uint8_t *l1q,
    uint8_t *l3q, uint8_t *cq)
{
  int d1 = ABSD (r, g), d2 = ABSD (r, b), d3 = ABSD (g, b);
  int d = d1 + d2 + d3, s = r + g + b;
  if (d == 0 || d < achromatic_threshold) {
    if (l1q) *l1q = 0;
    if (l3q) *l3q = 0;
    if (cq) *cq = 0;
    return false;
  }
  /* round(255·x/d) = (2·255·x + d) / (2d): exact integer rounding */
  if (l1q) *l1q = (uint8_t) ((510 * d1 + d) / (2 * d));
  if (l3q) *l3q = (uint8_t) ((510 * d3 + d) / (2 * d));
  /* c = d/s ≤ 2, round(127.5·c) = (255·d + s) / (2s) */
  if (cq) *cq = (uint8_t) ((255 * d + s) / (2 * s));
  return true;
}

/* ---- image regions --------------------------------------------------------- */

static cs_status
check_region (const cs_image *img, cs_rect roi, cs_pixlayout *lay)
{
  if (cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  if (roi.width <= 0 || roi.height <= 0 || roi.x < 0 || roi.y < 0
      || (long) roi.x + roi.width > img->width
      || (long) roi.y + roi.height > img->height)
    return CS_ERR_ARG;
  return cs_pixfmt_layout (img->format, lay);
}

cs_status
cs_image_get_rgb (const cs_image *img, cs_rect roi, uint8_t *rgb)
{
  cs_pixlayout lay;
  if (!rgb || check_region (img, roi, &lay) != CS_OK)
    return CS_ERR_ARG;
  for (int y = 0; y < roi.height; y++) {
    const uint8_t *p = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    uint8_t *o = rgb + (size_t) y * roi.width * 3;
    for (int x = 0; x < roi.width; x++, p += lay.bpp, o += 3) {
      o[0] = p[lay.r];
      o[1] = p[lay.g];
      o[2] = p[lay.b];
    }
  }
  return CS_OK;
}

cs_status
cs_image_to_l1l2l3 (const cs_image *img, cs_rect roi, double achromatic_threshold,
    float *l1, float *l3, float *chroma, uint8_t *valid)
{
  cs_pixlayout lay;
  if (check_region (img, roi, &lay) != CS_OK || !isfinite (achromatic_threshold)
      || achromatic_threshold < 0)
    return CS_ERR_ARG;
  size_t k = 0;
  for (int y = 0; y < roi.height; y++) {
    const uint8_t *p = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    for (int x = 0; x < roi.width; x++, p += lay.bpp, k++) {
      double h[3], c;
      bool ok = cs_l1l2l3 (p[lay.r], p[lay.g], p[lay.b], achromatic_threshold, h, &c);
      if (l1) l1[k] = (float) h[0];
      if (l3) l3[k] = (float) h[2];
      if (chroma) chroma[k] = (float) c;
      if (valid) valid[k] = ok ? 1 : 0;
    }
  }
  return CS_OK;
}

/* ---- illuminant estimates ---------------------------------------------------- */

static cs_status
normalise_max (double v[3])
{
  double m = fmax (v[0], fmax (v[1], v[2]));
  if (!(m > 0))
    return CS_ERR_NODATA;
  for (int c = 0; c < 3; c++)
    v[c] /= m;
  return CS_OK;
}

static inline bool
usable (int r, int g, int b)
{
  return r < 250 && g < 250 && b < 250 && r + g + b >= 15;
}

cs_status
cs_illum_grayworld (const cs_image *img, cs_rect roi, double illum[3])
{
  cs_pixlayout lay;
  if (!illum || check_region (img, roi, &lay) != CS_OK)
    return CS_ERR_ARG;
  double sum[3] = { 0, 0, 0 };
  long n = 0;
  for (int y = 0; y < roi.height; y++) {
    const uint8_t *p = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    for (int x = 0; x < roi.width; x++, p += lay.bpp) {
      int r = p[lay.r], g = p[lay.g], b = p[lay.b];
      if (!usable (r, g, b))
        continue;
      sum[0] += r; sum[1] += g; sum[2] += b;
      n++;
    }
  }
  if (n == 0)
    return CS_ERR_NODATA;
  for (int c = 0; c < 3; c++)
    illum[c] = sum[c] / n;
  return normalise_max (illum);
}

cs_status
cs_illum_whitepatch (const cs_image *img, cs_rect roi, double percentile,
    double illum[3])
{
  cs_pixlayout lay;
  if (!illum || check_region (img, roi, &lay) != CS_OK || !(percentile > 0)
      || !(percentile <= 1))
    return CS_ERR_ARG;
  long hist[3][256];
  memset (hist, 0, sizeof hist);
  long n = 0;
  for (int y = 0; y < roi.height; y++) {
    const uint8_t *p = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    for (int x = 0; x < roi.width; x++, p += lay.bpp) {
      int r = p[lay.r], g = p[lay.g], b = p[lay.b];
      if (!usable (r, g, b))
        continue;
      hist[0][r]++; hist[1][g]++; hist[2][b]++;
      n++;
    }
  }
  if (n == 0)
    return CS_ERR_NODATA;
  long want = (long) ceil (percentile * n);
  if (want < 1) want = 1;
  for (int c = 0; c < 3; c++) {
    long acc = 0;
    int v = 0;
    for (v = 0; v < 256; v++) {
      acc += hist[c][v];
      if (acc >= want)
        break;
    }
    illum[c] = v > 255 ? 255 : v;
  }
  return normalise_max (illum);
}

int
cs_illum_grey_edge_step (int width, int height)
{
  const double n = (double) (width > 0 ? width : 0) * (height > 0 ? height : 0);
  const int s = (int) sqrt (n / 20000.0);
  return s > 4 ? s : 4;
}

cs_status
cs_illum_grey_edge (const cs_image *img, cs_rect roi, int step, double p, double illum[3])
{
  cs_pixlayout lay;
  if (!illum || check_region (img, roi, &lay) != CS_OK || step < 1 || !(p >= 1)
      || !(p <= 16))
    return CS_ERR_ARG;
  double acc[3] = { 0, 0, 0 };
  long n = 0;
  for (int y = 0; y + step < roi.height; y += step) {
    const uint8_t *row = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    const uint8_t *below = row + (size_t) step * img->stride;
    for (int x = 0; x + step < roi.width; x += step) {
      const uint8_t *a = row + (size_t) x * lay.bpp, *r = a + (size_t) step * lay.bpp;
      const uint8_t *d = below + (size_t) x * lay.bpp;
      if (!usable (a[lay.r], a[lay.g], a[lay.b]) || !usable (r[lay.r], r[lay.g], r[lay.b])
          || !usable (d[lay.r], d[lay.g], d[lay.b]))
        continue;
      const int off[3] = { lay.r, lay.g, lay.b };
      for (int c = 0; c < 3; c++) {
        double gx = (double) r[off[c]] - a[off[c]], gy = (double) d[off[c]] - a[off[c]];
        double m2 = gx * gx + gy * gy;      /* |∇I|^p = (|∇I|²)^(p/2) */
        acc[c] += p == 6.0 ? m2 * m2 * m2 : p == 2.0 ? m2 : pow (m2, 0.5 * p);
      }
      n++;
    }
  }
  if (n < 64 || !(acc[0] > 0) || !(acc[1] > 0) || !(acc[2] > 0))
    return CS_ERR_NODATA;
  double lg = 0;
  for (int c = 0; c < 3; c++) {
    illum[c] = pow (acc[c] / (double) n, 1.0 / p);
    lg += log (illum[c]);
  }
  const double gm = exp (lg / 3.0);
  for (int c = 0; c < 3; c++)
    illum[c] /= gm;
  return CS_OK;
}

cs_status
cs_illum_correct (const cs_image *img, cs_rect roi, const double illum[3],
    uint8_t *dst, int dst_stride)
{
  cs_pixlayout lay;
  if (!illum || !dst || check_region (img, roi, &lay) != CS_OK
      || dst_stride < 3 * roi.width)
    return CS_ERR_ARG;
  double k[3];
  for (int c = 0; c < 3; c++) {
    if (!isfinite (illum[c]) || !(illum[c] > 0))
      return CS_ERR_ARG;
    k[c] = 1.0 / illum[c];
  }
  /* per-channel lookup tables: one multiply per possible value */
  uint8_t lut[3][256];
  for (int c = 0; c < 3; c++)
    for (int v = 0; v < 256; v++) {
      double o = v * k[c] + 0.5;
      lut[c][v] = (uint8_t) (o > 255 ? 255 : o);
    }
  for (int y = 0; y < roi.height; y++) {
    const uint8_t *p = img->data + (size_t) (roi.y + y) * img->stride
        + (size_t) roi.x * lay.bpp;
    uint8_t *o = dst + (size_t) y * dst_stride;
    for (int x = 0; x < roi.width; x++, p += lay.bpp, o += 3) {
      o[0] = lut[0][p[lay.r]];
      o[1] = lut[1][p[lay.g]];
      o[2] = lut[2][p[lay.b]];
    }
  }
  return CS_OK;
}

/* ---- HSV baseline ------------------------------------------------------------ */

void
cs_rgb_to_hsv (uint8_t r, uint8_t g, uint8_t b, double *h, double *s, double *v)
{
  int mx = r > g ? (r > b ? r : b) : (g > b ? g : b);
  int mn = r < g ? (r < b ? r : b) : (g < b ? g : b);
  double hh = 0, d = mx - mn;
  if (d > 0) {
    if (mx == r)
      hh = 60.0 * (g - b) / d;
    else if (mx == g)
      hh = 60.0 * (b - r) / d + 120.0;
    else
      hh = 60.0 * (r - g) / d + 240.0;
    if (hh < 0)
      hh += 360.0;
  }
  if (h) *h = hh;
  if (s) *s = mx > 0 ? d / mx : 0.0;
  if (v) *v = mx / 255.0;
}

static bool
range_ok (const cs_hsv_range *r)
{
  const double *v = &r->h_lo;
  for (int i = 0; i < 6; i++)
    if (!isfinite (v[i]))
      return false;
  return r->h_lo >= 0 && r->h_lo <= 360 && r->h_hi >= 0 && r->h_hi <= 360
      && r->s_lo >= 0 && r->s_hi <= 1 && r->s_lo <= r->s_hi
      && r->v_lo >= 0 && r->v_hi <= 1 && r->v_lo <= r->v_hi;
}

cs_status
cs_hsv_classify (const cs_hsv_range *range, const cs_image *img, cs_rect roi,
    uint8_t *mask, int mask_stride, int *n_target)
{
  cs_pixlayout lay;
  if (!range || !mask || cs_image_validate (img) != CS_OK || !range_ok (range)
      || mask_stride < img->width)
    return CS_ERR_ARG;
  cs_pixfmt_layout (img->format, &lay);
  roi = cs_rect_clip (roi, img->width, img->height);
  bool wrap = range->h_lo > range->h_hi;
  int n = 0;
  for (int y = roi.y; y < roi.y + roi.height; y++) {
    const uint8_t *p = img->data + (size_t) y * img->stride + (size_t) roi.x * lay.bpp;
    uint8_t *m = mask + (size_t) y * mask_stride + roi.x;
    for (int x = 0; x < roi.width; x++, p += lay.bpp) {
      double h, s, v;
      cs_rgb_to_hsv (p[lay.r], p[lay.g], p[lay.b], &h, &s, &v);
      bool hin = wrap ? (h >= range->h_lo || h <= range->h_hi)
          : (h >= range->h_lo && h <= range->h_hi);
      bool in = hin && s >= range->s_lo && s <= range->s_hi && v >= range->v_lo
          && v <= range->v_hi;
      m[x] = in ? 255 : 0;
      n += in;
    }
  }
  if (n_target)
    *n_target = n;
  return CS_OK;
}

static int
cmp_double (const void *a, const void *b)
{
  double x = *(const double *) a, y = *(const double *) b;
  return (x > y) - (x < y);
}

static void
central_range (double *v, long n, double coverage, double *lo, double *hi)
{
  qsort (v, (size_t) n, sizeof *v, cmp_double);
  double tail = (1.0 - coverage) / 2.0;
  long i0 = (long) floor (tail * (n - 1)), i1 = (long) ceil ((1.0 - tail) * (n - 1));
  if (i0 < 0) i0 = 0;
  if (i1 > n - 1) i1 = n - 1;
  *lo = v[i0];
  *hi = v[i1];
}

cs_status
cs_hsv_tune (const cs_image *img, const uint8_t *truth, int truth_stride, cs_rect roi,
    double coverage, double margin, cs_hsv_range *out)
{
  cs_pixlayout lay;
  if (!truth || !out || cs_image_validate (img) != CS_OK || truth_stride < img->width
      || !(coverage > 0) || !(coverage <= 1) || !(margin >= 0) || !(margin < 1))
    return CS_ERR_ARG;
  cs_pixfmt_layout (img->format, &lay);
  roi = cs_rect_clip (roi, img->width, img->height);
  long cap = (long) roi.width * roi.height, n = 0;
  if (cap <= 0)
    return CS_ERR_ARG;
  double *hs = malloc (sizeof (double) * 3 * (size_t) cap);
  if (!hs)
    return CS_ERR_NOMEM;
  double *ss = hs + cap, *vs = ss + cap;
  double cx = 0, cy = 0;
  for (int y = roi.y; y < roi.y + roi.height; y++) {
    const uint8_t *p = img->data + (size_t) y * img->stride + (size_t) roi.x * lay.bpp;
    const uint8_t *t = truth + (size_t) y * truth_stride + roi.x;
    for (int x = 0; x < roi.width; x++, p += lay.bpp) {
      if (!t[x])
        continue;
      cs_rgb_to_hsv (p[lay.r], p[lay.g], p[lay.b], &hs[n], &ss[n], &vs[n]);
      cx += cos (hs[n] * M_PI / 180.0);
      cy += sin (hs[n] * M_PI / 180.0);
      n++;
    }
  }
  if (n < 10) {
    free (hs);
    return CS_ERR_NODATA;
  }
  /* hue relative to its circular mean, in (−180, 180] */
  double mean = atan2 (cy, cx) * 180.0 / M_PI;
  for (long i = 0; i < n; i++) {
    double d = hs[i] - mean;
    while (d > 180) d -= 360;
    while (d <= -180) d += 360;
    hs[i] = d;
  }
  double hlo, hhi, slo, shi, vlo, vhi;
  central_range (hs, n, coverage, &hlo, &hhi);
  central_range (ss, n, coverage, &slo, &shi);
  central_range (vs, n, coverage, &vlo, &vhi);
  free (hs);
  hlo -= margin * 360.0;
  hhi += margin * 360.0;
  if (hhi - hlo >= 360.0) {
    out->h_lo = 0;
    out->h_hi = 360;
  } else {
    double a = fmod (mean + hlo + 720.0, 360.0), b = fmod (mean + hhi + 720.0, 360.0);
    out->h_lo = a;
    out->h_hi = b;
  }
  out->s_lo = fmax (0.0, slo - margin);
  out->s_hi = fmin (1.0, shi + margin);
  out->v_lo = fmax (0.0, vlo - margin);
  out->v_hi = fmin (1.0, vhi + margin);
  return CS_OK;
}
