/* colorservo — embedded spectra and a camera model for physically plausible rendering.
 *
 * The tables are published data (CIE illuminants and daylight basis, the Sigma SD
 * Merrill sensitivities measured by NPL, ColorChecker (Ohta) and PMC reflectances),
 * embedded from ../shared/data/spectra by lib/sim/gen-spectra.py, sampled
 * 400..700 nm every 10 nm (CS_SPECTRA_N samples). No file is read at run time.
 *
 * The camera's raw response of channel c to a surface of reflectance r under light e
 * is the body term of the paper's eq. 1 (dichromatic reflection model):
 *
 *   ρ_c = Σ_λ e(λ) · r(λ) · f_c(λ)            (eq. 1, body term, k_b = 1)
 *
 * and the interface (specular) term is the same sum with r(λ) = 1. A real camera then
 * white-balances (von Kries gains fixed at a reference light, as a camera with a
 * fixed white balance does), applies a gamma of 1/2.2 and quantises to 8 bits.
 */
#ifndef COLORSERVO_SPECTRA_H
#define COLORSERVO_SPECTRA_H

#include "colorservo/common.h"

#ifdef __cplusplus
extern "C" {
#endif

#define CS_SPECTRA_N 31          /* samples per spectrum */
#define CS_SPECTRA_LAMBDA0 400.0 /* nm, first sample */
#define CS_SPECTRA_STEP 10.0     /* nm between samples */

typedef enum {
  CS_SPECTRA_ILLUMINANT = 0,  /* "A", "D50", "D65", "D75", "FL1".."FL12", "LED-B1".., */
  CS_SPECTRA_DAYLIGHT_BASIS,  /* "S0", "S1", "S2" */
  CS_SPECTRA_CAMERA,          /* "R", "G", "B" (Sigma SD Merrill) */
  CS_SPECTRA_REFLECTANCE,     /* "cc:red", "cc:orange yellow", "pmc:Caucasian", ... */
  CS_SPECTRA_N_KINDS
} cs_spectra_kind;

/* Number of embedded spectra of a kind (0 for an unknown kind). */
size_t cs_spectra_count (cs_spectra_kind kind);

/* Name of the i-th spectrum of a kind (static string), NULL when out of range. */
const char *cs_spectra_name (cs_spectra_kind kind, size_t i);

/* Copies the spectrum called `name` (exact, case-sensitive) into out[CS_SPECTRA_N].
 * Returns CS_ERR_ARG for a NULL argument or an unknown kind/name. */
cs_status cs_spectra_get (cs_spectra_kind kind, const char *name, double *out);

/* CIE daylight illuminant of correlated colour temperature cct (4000..25000 K) from
 * the daylight basis, S = S0 + M1·S1 + M2·S2 (CIE 15), normalised to 100 at 560 nm.
 * CS_ERR_ARG outside the range or for NULL out. */
cs_status cs_spectra_daylight (double cct, double *out);

/* Planckian radiator of temperature t (1000..25000 K), normalised to 100 at 560 nm. */
cs_status cs_spectra_blackbody (double t, double *out);

/* A light of colour temperature cct (1000..25000 K) as a colour-temperature sweep
 * uses it: Planckian below 3500 K, CIE daylight above 4500 K, a linear mix between
 * (so a sweep 3000 → 7500 K is continuous). Normalised to 100 at 560 nm. */
cs_status cs_spectra_cct_light (double cct, double *out);

/* Raw camera response: rgb[c] = Σ_λ e(λ)·r(λ)·f_c(λ) (eq. 1 body term) with the
 * embedded camera sensitivities; r == NULL means r(λ) = 1 (the specular term). */
void cs_spectra_camera_raw (const double *reflectance, const double *illuminant,
    double rgb[3]);

/* White-balance gains fixed at a reference light: gains[c] such that a perfect white
 * (r = 1) under `ref` gives (1, 1, 1) after gains·raw. CS_ERR_ARG for NULL or a light
 * that gives no response. */
cs_status cs_spectra_white_balance (const double *ref, double gains[3]);

/* The camera's colour-correction matrix for a reference light: the 3×3 M (row-major)
 * that maps white-balanced raw RGB to linear sRGB, fitted by least squares over the
 * 24 ColorChecker patches under `ref` (targets: CIE 1931 XYZ of each patch under `ref`,
 * white Y = 1, through the sRGB/D65 matrix), with the perfect white held fixed
 * (M·(1,1,1) = (1,1,1)), as a camera maker calibrates its colour pipeline.
 * The raw sensitivities overlap strongly (a Foveon sensor), so without it colours
 * come out washed out. CS_ERR_ARG for NULL; CS_ERR_NUMERIC if the fit is singular. */
cs_status cs_spectra_colour_matrix (const double *ref, double m[9]);

/* Camera encoding of a linear, white-balanced value v (1.0 = full scale):
 * clamp(v, 0, 1)^(1/2.2) · 255, rounded. */
uint8_t cs_spectra_encode (double v);

/* Inverse of cs_spectra_encode: (code/255)^2.2. */
double cs_spectra_decode (uint8_t code);

#ifdef __cplusplus
}
#endif
#endif /* COLORSERVO_SPECTRA_H */
