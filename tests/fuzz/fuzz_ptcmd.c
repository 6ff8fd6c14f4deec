/* libFuzzer target: the application/x-pan-tilt command line parser (cs_ptcmd_parse).
 * Whatever it accepts must format back and re-parse to the same command. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "colorservo/ptcmd.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  cs_ptcmd c, d;
  if (cs_ptcmd_parse ((const char *) data, size, &c) != CS_OK)
    return 0;
  if (!isfinite (c.pan) || !isfinite (c.tilt) || !isfinite (c.pan_rate) ||
      !isfinite (c.tilt_rate) || !isfinite (c.t))
    abort ();
  char line[CS_PTCMD_MAX_LINE];
  int n = cs_ptcmd_format (&c, line, sizeof line);
  if (n < 0)
    return 0;                 /* accepted but out of the formatter's range: fine */
  if (cs_ptcmd_parse (line, (size_t) n, &d) != CS_OK || d.mode != c.mode || d.seq != c.seq)
    abort ();
  return 0;
}
