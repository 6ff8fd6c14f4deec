/* colorservo — pinhole camera intrinsics and the servo angles α, β (paper eq. 14–17).
 *
 * Pixel coordinates are full-frame, origin top-left, x right, y down (common.h).
 * The camera frame used by camera.h, locate.h and plant.h is x right, y up, z along
 * the optical axis (forward). For a pixel (u, v):
 *
 *   α = atan((u − c_x) / f_x)      horizontal angle of the ray, + right  (eq. 16)
 *   β = atan((c_y − v) / f_y)      vertical angle of the ray, + up       (eq. 17)
 *
 * The paper writes f·d_x for the focal length in pixels; here f_x = f·d_x, f_y = f·d_y
 * as in an OpenCV camera matrix K = [f_x 0 c_x; 0 f_y c_y; 0 0 1]. α and β are the
 * angles between the optical axis and the projections of the ray onto the camera's
 * x-z and y-z planes (eq. 14–15), so (u, v) ↔ (α, β) is an exact bijection.
 * Angles are degrees (common.h convention).
 */
#ifndef COLORSERVO_CAMERA_H
#define COLORSERVO_CAMERA_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Plain data: pinhole intrinsics of an undistorted image. */
typedef struct {
  double fx, fy;        /* focal lengths, px (> 0) */
  double cx, cy;        /* principal point, px (finite; usually inside the frame) */
  int width, height;    /* frame size, px (> 0) */
} cs_camera;

/* CS_OK when fx, fy > 0, cx, cy finite and width, height > 0; else CS_ERR_ARG. */
cs_status cs_camera_validate (const cs_camera *cam);

/* Intrinsics from a horizontal field of view: fx = fy = (width/2) / tan(hfov/2),
 * principal point at the frame centre ((width−1)/2, (height−1)/2).
 * hfov_deg in (0, 179]; CS_ERR_ARG otherwise or for a bad size / NULL out. */
cs_status cs_camera_from_hfov (int width, int height, double hfov_deg, cs_camera *out);

/* Reads fx, fy, cx, cy from a camera-matrix string into *cam (width and height are left
 * as they are). Accepted forms:
 *  - the OpenCV FileStorage text that GStreamer's `cameracalibrate` writes into its
 *    `settings` property (and `cameraundistort` reads): XML or YAML holding a 3×3
 *    "cameraMatrix" node (the optional "distCoeffs" node is ignored: images are
 *    assumed undistorted, e.g. by cameraundistort);
 *  - nine numbers, row-major K, separated by spaces, commas, semicolons or brackets,
 *    e.g. "800,0,319.5;0,800,239.5;0,0,1".
 * The matrix must be a pinhole matrix: K[0][0], K[1][1] > 0, K[2] = (0, 0, 1), no
 * skew beyond 1e-6·fx. CS_ERR_ARG for NULL, CS_ERR_FORMAT for anything else. */
cs_status cs_camera_parse_matrix (const char *text, cs_camera *cam);

/* Pixel → (α, β), degrees (eq. 16–17). CS_ERR_ARG for NULL / non-finite input. */
cs_status cs_camera_pixel_to_angles (const cs_camera *cam, double u, double v,
    double *alpha_deg, double *beta_deg);

/* (α, β) → pixel, the inverse of the above. |α|, |β| < 90°; CS_ERR_ARG otherwise. */
cs_status cs_camera_angles_to_pixel (const cs_camera *cam, double alpha_deg,
    double beta_deg, double *u, double *v);

/* Pixel displacement a small camera rotation causes at the principal point: turning
 * the camera by (d_pan, d_tilt) degrees moves the scene by
 * (−fx·tan(d_pan), +fy·tan(d_tilt)) px (x right, y down: tilting up moves the image
 * down). Used for the window-feedback shift. */
void cs_camera_rotation_shift (const cs_camera *cam, double d_pan_deg,
    double d_tilt_deg, double *dx_px, double *dy_px);

#ifdef __cplusplus
}
#endif
#endif
