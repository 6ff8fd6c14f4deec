/* colorservo — embedded spectra and the camera model; see colorservo/spectra.h. */
#include "colorservo/spectra.h"
#include "spectra-data.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

_Static_assert (CS_SPECTRA_N == CS_SPECTRA_DATA_N, "spectra table size");

static const cs_spectrum_entry *
table (cs_spectra_kind kind, size_t *n)
{
  switch (kind) {
    case CS_SPECTRA_ILLUMINANT:
      *n = cs_spectra_illuminants_n;
      return cs_spectra_illuminants;
    case CS_SPECTRA_DAYLIGHT_BASIS:
      *n = cs_spectra_daylight_basis_n;
      return cs_spectra_daylight_basis;
    case CS_SPECTRA_CAMERA:
      *n = cs_spectra_camera_n;
      return cs_spectra_camera;
    case CS_SPECTRA_REFLECTANCE:
      *n = cs_spectra_reflectances_n;
      return cs_spectra_reflectances;
    default:
      *n = 0;
      return NULL;
  }
}

size_t
cs_spectra_count (cs_spectra_kind kind)
{
  size_t n;
  table (kind, &n);
  return n;
}

const char *
cs_spectra_name (cs_spectra_kind kind, size_t i)
{
  size_t n;
  const cs_spectrum_entry *t = table (kind, &n);
  return (t && i < n) ? t[i].name : NULL;
}

cs_status
cs_spectra_get (cs_spectra_kind kind, const char *name, double *out)
{
  size_t n;
  const cs_spectrum_entry *t = table (kind, &n);
  if (!t || !name || !out)
    return CS_ERR_ARG;
  for (size_t i = 0; i < n; i++) {
    if (strcmp (t[i].name, name) == 0) {
      for (int k = 0; k < CS_SPECTRA_N; k++)
        out[k] = t[i].v[k];
      return CS_OK;
    }
  }
  return CS_ERR_ARG;
}

/* Index of 560 nm, where CIE normalises relative spectra to 100. */
#define IDX_560 16

static void
normalise_560 (double *s)
{
  double k = s[IDX_560] != 0.0 ? 100.0 / s[IDX_560] : 1.0;
  for (int i = 0; i < CS_SPECTRA_N; i++)
    s[i] *= k;
}

cs_status
cs_spectra_daylight (double cct, double *out)
{
  if (!out || !(cct >= 4000.0 && cct <= 25000.0))
    return CS_ERR_ARG;
  /* CIE 15: chromaticity of daylight of a given CCT, then the basis weights. */
  double t = cct, x;
  if (t <= 7000.0)
    x = -4.6070e9 / (t * t * t) + 2.9678e6 / (t * t) + 0.09911e3 / t + 0.244063;
  else
    x = -2.0064e9 / (t * t * t) + 1.9018e6 / (t * t) + 0.24748e3 / t + 0.237040;
  double y = -3.000 * x * x + 2.870 * x - 0.275;
  double m = 0.0241 + 0.2562 * x - 0.7341 * y;
  double m1 = (-1.3515 - 1.7703 * x + 5.9114 * y) / m;
  double m2 = (0.0300 - 31.4424 * x + 30.0717 * y) / m;
  const cs_spectrum_entry *b = cs_spectra_daylight_basis;
  for (int i = 0; i < CS_SPECTRA_N; i++)
    out[i] = b[0].v[i] + m1 * b[1].v[i] + m2 * b[2].v[i];
  normalise_560 (out);
  return CS_OK;
}

cs_status
cs_spectra_blackbody (double t, double *out)
{
  if (!out || !(t >= 1000.0 && t <= 25000.0))
    return CS_ERR_ARG;
  const double c2 = 1.4388e-2; /* m·K */
  for (int i = 0; i < CS_SPECTRA_N; i++) {
    double l = (CS_SPECTRA_LAMBDA0 + CS_SPECTRA_STEP * i) * 1e-9;
    out[i] = 1.0 / (pow (l, 5.0) * expm1 (c2 / (l * t)));
  }
  normalise_560 (out);
  return CS_OK;
}

cs_status
cs_spectra_cct_light (double cct, double *out)
{
  if (!out || !(cct >= 1000.0 && cct <= 25000.0))
    return CS_ERR_ARG;
  if (cct <= 3500.0)
    return cs_spectra_blackbody (cct, out);
  if (cct >= 4500.0)
    return cs_spectra_daylight (cct, out);
  double p[CS_SPECTRA_N], d[CS_SPECTRA_N];
  cs_spectra_blackbody (cct, p);
  cs_spectra_daylight (4500.0, d);
  double w = (cct - 3500.0) / 1000.0;
  for (int i = 0; i < CS_SPECTRA_N; i++)
    out[i] = (1.0 - w) * p[i] + w * d[i];
  normalise_560 (out);
  return CS_OK;
}

void
cs_spectra_camera_raw (const double *r, const double *e, double rgb[3])
{
  for (int c = 0; c < 3; c++) {
    double s = 0.0;
    const float *f = cs_spectra_camera[c].v;
    for (int i = 0; i < CS_SPECTRA_N; i++)
      s += e[i] * (r ? r[i] : 1.0) * f[i];
    rgb[c] = s;
  }
}

cs_status
cs_spectra_white_balance (const double *ref, double gains[3])
{
  if (!ref || !gains)
    return CS_ERR_ARG;
  double w[3];
  cs_spectra_camera_raw (NULL, ref, w);
  for (int c = 0; c < 3; c++) {
    if (!(w[c] > 0.0) || !isfinite (w[c]))
      return CS_ERR_ARG;
    gains[c] = 1.0 / w[c];
  }
  return CS_OK;
}

/* CIE 1931 2° standard observer x̄, ȳ, z̄, 400..700 nm every 10 nm (CIE 15). */
static const double cie1931[CS_SPECTRA_N][3] = {
  {0.01431, 0.000396, 0.06785}, {0.04351, 0.00121, 0.2074}, {0.13438, 0.004, 0.6456},
  {0.2839, 0.0116, 1.3856}, {0.34828, 0.023, 1.74706}, {0.3362, 0.038, 1.77211},
  {0.2908, 0.06, 1.6692}, {0.19536, 0.09098, 1.28764}, {0.09564, 0.13902, 0.81295},
  {0.03201, 0.20802, 0.46518}, {0.0049, 0.323, 0.272}, {0.0093, 0.503, 0.1582},
  {0.06327, 0.71, 0.07825}, {0.1655, 0.862, 0.04216}, {0.2904, 0.954, 0.0203},
  {0.43345, 0.99495, 0.00875}, {0.5945, 0.995, 0.0039}, {0.7621, 0.952, 0.0021},
  {0.9163, 0.87, 0.00165}, {1.0263, 0.757, 0.0011}, {1.0622, 0.631, 0.0008},
  {1.0026, 0.503, 0.00034}, {0.85445, 0.381, 0.00019}, {0.6424, 0.265, 0.00005},
  {0.4479, 0.175, 0.00002}, {0.2835, 0.107, 0.0}, {0.1649, 0.061, 0.0},
  {0.0874, 0.032, 0.0}, {0.04677, 0.017, 0.0}, {0.0227, 0.00821, 0.0},
  {0.011359, 0.004102, 0.0},
};

/* XYZ (D65 white) → linear sRGB (IEC 61966-2-1). */
static const double xyz_to_srgb[3][3] = {
  {3.2406, -1.5372, -0.4986}, {-0.9689, 1.8758, 0.0415}, {0.0557, -0.2040, 1.0570},
};

static bool
inv3 (const double a[3][3], double o[3][3])
{
  double d = a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
      a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
      a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
  if (!(fabs (d) > 1e-300) || !isfinite (d))
    return false;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
      o[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / d;
    }
  return true;
}

cs_status
cs_spectra_colour_matrix (const double *ref, double m[9])
{
  double g[3];
  if (!ref || !m)
    return CS_ERR_ARG;
  if (cs_spectra_white_balance (ref, g) != CS_OK)
    return CS_ERR_ARG;
  /* white's XYZ under ref for the normalisation Y = 1 */
  double yw = 0.0;
  for (int i = 0; i < CS_SPECTRA_N; i++)
    yw += ref[i] * cie1931[i][1];
  if (!(yw > 0.0))
    return CS_ERR_ARG;
  /* normal equations of min Σ_i |M c_i − s_i|², patches 0..23 plus the white with a
   * large weight (holds M·1 = 1 up to ~1e-6) */
  double A[3][3] = {{0}}, B[3][3] = {{0}};
  for (size_t p = 0; p <= 24; p++) {
    const float *rf = p < 24 ? cs_spectra_reflectances[p].v : NULL;
    double r[CS_SPECTRA_N], c[3], xyz[3] = {0, 0, 0}, sr[3];
    for (int i = 0; i < CS_SPECTRA_N; i++)
      r[i] = rf ? rf[i] : 1.0;
    cs_spectra_camera_raw (r, ref, c);
    for (int k = 0; k < 3; k++)
      c[k] *= g[k];
    for (int i = 0; i < CS_SPECTRA_N; i++)
      for (int k = 0; k < 3; k++)
        xyz[k] += ref[i] * r[i] * cie1931[i][k] / yw;
    for (int k = 0; k < 3; k++)
      sr[k] = xyz_to_srgb[k][0] * xyz[0] + xyz_to_srgb[k][1] * xyz[1] +
          xyz_to_srgb[k][2] * xyz[2];
    if (!rf) {   /* the white's target is exactly (1,1,1) */
      sr[0] = sr[1] = sr[2] = 1.0;
    }
    double w = rf ? 1.0 : 1e4;
    for (int i = 0; i < 3; i++)
      for (int j = 0; j < 3; j++) {
        A[i][j] += w * c[i] * c[j];
        B[i][j] += w * sr[i] * c[j];
      }
  }
  double Ai[3][3];
  if (!inv3 (A, Ai))
    return CS_ERR_NUMERIC;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++)
      m[i * 3 + j] = B[i][0] * Ai[0][j] + B[i][1] * Ai[1][j] + B[i][2] * Ai[2][j];
  return CS_OK;
}

uint8_t
cs_spectra_encode (double v)
{
  if (!(v > 0.0))
    return 0;
  if (v >= 1.0)
    return 255;
  return (uint8_t) lround (255.0 * pow (v, 1.0 / 2.2));
}

double
cs_spectra_decode (uint8_t code)
{
  return pow (code / 255.0, 2.2);
}
