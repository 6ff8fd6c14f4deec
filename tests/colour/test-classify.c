/* tests/colour/test-classify.c — the per-pixel MAP classifier (eq. 10–12): F1 under
 * light changes against a fixed HSV threshold, posterior behaviour, p(o) floor,
 * illumination map voting/decay/shift, ROI-only writes, formats, bad arguments. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "colorservo/blob.h"
#include "colorservo/classify.h"
#include "colorservo/colour.h"
#include "colorservo/scene.h"
#include "synth.h"
#include "testmodel.h"

#define W 320
#define H 240

enum { L_NEUTRAL, L_DIM, L_WARM, L_COOL, L_WARMDIM, L_COOLDIM, N_LIGHTS };
static const char *light_names[N_LIGHTS] = { "neutral", "5x dimmer", "warm 3000K",
  "cool 7500K", "warm dim", "cool dim" };

static synth_light
light_of (int l)
{
  switch (l) {
    case L_NEUTRAL: return synth_light_neutral (1.0);
    case L_DIM: return synth_light_neutral (0.2);
    case L_WARM: return synth_light_warm (1.0);
    case L_COOL: return synth_light_cool (1.0);
    case L_WARMDIM: return synth_light_warm (0.2);
    default: return synth_light_cool (0.2);
  }
}

static void
scene_init (synth_scene *s)
{
  synth_scene_default (s, W, H);
  s->shadow = 1;
}

static void
model_init (cs_model *m)
{
  synth_scene s;
  scene_init (&s);
  synth_light lights[N_LIGHTS];
  for (int l = 0; l < N_LIGHTS; l++)
    lights[l] = light_of (l);
  testmodel_build (m, &s, lights, N_LIGHTS, 1e-4);
}

typedef struct {
  uint8_t rgb[W * H * 3];
  uint8_t truth[W * H];
  uint8_t prob[W * H], mask[W * H];
  int8_t light[W * H];
} frame_buf;

static frame_buf *
frame_new (void)
{
  frame_buf *f = calloc (1, sizeof *f);
  ck_assert_ptr_nonnull (f);
  return f;
}

/* A frame of the synth scene under the neutral light, noise seed `seed`, rendered
 * into a new frame_buf (free it). */
static frame_buf *
neutral_frame (synth_scene *s, unsigned seed)
{
  frame_buf *f = frame_new ();
  scene_init (s);
  s->light = light_of (L_NEUTRAL);
  s->noise_seed = seed;
  synth_render (s, f->rgb, W * 3, f->truth, W);
  return f;
}

static cs_image
frame_image (frame_buf *f)
{
  cs_image img = { f->rgb, W, H, W * 3, CS_PIX_RGB };
  return img;
}

static const cs_rect full = { 0, 0, W, H };

static double
run_f1 (cs_classifier *cls, frame_buf *f, cs_classify_stats *st)
{
  cs_image img = frame_image (f);
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, f->mask, f->light, W,
          st), CS_OK);
  return synth_f1 (f->mask, W, f->truth, W, W, H, 0, 0, 0, 0, NULL, NULL);
}

/* ---- F1 under light changes, against a fixed HSV threshold -------------------- */

START_TEST (test_light_change_f1)
{
  cs_model m;
  model_init (&m);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);

  /* HSV tuned on the first light's first frame (labelled by the ground truth) */
  s.light = light_of (L_NEUTRAL);
  s.noise_seed = 500;
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  cs_image img = frame_image (f);
  cs_hsv_range hsv;
  ck_assert_int_eq (cs_hsv_tune (&img, f->truth, W, full, 0.98, 0.02, &hsv), CS_OK);

  double ours[N_LIGHTS], first[N_LIGHTS], base[N_LIGHTS];
  double ours_changed = 0, base_changed = 0, base_worst = 1;
  printf ("colour/classify: F1 per light (3rd frame under it; 1st frame) vs HSV "
      "tuned on neutral [H %.0f-%.0f S %.2f-%.2f V %.2f-%.2f]\n", hsv.h_lo, hsv.h_hi,
      hsv.s_lo, hsv.s_hi, hsv.v_lo, hsv.v_hi);
  for (int l = 0; l < N_LIGHTS; l++) {
    s.light = light_of (l);
    cs_classify_stats st;
    for (int k = 0; k < 3; k++) {
      s.noise_seed = 100 + 10 * l + k;
      synth_render (&s, f->rgb, W * 3, f->truth, W);
      double f1 = run_f1 (cls, f, &st);
      if (k == 0)
        first[l] = f1;
      ours[l] = f1;
    }
    int nt;
    ck_assert_int_eq (cs_hsv_classify (&hsv, &img, full, f->mask, W, &nt), CS_OK);
    base[l] = synth_f1 (f->mask, W, f->truth, W, W, H, 0, 0, 0, 0, NULL, NULL);
    printf ("  %-11s ours %.3f (first frame %.3f, p(o) %.3f, best l %d)  HSV %.3f\n",
        light_names[l], ours[l], first[l], st.p_o, st.best_condition, base[l]);
    if (l != L_NEUTRAL) {
      ours_changed += ours[l] / (N_LIGHTS - 1);
      base_changed += base[l] / (N_LIGHTS - 1);
      if (base[l] < base_worst)
        base_worst = base[l];
    }
    /* the condition the ball is explained by is the one learned under this light
     * (neutral and cool are nearly the same colour for an orange ball) */
    if (l == L_WARM || l == L_WARMDIM)
      ck_assert (st.best_condition == L_WARM || st.best_condition == L_WARMDIM);
  }
  printf ("  mean over changed lights: ours %.3f, HSV %.3f (worst HSV %.3f)\n",
      ours_changed, base_changed, base_worst);
  for (int l = 0; l < N_LIGHTS; l++) {
    ck_assert_msg (ours[l] >= 0.9, "F1 %.3f under %s", ours[l], light_names[l]);
    ck_assert_msg (first[l] >= 0.8, "first-frame F1 %.3f under %s", first[l],
        light_names[l]);
  }
  ck_assert_msg (base[L_NEUTRAL] >= 0.9, "HSV on its own light: %.3f", base[L_NEUTRAL]);
  ck_assert_msg (base_changed <= 0.5 && ours_changed - base_changed >= 0.4,
      "HSV %.3f vs ours %.3f", base_changed, ours_changed);
  ck_assert (base_worst < 0.2);
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

/* The model's calibrated noise σ (model.h noise_sigma) is the classifier's by default
 * (CS_CLASSIFY_NOISE_FROM_MODEL); a σ in the config overrides it; a bad one in the
 * model is refused. */
START_TEST (test_noise_from_model)
{
  cs_model m;
  model_init (&m);
  synth_scene s;
  frame_buf *f = neutral_frame (&s, 700);
  cs_classify_stats st;
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  const double f1_default = run_f1 (cls, f, &st);
  static uint8_t mask_default[W * H];
  memcpy (mask_default, f->mask, sizeof mask_default);
  cs_classifier_destroy (cls);
  /* a model calibrated at the largest σ: its hues are noise nearly everywhere */
  m.noise_sigma = CS_MODEL_MAX_NOISE_SIGMA;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  const double f1_model = run_f1 (cls, f, &st);
  cs_classifier_destroy (cls);
  /* the config's σ wins over the model's: the default σ's mask, bit for bit */
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.noise_sigma = CS_CLASSIFY_NOISE_SIGMA_DEFAULT;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
  const double f1_cfg = run_f1 (cls, f, &st);
  ck_assert (memcmp (mask_default, f->mask, sizeof mask_default) == 0);
  cs_classifier_destroy (cls);
  printf ("colour/classify: model noise sigma: F1 %.3f (uncalibrated model, sigma 2.4), "
      "%.3f (model sigma %.0f), %.3f (the same model, config sigma 2.4)\n", f1_default,
      f1_model, CS_MODEL_MAX_NOISE_SIGMA, f1_cfg);
  ck_assert (f1_default >= 0.9);
  ck_assert (f1_model < 0.5 * f1_default);
  const double bad[] = { -1, NAN, CS_MODEL_MAX_NOISE_SIGMA + 1 };
  for (int k = 0; k < 3; k++) {
    m.noise_sigma = bad[k];
    ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_ERR_ARG);
    ck_assert_ptr_null (cls);
  }
  free (f);
}
END_TEST

/* The chroma cue beside l1l2l3: measured, and it must not hurt. */
START_TEST (test_chroma_cue)
{
  cs_model m;
  model_init (&m);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  double f1[2];
  for (int use = 0; use < 2; use++) {
    cs_classifier_config cfg;
    cs_classifier_config_default (&cfg);
    cfg.use_chroma = use;
    cs_classifier *cls = NULL;
    ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
    double sum = 0;
    for (int l = 0; l < N_LIGHTS; l++) {
      s.light = light_of (l);
      s.noise_seed = 300 + l;
      synth_render (&s, f->rgb, W * 3, f->truth, W);
      cs_classifier_reset (cls);
      sum += run_f1 (cls, f, NULL);
    }
    f1[use] = sum / N_LIGHTS;
    cs_classifier_destroy (cls);
  }
  printf ("colour/classify: first-frame mean F1 without chroma cue %.3f, with %.3f\n",
      f1[0], f1[1]);
  ck_assert (f1[1] >= f1[0] - 0.005);
  ck_assert (f1[1] >= 0.85);
  free (f);
}
END_TEST

/* ---- posterior ---------------------------------------------------------------------- */

static long
count_fp (const frame_buf *f)
{
  long n = 0;
  for (int i = 0; i < W * H; i++)
    n += f->mask[i] && !f->truth[i];
  return n;
}

START_TEST (test_background_only)
{
  cs_model m;
  model_init (&m);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.cx = -10 * s.radius;          /* no ball in the frame */
  s.n_distractors = 6;
  /* neutral light: the skin-like distractors are near the ball's hue only */
  {
    cs_classifier *cls = NULL;
    ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
    s.light = light_of (L_NEUTRAL);
    cs_classify_stats st;
    long fp0 = 0;
    for (int k = 0; k < 5; k++) {
      s.noise_seed = 40 + k;
      synth_render (&s, f->rgb, W * 3, f->truth, W);
      run_f1 (cls, f, &st);
      if (k == 0)
        fp0 = count_fp (f);
    }
    long fp = count_fp (f);
    printf ("colour/classify: background-only, neutral: FP %ld then %ld of %d px, "
        "p(o) next %.4f\n", fp0, fp, W * H, st.p_o_next);
    ck_assert (fp0 <= W * H / 1000);
    ck_assert (fp <= W * H / 1000);
    ck_assert (st.p_o_next <= 0.011);
    cs_classifier_destroy (cls);
  }
  /* warm light: the distractors now take the ball's colour under the neutral lamp.
   * The background histogram learns them and the posterior falls. */
  {
    cs_classifier *cls = NULL;
    ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
    s.light = light_of (L_WARM);
    long fp[10];
    for (int k = 0; k < 10; k++) {
      s.noise_seed = 60 + k;
      synth_render (&s, f->rgb, W * 3, f->truth, W);
      run_f1 (cls, f, NULL);
      fp[k] = count_fp (f);
    }
    printf ("colour/classify: background-only, warm look-alikes: FP frame 1 %ld, "
        "frame 5 %ld, frame 10 %ld\n", fp[0], fp[4], fp[9]);
    ck_assert (fp[9] <= fp[0] / 2);
    ck_assert (fp[9] <= W * H / 50);
    cs_classifier_destroy (cls);
  }
  free (f);
}
END_TEST

START_TEST (test_p_o_floor_recovers)
{
  cs_model m;
  model_init (&m);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = light_of (L_NEUTRAL);
  double f1_after[2];
  double floors[2] = { 1e-7, 0.01 };
  for (int v = 0; v < 2; v++) {
    cs_classifier_config cfg;
    cs_classifier_config_default (&cfg);
    cfg.p_o_floor = floors[v];
    cs_classifier *cls = NULL;
    ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
    cs_classify_stats st;
    s.noise_seed = 7;
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    double f1 = run_f1 (cls, f, &st);
    ck_assert (f1 >= 0.9);
    /* p(o) follows the target fraction */
    double frac = 0;
    for (int i = 0; i < W * H; i++)
      frac += f->truth[i] != 0;
    frac /= W * H;
    ck_assert (fabs (st.p_o_next - frac) < 0.2 * frac);
    /* an all-miss frame: the lights go out */
    memset (f->rgb, 0, sizeof f->rgb);
    run_f1 (cls, f, &st);
    ck_assert_int_eq (st.n_target, 0);
    ck_assert (fabs (st.p_o_next - floors[v]) < 1e-12);
    /* the ball is back */
    s.noise_seed = 8;
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    f1_after[v] = run_f1 (cls, f, &st);
    cs_classifier_destroy (cls);
  }
  printf ("colour/classify: F1 right after an all-miss frame: floor 1e-7 %.3f, "
      "floor 0.01 %.3f\n", f1_after[0], f1_after[1]);
  /* the floor's ceiling follows p_o_floor (classify.h "Stability"), so even a
   * vanishing prior keeps the model's core colours target: no collapse */
  ck_assert (f1_after[1] >= 0.9);
  ck_assert (f1_after[0] >= 0.9);
  free (f);
}
END_TEST

/* A found target keeps being found while look-alikes fill the frame (classify.h
 * "Stability"): the warm-lit distractors take the ball's colours and are detected
 * with it; whatever the zone and the histogram make of them, the ball's own pixels
 * stay target frame after frame (no self-reinforcing collapse, no ring). */
START_TEST (test_target_never_erased)
{
  cs_model m;
  model_init (&m);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = light_of (L_WARM);
  s.n_distractors = 6;
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  double worst = 1.0;
  for (int k = 0; k < 20; k++) {
    s.noise_seed = 300 + k;
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    run_f1 (cls, f, NULL);
    long in = 0, hit = 0;
    for (int i = 0; i < W * H; i++)
      if (f->truth[i]) {
        in++;
        hit += f->mask[i] != 0;
      }
    ck_assert (in > 0);
    double rec = (double) hit / in;
    worst = rec < worst ? rec : worst;
  }
  printf ("colour/classify: ball among warm look-alikes, 20 frames: worst recall %.3f\n",
      worst);
  ck_assert (worst >= 0.9);
  cs_classifier_destroy (cls);
  free (f);
}
END_TEST

/* ---- illumination map ---------------------------------------------------------------- */

/* p(o) of a frame is the previous frame's target pixels over THIS frame's window
 * (paper 2.2.2): going from the full frame to a window around the ball must not carry
 * the tiny full-frame fraction (which would sit at the floor) into the window. */
START_TEST (test_p_o_follows_window)
{
  cs_model m;
  model_init (&m);
  synth_scene s;
  frame_buf *f = neutral_frame (&s, 3);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  cs_classify_stats st;
  ck_assert (run_f1 (cls, f, &st) >= 0.9);
  const long found = st.n_target;
  ck_assert_int_gt (found, 0);
  /* a window of 4x the ball's bounding box around the truth */
  int x0 = W, y0 = H, x1 = 0, y1 = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++)
      if (f->truth[y * W + x]) {
        x0 = x < x0 ? x : x0; x1 = x > x1 ? x : x1;
        y0 = y < y0 ? y : y0; y1 = y > y1 ? y : y1;
      }
  const int bw = x1 - x0 + 1, bh = y1 - y0 + 1;
  const cs_rect win = cs_rect_clip ((cs_rect) { x0 - bw / 2, y0 - bh / 2, 2 * bw, 2 * bh },
      W, H);
  cs_image img = frame_image (f);
  ck_assert_int_eq (cs_classifier_run (cls, &img, win, f->prob, f->mask, f->light, W, &st),
      CS_OK);
  const double want = (double) found / ((double) win.width * win.height);
  ck_assert_msg (fabs (st.p_o - want) < 1e-9, "p(o) %g, want %g", st.p_o, want);
  ck_assert (st.p_o > 0.1);                        /* far above the 0.01 floor */
  cs_classifier_destroy (cls);
  free (f);
}
END_TEST

START_TEST (test_map_voting_decay_shift)
{
  cs_model m;
  model_init (&m);
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
  float p[CS_MODEL_MAX_CONDITIONS];
  ck_assert_int_eq (cs_classifier_map_at (cls, 0, 0, p), CS_ERR_STATE);
  ck_assert_int_eq (cs_classifier_shift_map (cls, 10, 10), CS_OK);  /* no-op */

  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = light_of (L_WARM);
  for (int k = 0; k < 10; k++) {
    s.noise_seed = 900 + k;
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    run_f1 (cls, f, NULL);
  }
  int cx = (int) s.cx, cy = (int) s.cy;
  ck_assert_int_eq (cs_classifier_map_at (cls, cx, cy, p), CS_OK);
  double sum = 0;
  for (int l = 0; l < N_LIGHTS; l++)
    sum += p[l];
  ck_assert (fabs (sum - 1.0) < 1e-4);
  double warm = p[L_WARM] + p[L_WARMDIM];
  printf ("colour/classify: map at the ball after 10 warm frames: p(warm)+p(warm dim) "
      "%.3f (uniform %.3f), p(neutral) %.3f\n", warm, 2.0 / N_LIGHTS, p[L_NEUTRAL]);
  ck_assert (warm > 0.7);
  ck_assert (p[L_NEUTRAL] < 0.5 / N_LIGHTS);
  float far[CS_MODEL_MAX_CONDITIONS];
  cs_classifier_map_at (cls, 2, 2, far);   /* a corner: no target, stays uniform */
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (far[l] - 1.0 / N_LIGHTS) < 1e-4);

  /* shift by two cells right: the peak follows the scene */
  int cell;
  ck_assert_int_eq (cs_classifier_map_size (cls, NULL, NULL, &cell), CS_OK);
  float before[CS_MODEL_MAX_CONDITIONS], after[CS_MODEL_MAX_CONDITIONS];
  cs_classifier_map_at (cls, cx, cy, before);
  ck_assert_int_eq (cs_classifier_shift_map (cls, 2.0 * cell, 0), CS_OK);
  cs_classifier_map_at (cls, cx + 2 * cell, cy, after);
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (after[l] - before[l]) < 1e-6);
  /* sub-cell motion accumulates: four quarter cells = one cell back */
  for (int k = 0; k < 4; k++)
    ck_assert_int_eq (cs_classifier_shift_map (cls, -0.25 * cell, 0), CS_OK);
  cs_classifier_map_at (cls, cx + cell, cy, after);
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (after[l] - before[l]) < 1e-6);
  /* cells that entered from the left edge are uniform */
  cs_classifier_map_at (cls, 0, cy, after);
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (after[l] - 1.0 / N_LIGHTS) < 1e-6);

  /* decay toward uniform while nothing is seen: p ← (1−δ)p + δ/N per frame */
  cs_classifier_map_at (cls, cx + cell, cy, before);
  memset (f->rgb, 0, sizeof f->rgb);
  for (int k = 0; k < 20; k++)
    run_f1 (cls, f, NULL);
  cs_classifier_map_at (cls, cx + cell, cy, after);
  double kdec = pow (1.0 - cfg.map_decay, 20);
  for (int l = 0; l < N_LIGHTS; l++) {
    double want = 1.0 / N_LIGHTS + (before[l] - 1.0 / N_LIGHTS) * kdec;
    ck_assert_msg (fabs (after[l] - want) < 1e-4, "l %d: %g vs %g", l, after[l], want);
  }
  /* cells outside a call's roi decay all the same, as if every cell decayed every
   * call (the classifier brings a cell up to date when it is read): 30 windowed calls
   * on a corner, then one full frame that reads the cell itself */
  cs_classifier_map_at (cls, cx + cell, cy, before);
  const cs_image blank = frame_image (f);
  const cs_rect corner = { 0, 0, cell, cell };
  for (int k = 0; k < 30; k++)
    ck_assert_int_eq (cs_classifier_run (cls, &blank, corner, NULL, NULL, NULL, W, NULL),
        CS_OK);
  cs_classifier_map_at (cls, cx + cell, cy, after);
  for (int l = 0; l < N_LIGHTS; l++) {
    double want = 1.0 / N_LIGHTS + (before[l] - 1.0 / N_LIGHTS) * pow (1.0 - cfg.map_decay,
        30);
    ck_assert_msg (fabs (after[l] - want) < 1e-5, "roi: l %d: %g vs %g", l, after[l], want);
  }
  run_f1 (cls, f, NULL);
  cs_classifier_map_at (cls, cx + cell, cy, after);
  for (int l = 0; l < N_LIGHTS; l++) {
    double want = 1.0 / N_LIGHTS + (before[l] - 1.0 / N_LIGHTS) * pow (1.0 - cfg.map_decay,
        31);
    ck_assert_msg (fabs (after[l] - want) < 1e-5, "full: l %d: %g vs %g", l, after[l], want);
  }
  /* a huge shift (a bogus feedback event) empties the map, without the signed
   * overflow it used to cause in the cell arithmetic (UBSan) */
  ck_assert (fabs (after[0] - 1.0 / N_LIGHTS) > 1e-3);   /* not uniform yet */
  ck_assert_int_eq (cs_classifier_shift_map (cls, 1e300, -1e300), CS_OK);
  cs_classifier_map_at (cls, cx + cell, cy, after);
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (after[l] - 1.0 / N_LIGHTS) < 1e-6);
  /* the whole map, for display */
  int cols, rows;
  cs_classifier_map_size (cls, &cols, &rows, NULL);
  ck_assert_int_eq (cols, (W + cell - 1) / cell);
  ck_assert_int_eq (rows, (H + cell - 1) / cell);
  size_t nmap = (size_t) cols * rows * N_LIGHTS;
  float *map = malloc (nmap * sizeof (float));
  ck_assert_int_eq (cs_classifier_get_map (cls, map, nmap - 1), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_get_map (cls, map, nmap), CS_OK);
  for (int c = 0; c < cols * rows; c++) {
    double t = 0;
    for (int l = 0; l < N_LIGHTS; l++)
      t += map[c * N_LIGHTS + l];
    ck_assert (fabs (t - 1) < 1e-4);
  }
  free (map);
  /* reset: back to uniform */
  cs_classifier_reset (cls);
  cs_classifier_map_at (cls, cx, cy, after);
  for (int l = 0; l < N_LIGHTS; l++)
    ck_assert (fabs (after[l] - 1.0 / N_LIGHTS) < 1e-6);
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

/* The map makes the lighting condition local: the ball visits the left half of the
 * frame under a warm lamp, then the right half under a neutral one; each half
 * remembers its own lamp, and the votes are counted per condition. */
START_TEST (test_map_two_lamps)
{
  cs_model m;
  model_init (&m);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.n_distractors = 0;
  s.radius = 30;
  cs_classify_stats st[2];
  for (int side = 0; side < 2; side++) {
    s.cx = side ? 250 : 70;
    s.light = light_of (side ? L_NEUTRAL : L_WARM);
    for (int k = 0; k < 8; k++) {
      s.noise_seed = 70 + 10 * side + k;
      synth_render (&s, f->rgb, W * 3, f->truth, W);
      double f1 = run_f1 (cls, f, &st[side]);
      ck_assert_msg (f1 > 0.9, "side %d frame %d F1 %.3f", side, k, f1);
    }
  }
  float pl[CS_MODEL_MAX_CONDITIONS], pr[CS_MODEL_MAX_CONDITIONS];
  cs_classifier_map_at (cls, 70, 120, pl);
  cs_classifier_map_at (cls, 250, 120, pr);
  double lw = pl[L_WARM] + pl[L_WARMDIM], rw = pr[L_WARM] + pr[L_WARMDIM];
  printf ("colour/classify: two lamps: left p(warm) %.3f, right p(warm) %.3f "
      "p(neutral)+p(cool) %.3f; votes on the right: warm %ld neutral+cool %ld\n",
      lw, rw, pr[L_NEUTRAL] + pr[L_COOL], st[1].votes[L_WARM] + st[1].votes[L_WARMDIM],
      st[1].votes[L_NEUTRAL] + st[1].votes[L_COOL]);
  ck_assert (lw > 0.6);     /* remembered after 8 frames of decay */
  ck_assert (rw < 0.1);
  ck_assert (pr[L_NEUTRAL] + pr[L_COOL] + pr[L_DIM] + pr[L_COOLDIM] > 0.8);
  ck_assert (st[0].votes[L_WARM] + st[0].votes[L_WARMDIM] > 0.95 * st[0].n_target);
  ck_assert (st[1].votes[L_WARM] + st[1].votes[L_WARMDIM] < 0.05 * st[1].n_target);
  for (int side = 0; side < 2; side++) {
    long total = 0;
    for (int l = 0; l < N_LIGHTS; l++)
      total += st[side].votes[l];
    ck_assert_int_eq (total, st[side].n_target);
  }
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

/* ---- ROI, formats, code paths ------------------------------------------------------- */

START_TEST (test_roi_only)
{
  cs_model m;
  model_init (&m);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.noise_seed = 3;
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  memset (f->prob, 0xAB, sizeof f->prob);
  memset (f->mask, 0xAB, sizeof f->mask);
  memset (f->light, 0x55, sizeof f->light);
  cs_rect roi = { 150, 100, 300, 300 };   /* partly outside: clipped to 170 × 140 */
  cs_image img = frame_image (f);
  cs_classify_stats st;
  ck_assert_int_eq (cs_classifier_run (cls, &img, roi, f->prob, f->mask, f->light, W,
          &st), CS_OK);
  ck_assert_int_eq (st.roi.x, 150);
  ck_assert_int_eq (st.roi.y, 100);
  ck_assert_int_eq (st.roi.width, 170);
  ck_assert_int_eq (st.roi.height, 140);
  ck_assert_int_eq (st.n_pixels, 170 * 140);
  long inside_t = 0, truth_in = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      int i = y * W + x;
      bool in = x >= 150 && y >= 100;
      if (!in) {
        ck_assert_int_eq (f->prob[i], 0xAB);
        ck_assert_int_eq (f->mask[i], 0xAB);
        ck_assert_int_eq (f->light[i], 0x55);
      } else {
        ck_assert (f->mask[i] == 0 || f->mask[i] == 255);
        ck_assert ((f->mask[i] == 255) == (f->light[i] >= 0));
        ck_assert ((f->mask[i] == 255) == (f->prob[i] >= 128));
        inside_t += f->mask[i] != 0;
        truth_in += f->truth[i] != 0;
      }
    }
  ck_assert_int_eq (inside_t, st.n_target);
  double f1 = synth_f1 (f->mask, W, f->truth, W, W, H, 150, 100, 170, 140, NULL, NULL);
  ck_assert (truth_in > 1000);
  ck_assert (f1 > 0.9);
  /* outputs may be NULL: stats only */
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, NULL, NULL, NULL, 0, &st), CS_OK);
  ck_assert (st.n_target > 4000);
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

static void
repack (const uint8_t *rgb, cs_pixfmt fmt, uint8_t *out, int *stride)
{
  cs_pixlayout lay;
  cs_pixfmt_layout (fmt, &lay);
  *stride = W * lay.bpp + 8;  /* padded rows */
  memset (out, 0x77, (size_t) *stride * H);
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      uint8_t *o = out + (size_t) y * *stride + (size_t) x * lay.bpp;
      const uint8_t *p = rgb + ((size_t) y * W + x) * 3;
      o[lay.r] = p[0];
      o[lay.g] = p[1];
      o[lay.b] = p[2];
    }
}

START_TEST (test_formats_and_paths)
{
  cs_model m;
  model_init (&m);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = light_of (L_WARM);
  s.noise_seed = 11;
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  uint8_t *ref_p = malloc (W * H), *ref_m = malloc (W * H), *buf = malloc ((W * 4 + 8) * H);
  uint8_t *pp = malloc (W * H), *pm = malloc (W * H);
  int8_t *ref_l = malloc (W * H), *pl = malloc (W * H);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  cs_image img = frame_image (f);
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, ref_p, ref_m, ref_l, W, NULL),
      CS_OK);
  cs_classifier_destroy (cls);
  for (int fmt = 0; fmt < CS_PIX_N_FORMATS; fmt++) {
    for (int scalar = 0; scalar < 2; scalar++) {
      if (scalar)
        setenv ("CS_NO_AVX2", "1", 1);
      else
        unsetenv ("CS_NO_AVX2");
      ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
      int stride;
      repack (f->rgb, (cs_pixfmt) fmt, buf, &stride);
      cs_image im = { buf, W, H, stride, (cs_pixfmt) fmt };
      ck_assert_int_eq (cs_classifier_run (cls, &im, full, pp, pm, pl, W, NULL), CS_OK);
      ck_assert_msg (memcmp (pp, ref_p, W * H) == 0, "format %d scalar %d", fmt, scalar);
      ck_assert (memcmp (pm, ref_m, W * H) == 0);
      ck_assert (memcmp (pl, ref_l, W * H) == 0);
      cs_classifier_destroy (cls);
    }
  }
  unsetenv ("CS_NO_AVX2");
  /* odd widths exercise the vector loop's tail */
  for (int w = 1; w <= 21; w += 4) {
    ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
    cs_image im = { f->rgb + (size_t) 100 * W * 3 + 3 * 140, w, 40, W * 3, CS_PIX_RGB };
    cs_classify_stats st;
    ck_assert_int_eq (cs_classifier_run (cls, &im, (cs_rect) { 0, 0, w, 40 }, pp, pm,
            pl, W, &st), CS_OK);
    for (int y = 0; y < 40; y++)
      for (int x = 0; x < w; x++)
        ck_assert_int_eq (pm[y * W + x] != 0, ref_m[(100 + y) * W + 140 + x] != 0);
    cs_classifier_destroy (cls);
  }
  free (ref_p); free (ref_m); free (ref_l); free (buf); free (pp); free (pm); free (pl);
  free (f);
}
END_TEST

START_TEST (test_set_model)
{
  cs_model m, no_warm;
  model_init (&m);
  /* the same model without its two warm conditions */
  no_warm = m;
  int k = 0;
  for (int l = 0; l < N_LIGHTS; l++)
    if (l != L_WARM && l != L_WARMDIM)
      no_warm.cond[k++] = m.cond[l];
  testmodel_finish (&no_warm, k);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&no_warm, NULL, &cls), CS_OK);
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = light_of (L_WARM);
  s.noise_seed = 21;
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  double before = run_f1 (cls, f, NULL);
  ck_assert_int_eq (cs_classifier_set_model (cls, &m), CS_OK);
  cs_classifier_reset (cls);
  double after = run_f1 (cls, f, NULL);
  printf ("colour/classify: warm light, model without warm conditions F1 %.3f, after "
      "set_model with them %.3f\n", before, after);
  ck_assert (after >= 0.85);
  ck_assert (after > before + 0.1);
  /* a bad model is refused and the classifier keeps working unchanged */
  cs_model bad = m;
  bad.cond[0].cov[0][0] = -1;
  ck_assert_int_eq (cs_classifier_set_model (cls, &bad), CS_ERR_ARG);
  cs_classifier_reset (cls);
  ck_assert (fabs (run_f1 (cls, f, NULL) - after) < 1e-9);
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

/* ---- colour constancy (cs_classifier_set_illuminant) ------------------------------ */

/* A model of the neutral light alone, with the neutral scene's grey-edge light as its
 * learning light: under the warm light (a diagonal gain, the von Kries case) the
 * constancy brings the ball back; under the learning light it changes nothing; a
 * model without a learning light ignores it; bad lights are refused. */
#define GE_STEP cs_illum_grey_edge_step (W, H)

/* A neutral frame of seed `seed` into a new *f, its grey-edge light as m's learning
 * light; returns the frame's image. */
static cs_image
learning_light (cs_model *m, synth_scene *s, unsigned seed, frame_buf **f)
{
  *f = neutral_frame (s, seed);
  cs_image img = frame_image (*f);
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, GE_STEP, CS_LEARN_ILLUM_P,
          m->illum), CS_OK);
  return img;
}

START_TEST (test_constancy)
{
  cs_model all, m;
  model_init (&all);
  m = all;
  m.cond[0] = all.cond[L_NEUTRAL];
  testmodel_finish (&m, 1);
  frame_buf *f;
  synth_scene s;
  cs_image img = learning_light (&m, &s, 31, &f);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  double e[3], g[3];
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, GE_STEP, CS_LEARN_ILLUM_P, e),
      CS_OK);
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, e), CS_OK);
  cs_classifier_get_gains (cls, g);
  ck_assert (g[0] == 1.0 && g[1] == 1.0 && g[2] == 1.0);   /* same light: no rebuild */
  double neutral = run_f1 (cls, f, NULL);
  s.light = light_of (L_WARM);
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  cs_classifier_reset (cls);
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, NULL), CS_OK);
  double plain = run_f1 (cls, f, NULL);
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, GE_STEP, CS_LEARN_ILLUM_P, e),
      CS_OK);
  cs_classifier_reset (cls);
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, e), CS_OK);
  cs_classifier_get_gains (cls, g);
  double corrected = run_f1 (cls, f, NULL);
  printf ("colour/classify: constancy: neutral F1 %.3f; warm light F1 %.3f without, %.3f "
      "with (gains %.3f %.3f %.3f)\n", neutral, plain, corrected, g[0], g[1], g[2]);
  ck_assert (neutral >= 0.85);
  ck_assert (corrected >= 0.85);
  ck_assert (corrected > plain + 0.3);
  ck_assert (g[2] > g[0]);            /* a warm light: blue raised against red */
  /* bad lights: refused, the gains kept */
  const double bad[3] = { 1, -1, 1 }, nan3[3] = { 1, NAN, 1 };
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, bad), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, nan3), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_set_illuminant (NULL, e), CS_ERR_ARG);
  double g2[3];
  cs_classifier_get_gains (cls, g2);
  ck_assert (g2[0] == g[0] && g2[1] == g[1] && g2[2] == g[2]);
  cs_classifier_destroy (cls);
  /* a model without a learning light: gains stay 1 */
  m.illum[0] = m.illum[1] = m.illum[2] = 0;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  ck_assert_int_eq (cs_classifier_set_illuminant (cls, e), CS_OK);
  cs_classifier_get_gains (cls, g);
  ck_assert (g[0] == 1.0 && g[1] == 1.0 && g[2] == 1.0);
  cs_classifier_destroy (cls);
  /* the estimator's refusals: a flat frame, bad arguments */
  memset (f->rgb, 128, sizeof f->rgb);
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, 4, 6, e), CS_ERR_NODATA);
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, 0, 6, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, 4, 0.5, e), CS_ERR_ARG);
  ck_assert_int_eq (cs_illum_grey_edge (NULL, full, 4, 6, e), CS_ERR_ARG);
  free (f);
}
END_TEST

/* A table rebuild moves the candidates' histogram bins (classify.c keeps the bins in
 * slots, the candidates' first): gains there and back (two rebuilds, the second with
 * the first's candidates) leave the background histogram and every output as those of
 * a classifier that was never rebuilt, bit for bit. */
/* Asserts B(h) of a and b equal on a grid of colours; returns the candidates among
 * them. */
static int
same_background (const cs_classifier *a, const cs_classifier *b)
{
  int n = 0;
  for (int r = 0; r < 256; r += 5)
    for (int g = 0; g < 256; g += 5)
      for (int c = 0; c < 256; c += 5) {
        const double ba = cs_classifier_background (a, (uint8_t) r, (uint8_t) g,
            (uint8_t) c);
        ck_assert (ba == cs_classifier_background (b, (uint8_t) r, (uint8_t) g,
                (uint8_t) c));
        n += ba >= 0;
      }
  return n;
}

START_TEST (test_rebuild_keeps_histogram)
{
  cs_model m;
  model_init (&m);
  frame_buf *f, *g = frame_new ();
  synth_scene s;
  cs_image img = learning_light (&m, &s, 41, &f);
  cs_classifier *a = NULL, *b = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &a), CS_OK);
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &b), CS_OK);
  for (int k = 0; k < 6; k++) {
    s.noise_seed = 50 + k;
    s.light = light_of (k % 2 ? L_WARM : L_NEUTRAL);
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    memcpy (g->rgb, f->rgb, sizeof f->rgb);
    run_f1 (a, f, NULL);
    run_f1 (b, g, NULL);
  }
  /* there (the warm frame's light: other candidates) and back */
  double e[3], gains[3];
  ck_assert_int_eq (cs_illum_grey_edge (&img, full, GE_STEP, CS_LEARN_ILLUM_P, e), CS_OK);
  ck_assert_int_eq (cs_classifier_set_illuminant (a, e), CS_OK);
  cs_classifier_get_gains (a, gains);
  ck_assert (gains[0] != 1.0 || gains[2] != 1.0);
  ck_assert_int_eq (cs_classifier_set_illuminant (a, NULL), CS_OK);
  const int compared = same_background (a, b);
  ck_assert (compared > 100);
  /* the next frame: the same outputs, and the same teaching (the core kept) */
  s.noise_seed = 60;
  synth_render (&s, f->rgb, W * 3, f->truth, W);
  memcpy (g->rgb, f->rgb, sizeof f->rgb);
  run_f1 (a, f, NULL);
  run_f1 (b, g, NULL);
  ck_assert (memcmp (f->prob, g->prob, sizeof f->prob) == 0);
  ck_assert (memcmp (f->mask, g->mask, sizeof f->mask) == 0);
  ck_assert_int_eq (same_background (a, b), compared);
  printf ("colour/classify: gains there and back: background of %d candidate colours and "
      "the next frame's outputs as without the rebuilds\n", compared);
  cs_classifier_destroy (a);
  cs_classifier_destroy (b);
  free (f);
  free (g);
}
END_TEST

/* ---- dark, noisy ball: noise propagation (classify.h, Σ_noise) ------------------ */

/* Recall on the ball and false-positive rate on the background over frames 11..20
 * of a sequence of the ball lit `intensity` × the learning light, with config sigma
 * `sigma` (0 = no noise propagation); *n_cand receives the table's candidate count,
 * *build_ms its build time. */
static void
dark_run (const cs_model *m, double intensity, double sigma, double *recall,
    double *fpr, long *n_cand, double *build_ms)
{
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.noise_sigma = sigma;
  cfg.noise_exponent = 0.0;     /* synth adds the same σ at every level */
  struct timespec t0, t1;
  clock_gettime (CLOCK_MONOTONIC, &t0);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (m, &cfg, &cls), CS_OK);
  clock_gettime (CLOCK_MONOTONIC, &t1);
  *build_ms = (t1.tv_sec - t0.tv_sec) * 1e3 + (t1.tv_nsec - t0.tv_nsec) * 1e-6;
  frame_buf *f = frame_new ();
  synth_scene s;
  scene_init (&s);
  s.light = synth_light_neutral (intensity);
  long tp = 0, pos = 0, fp = 0, neg = 0;
  cs_classify_stats st;
  for (int k = 0; k < 20; k++) {
    s.noise_seed = 700 + k;
    synth_render (&s, f->rgb, W * 3, f->truth, W);
    run_f1 (cls, f, &st);
    if (k < 10)
      continue;
    for (int i = 0; i < W * H; i++) {
      if (f->truth[i]) {
        pos++;
        tp += f->mask[i] != 0;
      } else {
        neg++;
        fp += f->mask[i] != 0;
      }
    }
  }
  *recall = (double) tp / (double) pos;
  *fpr = (double) fp / (double) neg;
  /* the table's size: candidates of a frame of every quantised colour would be
   * costly to count here; the classifier reports its candidate pixels per frame */
  *n_cand = st.n_candidates;
  free (f);
  cs_classifier_destroy (cls);
}

START_TEST (test_dark_noisy_ball)
{
  /* learned under bright light only (neutral and warm, full intensity) */
  cs_model m;
  synth_scene s;
  scene_init (&s);
  synth_light lights[2] = { synth_light_neutral (1.0), synth_light_warm (1.0) };
  testmodel_build (&m, &s, lights, 2, 1e-4);
  /* the same light: noise propagation must not cost recall nor add false positives */
  double r_on, f_on, r_off, f_off, ms_on, ms_off;
  long c_on, c_off;
  dark_run (&m, 1.0, 2.0, &r_on, &f_on, &c_on, &ms_on);
  dark_run (&m, 1.0, 0.0, &r_off, &f_off, &c_off, &ms_off);
  printf ("colour/classify: bright ball, sigma 2: recall %.3f FP rate %.5f (candidate px "
      "%ld, table %.1f ms); sigma 0: recall %.3f FP rate %.5f (%ld, %.1f ms)\n", r_on,
      f_on, c_on, ms_on, r_off, f_off, c_off, ms_off);
  ck_assert (r_on >= r_off - 0.02);
  ck_assert (f_on <= 0.002);
  /* 16x dimmer (the ball's weak channels fall to a few counts, σ = 2 of noise) */
  const double dim = 0.0625;
  dark_run (&m, dim, 2.0, &r_on, &f_on, &c_on, &ms_on);
  dark_run (&m, dim, 0.0, &r_off, &f_off, &c_off, &ms_off);
  printf ("colour/classify: 16x dimmer ball, sigma 2: recall %.3f FP rate %.5f (candidate "
      "px %ld, table %.1f ms); sigma 0: recall %.3f FP rate %.5f (%ld, %.1f ms)\n", r_on,
      f_on, c_on, ms_on, r_off, f_off, c_off, ms_off);
  /* measured: recall 0.965 with, 0.637 without; FP rate 0 both (4 look-alike
   * distractors in the frame) */
  ck_assert_msg (r_on >= 0.9, "recall with noise propagation %.3f", r_on);
  ck_assert_msg (r_on - r_off >= 0.2, "recall %.3f with vs %.3f without", r_on, r_off);
  ck_assert_msg (f_on <= 0.001, "FP rate with noise propagation %.5f", f_on);
  ck_assert_msg (c_on < 4 * c_off, "candidate pixels %ld vs %ld", c_on, c_off);
}
END_TEST

/* Growth (classify.h "Growth"): under a large calibrated σ the decision keeps the
 * ball's lit part only; grown from the target's box, the mask covers the shaded part
 * too without spilling onto the background, and nothing outside the region moves. */
/* retain_outputs (classify.h "Speed"): a classifier that skips clearing the rows its
 * last call left cleared gives the planes of one that clears every row, frame after
 * frame: the ball moving across rows (rows it leaves must be cleared), a frame
 * without it, the growth writing into the planes every third frame (it reports its
 * rows itself) and the caller deciding the mask again at another threshold every
 * fifth frame (reported with cs_classifier_outputs_changed). A row written behind
 * the classifier's back and not reported keeps what was written: that is the
 * contract, and it shows the rows are really skipped. */
START_TEST (test_retain_outputs)
{
  cs_model m;
  model_init (&m);
  m.noise_sigma = 24.0;        /* so that the growth grows */
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cs_classifier *a = NULL, *b = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &b), CS_OK);
  cfg.retain_outputs = true;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &a), CS_OK);
  frame_buf *fa = frame_new (), *fb = frame_new ();
  long grown = 0, skipped_rows = 0;
  for (int k = 0; k < 24; k++) {
    synth_scene s;
    scene_init (&s);
    s.light = light_of (k % 3 == 2 ? L_WARM : L_NEUTRAL);
    s.noise_seed = 40 + k;
    s.textured = 0;            /* a grey wall: rows without the ball or a disc have no
                                  candidate */
    s.cx += 9 * k - 100;
    s.cy += 5 * k - 50;
    if (k == 11)
      s.cx = -1000;            /* no ball in this frame */
    synth_render (&s, fa->rgb, W * 3, fa->truth, W);
    memcpy (fb->rgb, fa->rgb, sizeof fa->rgb);
    cs_image ia = frame_image (fa), ib = frame_image (fb);
    cs_classify_stats sa, sb;
    ck_assert_int_eq (cs_classifier_run (a, &ia, full, fa->prob, fa->mask, fa->light, W,
            &sa), CS_OK);
    ck_assert_int_eq (cs_classifier_run (b, &ib, full, fb->prob, fb->mask, fb->light, W,
            &sb), CS_OK);
    ck_assert_int_eq (memcmp (fa->prob, fb->prob, sizeof fa->prob), 0);
    ck_assert_int_eq (memcmp (fa->mask, fb->mask, sizeof fa->mask), 0);
    ck_assert_int_eq (memcmp (fa->light, fb->light, sizeof fa->light), 0);
    for (int y = 0; y < H; y++) {
      int clean = 1;
      for (int x = 0; x < W && clean; x++)
        clean = !fa->prob[y * W + x] && !fa->mask[y * W + x] && fa->light[y * W + x] == -1;
      skipped_rows += clean;
    }
    ck_assert_int_gt (sa.n_candidates, 0);
    if (k % 3 == 0 && sa.n_target > 0) {
      long na = 0, nb = 0;
      cs_rect ga, gb;
      ck_assert_int_eq (cs_classifier_grow (a, &ia, sa.target_bbox, fa->prob, fa->mask, W,
              &ga, &na), CS_OK);
      ck_assert_int_eq (cs_classifier_grow (b, &ib, sb.target_bbox, fb->prob, fb->mask, W,
              &gb, &nb), CS_OK);
      ck_assert_int_eq (na, nb);
      grown += na;
    }
    if (k % 5 == 4) {
      for (int i = 0; i < W * H; i++) {
        fa->mask[i] = fa->prob[i] >= 20 ? 255 : 0;
        fb->mask[i] = fb->prob[i] >= 20 ? 255 : 0;
      }
      cs_classifier_outputs_changed (a, full);
    }
  }
  /* rows that held only cleared values (an upper bound of those a retaining call
   * skips: a row of candidates with posterior 0 looks the same) */
  ck_assert_int_gt (skipped_rows, 24 * H / 4);
  ck_assert_int_gt (grown, 0);
  /* an unreported write to a cleared row stays: the rows are skipped. The row:
   * the last one the last call left without a candidate (the same frame again
   * leaves it so) */
  int y = -1;
  for (int r = 0; r < H; r++) {
    int clean = 1;
    for (int x = 0; x < W && clean; x++)
      clean = !fa->prob[r * W + x] && !fa->mask[r * W + x] && fa->light[r * W + x] == -1;
    if (clean)
      y = r;
  }
  ck_assert_int_ge (y, 0);
  fa->prob[y * W] = 77;
  cs_image ia = frame_image (fa);
  ck_assert_int_eq (cs_classifier_run (a, &ia, full, fa->prob, fa->mask, fa->light, W,
          NULL), CS_OK);
  ck_assert_int_eq (fa->prob[y * W], 77);
  /* reported, it is cleared */
  cs_classifier_outputs_changed (a, (cs_rect) { 0, y, W, 1 });
  ck_assert_int_eq (cs_classifier_run (a, &ia, full, fa->prob, fa->mask, fa->light, W,
          NULL), CS_OK);
  ck_assert_int_eq (fa->prob[y * W], 0);
  printf ("colour/classify: retain_outputs: 24 frames equal to clearing every row; "
      "%ld of %d rows held only cleared values; %ld px grown\n", skipped_rows, 24 * H,
      grown);
  cs_classifier_destroy (a);
  cs_classifier_destroy (b);
  free (fa);
  free (fb);
}
END_TEST

START_TEST (test_grow)
{
  cs_model m;
  model_init (&m);
  m.noise_sigma = 24.0;        /* the RoboCup cameras' calibration */
  synth_scene s;
  frame_buf *f = neutral_frame (&s, 900);
  cs_image img = frame_image (f);
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  cs_rect box;
  long n = -1;
  /* before any call there is nothing to grow from */
  ck_assert_int_eq (cs_classifier_grow (cls, &img, full, f->prob, f->mask, W, &box, &n),
      CS_ERR_STATE);
  cs_classify_stats st;
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, f->mask, f->light, W,
          &st), CS_OK);
  double p0, r0, p1, r1;
  synth_f1 (f->mask, W, f->truth, W, W, H, 0, 0, 0, 0, &p0, &r0);
  static uint8_t before[W * H];
  memcpy (before, f->mask, sizeof before);
  ck_assert_int_gt (st.n_target, 0);
  ck_assert_int_eq (cs_classifier_grow (cls, &img, st.target_bbox, f->prob, f->mask, W,
          &box, &n), CS_OK);
  synth_f1 (f->mask, W, f->truth, W, W, H, 0, 0, 0, 0, &p1, &r1);
  printf ("colour/classify: grow (sigma 24): recall %.3f -> %.3f, precision %.3f -> %.3f, "
      "%ld px grown\n", r0, r1, p0, p1, n);
  /* measured: recall 0.669 -> 0.981, precision 1.000 -> 1.000 */
  ck_assert_msg (r1 >= r0 + 0.2 && r1 >= 0.9, "recall %.3f -> %.3f", r0, r1);
  ck_assert_msg (p1 >= p0 - 0.02, "precision %.3f -> %.3f", p0, p1);
  ck_assert_int_gt (n, 0);
  /* only pixels of the region changed, only from 0 to 255, and the box holds them */
  const cs_rect sb = st.target_bbox;
  const int e = sb.width > sb.height ? sb.width : sb.height;
  long changed = 0;
  for (int y = 0; y < H; y++)
    for (int x = 0; x < W; x++) {
      const uint8_t a = before[y * W + x], b = f->mask[y * W + x];
      if (a == b)
        continue;
      changed++;
      ck_assert (a == 0 && b == 255);
      ck_assert (x >= sb.x - e && x < sb.x + sb.width + e && y >= sb.y - e
          && y < sb.y + sb.height + e);
      ck_assert (x >= box.x && x < box.x + box.width && y >= box.y && y < box.y + box.height);
    }
  ck_assert_int_eq (changed, n);
  /* through the blob stage (blob.h step 8): the target's radius from the grown
   * outline, against the ball's */
  {
    memcpy (f->mask, before, sizeof before);
    ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, f->mask, f->light, W,
            &st), CS_OK);
    cs_blob *blob = NULL;
    ck_assert_int_eq (cs_blob_create (NULL, &blob), CS_OK);
    cs_target t0, t1;
    ck_assert_int_eq (cs_blob_find (blob, f->mask, W, f->prob, full, W, H, NULL, &t0),
        CS_OK);
    ck_assert (!t0.lost);
    t1 = t0;
    ck_assert_int_eq (cs_blob_grow_target (blob, cls, &img, 0, 0, f->mask, f->prob, W,
            full, full, W, H, &t1), CS_OK);
    ck_assert (!t1.lost);
    printf ("colour/classify: blob stage, radius %.1f -> %.1f (ball %.1f), centre off by "
        "%.1f -> %.1f px\n", t0.radius, t1.radius, s.radius, hypot (t0.cx - s.cx,
            t0.cy - s.cy), hypot (t1.cx - s.cx, t1.cy - s.cy));
    ck_assert_msg (fabs (t1.radius - s.radius) <= 0.1 * s.radius, "radius %.1f, ball "
        "%.1f", t1.radius, s.radius);
    ck_assert (hypot (t1.cx - s.cx, t1.cy - s.cy) <= 0.1 * s.radius);
    /* a lost target grows from the mask's best speck: of the whole ball only a 4×4
     * patch at its centre left in the mask (16 px, below min_area 20); it grows within
     * the speck's box widened by its side, 12×12 px, into a target there */
    static uint8_t speck[W * H];
    memset (speck, 0, sizeof speck);
    const int sx = (int) s.cx - 2, sy = (int) s.cy - 2;
    for (int y = 0; y < 4; y++)
      for (int x = 0; x < 4; x++)
        speck[(sy + y) * W + sx + x] = 255;
    cs_target lost = cs_target_lost ();
    ck_assert_int_eq (cs_blob_grow_target (blob, cls, &img, 0, 0, speck, f->prob, W,
            full, full, W, H, &lost), CS_OK);
    printf ("colour/classify: lost, grown from a 4x4 speck: area %.0f px, box %dx%d, "
        "centre off by %.1f px\n", lost.area, lost.bbox.width, lost.bbox.height,
        hypot (lost.cx - s.cx, lost.cy - s.cy));
    ck_assert (!lost.lost);
    ck_assert (lost.area > 16);
    ck_assert (lost.bbox.x >= sx - 4 && lost.bbox.y >= sy - 4
        && lost.bbox.x + lost.bbox.width <= sx + 8 && lost.bbox.y + lost.bbox.height <= sy + 8);
    ck_assert (hypot (lost.cx - s.cx, lost.cy - s.cy) <= 2.0);
    /* an empty mask: still lost */
    memset (speck, 0, sizeof speck);
    lost = cs_target_lost ();
    ck_assert_int_eq (cs_blob_grow_target (blob, cls, &img, 0, 0, speck, f->prob, W,
            full, full, W, H, &lost), CS_OK);
    ck_assert (lost.lost);
    /* NULL arguments */
    ck_assert_int_eq (cs_blob_grow_target (blob, NULL, &img, 0, 0, f->mask, f->prob, W,
            full, full, W, H, &t1), CS_ERR_ARG);
    ck_assert_int_eq (cs_blob_grow_target (blob, cls, &img, 0, 0, f->mask, f->prob, W,
            (cs_rect) { 1, 1, W, H }, full, W, H, &t1), CS_ERR_ARG);
    /* the classifier on a crop of the frame (windowcrop mode=crop): the target and its
     * growth in full-frame coordinates through the offsets */
    {
      enum { CW = 160, CH = 120, OX = 80, OY = 60 };
      static uint8_t crop[CW * CH * 3], cp[CW * CH], cm[CW * CH];
      for (int y = 0; y < CH; y++)
        memcpy (crop + (size_t) y * CW * 3, f->rgb + ((size_t) (y + OY) * W + OX) * 3,
            CW * 3);
      cs_image ci = { crop, CW, CH, CW * 3, CS_PIX_RGB };
      cs_classifier *cc = NULL;
      ck_assert_int_eq (cs_classifier_create (&m, NULL, &cc), CS_OK);
      ck_assert_int_eq (cs_classifier_run (cc, &ci, (cs_rect) { 0, 0, CW, CH }, cp, cm,
              NULL, CW, NULL), CS_OK);
      const cs_rect roi = { OX, OY, CW, CH };   /* the crop in the full frame */
      cs_target tc;
      ck_assert_int_eq (cs_blob_find (blob, cm, CW, cp, roi, W, H, NULL, &tc), CS_OK);
      ck_assert (!tc.lost);
      ck_assert_int_eq (cs_blob_grow_target (blob, cc, &ci, OX, OY, cm, cp, CW, roi, roi,
              W, H, &tc), CS_OK);
      ck_assert_msg (hypot (tc.cx - t1.cx, tc.cy - t1.cy) <= 0.5 && fabs (tc.radius
              - t1.radius) <= 0.5, "crop: %.1f,%.1f r %.1f against %.1f,%.1f r %.1f",
          tc.cx, tc.cy, tc.radius, t1.cx, t1.cy, t1.radius);
      printf ("colour/classify: grown through a crop's offsets: centre %.2f,%.2f r %.2f, "
          "full frame %.2f,%.2f r %.2f\n", tc.cx, tc.cy, tc.radius, t1.cx, t1.cy, t1.radius);
      cs_classifier_destroy (cc);
    }
    cs_blob_destroy (blob);
  }
  /* a seed box holding no target pixel grows nothing */
  ck_assert_int_eq (cs_classifier_grow (cls, &img, (cs_rect) { 0, 0, 8, 8 }, f->prob,
          f->mask, W, &box, &n), CS_OK);
  ck_assert_int_eq (n, 0);
  ck_assert_int_eq (box.width, 0);
  /* bad arguments */
  ck_assert_int_eq (cs_classifier_grow (NULL, &img, full, f->prob, f->mask, W, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_grow (cls, NULL, full, f->prob, f->mask, W, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_grow (cls, &img, full, f->prob, NULL, W, NULL, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_grow (cls, &img, full, f->prob, f->mask, W - 1, NULL,
          NULL), CS_ERR_ARG);
  cs_classifier_destroy (cls);
  /* grow_ratio 0: no weak decision, nothing grows */
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.grow_ratio = 0;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, f->mask, f->light, W,
          &st), CS_OK);
  ck_assert_int_eq (cs_classifier_grow (cls, &img, st.target_bbox, f->prob, f->mask, W,
          &box, &n), CS_OK);
  ck_assert_int_eq (n, 0);
  /* after a reset, as before the first call */
  cs_classifier_reset (cls);
  ck_assert_int_eq (cs_classifier_grow (cls, &img, full, f->prob, f->mask, W, &box, &n),
      CS_ERR_STATE);
  cs_classifier_destroy (cls);
  /* out of range */
  cfg.grow_ratio = 0.5;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_ERR_ARG);
  cfg.grow_ratio = NAN;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_ERR_ARG);
  free (f);
}
END_TEST

/* The default noise model (noise_sigma 2.4 at code 128, exponent 0.7) is the
 * simulator's: the same frame rendered with and without sensor noise (scene.h
 * defaults), the per-channel noise σ measured in bands of the clean code value. */
START_TEST (test_noise_default_is_the_simulator)
{
  cs_scene_config sc;
  cs_scene_config_default (&sc);
  ck_assert_int_eq (cs_scene_config_set_camera (&sc, W, H, 60.0), CS_OK);
  sc.lighting = CS_LIGHT_LIGHTS_OFF;     /* the dark room too: off at 0.5 s */
  sc.event_time = 0.5;
  sc.off_ambient = 0.3;
  cs_scene_config clean = sc;
  clean.noise_shot = clean.noise_read = 0.0;
  cs_scene *noisy_s = NULL, *clean_s = NULL;
  ck_assert_int_eq (cs_scene_create (&sc, &noisy_s), CS_OK);
  ck_assert_int_eq (cs_scene_create (&clean, &clean_s), CS_OK);
  uint8_t *a = malloc ((size_t) W * H * 3), *b = malloc ((size_t) W * H * 3);
  ck_assert (a && b);
  static const int band[][2] = { { 12, 20 }, { 26, 36 }, { 50, 70 }, { 110, 146 },
    { 180, 220 } };
  enum { NB = sizeof band / sizeof band[0] };
  double s2[NB] = { 0 }, sx[NB] = { 0 };
  long nn[NB] = { 0 };
  for (int k = 0; k < 4; k++) {
    double t = k < 2 ? 0.1 + 0.1 * k : 1.0 + 0.1 * k;    /* lamp on, lamp off */
    ck_assert_int_eq (cs_scene_render (noisy_s, t, 0, 0, a, W * 3, CS_PIX_RGB, NULL, 0,
            NULL), CS_OK);
    ck_assert_int_eq (cs_scene_render (clean_s, t, 0, 0, b, W * 3, CS_PIX_RGB, NULL, 0,
            NULL), CS_OK);
    for (int i = 0; i < W * H * 3; i++)
      for (int j = 0; j < NB; j++)
        if (b[i] >= band[j][0] && b[i] <= band[j][1]) {
          double d = (double) a[i] - (double) b[i];
          s2[j] += d * d;
          sx[j] += b[i];
          nn[j]++;
        }
  }
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  /* the default takes the model's σ and exponent, which a model without them lacks */
  ck_assert (cfg.noise_sigma == CS_CLASSIFY_NOISE_FROM_MODEL);
  ck_assert (cfg.noise_exponent == CS_CLASSIFY_NOISE_FROM_MODEL);
  cfg.noise_sigma = CS_CLASSIFY_NOISE_SIGMA_DEFAULT;
  cfg.noise_exponent = CS_CLASSIFY_NOISE_EXPONENT_DEFAULT;
  for (int j = 0; j < NB; j++) {
    ck_assert_msg (nn[j] > 500, "band %d..%d: %ld samples", band[j][0], band[j][1], nn[j]);
    double meas = sqrt (s2[j] / nn[j]), x = sx[j] / nn[j];
    double model = cfg.noise_sigma * pow (x / 128.0, -cfg.noise_exponent);
    printf ("colour/classify: simulator noise at code %.0f: sigma %.2f measured, %.2f "
        "by the default model\n", x, meas, model);
    ck_assert_msg (model / meas > 0.7 && model / meas < 1.4,
        "code %.0f: model %.2f vs measured %.2f", x, model, meas);
  }
  free (a);
  free (b);
  cs_scene_destroy (noisy_s);
  cs_scene_destroy (clean_s);
}
END_TEST

/* cs_classifier_is_achromatic: the colours it names are never target (every colour of
 * a 4-count grid, classified as an image), the others include targets, and the floor
 * rises with the noise σ: a pale yellow (D = 120) passes at σ 2.4 and not at σ 24;
 * grey never passes. */
/* The noise the model carries (colorservo-learn's measurement: σ and exponent) is the
 * default's; the config overrides it. A dim orange (36, 21, 5): within 2.5 σ_D of grey
 * under noise growing toward black (exponent 0.7, the classifier's own default), a
 * colour under noise constant in code values (exponent 0, as measured on a camera that
 * has it: tests/interop/pelco_d_head_loop.py). */
START_TEST (test_noise_exponent_from_model)
{
  cs_model m;
  model_init (&m);
  m.noise_sigma = 2.0;
  m.noise_exponent = 0.0;
  cs_classifier *cls = NULL;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  ck_assert (!cs_classifier_is_achromatic (cls, 36, 21, 5));
  cs_classifier_destroy (cls);
  m.noise_exponent = CS_MODEL_NOISE_EXPONENT_DEFAULT;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  ck_assert (cs_classifier_is_achromatic (cls, 36, 21, 5));
  cs_classifier_destroy (cls);
  /* the config's exponent wins over the model's */
  m.noise_exponent = 0.0;
  cs_classifier_config cfg;
  cs_classifier_config_default (&cfg);
  cfg.noise_exponent = CS_CLASSIFY_NOISE_EXPONENT_DEFAULT;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
  ck_assert (cs_classifier_is_achromatic (cls, 36, 21, 5));
  cs_classifier_destroy (cls);
  /* a model without noise: the exponent it holds is not used (0.7, the default) */
  m.noise_sigma = 0.0;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  ck_assert (cs_classifier_is_achromatic (cls, 36, 21, 5));
  cs_classifier_destroy (cls);
  /* out of range in the model or the config: refused */
  m.noise_sigma = 2.0;
  m.noise_exponent = 2.5;
  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_ERR_ARG);
  m.noise_exponent = 0.0;
  cfg.noise_exponent = -0.5;
  ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_ERR_ARG);
}
END_TEST

START_TEST (test_achromatic_query)
{
  cs_model m;
  model_init (&m);
  const double sig[2] = { CS_CLASSIFY_NOISE_SIGMA_DEFAULT, 24.0 };
  enum { GW = 64 * 64, GH = 64 };
  uint8_t *img = malloc ((size_t) GW * GH * 3), *prob = malloc ((size_t) GW * GH);
  uint8_t *mask = malloc ((size_t) GW * GH);
  ck_assert (img && prob && mask);
  for (int r = 0; r < 64; r++)
    for (int g = 0; g < 64; g++)
      for (int b = 0; b < 64; b++) {
        uint8_t *q = img + 3 * ((size_t) b * GW + r * 64 + g);
        q[0] = (uint8_t) (4 * r + 1);
        q[1] = (uint8_t) (4 * g + 2);
        q[2] = (uint8_t) (4 * b + 3);
      }
  for (int k = 0; k < 2; k++) {
    cs_classifier_config cfg;
    cs_classifier_config_default (&cfg);
    cfg.noise_sigma = sig[k];
    cs_classifier *cls = NULL;
    ck_assert_int_eq (cs_classifier_create (&m, &cfg, &cls), CS_OK);
    const cs_image im = { img, GW, GH, GW * 3, CS_PIX_RGB };
    ck_assert_int_eq (cs_classifier_run (cls, &im, (cs_rect) { 0, 0, GW, GH }, prob, mask,
            NULL, GW, NULL), CS_OK);
    long pale = 0, pale_hit = 0, other_hit = 0;
    for (size_t i = 0; i < (size_t) GW * GH; i++) {
      const uint8_t *q = img + 3 * i;
      if (cs_classifier_is_achromatic (cls, q[0], q[1], q[2])) {
        pale++;
        pale_hit += prob[i] != 0 || mask[i] != 0;
      } else {
        other_hit += mask[i] != 0;
      }
    }
    printf ("colour/classify: sigma %.1f: %ld of %d grid colours achromatic, %ld of "
        "them with a posterior; %ld others target\n", sig[k], pale, GW * GH, pale_hit,
        other_hit);
    ck_assert_int_eq (pale_hit, 0);
    ck_assert (pale > 0 && other_hit > 0);
    ck_assert (cs_classifier_is_achromatic (cls, 128, 128, 128));
    ck_assert (!cs_classifier_is_achromatic (cls, 250, 210, 40));
    /* a channel at 0 has the noise of code 8, 7σ: at σ 24 even a saturated yellow */
    ck_assert (cs_classifier_is_achromatic (cls, 255, 200, 0) == (k == 1));
    ck_assert (cs_classifier_is_achromatic (cls, 200, 185, 140) == (k == 1));
    cs_classifier_destroy (cls);
  }
  ck_assert (!cs_classifier_is_achromatic (NULL, 255, 0, 0));
  free (img);
  free (prob);
  free (mask);
}
END_TEST

/* ---- bad arguments ------------------------------------------------------------------- */

START_TEST (test_bad_arguments)
{
  cs_model m;
  model_init (&m);
  cs_classifier *cls = (cs_classifier *) 0x1;
  ck_assert_int_eq (cs_classifier_create (NULL, NULL, &cls), CS_ERR_ARG);
  ck_assert_ptr_null (cls);
  ck_assert_int_eq (cs_classifier_create (&m, NULL, NULL), CS_ERR_ARG);

  /* every configuration value out of range or NaN */
  for (int which = 0; which < 32; which++) {
    cs_classifier_config c;
    cs_classifier_config_default (&c);
    switch (which) {
      case 0: c.threshold = 0; break;
      case 1: c.threshold = 1; break;
      case 2: c.threshold = NAN; break;
      case 3: c.p_o_floor = 0; break;
      case 4: c.p_o_floor = 0.6; break;
      case 5: c.p_o_floor = NAN; break;
      case 6: c.p_o_initial = 0.001; break;   /* below the floor */
      case 7: c.p_o_initial = NAN; break;
      case 8: c.map_cell = 0; break;
      case 9: c.map_cell = -32; break;
      case 10: c.map_cell = 4096; break;
      case 11: c.map_rate = -0.1; break;
      case 12: c.map_rate = NAN; break;
      case 13: c.map_decay = 1.5; break;
      case 14: c.achromatic = -1; break;
      case 15: c.achromatic = INFINITY; break;
      case 16: c.gate = 0.5; break;
      case 17: c.gate = NAN; break;
      case 18: c.bg_floor = 0; break;
      case 19: c.bg_floor = NAN; break;
      case 20: c.bg_rate = 0; break;
      case 21: c.bg_rate = 2; break;
      case 22: c.lut_bits = 3; break;
      case 23: c.noise_sigma = -0.5; break;
      case 24: c.noise_sigma = 65; break;
      case 25: c.noise_sigma = NAN; break;
      case 26: c.noise_exponent = -0.1; break;
      case 27: c.noise_exponent = 2.5; break;
      case 28: c.noise_exponent = NAN; break;
      case 29: c.bg_floor_min = 0; break;
      case 30: c.bg_floor_min = NAN; break;
      default: c.lut_bits = 8; break;
    }
    cls = (cs_classifier *) 0x1;
    ck_assert_msg (cs_classifier_create (&m, &c, &cls) == CS_ERR_ARG, "config %d", which);
    ck_assert_ptr_null (cls);
  }
  /* bad models */
  for (int which = 0; which < 10; which++) {
    cs_model b = m;
    switch (which) {
      case 0: b.n_conditions = 0; break;
      case 1: b.n_conditions = -3; break;
      case 2: b.n_conditions = CS_MODEL_MAX_CONDITIONS + 1; break;
      case 3: b.cond[1].h_n[0] = NAN; break;
      case 4: b.cond[2].cov[0][0] = 0; break;             /* not positive definite */
      case 5: b.cond[2].cov[0][1] = b.cond[2].cov[1][0] = 1.0; break;  /* det < 0 */
      case 6: b.cond[3].cov[0][1] = 0.5; break;           /* not symmetric */
      case 7: b.cond[0].chroma_var = -0.1; break;
      case 8: b.cond[4].weight = -0.2; break;
      default:
        for (int l = 0; l < b.n_conditions; l++)
          b.cond[l].weight = 0;
        break;
    }
    cls = (cs_classifier *) 0x1;
    ck_assert_msg (cs_classifier_create (&b, NULL, &cls) == CS_ERR_ARG, "model %d", which);
    ck_assert_ptr_null (cls);
  }

  ck_assert_int_eq (cs_classifier_create (&m, NULL, &cls), CS_OK);
  frame_buf *f = frame_new ();
  cs_image img = frame_image (f);
  ck_assert_int_eq (cs_classifier_run (NULL, &img, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_run (cls, NULL, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  cs_image bad = img;
  bad.data = NULL;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  bad = img;
  bad.format = CS_PIX_N_FORMATS;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  bad.format = (cs_pixfmt) -1;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  bad = img;
  bad.width = 0;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  bad = img;
  bad.height = -5;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  bad = img;
  bad.stride = W * 3 - 1;
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, f->prob, NULL, NULL, W, NULL),
      CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, NULL, NULL, W - 1, NULL),
      CS_ERR_ARG);
  bad = img;
  bad.width = 70000;
  bad.height = 1;
  bad.stride = 3 * 70000;   /* never read: refused before */
  ck_assert_int_eq (cs_classifier_run (cls, &bad, full, NULL, NULL, NULL, 0, NULL),
      CS_ERR_UNSUPPORTED);
  ck_assert_int_eq (cs_classifier_run (cls, &img, (cs_rect) { 0, 0, 0, 10 }, f->prob,
          NULL, NULL, W, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_run (cls, &img, (cs_rect) { 0, 0, 10, -1 }, f->prob,
          NULL, NULL, W, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_run (cls, &img, (cs_rect) { W, 0, 10, 10 }, f->prob,
          NULL, NULL, W, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_run (cls, &img, (cs_rect) { -20, -20, 10, 10 },
          f->prob, NULL, NULL, W, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_shift_map (NULL, 1, 1), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_shift_map (cls, NAN, 1), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_shift_map (cls, 1, INFINITY), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_map_size (NULL, NULL, NULL, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_map_size (cls, NULL, NULL, NULL), CS_ERR_STATE);
  float mp[64];
  ck_assert_int_eq (cs_classifier_get_map (cls, mp, 64), CS_ERR_STATE);
  ck_assert_int_eq (cs_classifier_get_map (NULL, mp, 64), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_map_at (cls, 0, 0, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_set_model (NULL, &m), CS_ERR_ARG);
  ck_assert_int_eq (cs_classifier_set_model (cls, NULL), CS_ERR_ARG);
  cs_model zero = m;
  zero.n_conditions = 0;
  ck_assert_int_eq (cs_classifier_set_model (cls, &zero), CS_ERR_ARG);
  ck_assert (cs_classifier_p_o (NULL) == 0.0);
  cs_classifier_reset (NULL);
  cs_classifier_destroy (NULL);
  cs_classifier_config_default (NULL);
  /* after all that the classifier works */
  ck_assert_int_eq (cs_classifier_run (cls, &img, full, f->prob, f->mask, f->light, W,
          NULL), CS_OK);
  ck_assert_int_eq (cs_classifier_get_map (cls, NULL, 0), CS_ERR_ARG);
  free (f);
  cs_classifier_destroy (cls);
}
END_TEST

static Suite *
classify_suite (void)
{
  Suite *s = suite_create ("colour/classify");
  TCase *tc = tcase_create ("classify");
  tcase_set_timeout (tc, 120);
  tcase_add_test (tc, test_light_change_f1);
  tcase_add_test (tc, test_chroma_cue);
  tcase_add_test (tc, test_noise_from_model);
  tcase_add_test (tc, test_background_only);
  tcase_add_test (tc, test_p_o_floor_recovers);
  tcase_add_test (tc, test_target_never_erased);
  tcase_add_test (tc, test_p_o_follows_window);
  tcase_add_test (tc, test_map_voting_decay_shift);
  tcase_add_test (tc, test_map_two_lamps);
  tcase_add_test (tc, test_roi_only);
  tcase_add_test (tc, test_formats_and_paths);
  tcase_add_test (tc, test_set_model);
  tcase_add_test (tc, test_constancy);
  tcase_add_test (tc, test_rebuild_keeps_histogram);
  tcase_add_test (tc, test_dark_noisy_ball);
  tcase_add_test (tc, test_grow);
  tcase_add_test (tc, test_retain_outputs);
  tcase_add_test (tc, test_noise_default_is_the_simulator);
  tcase_add_test (tc, test_noise_exponent_from_model);
  tcase_add_test (tc, test_achromatic_query);
  tcase_add_test (tc, test_bad_arguments);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (classify_suite ());
  srunner_run_all (sr, CK_NORMAL);
  int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? 1 : 0;
}
