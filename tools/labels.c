/* tools/labels.c — YOLO label file parser (see labels.h for what is accepted). */
#include "labels.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void
set_err (char *err, size_t errsize, const char *fmt, ...)
{
  if (!err || !errsize)
    return;
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (err, errsize, fmt, ap);
  va_end (ap);
}

static int
is_blank (char c)
{
  return c == ' ' || c == '\t';
}

/* A field quoted for a message: at most 24 characters, non-printing ones as '?'. */
static void
quote (const char *f, size_t n, char out[32])
{
  size_t k = 0;
  for (size_t i = 0; i < n && k < 24; i++)
    out[k++] = (f[i] >= 0x20 && f[i] < 0x7f) ? f[i] : '?';
  if (n > 24) {
    out[k++] = '.';
    out[k++] = '.';
    out[k++] = '.';
  }
  out[k] = 0;
}

/* A plain decimal number: [+-] digits [. digits] [e [+-] digits], at least one digit
 * in the mantissa. Returns 0 and *v on success. */
static int
parse_number (const char *f, size_t n, double *v)
{
  if (n == 0 || n > YOLO_LABELS_MAX_NUMBER)
    return -1;
  size_t i = 0, digits = 0;
  if (f[i] == '+' || f[i] == '-')
    i++;
  while (i < n && f[i] >= '0' && f[i] <= '9')
    i++, digits++;
  if (i < n && f[i] == '.') {
    i++;
    while (i < n && f[i] >= '0' && f[i] <= '9')
      i++, digits++;
  }
  if (!digits)
    return -1;
  if (i < n && (f[i] == 'e' || f[i] == 'E')) {
    i++;
    if (i < n && (f[i] == '+' || f[i] == '-'))
      i++;
    size_t ed = 0;
    while (i < n && f[i] >= '0' && f[i] <= '9')
      i++, ed++;
    if (!ed)
      return -1;
  }
  if (i != n)
    return -1;
  char buf[YOLO_LABELS_MAX_NUMBER + 1];
  memcpy (buf, f, n);
  buf[n] = 0;
  char *end;
  errno = 0;
  double d = strtod (buf, &end);
  /* ERANGE on underflow still gives a usable (tiny or zero) value; overflow gives inf */
  if (end != buf + n || !isfinite (d))
    return -1;
  *v = d;
  return 0;
}

static int
parse_class (const char *f, size_t n, int *cls)
{
  if (n == 0 || n > 9)
    return -1;
  int v = 0;
  for (size_t i = 0; i < n; i++) {
    if (f[i] < '0' || f[i] > '9')
      return -1;
    v = v * 10 + (f[i] - '0');
  }
  *cls = v;
  return 0;
}

/* One line (without its '\n'; a final '\r' already removed). Returns 1 for a box in
 * *b, 0 for a blank or comment line, -1 on error (message in err). */
static int
parse_line (const char *s, size_t n, int ln, yolo_box *b, char *err, size_t errsize)
{
  for (size_t i = 0; i < n; i++) {
    unsigned char c = (unsigned char) s[i];
    if (c == '\r') {
      set_err (err, errsize, "line %d: carriage return inside the line", ln);
      return -1;
    }
    if ((c < 0x20 && c != '\t') || c == 0x7f) {
      set_err (err, errsize, "line %d: control character 0x%02x", ln, c);
      return -1;
    }
  }
  size_t i = 0;
  while (i < n && is_blank (s[i]))
    i++;
  if (i == n || s[i] == '#')
    return 0;
  const char *field[6];
  size_t flen[6];
  int nf = 0;
  while (i < n) {
    size_t start = i;
    while (i < n && !is_blank (s[i]))
      i++;
    if (nf < 6) {
      field[nf] = s + start;
      flen[nf] = i - start;
    }
    nf++;
    while (i < n && is_blank (s[i]))
      i++;
  }
  if (nf != 5) {
    set_err (err, errsize, "line %d: %d field%s, expected 5 ('class cx cy w h')", ln, nf,
        nf == 1 ? "" : "s");
    return -1;
  }
  char q[32];
  if (parse_class (field[0], flen[0], &b->cls)) {
    quote (field[0], flen[0], q);
    set_err (err, errsize, "line %d: class '%s' is not an integer in 0..%d", ln, q,
        YOLO_LABELS_MAX_CLASS);
    return -1;
  }
  static const char *const names[4] = { "cx", "cy", "w", "h" };
  double v[4];
  for (int k = 0; k < 4; k++) {
    if (flen[k + 1] > YOLO_LABELS_MAX_NUMBER) {
      quote (field[k + 1], flen[k + 1], q);
      set_err (err, errsize, "line %d: %s '%s' is longer than %d characters", ln, names[k],
          q, YOLO_LABELS_MAX_NUMBER);
      return -1;
    }
    if (parse_number (field[k + 1], flen[k + 1], &v[k])) {
      quote (field[k + 1], flen[k + 1], q);
      set_err (err, errsize, "line %d: %s '%s' is not a finite decimal number", ln,
          names[k], q);
      return -1;
    }
    int ok = k < 2 ? v[k] >= 0 && v[k] <= 1 : v[k] > 0 && v[k] <= 1;
    if (!ok) {
      quote (field[k + 1], flen[k + 1], q);
      set_err (err, errsize, "line %d: %s %s is outside %s (relative to the image)", ln,
          names[k], q, k < 2 ? "[0, 1]" : "(0, 1]");
      return -1;
    }
  }
  b->cx = v[0];
  b->cy = v[1];
  b->w = v[2];
  b->h = v[3];
  return 1;
}

cs_status
yolo_labels_parse (const char *text, size_t len, int cls, yolo_labels *out, char *err,
    size_t errsize)
{
  set_err (err, errsize, "%s", "");
  if (!out || cls < 0 || (!text && len) || len > YOLO_LABELS_MAX_FILE) {
    set_err (err, errsize, "invalid arguments");
    return CS_ERR_ARG;
  }
  memset (out, 0, sizeof *out);
  size_t pos = 0;
  if (len >= 3 && !memcmp (text, "\xef\xbb\xbf", 3))
    pos = 3;
  double best = -1;
  for (int ln = 1; pos < len; ln++) {
    const char *nl = memchr (text + pos, '\n', len - pos);
    size_t end = nl ? (size_t) (nl - text) : len;
    size_t n = end - pos;
    if (n && text[pos + n - 1] == '\r')
      n--;
    yolo_box b;
    int r = parse_line (text + pos, n, ln, &b, err, errsize);
    if (r < 0)
      return CS_ERR_FORMAT;
    if (r > 0) {
      out->n_boxes++;
      if (b.cls == cls) {
        if (out->n_class < YOLO_LABELS_MAX_KEEP)
          out->box[out->n_class] = b;
        out->n_class++;
        if (b.w * b.h > best) {
          best = b.w * b.h;
          out->best = b;
        }
      }
    }
    pos = end + 1;
  }
  return CS_OK;
}

cs_status
yolo_labels_load (const char *path, int cls, yolo_labels *out, char *err, size_t errsize)
{
  set_err (err, errsize, "%s", "");
  if (!path || !out || cls < 0) {
    set_err (err, errsize, "invalid arguments");
    return CS_ERR_ARG;
  }
  FILE *f = fopen (path, "rb");
  if (!f) {
    set_err (err, errsize, "%s: %s", path, strerror (errno));
    return CS_ERR_IO;
  }
  struct stat st;
  if (fstat (fileno (f), &st) != 0 || !S_ISREG (st.st_mode)) {
    set_err (err, errsize, "%s: not a regular file", path);
    fclose (f);
    return CS_ERR_FORMAT;
  }
  /* read at most one byte more than allowed: the size on disk may change under us */
  size_t cap = st.st_size < YOLO_LABELS_MAX_FILE ? (size_t) st.st_size + 1 :
      (size_t) YOLO_LABELS_MAX_FILE + 1;
  char *buf = malloc (cap);
  if (!buf) {
    fclose (f);
    set_err (err, errsize, "%s: out of memory", path);
    return CS_ERR_NOMEM;
  }
  size_t len = 0;
  for (;;) {
    if (len == cap) {
      if (cap > YOLO_LABELS_MAX_FILE)
        break;
      size_t ncap = cap * 2 > (size_t) YOLO_LABELS_MAX_FILE + 1 ?
          (size_t) YOLO_LABELS_MAX_FILE + 1 : cap * 2;
      char *nb = realloc (buf, ncap);
      if (!nb) {
        free (buf);
        fclose (f);
        set_err (err, errsize, "%s: out of memory", path);
        return CS_ERR_NOMEM;
      }
      buf = nb;
      cap = ncap;
    }
    size_t got = fread (buf + len, 1, cap - len, f);
    len += got;
    if (got == 0)
      break;
  }
  int rd_err = ferror (f);
  int saved = errno;
  fclose (f);
  if (rd_err) {
    free (buf);
    set_err (err, errsize, "%s: %s", path, strerror (saved));
    return CS_ERR_IO;
  }
  if (len > YOLO_LABELS_MAX_FILE) {
    free (buf);
    set_err (err, errsize, "%s: larger than %d bytes, not a label file", path,
        YOLO_LABELS_MAX_FILE);
    return CS_ERR_FORMAT;
  }
  char why[256];
  cs_status s = yolo_labels_parse (buf, len, cls, out, why, sizeof why);
  free (buf);
  if (s != CS_OK)
    set_err (err, errsize, "%s: %s", path, why);
  return s;
}

cs_rect
yolo_box_rect (const yolo_box *b, double shrink, int width, int height)
{
  cs_rect r = { 0, 0, 0, 0 };
  /* not a box yolo_labels_parse accepts, or no image: an empty rectangle */
  if (!b || !(b->cx >= 0 && b->cx <= 1 && b->cy >= 0 && b->cy <= 1 && b->w > 0 &&
          b->w <= 1 && b->h > 0 && b->h <= 1) || width <= 0 || height <= 0)
    return r;
  if (!(shrink > 0 && shrink <= 1))
    shrink = 1;
  double rw = b->w * shrink * width, rh = b->h * shrink * height;
  r.x = (int) lround (b->cx * width - rw / 2);
  r.y = (int) lround (b->cy * height - rh / 2);
  r.width = (int) lround (rw);
  r.height = (int) lround (rh);
  if (r.width < 1)
    r.width = 1;
  if (r.height < 1)
    r.height = 1;
  return r;
}
