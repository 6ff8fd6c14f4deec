/* lib/blob/update.c — the online model update from the target (blob.h,
 * cs_target_update_model; paper 2.2.3, eq. 13). */
#include <math.h>
#include <string.h>

#include "colorservo/blob.h"

#define UPDATE_TRIES 8   /* patches drawn; the most novel is offered (blob.h) */

/* Smallest (h − h_n(l))ᵀ(Σ_h(l) + cov)⁻¹(h − h_n(l)) over the conditions, in the
 * (l1, l3) chart: the novelty measure of cs_model_update. */
static double
nearest_mahal (const cs_model *m, const double h[3], double cov[2][2])
{
  double best = INFINITY;
  for (int l = 0; l < m->n_conditions; l++) {
    const cs_condition *c = &m->cond[l];
    const double a = c->cov[0][0] + cov[0][0], b = c->cov[0][1] + cov[0][1];
    const double d = c->cov[1][1] + cov[1][1], det = a * d - b * b;
    if (!(det > 0))
      continue;
    const double v0 = h[0] - c->h_n[0], v1 = h[2] - c->h_n[2];
    const double q = (d * v0 * v0 - 2 * b * v0 * v1 + a * v1 * v1) / det;
    best = q < best ? q : best;
  }
  return best;
}

cs_status
cs_target_update_model (const cs_target *t, unsigned seed, const cs_image *img,
    int off_x, int off_y, cs_classifier *cls, cs_model *model,
    const cs_update_config *cfg, cs_target_update *out)
{
  cs_target_update r = { { 0, 0, 0, 0 }, { NAN, NAN, NAN }, NAN, NAN, -1 };
  if (out)
    *out = r;
  if (!t || !img || !cls || !model || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  cs_update_config uc;
  if (cfg) {
    if (cs_update_config_check (cfg) != CS_OK)
      return CS_ERR_ARG;
    uc = *cfg;
  } else {
    cs_update_config_default (&uc);
  }
  if (t->lost)
    return CS_OK;
  double side = isfinite (t->radius) ? floor (t->radius / 2) : 4;
  side = side < 4 ? 4 : side > 16 ? 16 : side;
  double g[3];
  cs_classifier_get_gains (cls, g);
  /* UPDATE_TRIES random patches; the most novel one is offered */
  double best_nov = -1, cov[2][2] = { { 0, 0 }, { 0, 0 } }, cvar = 0;
  for (int k = 0; k < UPDATE_TRIES; k++) {
    cs_rect patch;
    if (cs_blob_random_patch (t, seed * UPDATE_TRIES + (unsigned) k, (int) side,
            &patch) != CS_OK)
      return CS_OK;
    patch.x -= off_x;             /* frame -> buffer coordinates */
    patch.y -= off_y;
    patch = cs_rect_clip (patch, img->width, img->height);
    if (patch.width * patch.height < 9)
      continue;
    double h[3], cv[2][2], chroma, var;
    if (cs_model_patch_colour (img, patch, g, h, cv, &chroma, &var) != CS_OK)
      continue;             /* too few chromatic pixels */
    const double nov = nearest_mahal (model, h, cv);
    if (nov > best_nov) {
      best_nov = nov;
      r.patch = (cs_rect) { patch.x + off_x, patch.y + off_y, patch.width, patch.height };
      memcpy (r.h_n, h, sizeof h);
      memcpy (cov, cv, sizeof cv);
      r.chroma = chroma;
      cvar = var;
      r.novelty = nov;
    }
  }
  if (best_nov < 0)
    return CS_OK;
  cs_status st = cs_model_update (model, &uc, r.h_n, cov, r.chroma, cvar, &r.replaced);
  if (st == CS_OK && r.replaced >= 0)
    st = cs_classifier_set_model (cls, model);
  if (out)
    *out = r;
  return st;
}
