/* tests/control/simhead.h — a simulated head (colorservo/head.h) from a head-model
 * string ("key=value,...", as pantiltsimsrc head-model takes it), for the control
 * tests: the test fails on a string the parser refuses. *cfg (may be NULL) gets the
 * parsed configuration. */
#ifndef TESTS_CONTROL_SIMHEAD_H
#define TESTS_CONTROL_SIMHEAD_H

#include <check.h>

#include "colorservo/head.h"

static inline cs_head *
sim_head (const char *spec, cs_head_config *cfg)
{
  cs_head_config hc;
  cs_head_config_default (&hc);
  char err[200] = "";
  ck_assert_msg (cs_head_config_parse (&hc, spec, err, sizeof err) == CS_OK, "%s: %s",
      spec, err);
  cs_head *h = NULL;
  ck_assert_int_eq (cs_head_create (&hc, &h), CS_OK);
  if (cfg)
    *cfg = hc;
  return h;
}

#endif
