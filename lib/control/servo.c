/* colorservo — two-phase per-axis servo; see colorservo/servo.h. */
#include "colorservo/servo.h"
#include "colorservo/kalman.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define GAIN_BINS 8              /* bins of |rate| over [0, max_rate] for the gain map */
#define GAIN_STEADY 0.1          /* s of steady commands before a gain sample */
#define GAIN_TOL 0.3             /* ... within this share of their mean */
#define GAIN_RATE 0.2            /* learning rate of a bin (steady samples) */
#define GAIN_PRIOR_SD 0.5        /* prior sd of a bin's gain about 1 (sparse samples) */
#define GAIN_PRIOR_LEN 1.5       /* bins: the prior's correlation length */
#define GAIN_POSE_SD 0.05        /* deg: a fresh pose's own error */
#define GAIN_TIME_SD 0.02        /* s: a fresh pose's timing error (reply jitter) */
#define GAIN_LAG 0.1             /* s: the head's lag assumed where the command varies */
#define GAIN_DRIFT_SD 0.01       /* a bin's drift per sample (a table that changes) */
#define P2_KI_PERIOD (1.0 / 30)  /* s: the frame period at which p2_ki is the gain */
#define P2_KI_EXP 0.75           /* the phase-2 integral gain ∝ T^P2_KI_EXP */
#define GAIN_LS_SPAN 0.25        /* s: fresh poses this far apart give a sparse sample
                                    instead (gain_update_ls) */

static double clampd (double v, double lo, double hi);

struct cs_servo_axis {
  cs_servo_config cfg;
  cs_ident *id;
  cs_kalman *obs;          /* plant observer, canonical 2-state (eq. 35–36) */
  cs_kalman *tgt;          /* target angle/rate, constant-velocity model */
  cs_pi pi;
  cs_servo_phase phase;
  long frames;             /* steps since reset */
  int lost;                /* consecutive lost frames */
  bool tgt_init;
  bool obs_valid;          /* the observer runs on a sane model */
  double setpoint;
  double u_prev;           /* applied u of the previous step, deg */
  double ufb_prev;         /* its feedback part (u − u_ff) */
  double K[2];
  cs_arx model;
  double anchor;           /* reference angle of the identification output */
  bool pose_measured;      /* pose_valid of the previous step */
  uint32_t lfsr;           /* probing sequence state */
  int prbs_hold;           /* frames the current probing level is held */
  double prbs;             /* current level, ±1 */
  double ex_mean;          /* running mean of the rate command, deg/s */
  double ex_frac;          /* running fraction of frames whose rate is min_excitation
                              or more off that mean */
  bool limited_prev;       /* the previous command was clamped */
  bool tgt_rebase;         /* the pose source changed: re-reference the target angle */
  int pose_run;            /* consecutive frames with a measured pose */
  double fresh_frac;       /* running share of frames with a fresh measured pose */
  double p2_int;           /* phase 2: ∫y dt since entry, deg·s */
  double gain[GAIN_BINS];  /* delivered / commanded rate per |rate| bin (speed table) */
  cs_kalman *gmap;         /* the map as a Gaussian estimate, for the sparse samples */
  double prev_pose;        /* the pose of the latest frame with a fresh measurement */
  double prev_moved;       /* deg/s, exponential mean (GAIN_STEADY) of the pose's rate
                              between fresh measurements */
  int since_fresh;         /* frames since then (0: none yet) */
  int diverge_run;         /* consecutive phase-2 frames judged as running away */
  long holdoff;            /* phase 1 frames to go before phase 2 may be entered again */
  int failed_entries;      /* phase-2 stints in a row that ended IMPLAUSIBLE or RUNAWAY */
  long p2_run;             /* frames of the current phase-2 stint */
  double y_prev;           /* y of the previous valid frame */
  bool y_prev_valid;
  int fallbacks;           /* phase 2 → 1 switches since reset (introspection) */
  cs_servo_fallback last_fallback;
  cs_delay *dly;           /* loop-delay estimator */
  double delay;            /* frames, in use */
  double pi_scale;
  double uh[CS_DELAY_MAX + 2];   /* uh[j] = u(k−1−j), the commands in flight */
  double ufbh[CS_DELAY_MAX + 2]; /* ufbh[j] = u_fb(k−1−j), their feedback parts */
  bool limh[CS_DELAY_MAX + 2];   /* limh[j]: u(k−1−j) was clamped */
  bool pi_ff;              /* the PI runs with the target-rate feed-forward */
  double w_ff;             /* its low-passed target rate, deg/s */
  int model_delay;         /* d_m ≥ 1: dead time of the identified model, frames */
  double xpred[2];         /* x̂(k + d_m − 1 | k): the state the command acts on */
  double rate_lp;          /* low-passed rate command (limit-cycle guard), deg/s */
  int swing_sign;          /* sign of the last large swing of rate − rate_lp */
  double cross_t[16];      /* times of its last sign changes, s (ring) */
  int n_cross, i_cross;
  double clock;            /* s since reset (Σ dt) */
  double quiet_since;      /* time of the latest guard event */
  int guard_level;         /* gains × 0.5^level, Smith compensation off when ≥ 1 */
  int guard_events;
};

#define EXCITATION_WINDOW 2.0    /* s (60 frames at 30 fps) */
#define EXCITATION_FRAC 0.25     /* of them off the mean by min_excitation or more */
#define RAMP_HORIZON 10          /* frames of the model's ramp gain (cs_arx_ramp_gain) */
#define FRESH_WINDOW 1.0         /* s, window of the fresh-pose share */
#define FRESH_HYSTERESIS 0.6     /* phase 2 falls back below this × phase2_min_fresh */
#define ABSORB_PERIOD (1.0 / 15.0)  /* s: the identified model's two poles absorb the
                                    share T/ABSORB_PERIOD of the loop delay (d_m) */
#define GUARD_FF_TAU 0.2         /* s, low-pass of the PI's target-rate feed-forward
                                    from guard level 1 (see "Limit-cycle guard") */
#define P2_TRUSTED 5.0           /* s in phase 2 without a fall-back that clear the
                                    failed-stint count (see "Switch and fall-back") */
#define P2_BACKOFF_MAX 4         /* the hold-off doubles at most this often (× 16) */
#define POSE_SETTLE 0.5          /* s of measured pose needed before phase 2 and the
                                    PI feed-forward (15 frames at 30 fps) */

/* a duration in seconds as whole frames of the nominal period, at least `min` */
static long
frames_for (const cs_servo_config *c, double seconds, long min)
{
  const long n = lround (seconds / c->period);
  return n > min ? n : min;
}

void
cs_servo_config_default (cs_servo_config *c)
{
  memset (c, 0, sizeof *c);
  c->period = 1.0 / 30.0;
  c->kp = 5.0;
  c->ki = 6.0;
  c->wn = 7.0;
  c->zeta = 0.9;
  c->use_s_poles = false;
  c->s_re[0] = c->s_re[1] = -6.0;
  c->s_im[0] = c->s_im[1] = 0.0;
  cs_ident_config_default (&c->ident);
  /* the identification output −(pose − anchor) has no disturbance: no bias tap; the
   * head integrates, so allow the estimate of that pole to stray a little past 1 */
  c->ident.bias = false;
  c->ident.pole_bound = 1.2;
  c->init_frames = 45;
  c->lost_frames = 15;
  c->coast_frames = 5;
  c->min_angle = -170.0;
  c->max_angle = 170.0;
  c->max_rate = 120.0;
  c->obs_q = 1e-2;
  c->obs_r = 1e-3;
  c->target_q = 200.0;
  c->target_r = 0.01;
  c->feedforward = true;
  c->excitation = 0.0;
  c->seed = 1;
  c->require_pose = true;
  c->min_excitation = 2.0;
  c->min_ramp_gain = 0.5;
  c->max_ramp_gain = 3.0;
  c->diverge_frames = 3;
  c->diverge_min = 1.0;
  cs_delay_config_default (&c->delay);
  c->delay_min_conf = 0.05;
  c->nominal_delay = 1.0;
  c->nominal_delay_time = 0.1;
  c->delay_comp = true;
  c->pi_phase_margin = 45.0;
  c->max_phase2_delay = 0.0;
  c->phase2_delay_time = 4.0 / 30.0;
  c->phase2_delay_model = true;
  c->pi_feedforward = true;
  c->pi_ff_tau = 0.0;
  c->cycle_guard = true;
  c->cycle_amp = 0.25;
  c->cycle_crossings = 5;
  c->cycle_window = 1.0;
  c->cycle_recover = 20.0;
  c->cycle_gain = 1.0;
  c->phase2_min_fresh = 0.67;
  c->p2_ki = 2.0;
  c->gain_learn = true;
  c->pose_rate_sigma = 3.0;
}

static bool
pos_fin (double v)
{
  return isfinite (v) && v > 0;
}

static cs_status
desired_poles (const cs_servo_config *c, double T, cs_zpoles *p)
{
  if (c->use_s_poles)
    return cs_zpoles_from_s (c->s_re, c->s_im, T, p);
  return cs_zpoles_from_wn_zeta (c->wn, c->zeta, T, p);
}

cs_status
cs_servo_config_validate (const cs_servo_config *c)
{
  if (!c)
    return CS_ERR_ARG;
  if (!pos_fin (c->period) || c->period > 1.0)
    return CS_ERR_ARG;
  if (!isfinite (c->kp) || c->kp < 0 || !isfinite (c->ki) || c->ki < 0)
    return CS_ERR_ARG;
  cs_zpoles p;
  if (desired_poles (c, c->period, &p) != CS_OK)
    return CS_ERR_ARG;
  if (cs_ident_config_validate (&c->ident) != CS_OK)
    return CS_ERR_ARG;
  if (c->init_frames < 1 || c->init_frames > 100000 || c->lost_frames < 1 ||
      c->coast_frames < 0)
    return CS_ERR_ARG;
  if (!isfinite (c->min_angle) || !isfinite (c->max_angle) || c->min_angle >= c->max_angle)
    return CS_ERR_ARG;
  if (!isfinite (c->excitation) || c->excitation < 0 || c->excitation > c->max_rate ||
      c->seed == 0)
    return CS_ERR_ARG;
  if (!isfinite (c->min_excitation) || c->min_excitation < 0)
    return CS_ERR_ARG;
  if (!isfinite (c->min_ramp_gain) || !isfinite (c->max_ramp_gain) ||
      c->min_ramp_gain <= 0 || c->max_ramp_gain <= c->min_ramp_gain)
    return CS_ERR_ARG;
  if (c->diverge_frames < 1 || c->diverge_frames > 1000 || !isfinite (c->diverge_min) ||
      c->diverge_min < 0)
    return CS_ERR_ARG;
  if (cs_delay_config_validate (&c->delay) != CS_OK || !isfinite (c->delay_min_conf) ||
      c->delay_min_conf < 0 || c->delay_min_conf > 1 || !isfinite (c->nominal_delay) ||
      c->nominal_delay < 0 || c->nominal_delay > c->delay.max_delay ||
      !isfinite (c->nominal_delay_time) || c->nominal_delay_time < 0 ||
      c->nominal_delay_time > 1 ||
      !isfinite (c->pi_phase_margin) || c->pi_phase_margin < 0 ||
      c->pi_phase_margin > 89 || !isfinite (c->max_phase2_delay) ||
      c->max_phase2_delay < 0 || c->max_phase2_delay > CS_SERVO_MAX_PHASE2_DELAY ||
      !isfinite (c->phase2_delay_time) || c->phase2_delay_time < 0 ||
      c->phase2_delay_time > 1 ||
      !isfinite (c->pi_ff_tau) || c->pi_ff_tau < 0 || c->pi_ff_tau > 10)
    return CS_ERR_ARG;
  if (!isfinite (c->cycle_amp) || c->cycle_amp <= 0 || c->cycle_amp > 1 ||
      c->cycle_crossings < 2 || c->cycle_crossings > 16 || !isfinite (c->cycle_window) ||
      c->cycle_window <= 0 || c->cycle_window > 10 || !isfinite (c->cycle_recover) ||
      c->cycle_recover < 0 || !isfinite (c->cycle_gain) || c->cycle_gain <= 0 ||
      c->cycle_gain > 1 || !isfinite (c->phase2_min_fresh) || c->phase2_min_fresh < 0 ||
      c->phase2_min_fresh > 1 || !isfinite (c->p2_ki) || c->p2_ki < 0 || c->p2_ki > 100 ||
      !isfinite (c->pose_rate_sigma) || c->pose_rate_sigma < 0 ||
      c->pose_rate_sigma > 1e4)
    return CS_ERR_ARG;
  if (!pos_fin (c->max_rate) || !pos_fin (c->obs_q) || !pos_fin (c->obs_r) ||
      !pos_fin (c->target_q) || !pos_fin (c->target_r))
    return CS_ERR_ARG;
  return CS_OK;
}

/* The delay assumed before a confident estimate, frames: nominal_delay, but no more
 * than nominal_delay_time in frames of the nominal period when that is set. */
static double
nominal_delay (const cs_servo_config *c)
{
  if (c->nominal_delay_time <= 0)
    return c->nominal_delay;
  const double d = c->nominal_delay_time / c->period;
  return d < c->nominal_delay ? d : c->nominal_delay;
}

static cs_status
make_filters (cs_servo_axis *ax)
{
  const cs_servo_config *c = &ax->cfg;
  cs_status st;
  cs_ident *id = NULL;
  cs_kalman *obs = NULL, *tgt = NULL, *gmap = NULL;
  cs_delay *dly = NULL;
  if ((st = cs_ident_create (&c->ident, &id)) != CS_OK)
    goto fail;
  if ((st = cs_delay_create (&c->delay, &dly)) != CS_OK)
    goto fail;
  const double Qo[4] = { c->obs_q, 0, 0, c->obs_q };
  const double P0[4] = { 10.0, 0, 0, 10.0 };
  cs_kalman_config kc = { .n = 2, .Q = Qo, .R = c->obs_r, .x0 = NULL, .P0 = P0 };
  if ((st = cs_kalman_create (&kc, &obs)) != CS_OK)
    goto fail;
  const double Qt[4] = { 1e-3, 0, 0, 1e-3 };
  const double Pt[4] = { 100.0, 0, 0, 1e4 };
  cs_kalman_config tc = { .n = 2, .Q = Qt, .R = c->target_r, .x0 = NULL, .P0 = Pt };
  if ((st = cs_kalman_create (&tc, &tgt)) != CS_OK)
    goto fail;
  /* the speed-table map (see gain_update_ls): prior mean 1, neighbouring bins
   * correlated; each sample drifts every bin by GAIN_DRIFT_SD */
  double Qg[GAIN_BINS * GAIN_BINS] = { 0 }, Pg[GAIN_BINS * GAIN_BINS], xg[GAIN_BINS];
  for (int i = 0; i < GAIN_BINS; i++) {
    xg[i] = 1.0;
    Qg[i * GAIN_BINS + i] = GAIN_DRIFT_SD * GAIN_DRIFT_SD;
    for (int j = 0; j < GAIN_BINS; j++)
      Pg[i * GAIN_BINS + j] = GAIN_PRIOR_SD * GAIN_PRIOR_SD *
          exp (-0.5 * (i - j) * (i - j) / (GAIN_PRIOR_LEN * GAIN_PRIOR_LEN));
  }
  cs_kalman_config gc = { .n = GAIN_BINS, .Q = Qg, .R = 1.0, .x0 = xg, .P0 = Pg };
  if ((st = cs_kalman_create (&gc, &gmap)) != CS_OK)
    goto fail;
  cs_ident_destroy (ax->id);
  cs_kalman_destroy (ax->obs);
  cs_kalman_destroy (ax->tgt);
  cs_kalman_destroy (ax->gmap);
  cs_delay_destroy (ax->dly);
  ax->id = id;
  ax->obs = obs;
  ax->tgt = tgt;
  ax->gmap = gmap;
  ax->dly = dly;
  return CS_OK;
fail:
  cs_delay_destroy (dly);
  cs_ident_destroy (id);
  cs_kalman_destroy (obs);
  cs_kalman_destroy (tgt);
  cs_kalman_destroy (gmap);
  return st;
}

static cs_status
init_pi (cs_servo_axis *ax)
{
  cs_pi_config pc = { .kp = ax->cfg.kp, .ki = ax->cfg.ki,
    .out_min = -ax->cfg.max_rate, .out_max = ax->cfg.max_rate };
  double integ = ax->pi.integ;
  cs_status st = cs_pi_init (&ax->pi, &pc);
  if (st == CS_OK && isfinite (integ))
    ax->pi.integ = fmax (-pc.out_max, fmin (pc.out_max, integ));
  return st;
}

cs_status
cs_servo_axis_create (const cs_servo_config *cfg, cs_servo_axis **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  if (cs_servo_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_servo_axis *ax = calloc (1, sizeof *ax);
  if (!ax)
    return CS_ERR_NOMEM;
  ax->cfg = *cfg;
  ax->cfg.ident.initial = NULL;    /* not kept: the pointer may not outlive cfg */
  cs_status st = make_filters (ax);
  if (st == CS_OK)
    st = init_pi (ax);
  if (st != CS_OK) {
    cs_servo_axis_destroy (ax);
    return st;
  }
  cs_servo_axis_reset (ax, 0.0);
  *out = ax;
  return CS_OK;
}

void
cs_servo_axis_destroy (cs_servo_axis *ax)
{
  if (!ax)
    return;
  cs_ident_destroy (ax->id);
  cs_kalman_destroy (ax->obs);
  cs_kalman_destroy (ax->tgt);
  cs_kalman_destroy (ax->gmap);
  cs_delay_destroy (ax->dly);
  free (ax);
}

void
cs_servo_axis_reset (cs_servo_axis *ax, double pose)
{
  if (!ax)
    return;
  cs_ident_reset (ax->id);
  cs_kalman_reset (ax->obs);
  cs_kalman_reset (ax->tgt);
  cs_pi_reset (&ax->pi);
  ax->phase = CS_SERVO_PHASE_PI;
  ax->frames = 0;
  ax->lost = 0;
  ax->tgt_init = false;
  ax->obs_valid = false;
  if (!isfinite (pose))
    pose = 0.0;
  ax->setpoint = fmax (ax->cfg.min_angle, fmin (ax->cfg.max_angle, pose));
  ax->u_prev = ax->ufb_prev = 0.0;
  ax->K[0] = ax->K[1] = 0.0;
  memset (&ax->model, 0, sizeof ax->model);
  ax->anchor = ax->setpoint;
  ax->lfsr = ax->cfg.seed;
  ax->prbs_hold = 0;
  ax->prbs = 1.0;
  ax->ex_mean = ax->ex_frac = 0.0;
  ax->limited_prev = false;
  ax->tgt_rebase = false;
  ax->pose_run = 0;
  ax->fresh_frac = 0.0;
  ax->diverge_run = 0;
  ax->holdoff = 0;
  ax->failed_entries = 0;
  ax->p2_run = 0;
  ax->y_prev = 0.0;
  ax->y_prev_valid = false;
  ax->fallbacks = 0;
  ax->last_fallback = CS_SERVO_FALLBACK_NONE;
  cs_delay_reset (ax->dly);
  ax->delay = nominal_delay (&ax->cfg);
  ax->pi_scale = 1.0;
  memset (ax->uh, 0, sizeof ax->uh);
  memset (ax->ufbh, 0, sizeof ax->ufbh);
  memset (ax->limh, 0, sizeof ax->limh);
  ax->model_delay = 1;
  ax->pi_ff = false;
  ax->w_ff = 0.0;
  ax->xpred[0] = ax->xpred[1] = 0.0;
  for (int i = 0; i < GAIN_BINS; i++)
    ax->gain[i] = 1.0;
  cs_kalman_reset (ax->gmap);
  ax->since_fresh = 0;
  ax->prev_pose = 0.0;
  ax->prev_moved = 0.0;
  ax->rate_lp = 0.0;
  ax->swing_sign = 0;
  ax->n_cross = ax->i_cross = 0;
  ax->clock = 0.0;
  ax->quiet_since = 0.0;
  ax->guard_level = 0;
  ax->guard_events = 0;
}

/* The gain map's interpolation at rate r (see "Speed-table gain" in servo.h): g(|r|) =
 * (1 − f)·gain[i0] + f·gain[i1], linear between bin centres, flat beyond the outer
 * ones. */
static void
gain_weights (const cs_servo_axis *ax, double r, int *i0, int *i1, double *f)
{
  const double x = fabs (r) / ax->cfg.max_rate * GAIN_BINS - 0.5;
  if (x <= 0 || x >= GAIN_BINS - 1) {
    *i0 = *i1 = x <= 0 ? 0 : GAIN_BINS - 1;
    *f = 0.0;
    return;
  }
  *i0 = (int) floor (x);
  *i1 = *i0 + 1;
  *f = x - *i0;
}

static double
gain_at (const cs_servo_axis *ax, double r)
{
  int i0, i1;
  double f;
  gain_weights (ax, r, &i0, &i1, &f);
  return (1 - f) * ax->gain[i0] + f * ax->gain[i1];
}

/* The command whose delivered rate is w: r·g(r) = w, two fixed-point steps from w
 * (identity while the map is flat at 1 or gain_learn is off). */
static double
ff_command (const cs_servo_axis *ax, double w)
{
  if (!ax->cfg.gain_learn || ax->cfg.position_commands)
    return w;
  double r = w;
  for (int i = 0; i < 3; i++)
    r = w / gain_at (ax, r);
  return clampd (r, -ax->cfg.max_rate, ax->cfg.max_rate);
}

/* One sparse gain sample (m·T ≥ GAIN_LS_SPAN: replies slower than frames, whose
 * commands are seldom steady that long; see "Speed-table gain" in servo.h): the pose
 * moved by Δ over m frames. With the delay in use D (frames, fractional) command
 * u(k−1−j) acts over [k−1−j+D, k−j+D), and its overlap o_j with [k−m, k] weighs it:
 * φ_b = Σ_j o_j·w_b(r_j)·r_j·T (w_b the weights of gain_at's interpolation, so that
 * g·φ is the motion the map predicts). The map is the state of a Kalman filter
 * (gmap, kalman.h; prior mean 1, sd GAIN_PRIOR_SD, neighbouring bins correlated
 * over GAIN_PRIOR_LEN bins: a smooth table): every bin drifts by GAIN_DRIFT_SD (a
 * table that changes), then Δ = g·φ + v corrects it, v's variance the two poses'
 * own error, their timing error at the mean rate r̄, and what a lagging head or a
 * delay off by a frame moves between the commands (the spread of the rates of the
 * interval and a frame either side, over GAIN_LAG + T); the gains are clamped to
 * [0.2, 2]. No sample when a command involved was clamped or |r̄| < 5 % of
 * max_rate. */
static void
gain_update_ls (cs_servo_axis *ax, double delta, int m, double T)
{
  const cs_servo_config *c = &ax->cfg;
  const double D = fmax (0.0, ax->delay);
  const int jmax = m + (int) ceil (D);
  if (jmax > CS_DELAY_MAX + 1)
    return;
  double phi[GAIN_BINS] = { 0 }, mean = 0.0;
  for (int j = 0; j <= jmax; j++) {
    const double o = fmin (0.0, D - j) - fmax (-(double) m, D - 1 - j);
    if (o <= 0)
      continue;
    if (ax->limh[j])
      return;
    const double r = ax->uh[j] / T;
    mean += o * r;
    int i0, i1;
    double f;
    gain_weights (ax, r, &i0, &i1, &f);
    phi[i0] += (1 - f) * o * r * T;
    phi[i1] += f * o * r * T;
  }
  mean /= m;
  if (!(fabs (mean) >= 0.05 * c->max_rate))
    return;
  double rmin = INFINITY, rmax = -INFINITY;
  for (int j = 0; j <= jmax + 1 && j <= CS_DELAY_MAX + 1; j++) {
    rmin = fmin (rmin, ax->uh[j] / T);
    rmax = fmax (rmax, ax->uh[j] / T);
  }
  /* the map as the filter's state (the steady rule moves it too), A = I, C = φ */
  static const double B0[GAIN_BINS] = { 0 };
  double A[GAIN_BINS * GAIN_BINS] = { 0 };
  for (int a = 0; a < GAIN_BINS; a++)
    A[a * GAIN_BINS + a] = 1.0;
  const double ts = GAIN_TIME_SD * mean, ls = (GAIN_LAG + T) * (rmax - rmin);
  const double R = 2.0 * GAIN_POSE_SD * GAIN_POSE_SD + 2.0 * ts * ts + ls * ls;
  double Qg[GAIN_BINS * GAIN_BINS] = { 0 };
  for (int a = 0; a < GAIN_BINS; a++)
    Qg[a * GAIN_BINS + a] = GAIN_DRIFT_SD * GAIN_DRIFT_SD;
  cs_kalman_set_state (ax->gmap, ax->gain);
  if (cs_kalman_set_model (ax->gmap, A, B0, phi) != CS_OK ||
      cs_kalman_set_noise (ax->gmap, Qg, R) != CS_OK ||
      cs_kalman_predict (ax->gmap, 0.0) != CS_OK ||
      cs_kalman_correct (ax->gmap, delta, NULL) != CS_OK)
    return;
  const double *g = cs_kalman_state (ax->gmap);
  for (int a = 0; a < GAIN_BINS; a++)
    ax->gain[a] = clampd (g[a], 0.2, 2.0);
}

/* One gain sample: the pose moved by Δ over the last m frames (between two fresh
 * measurements) while the commands that moved it (delay d frames back, over those m
 * frames and GAIN_STEADY s before) stayed within GAIN_TOL of their mean r, unclamped,
 * and the head's rate Δ/(m·T) within GAIN_TOL·|r| of its recent mean; the bin of r
 * moves towards Δ/(r·m·T). Intervals of GAIN_LS_SPAN or longer go to
 * gain_update_ls. */
static void
gain_update (cs_servo_axis *ax, double delta, int m, double T)
{
  const cs_servo_config *c = &ax->cfg;
  if (m * T >= GAIN_LS_SPAN) {
    gain_update_ls (ax, delta, m, T);
    return;
  }
  const int d = (int) lround (ax->delay);
  const int n = m + (int) frames_for (c, GAIN_STEADY, 1);
  const double moved = delta / (m * T), before = ax->prev_moved;
  ax->prev_moved += fmin (1.0, m * T / GAIN_STEADY) * (moved - ax->prev_moved);
  if (d + n > CS_DELAY_MAX + 1)
    return;
  double r = 0.0;
  for (int j = d; j < d + m; j++)
    r += ax->uh[j] / T;
  r /= m;
  if (fabs (r) < 0.05 * c->max_rate)
    return;
  for (int j = d; j < d + n; j++)
    if (ax->limh[j] || fabs (ax->uh[j] / T - r) > GAIN_TOL * fabs (r))
      return;
  /* the head in steady state too: its rate over these m frames within GAIN_TOL·|r| of
   * its mean rate over about GAIN_STEADY before (prev_moved, an exponential mean of
   * the pose's rates between fresh measurements: a lagging head still closing on r
   * reads as a low gain) */
  if (fabs (moved - before) > GAIN_TOL * fabs (r))
    return;
  const double g = delta / (r * m * T);
  if (!isfinite (g))
    return;
  int b = (int) (fabs (r) / c->max_rate * GAIN_BINS);
  if (b >= GAIN_BINS)
    b = GAIN_BINS - 1;
  ax->gain[b] += GAIN_RATE * (clampd (g, 0.2, 2.0) - ax->gain[b]);
}

/* Limit-cycle guard (see "Limit-cycle guard" in servo.h): counts the sign changes of
 * the swing rate − rate_lp larger than cycle_amp·max_rate; cycle_crossings of them
 * within cycle_window seconds is an event. Returns true on an event. */
static bool
cycle_check (cs_servo_axis *ax, double rate, double T)
{
  const cs_servo_config *c = &ax->cfg;
  ax->clock += T;
  ax->rate_lp += fmin (1.0, T / 0.5) * (rate - ax->rate_lp);
  if (!c->cycle_guard)
    return false;
  if (ax->guard_level > 0 && c->cycle_recover > 0 &&
      ax->clock - ax->quiet_since >= c->cycle_recover) {
    ax->guard_level--;               /* quiet for long: one step back up */
    ax->quiet_since = ax->clock;
  }
  const double sw = rate - ax->rate_lp;
  if (fabs (sw) < c->cycle_amp * c->max_rate)
    return false;
  const int sg = sw > 0 ? 1 : -1;
  if (sg == ax->swing_sign)
    return false;
  ax->swing_sign = sg;
  ax->cross_t[ax->i_cross] = ax->clock;
  ax->i_cross = (ax->i_cross + 1) % 16;
  if (ax->n_cross < 16)
    ax->n_cross++;
  int recent = 0;
  for (int i = 0; i < ax->n_cross; i++)
    if (ax->clock - ax->cross_t[i] <= c->cycle_window + 1e-9)
      recent++;
  if (recent < c->cycle_crossings)
    return false;
  ax->n_cross = 0;
  if (ax->guard_level < 3)
    ax->guard_level++;
  ax->guard_events++;
  ax->quiet_since = ax->clock;
  return true;
}

/* PI gain scale for loop delay d frames (see "Loop delay" in servo.h): the largest
 * s ≤ 1 with 90° − atan(ki/kp²) − s·kp·θ ≥ phase margin, θ = (d_u + 1)·T, d_u = the
 * delay the compensation leaves (d without it, ≤ 1 frame with it); at least 0.05. */
static double
pi_schedule (const cs_servo_config *c, double d, bool comp)
{
  if (c->pi_phase_margin <= 0 || c->kp <= 0)
    return 1.0;
  const double du = comp ? fmin (d, 1.0) : d;
  const double theta = (du + 0.5) * c->period;
  const double room = M_PI / 2 - atan (c->ki / (c->kp * c->kp)) -
      c->pi_phase_margin * M_PI / 180.0;
  if (room <= 0)
    return 0.05;
  return fmax (0.05, fmin (1.0, room / (c->kp * theta)));
}

/* Smith-predictor error (see "Loop delay"): the error expected when the command
 * given now takes effect, y + ω̂_t·d·T − Σ_{j=1}^{d} u(k−j) (motion still in flight;
 * uh[0] = u(k−1); the last term weighted by the fraction of d). */
static double
smith_error (const cs_servo_axis *ax, double y, double w_t, double T)
{
  const double d = ax->delay;
  const int n = (int) floor (d);
  double inflight = 0.0;
  for (int j = 0; j < n && j <= CS_DELAY_MAX; j++)
    inflight += ax->uh[j];
  if (n <= CS_DELAY_MAX)
    inflight += (d - n) * ax->uh[n];
  return y + w_t * d * T - inflight;
}

/* The phase-2 delay gate in frames of the nominal period (see "The gate" in
 * servo.h): phase2_delay_time in frames (the same dead time is twice the frames at
 * twice the frame rate), or max_phase2_delay when that is longer, at most
 * CS_SERVO_MAX_PHASE2_DELAY. */
static double
phase2_gate (const cs_servo_config *c)
{
  const double t = c->phase2_delay_time > 0 ? c->phase2_delay_time / c->period : 0.0;
  return fmin (CS_SERVO_MAX_PHASE2_DELAY, fmax (c->max_phase2_delay, t));
}

/* Dead time d_m of the identified model (see "Delay-aware phase 2" in servo.h):
 * the delay less one frame (the model's numerator spans it) less the share
 * T/ABSORB_PERIOD (at most all) of the delay that the model's two poles absorb —
 * half at 30 fps, d̂/2 − 1 (the rule measured on the pass-by), a quarter at 60 fps —
 * rounded, at least 1, at most what the gate admits (gate/2 − 1 rounded: 1 at the
 * default gate up to 30 fps, the paper's model; 3 at 60 fps). With hysteresis — d̂
 * jitters by ±0.5 frame under load and each change restarts the identification: d_m
 * moves only when the wanted value is more than 0.75 frame from it. */
static int
model_delay_for (const cs_servo_config *c, double delay, int cur)
{
  if (!c->phase2_delay_model)
    return 1;
  const double want = (1.0 - fmin (1.0, c->period / ABSORB_PERIOD)) * delay - 1.0;
  int d = cur;
  if (fabs (want - cur) > 0.75)
    d = (int) lround (want);
  const int hi = (int) lround (phase2_gate (c) / 2.0 - 1.0);
  if (d > hi)
    d = hi;
  if (d > CS_DELAY_MAX)
    d = CS_DELAY_MAX;
  if (d < 1)
    d = 1;
  return d;
}

/* The observer's state moved on over the d_m − 1 feedback commands still in flight:
 * x̂(k + d_m − 1 | k) = A^(d_m−1)·x̂(k) + Σ A^(d_m−2−i)·B·u_fb(k − d_m + 1 + i), the state
 * that the command given now acts on (for d_m = 1, x̂(k) itself). */
static void
predict_state (cs_servo_axis *ax)
{
  const double *x = cs_kalman_state (ax->obs);
  double p0 = x[0], p1 = x[1];
  for (int j = ax->model_delay - 2; j >= 0; j--) {
    const double n0 = p1;                                          /* A = [0 1; −a0 −a1] */
    const double n1 = -ax->model.a0 * p0 - ax->model.a1 * p1 + ax->ufbh[j];   /* B = [0; 1] */
    p0 = n0;
    p1 = n1;
  }
  ax->xpred[0] = p0;
  ax->xpred[1] = p1;
}

/* Pseudo-random binary level, each held for 1–4 frames (xorshift32). */
static double
probe (cs_servo_axis *ax)
{
  if (ax->prbs_hold <= 0) {
    uint32_t x = ax->lfsr;
    x ^= x << 13;
    x ^= x >> 17;
    x ^= x << 5;
    ax->lfsr = x;
    ax->prbs = (x & 1u) ? 1.0 : -1.0;
    ax->prbs_hold = 1 + (int) ((x >> 1) & 3u);
  }
  ax->prbs_hold--;
  return ax->prbs;
}

/* field by field: memcmp would also compare padding bytes */
static bool
ident_config_equal (const cs_ident_config *a, const cs_ident_config *b)
{
  return a->mu == b->mu && a->delta == b->delta && a->differenced == b->differenced &&
      a->bias == b->bias && a->window == b->window && a->hold == b->hold &&
      a->converge_npe == b->converge_npe && a->converge_drift == b->converge_drift &&
      a->diverge_npe == b->diverge_npe && a->noise_floor == b->noise_floor &&
      a->param_bound == b->param_bound && a->pole_bound == b->pole_bound &&
      a->min_gain == b->min_gain && a->input_scale == b->input_scale;
}

cs_status
cs_servo_axis_set_config (cs_servo_axis *ax, const cs_servo_config *cfg)
{
  if (!ax || cs_servo_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  cs_servo_config old = ax->cfg;
  cs_servo_config c = *cfg;
  c.ident.initial = NULL;
  const bool rebuild = !ident_config_equal (&old.ident, &c.ident) ||
      old.obs_q != c.obs_q || old.obs_r != c.obs_r || old.target_r != c.target_r ||
      old.delay.max_delay != c.delay.max_delay || old.delay.window != c.delay.window ||
      old.delay.min_motion != c.delay.min_motion;
  ax->cfg = c;
  if (rebuild) {
    cs_status st = make_filters (ax);
    if (st != CS_OK) {
      ax->cfg = old;
      return st;
    }
    ax->phase = CS_SERVO_PHASE_PI;
    ax->frames = 0;
    ax->tgt_init = false;
    ax->obs_valid = false;
    ax->delay = nominal_delay (&c);
  }
  if (init_pi (ax) != CS_OK) {
    ax->cfg = old;
    return CS_ERR_ARG;
  }
  ax->setpoint = fmax (c.min_angle, fmin (c.max_angle, ax->setpoint));
  return CS_OK;
}

void
cs_servo_axis_get_config (const cs_servo_axis *ax, cs_servo_config *cfg)
{
  *cfg = ax->cfg;
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

/* Target estimator: constant-velocity model over dt. */
static void
target_predict (cs_servo_axis *ax, double dt, double R)
{
  const double A[4] = { 1.0, dt, 0.0, 1.0 };
  const double B[2] = { 0.0, 0.0 };
  const double C[2] = { 1.0, 0.0 };
  const double q = ax->cfg.target_q;
  const double Q[4] = { q * dt * dt * dt / 3.0, q * dt * dt / 2.0,
    q * dt * dt / 2.0, q * dt };
  cs_kalman_set_model (ax->tgt, A, B, C);
  cs_kalman_set_noise (ax->tgt, Q, R);
  cs_kalman_predict (ax->tgt, 0.0);
}

/* The identified model in controllable canonical form (eq. 32–34). */
static void
observer_model (cs_servo_axis *ax, const cs_arx *m)
{
  const double A[4] = { 0.0, 1.0, -m->a0, -m->a1 };
  const double B[2] = { 0.0, 1.0 };
  const double C[2] = { m->c0, m->c1 };
  cs_kalman_set_model (ax->obs, A, B, C);
}

static void
fill_hold (cs_servo_axis *ax, double pose, cs_servo_output *out)
{
  memset (out, 0, sizeof *out);
  out->phase = ax->phase;
  out->u = 0.0;
  out->rate = 0.0;
  out->setpoint = ax->setpoint;
  out->pose = isfinite (pose) ? pose : ax->setpoint;
  const double *xt = cs_kalman_state (ax->tgt);
  out->target_angle = isfinite (xt[0]) ? xt[0] : out->pose;
  out->target_rate = isfinite (xt[1]) ? xt[1] : 0.0;
  out->held = true;
  out->lost_count = ax->lost;
}

cs_status
cs_servo_axis_step (cs_servo_axis *ax, const cs_servo_input *in, cs_servo_output *out)
{
  if (!ax || !in || !out)
    return CS_ERR_ARG;
  const cs_servo_config *c = &ax->cfg;
  const bool bad = (in->valid && !isfinite (in->y)) ||
      (in->pose_valid && !isfinite (in->pose)) || !isfinite (in->dt);
  if (bad) {
    /* refuse: hold, count as lost, keep every filter as it was */
    ax->lost++;
    cs_ident_gap (ax->id);
    cs_delay_gap (ax->dly);
    ax->u_prev = ax->ufb_prev = 0.0;
    memmove (ax->uh + 1, ax->uh, (CS_DELAY_MAX + 1) * sizeof ax->uh[0]);
    memmove (ax->ufbh + 1, ax->ufbh, (CS_DELAY_MAX + 1) * sizeof ax->ufbh[0]);
    memmove (ax->limh + 1, ax->limh, (CS_DELAY_MAX + 1) * sizeof ax->limh[0]);
    ax->uh[0] = ax->ufbh[0] = 0.0;
    ax->limh[0] = false;
    ax->y_prev_valid = false;
    fill_hold (ax, in->pose_valid ? in->pose : ax->setpoint, out);
    return CS_ERR_NUMERIC;
  }
  const double T = (in->dt > 0 && in->dt <= 1.0) ? in->dt : c->period;
  const double pose = in->pose_valid ? in->pose : ax->setpoint;
  ax->frames++;

  /* identification output: the camera's share of y, z = −(pose − anchor)
   * (y = θ_t − pose: same input→output dynamics, without the target's motion).
   * A change of pose source (measured ↔ integrated) is a gap, not a step. */
  if (in->pose_valid != ax->pose_measured) {
    cs_ident_gap (ax->id);
    ax->anchor = pose;
    ax->pose_measured = in->pose_valid;
    /* the two sources differ (the integrated command runs ahead of a lagging head):
     * θ_t = pose + y jumps by that much, which the target estimator would read as a
     * target rate (measured in the main job: ω̂_t spikes of −37…−50 deg/s, fed forward
     * as a kick on entering phase 2); re-reference it at the next valid frame */
    ax->tgt_rebase = true;
    ax->pose_run = 0;
  }
  ax->pose_run = in->pose_valid ? ax->pose_run + 1 : 0;
  {
    const bool fresh = in->pose_valid && !in->pose_stale;
    if (!in->pose_valid) {
      ax->since_fresh = 0;
    } else if (fresh) {
      if (c->gain_learn && !c->position_commands && ax->since_fresh > 0)
        gain_update (ax, pose - ax->prev_pose, ax->since_fresh, T);
      ax->prev_pose = pose;
      ax->since_fresh = 1;
    } else if (ax->since_fresh > 0) {
      ax->since_fresh++;
    }
  }
  ax->fresh_frac += (1.0 / (double) frames_for (c, FRESH_WINDOW, 5)) *
      ((in->pose_valid && !in->pose_stale ? 1.0 : 0.0) - ax->fresh_frac);
  if (fabs (pose - ax->anchor) > 10.0) {
    /* re-reference the identification output as a gap, not cs_ident_shift: shifting
     * the history leaves the equation unchanged only for an exactly integrating
     * estimate (1 + â1 + â0 = 0); the estimate is not (the head lags), so a 10° shift
     * put (1 + â1 + â0)·10° of error into one NLMS update, and right after the shift
     * the regressor is small, so that error moved the taps by tenths: measured in the
     * main job (seed 3, frame 263) the model's ramp gain fell from 1.1 to 0.4 in one
     * update and the state feedback ran away at the rate limit */
    cs_ident_gap (ax->id);
    ax->anchor = pose;
  }
  /* the sample pairs z(k) with u(k − d_m) (uh[d_m − 1]; d_m = 1: u(k−1), eq. 28) */
  const int dm = ax->model_delay;
  if (ax->limh[dm - 1])
    cs_ident_gap (ax->id);     /* the head did not follow u: not a sample of the plant */
  else
    cs_ident_update (ax->id, -(pose - ax->anchor), ax->uh[dm - 1], NULL);   /* eq. 28–31 */
  cs_ident_get (ax->id, &ax->model);
  /* loop delay (delay.h): from the commands and the measured pose only */
  if (!in->pose_valid)
    cs_delay_gap (ax->dly);
  else if (ax->limited_prev)
    cs_delay_push (ax->dly, ax->u_prev);   /* the head did not do what u says */
  else if (in->pose_stale)
    cs_delay_push (ax->dly, ax->u_prev);   /* no measurement of what u did */
  else
    cs_delay_update (ax->dly, ax->u_prev, pose);
  {
    double conf;
    const double est = cs_delay_estimate (ax->dly, &conf);
    if (conf >= c->delay_min_conf && conf > 0)
      ax->delay = est;
  }
  {
    /* a new dead time is another model: identify it afresh (and leave phase 2 by the
     * MODEL rule, the identification being LEARNING again) */
    const int nd = model_delay_for (c, ax->delay, ax->model_delay);
    if (nd != ax->model_delay) {
      ax->model_delay = nd;
      cs_ident_reset (ax->id);
      cs_ident_get (ax->id, &ax->model);
      ax->obs_valid = false;
    }
  }
  /* the limit-cycle guard: no Smith compensation from level 1, and from level 2 on
   * cycle_gain per level (see "Limit-cycle guard") */
  ax->pi_scale = pi_schedule (c, ax->delay, c->delay_comp && ax->guard_level == 0) *
      (ax->guard_level > 1 ? pow (c->cycle_gain, ax->guard_level - 1) : 1.0);
  ax->pi.cfg.kp = ax->pi_scale * c->kp;
  ax->pi.cfg.ki = ax->pi_scale * ax->pi_scale * c->ki;

  /* 1. estimators */
  if (in->valid) {
    ax->lost = 0;
    const double theta = pose + in->y;
    if (!ax->tgt_init) {
      const double x0[2] = { theta, 0.0 };
      cs_kalman_reset (ax->tgt);
      cs_kalman_set_state (ax->tgt, x0);
      ax->tgt_init = true;
      ax->tgt_rebase = false;
    } else if (ax->tgt_rebase) {
      /* new pose source: keep the rate, take the angle as measured now */
      target_predict (ax, T, c->target_r);
      const double x1[2] = { theta, cs_kalman_state (ax->tgt)[1] };
      cs_kalman_set_state (ax->tgt, x1);
      ax->tgt_rebase = false;
    } else {
      /* a stale pose only with its age (see "Target estimator and pose age") */
      const double age = in->pose_valid && in->pose_stale && isfinite (in->pose_age) ?
          fmax (in->pose_age, 0.0) : 0.0, sp = c->pose_rate_sigma * age;
      target_predict (ax, T, c->target_r + sp * sp);
      if (!(in->pose_valid && in->pose_stale) || sp > 0)
        cs_kalman_correct (ax->tgt, theta, NULL);
    }
    const cs_ident_config *ic = &c->ident;
    if (cs_arx_sane (&ax->model, ic->param_bound, ic->pole_bound, ic->min_gain)) {
      observer_model (ax, &ax->model);
      if (!ax->obs_valid)
        cs_kalman_reset (ax->obs);
      /* input u_fb(k − d_m): the model's dead time beyond one frame (ufbh[0] = u_fb(k−1)) */
      if (cs_kalman_step (ax->obs, ax->ufbh[ax->model_delay - 1], in->y, NULL) == CS_OK)
        ax->obs_valid = true;
      else
        ax->obs_valid = false;
    } else {
      ax->obs_valid = false;
    }
  } else {
    ax->lost++;
    if (ax->tgt_init)
      target_predict (ax, T, c->target_r);
    if (ax->obs_valid)
      cs_kalman_predict (ax->obs, ax->ufbh[ax->model_delay - 1]);
    if (ax->lost > c->lost_frames) {
      /* a loss this long starts the loop over from rest: the target filter, and the
       * PI's integrator, which holds the target rate of before the loss (a stale
       * rate, wound up against the limits, would drive the head away from a target
       * found again on the other side: elements/stress caught it) */
      ax->tgt_init = false;
      cs_pi_reset (&ax->pi);
    }
  }

  /* 2. gain for the current model and period (eq. 39–45) */
  cs_zpoles zp;
  if (ax->obs_valid && desired_poles (c, T, &zp) == CS_OK)
    cs_place_gain (&ax->model, &zp, ax->K);
  else
    ax->K[0] = ax->K[1] = 0.0;

  /* 3. phase logic (see "Switch and fall-back" in servo.h) */
  const cs_ident_state ist = cs_ident_get_state (ax->id);
  const long settle = frames_for (c, POSE_SETTLE, 3);
  const bool excited = ax->frames >= frames_for (c, EXCITATION_WINDOW, 10) &&
      ax->ex_frac >= EXCITATION_FRAC;
  const double *xt0 = cs_kalman_state (ax->tgt);
  /* the model must move the head as the actuator does: u degrees commanded move the
   * axis by about u degrees, so z = −pose by −u (ramp gain −1, less the lag) */
  const double ramp = -cs_arx_ramp_gain (&ax->model, RAMP_HORIZON);
  const bool plausible = ax->obs_valid && isfinite (ramp) && ramp >= c->min_ramp_gain &&
      ramp <= c->max_ramp_gain;
  /* closed-loop divergence: the error grows while the command that produced it was
   * clamped or its feedback part pointed away from the target (u_fb·y < 0; +u turns
   * towards +y). The feedback part, not the whole command: the feed-forward may still
   * point the right way while the feedback holds the head back (main job, seed 5: y
   * sagged to −5.8° under a feedback of +3…+9 deg/s against a −7 deg/s target) */
  if (ax->phase == CS_SERVO_PHASE_FEEDBACK && in->valid && ax->y_prev_valid) {
    const bool growing = fabs (in->y) > fabs (ax->y_prev) && fabs (in->y) >= c->diverge_min;
    /* the command whose effect y shows now: d_m frames old (d_m = 1: the previous) */
    const int j = ax->model_delay - 1;
    const bool away = ax->limited_prev || ax->limh[j] || ax->ufbh[j] * in->y < 0.0;
    ax->diverge_run = growing && away ? ax->diverge_run + 1 : 0;
  } else if (ax->phase != CS_SERVO_PHASE_FEEDBACK) {
    ax->diverge_run = 0;
  }
  if (ax->phase == CS_SERVO_PHASE_FEEDBACK) {
    cs_servo_fallback why = CS_SERVO_FALLBACK_NONE;
    if (ax->lost > c->lost_frames)
      why = CS_SERVO_FALLBACK_LOST;
    else if (c->require_pose && (!in->pose_valid || ax->fresh_frac < c->phase2_min_fresh *
            FRESH_HYSTERESIS))
      why = CS_SERVO_FALLBACK_POSE;
    else if (ist != CS_IDENT_CONVERGED || !ax->obs_valid)
      why = CS_SERVO_FALLBACK_MODEL;
    else if (!plausible)
      why = CS_SERVO_FALLBACK_IMPLAUSIBLE;
    else if (ax->delay > phase2_gate (c) + 1.0)
      why = CS_SERVO_FALLBACK_DELAY;
    else if (ax->diverge_run >= c->diverge_frames)
      why = CS_SERVO_FALLBACK_RUNAWAY;
    if (why != CS_SERVO_FALLBACK_NONE) {
      ax->phase = CS_SERVO_PHASE_PI;
      ax->fallbacks++;
      ax->last_fallback = why;
      ax->diverge_run = 0;
      /* a model that failed in the loop is not trusted again at once: phase 2 only
       * after init_frames more frames of PI, doubled for each stint in a row that
       * failed so (see "Switch and fall-back"), and the entry checks again */
      if (why == CS_SERVO_FALLBACK_IMPLAUSIBLE || why == CS_SERVO_FALLBACK_RUNAWAY) {
        ax->holdoff = c->init_frames << (ax->failed_entries < P2_BACKOFF_MAX ?
            ax->failed_entries : P2_BACKOFF_MAX);
        ax->failed_entries++;
      }
      /* precondition the integrator on the target rate (the rate that keeps the
       * target centred), not on the last feedback command, which may be swinging */
      const double w0 = ax->tgt_init && isfinite (xt0[1]) ? xt0[1] : 0.0;
      if (in->valid)
        cs_pi_preload (&ax->pi, in->y, clampd ((ax->pi_ff ? 0.0 : w0) +
                ax->pi.cfg.kp * in->y, -c->max_rate, c->max_rate));
      else
        cs_pi_reset (&ax->pi);
    }
  } else if (ax->holdoff > 0) {
    ax->holdoff--;
  } else if (in->valid && ist == CS_IDENT_CONVERGED && ax->obs_valid && plausible &&
      ax->delay <= phase2_gate (c) &&
      (excited || c->min_excitation == 0) && ax->frames >= c->init_frames &&
      (!c->require_pose || (in->pose_valid && ax->pose_run >= settle &&
              ax->fresh_frac >= c->phase2_min_fresh))) {
    ax->phase = CS_SERVO_PHASE_FEEDBACK;
    ax->p2_int = 0.0;
    ax->diverge_run = 0;
    ax->p2_run = 0;
  }
  if (ax->phase == CS_SERVO_PHASE_FEEDBACK && ++ax->p2_run >= frames_for (c, P2_TRUSTED, 1))
    ax->failed_entries = 0;     /* a stint this long: phase 2 works on this head */

  /* 4. command, limited */
  /* rate window: the next angle pose + rate·T inside the limits, |rate| ≤ max_rate
   * (both bounds themselves within ±max_rate, so a pose already beyond a limit gives
   * the fastest allowed return) */
  const double lo = clampd ((c->min_angle - pose) / T, -c->max_rate, c->max_rate);
  const double hi = clampd ((c->max_angle - pose) / T, -c->max_rate, c->max_rate);
  const double *xt = cs_kalman_state (ax->tgt);
  const double w_t = ax->tgt_init && isfinite (xt[1]) ? xt[1] : 0.0;
  double u_ff = 0.0, rate = 0.0;
  /* phase 1 feed-forward only on a settled measured pose: from the integrated
   * command, θ̂_t = pose + y feeds the command back into ω̂_t (as require_pose) */
  const bool ff_ok = c->pi_feedforward && in->pose_valid && ax->pose_run >= settle;
  /* its target rate, low-passed (pi_ff_tau; in both phases, so it is current on a
   * fall-back): ω̂_t is noisy under load (a stale pose moved on by its rate); unity DC
   * gain, so its lag behind a ramp in ω_t is constant too */
  if (!ff_ok)
    ax->w_ff = w_t;
  else if (in->valid) {
    /* from guard level 1 on, at least GUARD_FF_TAU (see "Limit-cycle guard") */
    const double tau = ax->guard_level >= 1 ? fmax (c->pi_ff_tau, GUARD_FF_TAU) :
        c->pi_ff_tau;
    ax->w_ff += (tau > 0 ? fmin (1.0, T / tau) : 1.0) * (w_t - ax->w_ff);
  }
  if (ax->phase == CS_SERVO_PHASE_PI) {
    if (ff_ok != ax->pi_ff) {
      /* bumpless: the integrator takes over (or hands back) the feed-forward */
      ax->pi.integ += ax->pi_ff ? ax->w_ff : -ax->w_ff;
      ax->pi.integ = clampd (ax->pi.integ, -c->max_rate, c->max_rate);
      ax->pi_ff = ff_ok;
    }
    if (in->valid) {
      double e = in->y;
      if (c->delay_comp && ax->guard_level == 0)
        e = smith_error (ax, in->y, w_t, T);
      /* target-rate feed-forward (pi_feedforward): the PI then carries only the
       * mismatch; without it the integrator holds the target rate and a target that
       * accelerates at θ̈ leaves the type-2 loop a steady error θ̈/ki (see servo.h) */
      /* in delivered rates (see "Speed-table gain"): v = ω̂_t + PI(e) is the rate the
       * head is to move at, the command the one the learned table maps onto v, so
       * the PI's loop gain is the same at any speed */
      const double lo_d = lo * gain_at (ax, lo), hi_d = hi * gain_at (ax, hi);
      const double ff = ff_ok ? clampd (ax->w_ff, lo_d, hi_d) : 0.0;
      rate = ff_command (ax, ff + cs_pi_step (&ax->pi, e, T, lo_d - ff, hi_d - ff));
      if (c->excitation > 0)
        rate += c->excitation * probe (ax);
    } else {
      rate = 0.0;
    }
  } else {
    u_ff = c->feedforward ? ff_command (ax, w_t) * T : 0.0;
    if (in->valid) {
      predict_state (ax);
      const double *x = ax->xpred;
      const double u_fb = -(ax->K[0] * x[0] + ax->K[1] * x[1]);   /* eq. 37, 41 */
      rate = (u_fb + u_ff) / T;
      if (c->p2_ki > 0) {
        /* integral action on y (see "Phase 2 integral" in servo.h), p2_ki at 30 fps
         * and ∝ T^0.75, its share of the rate at most half the rate limit */
        const double ki = c->p2_ki * pow (T / P2_KI_PERIOD, P2_KI_EXP);
        ax->p2_int += in->y * T;
        const double lim = 0.5 * c->max_rate / ki;
        ax->p2_int = clampd (ax->p2_int, -lim, lim);
        rate += ki * ax->p2_int;
      }
    } else if (ax->lost <= c->coast_frames) {
      rate = u_ff / T;
    } else {
      u_ff = 0.0;
      rate = 0.0;
    }
  }
  bool limited = false;
  if (!isfinite (rate))
    rate = 0.0, limited = true;
  double r2 = clampd (rate, lo < hi ? lo : hi, hi);
  if (r2 != rate)
    limited = true;
  rate = r2;
  if (cycle_check (ax, rate, T)) {
    /* a limit cycle: gentler gains from the next frame, the state feedback left, and
     * a hold-off before it may be entered again */
    if (ax->phase == CS_SERVO_PHASE_FEEDBACK) {
      ax->phase = CS_SERVO_PHASE_PI;
      ax->fallbacks++;
      ax->last_fallback = CS_SERVO_FALLBACK_CYCLE;
      const double w0 = ax->tgt_init && isfinite (xt[1]) ? xt[1] : 0.0;
      cs_pi_preload (&ax->pi, in->valid ? in->y : 0.0, ax->pi_ff ? 0.0 : w0);
    }
    ax->holdoff = c->init_frames;
  }
  const double u = rate * T;
  ax->setpoint = clampd (ax->setpoint + u, c->min_angle, c->max_angle);
  if (in->pose_valid) {
    /* with feedback, never let the setpoint run away from the head (stuck axis) */
    const double lead = c->max_rate * 0.5;
    ax->setpoint = clampd (ax->setpoint, pose - lead, pose + lead);
    ax->setpoint = clampd (ax->setpoint, c->min_angle, c->max_angle);
  }
  ax->u_prev = u;
  memmove (ax->uh + 1, ax->uh, (CS_DELAY_MAX + 1) * sizeof ax->uh[0]);
  memmove (ax->limh + 1, ax->limh, (CS_DELAY_MAX + 1) * sizeof ax->limh[0]);
  ax->uh[0] = u;
  ax->limh[0] = limited;
  ax->limited_prev = limited;
  if (in->valid) {
    ax->y_prev = in->y;
    ax->y_prev_valid = true;
  } else {
    ax->y_prev_valid = false;
  }
  /* persistent excitation: running variance of the rate command */
  {
    const double lam = 1.0 / (double) frames_for (c, EXCITATION_WINDOW, 10),
        d = rate - ax->ex_mean;
    ax->ex_frac += lam * ((fabs (d) >= c->min_excitation ? 1.0 : 0.0) - ax->ex_frac);
    ax->ex_mean += lam * d;
  }
  /* observer input: the share of u not spent following the target, in both phases
   * (so the observer is already consistent when phase 2 starts) */
  ax->ufb_prev = u - (c->feedforward && (in->valid || ax->lost <= c->coast_frames) ?
      ff_command (ax, w_t) * T : 0.0);
  memmove (ax->ufbh + 1, ax->ufbh, (CS_DELAY_MAX + 1) * sizeof ax->ufbh[0]);
  ax->ufbh[0] = ax->ufb_prev;

  memset (out, 0, sizeof *out);
  out->phase = ax->phase;
  out->u = u;
  out->rate = rate;
  out->delivered = rate * gain_at (ax, rate);
  out->setpoint = ax->setpoint;
  out->pose = pose;
  out->target_angle = ax->tgt_init ? xt[0] : pose;
  out->target_rate = w_t;
  out->u_ff = u_ff;
  out->held = false;
  out->limited = limited;
  out->lost_count = ax->lost;
  return CS_OK;
}

void
cs_servo_axis_get_model (const cs_servo_axis *ax, cs_arx *out)
{
  cs_ident_get (ax->id, out);
}

cs_ident_state
cs_servo_axis_get_ident_state (const cs_servo_axis *ax)
{
  return cs_ident_get_state (ax->id);
}

double
cs_servo_axis_get_npe (const cs_servo_axis *ax)
{
  return cs_ident_npe (ax->id);
}

void
cs_servo_axis_get_gain (const cs_servo_axis *ax, double K[2])
{
  K[0] = ax->K[0];
  K[1] = ax->K[1];
}

void
cs_servo_axis_get_state (const cs_servo_axis *ax, double x[2])
{
  const double *s = cs_kalman_state (ax->obs);
  x[0] = s[0];
  x[1] = s[1];
}

int
cs_servo_axis_get_fallbacks (const cs_servo_axis *ax, cs_servo_fallback *last)
{
  if (!ax) {
    if (last)
      *last = CS_SERVO_FALLBACK_NONE;
    return 0;
  }
  if (last)
    *last = ax->last_fallback;
  return ax->fallbacks;
}

void
cs_servo_axis_get_loop (const cs_servo_axis *ax, cs_servo_loop_info *out)
{
  if (!out)
    return;
  memset (out, 0, sizeof *out);
  if (!ax)
    return;
  out->delay = ax->delay;
  out->estimate = cs_delay_estimate (ax->dly, &out->confidence);
  out->pi_scale = ax->pi_scale;
  out->ramp_gain = -cs_arx_ramp_gain (&ax->model, RAMP_HORIZON);
  out->model_delay = ax->model_delay;
  out->guard_level = ax->guard_level;
  out->guard_events = ax->guard_events;
}

const char *
cs_servo_fallback_name (cs_servo_fallback f)
{
  switch (f) {
    case CS_SERVO_FALLBACK_NONE: return "none";
    case CS_SERVO_FALLBACK_LOST: return "lost";
    case CS_SERVO_FALLBACK_POSE: return "pose";
    case CS_SERVO_FALLBACK_MODEL: return "model";
    case CS_SERVO_FALLBACK_IMPLAUSIBLE: return "implausible";
    case CS_SERVO_FALLBACK_RUNAWAY: return "runaway";
    case CS_SERVO_FALLBACK_DELAY: return "delay";
    case CS_SERVO_FALLBACK_CYCLE: return "limit-cycle";
    default: return "invalid";
  }
}

const char *
cs_servo_phase_name (cs_servo_phase p)
{
  switch (p) {
    case CS_SERVO_PHASE_PI: return "pi";
    case CS_SERVO_PHASE_FEEDBACK: return "feedback";
    default: return "invalid";
  }
}
