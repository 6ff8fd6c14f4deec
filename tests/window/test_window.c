/* tests/window — the LMS search-window predictor (paper section 3.5, eq. 46–49).
 *
 * Trajectories are generated with a pinhole camera (f = 1000 px, 1920×1080) looking at
 * a sphere of radius 0.1 m; the detector is modelled as the true projected centre plus
 * Gaussian noise and σ = r/2 (a uniform disc) with a few % noise. Fixed seeds. */
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/window.h"

#define W 1920
#define H 1080
#define FOCAL 1000.0
#define RADIUS_M 0.1
#define FPS 30.0
#define WARMUP 10

/* ---- deterministic noise ---------------------------------------------------------- */
static uint64_t rng_state;

static void
rng_seed (uint64_t s)
{
  rng_state = s * 6364136223846793005ULL + 1442695040888963407ULL;
}

static double
rng_uniform (void)
{
  rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
  return ((rng_state >> 11) + 0.5) / 9007199254740992.0;
}

static double
rng_gauss (void)
{
  const double u1 = rng_uniform (), u2 = rng_uniform ();
  return sqrt (-2.0 * log (u1)) * cos (2.0 * M_PI * u2);
}

/* ---- scene ---------------------------------------------------------------------- */
typedef enum { TRAJ_PASS_BY, TRAJ_APPROACH_RECEDE, TRAJ_WEAVE } traj_kind;

/* World position (camera frame, metres) of the target at frame k. */
static void
trajectory (traj_kind kind, int k, double *X, double *Y, double *Z)
{
  const double t = k / FPS;
  switch (kind) {
    case TRAJ_PASS_BY:        /* 1 m/s across at 4 m, a slight bob */
      *X = -3.0 + 1.0 * t;
      *Y = 0.2 + 0.1 * sin (2.0 * M_PI * 0.4 * t);
      *Z = 4.0;
      break;
    case TRAJ_APPROACH_RECEDE: /* 8 m → 1.5 m → 8 m in 12 s, swinging sideways */
      *Z = 4.75 + 3.25 * cos (2.0 * M_PI * t / 12.0);
      *X = 0.4 * sin (2.0 * M_PI * t / 5.0);
      *Y = -0.1 + 0.1 * cos (2.0 * M_PI * t / 7.0);
      break;
    default:                  /* TRAJ_WEAVE: fast sideways weave at 3 m */
      *X = 1.2 * sin (2.0 * M_PI * 0.5 * t);
      *Y = 0.4 * sin (2.0 * M_PI * 0.3 * t);
      *Z = 3.0;
      break;
  }
}

typedef struct {
  double cx, cy, r;        /* true image centre and radius, px */
} truth;

/* Projects the target with the camera view displaced by (px, py) px (pan/tilt as an
 * image shift, small-angle). */
static truth
project (traj_kind kind, int k, double px, double py)
{
  double X, Y, Z;
  trajectory (kind, k, &X, &Y, &Z);
  truth tr;
  tr.cx = 0.5 * W + FOCAL * X / Z - px;
  tr.cy = 0.5 * H + FOCAL * Y / Z - py;
  tr.r = FOCAL * RADIUS_M / Z;
  return tr;
}

static bool
contains (cs_rect r, const truth *t)
{
  return t->cx - t->r >= r.x && t->cx + t->r <= r.x + r.width &&
      t->cy - t->r >= r.y && t->cy + t->r <= r.y + r.height;
}

typedef struct {
  int frames;              /* frames scored (after warm-up, target in the frame) */
  int contained;
  double rms_lms;          /* centre prediction error of the predictor, px */
  double rms_const;        /* of the constant-position predictor x̂(k+1) = x̄(k) */
  double mean_area_frac;   /* mean window area / frame area */
  double corr_size;        /* correlation predicted width ↔ true diameter */
  double rel_sigma_err;    /* RMS relative error of σ̂ against the true σ of k+1 */
  double min_width, max_width; /* predicted window width range */
} run_result;

/* Runs n frames. camera_gain > 0: a P-controller pans the view by gain × the detected
 * offset, applied CAM_LATENCY frames later (a real head lags its command); the scene's
 * image motion between this frame and the next (−x_co of eq. 49) is reported unless
 * hide_shift. */
#define CAM_LATENCY 2
static run_result
run (traj_kind kind, int n, cs_window_form form, double noise_px, double camera_gain,
    bool hide_shift, uint64_t seed)
{
  cs_window_config cfg;
  cs_window_config_default (&cfg, W, H);
  cfg.form = form;
  cs_window_predictor *p = NULL;
  ck_assert_int_eq (cs_window_predictor_create (&cfg, &p), CS_OK);
  rng_seed (seed);

  run_result res = { 0 };
  res.min_width = 1e9;
  double se_lms = 0, se_const = 0, se_sig = 0, area = 0;
  double sw = 0, sd = 0, sww = 0, sdd = 0, swd = 0;
  double pan_x = 0, pan_y = 0;
  cs_window win;
  cs_window_predictor_current (p, &win);
  double prev_det_x = 0, prev_det_y = 0;
  bool have_prev = false;
  /* CS_WINDOW_CSV=dir: one CSV per run (the data of Fig. 15: true diameter against
   * the predicted window width, frame by frame) */
  FILE *csv = NULL;
  const char *csv_dir = getenv ("CS_WINDOW_CSV");
  if (csv_dir) {
    char path[512];
    snprintf (path, sizeof path, "%s/window-%d-%d-%.2f-%d.csv", csv_dir, (int) kind,
        (int) form, camera_gain, (int) hide_shift);
    csv = fopen (path, "w");
    if (csv)
      fprintf (csv, "frame,true_cx,true_cy,true_diameter,pred_cx,pred_cy,pred_width,"
          "contained\n");
  }
  double cmd_x[CAM_LATENCY + 1] = { 0 }, cmd_y[CAM_LATENCY + 1] = { 0 };

  for (int k = 0; k < n; k++) {
    truth tr = project (kind, k, pan_x, pan_y);
    const bool in_frame = tr.cx > 0 && tr.cx < W && tr.cy > 0 && tr.cy < H;

    if (k >= WARMUP && in_frame && !win.fallback) {
      res.frames++;
      if (contains (win.rect, &tr))
        res.contained++;
      const double ex = tr.cx - win.cx, ey = tr.cy - win.cy;
      se_lms += ex * ex + ey * ey;
      if (have_prev) {
        const double cx = tr.cx - prev_det_x, cy = tr.cy - prev_det_y;
        se_const += cx * cx + cy * cy;
      }
      const double es = (win.sigma_x - 0.5 * tr.r) / (0.5 * tr.r);
      se_sig += es * es;
      area += (double) win.rect.width * win.rect.height / ((double) W * H);
      const double d = 2.0 * tr.r;
      if (csv)
        fprintf (csv, "%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%d\n", k, tr.cx, tr.cy, d,
            win.cx, win.cy, win.width, contains (win.rect, &tr));
      sw += win.width; sd += d; sww += win.width * win.width;
      sdd += d * d; swd += win.width * d;
      if (win.width < res.min_width) res.min_width = win.width;
      if (win.width > res.max_width) res.max_width = win.width;
    }

    cs_window_obs obs = { 0 };
    obs.lost = !in_frame;
    obs.cx = tr.cx + noise_px * rng_gauss ();
    obs.cy = tr.cy + noise_px * rng_gauss ();
    obs.sigma_x = 0.5 * tr.r * (1.0 + 0.03 * rng_gauss ());
    obs.sigma_y = 0.5 * tr.r * (1.0 + 0.03 * rng_gauss ());
    obs.radius = tr.r;
    /* delay line of commands: cmd[0] is this frame's, cmd[CAM_LATENCY] acts now */
    memmove (cmd_x + 1, cmd_x, sizeof (double) * CAM_LATENCY);
    memmove (cmd_y + 1, cmd_y, sizeof (double) * CAM_LATENCY);
    cmd_x[0] = camera_gain > 0 && in_frame ? camera_gain * (obs.cx - 0.5 * W) : 0.0;
    cmd_y[0] = camera_gain > 0 && in_frame ? camera_gain * (obs.cy - 0.5 * H) : 0.0;
    const double sx = cmd_x[CAM_LATENCY], sy = cmd_y[CAM_LATENCY];
    /* the view moves by +sx: the scene moves by −sx in the image (s = −x_co) */
    obs.shift_x = hide_shift ? 0.0 : -sx;
    obs.shift_y = hide_shift ? 0.0 : -sy;
    ck_assert_int_eq (cs_window_predictor_update (p, &obs, &win), CS_OK);
    pan_x += sx;
    pan_y += sy;
    prev_det_x = obs.cx;
    prev_det_y = obs.cy;
    have_prev = in_frame;
  }
  const int m = res.frames;
  ck_assert_int_gt (m, 0);
  res.rms_lms = sqrt (se_lms / m);
  res.rms_const = sqrt (se_const / m);
  res.rel_sigma_err = sqrt (se_sig / m);
  res.mean_area_frac = area / m;
  const double cov = swd / m - (sw / m) * (sd / m);
  const double var = (sww / m - (sw / m) * (sw / m)) * (sdd / m - (sd / m) * (sd / m));
  res.corr_size = var > 1e-9 ? cov / sqrt (var) : 0.0;   /* 0: the size did not vary */
  cs_window_predictor_destroy (p);
  if (csv)
    fclose (csv);
  return res;
}

static void
report (const char *name, const run_result *r)
{
  printf ("%-34s frames %4d contained %6.2f%%  rms lms %6.2f px  const %6.2f px  "
      "area %5.2f%%  corr %.4f  sigma err %5.1f%%  width %.0f..%.0f\n", name, r->frames,
      100.0 * r->contained / r->frames, r->rms_lms, r->rms_const,
      100.0 * r->mean_area_frac, r->corr_size, 100.0 * r->rel_sigma_err, r->min_width,
      r->max_width);
  fflush (stdout);
}

/* ---- tests ------------------------------------------------------------------------ */

START_TEST (test_pass_by_static_camera)
{
  run_result r = run (TRAJ_PASS_BY, 180, CS_WINDOW_FORM_INCREMENT, 0.5, 0.0, false, 1);
  report ("pass-by, static camera", &r);
  ck_assert_int_ge (r.frames, 150);
  ck_assert_msg (r.contained >= 0.99 * r.frames, "contained %d/%d", r.contained, r.frames);
  /* 8.3 px/frame of motion: constant position is off by ~8 px, the LMS by ~1 */
  ck_assert_msg (r.rms_lms < 0.4 * r.rms_const, "lms %.2f const %.2f", r.rms_lms,
      r.rms_const);
  ck_assert_double_lt (r.rms_lms, 2.5);
  /* a ~50 px ball in a 1920×1080 frame: the window is a small part of the frame */
  ck_assert_double_lt (r.mean_area_frac, 0.03);
}
END_TEST

START_TEST (test_pass_by_panning_camera)
{
  /* The camera follows (P gain 0.2 per frame, 2 frames late), the predictor knows the
   * shift (eq. 49) */
  run_result r = run (TRAJ_PASS_BY, 180, CS_WINDOW_FORM_INCREMENT, 0.5, 0.2, false, 2);
  report ("pass-by, panning camera", &r);
  ck_assert_msg (r.contained >= 0.99 * r.frames, "contained %d/%d", r.contained, r.frames);
  /* the servo itself cancels most image motion once it follows, so the image-constant
   * baseline is strong here; the predictor still wins (the transients, the bob) */
  ck_assert_msg (r.rms_lms < 0.8 * r.rms_const, "lms %.2f const %.2f", r.rms_lms,
      r.rms_const);
  /* Without x_co the same predictor does worse: the camera motion is what eq. 49's
   * input difference removes */
  run_result blind = run (TRAJ_PASS_BY, 180, CS_WINDOW_FORM_INCREMENT, 0.5, 0.2, true, 2);
  report ("pass-by, panning, shift hidden", &blind);
  ck_assert_msg (r.rms_lms < 0.7 * blind.rms_lms, "with shift %.2f without %.2f",
      r.rms_lms, blind.rms_lms);
}
END_TEST

START_TEST (test_weave_and_forms)
{
  run_result inc = run (TRAJ_WEAVE, 300, CS_WINDOW_FORM_INCREMENT, 0.5, 0.0, false, 3);
  report ("weave, increment form", &inc);
  ck_assert_msg (inc.contained >= 0.99 * inc.frames, "contained %d/%d", inc.contained,
      inc.frames);
  ck_assert_msg (inc.rms_lms < 0.5 * inc.rms_const, "lms %.2f const %.2f", inc.rms_lms,
      inc.rms_const);

  /* The paper's literal raw-position regressor: the common mode dominates and it
   * learns the motion slowly (see window.h); it must still beat nothing worse than the
   * constant-position predictor, and the centred form must beat it. */
  run_result abs = run (TRAJ_WEAVE, 300, CS_WINDOW_FORM_ABSOLUTE, 0.5, 0.0, false, 3);
  report ("weave, absolute form (paper)", &abs);
  ck_assert_double_lt (abs.rms_lms, 1.2 * abs.rms_const);
  ck_assert_double_lt (inc.rms_lms, abs.rms_lms);
}
END_TEST

START_TEST (test_approach_recede_size)
{
  /* Fig. 15: the window grows as the target comes closer and shrinks as it leaves */
  run_result r = run (TRAJ_APPROACH_RECEDE, 360, CS_WINDOW_FORM_INCREMENT, 0.5, 0.0,
      false, 4);
  report ("approach/recede", &r);
  ck_assert_msg (r.contained >= 0.99 * r.frames, "contained %d/%d", r.contained, r.frames);
  ck_assert_double_gt (r.corr_size, 0.98);
  ck_assert_double_lt (r.rel_sigma_err, 0.06);
  /* true diameter goes 25 px → 133 px: the window spans a similar ratio */
  ck_assert_double_gt (r.max_width / r.min_width, 3.0);
  ck_assert_double_lt (r.rms_lms, r.rms_const);

  run_result cam = run (TRAJ_APPROACH_RECEDE, 360, CS_WINDOW_FORM_INCREMENT, 0.5, 0.2,
      false, 5);
  report ("approach/recede, panning camera", &cam);
  ck_assert_msg (cam.contained >= 0.99 * cam.frames, "contained %d/%d", cam.contained,
      cam.frames);
  ck_assert_double_gt (cam.corr_size, 0.98);
}
END_TEST

START_TEST (test_size_equation)
{
  /* A stationary target: σ̂ → σ and the window is C·σ + 2ε (+ 2k·e_rms, here ~0) */
  cs_window_config cfg;
  cs_window_config_default (&cfg, 640, 480);
  cfg.c1 = 5.0;
  cfg.c2 = 7.0;
  cfg.epsilon = 4.0;
  cfg.error_margin = 0.0;
  cfg.min_width = cfg.min_height = 1;
  cs_window_predictor *p;
  ck_assert_int_eq (cs_window_predictor_create (&cfg, &p), CS_OK);
  cs_window w;
  cs_window_obs o = { .cx = 300.5, .cy = 200.5, .sigma_x = 10.0, .sigma_y = 6.0 };
  for (int k = 0; k < 20; k++)
    ck_assert_int_eq (cs_window_predictor_update (p, &o, &w), CS_OK);
  ck_assert (!w.fallback);
  ck_assert_double_eq_tol (w.width, 5.0 * 10.0 + 8.0, 1e-6);   /* eq. 46 with σ */
  ck_assert_double_eq_tol (w.height, 7.0 * 6.0 + 8.0, 1e-6);   /* eq. 47 with σ */
  ck_assert_double_eq_tol (w.cx, 300.5, 1e-9);
  ck_assert_int_eq (w.rect.x, 271);                           /* floor (300.5 − 29) */
  ck_assert_int_eq (w.rect.x + w.rect.width, 330);            /* ceil (300.5 + 29) */

  /* σ not given: radius/2 is used */
  cs_window_predictor_reset (p);
  cs_window_obs o2 = { .cx = 100, .cy = 100, .radius = 20.0 };
  for (int k = 0; k < 5; k++)
    ck_assert_int_eq (cs_window_predictor_update (p, &o2, &w), CS_OK);
  ck_assert_double_eq_tol (w.width, 5.0 * 10.0 + 8.0, 1e-6);

  /* clamps: min and max size, clipping at the border */
  cfg.min_width = 100;
  cfg.max_height = 20;
  cfg.min_height = 10;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &cfg), CS_OK);
  cs_window_predictor_current (p, &w);
  ck_assert_double_eq_tol (w.width, 100.0, 1e-9);
  ck_assert_double_eq_tol (w.height, 20.0, 1e-9);
  cs_window_obs edge = { .cx = 2.0, .cy = 479.0, .sigma_x = 10, .sigma_y = 10 };
  for (int k = 0; k < 3; k++)
    ck_assert_int_eq (cs_window_predictor_update (p, &edge, &w), CS_OK);
  ck_assert_int_eq (w.rect.x, 0);
  ck_assert_int_le (w.rect.y + w.rect.height, 480);
  ck_assert_int_gt (w.rect.width, 0);
  ck_assert_int_lt (w.rect.width, 100);
  cs_window_predictor_destroy (p);
}
END_TEST

START_TEST (test_loss_widening_and_fallback)
{
  cs_window_config cfg;
  cs_window_config_default (&cfg, W, H);
  cfg.lost_frames = 4;
  cfg.widen = 1.5;
  cs_window_predictor *p;
  ck_assert_int_eq (cs_window_predictor_create (&cfg, &p), CS_OK);
  cs_window w;
  cs_window_predictor_current (p, &w);
  ck_assert (w.fallback);                      /* nothing seen yet: full frame */
  ck_assert_int_eq (w.rect.width, W);
  ck_assert_int_eq (w.rect.height, H);

  /* track a target moving 5 px/frame */
  for (int k = 0; k < 30; k++) {
    cs_window_obs o = { .cx = 600 + 5.0 * k, .cy = 500, .sigma_x = 8, .sigma_y = 8 };
    ck_assert_int_eq (cs_window_predictor_update (p, &o, &w), CS_OK);
  }
  ck_assert (!w.fallback);
  const double w0 = w.width, h0 = w.height, cx0 = w.cx;
  ck_assert_double_eq_tol (cx0, 600 + 5.0 * 30, 0.5);   /* learned the velocity */

  cs_window_obs lost = { .lost = true, .shift_x = 10.0 };
  for (int n = 1; n <= 4; n++) {
    ck_assert_int_eq (cs_window_predictor_update (p, &lost, &w), CS_OK);
    ck_assert_msg (!w.fallback, "fell back after %d lost frames", n);
    ck_assert_int_eq (w.lost_count, n);
    ck_assert_double_eq_tol (w.width, w0 * pow (1.5, n), 1e-6);
    ck_assert_double_eq_tol (w.height, h0 * pow (1.5, n), 1e-6);
    ck_assert_double_eq_tol (w.cx, cx0 + 10.0 * n, 1e-9);  /* moves with the scene */
  }
  ck_assert_int_eq (cs_window_predictor_update (p, &lost, &w), CS_OK);
  ck_assert (w.fallback);                      /* the 5th lost frame: full frame */
  ck_assert_int_eq (w.rect.x, 0);
  ck_assert_int_eq (w.rect.width, W);
  ck_assert_int_eq (w.rect.height, H);
  ck_assert_int_eq (cs_window_predictor_update (p, &lost, &w), CS_OK);
  ck_assert (w.fallback);

  /* reacquisition: small window again, at the new detection */
  cs_window_obs o = { .cx = 300, .cy = 200, .sigma_x = 8, .sigma_y = 8 };
  ck_assert_int_eq (cs_window_predictor_update (p, &o, &w), CS_OK);
  ck_assert (!w.fallback);
  ck_assert_int_eq (w.lost_count, 0);
  ck_assert_double_eq_tol (w.cx, 300.0, 1e-9);  /* no stale velocity across the gap */
  ck_assert_double_lt (w.width, w0 + 1.0);

  /* lost_frames = 0: the first lost frame falls back */
  cfg.lost_frames = 0;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &cfg), CS_OK);
  ck_assert_int_eq (cs_window_predictor_update (p, &lost, &w), CS_OK);
  ck_assert (w.fallback);

  /* widening saturates at the frame size rather than overflowing */
  cfg.lost_frames = 1000;
  cfg.widen = 3.0;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &cfg), CS_OK);
  ck_assert_int_eq (cs_window_predictor_update (p, &o, &w), CS_OK);
  for (int n = 0; n < 800; n++)
    ck_assert_int_eq (cs_window_predictor_update (p, &lost, &w), CS_OK);
  ck_assert (!w.fallback);
  ck_assert_double_le (w.width, W);
  ck_assert_int_le (w.rect.width, W);
  ck_assert_int_gt (w.rect.width, 0);
  cs_window_predictor_destroy (p);
}
END_TEST

START_TEST (test_bad_config)
{
  cs_window_config good, c;
  cs_window_predictor *p = (cs_window_predictor *) 0x1;
  cs_window_config_default (&good, 640, 480);
  ck_assert_int_eq (cs_window_config_validate (&good), CS_OK);
  ck_assert_int_eq (cs_window_predictor_create (NULL, &p), CS_ERR_ARG);
  ck_assert_ptr_null (p);
  ck_assert_int_eq (cs_window_predictor_create (&good, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_window_config_validate (NULL), CS_ERR_ARG);

#define BAD(stmt) do { c = good; stmt; p = (cs_window_predictor *) 0x1; \
    ck_assert_int_eq (cs_window_config_validate (&c), CS_ERR_ARG); \
    ck_assert_int_eq (cs_window_predictor_create (&c, &p), CS_ERR_ARG); \
    ck_assert_ptr_null (p); } while (0)
  BAD (c.frame_width = 0);
  BAD (c.frame_height = -3);
  BAD (c.order = 0);
  BAD (c.order = CS_WINDOW_MAX_ORDER + 1);
  BAD (c.mu = 0.0);
  BAD (c.mu = 2.0);
  BAD (c.mu = NAN);
  BAD (c.delta = 0.0);
  BAD (c.delta_size = -1.0);
  BAD (c.delta = NAN);
  BAD (c.form = (cs_window_form) 7);
  BAD (c.c1 = 0.0);
  BAD (c.c2 = -1.0);
  BAD (c.c1 = INFINITY);
  BAD (c.epsilon = -0.1);
  BAD (c.epsilon = NAN);
  BAD (c.error_margin = -1.0);
  BAD (c.min_width = 0);
  BAD (c.min_height = -1);
  BAD (c.max_width = -1);
  BAD (c.max_width = 10);          /* < min_width 32 */
  BAD (c.max_height = 31);
  BAD (c.lost_frames = -1);
  BAD (c.widen = 0.99);
  BAD (c.widen = NAN);
#undef BAD

  /* bad observations: CS_ERR_ARG and the state is unchanged */
  ck_assert_int_eq (cs_window_predictor_create (&good, &p), CS_OK);
  cs_window before, after;
  cs_window_obs o = { .cx = 100, .cy = 100, .sigma_x = 5, .sigma_y = 5 };
  ck_assert_int_eq (cs_window_predictor_update (p, &o, &before), CS_OK);
  ck_assert_int_eq (cs_window_predictor_update (NULL, &o, NULL), CS_ERR_ARG);
  ck_assert_int_eq (cs_window_predictor_update (p, NULL, NULL), CS_ERR_ARG);
  cs_window_obs bad[] = {
    { .cx = NAN, .cy = 1, .sigma_x = 1, .sigma_y = 1 },
    { .cx = 1, .cy = INFINITY, .sigma_x = 1, .sigma_y = 1 },
    { .cx = 1, .cy = 1, .sigma_x = -1, .sigma_y = 1 },
    { .cx = 1, .cy = 1, .sigma_x = 1, .sigma_y = 1, .radius = -2 },
    { .cx = 1, .cy = 1, .sigma_x = 1, .sigma_y = 1, .shift_x = NAN },
    { .lost = true, .shift_y = INFINITY },
    { .cx = 1e300, .cy = 1, .sigma_x = 1, .sigma_y = 1 },
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_int_eq (cs_window_predictor_update (p, &bad[i], &after), CS_ERR_ARG);
    cs_window_predictor_current (p, &after);
    ck_assert_mem_eq (&before, &after, sizeof before);
  }
  /* set_config with a bad cfg keeps the old one */
  c = good;
  c.widen = 0.5;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &c), CS_ERR_ARG);
  ck_assert_int_eq (cs_window_predictor_set_config (NULL, &good), CS_ERR_ARG);
  cs_window_predictor_get_config (p, &c);
  ck_assert_double_eq (c.widen, good.widen);
  double wts[CS_WINDOW_MAX_ORDER];
  ck_assert_int_eq (cs_window_predictor_weights (p, 4, wts), CS_ERR_ARG);
  ck_assert_int_eq (cs_window_predictor_weights (p, -1, wts), CS_ERR_ARG);
  ck_assert_int_eq (cs_window_predictor_weights (p, 0, NULL), CS_ERR_ARG);
  cs_window_predictor_destroy (p);
  cs_window_predictor_destroy (NULL);
}
END_TEST

START_TEST (test_live_reconfig_keeps_learning)
{
  cs_window_config cfg;
  cs_window_config_default (&cfg, W, H);
  cs_window_predictor *p;
  ck_assert_int_eq (cs_window_predictor_create (&cfg, &p), CS_OK);
  cs_window w;
  for (int k = 0; k < 40; k++) {
    cs_window_obs o = { .cx = 400 + 7.0 * k, .cy = 300 - 3.0 * k, .sigma_x = 8, .sigma_y = 8 };
    ck_assert_int_eq (cs_window_predictor_update (p, &o, &w), CS_OK);
  }
  double wa[CS_WINDOW_MAX_ORDER], wb[CS_WINDOW_MAX_ORDER];
  ck_assert_int_eq (cs_window_predictor_weights (p, 0, wa), CS_OK);
  /* constant velocity learned: Σw ≈ 1 on the increments */
  ck_assert_double_eq_tol (wa[0] + wa[1], 1.0, 0.02);

  /* a new step size keeps the weights and the window */
  cfg.mu = 0.2;
  cfg.epsilon = 20.0;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &cfg), CS_OK);
  ck_assert_int_eq (cs_window_predictor_weights (p, 0, wb), CS_OK);
  ck_assert_double_eq (wa[0], wb[0]);
  ck_assert_double_eq (wa[1], wb[1]);
  cs_window w2;
  cs_window_predictor_current (p, &w2);
  ck_assert (!w2.fallback);
  ck_assert_double_eq_tol (w2.width, w.width + 24.0, 1e-9);   /* 2Δε */

  /* a new order resets (full frame, zero weights) */
  cfg.order = 3;
  ck_assert_int_eq (cs_window_predictor_set_config (p, &cfg), CS_OK);
  cs_window_predictor_current (p, &w2);
  ck_assert (w2.fallback);
  ck_assert_int_eq (cs_window_predictor_weights (p, 0, wb), CS_OK);
  ck_assert_double_eq (wb[0] + wb[1] + wb[2], 0.0);
  cs_window_predictor_destroy (p);
}
END_TEST

static Suite *
window_suite (void)
{
  Suite *s = suite_create ("window");
  TCase *tc = tcase_create ("predictor");
  tcase_add_test (tc, test_pass_by_static_camera);
  tcase_add_test (tc, test_pass_by_panning_camera);
  tcase_add_test (tc, test_weave_and_forms);
  tcase_add_test (tc, test_approach_recede_size);
  tcase_add_test (tc, test_size_equation);
  tcase_add_test (tc, test_loss_widening_and_fallback);
  tcase_add_test (tc, test_bad_config);
  tcase_add_test (tc, test_live_reconfig_keeps_learning);
  suite_add_tcase (s, tc);
  return s;
}

int
main (void)
{
  SRunner *sr = srunner_create (window_suite ());
  srunner_run_all (sr, CK_NORMAL);
  const int failed = srunner_ntests_failed (sr);
  srunner_free (sr);
  return failed ? EXIT_FAILURE : EXIT_SUCCESS;
}
