/* lib/model/modelfile.c — the model file: writer and strict reader.
 * The format is documented in lib/model/FORMAT.md. */
#define _GNU_SOURCE /* newlocale/uselocale, vasprintf */
#include <errno.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model-internal.h"

#define MAGIC "colorservo-model"
#define MAX_VALUES (3 * CS_MODEL_MAX_NE)

void
cs_model_set_error (char **errmsg, const char *fmt, ...)
{
  if (!errmsg)
    return;
  va_list ap;
  va_start (ap, fmt);
  char *s = NULL;
  if (vasprintf (&s, fmt, ap) < 0)
    s = NULL;
  va_end (ap);
  free (*errmsg);
  *errmsg = s;
}

/* ---- C locale for the duration of a call (thread-safe: uselocale) ---------- */

typedef struct {
  locale_t c, old;
} c_locale_scope;

static void
c_locale_enter (c_locale_scope *s)
{
  s->c = newlocale (LC_NUMERIC_MASK, "C", (locale_t) 0);
  s->old = s->c ? uselocale (s->c) : (locale_t) 0;
}

static void
c_locale_leave (c_locale_scope *s)
{
  if (s->c) {
    uselocale (s->old);
    freelocale (s->c);
  }
}

/* ---- writer ---------------------------------------------------------------- */

static void
put_list (FILE *fp, const char *key, const double *v, int n)
{
  fprintf (fp, "%s =", key);
  for (int i = 0; i < n; i++)
    fprintf (fp, " %.17g", v[i]);
  fputc ('\n', fp);
}

static int
write_model (FILE *fp, const cs_model *m)
{
  const int ne = m->n_e;
  double buf[MAX_VALUES];
  fprintf (fp, MAGIC " %d\n", CS_MODEL_VERSION);
  fprintf (fp, "# colorservo colour model (format: lib/model/FORMAT.md)\n");
  fprintf (fp, "name = %s\n", m->name);
  fprintf (fp, "n_e = %d\n", ne);
  fprintf (fp, "n_conditions = %d\n", m->n_conditions);
  fprintf (fp, "n_frames = %d\n", m->n_frames);
  fprintf (fp, "n_pixels = %d\n", m->n_pixels);
  put_list (fp, "singular_values", m->singular_values, ne);
  for (int e = 0; e < ne; e++)
    for (int c = 0; c < 3; c++)
      buf[3 * e + c] = m->sigma_mean[e][c];
  fprintf (fp, "# sigma_mean: N_e x 3, row-major (mean reflection characteristics)\n");
  put_list (fp, "sigma_mean", buf, 3 * ne);
  for (int c = 0; c < 3; c++)
    for (int e = 0; e < ne; e++)
      buf[c * ne + e] = m->r_inv[c][e];
  fprintf (fp, "# r_inv: 3 x N_e, row-major, R^-1 = pinv(H_N) L (eq. 9)\n");
  put_list (fp, "r_inv", buf, 3 * ne);
  put_list (fp, "loglik", m->loglik, m->n_loglik);
  put_list (fp, "illuminant", m->illum, 3);
  put_list (fp, "noise_sigma", &m->noise_sigma, 1);
  put_list (fp, "noise_exponent", &m->noise_exponent, 1);
  for (int n = 0; n < m->n_conditions; n++) {
    const cs_condition *c = &m->cond[n];
    fprintf (fp, "\n[condition %d]\n", n);
    put_list (fp, "q_e", c->q_e, ne);
    put_list (fp, "h_n", c->h_n, 3);
    double cv[4] = {c->cov[0][0], c->cov[0][1], c->cov[1][0], c->cov[1][1]};
    put_list (fp, "cov", cv, 4);
    fprintf (fp, "chroma_mean = %.17g\n", c->chroma_mean);
    fprintf (fp, "chroma_var = %.17g\n", c->chroma_var);
    fprintf (fp, "weight = %.17g\n", c->weight);
    fprintf (fp, "usage = %.17g\n", c->usage);
    fprintf (fp, "learned = %d\n", c->learned ? 1 : 0);
  }
  fprintf (fp, "\nend\n");
  return ferror (fp) ? -1 : 0;
}

cs_status
cs_model_save (const cs_model *m, const char *path, char **errmsg)
{
  if (errmsg)
    *errmsg = NULL;
  if (!m || !path) {
    cs_model_set_error (errmsg, "cs_model_save: NULL argument");
    return CS_ERR_ARG;
  }
  if (cs_model_validate (m) != CS_OK) {
    cs_model_set_error (errmsg, "%s: refusing to save an invalid model", path);
    return CS_ERR_ARG;
  }
  size_t len = strlen (path);
  char *tmp = malloc (len + 8);
  if (!tmp)
    return CS_ERR_NOMEM;
  memcpy (tmp, path, len);
  memcpy (tmp + len, ".tmpXXX", 8);
  FILE *fp = fopen (tmp, "w");
  if (!fp) {
    cs_model_set_error (errmsg, "%s: cannot write: %s", path, strerror (errno));
    free (tmp);
    return CS_ERR_IO;
  }
  c_locale_scope loc;
  c_locale_enter (&loc);
  int bad = write_model (fp, m);
  c_locale_leave (&loc);
  int saved_errno = errno;
  if (fclose (fp) != 0 && !bad) {
    bad = 1;
    saved_errno = errno;
  }
  if (!bad && rename (tmp, path) != 0) {
    bad = 1;
    saved_errno = errno;
  }
  if (bad) {
    remove (tmp);
    cs_model_set_error (errmsg, "%s: write failed: %s", path, strerror (saved_errno));
    free (tmp);
    return CS_ERR_IO;
  }
  free (tmp);
  return CS_OK;
}

/* ---- reader ---------------------------------------------------------------- */

typedef enum { K_INT, K_STR, K_LIST, K_BOOL } key_kind;

typedef struct {
  const char *name;
  key_kind kind;
  bool in_condition;
  int since;                /* first file version with the key (0: every version) */
} key_desc;

enum {
  HK_NAME, HK_NE, HK_NCOND, HK_NFRAMES, HK_NPIXELS, HK_SV, HK_SIGMA, HK_RINV, HK_LOGLIK,
  HK_ILLUM, HK_NOISE, HK_NOISE_EXP, CK_QE, CK_HN, CK_COV, CK_CMEAN, CK_CVAR, CK_WEIGHT, CK_USAGE, CK_LEARNED, N_KEYS
};

static const key_desc keys[N_KEYS] = {
  [HK_NAME] = {"name", K_STR, false},
  [HK_NE] = {"n_e", K_INT, false},
  [HK_NCOND] = {"n_conditions", K_INT, false},
  [HK_NFRAMES] = {"n_frames", K_INT, false},
  [HK_NPIXELS] = {"n_pixels", K_INT, false},
  [HK_SV] = {"singular_values", K_LIST, false},
  [HK_SIGMA] = {"sigma_mean", K_LIST, false},
  [HK_RINV] = {"r_inv", K_LIST, false},
  [HK_LOGLIK] = {"loglik", K_LIST, false},
  [HK_ILLUM] = {"illuminant", K_LIST, false, 2},
  [HK_NOISE] = {"noise_sigma", K_LIST, false, 3},
  [HK_NOISE_EXP] = {"noise_exponent", K_LIST, false, 4},
  [CK_QE] = {"q_e", K_LIST, true},
  [CK_HN] = {"h_n", K_LIST, true},
  [CK_COV] = {"cov", K_LIST, true},
  [CK_CMEAN] = {"chroma_mean", K_LIST, true},
  [CK_CVAR] = {"chroma_var", K_LIST, true},
  [CK_WEIGHT] = {"weight", K_LIST, true},
  [CK_USAGE] = {"usage", K_LIST, true},
  [CK_LEARNED] = {"learned", K_BOOL, true},
};

typedef struct {
  int line;                 /* 0: not seen */
  int n;                    /* number of values */
  double v[MAX_VALUES];
  long iv;
  char s[sizeof ((cs_model *) 0)->name];
} key_val;

typedef struct {
  const char *path;
  char **errmsg;
  int line;
  int version;              /* the file's, 1..CS_MODEL_VERSION */
  key_val kv[N_KEYS];
} parser;

#define FAIL(P, LINE, ...) do { fail_at ((P), (LINE), __VA_ARGS__); return CS_ERR_FORMAT; } while (0)

static void fail_at (parser *p, int line, const char *fmt, ...)
    __attribute__ ((format (printf, 3, 4)));

static void
fail_at (parser *p, int line, const char *fmt, ...)
{
  if (!p->errmsg)
    return;
  char body[256];
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (body, sizeof body, fmt, ap);
  va_end (ap);
  cs_model_set_error (p->errmsg, "%s:%d: %s", p->path, line, body);
}

static char *
trim (char *s)
{
  while (*s == ' ' || *s == '\t')
    s++;
  char *e = s + strlen (s);
  while (e > s && (e[-1] == ' ' || e[-1] == '\t' || e[-1] == '\r'))
    *--e = '\0';
  return s;
}

static bool
parse_double (const char *tok, double *out)
{
  for (const char *c = tok; *c; c++)
    if (!strchr ("0123456789+-.eE", *c))
      return false;
  char *end;
  errno = 0;
  double v = strtod (tok, &end);
  if (end == tok || *end != '\0' || errno == ERANGE || !isfinite (v))
    return false;
  *out = v;
  return true;
}

static bool
parse_long (const char *tok, long *out)
{
  char *end;
  errno = 0;
  long v = strtol (tok, &end, 10);
  if (end == tok || *end != '\0' || errno == ERANGE)
    return false;
  *out = v;
  return true;
}

static cs_status
parse_value (parser *p, int k, char *val)
{
  key_val *kv = &p->kv[k];
  switch (keys[k].kind) {
    case K_STR:
      if (strlen (val) >= sizeof kv->s)
        FAIL (p, p->line, "value of '%s' is longer than %zu characters", keys[k].name,
            sizeof kv->s - 1);
      for (const char *c = val; *c; c++)
        if ((unsigned char) *c < 0x20 || *c == 0x7f)
          FAIL (p, p->line, "control character in '%s'", keys[k].name);
      strcpy (kv->s, val);
      return CS_OK;
    case K_INT:
    case K_BOOL:
      if (!parse_long (val, &kv->iv))
        FAIL (p, p->line, "'%s' needs an integer, found '%s'", keys[k].name, val);
      if (keys[k].kind == K_BOOL && kv->iv != 0 && kv->iv != 1)
        FAIL (p, p->line, "'%s' must be 0 or 1, found '%s'", keys[k].name, val);
      return CS_OK;
    case K_LIST: {
      kv->n = 0;
      char *save = NULL;
      for (char *tok = strtok_r (val, " \t", &save); tok; tok = strtok_r (NULL, " \t", &save)) {
        if (kv->n >= MAX_VALUES)
          FAIL (p, p->line, "too many values for '%s' (at most %d)", keys[k].name, MAX_VALUES);
        if (!parse_double (tok, &kv->v[kv->n]))
          FAIL (p, p->line, "'%s': '%s' is not a finite number", keys[k].name, tok);
        kv->n++;
      }
      return CS_OK;
    }
  }
  return CS_ERR_FORMAT;
}

/* Checks that every key of a section is present, with the right value count. */
static cs_status
check_counts (parser *p, bool cond, int ne, int here, const char *where)
{
  for (int k = 0; k < N_KEYS; k++) {
    if (keys[k].in_condition != cond)
      continue;
    key_val *kv = &p->kv[k];
    if (p->version < keys[k].since)
      continue;
    if (!kv->line)
      FAIL (p, here, "missing key '%s' in %s", keys[k].name, where);
    if (keys[k].kind != K_LIST)
      continue;
    int want;
    switch (k) {
      case HK_SV: case CK_QE: want = ne; break;
      case HK_SIGMA: case HK_RINV: want = 3 * ne; break;
      case HK_LOGLIK: want = -1; break;
      case CK_HN: case HK_ILLUM: want = 3; break;
      case CK_COV: want = 4; break;
      default: want = 1; break;
    }
    if (want < 0) {
      if (kv->n > CS_MODEL_MAX_CONDITIONS)
        FAIL (p, kv->line, "'%s' has %d values, at most %d", keys[k].name, kv->n,
            CS_MODEL_MAX_CONDITIONS);
    } else if (kv->n != want) {
      FAIL (p, kv->line, "'%s' needs %d value%s, found %d", keys[k].name, want,
          want == 1 ? "" : "s", kv->n);
    }
  }
  return CS_OK;
}

static cs_status
finish_header (parser *p, cs_model *m, int here)
{
  key_val *kv = p->kv;
  if (kv[HK_NE].line && (kv[HK_NE].iv < 1 || kv[HK_NE].iv > CS_MODEL_MAX_NE))
    FAIL (p, kv[HK_NE].line, "n_e = %ld is out of range 1..%d", kv[HK_NE].iv, CS_MODEL_MAX_NE);
  if (!kv[HK_NE].line)
    FAIL (p, here, "missing key 'n_e' in the header");
  int ne = (int) kv[HK_NE].iv;
  cs_status st = check_counts (p, false, ne, here, "the header");
  if (st != CS_OK)
    return st;
  if (kv[HK_NCOND].iv < 1 || kv[HK_NCOND].iv > CS_MODEL_MAX_CONDITIONS)
    FAIL (p, kv[HK_NCOND].line, "n_conditions = %ld is out of range 1..%d",
        kv[HK_NCOND].iv, CS_MODEL_MAX_CONDITIONS);
  if (kv[HK_NFRAMES].iv < 0 || kv[HK_NFRAMES].iv > 1000000000L)
    FAIL (p, kv[HK_NFRAMES].line, "n_frames = %ld is out of range", kv[HK_NFRAMES].iv);
  if (kv[HK_NPIXELS].iv < 0 || kv[HK_NPIXELS].iv > 1000000000L)
    FAIL (p, kv[HK_NPIXELS].line, "n_pixels = %ld is out of range", kv[HK_NPIXELS].iv);
  for (int e = 0; e < ne; e++)
    if (kv[HK_SV].v[e] < 0)
      FAIL (p, kv[HK_SV].line, "singular value %d is negative", e);
  strcpy (m->name, kv[HK_NAME].s);
  m->n_e = ne;
  m->n_conditions = (int) kv[HK_NCOND].iv;
  m->n_frames = (int) kv[HK_NFRAMES].iv;
  m->n_pixels = (int) kv[HK_NPIXELS].iv;
  for (int e = 0; e < ne; e++) {
    m->singular_values[e] = kv[HK_SV].v[e];
    for (int c = 0; c < 3; c++) {
      m->sigma_mean[e][c] = kv[HK_SIGMA].v[3 * e + c];
      m->r_inv[c][e] = kv[HK_RINV].v[c * ne + e];
    }
  }
  m->n_loglik = kv[HK_LOGLIK].n;
  for (int i = 0; i < m->n_loglik; i++)
    m->loglik[i] = kv[HK_LOGLIK].v[i];
  if (p->version >= 2) {
    const double *e = kv[HK_ILLUM].v;
    bool zero = e[0] == 0 && e[1] == 0 && e[2] == 0;
    if (!zero && !(e[0] > 0 && e[1] > 0 && e[2] > 0))
      FAIL (p, kv[HK_ILLUM].line, "illuminant needs three positive values or three zeros");
    for (int c = 0; c < 3; c++)
      m->illum[c] = e[c];
  }
  /* the camera noise (version 3: σ, 4: its exponent), each in [0, max] */
  static const struct {
    int key, since;
    double max;
    const char *what;
  } noise[2] = {
    { HK_NOISE, 3, CS_MODEL_MAX_NOISE_SIGMA, "0 (not calibrated) or in (0, " },
    { HK_NOISE_EXP, 4, CS_MODEL_MAX_NOISE_EXPONENT, "in [0, " },
  };
  double *const dst[2] = { &m->noise_sigma, &m->noise_exponent };
  m->noise_exponent = CS_MODEL_NOISE_EXPONENT_DEFAULT;
  for (int i = 0; i < 2; i++) {
    if (p->version < noise[i].since)
      continue;
    const double x = kv[noise[i].key].v[0];
    if (!(x >= 0 && x <= noise[i].max))
      FAIL (p, kv[noise[i].key].line, "%s must be %s%g]", keys[noise[i].key].name,
          noise[i].what, noise[i].max);
    *dst[i] = x;
  }
  return CS_OK;
}

static cs_status
finish_condition (parser *p, cs_model *m, int idx, int here)
{
  char where[40];
  snprintf (where, sizeof where, "[condition %d]", idx);
  cs_status st = check_counts (p, true, m->n_e, here, where);
  if (st != CS_OK)
    return st;
  key_val *kv = p->kv;
  cs_condition *c = &m->cond[idx];
  for (int e = 0; e < m->n_e; e++)
    c->q_e[e] = kv[CK_QE].v[e];
  double hs = 0;
  for (int k = 0; k < 3; k++) {
    c->h_n[k] = kv[CK_HN].v[k];
    if (c->h_n[k] < 0 || c->h_n[k] > 1)
      FAIL (p, kv[CK_HN].line, "h_n component %d = %g is outside [0, 1]", k, c->h_n[k]);
    hs += c->h_n[k];
  }
  if (fabs (hs - 1.0) > 1e-6)
    FAIL (p, kv[CK_HN].line, "h_n sums to %.9g, not 1", hs);
  const double *v = kv[CK_COV].v;
  c->cov[0][0] = v[0]; c->cov[0][1] = v[1]; c->cov[1][0] = v[2]; c->cov[1][1] = v[3];
  if (fabs (v[1] - v[2]) > 1e-9 * (fabs (v[0]) + fabs (v[3])))
    FAIL (p, kv[CK_COV].line, "cov is not symmetric (%g vs %g)", v[1], v[2]);
  if (!(v[0] > 0) || !(v[3] > 0) || !(v[0] * v[3] - v[1] * v[2] > 0))
    FAIL (p, kv[CK_COV].line, "cov is not positive definite");
  c->chroma_mean = kv[CK_CMEAN].v[0];
  c->chroma_var = kv[CK_CVAR].v[0];
  c->weight = kv[CK_WEIGHT].v[0];
  c->usage = kv[CK_USAGE].v[0];
  c->learned = kv[CK_LEARNED].iv != 0;
  if (c->chroma_mean < 0)
    FAIL (p, kv[CK_CMEAN].line, "chroma_mean is negative");
  if (c->chroma_var < 0)
    FAIL (p, kv[CK_CVAR].line, "chroma_var is negative");
  if (c->weight < 0)
    FAIL (p, kv[CK_WEIGHT].line, "weight is negative");
  if (c->usage < 0)
    FAIL (p, kv[CK_USAGE].line, "usage is negative");
  for (int k = 0; k < N_KEYS; k++)
    if (keys[k].in_condition)
      p->kv[k].line = 0;
  return CS_OK;
}

static cs_status
parse_text (const char *text, size_t len, const char *path, cs_model *m, char **errmsg)
{
  parser *p = calloc (1, sizeof *p);
  if (!p)
    return CS_ERR_NOMEM;
  p->path = path;
  p->errmsg = errmsg;
  cs_status st = CS_OK;
  size_t pos = 0;
  char *line = NULL;
  size_t cap = 0;
  enum { S_MAGIC, S_HEADER, S_COND, S_END } state = S_MAGIC;
  int cond = -1; /* current condition block */
  int end_line = 0;
  memset (m, 0, sizeof *m);

  if (memchr (text, '\0', len)) {
    size_t nul = (const char *) memchr (text, '\0', len) - text;
    int ln = 1;
    for (size_t i = 0; i < nul; i++)
      ln += text[i] == '\n';
    fail_at (p, ln, "NUL byte in the file");
    st = CS_ERR_FORMAT;
    goto out;
  }
  while (pos < len) {
    const char *nl = memchr (text + pos, '\n', len - pos);
    size_t n = nl ? (size_t) (nl - (text + pos)) : len - pos;
    if (n + 1 > cap) {
      char *nb = realloc (line, n + 1);
      if (!nb) {
        st = CS_ERR_NOMEM;
        goto out;
      }
      line = nb;
      cap = n + 1;
    }
    memcpy (line, text + pos, n);
    line[n] = '\0';
    pos += n + (nl ? 1 : 0);
    p->line++;
    char *s = trim (line);

    if (state == S_MAGIC) {
      long ver;
      size_t ml = strlen (MAGIC);
      if (strncmp (s, MAGIC, ml) != 0 || (s[ml] != ' ' && s[ml] != '\t')) {
        fail_at (p, p->line, "not a colorservo model (expected '" MAGIC " %d')",
            CS_MODEL_VERSION);
        st = CS_ERR_FORMAT;
        goto out;
      }
      char *vs = trim (s + ml);
      if (!parse_long (vs, &ver)) {
        fail_at (p, p->line, "bad version '%s' in the header", vs);
        st = CS_ERR_FORMAT;
        goto out;
      }
      if (ver < 1 || ver > CS_MODEL_VERSION) {
        fail_at (p, p->line, "unsupported model version %ld (this library reads 1..%d)",
            ver, CS_MODEL_VERSION);
        st = CS_ERR_VERSION;
        goto out;
      }
      p->version = (int) ver;
      state = S_HEADER;
      continue;
    }
    if (*s == '\0' || *s == '#')
      continue;
    if (state == S_END) {
      fail_at (p, p->line, "text after 'end' (line %d)", end_line);
      st = CS_ERR_FORMAT;
      goto out;
    }
    if (strcmp (s, "end") == 0 || *s == '[') {
      /* Close the current section. */
      if (state == S_HEADER)
        st = finish_header (p, m, p->line);
      else
        st = finish_condition (p, m, cond, p->line);
      if (st != CS_OK)
        goto out;
      if (*s == '[') {
        int idx = -1, used = -1;
        if (sscanf (s, "[condition %d ]%n", &idx, &used) != 1 || used < 0 || s[used] != '\0') {
          fail_at (p, p->line, "bad section header '%s' (expected '[condition N]')", s);
          st = CS_ERR_FORMAT;
          goto out;
        }
        if (idx != cond + 1) {
          fail_at (p, p->line, "expected [condition %d], found [condition %d]", cond + 1, idx);
          st = CS_ERR_FORMAT;
          goto out;
        }
        if (idx >= m->n_conditions) {
          fail_at (p, p->line, "[condition %d] but n_conditions = %d", idx, m->n_conditions);
          st = CS_ERR_FORMAT;
          goto out;
        }
        cond = idx;
        state = S_COND;
      } else {
        if (cond + 1 != m->n_conditions) {
          fail_at (p, p->line, "missing [condition %d] (n_conditions = %d)", cond + 1,
              m->n_conditions);
          st = CS_ERR_FORMAT;
          goto out;
        }
        end_line = p->line;
        state = S_END;
      }
      continue;
    }
    char *eq = strchr (s, '=');
    if (!eq) {
      fail_at (p, p->line, "expected 'key = value', found '%.40s'", s);
      st = CS_ERR_FORMAT;
      goto out;
    }
    *eq = '\0';
    char *key = trim (s), *val = trim (eq + 1);
    int k;
    for (k = 0; k < N_KEYS; k++)
      if (strcmp (key, keys[k].name) == 0)
        break;
    if (k == N_KEYS || p->version < keys[k].since) {
      fail_at (p, p->line, "unknown key '%.40s'", key);
      st = CS_ERR_FORMAT;
      goto out;
    }
    if (keys[k].in_condition != (state == S_COND)) {
      fail_at (p, p->line, "key '%s' belongs %s", key,
          keys[k].in_condition ? "in a [condition N] block" : "in the header, before the first [condition N]");
      st = CS_ERR_FORMAT;
      goto out;
    }
    if (p->kv[k].line) {
      fail_at (p, p->line, "duplicate key '%s' (first on line %d)", key, p->kv[k].line);
      st = CS_ERR_FORMAT;
      goto out;
    }
    p->kv[k].line = p->line;
    st = parse_value (p, k, val);
    if (st != CS_OK)
      goto out;
  }
  if (state == S_MAGIC) {
    fail_at (p, 1, "empty file (expected '" MAGIC " %d')", CS_MODEL_VERSION);
    st = CS_ERR_FORMAT;
    goto out;
  }
  if (state != S_END) {
    fail_at (p, p->line, "unexpected end of file: no 'end' line (truncated?)");
    st = CS_ERR_FORMAT;
    goto out;
  }
  m->version = p->version;     /* the file's: 1 .. CS_MODEL_VERSION */
  {
    double ws = 0;
    for (int i = 0; i < m->n_conditions; i++)
      ws += m->cond[i].weight;
    if (fabs (ws - 1.0) > 1e-9) {
      fail_at (p, end_line, "condition weights sum to %.12g, not 1", ws);
      st = CS_ERR_FORMAT;
      goto out;
    }
  }
  if (cs_model_validate (m) != CS_OK) {
    fail_at (p, end_line, "inconsistent model");
    st = CS_ERR_FORMAT;
  }
out:
  if (st != CS_OK)
    memset (m, 0, sizeof *m);
  free (line);
  free (p);
  return st;
}

cs_status
cs_model_parse (const char *text, size_t len, cs_model *m, char **errmsg)
{
  if (errmsg)
    *errmsg = NULL;
  if ((!text && len) || !m) {
    cs_model_set_error (errmsg, "cs_model_parse: NULL argument");
    return CS_ERR_ARG;
  }
  c_locale_scope loc;
  c_locale_enter (&loc);
  cs_status st = parse_text (text ? text : "", len, "<memory>", m, errmsg);
  c_locale_leave (&loc);
  return st;
}

cs_status
cs_model_load (const char *path, cs_model *m, char **errmsg)
{
  if (errmsg)
    *errmsg = NULL;
  if (!path || !m) {
    cs_model_set_error (errmsg, "cs_model_load: NULL argument");
    return CS_ERR_ARG;
  }
  memset (m, 0, sizeof *m);
  FILE *fp = fopen (path, "rb");
  if (!fp) {
    cs_model_set_error (errmsg, "%s: cannot open: %s", path, strerror (errno));
    return CS_ERR_IO;
  }
  size_t cap = 8192, len = 0;
  char *buf = malloc (cap);
  if (!buf) {
    fclose (fp);
    return CS_ERR_NOMEM;
  }
  for (;;) {
    if (len == cap) {
      if (cap >= (16u << 20)) {
        free (buf);
        fclose (fp);
        cs_model_set_error (errmsg, "%s: file too large for a model", path);
        return CS_ERR_FORMAT;
      }
      char *nb = realloc (buf, cap * 2);
      if (!nb) {
        free (buf);
        fclose (fp);
        return CS_ERR_NOMEM;
      }
      buf = nb;
      cap *= 2;
    }
    size_t r = fread (buf + len, 1, cap - len, fp);
    len += r;
    if (r == 0)
      break;
  }
  int rerr = ferror (fp);
  fclose (fp);
  if (rerr) {
    free (buf);
    cs_model_set_error (errmsg, "%s: read error", path);
    return CS_ERR_IO;
  }
  c_locale_scope loc;
  c_locale_enter (&loc);
  cs_status st = parse_text (buf, len, path, m, errmsg);
  c_locale_leave (&loc);
  free (buf);
  return st;
}
