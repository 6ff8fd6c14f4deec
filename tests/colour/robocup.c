/* tests/colour/robocup.c — real light, cross-venue, on the robocup_ml subset
 * ($CS_SHARED_DATA/robocup_ml; exits 77 when absent).
 *
 * For each of three venues in turn — 20190606 De Locht, 20220715 Bangkok, 20230709
 * Bordeaux — a yellow-ball model is learned (cs_learner, SVD + EM) from the ball boxes
 * of every other labelled image of that venue, its colour noise calibrated on the
 * same images as colorservo-learn --labels does (noise.h "Calibration"), and an HSV
 * threshold is tuned on the same boxes (cs_hsv_tune). Both then detect the ball in the venue's held-out images
 * and in every image of the other two venues (the cross-venue figures: light, camera
 * response and white balance the model never saw). 20220716 and 20240222 are never
 * used here: they stayed out of the tuning loop (tests/model/learn_robocup.py scores
 * them once, with colorservo-learn --validate).
 *
 * Three ways to run the classifier over a venue's images:
 *  - "1 frame": reset per image, scored after one frame (floor-only background);
 *  - "sequence": the venue's images in order (per robot, in time) through one
 *    classifier that is never reset, each scored as it comes (the background
 *    histogram, p(o) and the map carried from image to image, as in a stream);
 *  - "sequence + update": the same with the paper's online update (2.2.3, eq. 13) as
 *    colorclassify update=true runs it (blob.h cs_target_update_model on every 10th
 *    frame that has a target): conditions of the new venue's ball learned from its
 *    detections.
 * Two scores per run:
 *  - components: every connected component of the mask (3×3 opening, ≥ 12 px) is a
 *    detection; a ball box is found when a detection box has IoU ≥ 0.5 with it, a
 *    detection matching no ball box is false (FP per image);
 *  - single target: the blob stage's target (cs_blob_find, then grown into its
 *    shaded part, cs_blob_grow_target, as colorclassify reports it; the HSV mask goes
 *    through the blob stage without growth): correct when its centre lies in a ball
 *    box; recall = correct / images with a ball, precision = correct / reported; the
 *    components are scored after the growth.
 * Asserted with the goal beside each figure (issue 12: found ≥ 0.90, ≤ 0.5 FP per
 * image, single-target recall and precision ≥ 0.90, better than HSV): what holds
 * today, so a regression fails and a gain shows as a tightening to make. */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "colorservo/noise.h"
#include "imgload.h"

#define MAX_BOX 16

typedef struct {
  char path[1200];
  int n;
  double rel[MAX_BOX][4];   /* YOLO cx cy w h, relative */
} item_t;

typedef struct {
  item_t *v;
  int n, cap;
} list_t;

static int
cmp_item (const void *a, const void *b)
{
  return strcmp (((const item_t *) a)->path, ((const item_t *) b)->path);
}

static void
read_labels (const char *jpg, item_t *it)
{
  char txt[1200];
  snprintf (txt, sizeof txt, "%s", jpg);
  char *dot = strrchr (txt, '.');
  if (!dot)
    return;
  strcpy (dot, ".txt");
  FILE *f = fopen (txt, "r");
  it->n = 0;
  if (!f)
    return;
  int cls;
  double cx, cy, w, h;
  while (fscanf (f, "%d %lf %lf %lf %lf", &cls, &cx, &cy, &w, &h) == 5)
    if (cls == 0 && it->n < MAX_BOX) {
      it->rel[it->n][0] = cx;
      it->rel[it->n][1] = cy;
      it->rel[it->n][2] = w;
      it->rel[it->n][3] = h;
      it->n++;
    }
  fclose (f);
}

/* All *.jpg of venue/<sub>/ (one level of sub-folders), sorted. */
static int
load_venue (const char *root, const char *venue, list_t *out)
{
  char dir[600];
  snprintf (dir, sizeof dir, "%s/%s", root, venue);
  DIR *d = opendir (dir);
  if (!d)
    return -1;
  struct dirent *e;
  while ((e = readdir (d))) {
    if (e->d_name[0] == '.')
      continue;
    char sub[900];
    snprintf (sub, sizeof sub, "%s/%s", dir, e->d_name);
    DIR *s = opendir (sub);
    if (!s)
      continue;
    struct dirent *f;
    while ((f = readdir (s))) {
      size_t L = strlen (f->d_name);
      if (L < 5 || strcmp (f->d_name + L - 4, ".jpg") != 0)
        continue;
      if (out->n == out->cap) {
        out->cap = out->cap ? 2 * out->cap : 256;
        out->v = realloc (out->v, (size_t) out->cap * sizeof *out->v);
      }
      item_t *it = &out->v[out->n++];
      snprintf (it->path, sizeof it->path, "%s/%s", sub, f->d_name);
      read_labels (it->path, it);
    }
    closedir (s);
  }
  closedir (d);
  qsort (out->v, (size_t) out->n, sizeof *out->v, cmp_item);
  return 0;
}

static cs_rect
box_px (const double rel[4], int w, int h)
{
  double x0 = (rel[0] - rel[2] / 2) * w, y0 = (rel[1] - rel[3] / 2) * h;
  cs_rect r = { (int) floor (x0), (int) floor (y0), (int) ceil (rel[2] * w),
    (int) ceil (rel[3] * h) };
  return cs_rect_clip (r, w, h);
}

static double
iou (cs_rect a, cs_rect b)
{
  int x0 = a.x > b.x ? a.x : b.x, y0 = a.y > b.y ? a.y : b.y;
  int x1 = a.x + a.width < b.x + b.width ? a.x + a.width : b.x + b.width;
  int y1 = a.y + a.height < b.y + b.height ? a.y + a.height : b.y + b.height;
  double in = (x1 > x0 && y1 > y0) ? (double) (x1 - x0) * (y1 - y0) : 0;
  double u = (double) a.width * a.height + (double) b.width * b.height - in;
  return u > 0 ? in / u : 0;
}

/* What holds today (asserted; the goals of issue 12 are printed beside them). With
 * the noise calibration (noise.h) the mask keeps the ball's well-coloured part and
 * drops the dark, weakly coloured pixels of the ball's shaded side with those of the
 * halls: false detections 149 → 14 per image (1 frame), 90 → 4.5 (sequence), the
 * single target's recall / precision 0.199 / 0.168 → 0.449 / 0.439 (1 frame) and
 * 0.269 / 0.220 → 0.536 / 0.613 (sequence), but fewer components cover a ball box
 * with IoU ≥ 0.5: found 0.386 → 0.166 (1 frame), 0.282 → 0.101 (sequence), now at
 * HSV's 0.161 instead of above it. Then the blob stage's roundness (blob.h step 3:
 * a half-lit ball is as round as a whole one) 1 frame 0.166 / 13.8 / 0.449 / 0.439
 * → 0.153 / 6.5 / 0.537 / 0.669, sequence 0.101 / 4.5 / 0.536 / 0.613 → 0.095 / 3.4
 * / 0.456 / 0.669 (Bangkok's calibration moved from σ 8 to 24). Then the target grown
 * into its shaded part where it does not fill its fitted shape (blob.h step 8):
 * found 0.153 → 0.266 (1 frame), 0.095 → 0.183 (sequence), now above HSV's 0.161;
 * FP 6.47 → 6.47, 3.35 → 3.28; single target 0.537 / 0.669 → 0.540 / 0.673, 0.456 /
 * 0.669 → 0.456 / 0.673; the correct targets' median diameter error 0.466 → 0.340,
 * 0.486 → 0.361 (HSV's 0.400). Growing every target: found 0.302 / 0.212, diameter
 * error 0.272 / 0.300, but single target 0.527 / 0.661, 0.440 / 0.657. Then a lost
 * target grown from the mask's best speck: single target 0.540 / 0.673 → 0.618 /
 * 0.686 (1 frame), 0.456 / 0.673 → 0.558 / 0.696 (sequence); found 0.268 / 0.184, FP
 * 6.55 / 3.38; the diameter error 0.372 / 0.407 over the correct targets, now with
 * more small balls among them. Then detected pixels teaching the background only
 * beside a dominant zone (classify.h "Stability"): sequence 0.184 / 3.38 / 0.558 /
 * 0.696 → 0.187 / 3.35 / 0.566 / 0.702, 1 frame unchanged. */
#define FOUND_1 0.25
#define FOUND_SEQ 0.17
#define DERR_1 0.40
#define DERR_SEQ 0.43
#define FP_1 8.0
#define FP_SEQ 4.2
#define REC_1 0.59
#define PREC_1 0.65
#define REC_SEQ 0.54
#define PREC_SEQ 0.67
#define KEEP_SEQ 0.65
#define BEAT_HSV 0.01
/* sequence + update: the most novel of 8 random patches offered (blob.h), measured
 * 0.203 / 3.42 / 0.594 / 0.709, recall 0.036 over the sequence (one patch: 0.195 /
 * 3.39 / 0.578 / 0.707, 0.020); with the dominant-zone rule 0.208 / 3.39 / 0.601 /
 * 0.715, 0.036 */
#define FOUND_UPD 0.19
#define FP_UPD 3.7
#define REC_UPD 0.58
#define PREC_UPD 0.69
#define UPD_GAIN 0.025
#define BEAT_HSV_REC 0.16
#define BEAT_HSV_PREC 0.20

#define MAX_DERR 1024

typedef struct {
  int images, balls, hits, false_det, with_ball, reported, correct;
  int updates;              /* conditions the online update added or replaced */
  int update_errors;        /* cs_target_update_model calls that failed */
  /* |2r − d| / d of the correct single targets on balls wholly inside the frame (d:
   * the box's larger side): the size cue of the distance (locate.h) */
  double derr[MAX_DERR];
  int n_derr;
} score_t;

/* Components of the mask as detections (IoU ≥ 0.5 with a ball box). */
static void
score_components (score_t *s, const item_t *it, int w, int h, const uint8_t *mask)
{
  int boxes[4 * 256];
  int n = imgload_components (mask, w, h, 12, boxes, 256);
  s->images++;
  s->balls += it->n;
  s->with_ball += it->n > 0;
  bool used[256] = { false };
  for (int k = 0; k < it->n; k++) {
    cs_rect g = box_px (it->rel[k], w, h);
    bool found = false;
    for (int d = 0; d < n; d++) {
      cs_rect db = { boxes[4 * d], boxes[4 * d + 1], boxes[4 * d + 2], boxes[4 * d + 3] };
      if (iou (db, g) >= 0.5) {
        found = true;
        used[d] = true;
      }
    }
    s->hits += found;
  }
  for (int d = 0; d < n; d++)
    s->false_det += !used[d];
}

/* The blob stage's single target: correct when its centre lies in a ball box. With
 * the classifier that made the mask (cls, img; NULL for HSV) the target grows into
 * its shaded part as colorclassify's does (blob.h step 8), in mask and prob. The
 * target goes to *out (may be NULL; lost when none was reported). */
static void
score_target (score_t *s, const item_t *it, int w, int h, cs_blob *blob,
    cs_classifier *cls, const cs_image *img, uint8_t *mask, uint8_t *prob, cs_target *out)
{
  cs_target t;
  if (out)
    out->lost = true;
  const cs_rect full = { 0, 0, w, h };
  if (cs_blob_find (blob, mask, w, prob, full, w, h, NULL, &t) != CS_OK)
    return;
  if (cls && cs_blob_grow_target (blob, cls, img, 0, 0, mask, prob, w, full, full, w, h,
          &t) != CS_OK)
    return;
  if (t.lost)
    return;
  if (out)
    *out = t;
  s->reported++;
  for (int k = 0; k < it->n; k++) {
    cs_rect g = box_px (it->rel[k], w, h);
    if (t.cx >= g.x && t.cx < g.x + g.width && t.cy >= g.y && t.cy < g.y + g.height) {
      s->correct++;
      const double d = g.width > g.height ? g.width : g.height;
      if (g.x > 0 && g.y > 0 && g.x + g.width < w && g.y + g.height < h
          && s->n_derr < MAX_DERR)
        s->derr[s->n_derr++] = fabs (2.0 * t.radius - d) / d;
      return;
    }
  }
}

static int
cmp_double (const void *a, const void *b)
{
  const double x = *(const double *) a, y = *(const double *) b;
  return x < y ? -1 : x > y;
}

/* The median diameter error of s (0 without samples). */
static double
median_derr (score_t *s)
{
  if (s->n_derr == 0)
    return 0.0;
  qsort (s->derr, (size_t) s->n_derr, sizeof s->derr[0], cmp_double);
  return s->derr[s->n_derr / 2];
}

static double
ratio (int a, int b)
{
  return b > 0 ? (double) a / b : 0.0;
}

/* The venue's labelled images, alternately for learning (even) and held out (odd). */
static bool
is_learning (const list_t *l, int i)
{
  int k = 0;
  for (int j = 0; j < i; j++)
    k += l->v[j].n > 0;
  return l->v[i].n > 0 && k % 2 == 0;
}

/* Learns the model and the HSV range from the learning boxes of venue l. */
static int
learn_venue (const list_t *l, cs_model *model, cs_hsv_range *hsv, int *patches)
{
  cs_learn_config lc;
  cs_learn_config_default (&lc);
  lc.min_frames = 15;
  const int min_box = 20;   /* px: smaller boxes give patches of rim and field */
  cs_learner *lr = NULL;
  if (cs_learner_create (&lc, &lr) != CS_OK)
    return -1;
  /* HSV collage: the learning boxes stacked, truth = the inner ellipse of half the
   * box size (the pixels the learner sees: the box corners and the rim are not ball) */
  int cw = 160, ch_cap = 160 * 400, ch = 0;
  uint8_t *col = calloc ((size_t) cw * ch_cap * 3, 1), *colt = calloc ((size_t) cw * ch_cap, 1);
  int used = 0;
  for (int i = 0; i < l->n; i++) {
    const item_t *it = &l->v[i];
    if (!is_learning (l, i))
      continue;
    int w, h;
    uint8_t *rgb = imgload_rgb (it->path, &w, &h);
    if (!rgb)
      continue;
    cs_image img = { rgb, w, h, 3 * w, CS_PIX_RGB };
    for (int k = 0; k < it->n; k++) {
      cs_rect b = box_px (it->rel[k], w, h);
      if (b.width < min_box || b.height < min_box)
        continue;
      /* the central half of the box lies inside the ball */
      cs_rect in = { b.x + b.width / 4, b.y + b.height / 4, b.width / 2, b.height / 2 };
      if (cs_learner_add_frame (lr, &img, in) == CS_OK)
        used++;
      if (b.width <= cw && ch + b.height <= ch_cap) {
        for (int y = 0; y < b.height; y++) {
          memcpy (col + ((size_t) (ch + y) * cw) * 3, rgb + ((size_t) (b.y + y) * w + b.x) * 3,
              (size_t) b.width * 3);
          for (int x = 0; x < b.width; x++) {
            double ex = (x + 0.5 - b.width / 2.0) / (b.width / 2.0);
            double ey = (y + 0.5 - b.height / 2.0) / (b.height / 2.0);
            colt[(size_t) (ch + y) * cw + x] = ex * ex + ey * ey <= 0.25 ? 255 : 0;
          }
        }
        ch += b.height;
      }
    }
    free (rgb);
  }
  cs_status st = cs_learner_finish (lr, model);
  cs_learner_destroy (lr);
  *patches = used;
  cs_image colimg = { col, cw, ch, cw * 3, CS_PIX_RGB };
  cs_status hs = ch > 0 ? cs_hsv_tune (&colimg, colt, cw, (cs_rect) { 0, 0, cw, ch }, 0.90,
      0.02, hsv) : CS_ERR_NODATA;
  free (col);
  free (colt);
  return st == CS_OK && hs == CS_OK ? 0 : -1;
}

typedef struct {
  score_t one, seq, upd, hsv;
} venue_score;
#define N_RUNS 4              /* one, seq, upd, hsv, in this order below */

/* The single target's F1 over images with a ball (recall) and reported targets. */
static double
target_f1 (const score_t *s)
{
  double r = ratio (s->correct, s->with_ball), p = ratio (s->correct, s->reported);
  return r + p > 0 ? 2 * r * p / (r + p) : 0.0;
}

/* Calibrates model->noise_sigma as colorservo-learn --labels does (noise.h
 * "Calibration", tools/validate.cpp): each σ of the grid over the venue's learning
 * images, each a still, scored by the blob stage's single target. Prints the trials. */
static int
calibrate_noise (const list_t *l, cs_model *model, cs_blob *blob)
{
  double f1[CS_NOISE_CAL_N];
  for (int k = 0; k < CS_NOISE_CAL_N; k++) {
    cs_model t = *model;
    t.noise_sigma = cs_noise_cal_sigma[k];
    cs_classifier_config cc;
    cs_classifier_config_default (&cc);
    cc.grow_ratio = 0;          /* the decision alone (tools/validate.h) */
    cs_classifier *cls = NULL;
    if (cs_classifier_create (&t, &cc, &cls) != CS_OK)
      return -1;
    score_t s = { 0 };
    for (int i = 0; i < l->n; i++) {
      if (!is_learning (l, i))
        continue;
      int w, h;
      uint8_t *rgb = imgload_rgb (l->v[i].path, &w, &h);
      uint8_t *prob = malloc ((size_t) w * h), *mask = malloc ((size_t) w * h);
      if (rgb && prob && mask) {
        cs_image img = { rgb, w, h, 3 * w, CS_PIX_RGB };
        cs_classifier_reset (cls);
        cs_classifier_run (cls, &img, (cs_rect) { 0, 0, w, h }, prob, mask, NULL, w, NULL);
        s.with_ball++;
        score_target (&s, &l->v[i], w, h, blob, NULL, NULL, mask, prob, NULL);
      }
      free (rgb);
      free (prob);
      free (mask);
    }
    cs_classifier_destroy (cls);
    f1[k] = target_f1 (&s);
    printf ("robocup:   calibration: noise sigma %4.1f: recall %.3f precision %.3f F1 %.3f "
        "(%d learning images)\n", cs_noise_cal_sigma[k], ratio (s.correct, s.with_ball),
        ratio (s.correct, s.reported), f1[k], s.with_ball);
  }
  model->noise_sigma = cs_noise_cal_sigma[cs_noise_cal_pick (f1)];
  return 0;
}

/* The online update as colorclassify update=true runs it by default: on every
 * UPDATE_INTERVAL-th frame that has a target, novelty Mahalanobis² UPDATE_NOVELTY. */
#define UPDATE_INTERVAL 10
#define UPDATE_NOVELTY 2.0

/* Runs one learned model (and its HSV range) over a test set: every image of l
 * (held_out: only the venue's held-out labelled images). cls runs `model`; after
 * the updating pass it is given `model` back. */
static void
test_venue (cs_classifier *cls, const cs_model *model, cs_blob *blob,
    const cs_hsv_range *hsv, const list_t *l, bool held_out, venue_score *vs)
{
  uint8_t *prob = NULL, *mask = NULL;
  int pw = 0, ph = 0;
  cs_update_config uc;
  cs_update_config_default (&uc);
  uc.novelty_mahal = UPDATE_NOVELTY;
  cs_model upd = *model;
  for (int pass = 0; pass < 3; pass++) {
    /* pass 0: one frame per image (reset) and HSV; pass 1: the sequence; pass 2: the
     * sequence with the online update */
    cs_classifier_reset (cls);
    long frame = 0;
    for (int i = 0; i < l->n; i++) {
      const item_t *it = &l->v[i];
      if (held_out && (it->n == 0 || is_learning (l, i)))
        continue;
      int w, h;
      uint8_t *rgb = imgload_rgb (it->path, &w, &h);
      if (!rgb)
        continue;
      if (w != pw || h != ph) {
        free (prob);
        free (mask);
        prob = malloc ((size_t) w * h);
        mask = malloc ((size_t) w * h);
        pw = w;
        ph = h;
      }
      cs_image img = { rgb, w, h, 3 * w, CS_PIX_RGB };
      cs_rect full = { 0, 0, w, h };
      score_t *s = pass == 0 ? &vs->one : pass == 1 ? &vs->seq : &vs->upd;
      if (pass == 0)
        cs_classifier_reset (cls);
      cs_classifier_run (cls, &img, full, prob, mask, NULL, w, NULL);
      cs_target t;
      score_target (s, it, w, h, blob, cls, &img, mask, prob, &t);
      score_components (s, it, w, h, mask);
      if (pass == 2 && ++frame % UPDATE_INTERVAL == 0 && !t.lost) {
        cs_target_update u;
        s->update_errors += cs_target_update_model (&t, (unsigned) frame, &img, 0, 0, cls,
            &upd, &uc, &u) != CS_OK;
        s->updates += u.replaced >= 0;
      }
      if (pass == 0) {
        cs_hsv_classify (hsv, &img, full, mask, w, NULL);
        score_components (&vs->hsv, it, w, h, mask);
        score_target (&vs->hsv, it, w, h, blob, NULL, NULL, mask, NULL, NULL);
      }
      free (rgb);
    }
    if (pass == 2)
      cs_classifier_set_model (cls, model);
  }
  free (prob);
  free (mask);
}

static void
print_row (const char *learn, const char *test, const venue_score *vs)
{
  const score_t *sc[N_RUNS] = { &vs->one, &vs->seq, &vs->upd, &vs->hsv };
  printf ("robocup: %-9s %-20s %4d %4d |", learn, test, vs->one.images, vs->one.balls);
  for (int j = 0; j < N_RUNS; j++)
    printf (" %5.3f %6.2f %5.3f %5.3f |", ratio (sc[j]->hits, sc[j]->balls),
        ratio (sc[j]->false_det, sc[j]->images), ratio (sc[j]->correct, sc[j]->with_ball),
        ratio (sc[j]->correct, sc[j]->reported));
  printf ("\n");
}

int
main (void)
{
  const char *data = getenv ("CS_SHARED_DATA");
  char root[512];
  snprintf (root, sizeof root, "%s/robocup_ml", data ? data : "");
  static const char *const dirs[3] = { "20190606", "20220715", "20230709" };
  static const char *const names[3] = { "De Locht", "Bangkok", "Bordeaux" };
  list_t ven[3] = { { 0 } };
  for (int v = 0; v < 3; v++)
    if (!data || load_venue (root, dirs[v], &ven[v]) != 0 || ven[v].n == 0) {
      printf ("robocup_ml data not found under CS_SHARED_DATA: skipped\n");
      return 77;
    }
  cs_blob_config bc;
  cs_blob_config_default (&bc);
  bc.min_area = 12;         /* the far balls are 10–15 px across */
  cs_blob *blob = NULL;
  if (cs_blob_create (&bc, &blob) != CS_OK)
    return 1;
  printf ("robocup: %-9s %-20s %4s %4s | %-26s | %-26s | %-26s | %-26s\n", "learned",
      "tested on", "imgs", "bals", "ours, 1 frame", "ours, sequence",
      "ours, sequence + update", "HSV (same boxes)");
  printf ("robocup: %-9s %-20s %4s %4s |", "", "", "", "");
  for (int j = 0; j < N_RUNS; j++)
    printf (" %-26s |", "found FP/img recall prec");
  printf ("\n");
  /* means over the cross-venue pairs (learned at one venue, tested at another) */
  double x_found[N_RUNS] = { 0 }, x_fp[N_RUNS] = { 0 }, x_rec[N_RUNS] = { 0 };
  double x_prec[N_RUNS] = { 0 }, x_derr[N_RUNS] = { 0 };
  int x_updates = 0;
  int n_pairs = 0, ok = 1;
  for (int lv = 0; lv < 3; lv++) {
    cs_model model;
    cs_hsv_range hsv;
    int patches = 0;
    if (learn_venue (&ven[lv], &model, &hsv, &patches) != 0) {
      fprintf (stderr, "FAIL: learning at %s failed (%d patches)\n", names[lv], patches);
      return 1;
    }
    printf ("robocup: learned at %s from %d ball patches: %d lighting conditions; HSV H "
        "%.0f-%.0f S %.2f-%.2f V %.2f-%.2f\n", names[lv], patches, model.n_conditions,
        hsv.h_lo, hsv.h_hi, hsv.s_lo, hsv.s_hi, hsv.v_lo, hsv.v_hi);
    for (int l = 0; l < model.n_conditions; l++)
      printf ("robocup:   condition %d: h_n (%.3f %.3f %.3f) sd (%.3f %.3f) chroma %.3f ± %.3f "
          "weight %.2f\n", l, model.cond[l].h_n[0], model.cond[l].h_n[1], model.cond[l].h_n[2],
          sqrt (model.cond[l].cov[0][0]), sqrt (model.cond[l].cov[1][1]),
          model.cond[l].chroma_mean, sqrt (model.cond[l].chroma_var), model.cond[l].weight);
    if (calibrate_noise (&ven[lv], &model, blob) != 0) {
      fprintf (stderr, "FAIL: calibration at %s failed\n", names[lv]);
      return 1;
    }
    printf ("robocup:   calibrated noise sigma %.1f (stored in the model)\n", model.noise_sigma);
    cs_classifier *cls = NULL;
    if (cs_classifier_create (&model, NULL, &cls) != CS_OK) {
      fprintf (stderr, "FAIL: classifier creation failed\n");
      return 1;
    }
    for (int tv = 0; tv < 3; tv++) {
      venue_score vs = { { 0 } };
      test_venue (cls, &model, blob, &hsv, &ven[tv], tv == lv, &vs);
      char test[64];
      snprintf (test, sizeof test, "%s%s", names[tv], tv == lv ? " (held out)" : "");
      print_row (names[lv], test, &vs);
      if (tv == lv) {
        if (vs.one.balls < 20) {
          fprintf (stderr, "FAIL: %s: only %d held-out balls scored\n", names[lv],
              vs.one.balls);
          ok = 0;
        }
        continue;
      }
      if (vs.one.images != ven[tv].n) {
        fprintf (stderr, "FAIL: not every image of %s was read\n", names[tv]);
        ok = 0;
      }
      score_t *sc[N_RUNS] = { &vs.one, &vs.seq, &vs.upd, &vs.hsv };
      for (int j = 0; j < N_RUNS; j++) {
        x_derr[j] += median_derr (sc[j]);
        x_found[j] += ratio (sc[j]->hits, sc[j]->balls);
        x_fp[j] += ratio (sc[j]->false_det, sc[j]->images);
        x_rec[j] += ratio (sc[j]->correct, sc[j]->with_ball);
        x_prec[j] += ratio (sc[j]->correct, sc[j]->reported);
      }
      x_updates += vs.upd.updates;
      if (vs.upd.update_errors > 0) {
        fprintf (stderr, "FAIL: %s on %s: %d online updates failed\n", names[lv], names[tv],
            vs.upd.update_errors);
        ok = 0;
      }
      n_pairs++;
    }
    cs_classifier_destroy (cls);
  }
  for (int j = 0; j < N_RUNS; j++) {
    x_found[j] /= n_pairs;
    x_fp[j] /= n_pairs;
    x_rec[j] /= n_pairs;
    x_prec[j] /= n_pairs;
    x_derr[j] /= n_pairs;
  }
  printf ("robocup: cross-venue mean (%d pairs), found / FP per image / single-target recall "
      "/ precision: ours 1 frame %.3f / %.2f / %.3f / %.3f, ours sequence %.3f / %.2f / "
      "%.3f / %.3f, HSV %.3f / %.2f / %.3f / %.3f\n", n_pairs, x_found[0], x_fp[0], x_rec[0],
      x_prec[0], x_found[1], x_fp[1], x_rec[1], x_prec[1], x_found[3], x_fp[3], x_rec[3],
      x_prec[3]);
  printf ("robocup: cross-venue mean, the sequence with the online update (every %d "
      "frames, as colorclassify update=true; %d conditions added or replaced in all): %.3f "
      "/ %.2f / %.3f / %.3f\n", UPDATE_INTERVAL, x_updates, x_found[2], x_fp[2], x_rec[2],
      x_prec[2]);
  printf ("robocup: cross-venue mean of the median diameter error of the correct single "
      "targets (balls wholly in the frame): ours 1 frame %.3f, sequence %.3f, sequence + "
      "update %.3f, HSV %.3f\n", x_derr[0], x_derr[1], x_derr[2], x_derr[3]);
  /* What holds today, each with the goal of issue 12 beside it. */
  struct { const char *what; double v, bound, goal; bool at_least; } chk[] = {
    { "found, 1 frame", x_found[0], FOUND_1, 0.90, true },
    { "found, sequence", x_found[1], FOUND_SEQ, 0.90, true },
    { "FP per image, 1 frame", x_fp[0], FP_1, 0.5, false },
    { "FP per image, sequence", x_fp[1], FP_SEQ, 0.5, false },
    { "single-target recall, 1 frame", x_rec[0], REC_1, 0.90, true },
    { "single-target precision, 1 frame", x_prec[0], PREC_1, 0.90, true },
    { "single-target recall, sequence", x_rec[1], REC_SEQ, 0.90, true },
    { "single-target precision, sequence", x_prec[1], PREC_SEQ, 0.90, true },
    /* the size cue of the distance (our goal: the distance's error is the diameter's) */
    { "diameter error of the target, 1 frame", x_derr[0], DERR_1, 0.10, false },
    { "diameter error of the target, sequence", x_derr[1], DERR_SEQ, 0.10, false },
    /* the sequence keeps what one frame finds: no self-reinforcing collapse */
    { "found, sequence / 1 frame", x_found[1] / (x_found[0] > 0 ? x_found[0] : 1),
      KEEP_SEQ, 1.0, true },
    /* better than HSV tuned on the same boxes */
    { "found, sequence - HSV", x_found[1] - x_found[3], BEAT_HSV, 0.0, true },
    { "single-target recall, sequence - HSV", x_rec[1] - x_rec[3], BEAT_HSV_REC, 0.0, true },
    { "single-target precision, sequence - HSV", x_prec[1] - x_prec[3], BEAT_HSV_PREC, 0.0,
      true },
    /* the paper's online update (2.2.3) learns the new venue's ball from its detections */
    { "found, seq + update", x_found[2], FOUND_UPD, 0.90, true },
    { "FP per image, seq + update", x_fp[2], FP_UPD, 0.5, false },
    { "single-target recall, seq + update", x_rec[2], REC_UPD, 0.90, true },
    { "single-target precision, seq + update", x_prec[2], PREC_UPD, 0.90, true },
    { "single-target recall, seq + update - seq", x_rec[2] - x_rec[1], UPD_GAIN, 0.0, true },
  };
  for (size_t k = 0; k < sizeof chk / sizeof chk[0]; k++) {
    bool pass = chk[k].at_least ? chk[k].v >= chk[k].bound : chk[k].v <= chk[k].bound;
    printf ("robocup: %-40s %8.3f  asserted %s %.3f, goal %s %.2f\n", chk[k].what, chk[k].v,
        chk[k].at_least ? ">=" : "<=", chk[k].bound, chk[k].at_least ? ">=" : "<=",
        chk[k].goal);
    if (!pass) {
      fprintf (stderr, "FAIL: %s = %.3f, asserted %s %.3f\n", chk[k].what, chk[k].v,
          chk[k].at_least ? ">=" : "<=", chk[k].bound);
      ok = 0;
    }
  }
  cs_blob_destroy (blob);
  for (int v = 0; v < 3; v++)
    free (ven[v].v);
  return ok ? 0 : 1;
}
