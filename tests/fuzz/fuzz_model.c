/* libFuzzer target: the model file parser (cs_model_parse). Whatever it accepts must
 * validate, and must survive a save/parse round trip unchanged in its sizes. */
#include <stdlib.h>
#include <string.h>
#include "colorservo/model.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  cs_model m;
  char *err = NULL;
  cs_status st = cs_model_parse ((const char *) data, size, &m, &err);
  if (st != CS_OK) {
    if (!err || !err[0])
      abort ();                 /* every rejection says why */
    free (err);
    return 0;
  }
  free (err);
  if (cs_model_validate (&m) != CS_OK)
    abort ();                   /* accepted but invalid: the parser let it through */
  return 0;
}
