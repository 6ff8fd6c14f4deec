/* colorservo — LMS search-window predictor (paper section 3.5, eq. 46–49, Fig. 15).
 *
 * Only a window around the target is processed each frame. After every detection the
 * predictor estimates where the target will be and how large its window must be in the
 * NEXT frame, taking the camera's own motion into account.
 *
 * Position (per axis, eq. 48–49). The paper's filter input is
 *
 *   u(k) = x̄(k) − x_co(k)                                          (eq. 49 input)
 *
 * with x̄(k) the detected centre and x_co(k) the camera control signal expressed in
 * image pixels. We take the signal in the form the elements exchange it (the
 * shift-x / shift-y fields of the "colorservo/window-feedback" event, see
 * plugins/gstcsmeta.h; colorclassify reads them the same way): s(k) = the image
 * motion of the SCENE that the command sent after frame k is expected to cause
 * between frame k and k+1 (a pan to the right by Δ px gives s = −Δ: static points
 * move left). The camera's own displacement is x_co = −s, so
 *
 *   u(k) = x̄(k) − x_co(k) = x̄(k) + s(k)
 *
 * is where the target of frame k lies in the coordinates of frame k+1 if it did not
 * move itself. For a static camera s = 0 and u(k) = x̄(k).
 *
 * An M-th order NLMS filter (lms.h) with tap weights w(k) = [w_0 … w_{M−1}]ᵀ (eq. 48)
 * and tapped delay line u(k) = [u(k) u(k−1) … u(k−M+1)]ᵀ (eq. 49) works in two steps,
 * as the paper says: (1) train with the OLD input vector and the current desired output
 * d(k) = x̄(k) (e = d − wᵀu, eq. 25, NLMS update, eq. 31); (2) shift the new sample
 * into the delay line and predict the next centre x̂(k+1) = wᵀ(k+1)·u(k+1).
 *
 * Two input forms (cs_window_form):
 *  - CS_WINDOW_FORM_ABSOLUTE: the paper literally, the delay line holds u(k) itself
 *    and the weights start at w = [1 0 …] (constant-position prediction).
 *  - CS_WINDOW_FORM_INCREMENT (default): the delay line holds the target's own motion
 *    m(k) = x̄(k) − u(k−1) (the displacement the camera does not explain) and the
 *    prediction is x̂(k+1) = u(k) + wᵀ·[m(k) … m(k−M+1)]ᵀ, weights starting at zero.
 *    Same filter, same two steps, same input u(k); only the regressor is centred.
 *    Why: a raw-position regressor [u(k) u(k−1)] is ≈ u·[1 1] (hundreds of px of
 *    common mode against a few px of motion), so the normalised step along the
 *    motion direction (w ≈ [2 −1] for constant velocity) shrinks with
 *    (motion / position)² and learning takes orders of magnitude longer; the
 *    centred one learns it in a few frames. tests/window measures both against a
 *    constant-position predictor (weave at 3 m: 2.7 px vs 10.3 px vs 29.9 px RMS).
 *
 * Size (eq. 46–47). The paper gives
 *
 *   l = C1 · μ_x² + 2ε,   h = C2 · μ_y² + 2ε                        (eq. 46, 47)
 *
 * with μ_x², μ_y² the second-order moments of the target. Taken literally μ² is in px²,
 * so the window would grow with the square of the target size (a 10 px ball and a 100
 * px ball would need C1 differing by 10×). We use the standard deviations σ_x, σ_y
 * (px) instead, so C1, C2 are dimensionless and one value fits every distance:
 *
 *   l = C1 · σ̂_x + 2ε + 2k·e_rms,x,   h = C2 · σ̂_y + 2ε + 2k·e_rms,y
 *
 * For a uniform disc of radius r, σ = r/2, so C = 4 is the disc's bounding box and the
 * default C = 6 leaves half a radius of margin each side. σ̂ is predicted by an NLMS
 * filter of its own (same structure and form as the position filter, input σ(k),
 * eq. 49 with u(k) = σ(k)), so the window grows ahead of an approaching target
 * (Fig. 15). ε is the paper's tolerance; the optional k·e_rms term (error_margin × the
 * running RMS of the centre prediction error, 0 = eq. 46–47 only) widens the window
 * when the motion is hard to predict. The size is clamped to [min, max], then the
 * rectangle is clipped to the frame.
 *
 * Loss. Each lost frame widens the window geometrically around the last prediction
 * (size × widen^n after n lost frames, the centre moved by s like a static point);
 * the first `lost_frames` lost frames in a row get such a widened window, the next one
 * falls back to the full frame (fallback = true). When the target is found again the
 * delay lines restart from the new detection (increments
 * across the gap are meaningless) while the learned weights are kept.
 *
 * Before the first detection, and after cs_window_predictor_reset(), the window is
 * the full frame with fallback = true.
 */
#ifndef COLORSERVO_WINDOW_H
#define COLORSERVO_WINDOW_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_WINDOW_MAX_ORDER 16

typedef enum {
  CS_WINDOW_FORM_INCREMENT = 0, /* centred regressor (default, see above) */
  CS_WINDOW_FORM_ABSOLUTE = 1,  /* the paper's raw u(k) delay line */
} cs_window_form;

typedef struct {
  int frame_width, frame_height; /* full frame, px (> 0) */
  int order;              /* M, taps of each NLMS filter, 1..CS_WINDOW_MAX_ORDER (2) */
  double mu;              /* NLMS step size μ, 0 < μ < 2 (default 0.3) */
  double delta;           /* NLMS regulariser δ of the position filters, px², > 0
                             (default 4): step μ/(δ + uᵀu); motion at the level of
                             the detection noise then barely moves the weights */
  double delta_size;      /* δ of the spread filters, px², > 0 (default 0.25) */
  cs_window_form form;    /* regressor form (default CS_WINDOW_FORM_INCREMENT) */
  double c1, c2;          /* scale factors C1, C2 of eq. 46–47 on σ, > 0 (default 6) */
  double epsilon;         /* tolerance ε, px, ≥ 0 (default 8) */
  double error_margin;    /* k: extra half-size per running RMS centre error, ≥ 0 (3) */
  int min_width, min_height; /* smallest window, px, ≥ 1 (default 32) */
  int max_width, max_height; /* largest window, px; 0 = the frame size (default 0) */
  int lost_frames;        /* N ≥ 0 (default 10): the first N consecutive lost frames
                             get a widened window, the (N+1)-th falls back to the
                             full frame; 0 = fall back on the first lost frame */
  double widen;           /* size factor per lost frame, ≥ 1 (default 1.5) */
} cs_window_config;

/* One observation, per frame: the detection and the camera shift (all px, full frame). */
typedef struct {
  bool lost;              /* true: no target this frame (cx..radius ignored) */
  double cx, cy;          /* detected centre x̄(k), ȳ(k) */
  double sigma_x, sigma_y;/* spread of the target's pixels (std. dev.); ≤ 0: use radius */
  double radius;          /* fitted radius, used when σ is not given (σ = r/2); ≥ 0 */
  double shift_x, shift_y;/* s(k): image motion of the scene the camera command is
                             expected to cause before the next frame (= −x_co, see
                             above; the event's shift-x/-y); 0 for a static camera */
} cs_window_obs;

/* The search window for the next frame. */
typedef struct {
  cs_rect rect;           /* window clipped to the frame (full frame when fallback) */
  double cx, cy;          /* predicted centre x̂(k+1), ŷ(k+1), px */
  double width, height;   /* predicted size l, h before clipping, px */
  double sigma_x, sigma_y;/* predicted spread σ̂_x, σ̂_y, px */
  bool fallback;          /* true: the window is the full frame (no target yet/lost) */
  int lost_count;         /* consecutive lost frames so far */
} cs_window;

typedef struct cs_window_predictor cs_window_predictor;

/* Defaults (see the field comments) for a frame of width × height px. */
void cs_window_config_default (cs_window_config *cfg, int width, int height);

/* Checks a configuration: CS_OK or CS_ERR_ARG (non-positive frame, order outside
 * 1..CS_WINDOW_MAX_ORDER, μ outside (0,2), C ≤ 0, negative ε/margin/lost frames,
 * widen < 1, min size < 1, max size < min size (when not 0), NaN anywhere). */
cs_status cs_window_config_validate (const cs_window_config *cfg);

/* Creates a predictor (state: full frame, fallback). *out is NULL on failure.
 * Returns CS_ERR_ARG (NULL pointers or a bad cfg) or CS_ERR_NOMEM. */
cs_status cs_window_predictor_create (const cs_window_config *cfg,
    cs_window_predictor **out);
/* Frees p; NULL is a no-op. */
void cs_window_predictor_destroy (cs_window_predictor *p);
/* Forgets everything: weights, delay lines, error statistics; full-frame fallback. */
void cs_window_predictor_reset (cs_window_predictor *p);

/* Replaces the configuration of a running predictor (live tuning). The state (delay
 * lines, learned weights) is kept when order and form are unchanged, otherwise the
 * predictor is reset. A new frame size clamps the current window. On CS_ERR_ARG the
 * old configuration stays. */
cs_status cs_window_predictor_set_config (cs_window_predictor *p,
    const cs_window_config *cfg);
/* The configuration in use (copied to *cfg). */
void cs_window_predictor_get_config (const cs_window_predictor *p, cs_window_config *cfg);

/* One frame: trains the filters with obs (detected, or lost) and predicts the window
 * for the next frame into *next (may be NULL). Returns CS_ERR_ARG for NULL p/obs,
 * non-finite values, or a negative σ/radius; the state is then unchanged. A detection
 * whose spread is unknown (σ ≤ 0 and radius ≤ 0) uses the last predicted spread. */
cs_status cs_window_predictor_update (cs_window_predictor *p, const cs_window_obs *obs,
    cs_window *next);

/* The current window (the last prediction) into *w. */
void cs_window_predictor_current (const cs_window_predictor *p, cs_window *w);

/* Current NLMS weights of one filter: which = 0 position x, 1 position y, 2 size x,
 * 3 size y. Copies `order` values into w; CS_ERR_ARG for a bad `which`/NULL. */
cs_status cs_window_predictor_weights (const cs_window_predictor *p, int which, double *w);

/* Running RMS of the centre prediction error per axis, px (0 before two detections). */
void cs_window_predictor_error_rms (const cs_window_predictor *p, double *ex, double *ey);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_WINDOW_H */
