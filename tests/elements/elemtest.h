/* tests/elements/elemtest.h — fixtures shared by the element tests. */
#ifndef CS_ELEMTEST_H
#define CS_ELEMTEST_H

#include <glib.h>
#include "../common/synth.h"

/* Fills *s with the scene of learning frame k (called once per frame). */
typedef void (*elemtest_scene_fn) (synth_scene * s, int k, void *user);

/* Learns a model (learner seed 7) from n frames of w×h, frame k rendered from
 * scene(k) with its light's intensity varied ×0.8…1.2, the learning region the
 * centred square of `side` px; saves it as dir/ball.csm. Returns that path (g_free).
 * Aborts the test on any failure. */
gchar *elemtest_learn_model (const gchar * dir, int w, int h, int n, int side,
    elemtest_scene_fn scene, void *user);

/* Removes the files in *dir, then *dir itself; frees and clears *dir (NULL is fine). */
void elemtest_remove_dir (gchar ** dir);

#endif
