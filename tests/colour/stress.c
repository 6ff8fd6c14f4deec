/* tests/colour/stress.c — the rendered stress family of issue 12: a red ball
 * (ColorChecker "red") before a Mondrian of every other embedded ColorChecker and
 * PMC reflectance, some near its hue (orange, moderate red, carrot, skins), under
 * lights the model never saw.
 *
 * The renderer is this file's own (not the simulator's scene): per pixel the body
 * term of eq. 1 with the embedded spectra (spectra.h), a Lambertian sphere lit from
 * the upper left with an ambient share, a specular highlight (the interface term),
 * a fixed white balance and colour matrix calibrated at the learning light, gamma,
 * Gaussian sensor noise and 8-bit quantisation. The ball's area cycles through
 * 1, 2, 5, 10, 20 and 30 % of the 320×240 frame, at a new place each frame.
 *
 * Learned while the light varies, as the paper learns (cs_learner, 90 frames, a region
 * inside the ball, under D65, A and FL2 in turn: daylight, incandescent, fluorescent);
 * then for every other lamp of the embedded tables (22), D65 dimmed ×0.2, a 12000 K
 * daylight, D65 switched to 20 % half-way through (lights-off) and D65 seen by
 * another camera response (no colour matrix, gamma 1.8), a fresh classifier (default
 * configuration, full frame, never reset within a light) runs 20 frames. Scored per pixel against
 * the rendered disc: the least recall over frames 2..20, and F1 pooled over them;
 * and the blob stage's single target (cs_blob_find, as colorclassify reports it):
 * the share of frames 2..20 whose target centre lies on the ball.
 *
 * Run three times: plain; with colour constancy (cs_classifier_set_illuminant from
 * cs_illum_grey_edge, as colorclassify constancy=true); with constancy and the online
 * update (a random patch inside the blob stage's target every 10th frame through
 * cs_model_patch_colour and cs_model_update, as colorclassify update=true with its
 * default interval and novelty). Asserted: what holds today (the bounds below);
 * issue 12's goals — recall never below 0.8 after the first frame, F1 ≥ 0.9 per
 * light — are printed beside them, and the lights short of them are marked. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/model.h"
#include "colorservo/spectra.h"

#define W 320
#define H 240
#define FRAMES 20
#define PATCH 24         /* Mondrian cell size, px (cells are merged at random) */
#define NOISE 2.0        /* sensor noise σ, 8-bit codes */

/* What holds today (the goals are printed beside them). Since detected pixels
 * teach the background only beside a dominant zone (classify.h "Stability"), the
 * target is no longer driven out under most unseen lights: lights whose recall
 * never falls below 0.8 after the first frame 15 → 23 of 26, mean least recall
 * 0.713 → 0.912, target on the ball 0.545 → 0.613; look-alikes beside a doubtful
 * zone stay detected: mean F1 0.612 → 0.573 (constancy 0.553 → 0.544, with the
 * update 0.569 → 0.543), lights at both goals 3 → 1. */
#define AT_GOAL_PLAIN 1
#define REC_OK_PLAIN 22  /* lights whose recall stays ≥ 0.8 after the first frame */
#define MIN_REC_PLAIN 0.89
#define F1_PLAIN 0.55
#define TGT_PLAIN 0.69   /* 0.476 → 0.545 with the blob stage's roundness (blob.h step 3),
                            0.613 → 0.725 with its rectangle factor */
#define F1_CC 0.52
#define F1_UPD 0.52

/* The learning lamps, one of each kind: daylight, incandescent, fluorescent. */
#define N_LEARN 3
static const char *const learn_lamps[N_LEARN] = { "D65", "A", "FL2" };

typedef struct {
  const char *name;
  double spd[CS_SPECTRA_N];
  double dim;            /* intensity factor after exposure */
  int off_at;            /* frame from which the light falls to 20 % (−1: never) */
  int camera;            /* 0: learning camera; 1: other response */
} light_t;

typedef struct {
  double wb[3], cm[9];   /* the camera's white balance and colour matrix (at D65) */
} camera_t;

static uint64_t rng_state = 88172645463325252ull;

static double
urand (void)
{
  rng_state ^= rng_state << 13;
  rng_state ^= rng_state >> 7;
  rng_state ^= rng_state << 17;
  return (double) (rng_state >> 11) / 9007199254740992.0;
}

static double
gauss (void)
{
  double u = urand () + 1e-12, v = urand ();
  return sqrt (-2.0 * log (u)) * cos (2.0 * M_PI * v);
}

/* Linear camera RGB (white-balanced, colour-corrected for cam 0) of reflectance r
 * (NULL: the interface term) under light e, exposed so that a perfect white under e
 * has its largest channel at 0.9. */
static void
surface_rgb (const camera_t *cam, int camera, const double *r, const double *e,
    double out[3])
{
  double raw[3], white[3];
  cs_spectra_camera_raw (r, e, raw);
  cs_spectra_camera_raw (NULL, e, white);
  double b[3], wb[3];
  for (int c = 0; c < 3; c++) {
    b[c] = raw[c] * cam->wb[c];
    wb[c] = white[c] * cam->wb[c];
  }
  double m[3], mw[3];
  for (int i = 0; i < 3; i++) {
    m[i] = camera ? b[i] : cam->cm[3 * i] * b[0] + cam->cm[3 * i + 1] * b[1] + cam->cm[3 * i + 2] * b[2];
    mw[i] = camera ? wb[i] : cam->cm[3 * i] * wb[0] + cam->cm[3 * i + 1] * wb[1] + cam->cm[3 * i + 2] * wb[2];
  }
  double mx = fmax (mw[0], fmax (mw[1], mw[2]));
  for (int c = 0; c < 3; c++)
    out[c] = m[c] > 0 ? 0.9 * m[c] / mx : 0.0;
}

static uint8_t
encode (double v, int camera)
{
  if (!camera)
    return cs_spectra_encode (v);
  v = v < 0 ? 0 : v > 1 ? 1 : v;
  return (uint8_t) lround (pow (v, 1.0 / 1.8) * 255.0);
}

/* The Mondrian: a cell grid of reflectance indices (into refl). */
static int cells[(H / PATCH + 1) * (W / PATCH + 1)];

static void
make_mondrian (int n_refl)
{
  const int cw = W / PATCH + 1, ch = H / PATCH + 1;
  for (int i = 0; i < cw * ch; i++)
    cells[i] = (int) (urand () * n_refl);
  /* merge: some cells copy a neighbour, making larger patches */
  for (int i = 0; i < cw * ch; i++)
    if (urand () < 0.4 && i % cw > 0)
      cells[i] = cells[i - 1];
}

typedef struct {
  double cx, cy, rad;
} ball_t;

/* Renders one frame: Mondrian with a light gradient, the shaded ball with its
 * highlight. bg[k] and ball[] are the linear RGB of the reflectances under the light,
 * spec[] the interface term's. */
static void
render (uint8_t *img, const double (*bg)[3], const double ball[3], const double spec[3],
    ball_t b, double gain, int camera)
{
  const double lx = -0.5, ly = -0.6, lz = 0.62;   /* light direction (unit) */
  const double hx = lx, hy = ly, hz = lz + 1.0;   /* half vector toward the camera */
  const double hn = sqrt (hx * hx + hy * hy + hz * hz);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      double v[3];
      double dx = (x + 0.5 - b.cx) / b.rad, dy = (y + 0.5 - b.cy) / b.rad;
      double d2 = dx * dx + dy * dy;
      if (d2 <= 1.0) {
        double nz = sqrt (1.0 - d2);
        double ndl = dx * lx + dy * ly + nz * lz;
        double shade = 0.3 + 0.7 * (ndl > 0 ? ndl : 0);
        double ndh = (dx * hx + dy * hy + nz * hz) / hn;
        double s = ndh > 0 ? 0.25 * pow (ndh, 40) : 0;
        for (int c = 0; c < 3; c++)
          v[c] = gain * (shade * ball[c] + s * spec[c]);
      } else {
        const double *p = bg[cells[(y / PATCH) * (W / PATCH + 1) + x / PATCH]];
        double shade = 0.75 + 0.25 * (double) x / W;  /* uneven light over the scene */
        for (int c = 0; c < 3; c++)
          v[c] = gain * shade * p[c];
      }
      for (int c = 0; c < 3; c++) {
        double code = encode (v[c], camera) + NOISE * gauss ();
        img[(y * W + x) * 3 + c] = (uint8_t) (code < 0 ? 0 : code > 255 ? 255 : lround (code));
      }
    }
}

static ball_t
place_ball (int frame)
{
  static const double frac[6] = { 0.01, 0.02, 0.05, 0.10, 0.20, 0.30 };
  double rad = sqrt (frac[frame % 6] * W * H / M_PI);
  ball_t b;
  b.rad = rad;
  double mx = rad < W / 2.0 ? rad : W / 2.0, my = rad < H / 2.0 ? rad : H / 2.0;
  b.cx = mx + urand () * (W - 2 * mx);
  b.cy = my + urand () * (H - 2 * my);
  return b;
}

int
main (void)
{
  double d65[CS_SPECTRA_N], ball_r[CS_SPECTRA_N];
  if (cs_spectra_get (CS_SPECTRA_ILLUMINANT, "D65", d65) != CS_OK
      || cs_spectra_get (CS_SPECTRA_REFLECTANCE, "cc:red", ball_r) != CS_OK) {
    fprintf (stderr, "FAIL: embedded spectra missing\n");
    return 1;
  }
  camera_t cam;
  if (cs_spectra_white_balance (d65, cam.wb) != CS_OK
      || cs_spectra_colour_matrix (d65, cam.cm) != CS_OK) {
    fprintf (stderr, "FAIL: camera calibration\n");
    return 1;
  }
  /* the background: every reflectance but the ball's own and its PMC twin */
  static double refl[64][CS_SPECTRA_N];
  const char *rname[64];
  int n_refl = 0;
  for (size_t i = 0; i < cs_spectra_count (CS_SPECTRA_REFLECTANCE) && n_refl < 64; i++) {
    const char *nm = cs_spectra_name (CS_SPECTRA_REFLECTANCE, i);
    if (strcmp (nm, "cc:red") == 0 || strcmp (nm, "pmc:Unitary red") == 0)
      continue;
    cs_spectra_get (CS_SPECTRA_REFLECTANCE, nm, refl[n_refl]);
    rname[n_refl++] = nm;
  }
  (void) rname;
  make_mondrian (n_refl);

  /* the lights */
  static light_t lights[40];
  int nl = 0;
  for (size_t i = 0; i < cs_spectra_count (CS_SPECTRA_ILLUMINANT); i++) {
    const char *nm = cs_spectra_name (CS_SPECTRA_ILLUMINANT, i);
    bool learnt = false;
    for (int k = 0; k < N_LEARN; k++)
      learnt = learnt || strcmp (nm, learn_lamps[k]) == 0;
    if (learnt)
      continue;
    lights[nl] = (light_t) { nm, { 0 }, 1.0, -1, 0 };
    cs_spectra_get (CS_SPECTRA_ILLUMINANT, nm, lights[nl++].spd);
  }
  lights[nl] = (light_t) { "12000 K daylight", { 0 }, 1.0, -1, 0 };
  cs_spectra_daylight (12000, lights[nl++].spd);
  lights[nl] = (light_t) { "D65 x0.2", { 0 }, 0.2, -1, 0 };
  memcpy (lights[nl++].spd, d65, sizeof d65);
  lights[nl] = (light_t) { "D65 lights-off", { 0 }, 1.0, FRAMES / 2, 0 };
  memcpy (lights[nl++].spd, d65, sizeof d65);
  lights[nl] = (light_t) { "D65 other camera", { 0 }, 1.0, -1, 1 };
  memcpy (lights[nl++].spd, d65, sizeof d65);

  static uint8_t img[W * H * 3], prob[W * H], mask[W * H];
  static double bg[64][3];
  double ball[3], spec[3];

  /* learning while the light varies (paper 2.2.1): the three learning lamps in turn */
  cs_learn_config lc;
  cs_learn_config_default (&lc);
  cs_learner *lr = NULL;
  if (cs_learner_create (&lc, &lr) != CS_OK)
    return 1;
  for (int f = 0; f < 30 * N_LEARN; f++) {
    double spd[CS_SPECTRA_N];
    cs_spectra_get (CS_SPECTRA_ILLUMINANT, learn_lamps[f % N_LEARN], spd);
    for (int k = 0; k < n_refl; k++)
      surface_rgb (&cam, 0, refl[k], spd, bg[k]);
    surface_rgb (&cam, 0, ball_r, spd, ball);
    surface_rgb (&cam, 0, NULL, spd, spec);
    ball_t b = place_ball (f);
    render (img, (const double (*)[3]) bg, ball, spec, b, 1.0, 0);
    int hr = (int) (b.rad * 0.5);
    cs_rect r = { (int) (b.cx - hr), (int) (b.cy - hr), 2 * hr, 2 * hr };
    cs_image im = { img, W, H, 3 * W, CS_PIX_RGB };
    cs_learner_add_frame (lr, &im, r);
  }
  cs_model model;
  cs_status st = cs_learner_finish (lr, &model);
  cs_learner_destroy (lr);
  if (st != CS_OK) {
    fprintf (stderr, "FAIL: learning failed (%d)\n", (int) st);
    return 1;
  }
  printf ("stress: learned under %s, %s and %s (%d frames): %d conditions, %d reflectances "
      "behind the ball\n", learn_lamps[0], learn_lamps[1], learn_lamps[2], 30 * N_LEARN,
      model.n_conditions, n_refl);
  printf ("stress: learning light (grey-edge estimate) %.3f %.3f %.3f\n", model.illum[0],
      model.illum[1], model.illum[2]);
  cs_classifier *cls = NULL;
  if (cs_classifier_create (&model, NULL, &cls) != CS_OK)
    return 1;
  /* per light, without (0) and with (1) colour constancy: least recall after the
   * first frame, pooled F1 after it, the first frame's recall */
  static double res[3][40][4];   /* least recall, F1, first recall, target on ball */
  cs_blob *blob = NULL;
  if (cs_blob_create (NULL, &blob) != CS_OK)
    return 1;
  const int upd_every = 10;   /* colorclassify update-interval's default */
  /* under memcheck or the sanitizers (40–100× slower) a few lights check the code
   * paths; the figures are asserted in the plain build */
  const bool quick = getenv ("CS_UNDER_VALGRIND") || getenv ("CS_UNDER_SANITIZER");
  if (quick && nl > 3)
    nl = 3;
  for (int run = 0; run < 3; run++) {
  const bool constancy = run >= 1, update = run == 2;
  for (int li = 0; li < nl; li++) {
    cs_model mm = model;
    cs_classifier_set_model (cls, &mm);
    const light_t *L = &lights[li];
    for (int k = 0; k < n_refl; k++)
      surface_rgb (&cam, L->camera, refl[k], L->spd, bg[k]);
    surface_rgb (&cam, L->camera, ball_r, L->spd, ball);
    surface_rgb (&cam, L->camera, NULL, L->spd, spec);
    cs_classifier_reset (cls);
    cs_classifier_set_illuminant (cls, NULL);
    double tp = 0, fp = 0, fn = 0, minrec = 1, rec1 = 0;
    int on_ball = 0;
    for (int f = 0; f < FRAMES; f++) {
      ball_t b = place_ball (f);
      double gain = L->dim * (L->off_at >= 0 && f >= L->off_at ? 0.2 : 1.0);
      render (img, (const double (*)[3]) bg, ball, spec, b, gain, L->camera);
      cs_image im = { img, W, H, 3 * W, CS_PIX_RGB };
      double e[3];
      if (constancy && cs_illum_grey_edge (&im, (cs_rect) { 0, 0, W, H },
              cs_illum_grey_edge_step (W, H), CS_LEARN_ILLUM_P, e) == CS_OK)
        cs_classifier_set_illuminant (cls, e);
      cs_classifier_run (cls, &im, (cs_rect) { 0, 0, W, H }, prob, mask, NULL, W, NULL);
      /* the blob stage's single target, grown into its shaded part (blob.h step 8),
       * as colorclassify reports it; the mask is scored after the growth */
      cs_target tg;
      const cs_rect full = { 0, 0, W, H };
      bool found = cs_blob_find (blob, mask, W, prob, full, W, H, NULL, &tg) == CS_OK
          && cs_blob_grow_target (blob, cls, &im, 0, 0, mask, prob, W, full, full, W, H,
              &tg) == CS_OK && !tg.lost;
      if (f > 0 && found && hypot (tg.cx - b.cx, tg.cy - b.cy) <= b.rad)
        on_ball++;
      /* the online update as colorclassify update=true does it (paper 2.2.3) */
      if (update && f % upd_every == 0 && found) {
        int side = (int) (tg.radius / 2);
        side = side < 4 ? 4 : side > 16 ? 16 : side;
        cs_rect pr;
        double gn[3], hn[3], cv[2][2], mc, vc;
        cs_classifier_get_gains (cls, gn);
        cs_update_config uc;
        cs_update_config_default (&uc);
        uc.novelty_mahal = 2.0;      /* colorclassify update-novelty */
        int replaced = -1;
        bool have = cs_blob_random_patch (&tg, (unsigned) f, side, &pr) == CS_OK;
        if (have)
          pr = cs_rect_clip (pr, W, H);
        if (have && pr.width * pr.height >= 9
            && cs_model_patch_colour (&im, pr, gn, hn, cv, &mc, &vc) == CS_OK
            && cs_model_update (&mm, &uc, hn, cv, mc, vc, &replaced) == CS_OK && replaced >= 0)
          cs_classifier_set_model (cls, &mm);
      }
      double t = 0, p = 0, n = 0;
      for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
          double dx = x + 0.5 - b.cx, dy = y + 0.5 - b.cy;
          bool in = dx * dx + dy * dy <= b.rad * b.rad;
          bool m = mask[y * W + x] != 0;
          t += in && m;
          p += !in && m;
          n += in && !m;
        }
      double rec = t / (t + n > 0 ? t + n : 1);
      if (f == 0)
        rec1 = rec;
      else {
        tp += t;
        fp += p;
        fn += n;
        minrec = rec < minrec ? rec : minrec;
      }
    }
    double f1 = 2 * tp / (2 * tp + fp + fn > 0 ? 2 * tp + fp + fn : 1);
    res[run][li][0] = minrec;
    res[run][li][1] = f1;
    res[run][li][2] = rec1;
    res[run][li][3] = on_ball / (double) (FRAMES - 1);
  }
  }
  cs_classifier_destroy (cls);
  cs_blob_destroy (blob);
  printf ("stress: %-18s | %-28s | %-28s | %-28s |\n", "", "plain", "constancy",
      "constancy + online update");
  printf ("stress: %-18s |", "light");
  for (int run = 0; run < 3; run++)
    printf (" %7s %5s %7s %6s |", "min rec", "F1", "rec 1st", "target");
  printf ("\n");
  double mean[3][4] = { { 0 } };
  int at_goal[3] = { 0, 0, 0 }, rec_ok[3] = { 0, 0, 0 };
  for (int li = 0; li < nl; li++) {
    printf ("stress: %-18s |", lights[li].name);
    for (int run = 0; run < 3; run++) {
      bool ok = res[run][li][0] >= 0.8 && res[run][li][1] >= 0.9;
      at_goal[run] += ok;
      rec_ok[run] += res[run][li][0] >= 0.8;
      for (int k = 0; k < 4; k++)
        mean[run][k] += res[run][li][k] / nl;
      printf (" %7.3f %5.3f %7.3f %6.3f%s|", res[run][li][0], res[run][li][1],
          res[run][li][2], res[run][li][3], ok ? " " : "<");
    }
    printf ("\n");
  }
  printf ("stress: %-18s |", "mean");
  for (int run = 0; run < 3; run++)
    printf (" %7.3f %5.3f %7.3f %6.3f |", mean[run][0], mean[run][1], mean[run][2],
        mean[run][3]);
  printf ("\nstress: '<' short of goal (recall >= 0.80 on every frame after the first and "
      "F1 >= 0.90): lights at goal %d of %d plain, %d with constancy, %d with constancy "
      "and the online update\n", at_goal[0], nl, at_goal[1], at_goal[2]);
  if (quick) {
    printf ("stress: checked %d lights under memcheck or the sanitizers; the figures are "
        "asserted in the plain build\n", nl);
    return 0;
  }
  /* What holds today, each with its goal beside it. */
  struct { const char *what; double v, bound, goal; } chk[] = {
    { "lights at goal, plain", at_goal[0], AT_GOAL_PLAIN, nl },
    { "lights with recall >= 0.8 after frame 1, plain", rec_ok[0], REC_OK_PLAIN, nl },
    { "mean least recall after frame 1, plain", mean[0][0], MIN_REC_PLAIN, 0.80 },
    { "mean F1, plain", mean[0][1], F1_PLAIN, 0.90 },
    { "mean share of frames with the target on the ball, plain", mean[0][3], TGT_PLAIN, 0.90 },
    { "mean F1, constancy", mean[1][1], F1_CC, 0.90 },
    { "mean F1, constancy + online update", mean[2][1], F1_UPD, 0.90 },
  };
  int ok = 1;
  for (size_t k = 0; k < sizeof chk / sizeof chk[0]; k++) {
    printf ("stress: %-40s %7.3f  asserted >= %.3f, goal >= %.2f\n", chk[k].what, chk[k].v,
        chk[k].bound, chk[k].goal);
    if (!(chk[k].v >= chk[k].bound)) {
      fprintf (stderr, "FAIL: %s = %.3f < %.3f\n", chk[k].what, chk[k].v, chk[k].bound);
      ok = 0;
    }
  }
  return ok ? 0 : 1;
}
