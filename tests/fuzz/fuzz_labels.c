/* libFuzzer target: the YOLO label file parser of colorservo-learn --labels
 * (tools/labels.c). Every rejection says which line and why; whatever it accepts is a
 * box in range whose pixel rectangle is sane, and the same for every class asked for;
 * the chosen box written back as a label line parses to the same box. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "../../tools/labels.h"

int LLVMFuzzerTestOneInput (const uint8_t *data, size_t size);

static void
check_box (const yolo_box *b, int cls)
{
  if (b->cls != cls || !(b->cx >= 0 && b->cx <= 1) || !(b->cy >= 0 && b->cy <= 1) ||
      !(b->w > 0 && b->w <= 1) || !(b->h > 0 && b->h <= 1))
    abort ();
  static const int sizes[][2] = { {1, 1}, {64, 48}, {640, 480}, {4096, 3000} };
  for (size_t i = 0; i < sizeof sizes / sizeof *sizes; i++) {
    int W = sizes[i][0], H = sizes[i][1];
    cs_rect r = yolo_box_rect (b, 0.6, W, H);
    if (r.width < 1 || r.width > W || r.height < 1 || r.height > H)
      abort ();
    /* the centre stays within a pixel of the box centre */
    if (fabs (r.x + r.width / 2.0 - b->cx * W) > 1.0 ||
        fabs (r.y + r.height / 2.0 - b->cy * H) > 1.0)
      abort ();
  }
}

int
LLVMFuzzerTestOneInput (const uint8_t *data, size_t size)
{
  if (size > YOLO_LABELS_MAX_FILE)
    return 0;
  const char *text = (const char *) data;
  /* the class: the file's first box's, so the interesting path is taken */
  yolo_labels l0, lc;
  char err[128], err2[128];
  memset (err, 'X', sizeof err);
  cs_status s0 = yolo_labels_parse (text, size, 0, &l0, err, sizeof err);
  if (!memchr (err, 0, sizeof err))
    abort ();                   /* always terminated */
  if (s0 != CS_OK) {
    if (s0 != CS_ERR_FORMAT || strncmp (err, "line ", 5) != 0)
      abort ();                 /* every rejection names its line */
  }
  int cls = s0 == CS_OK && l0.n_boxes > 0 ? 0 : 1;
  if (size > 0 && data[0] >= '0' && data[0] <= '9')
    cls = data[0] - '0';
  cs_status sc = yolo_labels_parse (text, size, cls, &lc, err2, sizeof err2);
  if (sc != s0 || (s0 != CS_OK && strcmp (err, err2) != 0))
    abort ();                   /* acceptance does not depend on the class asked for */
  if (s0 != CS_OK)
    return 0;
  if (l0.n_boxes != lc.n_boxes || l0.n_class > l0.n_boxes || lc.n_class > lc.n_boxes ||
      l0.n_boxes < 0 || (cls != 0 && l0.n_class + lc.n_class > l0.n_boxes))
    abort ();
  if (l0.n_class)
    check_box (&l0.best, 0);
  if (lc.n_class)
    check_box (&lc.best, cls);
  if (lc.n_class) {
    /* round trip: the chosen box as a CRLF label line */
    char line[256];
    int n = snprintf (line, sizeof line, "%d %.17g %.17g %.17g %.17g\r\n", lc.best.cls,
        lc.best.cx, lc.best.cy, lc.best.w, lc.best.h);
    yolo_labels r;
    if (n <= 0 || (size_t) n >= sizeof line ||
        yolo_labels_parse (line, (size_t) n, cls, &r, NULL, 0) != CS_OK || r.n_class != 1 ||
        r.best.cx != lc.best.cx || r.best.cy != lc.best.cy || r.best.w != lc.best.w ||
        r.best.h != lc.best.h)
      abort ();
  }
  return 0;
}
