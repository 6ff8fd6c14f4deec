/* colorservo — LMS search-window predictor; see colorservo/window.h for the maths
 * (paper section 3.5, eq. 46–49). */
#include "colorservo/window.h"
#include "colorservo/lms.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Filters: position x, position y, spread x, spread y. */
enum { F_POS_X = 0, F_POS_Y, F_SIG_X, F_SIG_Y, N_FILTERS };

/* Exponential forgetting of the running mean-square centre error: the effective
 * memory is ~1/ERR_ALPHA frames, but the first frames average uniformly. */
#define ERR_ALPHA 0.05

typedef struct {
  cs_lms *lms;
  double line[CS_WINDOW_MAX_ORDER]; /* tapped delay line, newest first (eq. 49) */
  int n_valid;                      /* samples in the line since the last restart */
  double last_u;                    /* u(k−1) (position) or σ(k−1) (spread) */
  bool have_last;
} axis_filter;

struct cs_window_predictor {
  cs_window_config cfg;
  axis_filter f[N_FILTERS];

  bool tracking;        /* a prediction from a detection exists */
  double pred_c[2];     /* predicted centre for the next frame */
  double pred_s[2];     /* predicted spread σ̂ for the next frame */
  int lost_count;
  bool fallback;

  double err_ms[2];     /* running mean square centre prediction error */
  long n_err;

  cs_window cur;
};

void
cs_window_config_default (cs_window_config *cfg, int width, int height)
{
  memset (cfg, 0, sizeof *cfg);
  cfg->frame_width = width;
  cfg->frame_height = height;
  cfg->order = 2;
  cfg->mu = 0.3;
  cfg->delta = 4.0;
  cfg->delta_size = 0.25;
  cfg->form = CS_WINDOW_FORM_INCREMENT;
  cfg->c1 = 6.0;
  cfg->c2 = 6.0;
  cfg->epsilon = 8.0;
  cfg->error_margin = 3.0;
  cfg->min_width = 32;
  cfg->min_height = 32;
  cfg->max_width = 0;
  cfg->max_height = 0;
  cfg->lost_frames = 10;
  cfg->widen = 1.5;
}

static bool
finite_pos (double v)
{
  return isfinite (v) && v > 0.0;
}

cs_status
cs_window_config_validate (const cs_window_config *cfg)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (cfg->frame_width <= 0 || cfg->frame_height <= 0)
    return CS_ERR_ARG;
  if (cfg->order < 1 || cfg->order > CS_WINDOW_MAX_ORDER)
    return CS_ERR_ARG;
  if (!isfinite (cfg->mu) || cfg->mu <= 0.0 || cfg->mu >= 2.0)
    return CS_ERR_ARG;
  if (!finite_pos (cfg->delta) || !finite_pos (cfg->delta_size))
    return CS_ERR_ARG;
  if (cfg->form != CS_WINDOW_FORM_INCREMENT && cfg->form != CS_WINDOW_FORM_ABSOLUTE)
    return CS_ERR_ARG;
  if (!finite_pos (cfg->c1) || !finite_pos (cfg->c2))
    return CS_ERR_ARG;
  if (!isfinite (cfg->epsilon) || cfg->epsilon < 0.0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->error_margin) || cfg->error_margin < 0.0)
    return CS_ERR_ARG;
  if (cfg->min_width < 1 || cfg->min_height < 1)
    return CS_ERR_ARG;
  if (cfg->max_width < 0 || cfg->max_height < 0)
    return CS_ERR_ARG;
  if (cfg->max_width != 0 && cfg->max_width < cfg->min_width)
    return CS_ERR_ARG;
  if (cfg->max_height != 0 && cfg->max_height < cfg->min_height)
    return CS_ERR_ARG;
  if (cfg->lost_frames < 0)
    return CS_ERR_ARG;
  if (!isfinite (cfg->widen) || cfg->widen < 1.0)
    return CS_ERR_ARG;
  return CS_OK;
}

/* Initial weights: constant position / size for the absolute form, zero motion for
 * the increment form (both: "the target stays where it was"). */
static void
initial_weights (const cs_window_config *cfg, double *w)
{
  memset (w, 0, sizeof (double) * CS_WINDOW_MAX_ORDER);
  if (cfg->form == CS_WINDOW_FORM_ABSOLUTE)
    w[0] = 1.0;
}

static void
restart_line (axis_filter *a)
{
  memset (a->line, 0, sizeof a->line);
  a->n_valid = 0;
  a->have_last = false;
  a->last_u = 0.0;
}

/* Creates the four NLMS filters with weights w (or the initial ones when NULL). */
static cs_status
make_filters (const cs_window_config *cfg, axis_filter *f,
    const double w[N_FILTERS][CS_WINDOW_MAX_ORDER])
{
  cs_lms_config lc;
  double w0[CS_WINDOW_MAX_ORDER];

  cs_lms_config_default (&lc, cfg->order);
  lc.mu = cfg->mu;
  lc.normalized = true;
  for (int i = 0; i < N_FILTERS; i++) {
    lc.delta = i < F_SIG_X ? cfg->delta : cfg->delta_size;
    if (w)
      memcpy (w0, w[i], sizeof w0);
    else
      initial_weights (cfg, w0);
    lc.w0 = w0;
    cs_status st = cs_lms_create (&lc, &f[i].lms);
    if (st != CS_OK) {
      for (int j = 0; j < i; j++) {
        cs_lms_destroy (f[j].lms);
        f[j].lms = NULL;
      }
      return st;
    }
  }
  return CS_OK;
}

static int
imin (int a, int b)
{
  return a < b ? a : b;
}

static double
dclamp (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

static int
limit_w (const cs_window_config *c)
{
  return c->max_width > 0 ? imin (c->max_width, c->frame_width) : c->frame_width;
}

static int
limit_h (const cs_window_config *c)
{
  return c->max_height > 0 ? imin (c->max_height, c->frame_height) : c->frame_height;
}

static cs_rect
full_rect (const cs_window_config *c)
{
  cs_rect r = { 0, 0, c->frame_width, c->frame_height };
  return r;
}

/* Derives p->cur from the prediction state and the configuration (eq. 46–47 with σ,
 * the error margin, loss widening, clamping and clipping). */
static void
compute_window (cs_window_predictor *p)
{
  const cs_window_config *c = &p->cfg;
  cs_window *w = &p->cur;

  w->lost_count = p->lost_count;
  w->fallback = p->fallback || !p->tracking;
  w->sigma_x = p->pred_s[0];
  w->sigma_y = p->pred_s[1];
  if (w->fallback) {
    w->rect = full_rect (c);
    w->cx = 0.5 * c->frame_width;
    w->cy = 0.5 * c->frame_height;
    w->width = c->frame_width;
    w->height = c->frame_height;
    return;
  }

  const double ex = sqrt (p->err_ms[0]), ey = sqrt (p->err_ms[1]);
  double l = c->c1 * p->pred_s[0] + 2.0 * c->epsilon + 2.0 * c->error_margin * ex; /* eq. 46 */
  double h = c->c2 * p->pred_s[1] + 2.0 * c->epsilon + 2.0 * c->error_margin * ey; /* eq. 47 */
  if (p->lost_count > 0) {
    const double g = pow (c->widen, p->lost_count);
    l *= g;
    h *= g;
  }
  const int lw = limit_w (c), lh = limit_h (c);
  l = dclamp (l, imin (c->min_width, c->frame_width), lw);
  h = dclamp (h, imin (c->min_height, c->frame_height), lh);

  /* A centre predicted outside the frame is held at the border, so the window always
   * overlaps the frame where the target left it. */
  const double cx = dclamp (p->pred_c[0], 0.0, c->frame_width);
  const double cy = dclamp (p->pred_c[1], 0.0, c->frame_height);
  w->cx = p->pred_c[0];
  w->cy = p->pred_c[1];
  w->width = l;
  w->height = h;

  const int x0 = (int) floor (cx - 0.5 * l), y0 = (int) floor (cy - 0.5 * h);
  const int x1 = (int) ceil (cx + 0.5 * l), y1 = (int) ceil (cy + 0.5 * h);
  cs_rect r = { x0, y0, x1 - x0, y1 - y0 };
  w->rect = cs_rect_clip (r, c->frame_width, c->frame_height);
  if (w->rect.width <= 0 || w->rect.height <= 0)
    w->rect = full_rect (c);     /* cannot happen with a clamped centre; be safe */
}

static void
reset_state (cs_window_predictor *p)
{
  double w0[CS_WINDOW_MAX_ORDER];
  initial_weights (&p->cfg, w0);
  for (int i = 0; i < N_FILTERS; i++) {
    cs_lms_set_weights (p->f[i].lms, w0);
    restart_line (&p->f[i]);
  }
  p->tracking = false;
  p->pred_c[0] = p->pred_c[1] = 0.0;
  p->pred_s[0] = p->pred_s[1] = 0.0;
  p->lost_count = 0;
  p->fallback = true;
  p->err_ms[0] = p->err_ms[1] = 0.0;
  p->n_err = 0;
  compute_window (p);
}

cs_status
cs_window_predictor_create (const cs_window_config *cfg, cs_window_predictor **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  cs_status st = cs_window_config_validate (cfg);
  if (st != CS_OK)
    return st;
  cs_window_predictor *p = calloc (1, sizeof *p);
  if (!p)
    return CS_ERR_NOMEM;
  p->cfg = *cfg;
  st = make_filters (cfg, p->f, NULL);
  if (st != CS_OK) {
    free (p);
    return st == CS_ERR_ARG ? CS_ERR_ARG : CS_ERR_NOMEM;
  }
  reset_state (p);
  *out = p;
  return CS_OK;
}

void
cs_window_predictor_destroy (cs_window_predictor *p)
{
  if (!p)
    return;
  for (int i = 0; i < N_FILTERS; i++)
    cs_lms_destroy (p->f[i].lms);
  free (p);
}

void
cs_window_predictor_reset (cs_window_predictor *p)
{
  if (p)
    reset_state (p);
}

cs_status
cs_window_predictor_set_config (cs_window_predictor *p, const cs_window_config *cfg)
{
  if (!p)
    return CS_ERR_ARG;
  cs_status st = cs_window_config_validate (cfg);
  if (st != CS_OK)
    return st;

  const bool structural = cfg->order != p->cfg.order || cfg->form != p->cfg.form;
  if (structural || cfg->mu != p->cfg.mu || cfg->delta != p->cfg.delta ||
      cfg->delta_size != p->cfg.delta_size) {
    /* NLMS filters have their step fixed at creation: rebuild them, carrying the
     * learned weights over unless the structure changed. */
    double w[N_FILTERS][CS_WINDOW_MAX_ORDER];
    axis_filter nf[N_FILTERS];
    memset (w, 0, sizeof w);
    memcpy (nf, p->f, sizeof nf);
    if (!structural)
      for (int i = 0; i < N_FILTERS; i++)
        memcpy (w[i], cs_lms_weights (p->f[i].lms), sizeof (double) * p->cfg.order);
    st = make_filters (cfg, nf, structural ? NULL : (const double (*)[CS_WINDOW_MAX_ORDER]) w);
    if (st != CS_OK)
      return st;
    for (int i = 0; i < N_FILTERS; i++) {
      cs_lms_destroy (p->f[i].lms);
      p->f[i].lms = nf[i].lms;
    }
  }
  p->cfg = *cfg;
  if (structural)
    reset_state (p);
  else
    compute_window (p);
  return CS_OK;
}

void
cs_window_predictor_get_config (const cs_window_predictor *p, cs_window_config *cfg)
{
  if (p && cfg)
    *cfg = p->cfg;
}

/* The two steps of section 3.5 for one filter. `x` is the desired output of this frame
 * (x̄(k) or σ(k)) and `u` the new input sample u(k) (x̄(k) − x_co(k) = x̄(k) + s(k), or σ(k)).
 * Returns the prediction for the next frame. */
static double
filter_step (axis_filter *a, cs_window_form form, double x, double u)
{
  const int m = cs_lms_order (a->lms);

  if (form == CS_WINDOW_FORM_ABSOLUTE) {
    /* (1) train: old inputs [u(k−1) … u(k−M)] against d(k) = x̄(k) (eq. 25, 31) */
    if (a->n_valid >= m)
      (void) cs_lms_update (a->lms, a->line, x, NULL);
    /* (2) shift u(k) in and predict x̂(k+1) = wᵀ u(k) (eq. 29, 49) */
    memmove (a->line + 1, a->line, sizeof (double) * (m - 1));
    a->line[0] = u;
    if (a->n_valid < m)
      a->n_valid++;
    if (a->n_valid < m)
      return u;                 /* delay line not full: constant position */
    return cs_lms_predict (a->lms, a->line);
  }

  /* Increment form: own motion m(k) = x̄(k) − u(k−1). */
  if (a->have_last) {
    const double mk = x - a->last_u;
    if (a->n_valid > 0)
      (void) cs_lms_update (a->lms, a->line, mk, NULL);        /* (1) train */
    memmove (a->line + 1, a->line, sizeof (double) * (m - 1));
    a->line[0] = mk;
    if (a->n_valid < m)
      a->n_valid++;
  }
  a->last_u = u;
  a->have_last = true;
  if (a->n_valid == 0)
    return u;
  return u + cs_lms_predict (a->lms, a->line);                 /* (2) predict */
}

static bool
obs_valid (const cs_window_obs *o)
{
  if (!isfinite (o->shift_x) || !isfinite (o->shift_y))
    return false;
  if (o->lost)
    return true;
  if (!isfinite (o->cx) || !isfinite (o->cy) || !isfinite (o->sigma_x) ||
      !isfinite (o->sigma_y) || !isfinite (o->radius))
    return false;
  if (o->sigma_x < 0.0 || o->sigma_y < 0.0 || o->radius < 0.0)
    return false;
  /* positions far outside any sensible frame are a caller's bug, not a target */
  if (fabs (o->cx) > 1e7 || fabs (o->cy) > 1e7 || o->sigma_x > 1e7 || o->sigma_y > 1e7
      || o->radius > 1e7 || fabs (o->shift_x) > 1e7 || fabs (o->shift_y) > 1e7)
    return false;
  return true;
}

cs_status
cs_window_predictor_update (cs_window_predictor *p, const cs_window_obs *obs,
    cs_window *next)
{
  if (!p || !obs || !obs_valid (obs))
    return CS_ERR_ARG;
  const cs_window_config *c = &p->cfg;
  const double shift[2] = { obs->shift_x, obs->shift_y };

  if (obs->lost) {
    if (p->tracking) {
      p->lost_count++;
      /* the last prediction follows the view like a static point */
      p->pred_c[0] += shift[0];
      p->pred_c[1] += shift[1];
      if (p->lost_count > c->lost_frames)
        p->fallback = true;
    }
    compute_window (p);
    if (next)
      *next = p->cur;
    return CS_OK;
  }

  const double pos[2] = { obs->cx, obs->cy };
  double sig[2] = { obs->sigma_x, obs->sigma_y };
  for (int a = 0; a < 2; a++) {
    if (sig[a] <= 0.0)
      sig[a] = obs->radius > 0.0 ? 0.5 * obs->radius : p->pred_s[a];
  }

  const bool reacquired = !p->tracking || p->lost_count > 0;
  if (reacquired) {
    for (int i = 0; i < N_FILTERS; i++)
      restart_line (&p->f[i]);
  } else {
    /* centre prediction error of the window we handed out (for e_rms) */
    const double alpha = p->n_err < (long) (1.0 / ERR_ALPHA) ? 1.0 / (p->n_err + 1) : ERR_ALPHA;
    for (int a = 0; a < 2; a++) {
      const double e = pos[a] - p->pred_c[a];
      p->err_ms[a] = (1.0 - alpha) * p->err_ms[a] + alpha * e * e;
    }
    p->n_err++;
  }

  for (int a = 0; a < 2; a++) {
    p->pred_c[a] = filter_step (&p->f[F_POS_X + a], c->form, pos[a], pos[a] + shift[a]);
    double s = filter_step (&p->f[F_SIG_X + a], c->form, sig[a], sig[a]);
    p->pred_s[a] = s > 0.0 ? s : 0.0;
  }
  p->tracking = true;
  p->lost_count = 0;
  p->fallback = false;
  compute_window (p);
  if (next)
    *next = p->cur;
  return CS_OK;
}

void
cs_window_predictor_current (const cs_window_predictor *p, cs_window *w)
{
  if (p && w)
    *w = p->cur;
}

cs_status
cs_window_predictor_weights (const cs_window_predictor *p, int which, double *w)
{
  if (!p || !w || which < 0 || which >= N_FILTERS)
    return CS_ERR_ARG;
  memcpy (w, cs_lms_weights (p->f[which].lms), sizeof (double) * p->cfg.order);
  return CS_OK;
}

void
cs_window_predictor_error_rms (const cs_window_predictor *p, double *ex, double *ey)
{
  if (ex)
    *ex = p ? sqrt (p->err_ms[0]) : 0.0;
  if (ey)
    *ey = p ? sqrt (p->err_ms[1]) : 0.0;
}
