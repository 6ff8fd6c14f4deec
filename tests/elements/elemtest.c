/* tests/elements/elemtest.c — fixtures shared by the element tests. */
#include "elemtest.h"

#include <glib/gstdio.h>
#include <stdlib.h>

#include "colorservo/model.h"

gchar *
elemtest_learn_model (const gchar * dir, int w, int h, int n, int side,
    elemtest_scene_fn scene, void *user)
{
  gchar *path = g_build_filename (dir, "ball.csm", NULL);
  cs_learn_config cfg;
  cs_learn_config_default (&cfg);
  cfg.seed = 7;
  cs_learner *lr = NULL;
  g_assert_cmpint (cs_learner_create (&cfg, &lr), ==, CS_OK);
  guint8 *rgb = g_malloc (3 * (gsize) w * h);
  for (int k = 0; k < n; k++) {
    synth_scene s;
    scene (&s, k, user);
    s.light.intensity *= 0.8 + 0.4 * ((k * 37) % 11) / 10.0;
    g_assert_true (synth_render (&s, rgb, 3 * w, NULL, 0) == 0);
    cs_image img = { rgb, w, h, 3 * w, CS_PIX_RGB };
    cs_rect r = { w / 2 - side / 2, h / 2 - side / 2, side, side };
    cs_status st = cs_learner_add_frame (lr, &img, r);
    g_assert_true (st == CS_OK || st == CS_ERR_NODATA);
  }
  cs_model *m = g_new0 (cs_model, 1);
  g_assert_cmpint (cs_learner_finish (lr, m), ==, CS_OK);
  char *err = NULL;
  g_assert_cmpint (cs_model_save (m, path, &err), ==, CS_OK);
  free (err);
  cs_learner_destroy (lr);
  g_free (m);
  g_free (rgb);
  return path;
}

void
elemtest_remove_dir (gchar ** dir)
{
  if (!*dir)
    return;
  GDir *d = g_dir_open (*dir, 0, NULL);
  const gchar *name;
  while (d && (name = g_dir_read_name (d))) {
    gchar *p = g_build_filename (*dir, name, NULL);
    g_unlink (p);
    g_free (p);
  }
  if (d)
    g_dir_close (d);
  g_rmdir (*dir);
  g_clear_pointer (dir, g_free);
}
