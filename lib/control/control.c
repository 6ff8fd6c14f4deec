/* colorservo — pole placement and PI regulator; see colorservo/control.h. */
#include "colorservo/control.h"

#include <math.h>
#include <string.h>

void
cs_poly2_roots (double a1, double a0, double re[2], double im[2])
{
  const double disc = a1 * a1 - 4.0 * a0;
  if (disc >= 0.0) {
    /* numerically stable real roots */
    const double q = -0.5 * (a1 + (a1 >= 0 ? 1.0 : -1.0) * sqrt (disc));
    double r1 = q, r2 = (q != 0.0) ? a0 / q : 0.0;
    if (q == 0.0)
      r1 = r2 = 0.0;
    re[0] = r1 > r2 ? r1 : r2;
    re[1] = r1 > r2 ? r2 : r1;
    im[0] = im[1] = 0.0;
  } else {
    re[0] = re[1] = -0.5 * a1;
    im[0] = 0.5 * sqrt (-disc);
    im[1] = -im[0];
  }
}

void
cs_eig2 (const double m[4], double re[2], double im[2])
{
  /* λ² − tr·λ + det = 0 */
  const double tr = m[0] + m[3];
  const double det = m[0] * m[3] - m[1] * m[2];
  cs_poly2_roots (-tr, det, re, im);
}

static void
zpoly (cs_zpoles *out)
{
  /* (z − z1)(z − z2) with a real pair or a conjugate pair: real coefficients */
  out->alpha1 = -(out->z_re[0] + out->z_re[1]);
  out->alpha0 = out->z_re[0] * out->z_re[1] - out->z_im[0] * out->z_im[1];
}

cs_status
cs_zpoles_from_s (const double s_re[2], const double s_im[2], double T, cs_zpoles *out)
{
  if (!s_re || !s_im || !out || !isfinite (T) || T <= 0)
    return CS_ERR_ARG;
  for (int i = 0; i < 2; i++)
    if (!isfinite (s_re[i]) || !isfinite (s_im[i]) || s_re[i] >= 0 ||
        fabs (s_im[i]) * T >= M_PI)
      return CS_ERR_ARG;
  const bool real_pair = s_im[0] == 0.0 && s_im[1] == 0.0;
  const bool conj_pair = s_re[0] == s_re[1] && s_im[0] == -s_im[1] && s_im[0] != 0.0;
  if (!real_pair && !conj_pair)
    return CS_ERR_ARG;
  for (int i = 0; i < 2; i++) {
    const double r = exp (s_re[i] * T);                           /* z = e^{sT} */
    out->z_re[i] = r * cos (s_im[i] * T);
    out->z_im[i] = r * sin (s_im[i] * T);
  }
  zpoly (out);
  return CS_OK;
}

cs_status
cs_zpoles_from_wn_zeta (double wn, double zeta, double T, cs_zpoles *out)
{
  if (!out || !isfinite (wn) || !isfinite (zeta) || !isfinite (T) || wn <= 0 ||
      zeta <= 0 || T <= 0)
    return CS_ERR_ARG;
  double s_re[2], s_im[2];
  if (zeta < 1.0) {
    s_re[0] = s_re[1] = -zeta * wn;
    s_im[0] = wn * sqrt (1.0 - zeta * zeta);
    s_im[1] = -s_im[0];
  } else {
    const double r = sqrt (zeta * zeta - 1.0);
    s_re[0] = -wn * (zeta - r);
    s_re[1] = -wn * (zeta + r);
    s_im[0] = s_im[1] = 0.0;
  }
  return cs_zpoles_from_s (s_re, s_im, T, out);
}

cs_status
cs_place_gain (const cs_arx *m, const cs_zpoles *p, double K[2])
{
  if (!m || !p || !K || !isfinite (m->a1) || !isfinite (m->a0) ||
      !isfinite (p->alpha1) || !isfinite (p->alpha0))
    return CS_ERR_ARG;
  K[0] = p->alpha0 - m->a0;       /* eq. 45, j = 0 */
  K[1] = p->alpha1 - m->a1;       /* eq. 45, j = 1 */
  return CS_OK;
}

void
cs_closed_loop_poles (const cs_arx *m, const double K[2], double re[2], double im[2])
{
  const double acl[4] = { 0.0, 1.0, -(m->a0 + K[0]), -(m->a1 + K[1]) };  /* eq. 43 */
  cs_eig2 (acl, re, im);
}

cs_status
cs_pi_init (cs_pi *pi, const cs_pi_config *cfg)
{
  if (!pi || !cfg || !isfinite (cfg->kp) || !isfinite (cfg->ki) || cfg->kp < 0 ||
      cfg->ki < 0 || !isfinite (cfg->out_min) || !isfinite (cfg->out_max) ||
      cfg->out_min >= cfg->out_max)
    return CS_ERR_ARG;
  memset (pi, 0, sizeof *pi);
  pi->cfg = *cfg;
  return CS_OK;
}

void
cs_pi_reset (cs_pi *pi)
{
  pi->integ = 0.0;
  pi->last_out = 0.0;
}

static double
clampd (double v, double lo, double hi)
{
  return v < lo ? lo : (v > hi ? hi : v);
}

void
cs_pi_preload (cs_pi *pi, double e, double out)
{
  if (!isfinite (e) || !isfinite (out))
    return;
  pi->integ = clampd (out - pi->cfg.kp * e, pi->cfg.out_min, pi->cfg.out_max);
  pi->last_out = out;
}

double
cs_pi_step (cs_pi *pi, double e, double T, double lo, double hi)
{
  if (!isfinite (e) || !isfinite (T) || T <= 0)
    return pi->last_out;
  double l = pi->cfg.out_min, h = pi->cfg.out_max;
  if (isfinite (lo) && lo > l)
    l = lo;
  if (isfinite (hi) && hi < h)
    h = hi;
  if (l > h)                          /* contradictory limits: the upper one wins */
    l = h;
  const double p = pi->cfg.kp * e;
  const double trial = pi->integ + pi->cfg.ki * T * e;
  const double raw = p + trial;
  /* conditional integration: integrate only if that does not push further into
   * saturation */
  if (!((raw > h && e > 0) || (raw < l && e < 0)))
    pi->integ = clampd (trial, pi->cfg.out_min, pi->cfg.out_max);
  const double out = clampd (p + pi->integ, l, h);
  pi->last_out = out;
  return out;
}
