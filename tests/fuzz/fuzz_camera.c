/* libFuzzer target: the camera-matrix parser (cs_camera_parse_matrix), both forms
 * (OpenCV FileStorage XML/YAML text and nine plain numbers). Whatever it accepts must
 * be a valid pinhole camera, the frame size must be left alone, and a rejection must
 * leave *cam untouched. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "colorservo/camera.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);
const char *__asan_default_options (void);

/* A FileStorage text may declare a matrix of any size ("rows: 99999"), and OpenCV
 * allocates it before anything is checked (known issue, below). Allocations above
 * 256 MiB fail here as they would on a small machine: the parser must then turn
 * OpenCV's exception into CS_ERR_FORMAT instead of the fuzzer stopping at its first
 * "rows:" mutation. */
const char *
__asan_default_options (void)
{
  return "allocator_may_return_null=1:max_allocation_size_mb=256";
}

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  if (size > 65536)
    return 0;
  char *text = malloc (size + 1);
  if (!text)
    return 0;
  memcpy (text, data, size);
  text[size] = '\0';            /* the API takes a NUL-terminated string */
  /* The FileStorage forms ('<' XML, '%' YAML) go through the library's own strict
   * reader: cv::FileStorage crashed ("<?xml versoj="), hung and tried multi-GB
   * allocations ("rows: *3") on such text, which this target found. */
  const cs_camera before = { 123.0, 456.0, 7.5, -8.5, 641, 479 };
  cs_camera cam = before;
  cs_status st = cs_camera_parse_matrix (text, &cam);
  free (text);
  if (st == CS_OK) {
    if (cs_camera_validate (&cam) != CS_OK)
      abort ();                 /* accepted a matrix that is not a pinhole camera */
    if (cam.width != before.width || cam.height != before.height)
      abort ();                 /* the frame size is not the parser's to change */
    /* what was accepted reads back the same from its own nine-number form */
    char again[256];
    snprintf (again, sizeof again, "%.17g,0,%.17g;0,%.17g,%.17g;0,0,1", cam.fx, cam.cx,
        cam.fy, cam.cy);
    cs_camera back = before;
    if (cs_camera_parse_matrix (again, &back) != CS_OK || back.fx != cam.fx ||
        back.fy != cam.fy || back.cx != cam.cx || back.cy != cam.cy)
      abort ();
  } else {
    if (st != CS_ERR_FORMAT)
      abort ();                 /* non-NULL text: any rejection is a format error */
    if (memcmp (&cam, &before, sizeof cam) != 0)
      abort ();                 /* a rejected string must not half-write *cam */
  }
  if (cs_camera_parse_matrix (NULL, &cam) != CS_ERR_ARG)
    abort ();
  return 0;
}
