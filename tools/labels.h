/* tools/labels.h — YOLO (darknet) label files for colorservo-learn --labels.
 *
 * One box a line, 'class cx cy w h': class a non-negative integer, the box centre
 * (cx, cy) and size (w, h) relative to the image width and height. Accepted:
 *   - LF or CRLF line ends, a final line without one, a UTF-8 byte-order mark at the start;
 *   - spaces or tabs between and around the fields;
 *   - blank lines and comment lines (first non-blank character '#'), skipped;
 *   - an empty file (no boxes).
 * Rejected, with the line number and the reason: anything but exactly 5 fields, a class
 * that is not a plain decimal integer (at most 9 digits), a number that is not a plain
 * decimal (nan, inf, hex and trailing junk are rejected), cx or cy outside [0, 1], w or
 * h outside (0, 1], control characters, a file larger than YOLO_LABELS_MAX_FILE.
 * The box may reach past the image border (cx - w/2 < 0 is fine): callers clip.
 *
 * C, no OpenCV, so the unit test (tests/model/labels.c) and the libFuzzer target
 * (tests/fuzz/fuzz_labels.c) use it as the tool does.
 */
#ifndef COLORSERVO_TOOLS_LABELS_H
#define COLORSERVO_TOOLS_LABELS_H

#include <stddef.h>

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define YOLO_LABELS_MAX_FILE (16 * 1024 * 1024) /* bytes */
#define YOLO_LABELS_MAX_NUMBER 64               /* characters in one field */
#define YOLO_LABELS_MAX_CLASS 999999999         /* 9 digits */
#define YOLO_LABELS_MAX_KEEP 32                 /* boxes of the class kept */

typedef struct {
  int cls;
  double cx, cy, w, h;          /* relative to the image; cx, cy in [0,1], w, h in (0,1] */
} yolo_box;

typedef struct {
  int n_boxes;                  /* box lines read, of any class */
  int n_class;                  /* boxes of the class asked for */
  yolo_box best;                /* the largest of those (w * h; the first of equal
                                 * ones); meaningful when n_class > 0 */
  yolo_box box[YOLO_LABELS_MAX_KEEP]; /* the first min(n_class, YOLO_LABELS_MAX_KEEP)
                                 * of those, in file order */
} yolo_labels;

/* Parses len bytes of label text (no NUL terminator needed; a NUL byte is an error)
 * and picks the largest box of class cls. CS_OK: *out filled (n_class may be 0).
 * CS_ERR_FORMAT: the first malformed line, "line N: reason" in err. CS_ERR_ARG: text
 * NULL with len > 0, out NULL, cls < 0 or len > YOLO_LABELS_MAX_FILE. err (errsize
 * bytes, may be NULL/0) is always NUL-terminated when errsize > 0. */
cs_status yolo_labels_parse (const char *text, size_t len, int cls, yolo_labels *out,
    char *err, size_t errsize);

/* Reads the file and parses it: CS_ERR_IO when it cannot be opened or read (err:
 * "path: strerror"), CS_ERR_FORMAT when it is larger than YOLO_LABELS_MAX_FILE, is not
 * a regular file or is malformed (err: "path: line N: reason"). */
cs_status yolo_labels_load (const char *path, int cls, yolo_labels *out, char *err,
    size_t errsize);

/* The pixel rectangle of box b in a width x height image, shrunk about its centre to
 * the fraction shrink (0 < shrink <= 1; other values are taken as 1), at least 1x1 and
 * at most width x height, its centre within a pixel of (cx width, cy height); it may
 * reach past the image border (cs_rect_clip it). An empty (0x0) rectangle when b is
 * not a box yolo_labels_parse accepts or width or height is not positive. */
cs_rect yolo_box_rect (const yolo_box *b, double shrink, int width, int height);

#ifdef __cplusplus
}
#endif
#endif
