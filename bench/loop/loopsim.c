/* bench/loop: closed-loop simulation; see loopsim.h and bench_loop.c. */
#include "loopsim.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colorservo/pose.h"
#include "colorservo/servo.h"

#define WIDTH 320.0
#define HEIGHT 240.0
#define HFOV 60.0
#define DEG (M_PI / 180.0)
#define LINK_DELAY 0.005      /* s, query → head and reply → client, each way */
#define CENTROID_NOISE 0.3    /* px */
#define SIM_DT 0.001

static const cs_loopsim_cell cells[] = {
  /* tuning set */
  { "sim-default", false, "", 30, 0, false },
  { "pelco-int", false, "dynamics=integrator,pan-rate=90,tilt-rate=60,accel=0,table=pelco,"
        "quantum=0.01,latency=0.03,jitter=0.02", 15, 90, false },
  { "lag80", false, "dynamics=first-order,tau=0.08,latency=0.02,quantum=0.05", 10, 0, false },
  { "so-z0.3", false, "wn=15,zeta=0.3,accel=off,latency=0", 30, 0, false },
  { "dead150", false, "dynamics=integrator,accel=300,latency=0.15,jitter=0.01", 20, 0, false },
  { "abs-lag", false, "dynamics=first-order,tau=0.08,position-only=1,latency=0.03", 10, 0,
        true },
  { "rate+50", false, "dynamics=integrator,rate=60,accel=0,latency=0.03", 15, 90, false },
  /* a velocity head emulated by 20 Hz setpoints on a head that jumps to each (what
   * pantiltsink's default update-rate makes of ipycam's digital PTZ); the ticks 10 ms
   * off the frames (at phase 0 they fall on them, which hides the ringing ipycam
   * shows) */
  { "steps20", false, "dynamics=integrator,rate=50,accel=0,latency=0.01,steps=20,"
        "steps-phase=0.2", 10, 0, false },
  /* the same as interop/onvif-ipycam-loop sets it up at 30 fps: polled at 30 Hz, the
   * servo told 120 deg/s (targetservo's default) of a 50 deg/s head */
  { "steps20-t120", false, "dynamics=integrator,rate=50,accel=0,latency=0.01,steps=20",
        30, 120, false },
  /* held out */
  { "so-z0.5-q0.1", true, "wn=10,zeta=0.5,latency=0.1,quantum=0.1,jitter=0.05", 5, 0,
        false },
  { "pelco-2hz", true, "dynamics=integrator,pan-rate=60,tilt-rate=40,accel=200,"
        "table=pelco,latency=0.05", 2, 60, false },
  { "rate-50", true, "dynamics=first-order,tau=0.05,rate=120,latency=0.06", 30, 60, false },
  { "abs-so-z1", true, "wn=8,zeta=1,position-only=1,latency=0.08,quantum=0.02,jitter=0.03",
        8, 0, true },
  /* held out blind (issue 13, second round): chosen before that round's tuning, from
   * dynamics none of the cells above has — ζ 0.6 with 120 ms dead time, an integrator
   * with a soft acceleration limit polled at 6 Hz, a 150 ms lag told 50 % too fast
   * with late jittered replies, a position-only integrator polled at 4 Hz, an
   * underdamped Pelco head told 40 % too slow — and only run at the end */
  { "b-so-z0.6", true, "wn=9,zeta=0.6,pan-rate=100,tilt-rate=70,latency=0.12,"
        "quantum=0.05,jitter=0.03", 12, 0, false, true },
  { "b-int-acc", true, "dynamics=integrator,pan-rate=80,tilt-rate=50,accel=150,"
        "latency=0.07,quantum=0.03", 6, 0, false, true },
  { "b-fo-told+50", true, "dynamics=first-order,tau=0.15,rate=90,latency=0.09,"
        "report-delay=0.02,jitter=0.04", 25, 135, false, true },
  { "b-abs-int", true, "dynamics=integrator,tau=0.03,position-only=1,pan-rate=70,"
        "tilt-rate=45,latency=0.05", 4, 0, true, true },
  { "b-so-pelco", true, "wn=20,zeta=0.4,accel=1000,table=pelco,latency=0.02", 30, 72,
        false, true },
  /* held out blind, third round (sparse replies; fixed before that round's first run
   * of a change on them): a Pelco integrator polled at 3 Hz, a lagging head 40 %
   * faster than told polled at 2.5 Hz, a damped Pelco head polled at 4 Hz with
   * jittered replies */
  { "c-pelco-3hz", true, "dynamics=integrator,pan-rate=80,tilt-rate=50,accel=300,"
        "table=pelco,latency=0.04,quantum=0.02", 3, 80, false, true },
  { "c-fo-2.5hz", true, "dynamics=first-order,tau=0.1,pan-rate=100,tilt-rate=70,"
        "latency=0.06,quantum=0.05", 2.5, 70, false, true },
  { "c-so-pelco-4hz", true, "wn=12,zeta=0.7,accel=400,table=pelco,latency=0.03,"
        "jitter=0.02", 4, 0, false, true },
};

/* Cells not yet at the goal: the RMS asserted, % of width (the figure measured, in
 * the comment, + about 0.25; the sparse-reply heads as of the Kalman gain map) */
static const struct {
  const char *name;
  int fps;
  double bound;
} short_of_goal[] = {
  { "pelco-int", 5, 3.4 },      /* 3.14 */
  { "so-z0.5-q0.1", 5, 2.7 },   /* 2.43 */
  { "pelco-2hz", 5, 2.95 },     /* 2.71 */
  { "pelco-2hz", 10, 2.3 },     /* 2.06 */
  { "abs-so-z1", 5, 3.1 },      /* 2.85 */
  /* blind heads (asserted by tests/control/loop.c without printing their figures) */
  { "b-so-z0.6", 5, 2.45 },     /* 2.17 */
  { "b-fo-told+50", 5, 2.9 },   /* 2.66 */
  { "b-abs-int", 5, 4.15 },     /* 3.88 */
  { "b-so-pelco", 5, 3.85 },    /* 3.59 */
  { "c-pelco-3hz", 5, 3.15 },   /* 2.92 */
  { "c-pelco-3hz", 10, 2.25 },  /* 2.00 */
  { "c-fo-2.5hz", 5, 2.5 },     /* 2.25 */
  { "c-so-pelco-4hz", 5, 4.55 },  /* 4.30 */
  { "c-so-pelco-4hz", 10, 3.1 },  /* 2.87 */
};

double
cs_loopsim_bound (const cs_loopsim_cell *cell, int fps)
{
  for (size_t i = 0; i < sizeof short_of_goal / sizeof short_of_goal[0]; i++)
    if (!strcmp (short_of_goal[i].name, cell->name) && short_of_goal[i].fps == fps)
      return short_of_goal[i].bound;
  return CS_LOOPSIM_GOAL;
}

int
cs_loopsim_n_cells (void)
{
  return (int) (sizeof cells / sizeof cells[0]);
}

const cs_loopsim_cell *
cs_loopsim_cell_get (int i)
{
  return i >= 0 && i < cs_loopsim_n_cells () ? &cells[i] : NULL;
}

const cs_loopsim_cell *
cs_loopsim_cell_find (const char *name)
{
  for (int i = 0; i < cs_loopsim_n_cells (); i++)
    if (!strcmp (cells[i].name, name))
      return &cells[i];
  return NULL;
}

void
cs_loopsim_options_default (cs_loopsim_options *o)
{
  memset (o, 0, sizeof *o);
  o->fps = 30;
  o->duration = 20.0;
  o->seed = 7;
  o->score_from = 2.0;
}

/* target direction at time t: azimuth, elevation, deg */
static void
target_at (double t, double *az, double *el)
{
  *az = atan2 (2.0 * sin (2 * M_PI * t / 10.0), 3.0) / DEG;
  *el = 4.0 * sin (2 * M_PI * t / 6.0);
}

static double
gauss (unsigned *s)
{
  double u1, u2;
  *s = *s * 1103515245u + 12345u;
  u1 = ((*s >> 8) + 1.0) / 16777217.0;
  *s = *s * 1103515245u + 12345u;
  u2 = ((*s >> 8) + 1.0) / 16777217.0;
  return sqrt (-2 * log (u1)) * cos (2 * M_PI * u2);
}

/* pending reply: arrives at `at` with the head's report */
typedef struct {
  double at, pan, tilt;
} reply;

/* targetservo's former pose policy: the last report moved on by the finite-difference
 * rate of the last two reports over its age (≤ 0.5 s); the servo takes it only while
 * ≥ 0.67 reports a frame arrive (off below 0.4) */
typedef struct {
  bool have;
  double t, pan, tilt, pr, tr;
  double per_frame;
  bool servo;
} old_pose;

int
cs_loopsim_run (const cs_loopsim_cell *cell, const cs_loopsim_options *o,
    cs_loopsim_result *r)
{
  memset (r, 0, sizeof *r);
  cs_head_config hc;
  cs_head_config_default (&hc);
  char err[256];
  if (cs_head_config_parse (&hc, cell->head, err, sizeof err) != CS_OK) {
    fprintf (stderr, "cell %s: %s\n", cell->name, err);
    return -1;
  }
  hc.seed = o->seed;
  cs_head *head = NULL;
  if (cs_head_create (&hc, &head) != CS_OK)
    return -1;
  const double T = 1.0 / o->fps;
  const double told = cell->told_rate > 0 ? cell->told_rate : hc.pan.max_rate;
  const double told_tilt = cell->told_rate > 0 ? cell->told_rate * hc.tilt.max_rate /
      hc.pan.max_rate : hc.tilt.max_rate;
  cs_servo_config sc;
  cs_servo_config_default (&sc);
  sc.period = T;
  sc.max_rate = told;
  if (o->pi_only)
    sc.init_frames = 100000;
  if (o->no_guard)
    sc.cycle_guard = false;
  if (o->no_gain)
    sc.gain_learn = false;
  sc.position_commands = cell->abs && !o->abs_gain;
  if (o->no_stale_target)
    sc.pose_rate_sigma = 0.0;
  cs_servo_config tc = sc;
  tc.min_angle = hc.tilt.min_angle;
  tc.max_angle = hc.tilt.max_angle;
  tc.max_rate = told_tilt;
  tc.seed = 2;
  cs_servo_axis *pan = NULL, *tilt = NULL;
  cs_servo_axis_create (&sc, &pan);
  cs_servo_axis_create (&tc, &tilt);
  cs_pose_config pcfg;
  cs_pose_config_default (&pcfg);
  pcfg.max_rate = told;
  if (o->plain_pose) {
    pcfg.rate_model = false;
    pcfg.position_lag = 0.0;
  }
  cs_pose *pp = NULL, *pt = NULL;
  cs_pose_create (&pcfg, &pp);
  pcfg.max_rate = told_tilt;
  cs_pose_create (&pcfg, &pt);
  FILE *tf = o->trace ? fopen (o->trace, "w") : NULL;
  if (tf)
    fprintf (tf, "t,az,el,pan,tilt,pose_pan,pose_tilt,y_pan,y_tilt,rate_pan,rate_tilt,"
        "phase_pan,phase_tilt,fresh,guard_pan,guard_tilt,target_rate_pan,delay_pan,"
        "pi_scale_pan\n");

  const double f = (WIDTH / 2) / tan (HFOV / 2 * DEG);
  const double vhalf = atan ((HEIGHT / 2) / f) / DEG, hhalf = HFOV / 2;
  unsigned rng = o->seed * 2654435761u + 1;
  reply q[64];
  int nq = 0;
  old_pose op = { 0 };
  op.servo = false;
  double next_query = 0.0;
  const double proc = fmin (0.015, 0.5 * T);
  const int frames = (int) lround (o->duration * o->fps);
  double sum2 = 0;
  int scored = 0;
  double t = 0.0;
  int reports_frame = 0;
  /* the command is given `proc` after the capture: keep it until then */
  bool cmd_pending = false;
  double cmd_at = 0, cmd_pan = 0, cmd_tilt = 0, sp_pan = 0, sp_tilt = 0;

  for (int k = 0; k < frames; k++) {
    const double tk = k * T;
    /* advance the world to tk: queries, replies, the pending command */
    while (t < tk - 1e-9) {
      double next = fmin (tk, t + SIM_DT);
      if (cmd_pending && cmd_at <= next) {
        if (cmd_at > t)
          cs_head_step (head, cmd_at - t), t = cmd_at;
        if (cell->abs)
          cs_head_goto (head, sp_pan, sp_tilt);
        else
          cs_head_move (head, cmd_pan, cmd_tilt);
        cmd_pending = false;
        continue;
      }
      cs_head_step (head, next - t);
      t = next;
      if (cell->query_rate > 0 && t >= next_query) {
        next_query += 1.0 / cell->query_rate;
        cs_head_pose rp = cs_head_get_report (head);
        if (nq < 64)
          q[nq++] = (reply) { t + 2 * LINK_DELAY, rp.pan, rp.tilt };
      }
      for (int i = 0; i < nq;) {
        if (q[i].at <= t) {
          cs_pose_report (pp, q[i].at, q[i].pan);
          cs_pose_report (pt, q[i].at, q[i].tilt);
          if (op.have && q[i].at > op.t) {
            op.pr = (q[i].pan - op.pan) / (q[i].at - op.t);
            op.tr = (q[i].tilt - op.tilt) / (q[i].at - op.t);
          }
          op.have = true;
          op.t = q[i].at;
          op.pan = q[i].pan;
          op.tilt = q[i].tilt;
          reports_frame++;
          q[i] = q[--nq];
        } else {
          i++;
        }
      }
    }
    /* a frame captured at tk */
    const cs_head_pose hp = cs_head_get_pose (head);
    double az, el;
    target_at (tk, &az, &el);
    const double ya = az - hp.pan, yb = el - hp.tilt;
    const bool in_view = fabs (ya) < hhalf && fabs (yb) < vhalf;
    const double ex = f * tan (ya * DEG), ey = f * tan (yb * DEG);
    if (tk >= o->score_from - 1e-9) {
      sum2 += ex * ex + ey * ey;
      scored++;
      r->max_pct = fmax (r->max_pct, 100.0 * sqrt (ex * ex + ey * ey) / WIDTH);
    }
    if (!in_view)
      r->out_of_view++;
    /* measured angles: centroid noise */
    const double ma = atan ((ex + CENTROID_NOISE * gauss (&rng)) / f) / DEG;
    const double mb = atan ((ey + CENTROID_NOISE * gauss (&rng)) / f) / DEG;
    /* pose at the capture time */
    double pose_pan, pose_tilt, age_pan = 0, age_tilt = 0;
    bool pose_ok, stale;
    op.per_frame += 0.1 * ((reports_frame < 2 ? reports_frame : 2) - op.per_frame);
    if (o->old_pose) {
      if (op.per_frame >= 0.67)
        op.servo = true;
      else if (op.per_frame < 0.4)
        op.servo = false;
      double age = fmin (fmax (tk - op.t, 0.0), 0.5);
      pose_pan = op.pan + op.pr * age;
      pose_tilt = op.tilt + op.tr * age;
      pose_ok = op.have && op.servo;
      stale = reports_frame == 0;
    } else {
      cs_pose_estimate ea, eb;
      cs_pose_get (pp, tk, &ea);
      cs_pose_get (pt, tk, &eb);
      pose_pan = ea.angle;
      age_pan = ea.age;
      age_tilt = eb.age;
      pose_tilt = eb.angle;
      pose_ok = ea.valid && eb.valid;
      stale = ea.fresh == 0;
    }
    reports_frame = 0;
    if (o->true_pose) {
      pose_pan = hp.pan;
      pose_tilt = hp.tilt;
      pose_ok = true;
      stale = false;
      age_pan = age_tilt = 0.0;
    }
    if (pose_ok)
      r->pose_err_max = fmax (r->pose_err_max, fabs (pose_pan - hp.pan));
    cs_servo_input ip = { ma, in_view, pose_pan, pose_ok, T, stale, age_pan };
    cs_servo_input it = { mb, in_view, pose_tilt, pose_ok, T, stale, age_tilt };
    cs_servo_output oa, ob;
    cs_servo_axis_step (pan, &ip, &oa);
    cs_servo_axis_step (tilt, &it, &ob);
    if (oa.phase == CS_SERVO_PHASE_FEEDBACK)
      r->phase2_frames++;
    cs_servo_loop_info la, lb;
    cs_servo_axis_get_loop (pan, &la);
    cs_servo_axis_get_loop (tilt, &lb);
    r->guard_events = la.guard_events + lb.guard_events;
    cmd_pending = true;
    cmd_at = tk + proc;
    cmd_pan = oa.rate;
    cmd_tilt = ob.rate;
    sp_pan = oa.setpoint;
    sp_tilt = ob.setpoint;
    if (cell->abs) {
      cs_pose_command_position (pp, cmd_at, sp_pan);
      cs_pose_command_position (pt, cmd_at, sp_tilt);
    } else {
      cs_pose_command_rate (pp, cmd_at, oa.delivered);
      cs_pose_command_rate (pt, cmd_at, ob.delivered);
    }
    if (tf)
      fprintf (tf, "%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.2f,%.2f,%d,%d,%d,%d,%d,"
          "%.2f,%.2f,%.3f\n", tk, az, el, hp.pan, hp.tilt, pose_pan, pose_tilt, ya, yb,
          oa.rate, ob.rate, oa.phase, ob.phase, (int) !stale, la.guard_level,
          lb.guard_level, oa.target_rate, la.delay, la.pi_scale);
  }
  r->frames = frames;
  r->rms_pct = scored ? 100.0 * sqrt (sum2 / scored) / WIDTH : 0.0;
  if (tf)
    fclose (tf);
  cs_pose_destroy (pp);
  cs_pose_destroy (pt);
  cs_servo_axis_destroy (pan);
  cs_servo_axis_destroy (tilt);
  cs_head_destroy (head);
  return 0;
}
