/* tests/model/calwarn.cpp — colorservo-learn's calibration warning
 * (tools/validate.h cs_calibration_warning): a flat F1 curve between two σ that are
 * not grid neighbours warns; a clear best, a tie with a neighbour only, a σ not in the
 * grid and a set without targets do not. And its pale-target warning
 * (cs_pale_warning): more than a quarter of the core pixels achromatic warns, with
 * the shares and the σ; a quarter or less, or no core pixel, does not. */
#include <cstdio>
#include <string>
#include <vector>

#include "colorservo/noise.h"
#include "../../tools/validate.h"

static int failures = 0;

static void
expect (bool ok, const char *what, const std::string &got)
{
  printf ("%s: %s%s%s\n", ok ? "ok" : "FAIL", what, got.empty () ? "" : " -> ",
      got.c_str ());
  failures += !ok;
}

/* Trials whose F1 is f1[k] over n images with a target, every image reported
 * (recall = precision = F1). */
static std::vector<cs_validation>
trials (const double f1[CS_NOISE_CAL_N], long n)
{
  std::vector<cs_validation> t (CS_NOISE_CAL_N);
  for (int k = 0; k < CS_NOISE_CAL_N; k++) {
    t[k].images = t[k].with_target = t[k].reported = n;
    t[k].correct = (long) (f1[k] * n + 0.5);
  }
  return t;
}

int
main ()
{
  /* RoboCup Bangkok's curve after a one-pixel change of the learning patches (44
   * images): σ 4 best at 0.523, σ 16 and 24 at 0.500 (rival: the smaller), se 0.075 */
  const double flat[CS_NOISE_CAL_N] = { 0.409, 0.523, 0.477, 0.432, 0.455, 0.500, 0.500,
    0.419 };
  std::string w = cs_calibration_warning (trials (flat, 44), cs_noise_cal_sigma[1]);
  expect (w.find ("uncertain noise calibration") != std::string::npos
      && w.find ("noise-sigma 4.0") != std::string::npos
      && w.find ("and 16.0") != std::string::npos, "flat curve warns, names the rival",
      w);
  /* Bordeaux's curve (84 images): σ 24 at 0.765, the next non-neighbour far below */
  const double peaked[CS_NOISE_CAL_N] = { 0.131, 0.179, 0.262, 0.131, 0.286, 0.595, 0.765,
    0.537 };
  w = cs_calibration_warning (trials (peaked, 84), cs_noise_cal_sigma[6]);
  expect (w.empty (), "clear best: no warning", w);
  /* a tie with the neighbouring σ only (the curve is flat there, the choice is not) */
  const double neigh[CS_NOISE_CAL_N] = { 0.1, 0.1, 0.1, 0.1, 0.2, 0.70, 0.72, 0.3 };
  w = cs_calibration_warning (trials (neigh, 40), cs_noise_cal_sigma[6]);
  expect (w.empty (), "tie with a neighbour only: no warning", w);
  /* the same flat curve on many images: the standard error shrinks below the gap */
  w = cs_calibration_warning (trials (flat, 4000), cs_noise_cal_sigma[1]);
  expect (w.empty (), "flat curve over 4000 images: no warning", w);
  /* a σ not in the grid, no trials, no target */
  expect (cs_calibration_warning (trials (flat, 44), 5.0).empty (),
      "sigma not in the grid", "");
  expect (cs_calibration_warning ({}, cs_noise_cal_sigma[1]).empty (), "no trials", "");
  expect (cs_calibration_warning (trials (flat, 0), cs_noise_cal_sigma[1]).empty (),
      "no image with a target", "");
  /* pale target: r4's learning images at σ 24 (42 % of the core pixels below the
   * floor, 58 % detected) */
  cs_validation v;
  v.core_pixels = 1000;
  v.core_pale = 420;
  v.core_detected = 580;
  w = cs_pale_warning (v, 24.0);
  expect (w.find ("pale target: 42 %") != std::string::npos
      && w.find ("noise-sigma 24.0") != std::string::npos
      && w.find ("58 % are detected") != std::string::npos, "pale target warns", w);
  v.core_pale = 250;
  expect (cs_pale_warning (v, 24.0).empty (), "a quarter pale: no warning", "");
  expect (cs_pale_warning (cs_validation (), 24.0).empty (), "no core pixel", "");
  return failures ? 1 : 0;
}
