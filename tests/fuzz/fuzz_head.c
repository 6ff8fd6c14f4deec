/* libFuzzer target: the head-model string parser (cs_head_config_parse, head.h) behind
 * colorservo-ptu-sim --head and pantiltsimsrc head-model. Whatever it accepts must be
 * a valid configuration that creates a head which steps and reports finite poses;
 * whatever it refuses must leave the configuration unchanged with a reason. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "colorservo/head.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  char *spec = malloc (size + 1);
  if (!spec)
    return 0;
  memcpy (spec, data, size);
  spec[size] = '\0';
  cs_head_config c, before;
  cs_head_config_default (&c);
  memcpy (&before, &c, sizeof c);
  char err[128];
  cs_status st = cs_head_config_parse (&c, spec, err, sizeof err);
  free (spec);
  if (st != CS_OK) {
    if (memcmp (&before, &c, sizeof c) != 0 || err[0] == '\0')
      abort ();
    return 0;
  }
  if (cs_head_config_validate (&c) != CS_OK)
    abort ();
  cs_head *h = NULL;
  if (cs_head_create (&c, &h) != CS_OK)
    abort ();
  cs_head_move (h, 1e9, -1e9);
  cs_head_goto (h, 1e9, -1e9);
  for (int k = 0; k < 20; k++) {
    cs_head_step (h, 0.013);
    cs_head_pose p = cs_head_get_report (h), q = cs_head_get_pose (h);
    if (!isfinite (p.pan) || !isfinite (p.tilt) || !isfinite (q.pan) || !isfinite (q.tilt) ||
        q.pan < c.pan.min_angle - 1e-9 || q.pan > c.pan.max_angle + 1e-9)
      abort ();
  }
  cs_head_destroy (h);
  return 0;
}
