/* tests/colour/testmodel.c — see testmodel.h. */
#include "testmodel.h"
#include "colorservo/colour.h"

#include <stdlib.h>
#include <string.h>

int
testmodel_condition (cs_model *m, int l, const synth_scene *scene, synth_light light,
    int n, unsigned seed, double reg)
{
  synth_scene s = *scene;
  s.light = light;
  uint8_t *rgb = malloc ((size_t) n * 3);
  synth_patch (&s, n, seed, rgb);
  double sum[3] = { 0 }, s11 = 0, s13 = 0, s33 = 0, cs = 0, cs2 = 0;
  int k = 0;
  for (int i = 0; i < n; i++) {
    double h[3], c;
    if (!cs_l1l2l3 (rgb[3 * i], rgb[3 * i + 1], rgb[3 * i + 2], CS_ACHROMATIC_DEFAULT,
            h, &c))
      continue;
    for (int j = 0; j < 3; j++)
      sum[j] += h[j];
    s11 += h[0] * h[0];
    s13 += h[0] * h[2];
    s33 += h[2] * h[2];
    cs += c;
    cs2 += c * c;
    k++;
  }
  free (rgb);
  cs_condition *cd = &m->cond[l];
  memset (cd, 0, sizeof *cd);
  if (k < 2)
    return k;
  for (int j = 0; j < 3; j++)
    cd->h_n[j] = sum[j] / k;
  double m1 = cd->h_n[0], m3 = cd->h_n[2];
  cd->cov[0][0] = s11 / k - m1 * m1 + reg;
  cd->cov[0][1] = cd->cov[1][0] = s13 / k - m1 * m3;
  cd->cov[1][1] = s33 / k - m3 * m3 + reg;
  cd->chroma_mean = cs / k;
  cd->chroma_var = cs2 / k - cd->chroma_mean * cd->chroma_mean;
  cd->weight = 1.0;
  cd->learned = true;
  return k;
}

void
testmodel_finish (cs_model *m, int n_conditions)
{
  m->version = CS_MODEL_VERSION;
  m->n_e = 10;
  m->n_conditions = n_conditions;
  double w = 0;
  for (int l = 0; l < n_conditions; l++)
    w += m->cond[l].weight;
  for (int l = 0; l < n_conditions; l++)
    m->cond[l].weight = w > 0 ? m->cond[l].weight / w : 0;
  strcpy (m->name, "synthetic orange ball");
}

void
testmodel_build (cs_model *m, const synth_scene *scene, const synth_light *lights,
    int n, double reg)
{
  memset (m, 0, sizeof *m);
  m->noise_exponent = CS_MODEL_NOISE_EXPONENT_DEFAULT;
  for (int l = 0; l < n; l++)
    testmodel_condition (m, l, scene, lights[l], 600, 1000u + (unsigned) l, reg);
  testmodel_finish (m, n);
}
