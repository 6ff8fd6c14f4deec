/* tests/model/file.c — the model file (lib/model/FORMAT.md): exact round trip and a
 * strict reader (truncated, corrupt, wrong-version files give the right code and a
 * message naming the file and the line). */
#define _GNU_SOURCE
#include <check.h>
#include <locale.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "colorservo/model.h"

/* A valid model with awkward numbers (not representable in short decimals). */
static void
make_model (cs_model *m)
{
  memset (m, 0, sizeof *m);
  m->version = CS_MODEL_VERSION;
  m->n_e = 10;
  m->n_conditions = 3;
  m->n_frames = 300;
  m->n_pixels = 64;
  strcpy (m->name, "orange ball, hall B");
  for (int e = 0; e < m->n_e; e++) {
    m->singular_values[e] = 100.0 / (e + 1) + M_PI * 1e-7;
    for (int c = 0; c < 3; c++) {
      m->sigma_mean[e][c] = sin (e * 3 + c + 0.1) / 3.0;
      m->r_inv[c][e] = cos (e * 7 + c) * 1e3 / 7.0;
    }
  }
  m->n_loglik = 4;
  for (int i = 0; i < 4; i++)
    m->loglik[i] = -1.0 / 3.0 + i * 1.1;
  const double w[3] = {0.5, 1.0 / 3.0, 1.0 / 6.0};
  for (int n = 0; n < 3; n++) {
    cs_condition *c = &m->cond[n];
    for (int e = 0; e < m->n_e; e++)
      c->q_e[e] = exp (-e) * (n + 1) / 3.0;
    c->h_n[0] = 0.1 * (n + 1) / 3.0;
    c->h_n[1] = 0.5;
    c->h_n[2] = 1.0 - c->h_n[0] - c->h_n[1];
    c->cov[0][0] = 1e-3 / 3.0;
    c->cov[1][1] = 2e-3 / 7.0;
    c->cov[0][1] = c->cov[1][0] = -1e-4 / 9.0;
    c->chroma_mean = 0.7 + n / 11.0;
    c->chroma_var = 1e-3 / 13.0;
    c->weight = w[n];
    c->usage = 1234.5 * n;
    c->learned = n != 2;
  }
}

static char tmpdir[256];

static void
setup (void)
{
  const char *base = getenv ("TMPDIR");
  snprintf (tmpdir, sizeof tmpdir, "%s/cs-model-file-XXXXXX", base ? base : "/tmp");
  ck_assert_ptr_nonnull (mkdtemp (tmpdir));
}

static void
teardown (void)
{
  char cmd[300];
  snprintf (cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
  if (system (cmd) != 0)
    fprintf (stderr, "could not remove %s\n", tmpdir);
}

static char *
model_text (const cs_model *m, size_t *len)
{
  char path[300];
  snprintf (path, sizeof path, "%s/text.csm", tmpdir);
  char *err = NULL;
  ck_assert_int_eq (cs_model_save (m, path, &err), CS_OK);
  ck_assert_ptr_null (err);
  FILE *fp = fopen (path, "rb");
  ck_assert_ptr_nonnull (fp);
  static char buf[65536];
  *len = fread (buf, 1, sizeof buf - 1, fp);
  buf[*len] = '\0';
  fclose (fp);
  return buf;
}

static double
relerr (double a, double b)
{
  double d = fabs (a - b), s = fmax (fabs (a), fabs (b));
  return s > 0 ? d / s : d;
}

static double
max_relerr (const cs_model *a, const cs_model *b)
{
  double w = 0;
  for (int e = 0; e < a->n_e; e++) {
    w = fmax (w, relerr (a->singular_values[e], b->singular_values[e]));
    for (int c = 0; c < 3; c++) {
      w = fmax (w, relerr (a->sigma_mean[e][c], b->sigma_mean[e][c]));
      w = fmax (w, relerr (a->r_inv[c][e], b->r_inv[c][e]));
    }
  }
  for (int i = 0; i < a->n_loglik; i++)
    w = fmax (w, relerr (a->loglik[i], b->loglik[i]));
  for (int c = 0; c < 3; c++)
    w = fmax (w, relerr (a->illum[c], b->illum[c]));
  for (int n = 0; n < a->n_conditions; n++) {
    const cs_condition *x = &a->cond[n], *y = &b->cond[n];
    for (int e = 0; e < a->n_e; e++)
      w = fmax (w, relerr (x->q_e[e], y->q_e[e]));
    for (int c = 0; c < 3; c++)
      w = fmax (w, relerr (x->h_n[c], y->h_n[c]));
    for (int i = 0; i < 4; i++)
      w = fmax (w, relerr (x->cov[i / 2][i % 2], y->cov[i / 2][i % 2]));
    w = fmax (w, relerr (x->chroma_mean, y->chroma_mean));
    w = fmax (w, relerr (x->chroma_var, y->chroma_var));
    w = fmax (w, relerr (x->weight, y->weight));
    w = fmax (w, relerr (x->usage, y->usage));
  }
  return w;
}

START_TEST (test_round_trip)
{
  cs_model m, r;
  make_model (&m);
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
  char path[300];
  snprintf (path, sizeof path, "%s/ball.csm", tmpdir);
  char *err = (char *) 0x1;
  ck_assert_int_eq (cs_model_save (&m, path, &err), CS_OK);
  ck_assert_ptr_null (err);
  ck_assert_int_eq (cs_model_load (path, &r, &err), CS_OK);
  ck_assert_ptr_null (err);
  double e = max_relerr (&m, &r);
  printf ("model/file: round-trip max relative error %.3g\n", e);
  fflush (stdout);
  ck_assert_double_le (e, 1e-12);
  ck_assert_int_eq (r.version, m.version);
  ck_assert_int_eq (r.n_e, m.n_e);
  ck_assert_int_eq (r.n_conditions, m.n_conditions);
  ck_assert_int_eq (r.n_frames, m.n_frames);
  ck_assert_int_eq (r.n_pixels, m.n_pixels);
  ck_assert_int_eq (r.n_loglik, m.n_loglik);
  ck_assert_str_eq (r.name, m.name);
  for (int n = 0; n < 3; n++)
    ck_assert_int_eq (r.cond[n].learned, m.cond[n].learned);
  /* %.17g round trips exactly. */
  ck_assert_int_eq (memcmp (&m, &r, sizeof m), 0);
}
END_TEST

/* A process locale with a decimal comma must not change the file. */
START_TEST (test_locale)
{
  cs_model m, r;
  make_model (&m);
  size_t len;
  char *text = strdup (model_text (&m, &len));
  const char *locs[] = {"de_DE.UTF-8", "fr_FR.UTF-8", "de_DE", "C.UTF-8"};
  const char *got = NULL;
  for (size_t i = 0; i < sizeof locs / sizeof *locs && !got; i++)
    got = setlocale (LC_ALL, locs[i]);
  size_t len2;
  char *text2 = model_text (&m, &len2);
  ck_assert_uint_eq (len, len2);
  ck_assert_int_eq (memcmp (text, text2, len), 0);
  ck_assert_int_eq (cs_model_parse (text, len, &r, NULL), CS_OK);
  ck_assert_double_le (max_relerr (&m, &r), 1e-12);
  setlocale (LC_ALL, "C");
  free (text);
}
END_TEST

/* Replaces the first occurrence of `from` by `to` in the saved text; parses it;
 * checks the code and that the message names the source and `line`. */
static void
expect_error (const char *from, const char *to, cs_status want, int line,
    const char *needle)
{
  cs_model m, r;
  make_model (&m);
  size_t len;
  char *text = model_text (&m, &len);
  char *buf = malloc (len + strlen (to) + 1);
  char *at = strstr (text, from);
  ck_assert_msg (at != NULL, "'%s' not in the model text", from);
  size_t pre = (size_t) (at - text);
  memcpy (buf, text, pre);
  strcpy (buf + pre, to);
  strcat (buf, at + strlen (from));
  char *err = NULL;
  cs_status st = cs_model_parse (buf, strlen (buf), &r, &err);
  ck_assert_msg (st == want, "'%s' -> '%s': got %d (%s), want %d", from, to, st,
      err ? err : "-", want);
  ck_assert_ptr_nonnull (err);
  char loc[400];
  snprintf (loc, sizeof loc, "<memory>:%d:", line);
  ck_assert_msg (strstr (err, loc) == err, "message '%s' lacks '%s'", err, loc);
  if (needle)
    ck_assert_msg (strstr (err, needle), "message '%s' lacks '%s'", err, needle);
  /* The same through a file: the message names the path. */
  char path[300];
  snprintf (path, sizeof path, "%s/bad.csm", tmpdir);
  FILE *fp = fopen (path, "wb");
  fwrite (buf, 1, strlen (buf), fp);
  fclose (fp);
  free (err);
  err = NULL;
  ck_assert_int_eq (cs_model_load (path, &r, &err), want);
  snprintf (loc, sizeof loc, "%s:%d:", path, line);
  ck_assert_msg (err && strstr (err, loc) == err, "message '%s' lacks '%s'", err, loc);
  free (err);
  free (buf);
  /* A failed parse leaves the model zeroed. */
  ck_assert_int_eq (r.n_conditions, 0);
}

/* Line numbers of the saved text (see write_model): 1 header, 2 comment, 3 name,
 * 4 n_e, 5 n_conditions, 6 n_frames, 7 n_pixels, 8 singular_values, 9 comment,
 * 10 sigma_mean, 11 comment, 12 r_inv, 13 loglik, 14 illuminant, 15 noise_sigma,
 * 16 noise_exponent, 17 blank, 18 [condition 0], 19 q_e, 20 h_n, 21 cov, 22
 * chroma_mean, 23 chroma_var, 24 weight, 25 usage, 26 learned, 27 blank, 28 [condition
 * 1] … 38 [condition 2] … 47 blank, 48 end. */
START_TEST (test_corrupt)
{
  expect_error ("colorservo-model 4", "colorservo-model 5", CS_ERR_VERSION, 1, "version 5");
  expect_error ("colorservo-model 4", "colorservo-model 0", CS_ERR_VERSION, 1, "version");
  expect_error ("colorservo-model 4", "colorservo-model one", CS_ERR_FORMAT, 1, "version");
  expect_error ("colorservo-model 4", "colourservo-model 4", CS_ERR_FORMAT, 1, "not a colorservo model");
  expect_error ("n_e = 10", "n_e = 17", CS_ERR_FORMAT, 4, "n_e");
  expect_error ("n_e = 10", "n_e = 9", CS_ERR_FORMAT, 8, "singular_values");
  expect_error ("n_e = 10", "n_e = ten", CS_ERR_FORMAT, 4, "integer");
  expect_error ("n_conditions = 3", "n_conditions = 4", CS_ERR_FORMAT, 48, "missing [condition 3]");
  expect_error ("n_conditions = 3", "n_conditions = 2", CS_ERR_FORMAT, 38, "n_conditions = 2");
  expect_error ("n_conditions = 3", "n_conditions = 0", CS_ERR_FORMAT, 5, "out of range");
  expect_error ("n_frames = 300", "n_frames = 300\nn_frames = 301", CS_ERR_FORMAT, 7, "duplicate key 'n_frames' (first on line 6)");
  expect_error ("n_pixels = 64\n", "", CS_ERR_FORMAT, 17, "missing key 'n_pixels'");
  expect_error ("n_pixels = 64", "n_pixel = 64", CS_ERR_FORMAT, 7, "unknown key");
  expect_error ("n_pixels = 64", "n_pixels 64", CS_ERR_FORMAT, 7, "key = value");
  expect_error ("\n[condition 1]", "\nweight = 1\n[condition 1]", CS_ERR_FORMAT, 28, "duplicate key 'weight'");
  expect_error ("[condition 1]", "[condition 2]", CS_ERR_FORMAT, 28, "expected [condition 1]");
  expect_error ("[condition 1]", "[condition 0]", CS_ERR_FORMAT, 28, "expected [condition 1]");
  expect_error ("[condition 1]", "[condition 1", CS_ERR_FORMAT, 28, "section");
  expect_error ("[condition 0]\n", "", CS_ERR_FORMAT, 18, "belongs in a [condition N] block");
  expect_error ("h_n = ", "h_n = 0.1 ", CS_ERR_FORMAT, 20, "h_n");
  expect_error ("h_n = ", "h_n = nan ", CS_ERR_FORMAT, 20, "not a finite number");
  expect_error ("h_n = ", "h_n = inf ", CS_ERR_FORMAT, 20, "not a finite number");
  expect_error ("h_n = ", "h_n = 1e999 ", CS_ERR_FORMAT, 20, "not a finite number");
  expect_error ("h_n = ", "h_n = 0x1p-3 ", CS_ERR_FORMAT, 20, "not a finite number");
  expect_error ("h_n = ", "h_n = 0.1.2 ", CS_ERR_FORMAT, 20, "not a finite number");
  expect_error ("cov = ", "cov = -1 ", CS_ERR_FORMAT, 21, "cov");
  expect_error ("cov = ", "cov = 1 1 1 1 ", CS_ERR_FORMAT, 21, "'cov' needs 4 values");
  expect_error ("chroma_var = ", "chroma_var = -", CS_ERR_FORMAT, 23, "chroma_var");
  expect_error ("weight = 0.5", "weight = 0.6", CS_ERR_FORMAT, 48, "weights sum");
  expect_error ("weight = 0.5", "weight = -0.5", CS_ERR_FORMAT, 24, "weight is negative");
  expect_error ("learned = 1", "learned = 2", CS_ERR_FORMAT, 26, "0 or 1");
  expect_error ("usage = 0\n", "", CS_ERR_FORMAT, 27, "missing key 'usage' in [condition 0]");
  expect_error ("\nend\n", "\nend\nn_e = 3\n", CS_ERR_FORMAT, 49, "after 'end'");
  expect_error ("\nend\n", "\n", CS_ERR_FORMAT, 47, "truncated");
  expect_error ("name = orange", "name = or\001ange", CS_ERR_FORMAT, 3, "control character");
}
END_TEST

/* Non-SPD covariances are rejected with the line of the cov key. */
START_TEST (test_non_spd)
{
  cs_model m;
  make_model (&m);
  size_t len;
  char *text = model_text (&m, &len);
  char *at = strstr (text, "cov = ");
  ck_assert_ptr_nonnull (at);
  char *eol = strchr (at, '\n');
  const char *bad[] = {
    "cov = 1e-3 2e-3 2e-3 1e-3",   /* det < 0 */
    "cov = 1e-3 1e-4 2e-4 1e-3",   /* not symmetric */
    "cov = 0 0 0 1e-3",            /* singular */
    "cov = -1e-3 0 0 -1e-3",       /* negative definite */
  };
  for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
    char buf[65536];
    size_t pre = (size_t) (at - text);
    memcpy (buf, text, pre);
    strcpy (buf + pre, bad[i]);
    strcat (buf, eol);
    char *err = NULL;
    cs_model r;
    ck_assert_int_eq (cs_model_parse (buf, strlen (buf), &r, &err), CS_ERR_FORMAT);
    ck_assert_msg (strstr (err, "<memory>:21:") == err, "%s", err);
    ck_assert_ptr_nonnull (strstr (err, "cov"));
    free (err);
  }
}
END_TEST

/* Every truncation of a valid file is an error (never a crash, never CS_OK). */
START_TEST (test_truncated)
{
  cs_model m, r;
  make_model (&m);
  size_t len;
  char *text = model_text (&m, &len);
  int fails = 0;
  for (size_t cut = 0; cut + 1 < len; cut++) {
    char *err = NULL;
    cs_status st = cs_model_parse (text, cut, &r, &err);
    /* Cutting only the final newline leaves a complete file. */
    if (st == CS_OK) {
      ck_assert_uint_ge (cut, len - 1);
      continue;
    }
    ck_assert_int_eq (st, CS_ERR_FORMAT);
    ck_assert_ptr_nonnull (err);
    ck_assert_ptr_nonnull (strstr (err, "<memory>:"));
    free (err);
    fails++;
  }
  ck_assert_int_eq (fails, (int) len - 1);
  ck_assert_int_eq (cs_model_parse (text, len, &r, NULL), CS_OK);
  /* Embedded NUL. */
  char buf[65536];
  memcpy (buf, text, len);
  buf[100] = '\0';
  char *err = NULL;
  ck_assert_int_eq (cs_model_parse (buf, len, &r, &err), CS_ERR_FORMAT);
  ck_assert_ptr_nonnull (strstr (err, "NUL"));
  free (err);
  err = NULL;
  ck_assert_int_eq (cs_model_parse ("", 0, &r, &err), CS_ERR_FORMAT);
  ck_assert_ptr_nonnull (strstr (err, "<memory>:1:"));
  free (err);
}
END_TEST

START_TEST (test_io_and_args)
{
  cs_model m, r;
  make_model (&m);
  char *err = NULL;
  char path[300];
  snprintf (path, sizeof path, "%s/missing/x.csm", tmpdir);
  ck_assert_int_eq (cs_model_save (&m, path, &err), CS_ERR_IO);
  ck_assert_ptr_nonnull (strstr (err, path));
  free (err);
  err = NULL;
  ck_assert_int_eq (cs_model_load (path, &r, &err), CS_ERR_IO);
  ck_assert_ptr_nonnull (strstr (err, path));
  free (err);
  ck_assert_int_eq (cs_model_load (NULL, &r, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_load (path, NULL, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_parse (NULL, 10, &r, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_save (NULL, path, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_validate (NULL), CS_ERR_ARG);
  /* An invalid model is refused by save and by validate. */
  snprintf (path, sizeof path, "%s/x.csm", tmpdir);
  cs_model b = m;
  b.cond[1].weight = 0.9;
  ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  ck_assert_int_eq (cs_model_save (&b, path, NULL), CS_ERR_ARG);
  ck_assert_int_ne (access (path, F_OK), 0);
  b = m; b.n_e = 0;                     ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.n_conditions = 33;           ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.version = 5;                 ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.cond[0].cov[0][1] = 1;       ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.cond[0].h_n[0] = NAN;        ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.cond[0].h_n[0] += 0.1;       ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.r_inv[1][2] = INFINITY;      ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.n_loglik = -1;               ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.noise_sigma = -1;            ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.noise_sigma = NAN;           ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.noise_sigma = 65;            ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.cond[2].usage = -1;          ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; b.name[3] = '\n';              ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  b = m; memset (b.name, 'x', sizeof b.name); ck_assert_int_eq (cs_model_validate (&b), CS_ERR_ARG);
  /* Saving over an existing file replaces it atomically. */
  ck_assert_int_eq (cs_model_save (&m, path, NULL), CS_OK);
  m.n_frames = 7;
  ck_assert_int_eq (cs_model_save (&m, path, NULL), CS_OK);
  ck_assert_int_eq (cs_model_load (path, &r, NULL), CS_OK);
  ck_assert_int_eq (r.n_frames, 7);
}
END_TEST

/* 3000 seeded random mutations (byte flips, deletions, duplicated lines) of a valid
 * file: the reader returns CS_OK only for a model that validates, otherwise
 * CS_ERR_FORMAT or CS_ERR_VERSION with a "<memory>:LINE:" message; never crashes. */
START_TEST (test_mutations)
{
  cs_model m, r;
  make_model (&m);
  size_t len;
  char *text = model_text (&m, &len);
  static char buf[70000];
  unsigned s = 12345;
  int ok = 0, bad = 0;
  for (int it = 0; it < 3000; it++) {
    memcpy (buf, text, len);
    size_t n = len;
    int edits = 1 + it % 3;
    for (int e = 0; e < edits; e++) {
      s = s * 1103515245u + 12345u;
      size_t at = (s >> 8) % n;
      s = s * 1103515245u + 12345u;
      switch ((s >> 16) % 4) {
        case 0: buf[at] = (char) (s >> 3); break;
        case 1: buf[at] = "0123456789.-e \n=#[]"[(s >> 5) % 20]; break;
        case 2: memmove (buf + at, buf + at + 1, n - at - 1); n--; break;
        default: {
          char *ls = memchr (buf + at, '\n', n - at);
          if (ls && n + (size_t) (ls - (buf + at)) < sizeof buf) {
            size_t l = (size_t) (ls - (buf + at)) + 1;
            memmove (buf + at + l, buf + at, n - at);
            n += l;
          }
        }
      }
    }
    char *err = NULL;
    cs_status st = cs_model_parse (buf, n, &r, &err);
    if (st == CS_OK) {
      ck_assert_int_eq (cs_model_validate (&r), CS_OK);
      ck_assert_ptr_null (err);
      ok++;
    } else {
      ck_assert_msg (st == CS_ERR_FORMAT || st == CS_ERR_VERSION, "status %d", st);
      ck_assert_ptr_nonnull (err);
      ck_assert_msg (strncmp (err, "<memory>:", 9) == 0, "%s", err);
      free (err);
      bad++;
    }
  }
  printf ("model/file: mutations: %d accepted (valid), %d rejected\n", ok, bad);
  fflush (stdout);
  ck_assert_int_gt (bad, 2000);
}
END_TEST

/* The example in lib/model/FORMAT.md is a valid file. */
/* The text of m with the lines of up to three keys removed and the version digit set
 * to v. */
static char *
versioned_text3 (const cs_model *m, const char *drop1, const char *drop2,
    const char *drop3, char v)
{
  size_t len;
  char *text = model_text (m, &len);
  static char out[65536];
  snprintf (out, sizeof out, "%s", text);
  const char *drop[3] = { drop1, drop2, drop3 };
  for (int k = 0; k < 3; k++) {
    if (!drop[k])
      continue;
    char *at = strstr (out, drop[k]);
    ck_assert_ptr_nonnull (at);
    char *eol = strchr (at, '\n');
    memmove (at, eol + 1, strlen (eol + 1) + 1);
  }
  out[17] = v;                   /* "colorservo-model 4" -> "colorservo-model v" */
  return out;
}

static char *
versioned_text (const cs_model *m, const char *drop1, const char *drop2, char v)
{
  return versioned_text3 (m, drop1, drop2, NULL, v);
}

static void
expect_key_error (const char *text, const char *what)
{
  cs_model r;
  char *err = NULL;
  ck_assert_int_eq (cs_model_parse (text, strlen (text), &r, &err), CS_ERR_FORMAT);
  ck_assert_msg (strstr (err, what) != NULL, "%s (expected %s)", err, what);
  free (err);
}

/* Version 2 added the learning light, version 3 the calibrated noise σ, version 4 its
 * exponent: older files (without those keys) still load, with the light unknown, the
 * noise not calibrated and the exponent the classifier's default; a key an older
 * version lacks is unknown there, and missing in the version that has it. */
START_TEST (test_versions)
{
  cs_model m, r;
  make_model (&m);
  m.illum[0] = 1.1;
  m.illum[1] = 0.95;
  m.illum[2] = 1.0 / (1.1 * 0.95);
  m.noise_sigma = 12;
  m.noise_exponent = 0.25;
  size_t len;
  char *text = model_text (&m, &len);
  ck_assert_ptr_nonnull (strstr (text, "colorservo-model 4\n"));
  ck_assert_int_eq (cs_model_parse (text, len, &r, NULL), CS_OK);
  ck_assert_double_eq_tol (r.illum[0], 1.1, 1e-15);
  ck_assert_double_eq_tol (r.illum[2], m.illum[2], 1e-15);
  ck_assert (r.noise_sigma == 12);
  ck_assert (r.noise_exponent == 0.25);
  /* version 3: the light and σ, the default exponent */
  char *t = versioned_text (&m, "noise_exponent = ", NULL, '3');
  ck_assert_int_eq (cs_model_parse (t, strlen (t), &r, NULL), CS_OK);
  ck_assert (r.noise_sigma == 12);
  ck_assert (r.noise_exponent == CS_MODEL_NOISE_EXPONENT_DEFAULT);
  ck_assert_int_eq (r.version, 3);
  /* version 2: the light, no noise */
  t = versioned_text (&m, "noise_sigma = ", "noise_exponent = ", '2');
  ck_assert_int_eq (cs_model_parse (t, strlen (t), &r, NULL), CS_OK);
  ck_assert_double_eq_tol (r.illum[0], 1.1, 1e-15);
  ck_assert (r.noise_sigma == 0);
  ck_assert (r.noise_exponent == CS_MODEL_NOISE_EXPONENT_DEFAULT);
  ck_assert_int_eq (r.version, 2);
  /* version 1: neither */
  t = versioned_text3 (&m, "noise_sigma = ", "noise_exponent = ", "illuminant = ", '1');
  ck_assert_int_eq (cs_model_parse (t, strlen (t), &r, NULL), CS_OK);
  ck_assert (r.illum[0] == 0 && r.illum[1] == 0 && r.illum[2] == 0);
  ck_assert (r.noise_sigma == 0);
  ck_assert_int_eq (r.version, 1);
  /* a later key in an earlier version: unknown; a key of the version missing */
  expect_key_error (versioned_text (&m, NULL, NULL, '3'), "unknown key 'noise_exponent'");
  expect_key_error (versioned_text (&m, "noise_exponent = ", NULL, '2'),
      "unknown key 'noise_sigma'");
  expect_key_error (versioned_text3 (&m, "noise_sigma = ", "noise_exponent = ", NULL, '1'),
      "unknown key 'illuminant'");
  expect_key_error (versioned_text (&m, "noise_exponent = ", NULL, '4'),
      "missing key 'noise_exponent'");
  expect_key_error (versioned_text (&m, "noise_sigma = ", "noise_exponent = ", '3'),
      "missing key 'noise_sigma'");
  expect_key_error (versioned_text3 (&m, "noise_sigma = ", "noise_exponent = ",
          "illuminant = ", '2'), "missing key 'illuminant'");
  /* bad values */
  m.noise_sigma = 0;
  t = model_text (&m, &len);
  static char bad[65536];
  char *at = strstr (t, "noise_sigma = ");
  ck_assert_ptr_nonnull (at);
  memcpy (bad, t, (size_t) (at - t));
  snprintf (bad + (at - t), sizeof bad - (size_t) (at - t), "noise_sigma = -2%s",
      strchr (at, '\n'));
  expect_key_error (bad, "noise_sigma must be 0");
  at = strstr (t, "noise_exponent = ");
  ck_assert_ptr_nonnull (at);
  memcpy (bad, t, (size_t) (at - t));
  snprintf (bad + (at - t), sizeof bad - (size_t) (at - t), "noise_exponent = 2.5%s",
      strchr (at, '\n'));
  expect_key_error (bad, "noise_exponent must be in [0, 2]");
  m.noise_exponent = -0.1;
  ck_assert_int_eq (cs_model_validate (&m), CS_ERR_ARG);
  m.noise_exponent = 2.1;
  ck_assert_int_eq (cs_model_validate (&m), CS_ERR_ARG);
  m.noise_exponent = 0.0;
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
  m.illum[1] = -1;
  ck_assert_int_eq (cs_model_validate (&m), CS_ERR_ARG);
  m.illum[0] = m.illum[1] = m.illum[2] = 0;
  ck_assert_int_eq (cs_model_validate (&m), CS_OK);
}
END_TEST

START_TEST (test_format_doc_example)
{
  const char *root = getenv ("CS_SOURCE_ROOT");
  if (!root)
    return;
  char path[512];
  snprintf (path, sizeof path, "%s/lib/model/FORMAT.md", root);
  FILE *fp = fopen (path, "rb");
  ck_assert_ptr_nonnull (fp);
  static char doc[65536];
  size_t n = fread (doc, 1, sizeof doc - 1, fp);
  fclose (fp);
  doc[n] = '\0';
  char *start = strstr (doc, "```\ncolorservo-model");
  ck_assert_ptr_nonnull (start);
  start += 4;
  char *stop = strstr (start, "```");
  ck_assert_ptr_nonnull (stop);
  cs_model m;
  char *err = NULL;
  cs_status st = cs_model_parse (start, (size_t) (stop - start), &m, &err);
  ck_assert_msg (st == CS_OK, "FORMAT.md example: %s", err ? err : "?");
  ck_assert_int_eq (m.n_e, 2);
  ck_assert_int_eq (m.n_conditions, 1);
  ck_assert_str_eq (m.name, "orange ball");
}
END_TEST

static Suite *
file_suite (void)
{
  Suite *s = suite_create ("model-file");
  TCase *tc = tcase_create ("file");
  tcase_add_checked_fixture (tc, setup, teardown);
  tcase_add_test (tc, test_round_trip);
  tcase_add_test (tc, test_locale);
  tcase_add_test (tc, test_corrupt);
  tcase_add_test (tc, test_non_spd);
  tcase_add_test (tc, test_truncated);
  tcase_add_test (tc, test_io_and_args);
  tcase_add_test (tc, test_format_doc_example);
  tcase_add_test (tc, test_versions);
  tcase_add_test (tc, test_mutations);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (file_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
