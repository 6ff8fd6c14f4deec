/* colorservo — pinhole camera and the angles α, β; see colorservo/camera.h. */
#include "colorservo/camera.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>


static const double kDeg = 180.0 / M_PI;

extern "C" cs_status
cs_camera_validate (const cs_camera *cam)
{
  if (!cam || !std::isfinite (cam->fx) || !std::isfinite (cam->fy) || cam->fx <= 0 ||
      cam->fy <= 0 || !std::isfinite (cam->cx) || !std::isfinite (cam->cy) ||
      cam->width <= 0 || cam->height <= 0)
    return CS_ERR_ARG;
  return CS_OK;
}

extern "C" cs_status
cs_camera_from_hfov (int width, int height, double hfov_deg, cs_camera *out)
{
  if (!out || width <= 0 || height <= 0 || !std::isfinite (hfov_deg) || hfov_deg <= 0 ||
      hfov_deg > 179.0)
    return CS_ERR_ARG;
  const double f = 0.5 * width / std::tan (0.5 * hfov_deg / kDeg);
  out->fx = out->fy = f;
  out->cx = 0.5 * (width - 1);
  out->cy = 0.5 * (height - 1);
  out->width = width;
  out->height = height;
  return CS_OK;
}

/* A pinhole K: positive focal lengths, last row (0 0 1), negligible skew. */
static cs_status
set_from_k (const double k[9], cs_camera *cam)
{
  for (int i = 0; i < 9; i++)
    if (!std::isfinite (k[i]))
      return CS_ERR_FORMAT;
  if (k[0] <= 0 || k[4] <= 0 || std::fabs (k[1]) > 1e-6 * k[0] || k[3] != 0.0 ||
      k[6] != 0.0 || k[7] != 0.0 || std::fabs (k[8] - 1.0) > 1e-9)
    return CS_ERR_FORMAT;
  cam->fx = k[0];
  cam->fy = k[4];
  cam->cx = k[2];
  cam->cy = k[5];
  return CS_OK;
}

/* Nine plain numbers separated by spaces, commas, semicolons or brackets. */
static cs_status
parse_numbers (const char *s, double k[9])
{
  int n = 0;
  const char *p = s;
  while (*p) {
    if (std::strchr (" \t\r\n,;[]()", *p)) {
      p++;
      continue;
    }
    if (!std::strchr ("0123456789+-.", *p))
      return CS_ERR_FORMAT;
    char *end = nullptr;
    double v = std::strtod (p, &end);
    if (end == p || !std::isfinite (v) || n == 9)
      return CS_ERR_FORMAT;
    k[n++] = v;
    p = end;
  }
  return n == 9 ? CS_OK : CS_ERR_FORMAT;
}

/* Integer value of `<key>N</key>` (XML) or `key: N` (YAML) inside [node, end). */
static bool
storage_int (const char *node, const char *end, bool xml, const char *key, long *out)
{
  std::string pat = xml ? std::string ("<") + key + ">" : std::string (key) + ":";
  const char *f = std::search (node, end, pat.begin (), pat.end ());
  if (f == end)
    return false;
  char *stop = nullptr;
  long v = std::strtol (f + pat.size (), &stop, 10);
  if (stop == f + pat.size () || stop > end)
    return false;
  *out = v;
  return true;
}

/* The cameraMatrix node of an OpenCV FileStorage document, XML:
 *   <cameraMatrix type_id="opencv-matrix"><rows>3</rows><cols>3</cols><dt>d</dt>
 *     <data> 9 numbers </data></cameraMatrix>
 * or YAML:
 *   cameraMatrix: !!opencv-matrix
 *      rows: 3
 *      cols: 3
 *      dt: d
 *      data: [ 9 numbers ]
 * rows and cols must be 3 when present; the data must be exactly 9 finite numbers. */
static cs_status
parse_storage_matrix (const char *text, double k[9])
{
  const bool xml = text[0] == '<';
  const char *node = std::strstr (text, xml ? "<cameraMatrix" : "cameraMatrix:");
  if (!node)
    return CS_ERR_FORMAT;
  const char *end = xml ? std::strstr (node, "</cameraMatrix>") : nullptr;
  if (xml && !end)
    return CS_ERR_FORMAT;
  const char *open = xml ? std::strstr (node, "<data>") : std::strstr (node, "data:");
  if (!open || (end && open > end))
    return CS_ERR_FORMAT;
  open += xml ? 6 : 5;
  const char *close;
  if (xml) {
    close = std::strstr (open, "</data>");
  } else {
    while (*open == ' ' || *open == '\t')
      open++;
    if (*open != '[')
      return CS_ERR_FORMAT;
    open++;
    close = std::strchr (open, ']');
  }
  if (!close || (end && close > end))
    return CS_ERR_FORMAT;
  if (!end)
    end = close;
  long rows = 3, cols = 3;
  const char *meta_end = open;
  if ((storage_int (node, meta_end, xml, "rows", &rows) && rows != 3) ||
      (storage_int (node, meta_end, xml, "cols", &cols) && cols != 3))
    return CS_ERR_FORMAT;
  if (close - open > 4096)
    return CS_ERR_FORMAT;
  std::string data (open, close);
  for (char &c : data)
    if (c == '\n' || c == '\r' || c == '\t')
      c = ' ';
  return parse_numbers (data.c_str (), k);
}

extern "C" cs_status
cs_camera_parse_matrix (const char *text, cs_camera *cam)
{
  if (!text || !cam)
    return CS_ERR_ARG;
  double k[9];
  const char *p = text;
  while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
    p++;
  if (*p == '<' || *p == '%') {
    /* OpenCV FileStorage text (cameracalibrate's `settings`), read by our own strict
     * reader of the one node we need: cv::FileStorage itself crashes, hangs or tries
     * multi-GB allocations on malformed text (found by tests/fuzz/fuzz_camera.c). */
    cs_status st = parse_storage_matrix (p, k);
    if (st != CS_OK)
      return st;
  } else {
    cs_status st = parse_numbers (p, k);
    if (st != CS_OK)
      return st;
  }
  cs_camera tmp = *cam;
  cs_status st = set_from_k (k, &tmp);
  if (st == CS_OK)
    *cam = tmp;
  return st;
}

extern "C" cs_status
cs_camera_pixel_to_angles (const cs_camera *cam, double u, double v, double *alpha_deg,
    double *beta_deg)
{
  if (!cam || !alpha_deg || !beta_deg || cs_camera_validate (cam) != CS_OK ||
      !std::isfinite (u) || !std::isfinite (v))
    return CS_ERR_ARG;
  *alpha_deg = std::atan ((u - cam->cx) / cam->fx) * kDeg;     /* eq. 16 */
  *beta_deg = std::atan ((cam->cy - v) / cam->fy) * kDeg;      /* eq. 17 */
  return CS_OK;
}

extern "C" cs_status
cs_camera_angles_to_pixel (const cs_camera *cam, double alpha_deg, double beta_deg,
    double *u, double *v)
{
  if (!cam || !u || !v || cs_camera_validate (cam) != CS_OK || !std::isfinite (alpha_deg) ||
      !std::isfinite (beta_deg) || std::fabs (alpha_deg) >= 90.0 ||
      std::fabs (beta_deg) >= 90.0)
    return CS_ERR_ARG;
  *u = cam->cx + cam->fx * std::tan (alpha_deg / kDeg);
  *v = cam->cy - cam->fy * std::tan (beta_deg / kDeg);
  return CS_OK;
}

extern "C" void
cs_camera_rotation_shift (const cs_camera *cam, double d_pan_deg, double d_tilt_deg,
    double *dx_px, double *dy_px)
{
  double dx = 0.0, dy = 0.0;
  if (cam && std::isfinite (d_pan_deg) && std::isfinite (d_tilt_deg) &&
      std::fabs (d_pan_deg) < 89.0 && std::fabs (d_tilt_deg) < 89.0) {
    dx = -cam->fx * std::tan (d_pan_deg / kDeg);
    dy = cam->fy * std::tan (d_tilt_deg / kDeg);
  }
  if (dx_px)
    *dx_px = dx;
  if (dy_px)
    *dy_px = dy;
}
