/* lib/model/patch.c — the colour statistics of a patch inside the target, the input
 * of the online update (model.h, cs_model_patch_colour). */
#include <math.h>

#include "model-internal.h"

cs_status
cs_model_patch_colour (const cs_image *img, cs_rect patch, const double gain[3],
    double h_n[3], double cov[2][2], double *chroma_mean, double *chroma_var)
{
  if (!h_n || !cov || !chroma_mean || !chroma_var || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  if (patch.width <= 0 || patch.height <= 0 || patch.x < 0 || patch.y < 0
      || patch.x + patch.width > img->width || patch.y + patch.height > img->height)
    return CS_ERR_ARG;
  double g[3] = { 1, 1, 1 };
  if (gain)
    for (int c = 0; c < 3; c++) {
      if (!isfinite (gain[c]) || !(gain[c] > 0))
        return CS_ERR_ARG;
      g[c] = gain[c];
    }
  cs_pixlayout lay;
  cs_pixfmt_layout (img->format, &lay);
  double s1 = 0, s3 = 0, s11 = 0, s13 = 0, s33 = 0, sc = 0, scc = 0;
  long k = 0, n = (long) patch.width * patch.height;
  for (int y = patch.y; y < patch.y + patch.height; y++)
    for (int x = patch.x; x < patch.x + patch.width; x++) {
      const uint8_t *q = img->data + (size_t) y * img->stride + (size_t) x * lay.bpp;
      double h[3], c;
      if (!cs_l1l2l3 (g[0] * q[lay.r], g[1] * q[lay.g], g[2] * q[lay.b],
              CS_ACHROMATIC_DEFAULT, h, &c))
        continue;
      s1 += h[0];
      s3 += h[2];
      s11 += h[0] * h[0];
      s13 += h[0] * h[2];
      s33 += h[2] * h[2];
      sc += c;
      scc += c * c;
      k++;
    }
  if (k < n / 2 || k < 5)
    return CS_ERR_NODATA;
  const double m1 = s1 / k, m3 = s3 / k, mc = sc / k;
  h_n[0] = m1;
  h_n[1] = 1.0 - m1 - m3;
  h_n[2] = m3;
  cov[0][0] = s11 / k - m1 * m1 + 1e-5;
  cov[0][1] = cov[1][0] = s13 / k - m1 * m3;
  cov[1][1] = s33 / k - m3 * m3 + 1e-5;
  *chroma_mean = mc;
  *chroma_var = fmax (scc / k - mc * mc, 0.0);
  return CS_OK;
}
