/* colorservo — pole placement (paper eq. 37–45) and the PI regulator of the
 * initialisation phase (paper section 3.2), for one axis of the 2nd-order model of
 * ident.h.
 *
 * Pole placement. Desired continuous closed-loop poles s1, s2 (left half-plane, in the
 * primary strip |Im s| < π/T) map to discrete poles z_i = e^{s_i·T} with the sampling
 * period T; the desired characteristic polynomial is
 *   ψ_req(z) = (z − z1)(z − z2) = z² + α1·z + α0                       (eq. 39)
 * With state feedback u = −K·x, K = [K1 K2] (eq. 37, 40–41) on the canonical model
 * A = [0 1; −a0 −a1], B = [0; 1] (eq. 32–33) the closed loop is
 *   A − B·K = [0 1; −(a0 + K1) −(a1 + K2)]                              (eq. 42–43)
 *   ψ_f(z) = z² + (a1 + K2)·z + (a0 + K1)                               (eq. 44)
 * so ψ_f = ψ_req gives K1 = α0 − a0, K2 = α1 − a1                       (eq. 45).
 * A pair given as natural frequency ω_n (rad/s) and damping ζ is
 *   s = −ζ·ω_n ± j·ω_n·√(1 − ζ²)  (ζ < 1), s = −ω_n·(ζ ± √(ζ² − 1))  (ζ ≥ 1).
 *
 * PI regulator (section 3.2). Output (e.g. a rate command)
 *   out(k) = kp·e(k) + I(k),   I(k) = I(k−1) + ki·T·e(k)
 * with anti-windup by conditional integration: the integrator only moves when the
 * output is not saturated in the direction of e, and I itself is clamped to the output
 * range, so a long saturation never winds it up.
 */
#ifndef COLORSERVO_CONTROL_H
#define COLORSERVO_CONTROL_H

#include "colorservo/common.h"
#include "colorservo/ident.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Roots of z² + a1·z + a0 (re[i] + j·im[i]); a complex pair has im[0] ≥ 0. */
void cs_poly2_roots (double a1, double a0, double re[2], double im[2]);

/* Eigenvalues of the 2×2 matrix m = [m0 m1; m2 m3] (row-major). */
void cs_eig2 (const double m[4], double re[2], double im[2]);

/* Desired discrete pole pair and its characteristic polynomial (eq. 39). */
typedef struct {
  double z_re[2], z_im[2];   /* z-plane poles */
  double alpha1, alpha0;     /* ψ_req(z) = z² + α1·z + α0 */
} cs_zpoles;

/* ω_n (rad/s, > 0), ζ (> 0), T (s, > 0) → z poles and ψ_req. The s poles must lie in
 * the primary strip: ω_n·√(1−ζ²)·T < π. CS_ERR_ARG otherwise. */
cs_status cs_zpoles_from_wn_zeta (double wn, double zeta, double T, cs_zpoles *out);

/* Two s-plane poles (s_re[i] + j·s_im[i]): either both real or a conjugate pair, all
 * with s_re < 0 and |s_im|·T < π. CS_ERR_ARG otherwise. */
cs_status cs_zpoles_from_s (const double s_re[2], const double s_im[2], double T,
    cs_zpoles *out);

/* State-feedback gain K = [K1, K2] (eq. 45) placing the poles of A − B·K of model m at
 * p. CS_ERR_ARG for NULL or non-finite values. */
cs_status cs_place_gain (const cs_arx *m, const cs_zpoles *p, double K[2]);

/* Closed-loop poles: eigenvalues of A − B·K for model m (eq. 38, 43). */
void cs_closed_loop_poles (const cs_arx *m, const double K[2], double re[2], double im[2]);

/* PI regulator, plain caller-owned state (no allocation). */
typedef struct {
  double kp;         /* proportional gain (output units per error unit), ≥ 0 */
  double ki;         /* integral gain (output units per error unit per second), ≥ 0 */
  double out_min, out_max;   /* output range, out_min < out_max */
} cs_pi_config;

typedef struct {
  cs_pi_config cfg;
  double integ;      /* I(k) */
  double last_out;
} cs_pi;

/* Initialises *pi (integrator 0). CS_ERR_ARG for NULL, negative/non-finite gains, or
 * out_min ≥ out_max. */
cs_status cs_pi_init (cs_pi *pi, const cs_pi_config *cfg);
void cs_pi_reset (cs_pi *pi);
/* Sets the integrator so that the next output for error e equals `out` (bumpless
 * transfer from another controller). */
void cs_pi_preload (cs_pi *pi, double e, double out);
/* One step with error e over period T (s, > 0). The output is additionally clamped
 * to [lo, hi] ∩ [out_min, out_max] (dynamic limits, e.g. near an angle limit);
 * the anti-windup respects the effective range. Non-finite e or T: returns the
 * previous output unchanged (integrator untouched). */
double cs_pi_step (cs_pi *pi, double e, double T, double lo, double hi);

#ifdef __cplusplus
}
#endif
#endif
