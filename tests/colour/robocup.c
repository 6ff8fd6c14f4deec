/* tests/colour/robocup.c — real-light evaluation on the robocup_ml subset
 * ($CS_SHARED_DATA/robocup_ml; exits 77 when absent).
 *
 * A yellow ball model is learned (cs_learner, SVD + EM) from the ball boxes of every
 * other labelled image of venue 20190606 (De Locht, "perfect light"); a fixed HSV
 * threshold is tuned on the same boxes (inscribed ellipses, cs_hsv_tune). Both then
 * detect the ball in the held-out De Locht images and in the other venues, 20220715
 * (Bangkok) and 20230709 (Bordeaux). A detection is correct when its box overlaps a
 * ground-truth ball box (YOLO class 0) with IoU ≥ 0.5.
 * Figures per venue: detection rate (ball boxes matched by a detection / ball
 * boxes; also for the largest component only, per image with a ball) and false
 * detections per image. Detections: the connected components of the mask (3×3
 * opening, ≥ 12 px), each one's bounding box.
 * The images are stills, not a video: the classifier is reset per image and scored
 * after one frame (posterior against the background floor only) and after three
 * frames of the same still (background histogram and p(o) learned from it).
 * Asserted: every image was scored, and the classifier finds more ball boxes than
 * HSV in the other venues. Printed, not asserted: false detections per image, where
 * the classifier is worse (see the table). */
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "imgload.h"

#define MAX_BOX 16

typedef struct {
  char path[1100];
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
  char txt[1100];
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
  char dir[512];
  snprintf (dir, sizeof dir, "%s/%s", root, venue);
  DIR *d = opendir (dir);
  if (!d)
    return -1;
  struct dirent *e;
  while ((e = readdir (d))) {
    if (e->d_name[0] == '.')
      continue;
    char sub[800];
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

typedef struct {
  int images, balls, hits, false_det, largest_hits, with_ball;
} score_t;

/* Every component (≥ min_area px after a 3×3 opening) is a detection: a ball box is
 * found when a detection box has IoU ≥ 0.5 with it; a detection that overlaps no
 * ball box at IoU ≥ 0.5 is false. Also scored: only the largest component, as a
 * single-target tracker would take it. */
static void
score (score_t *s, const item_t *it, int w, int h, const uint8_t *mask, int min_area)
{
  int boxes[4 * 256];
  int n = imgload_components (mask, w, h, min_area, boxes, 256);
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
        if (d == 0)
          s->largest_hits++;
      }
    }
    s->hits += found;
  }
  for (int d = 0; d < n; d++)
    s->false_det += !used[d];
}

int
main (void)
{
  const char *data = getenv ("CS_SHARED_DATA");
  char root[512];
  snprintf (root, sizeof root, "%s/robocup_ml", data ? data : "");
  list_t delocht = { 0 }, bangkok = { 0 }, bordeaux = { 0 };
  if (!data || load_venue (root, "20190606", &delocht) != 0 || delocht.n == 0
      || load_venue (root, "20220715", &bangkok) != 0
      || load_venue (root, "20230709", &bordeaux) != 0) {
    printf ("robocup_ml data not found under CS_SHARED_DATA: skipped\n");
    return 77;
  }

  /* ---- learning on De Locht (every other labelled image) ---- */
  cs_learn_config lc;
  cs_learn_config_default (&lc);
  lc.min_frames = 15;
  const int min_box = 20;   /* px: smaller boxes give patches of rim and field */
  cs_learner *lr = NULL;
  if (cs_learner_create (&lc, &lr) != CS_OK) {
    fprintf (stderr, "learner creation failed\n");
    return 1;
  }
  /* HSV collage: the learning boxes stacked, truth = the inner ellipse of half the
   * box size (the pixels the learner sees: the box corners and the rim are not ball) */
  int cw = 160, ch_cap = 160 * 400, ch = 0;
  uint8_t *col = calloc ((size_t) cw * ch_cap * 3, 1), *colt = calloc ((size_t) cw * ch_cap, 1);
  int learn_imgs = 0, used = 0;
  for (int i = 0; i < delocht.n; i++) {
    item_t *it = &delocht.v[i];
    if (it->n == 0 || (learn_imgs++ % 2) != 0)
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
  cs_model model;
  cs_status st = cs_learner_finish (lr, &model);
  cs_learner_destroy (lr);
  if (st != CS_OK) {
    fprintf (stderr, "learning failed: %s (%d patches)\n", cs_strerror (st), used);
    return 1;
  }
  cs_image colimg = { col, cw, ch, cw * 3, CS_PIX_RGB };
  cs_hsv_range hsv;
  if (cs_hsv_tune (&colimg, colt, cw, (cs_rect) { 0, 0, cw, ch }, 0.90, 0.02, &hsv)
      != CS_OK) {
    fprintf (stderr, "HSV tuning failed\n");
    return 1;
  }
  free (col);
  free (colt);
  for (int l = 0; l < model.n_conditions; l++)
    printf ("robocup:   condition %d: h_n (%.3f %.3f %.3f) cov (%.2g %.2g %.2g) chroma "
        "%.3f ± %.3f weight %.2f\n", l, model.cond[l].h_n[0], model.cond[l].h_n[1],
        model.cond[l].h_n[2], model.cond[l].cov[0][0], model.cond[l].cov[0][1],
        model.cond[l].cov[1][1], model.cond[l].chroma_mean, sqrt (model.cond[l].chroma_var),
        model.cond[l].weight);
  printf ("robocup: learned on De Locht from %d ball patches: %d lighting conditions; "
      "HSV tuned H %.0f-%.0f S %.2f-%.2f V %.2f-%.2f\n", used, model.n_conditions,
      hsv.h_lo, hsv.h_hi, hsv.s_lo, hsv.s_hi, hsv.v_lo, hsv.v_hi);

  /* The learned model is broad (real pixels: JPEG, small balls, rims): its peak
   * density is ~10² against the uniform background density 2, so the default floor
   * (1 × uniform) would cap the posterior below 0.5 at p(o) = 0.05. A tenth of it. */
  cs_classifier_config cc;
  cs_classifier_config_default (&cc);
  cc.bg_floor = 0.1;
  cs_classifier *cls = NULL;
  if (cs_classifier_create (&model, &cc, &cls) != CS_OK) {
    fprintf (stderr, "classifier creation failed\n");
    return 1;
  }

  struct { const char *name; list_t *l; int held_out; } venues[3] = {
    { "De Locht (held out)", &delocht, 1 }, { "Bangkok", &bangkok, 0 },
    { "Bordeaux", &bordeaux, 0 } };
  score_t ours[3] = { { 0 } }, ours3[3] = { { 0 } }, base[3] = { { 0 } };
  for (int v = 0; v < 3; v++) {
    int labelled = 0;
    for (int i = 0; i < venues[v].l->n; i++) {
      item_t *it = &venues[v].l->v[i];
      if (venues[v].held_out) {
        if (it->n == 0)
          continue;
        if ((labelled++ % 2) == 0)
          continue;    /* used for learning */
      }
      int w, h;
      uint8_t *rgb = imgload_rgb (it->path, &w, &h);
      if (!rgb)
        continue;
      cs_image img = { rgb, w, h, 3 * w, CS_PIX_RGB };
      cs_rect full = { 0, 0, w, h };
      uint8_t *prob = malloc ((size_t) w * h), *mask = malloc ((size_t) w * h);
      /* one frame: the posterior against the background floor only */
      cs_classifier_reset (cls);
      cs_classifier_run (cls, &img, full, prob, mask, NULL, w, NULL);
      score (&ours[v], it, w, h, mask, 12);
      /* three frames of the same still: the background histogram learned from it */
      for (int k = 1; k < 3; k++)
        cs_classifier_run (cls, &img, full, prob, mask, NULL, w, NULL);
      score (&ours3[v], it, w, h, mask, 12);
      cs_hsv_classify (&hsv, &img, full, mask, w, NULL);
      score (&base[v], it, w, h, mask, 12);
      free (prob);
      free (mask);
      free (rgb);
    }
  }
  printf ("robocup: %-20s %6s %6s | %-21s | %-21s | %-21s\n", "venue", "images", "balls",
      "ours, 1 frame", "ours, 3 frames", "HSV");
  printf ("robocup: %-20s %6s %6s | %-21s | %-21s | %-21s\n", "", "", "",
      "found largest FP/img", "found largest FP/img", "found largest FP/img");
  double found_other[3] = { 0 }, fp_other[3] = { 0 };
  for (int v = 0; v < 3; v++) {
    score_t *sc[3] = { &ours[v], &ours3[v], &base[v] };
    double dr[3], lg[3], fp[3];
    for (int j = 0; j < 3; j++) {
      dr[j] = sc[j]->balls ? (double) sc[j]->hits / sc[j]->balls : 0;
      lg[j] = sc[j]->with_ball ? (double) sc[j]->largest_hits / sc[j]->with_ball : 0;
      fp[j] = sc[j]->images ? (double) sc[j]->false_det / sc[j]->images : 0;
      if (v > 0) {
        found_other[j] += dr[j] / 2;
        fp_other[j] += fp[j] / 2;
      }
    }
    printf ("robocup: %-20s %6d %6d | %5.3f %5.3f %7.2f | %5.3f %5.3f %7.2f | "
        "%5.3f %5.3f %7.2f\n", venues[v].name, ours[v].images, ours[v].balls,
        dr[0], lg[0], fp[0], dr[1], lg[1], fp[1], dr[2], lg[2], fp[2]);
  }
  printf ("robocup: other venues, mean found rate / FP per image: ours 1 frame %.3f / "
      "%.2f, ours 3 frames %.3f / %.2f, HSV %.3f / %.2f\n", found_other[0], fp_other[0],
      found_other[1], fp_other[1], found_other[2], fp_other[2]);
  int ok = 1;
  /* the data as documented in robocup_ml/README.md: every image and ball was scored */
  if (ours[1].images != bangkok.n || ours[2].images != bordeaux.n || ours[0].balls < 40) {
    fprintf (stderr, "FAIL: not every image was read\n");
    ok = 0;
  }
  /* What holds today: the colour model finds more of the balls under the other
   * venues' light than the HSV threshold tuned at De Locht. What does not (see the
   * table): false detections — the halls hold much that is as yellow as the ball. */
  if (!(found_other[0] > found_other[2] + 0.1)) {
    fprintf (stderr, "FAIL: the classifier finds no more balls than the HSV baseline "
        "(%.3f vs %.3f)\n", found_other[0], found_other[2]);
    ok = 0;
  }
  cs_classifier_destroy (cls);
  free (delocht.v);
  free (bangkok.v);
  free (bordeaux.v);
  return ok ? 0 : 1;
}
