/* tests/colour/testmodel.h — builds a cs_model by hand from synthetic patches
 * (the nominal colour, covariance and chroma statistics of each lighting
 * condition), independent of lib/model's learner. */
#ifndef CS_TESTS_COLOUR_TESTMODEL_H
#define CS_TESTS_COLOUR_TESTMODEL_H

#include "colorservo/model.h"
#include "synth.h"

/* Fills condition l of *m from n pixels of the ball of `scene` under `light`:
 * h_n = mean l1l2l3, cov = covariance of (l1, l3) + reg·I, chroma mean/var,
 * weight 1 (normalised by testmodel_finish). Returns the number of chromatic
 * pixels used. */
int testmodel_condition (cs_model *m, int l, const synth_scene *scene,
    synth_light light, int n, unsigned seed, double reg);

/* Sets version, n_e, n_conditions and normalises the weights. */
void testmodel_finish (cs_model *m, int n_conditions);

/* A model of the default synth ball under `n` lights. */
void testmodel_build (cs_model *m, const synth_scene *scene, const synth_light *lights,
    int n, double reg);

#endif
