/* libFuzzer target: every pan-tilt protocol, both directions.
 * Byte 0 picks the protocol; the rest is fed (in chunks split at byte values) to
 *  - the client's reply parser: any pose it reports must be finite and in range of
 *    what the protocol can express (never a misread huge angle);
 *  - the head-side server: whatever it decodes, the simulated head stays inside its
 *    limits and every reply fits the buffer. */
#include <math.h>
#include <stdlib.h>
#include "colorservo/head.h"
#include "colorservo/ptz.h"
#include "colorservo/ptzserver.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  if (size < 1)
    return 0;
  cs_ptz_protocol proto = (cs_ptz_protocol) (data[0] % CS_PTZ_N_PROTOCOLS);
  data++;
  size--;
  cs_ptz_config cfg;
  if (cs_ptz_config_default (proto, &cfg) != CS_OK)
    abort ();

  cs_ptz_client *client = NULL;
  if (cs_ptz_client_create (&cfg, &client) != CS_OK)
    abort ();
  cs_head_config hc;
  cs_head_config_default (&hc);
  cs_head *head = NULL;
  if (cs_head_create (&hc, &head) != CS_OK)
    abort ();
  cs_ptz_server *server = NULL;      /* none for ONVIF: its client alone is fuzzed */
  if (proto != CS_PTZ_ONVIF && cs_ptz_server_create (&cfg, head, &server) != CS_OK)
    abort ();

  size_t pos = 0;
  while (pos < size) {
    size_t n = 1 + data[pos] % 17;          /* chunking driven by the input itself */
    if (n > size - pos)
      n = size - pos;
    cs_ptz_client_feed (client, data + pos, n);
    uint8_t reply[512];
    size_t rlen = 0;
    if (server)
      cs_ptz_server_feed (server, data + pos, n, reply, sizeof reply, &rlen);
    if (rlen > sizeof reply)
      abort ();
    cs_head_step (head, 0.05);
    cs_head_pose p = cs_head_get_pose (head);
    if (!(p.pan >= hc.pan.min_angle && p.pan <= hc.pan.max_angle &&
            p.tilt >= hc.tilt.min_angle && p.tilt <= hc.tilt.max_angle))
      abort ();
    pos += n;
  }
  cs_ptz_feedback fb;
  uint32_t seq = 0;
  cs_ptz_client_feedback (client, &fb, &seq);
  if (fb.have_pan && (!isfinite (fb.pan) || fabs (fb.pan) > 1e5))
    abort ();
  if (fb.have_tilt && (!isfinite (fb.tilt) || fabs (fb.tilt) > 1e5))
    abort ();

  cs_ptz_server_destroy (server);
  cs_head_destroy (head);
  cs_ptz_client_destroy (client);
  return 0;
}
