/* colorservo — blob stage: morphology, components, moments, ellipse and circle fits.
 * See colorservo/blob.h for the method and the paper references. C++ (OpenCV for
 * morphology and connected components, Eigen for the small eigenproblems) behind the
 * C API of blob.h. */
#include "colorservo/blob.h"
#include "colorservo/classify.h"

#include <opencv2/imgproc.hpp>
#include <Eigen/Dense>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <new>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Rng {
  uint64_t s;
  explicit Rng (uint64_t seed) : s (seed * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL) {}
  uint64_t next () {
    /* splitmix64 */
    uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform () { return (double) (next () >> 11) * (1.0 / 9007199254740992.0); }
  int below (int n) { return (int) (next () % (uint64_t) n); }
};

/* ---- run-length masks ----------------------------------------------------------
 * A binary image as, per row, its maximal runs of foreground pixels [x0, x1) in
 * increasing x (two runs of a row never touch). row[y] .. row[y + 1] index the runs of
 * row y. Morphology and components below work on the runs only, so their cost grows
 * with the number of runs (the outline of the candidates), not with the image area. */
struct Run {
  int x0, x1;
};

struct Runs {
  std::vector<Run> r;
  std::vector<int> row;  /* H + 1 entries */
};

/* One row of a structuring element: offsets dx in [lo, hi] at row offset dy. */
struct KRow {
  int dy, lo, hi;
};

/* Dilation's merge: the next run i (up to e) of the input row an element row reads,
 * and that element row's offsets. */
struct Head {
  int i, e, lo, hi;
};

/* Per component: area, bbox, centroid and posterior mass, as
 * cv::connectedComponentsWithStats gives them plus the mass; `order` is the raster
 * index of the component's first pixel (the tie-break of equal areas). */
struct CompStat {
  long area;
  int x0, y0, x1, y1;     /* inclusive bbox */
  double sx, sy;          /* Σ x, Σ y */
  double sxx, syy, sxy;   /* Σ x², Σ y², Σ xy (step 3's shape) */
  int64_t psum;           /* Σ of the posterior bytes; mass = psum / 255 */
  long order;
};

struct Candidate {
  int label;
  int area;
  double cx, cy;
  double mass;
  long order;             /* raster index of the first pixel: tie-break of areas */
  double score;           /* how much it looks like one target (blob.h, step 3) */
};

/* Step 3's score of a component (blob.h): mean posterior × (roundness × fill)² ×
 * ln(1 + area), roundness = min(1, aspect / CS_BLOB_ROUND_ASPECT), from its second
 * moments (px², pixel extent 1/12 included). */
static double
target_score (long area, double mass, double vxx, double vyy, double vxy)
{
  vxx += 1.0 / 12;
  vyy += 1.0 / 12;
  const double tr = vxx + vyy, det = std::max (vxx * vyy - vxy * vxy, 1e-12);
  const double disc = std::sqrt (std::max (0.25 * tr * tr - det, 0.0));
  const double lmax = 0.5 * tr + disc, lmin = std::max (0.5 * tr - disc, 1e-12);
  const double aspect = std::sqrt (lmin / lmax);
  const double fill = std::min (1.0, (double) area / (4.0 * M_PI * std::sqrt (det)));
  const double q = std::min (1.0, aspect / CS_BLOB_ROUND_ASPECT) * fill;
  return mass / (double) area * q * q * std::log1p ((double) area);
}

/* Step 3's rectangle factor (blob.h): a component filling more than
 * CS_BLOB_BOX_FILL of its bounding box (sides ≥ 8 px) is a rectangle, not a disc,
 * half disc or disc cut by one straight edge (≤ 0.85): its score falls with k², k
 * from 1 at CS_BLOB_BOX_FILL to 0.1 at a full box. A component touching the support
 * on two adjacent sides (a corner piece of a larger ball) keeps its score. */
static double
box_factor (const CompStat &s, cs_rect sup)
{
  const int bw = s.x1 - s.x0 + 1, bh = s.y1 - s.y0 + 1;
  if (bw < 8 || bh < 8)
    return 1.0;
  const bool corner = (s.x0 <= sup.x || s.x1 >= sup.x + sup.width - 1)
      && (s.y0 <= sup.y || s.y1 >= sup.y + sup.height - 1);
  const double fb = (double) s.area / ((double) bw * bh);
  if (corner || fb <= CS_BLOB_BOX_FILL)
    return 1.0;
  const double k = std::max (0.1, 1.0 - (fb - CS_BLOB_BOX_FILL) / (1.0 - CS_BLOB_BOX_FILL));
  return k * k;
}

bool
circle_through (double x1, double y1, double x2, double y2, double x3, double y3,
    double *cx, double *cy, double *r)
{
  double ax = x2 - x1, ay = y2 - y1, bx = x3 - x1, by = y3 - y1;
  double d = 2.0 * (ax * by - ay * bx);
  if (std::fabs (d) < 1e-9)
    return false;
  double a2 = ax * ax + ay * ay, b2 = bx * bx + by * by;
  double ux = (by * a2 - ay * b2) / d;
  double uy = (ax * b2 - bx * a2) / d;
  *cx = x1 + ux;
  *cy = y1 + uy;
  *r = std::sqrt (ux * ux + uy * uy);
  return std::isfinite (*r);
}

double
circle_tol (double r)
{
  return std::max (1.0, 0.03 * r);
}


#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define CS_BLOB_AVX2 1
#include <immintrin.h>
/* For the points of xy (interleaved x, y), 4 at a time: e_i = |‖p_i − (a, b)‖ − r|,
 * *count = #{e_i < tol} and lane[k] += Σ e_i over the inliers with i ≡ k (mod 4)
 * (added in point order to what lane[] holds, so that consecutive calls on
 * consecutive blocks sum as one call would); returns how many points were done (the
 * caller does the rest). No FMA: the
 * products and sums are rounded as the scalar code rounds them. */
__attribute__ ((target ("avx2,popcnt"))) static int
residuals_avx2 (const double *xy, int n, double a, double b, double r, double tol,
    double lane[4], int *count)
{
  const __m256d va = _mm256_set1_pd (a), vb = _mm256_set1_pd (b), vr = _mm256_set1_pd (r);
  const __m256d sign = _mm256_set1_pd (-0.0), vt = _mm256_set1_pd (tol);
  __m256d acc = _mm256_loadu_pd (lane);
  int i = 0, cnt = 0;
  for (; i + 4 <= n; i += 4) {
    const __m256d p0 = _mm256_loadu_pd (xy + 2 * i);      /* x0 y0 x1 y1 */
    const __m256d p1 = _mm256_loadu_pd (xy + 2 * i + 4);  /* x2 y2 x3 y3 */
    /* x0 x2 x1 x3 / y0 y2 y1 y3, then back to point order */
    const __m256d xs = _mm256_permute4x64_pd (_mm256_unpacklo_pd (p0, p1), 0xD8);
    const __m256d ys = _mm256_permute4x64_pd (_mm256_unpackhi_pd (p0, p1), 0xD8);
    const __m256d dx = _mm256_sub_pd (xs, va), dy = _mm256_sub_pd (ys, vb);
    const __m256d d2 = _mm256_add_pd (_mm256_mul_pd (dx, dx), _mm256_mul_pd (dy, dy));
    const __m256d e = _mm256_andnot_pd (sign, _mm256_sub_pd (_mm256_sqrt_pd (d2), vr));
    const __m256d in = _mm256_cmp_pd (e, vt, _CMP_LT_OQ);
    acc = _mm256_add_pd (acc, _mm256_and_pd (in, e));
    cnt += __builtin_popcount ((unsigned) _mm256_movemask_pd (in));
  }
  _mm256_storeu_pd (lane, acc);
  *count = cnt;
  return i;
}
#endif

bool
cpu_has_avx2 ()
{
#if CS_BLOB_AVX2
  static const bool has = __builtin_cpu_supports ("avx2");
  return has;
#else
  return false;
#endif
}


} // namespace

struct cs_blob {
  cs_blob_config cfg;
  cs_blob_detail detail;
  cv::Mat bin, work, labels, stats, centroids, comp;  /* the dense path's images */
  Runs ra, rb;                  /* sparse path: the mask's runs, morphology scratch */
  std::vector<Run> s1, s2;
  std::vector<Head> heads;
  std::vector<cs_span> spans;   /* cs_blob_find_spans: the rows' spans, mask coordinates */
  Runs fill;                    /* the chosen component, holes filled (filled_rows) */
  std::vector<Run> fill_tmp, gaps;    /* filled_rows scratch: merged runs, background */
  std::vector<int> gap_row, gap_parent;   /* gaps, their rows and union-find */
  std::vector<KRow> kernel;
  std::vector<int> parent, run_label;
  std::vector<CompStat> cstats; /* per label, [0] unused */
  std::vector<Candidate> cands;
  std::vector<double> pts;
};

extern "C" {

void
cs_blob_config_default (cs_blob_config *cfg)
{
  if (!cfg)
    return;
  cfg->open_radius = 1;
  cfg->close_radius = 1;
  cfg->min_area = 20;
  cfg->max_components = 16;
  cfg->fit = CS_BLOB_FIT_BOTH;
  cfg->prefer_gate = 0.0;
  cfg->ransac_iterations = 200;
  cfg->seed = 1;
  cfg->dense = false;
}

cs_status
cs_blob_config_validate (const cs_blob_config *cfg)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (cfg->open_radius < 0 || cfg->open_radius > 32 || cfg->close_radius < 0 ||
      cfg->close_radius > 32)
    return CS_ERR_ARG;
  if (cfg->min_area < 1 || cfg->max_components < 1 || cfg->max_components > 1024)
    return CS_ERR_ARG;
  /* A C caller may store any int in the enum, but in C++ loading a value outside the
   * enumerators' bit range (0..3) is undefined: read the stored bits as an integer. */
  unsigned fit;
  static_assert (sizeof fit == sizeof cfg->fit, "cs_blob_fit is int-sized");
  std::memcpy (&fit, &cfg->fit, sizeof fit);
  if ((fit & CS_BLOB_FIT_BOTH) == 0 || (fit & ~(unsigned) CS_BLOB_FIT_BOTH) != 0)
    return CS_ERR_ARG;
  if (!std::isfinite (cfg->prefer_gate) || cfg->prefer_gate < 0.0)
    return CS_ERR_ARG;
  if (cfg->ransac_iterations < 1 || cfg->ransac_iterations > 100000)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_blob_create (const cs_blob_config *cfg, cs_blob **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = nullptr;
  cs_blob_config c;
  if (cfg)
    c = *cfg;
  else
    cs_blob_config_default (&c);
  if (cs_blob_config_validate (&c) != CS_OK)
    return CS_ERR_ARG;
  cs_blob *b = new (std::nothrow) cs_blob ();
  if (!b)
    return CS_ERR_NOMEM;
  b->cfg = c;
  b->detail = cs_blob_detail ();
  *out = b;
  return CS_OK;
}

void
cs_blob_destroy (cs_blob *blob)
{
  delete blob;
}

cs_status
cs_blob_set_config (cs_blob *blob, const cs_blob_config *cfg)
{
  if (!blob || cs_blob_config_validate (cfg) != CS_OK)
    return CS_ERR_ARG;
  blob->cfg = *cfg;
  return CS_OK;
}

void
cs_blob_get_config (const cs_blob *blob, cs_blob_config *cfg)
{
  if (blob && cfg)
    *cfg = blob->cfg;
}

int
cs_target_lighting (const uint8_t *mask, const int8_t *light, int stride, cs_rect r)
{
  if (!mask || !light || r.width <= 0 || r.height <= 0 || stride < r.x + r.width)
    return -1;
  /* key = the pixel's condition where the mask is set, else −1 (byte 255): four
   * histograms of the keys, so consecutive pixels do not wait on one counter */
  uint32_t h[4][256];
  std::memset (h, 0, sizeof h);
  for (int y = r.y; y < r.y + r.height; y++) {
    const uint8_t *m = mask + (size_t) y * stride + r.x;
    const uint8_t *l = (const uint8_t *) light + (size_t) y * stride + r.x;
    int x = 0;
#if CS_BLOB_AVX2
    const __m128i ones = _mm_set1_epi8 (-1);
    for (; x + 16 <= r.width; x += 16) {
      const __m128i k = _mm_or_si128 (_mm_loadu_si128 ((const __m128i *) (l + x)),
          _mm_cmpeq_epi8 (_mm_loadu_si128 ((const __m128i *) (m + x)),
              _mm_setzero_si128 ()));
      if (_mm_movemask_epi8 (_mm_cmpeq_epi8 (k, ones)) == 0xffff)
        continue;               /* nothing of the target here */
      const uint8_t k0 = (uint8_t) _mm_cvtsi128_si32 (k);
      if (_mm_movemask_epi8 (_mm_cmpeq_epi8 (k, _mm_set1_epi8 ((char) k0))) == 0xffff) {
        h[0][k0] += 16;         /* one condition over the 16 */
        continue;
      }
      alignas (16) uint8_t kb[16];
      _mm_store_si128 ((__m128i *) kb, k);
      for (int j = 0; j < 16; j += 4) {
        h[0][kb[j]]++;
        h[1][kb[j + 1]]++;
        h[2][kb[j + 2]]++;
        h[3][kb[j + 3]]++;
      }
    }
#endif
    for (; x < r.width; x++)
      h[x & 3][m[x] ? l[x] : 255]++;
  }
  int best = -1;
  uint32_t bc = 0;
  for (int i = 0; i < 128; i++) {   /* conditions 0..127; keys ≥ 128 are −1 … −128 */
    const uint32_t c = h[0][i] + h[1][i] + h[2][i] + h[3][i];
    if (c > bc) {
      bc = c;
      best = i;
    }
  }
  return best;
}

void
cs_blob_get_detail (const cs_blob *blob, cs_blob_detail *out)
{
  if (!out)
    return;
  if (!blob) {
    *out = cs_blob_detail ();
    return;
  }
  *out = blob->detail;
}

/* Fitzgibbon direct least squares [32], numerically stable form of Halíř & Flusser:
 * D1 = [x² xy y²], D2 = [x y 1], S1 = D1ᵀD1, S2 = D1ᵀD2, S3 = D2ᵀD2,
 * T = −S3⁻¹S2ᵀ, M = C1⁻¹(S1 + S2 T) with C1 the 4ac − b² constraint block; the
 * eigenvector a1 of M with 4 a1₀ a1₂ − a1₁² > 0 is the ellipse, a2 = T a1. */
cs_status
cs_fit_ellipse_direct (const double *xy, int n, double *cx, double *cy, double *major,
    double *minor, double *angle_deg)
{
  if (!xy || n < 5 || !cx || !cy || !major || !minor || !angle_deg)
    return CS_ERR_ARG;
  /* Normalise: zero mean, unit RMS radius. */
  double mx = 0, my = 0;
  for (int i = 0; i < n; i++) {
    if (!std::isfinite (xy[2 * i]) || !std::isfinite (xy[2 * i + 1]))
      return CS_ERR_ARG;
    mx += xy[2 * i];
    my += xy[2 * i + 1];
  }
  mx /= n;
  my /= n;
  double s = 0;
  for (int i = 0; i < n; i++) {
    double dx = xy[2 * i] - mx, dy = xy[2 * i + 1] - my;
    s += dx * dx + dy * dy;
  }
  s = std::sqrt (s / n);
  if (!(s > 1e-12))
    return CS_ERR_NUMERIC;
  Eigen::Matrix3d S1 = Eigen::Matrix3d::Zero (), S2 = Eigen::Matrix3d::Zero (),
      S3 = Eigen::Matrix3d::Zero ();
  /* S1 = Σ d1 d1ᵀ, S2 = Σ d1 d2ᵀ, S3 = Σ d2 d2ᵀ with d1 = (x², xy, y²), d2 = (x, y, 1),
   * entry by entry (the same products and sums as the outer products) */
  double a[3][3] = {}, b[3][3] = {}, c[3][3] = {};
  for (int i = 0; i < n; i++) {
    double x = (xy[2 * i] - mx) / s, y = (xy[2 * i + 1] - my) / s;
    const double d1[3] = { x * x, x * y, y * y }, d2[3] = { x, y, 1.0 };
    for (int r = 0; r < 3; r++)
      for (int q = 0; q < 3; q++) {
        a[r][q] += d1[r] * d1[q];
        b[r][q] += d1[r] * d2[q];
        c[r][q] += d2[r] * d2[q];
      }
  }
  for (int r = 0; r < 3; r++)
    for (int q = 0; q < 3; q++) {
      S1 (r, q) = a[r][q];
      S2 (r, q) = b[r][q];
      S3 (r, q) = c[r][q];
    }
  Eigen::FullPivLU<Eigen::Matrix3d> lu (S3);
  if (!lu.isInvertible ())
    return CS_ERR_NUMERIC;
  Eigen::Matrix3d T = -lu.inverse () * S2.transpose ();
  Eigen::Matrix3d M = S1 + S2 * T;
  Eigen::Matrix3d Mc;
  Mc.row (0) = M.row (2) / 2.0;
  Mc.row (1) = -M.row (1);
  Mc.row (2) = M.row (0) / 2.0;
  Eigen::EigenSolver<Eigen::Matrix3d> es (Mc);
  if (es.info () != Eigen::Success)
    return CS_ERR_NUMERIC;
  int best = -1;
  double best_cond = 0;
  for (int k = 0; k < 3; k++) {
    Eigen::Vector3d v = es.eigenvectors ().col (k).real ();
    double cond = 4.0 * v (0) * v (2) - v (1) * v (1);
    if (cond > best_cond) {
      best_cond = cond;
      best = k;
    }
  }
  if (best < 0)
    return CS_ERR_NUMERIC;
  Eigen::Vector3d a1 = es.eigenvectors ().col (best).real ();
  Eigen::Vector3d a2 = T * a1;
  double A = a1 (0), B = a1 (1), C = a1 (2), D = a2 (0), E = a2 (1), F = a2 (2);
  double den = B * B - 4.0 * A * C;
  if (!(den < 0))
    return CS_ERR_NUMERIC;
  double x0 = (2.0 * C * D - B * E) / den;
  double y0 = (2.0 * A * E - B * D) / den;
  double F0 = A * x0 * x0 + B * x0 * y0 + C * y0 * y0 + D * x0 + E * y0 + F;
  Eigen::Matrix2d Q;
  Q << A, B / 2.0, B / 2.0, C;
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> qs (Q);
  double l0 = qs.eigenvalues () (0), l1 = qs.eigenvalues () (1);
  double ax0 = -F0 / l0, ax1 = -F0 / l1;
  if (!(ax0 > 0) || !(ax1 > 0))
    return CS_ERR_NUMERIC;
  /* Larger semi-axis belongs to the smaller |eigenvalue|. */
  double r0 = std::sqrt (ax0), r1 = std::sqrt (ax1);
  Eigen::Vector2d vmaj = r0 >= r1 ? qs.eigenvectors ().col (0) : qs.eigenvectors ().col (1);
  double amaj = std::max (r0, r1), amin = std::min (r0, r1);
  double ang = std::atan2 (vmaj (1), vmaj (0)) * 180.0 / kPi;
  while (ang <= -90.0)
    ang += 180.0;
  while (ang > 90.0)
    ang -= 180.0;
  *cx = x0 * s + mx;
  *cy = y0 * s + my;
  *major = amaj * s;
  *minor = amin * s;
  *angle_deg = ang;
  if (!std::isfinite (*cx) || !std::isfinite (*cy) || !std::isfinite (*major))
    return CS_ERR_NUMERIC;
  return CS_OK;
}

/* Kåsa: minimise Σ (x² + y² + D x + E y + F)², linear in (D, E, F). */
cs_status
cs_fit_circle_kasa (const double *xy, int n, double *cx, double *cy, double *r)
{
  if (!xy || n < 3 || !cx || !cy || !r)
    return CS_ERR_ARG;
  double mx = 0, my = 0;
  for (int i = 0; i < n; i++) {
    mx += xy[2 * i];
    my += xy[2 * i + 1];
  }
  mx /= n;
  my /= n;
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero ();
  Eigen::Vector3d b = Eigen::Vector3d::Zero ();
  for (int i = 0; i < n; i++) {
    double x = xy[2 * i] - mx, y = xy[2 * i + 1] - my;
    Eigen::Vector3d row (x, y, 1.0);
    N += row * row.transpose ();
    b -= row * (x * x + y * y);
  }
  Eigen::FullPivLU<Eigen::Matrix3d> lu (N);
  if (!lu.isInvertible ())
    return CS_ERR_NUMERIC;
  Eigen::Vector3d p = lu.solve (b);
  double a = -p (0) / 2.0, c = -p (1) / 2.0;
  double r2 = a * a + c * c - p (2);
  if (!(r2 > 0) || !std::isfinite (r2))
    return CS_ERR_NUMERIC;
  *cx = a + mx;
  *cy = c + my;
  *r = std::sqrt (r2);
  return CS_OK;
}

cs_status
cs_fit_circle_robust (const double *xy, int n, int iterations, unsigned seed, double *cx,
    double *cy, double *r, double *inlier_ratio, double *rms)
{
  if (!xy || n < 3 || iterations < 1 || !cx || !cy || !r)
    return CS_ERR_ARG;
  double minx = xy[0], maxx = xy[0], miny = xy[1], maxy = xy[1];
  for (int i = 0; i < n; i++) {
    if (!std::isfinite (xy[2 * i]) || !std::isfinite (xy[2 * i + 1]))
      return CS_ERR_ARG;
    minx = std::min (minx, xy[2 * i]);
    maxx = std::max (maxx, xy[2 * i]);
    miny = std::min (miny, xy[2 * i + 1]);
    maxy = std::max (maxy, xy[2 * i + 1]);
  }
  /* Circles much larger than the point spread are collinear-ish triples: reject. */
  double extent = std::max (maxx - minx, maxy - miny);
  double rmax = 4.0 * extent + 1.0;

  /* Score of a circle: inliers within circle_tol and their summed residual (the
   * tie-break of equal counts), 4 at a time where the CPU has AVX2: lane k sums the
   * points i ≡ k (mod 4), then the lanes are added; the scalar path sums in the
   * same order, so both give the same values. CS_NO_AVX2 set (any value): the
   * scalar path (as for the classifier, colorservo/classify.h). */
  const bool vec = cpu_has_avx2 () && !std::getenv ("CS_NO_AVX2");
  /* A hypothesis that cannot reach `need` inliers any more (its count so far plus
   * every point not yet scored is below it) would lose against the best: it is
   * left unscored (−1). The points go in blocks of SCORE_BLOCK, the lanes carried
   * over, so a hypothesis scored to the end gets the sums one pass would give. */
  const int SCORE_BLOCK = 256;
  auto score = [&] (double a, double b, double rr, double *sum, int need) {
    const double tol = circle_tol (rr);
    const int n4 = n & ~3;
    int cnt = 0;
    double lane[4] = { 0, 0, 0, 0 };
    for (int c0 = 0; c0 < n4; c0 += SCORE_BLOCK) {
      const int c1 = std::min (n4, c0 + SCORE_BLOCK);
#if CS_BLOB_AVX2
      if (vec) {
        int c = 0;
        residuals_avx2 (xy + 2 * c0, c1 - c0, a, b, rr, tol, lane, &c);
        cnt += c;
      } else
#endif
      {
        for (int i0 = c0; i0 < c1; i0 += 4)
          for (int k = 0; k < 4; k++) {
            const int i = i0 + k;
            double dx = xy[2 * i] - a, dy = xy[2 * i + 1] - b;
            const double e = std::fabs (std::sqrt (dx * dx + dy * dy) - rr);
            cnt += e < tol;
            lane[k] += e < tol ? e : 0.0;
          }
      }
      if (cnt + (n - c1) < need)
        return -1;
    }
    double acc = (lane[0] + lane[1]) + (lane[2] + lane[3]);
    for (int i = n4; i < n; i++) {
      double dx = xy[2 * i] - a, dy = xy[2 * i + 1] - b;
      const double e = std::fabs (std::sqrt (dx * dx + dy * dy) - rr);
      cnt += e < tol;
      acc += e < tol ? e : 0.0;
    }
    *sum = acc;
    return cnt;
  };

  double ba = 0, bb = 0, br = 0, bsum = 0;
  int bcnt = -1;
  {
    double a, b, rr;
    if (cs_fit_circle_kasa (xy, n, &a, &b, &rr) == CS_OK && rr < rmax) {
      bcnt = score (a, b, rr, &bsum, -1);
      ba = a;
      bb = b;
      br = rr;
    }
  }
  /* From CS_FIT_CIRCLE_ADAPT_POINTS points on, RANSAC stops once the best circle's
   * inlier share w makes a better triple unlikely to be missed: after
   * N = ⌈log(1 − CS_FIT_CIRCLE_ADAPT_P) / log(1 − w³)⌉ triples, at least
   * CS_FIT_CIRCLE_ADAPT_MIN (blob.h) */
  const bool adapt = n >= CS_FIT_CIRCLE_ADAPT_POINTS;
  int budget = iterations;
  auto rebudget = [&] () {
    if (!adapt || bcnt <= 0)
      return;
    const double w = (double) bcnt / n, w3 = w * w * w;
    const double need = w3 >= 1.0 ? 1.0
        : std::ceil (std::log (1.0 - CS_FIT_CIRCLE_ADAPT_P) / std::log (1.0 - w3));
    budget = (int) std::min ((double) iterations,
        std::max ((double) CS_FIT_CIRCLE_ADAPT_MIN, need));
  };
  rebudget ();
  Rng rng (seed);
  for (int it = 0; it < budget; it++) {
    int i = rng.below (n), j = rng.below (n), k = rng.below (n);
    if (i == j || j == k || i == k)
      continue;
    double a, b, rr;
    if (!circle_through (xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1], xy[2 * k],
            xy[2 * k + 1], &a, &b, &rr) || rr > rmax || rr < 0.5)
      continue;
    double sum = 0;
    int cnt = score (a, b, rr, &sum, bcnt);
    if (cnt > bcnt || (cnt == bcnt && sum < bsum)) {
      bcnt = cnt;
      bsum = sum;
      ba = a;
      bb = b;
      br = rr;
      rebudget ();
    }
  }
  if (bcnt < 3)
    return CS_ERR_NUMERIC;

  /* Trimmed geometric refinement: Gauss–Newton on Σ (‖p_i − c‖ − r)² over inliers. */
  double a = ba, b = bb, rr = br;
  int inl = 0;
  double ssq = 0;
  for (int iter = 0; iter < 20; iter++) {
    double tol = circle_tol (rr);
    /* JᵀJ and Jᵀr entry by entry (the products J_j·J_k and their sums in point
     * order, as the 3×3 outer products would give them) */
    double j00 = 0, j01 = 0, j02 = 0, j11 = 0, j12 = 0, j22 = 0, r0 = 0, r1 = 0, r2 = 0;
    inl = 0;
    ssq = 0;
    for (int i = 0; i < n; i++) {
      double dx = xy[2 * i] - a, dy = xy[2 * i + 1] - b;
      double d = std::sqrt (dx * dx + dy * dy);
      double e = d - rr;
      if (std::fabs (e) >= tol || d < 1e-9)
        continue;
      const double J0 = -dx / d, J1 = -dy / d, J2 = -1.0;
      j00 += J0 * J0;
      j01 += J0 * J1;
      j02 += J0 * J2;
      j11 += J1 * J1;
      j12 += J1 * J2;
      j22 += J2 * J2;
      r0 += J0 * e;
      r1 += J1 * e;
      r2 += J2 * e;
      ssq += e * e;
      inl++;
    }
    Eigen::Matrix3d JtJ;
    JtJ << j00, j01, j02, j01, j11, j12, j02, j12, j22;
    const Eigen::Vector3d Jtr (r0, r1, r2);
    if (inl < 3)
      return CS_ERR_NUMERIC;
    Eigen::Vector3d step = JtJ.ldlt ().solve (-Jtr);
    if (!step.allFinite ())
      break;
    a += step (0);
    b += step (1);
    rr += step (2);
    if (step.norm () < 1e-6)
      break;
  }
  if (!(rr > 0) || !std::isfinite (a) || !std::isfinite (b))
    return CS_ERR_NUMERIC;
  *cx = a;
  *cy = b;
  *r = rr;
  if (inlier_ratio)
    *inlier_ratio = (double) inl / n;
  if (rms)
    *rms = std::sqrt (ssq / std::max (inl, 1));
  return CS_OK;
}

} // extern "C"

namespace {

/* Σ p[0 .. n): the posterior mass of one run (16 bytes a step with SSE2's sum of
 * absolute differences against 0 on x86-64; exact either way). */
inline int64_t
byte_sum (const uint8_t *p, int n)
{
  int64_t acc = 0;
  int i = 0;
#if CS_BLOB_AVX2
  __m128i s = _mm_setzero_si128 ();
  for (; i + 16 <= n; i += 16)
    s = _mm_add_epi64 (s, _mm_sad_epu8 (_mm_loadu_si128 ((const __m128i *) (p + i)),
            _mm_setzero_si128 ()));
  acc = _mm_cvtsi128_si64 (s) + _mm_cvtsi128_si64 (_mm_unpackhi_epi64 (s, s));
#endif
  for (; i < n; i++)
    acc += p[i];
  return acc;
}

inline bool
has_zero_byte (uint64_t v)
{
  return ((v - 0x0101010101010101ULL) & ~v & 0x8080808080808080ULL) != 0;
}

/* Whether pixels x .. x + 7 of a row of the filled component image (128 outside,
 * anything else inside) have no crack edge: all outside, or none of them and none
 * of their 4-neighbours (rp[x − 1 .. x + 8], up and dn[x .. x + 7]) outside. */
inline bool
quiet8 (const uint8_t *rp, const uint8_t *up, const uint8_t *dn, int x)
{
  const uint64_t k128 = 0x8080808080808080ULL;
  uint64_t c, l, r, u, d;
  std::memcpy (&c, rp + x, 8);
  if (c == k128)
    return true;
  std::memcpy (&l, rp + x - 1, 8);
  std::memcpy (&r, rp + x + 1, 8);
  std::memcpy (&u, up + x, 8);
  std::memcpy (&d, dn + x, 8);
  return !has_zero_byte (c ^ k128) && !has_zero_byte (l ^ k128) &&
      !has_zero_byte (r ^ k128) && !has_zero_byte (u ^ k128) && !has_zero_byte (d ^ k128);
}

/* The runs of the non-zero bytes of a W×H mask (row pitch stride) inside sup and,
 * with spans, inside spans[y] of each row y (mask coordinates; the rest is taken as
 * zero and not read). Zero bytes are skipped 64 at a time, foreground 16 at a time
 * (SSE2; elsewhere 32 and 8). */
void
runs_from_mask (const uint8_t *mask, int stride, int H, cs_rect sup, const cs_span *spans,
    Runs &out)
{
  out.r.clear ();
  out.row.resize ((size_t) H + 1);
  for (int y = 0; y < H; y++) {
    out.row[y] = (int) out.r.size ();
    if (y < sup.y || y >= sup.y + sup.height)
      continue;
    const uint8_t *m = mask + (size_t) y * stride;
    int x = sup.x, xe = sup.x + sup.width;
    if (spans) {
      x = std::max (x, spans[y].x0);
      xe = std::min (xe, spans[y].x1);
    }
    while (x < xe) {
#if CS_BLOB_AVX2
      /* SSE2: 64 zero bytes a step, then the first non-zero one of 16 */
      const __m128i z = _mm_setzero_si128 ();
      while (x + 64 <= xe) {
        const __m128i o = _mm_or_si128 (_mm_or_si128 (_mm_loadu_si128 ((const __m128i *)
                    (m + x)), _mm_loadu_si128 ((const __m128i *) (m + x + 16))),
            _mm_or_si128 (_mm_loadu_si128 ((const __m128i *) (m + x + 32)),
                _mm_loadu_si128 ((const __m128i *) (m + x + 48))));
        if (_mm_movemask_epi8 (_mm_cmpeq_epi8 (o, z)) != 0xffff)
          break;
        x += 64;
      }
      while (x + 16 <= xe) {
        const int nz = ~_mm_movemask_epi8 (_mm_cmpeq_epi8 (_mm_loadu_si128 (
                    (const __m128i *) (m + x)), z)) & 0xffff;
        if (nz) {
          x += __builtin_ctz ((unsigned) nz);
          break;
        }
        x += 16;
      }
#else
      while (x + 32 <= xe) {
        uint64_t a, b, c, d;
        std::memcpy (&a, m + x, 8);
        std::memcpy (&b, m + x + 8, 8);
        std::memcpy (&c, m + x + 16, 8);
        std::memcpy (&d, m + x + 24, 8);
        if (a | b | c | d)
          break;
        x += 32;
      }
#endif
      while (x < xe && !m[x])
        x++;
      if (x >= xe)
        break;
      const int x0 = x;
#if CS_BLOB_AVX2
      while (x + 16 <= xe) {
        const int zb = _mm_movemask_epi8 (_mm_cmpeq_epi8 (_mm_loadu_si128 (
                    (const __m128i *) (m + x)), z));
        if (zb) {
          x += __builtin_ctz ((unsigned) zb);
          break;
        }
        x += 16;
      }
#else
      while (x + 8 <= xe) {
        uint64_t v;
        std::memcpy (&v, m + x, 8);
        if (has_zero_byte (v))
          break;
        x += 8;
      }
#endif
      while (x < xe && m[x])
        x++;
      out.r.push_back (Run { x0, x });
    }
  }
  out.row[H] = (int) out.r.size ();
}

/* The rows of cv::getStructuringElement (MORPH_ELLIPSE, 2r+1): each row of that
 * element is one interval (empty rows are left out). */
void
disc_rows (int r, std::vector<KRow> &k)
{
  k.clear ();
  cv::Mat e = cv::getStructuringElement (cv::MORPH_ELLIPSE, cv::Size (2 * r + 1, 2 * r + 1));
  for (int i = 0; i < e.rows; i++) {
    const uint8_t *p = e.ptr<uint8_t> (i);
    int lo = -1, hi = -1;
    for (int j = 0; j < e.cols; j++)
      if (p[j]) {
        if (lo < 0)
          lo = j;
        hi = j;
      }
    if (lo >= 0)
      k.push_back (KRow { i - r, lo - r, hi - r });
  }
}

/* The first and last rows of in that hold a run (*y0 > *y1 when none does). */
void
row_extent (const Runs &in, int H, int *y0, int *y1)
{
  *y0 = 0;
  *y1 = H - 1;
  while (*y0 < H && in.row[*y0] == in.row[*y0 + 1])
    ++*y0;
  while (*y1 >= *y0 && in.row[*y1] == in.row[*y1 + 1])
    --*y1;
}

/* Erosion as cv::erode with its default border (outside the image counts as
 * foreground): x is kept in row y iff for every element row (dy, lo, hi) with y + dy
 * inside the image, [x + lo, x + hi] ∩ [0, W) lies in one run of row y + dy. */
void
erode_runs (const Runs &in, const std::vector<KRow> &k, int W, int H, Runs &out,
    std::vector<Run> &a, std::vector<Run> &b)
{
  out.r.clear ();
  out.row.resize ((size_t) H + 1);
  /* a row of the result lies in a row of the input (the element holds dy = 0) */
  int ya, yb;
  row_extent (in, H, &ya, &yb);
  for (int y = 0; y < H; y++) {
    out.row[y] = (int) out.r.size ();
    if (y < ya || y > yb)
      continue;
    bool empty = false, first = true;
    for (const KRow &kr : k) {
      const int yy = y + kr.dy;
      if (yy < 0 || yy >= H)
        continue;
      if (in.row[yy] == in.row[yy + 1]) {
        empty = true;
        break;
      }
    }
    if (empty)
      continue;
    for (const KRow &kr : k) {
      const int yy = y + kr.dy;
      if (yy < 0 || yy >= H)
        continue;
      /* the row's runs eroded horizontally */
      b.clear ();
      for (int i = in.row[yy]; i < in.row[yy + 1]; i++) {
        const Run &q = in.r[i];
        const int x0 = q.x0 == 0 ? 0 : q.x0 - kr.lo;
        const int x1 = q.x1 == W ? W : q.x1 - kr.hi;
        if (x0 < x1)
          b.push_back (Run { x0, x1 });
      }
      if (first) {
        a.swap (b);
        first = false;
      } else {
        /* a ∩= b */
        std::vector<Run> &c = out.r;  /* scratch at the end of out */
        const size_t base = c.size ();
        size_t i = 0, j = 0;
        while (i < a.size () && j < b.size ()) {
          const int lo = std::max (a[i].x0, b[j].x0), hi = std::min (a[i].x1, b[j].x1);
          if (lo < hi)
            c.push_back (Run { lo, hi });
          if (a[i].x1 < b[j].x1)
            i++;
          else
            j++;
        }
        a.assign (c.begin () + (std::ptrdiff_t) base, c.end ());
        c.resize (base);
      }
      if (a.empty ())
        break;
    }
    out.r.insert (out.r.end (), a.begin (), a.end ());
  }
  out.row[H] = (int) out.r.size ();
}

/* Dilation as cv::dilate with its default border (outside is background): x is in
 * row y iff some element row (dy, lo, hi) has a foreground pixel of row y + dy in
 * [x + lo, x + hi]. Each element row's runs, shifted, stay in order, so the union of
 * a row is a merge of those lists (no sort). */
void
dilate_runs (const Runs &in, const std::vector<KRow> &k, int W, int H, Runs &out,
    std::vector<Head> &h)
{
  out.r.clear ();
  out.row.resize ((size_t) H + 1);
  /* the rows an input row can reach */
  int ya, yb, dlo = 0, dhi = 0;
  row_extent (in, H, &ya, &yb);
  for (const KRow &kr : k) {
    dlo = std::min (dlo, kr.dy);
    dhi = std::max (dhi, kr.dy);
  }
  for (int y = 0; y < H; y++) {
    out.row[y] = (int) out.r.size ();
    if (y < ya - dhi || y > yb - dlo)
      continue;
    h.clear ();
    for (const KRow &kr : k) {
      const int yy = y + kr.dy;
      if (yy >= 0 && yy < H && in.row[yy] < in.row[yy + 1])
        h.push_back (Head { in.row[yy], in.row[yy + 1], kr.lo, kr.hi });
    }
    if (h.empty ())
      continue;
    Run cur { -1, -1 };
    for (;;) {
      /* the head whose shifted run starts first */
      int best = -1, bx = 0;
      for (int j = 0; j < (int) h.size (); j++) {
        if (h[j].i == h[j].e)
          continue;
        const int x = std::max (0, in.r[h[j].i].x0 - h[j].hi);
        if (best < 0 || x < bx) {
          best = j;
          bx = x;
        }
      }
      if (best < 0)
        break;
      const Run q { bx, std::min (W, in.r[h[best].i].x1 - h[best].lo) };
      h[best].i++;
      if (cur.x1 >= 0 && q.x0 <= cur.x1) {
        cur.x1 = std::max (cur.x1, q.x1);
      } else {
        if (cur.x1 >= 0)
          out.r.push_back (cur);
        cur = q;
      }
    }
    out.r.push_back (cur);
  }
  out.row[H] = (int) out.r.size ();
}

/* The crack-edge points of a filled component image (128 outside, anything else
 * inside, one pixel of outside around it), pixel (x, y) of the image at frame
 * (x + ox, y + oy): in raster order, per pixel left, right, up, down. */
void
outline_of_image (const cv::Mat &comp, double ox, double oy, std::vector<double> &pts)
{
  const int cw = comp.cols, ch = comp.rows;
  for (int y = 1; y < ch - 1; y++) {
    const uint8_t *rp = comp.ptr<uint8_t> (y);
    const uint8_t *up = comp.ptr<uint8_t> (y - 1);
    const uint8_t *dn = comp.ptr<uint8_t> (y + 1);
    for (int x = 1; x < cw - 1; x++) {
      if (x + 9 <= cw && quiet8 (rp, up, dn, x)) {
        x += 7;                 /* pixels x .. x + 7 contribute no crack edge */
        continue;
      }
      if (rp[x] == 128)
        continue;
      double px = x + ox, py = y + oy;
      if (rp[x - 1] == 128) {
        pts.push_back (px - 0.5);
        pts.push_back (py);
      }
      if (rp[x + 1] == 128) {
        pts.push_back (px + 0.5);
        pts.push_back (py);
      }
      if (up[x] == 128) {
        pts.push_back (px);
        pts.push_back (py - 0.5);
      }
      if (dn[x] == 128) {
        pts.push_back (px);
        pts.push_back (py + 0.5);
      }
    }
  }
}

/* Whether x lies in one of the runs [r[*i], r[e]) of a row, the runs rising and x not
 * falling between calls (*i moves on past the runs left of x). */
inline bool
covers (const std::vector<Run> &r, int *i, int e, int x)
{
  while (*i < e && r[*i].x1 <= x)
    (*i)++;
  return *i < e && r[*i].x0 <= x;
}

/* The crack-edge points of a filled piece (F: its runs, row j of it in frame row
 * y0 + j; mask columns, frame column = mask column + x_off): in raster order of their
 * pixels, and per pixel left, right, up, down, as step 5's scan of the flood-filled
 * image gives them. A pixel has an edge where its neighbour is outside: left at a
 * run's start, right at its end (the runs of a filled row are maximal), up where row
 * j − 1 does not cover it, down likewise for row j + 1. */
void
outline_of_filled (const Runs &F, int x_off, int y0, std::vector<double> &pts)
{
  const int n = (int) F.row.size () - 1;
  for (int j = 0; j < n; j++) {
    const int ue = j > 0 ? F.row[j] : 0, de = j + 1 < n ? F.row[j + 2] : 0;
    int ui = j > 0 ? F.row[j - 1] : 0, di = j + 1 < n ? F.row[j + 1] : 0;
    const double py = y0 + j;
    for (int k = F.row[j]; k < F.row[j + 1]; k++) {
      const int a = F.r[k].x0, b = F.r[k].x1;
      for (int x = a; x < b; x++) {
        const bool up = !covers (F.r, &ui, ue, x), dn = !covers (F.r, &di, de, x);
        if (!up && !dn && x != a && x != b - 1) {
          /* inside both neighbours: jump to the next pixel with an edge */
          int nx = b - 1;
          if (ui < ue)
            nx = std::min (nx, F.r[ui].x1);
          if (di < de)
            nx = std::min (nx, F.r[di].x1);
          x = std::max (x, nx - 1);
          continue;
        }
        const double px = x + x_off;
        if (x == a) {
          pts.push_back (px - 0.5);
          pts.push_back (py);
        }
        if (x == b - 1) {
          pts.push_back (px + 0.5);
          pts.push_back (py);
        }
        if (up) {
          pts.push_back (px);
          pts.push_back (py - 0.5);
        }
        if (dn) {
          pts.push_back (px);
          pts.push_back (py + 0.5);
        }
      }
    }
  }
}

int
uf_find (std::vector<int> &parent, int i)
{
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

} // namespace

/* 1–2 on runs: morphology, 8-connected components and their statistics. The labels
 * are 1.. in raster order of the components' first pixels; run_label[i] is the label
 * of run i of blob->ra (the final runs). */
static void
components_sparse (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    int W, int H, cs_rect sup, const cs_span *spans)
{
  const cs_blob_config &cfg = blob->cfg;
  runs_from_mask (mask, stride, H, sup, spans, blob->ra);
  if (cfg.open_radius > 0 && !blob->ra.r.empty ()) {
    disc_rows (cfg.open_radius, blob->kernel);
    erode_runs (blob->ra, blob->kernel, W, H, blob->rb, blob->s1, blob->s2);
    dilate_runs (blob->rb, blob->kernel, W, H, blob->ra, blob->heads);
  }
  if (cfg.close_radius > 0 && !blob->ra.r.empty ()) {
    disc_rows (cfg.close_radius, blob->kernel);
    dilate_runs (blob->ra, blob->kernel, W, H, blob->rb, blob->heads);
    erode_runs (blob->rb, blob->kernel, W, H, blob->ra, blob->s1, blob->s2);
  }
  const Runs &R = blob->ra;
  const int n = (int) R.r.size ();
  std::vector<int> &parent = blob->parent;
  parent.resize (n);
  for (int i = 0; i < n; i++)
    parent[i] = i;
  for (int y = 1; y < H; y++) {
    int j = R.row[y - 1];
    const int je = R.row[y];
    for (int i = R.row[y]; i < R.row[y + 1]; i++) {
      const Run &q = R.r[i];
      /* 8-connected: previous-row run [c, d) touches [a, b) iff c <= b and a <= d */
      while (j < je && R.r[j].x1 < q.x0)
        j++;
      for (int k = j; k < je && R.r[k].x0 <= q.x1; k++) {
        int ra = uf_find (parent, i), rb = uf_find (parent, k);
        if (ra != rb) {
          if (ra < rb)
            parent[rb] = ra;
          else
            parent[ra] = rb;
        }
      }
    }
  }
  std::vector<int> &lab = blob->run_label;
  lab.assign (n, 0);
  std::vector<CompStat> &cs = blob->cstats;
  cs.assign (1, CompStat ());  /* label 0: background */
  for (int y = 0; y < H; y++) {
    const uint8_t *p = prob ? prob + (size_t) y * stride : nullptr;
    for (int i = R.row[y]; i < R.row[y + 1]; i++) {
      const int root = uf_find (parent, i);
      int L = lab[root];
      if (L == 0) {
        L = lab[root] = (int) cs.size ();
        CompStat c;
        c.area = 0;
        c.x0 = R.r[i].x0;
        c.x1 = R.r[i].x1 - 1;
        c.y0 = c.y1 = y;
        c.sx = c.sy = 0;
        c.sxx = c.syy = c.sxy = 0;
        c.psum = 0;
        c.order = (long) y * W + R.r[i].x0;
        cs.push_back (c);
      }
      lab[i] = L;
      CompStat &c = cs[L];
      const Run &q = R.r[i];
      const long len = q.x1 - q.x0;
      c.area += len;
      c.x0 = std::min (c.x0, q.x0);
      c.x1 = std::max (c.x1, q.x1 - 1);
      c.y1 = y;
      const double rx = (double) (((long) q.x0 + q.x1 - 1) * len / 2);
      c.sx += rx;
      c.sy += (double) ((long) y * len);
      /* Σ x² over [x0, x1): S(x1 − 1) − S(x0 − 1), S(k) = k(k+1)(2k+1)/6 */
      const long a = q.x0 - 1, b = q.x1 - 1;
      c.sxx += (double) (b * (b + 1) * (2 * b + 1) / 6 - a * (a + 1) * (2 * a + 1) / 6);
      c.syy += (double) ((long) y * y * len);
      c.sxy += (double) y * rx;
      if (p)
        c.psum += byte_sum (p + q.x0, q.x1 - q.x0);
    }
  }
}

/* gaps' union-find (path halving) */
inline int
gap_root (std::vector<int> &p, int i)
{
  while (p[i] != i)
    i = p[i] = p[p[i]];
  return i;
}

/* blob->fill: component L of blob->ra (rows by .. by + bh − 1, columns bx .. bx + bw
 * − 1) filled: its runs and its holes, the background between them not 4-connected
 * to the outside of its bbox (what cv::floodFill of the padded image from its corner,
 * 4-connected, leaves unflooded), merged into maximal runs per row. */
void
filled_rows (cs_blob *blob, int L, int bx, int by, int bw, int bh)
{
  const Runs &R = blob->ra;
  Runs &F = blob->fill;
  F.r.clear ();
  F.row.resize ((size_t) bh + 1);
  bool several = false;
  for (int j = 0; j < bh; j++) {
    F.row[j] = (int) F.r.size ();
    for (int i = R.row[by + j]; i < R.row[by + j + 1]; i++)
      if (blob->run_label[i] == L)
        F.r.push_back (R.r[i]);
    several = several || (int) F.r.size () - F.row[j] > 1;
  }
  F.row[bh] = (int) F.r.size ();
  if (!several)
    return;                     /* one run a row: no hole */
  /* every row's background gaps in the bbox; a gap at the bbox's side or in its first
   * or last row touches the padding: joined to the outside, node `out` */
  std::vector<Run> &g = blob->gaps;
  std::vector<int> &go = blob->gap_row, &gp = blob->gap_parent;
  g.clear ();
  go.resize ((size_t) bh + 1);
  for (int j = 0; j < bh; j++) {
    go[j] = (int) g.size ();
    int x = bx;
    for (int k = F.row[j]; k < F.row[j + 1]; k++) {
      if (F.r[k].x0 > x)
        g.push_back (Run { x, F.r[k].x0 });
      x = F.r[k].x1;
    }
    if (x < bx + bw)
      g.push_back (Run { x, bx + bw });
  }
  go[bh] = (int) g.size ();
  const int out = (int) g.size ();
  gp.resize ((size_t) out + 1);
  for (int i = 0; i <= out; i++)
    gp[i] = i;
  auto join = [&gp] (int a, int b) {
    a = gap_root (gp, a);
    b = gap_root (gp, b);
    gp[std::min (a, b)] = std::max (a, b);
  };
  for (int j = 0; j < bh; j++)
    for (int i = go[j]; i < go[j + 1]; i++)
      if (j == 0 || j == bh - 1 || g[i].x0 == bx || g[i].x1 == bx + bw)
        join (i, out);
  /* 4-connected: gaps of adjacent rows that share a column */
  for (int j = 0; j + 1 < bh; j++) {
    int k = go[j + 1];
    for (int i = go[j]; i < go[j + 1]; i++) {
      while (k < go[j + 2] && g[k].x1 <= g[i].x0)
        k++;
      for (int q = k; q < go[j + 2] && g[q].x0 < g[i].x1; q++)
        join (i, q);
    }
  }
  /* the runs merged across their holes; the gap before run k > first of row j is
   * that row's gap number lead + (k − first) − 1 (lead: a gap at the bbox's left) */
  const int root_out = gap_root (gp, out);
  std::vector<Run> &merged = blob->fill_tmp;
  merged.clear ();
  for (int j = 0; j < bh; j++) {
    const int first = F.row[j], lead = F.r[first].x0 > bx ? 1 : 0;
    F.row[j] = (int) merged.size ();
    merged.push_back (F.r[first]);
    for (int k = first + 1; k < F.row[j + 1]; k++) {
      if (gap_root (gp, go[j] + lead + (k - first) - 1) != root_out)
        merged.back ().x1 = F.r[k].x1;   /* a hole: inside */
      else
        merged.push_back (F.r[k]);
    }
  }
  F.row[bh] = (int) merged.size ();
  F.r.swap (merged);
}

/* The same with OpenCV over the whole roi (the reference path, cfg.dense). */
static void
components_dense (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    int W, int H, cs_rect sup, const cs_span *spans)
{
  const cs_blob_config &cfg = blob->cfg;
  blob->bin.create (H, W, CV_8UC1);
  blob->bin.setTo (0);
  for (int y = sup.y; y < sup.y + sup.height; y++) {
    const uint8_t *src = mask + (size_t) y * stride;
    uint8_t *dst = blob->bin.ptr<uint8_t> (y);
    const int xa = spans ? std::max (sup.x, spans[y].x0) : sup.x;
    const int xe = spans ? std::min (sup.x + sup.width, spans[y].x1) : sup.x + sup.width;
    for (int x = xa; x < xe; x++)
      dst[x] = src[x] ? 255 : 0;
  }
  if (cfg.open_radius > 0) {
    cv::Mat k = cv::getStructuringElement (cv::MORPH_ELLIPSE,
        cv::Size (2 * cfg.open_radius + 1, 2 * cfg.open_radius + 1));
    cv::morphologyEx (blob->bin, blob->work, cv::MORPH_OPEN, k);
    std::swap (blob->bin, blob->work);
  }
  if (cfg.close_radius > 0) {
    cv::Mat k = cv::getStructuringElement (cv::MORPH_ELLIPSE,
        cv::Size (2 * cfg.close_radius + 1, 2 * cfg.close_radius + 1));
    cv::morphologyEx (blob->bin, blob->work, cv::MORPH_CLOSE, k);
    std::swap (blob->bin, blob->work);
  }
  int nl = cv::connectedComponentsWithStats (blob->bin, blob->labels, blob->stats,
      blob->centroids, 8, CV_32S);
  std::vector<CompStat> &cs = blob->cstats;
  cs.assign (nl, CompStat ());
  for (int l = 1; l < nl; l++) {
    CompStat &c = cs[l];
    c.area = blob->stats.at<int> (l, cv::CC_STAT_AREA);
    c.x0 = blob->stats.at<int> (l, cv::CC_STAT_LEFT);
    c.y0 = blob->stats.at<int> (l, cv::CC_STAT_TOP);
    c.x1 = c.x0 + blob->stats.at<int> (l, cv::CC_STAT_WIDTH) - 1;
    c.y1 = c.y0 + blob->stats.at<int> (l, cv::CC_STAT_HEIGHT) - 1;
    c.sx = blob->centroids.at<double> (l, 0) * c.area;
    c.sy = blob->centroids.at<double> (l, 1) * c.area;
    c.psum = 0;
    c.sxx = c.syy = c.sxy = 0;
    c.order = -1;
  }
  for (int y = 0; y < H; y++) {
    const int *lab = blob->labels.ptr<int> (y);
    const uint8_t *p = prob ? prob + (size_t) y * stride : nullptr;
    for (int x = 0; x < W; x++) {
      const int l = lab[x];
      if (l <= 0)
        continue;
      if (cs[l].order < 0)
        cs[l].order = (long) y * W + x;
      cs[l].sxx += (double) x * x;
      cs[l].syy += (double) y * y;
      cs[l].sxy += (double) x * y;
      if (p)
        cs[l].psum += p[x];
    }
  }
}

extern "C" {

cs_status
cs_blob_find (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    cs_rect roi, int frame_w, int frame_h, const double *prefer_xy, cs_target *out)
{
  return cs_blob_find_within (blob, mask, stride, prob, roi, roi, frame_w, frame_h,
      prefer_xy, out);
}

/* cs_blob_find_within, and with spans (mask coordinates, one per roi row, all
 * inside support) cs_blob_find_spans. */
static cs_status
find_impl (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    cs_rect roi, cs_rect support, const cs_span *spans, int frame_w, int frame_h,
    const double *prefer_xy, cs_target *out)
{
  if (!blob || !mask || !out)
    return CS_ERR_ARG;
  *out = cs_target_lost ();
  blob->detail = cs_blob_detail ();
  if (frame_w <= 0 || frame_h <= 0 || roi.width <= 0 || roi.height <= 0 || roi.x < 0 ||
      roi.y < 0 || roi.x > frame_w - roi.width || roi.y > frame_h - roi.height ||
      stride < roi.width)
    return CS_ERR_ARG;
  if (prefer_xy && (!std::isfinite (prefer_xy[0]) || !std::isfinite (prefer_xy[1])))
    return CS_ERR_ARG;
  if (support.width < 0 || support.height < 0)
    return CS_ERR_ARG;
  const cs_blob_config &cfg = blob->cfg;
  const int W = roi.width, H = roi.height;
  /* the support in mask coordinates, clipped to the roi */
  cs_rect sup = { support.x - roi.x, support.y - roi.y, support.width, support.height };
  sup = cs_rect_clip (sup, W, H);
  if (sup.width <= 0 || sup.height <= 0)
    return CS_OK;

  try {
    /* 1–2. Morphology, components. */
    if (cfg.dense)
      components_dense (blob, mask, stride, prob, W, H, sup, spans);
    else
      components_sparse (blob, mask, stride, prob, W, H, sup, spans);
    const std::vector<CompStat> &cs = blob->cstats;
    blob->cands.clear ();
    for (int l = 1; l < (int) cs.size (); l++) {
      const CompStat &s = cs[l];
      if (s.area < cfg.min_area)
        continue;
      Candidate c;
      c.label = l;
      c.area = (int) s.area;
      c.cx = s.sx / (double) s.area + roi.x;
      c.cy = s.sy / (double) s.area + roi.y;
      c.mass = prob ? (double) s.psum / 255.0 : (double) s.area;
      c.order = s.order;
      {
        const double n = (double) s.area, mx = s.sx / n, my = s.sy / n;
        c.score = target_score (s.area, c.mass, s.sxx / n - mx * mx, s.syy / n - my * my,
            s.sxy / n - mx * my);
        c.score *= box_factor (s, sup);
      }
      blob->cands.push_back (c);
    }
    blob->detail.n_components = (int) blob->cands.size ();
    std::sort (blob->cands.begin (), blob->cands.end (),
        [] (const Candidate &p, const Candidate &q) {
          return p.area != q.area ? p.area > q.area : p.order < q.order;
        });
    if ((int) blob->cands.size () > cfg.max_components)
      blob->cands.resize (cfg.max_components);
    if (blob->cands.empty ())
      return CS_OK;

    /* 3. Choose. */
    const Candidate *pick = nullptr;
    if (prefer_xy && cfg.prefer_gate > 0) {
      /* within the gate: score × exp(−2 (d / gate)²) (blob.h, step 3) */
      double best = -1;
      for (const Candidate &c : blob->cands) {
        const double d = std::hypot (c.cx - prefer_xy[0], c.cy - prefer_xy[1]);
        if (d > cfg.prefer_gate)
          continue;
        const double u = d / cfg.prefer_gate, v = c.score * std::exp (-2.0 * u * u);
        if (v > best) {
          best = v;
          pick = &c;
        }
      }
    } else if (prefer_xy) {
      double bestd = INFINITY;
      for (const Candidate &c : blob->cands) {
        double d = std::hypot (c.cx - prefer_xy[0], c.cy - prefer_xy[1]);
        if (d < bestd) {
          bestd = d;
          pick = &c;
        }
      }
    } else {
      for (const Candidate &c : blob->cands)
        if (!pick || c.score > pick->score)
          pick = &c;
    }
    if (!pick)
      return CS_OK;

    /* 4. The component: its runs with the holes filled (the sparse path), or its
     * image in its bbox padded by one background pixel (comp, the dense path); then
     * its moments over its own pixels. */
    const int L = pick->label;
    const CompStat &ps = cs[L];
    const int bx = ps.x0, by = ps.y0, bw = ps.x1 - ps.x0 + 1, bh = ps.y1 - ps.y0 + 1;
    if (cfg.dense) {
      blob->comp.create (bh + 2, bw + 2, CV_8UC1);
      blob->comp.setTo (0);
      for (int y = 0; y < bh; y++) {
        const int *lab = blob->labels.ptr<int> (by + y) + bx;
        uint8_t *cr = blob->comp.ptr<uint8_t> (y + 1) + 1;
        for (int x = 0; x < bw; x++)
          if (lab[x] == L)
            cr[x] = 255;
      }
    } else {
      filled_rows (blob, L, bx, by, bw, bh);
    }
    /* Moments in bbox coordinates. Sums of integers: exact in doubles, so the runs'
     * closed forms equal the per-pixel sums; the posterior sum is the component's
     * mass (an exact byte sum / 255). */
    double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m02 = 0;
    const double psum = prob ? (double) ps.psum / 255.0 : 0.0;
    if (cfg.dense) {
      for (int y = 0; y < bh; y++) {
        const uint8_t *cr = blob->comp.ptr<uint8_t> (y + 1) + 1;
        for (int x = 0; x < bw; x++) {
          if (!cr[x])
            continue;
          m00 += 1;
          m10 += x;
          m01 += y;
          m20 += (double) x * x;
          m02 += (double) y * y;
        }
      }
    } else {
      const Runs &R = blob->ra;
      int64_t s0 = 0, s1 = 0, s2 = 0, t1 = 0, t2 = 0;
      for (int y = by; y <= ps.y1; y++)
        for (int i = R.row[y]; i < R.row[y + 1]; i++) {
          if (blob->run_label[i] != L)
            continue;
          /* x = a .. b − 1 relative to bx: Σx = (a + b − 1)·n/2, Σx² = S(b − 1) − S(a − 1)
           * with S(k) = k(k + 1)(2k + 1)/6 */
          const int64_t a = R.r[i].x0 - bx, b = R.r[i].x1 - bx, n = b - a, yy = y - by;
          auto sq = [] (int64_t k) { return k * (k + 1) * (2 * k + 1) / 6; };
          s0 += n;
          s1 += (a + b - 1) * n / 2;
          s2 += sq (b - 1) - sq (a - 1);
          t1 += yy * n;
          t2 += yy * yy * n;
        }
      m00 = (double) s0;
      m10 = (double) s1;
      m20 = (double) s2;
      m01 = (double) t1;
      m02 = (double) t2;
    }
    double mxl = m10 / m00, myl = m01 / m00;
    double varx = std::max (0.0, m20 / m00 - mxl * mxl);
    double vary = std::max (0.0, m02 / m00 - myl * myl);
    cs_blob_detail &dt = blob->detail;
    dt.centroid_x = mxl + bx + roi.x;
    dt.centroid_y = myl + by + roi.y;
    dt.mean_posterior = prob ? psum / m00 : 1.0;

    /* 5. Crack edges: from the filled runs, or from the image with the outside
     * flooded from the padding (the same points in the same order). */
    std::vector<double> &pts = blob->pts;
    pts.clear ();
    if (cfg.dense) {
      cv::floodFill (blob->comp, cv::Point (0, 0), cv::Scalar (128));
      outline_of_image (blob->comp, bx + roi.x - 1, by + roi.y - 1, pts);
    } else {
      outline_of_filled (blob->fill, roi.x, by + roi.y, pts);
    }
    const int np = (int) (pts.size () / 2);
    dt.n_boundary = np;

    /* 6, 7. Fits. */
    if ((cfg.fit & CS_BLOB_FIT_ELLIPSE) && np >= 5) {
      dt.ellipse_ok = cs_fit_ellipse_direct (pts.data (), np, &dt.ellipse_cx,
          &dt.ellipse_cy, &dt.ellipse_major, &dt.ellipse_minor, &dt.ellipse_angle) == CS_OK;
      /* A fit far bigger than the component's outline is a degenerate conic. */
      if (dt.ellipse_ok && (dt.ellipse_major > 2.0 * (bw + bh) ||
              std::fabs (dt.ellipse_cx - (bx + roi.x + (bw - 1) / 2.0)) > bw + bh ||
              std::fabs (dt.ellipse_cy - (by + roi.y + (bh - 1) / 2.0)) > bw + bh))
        dt.ellipse_ok = false;
    }
    if ((cfg.fit & CS_BLOB_FIT_CIRCLE) && np >= 3) {
      dt.circle_ok = cs_fit_circle_robust (pts.data (), np, cfg.ransac_iterations, cfg.seed,
          &dt.circle_cx, &dt.circle_cy, &dt.circle_r, &dt.circle_inlier_ratio,
          &dt.circle_rms) == CS_OK;
      /* A circle must explain the component: not much larger than its bbox, centred
       * near it, and supported by a fair share of the outline (else a ragged or
       * straight outline gave a near-degenerate triple). */
      const double ext = std::max (bw, bh);
      const double bcx = bx + roi.x + (bw - 1) / 2.0, bcy = by + roi.y + (bh - 1) / 2.0;
      if (dt.circle_ok && (dt.circle_r > 1.5 * ext + 2.0 ||
              std::fabs (dt.circle_cx - bcx) > ext || std::fabs (dt.circle_cy - bcy) > ext ||
              dt.circle_inlier_ratio < 0.25))
        dt.circle_ok = false;
    }

    cs_target t = cs_target_lost ();
    t.lost = false;
    t.area = m00;
    t.sigma_x = std::sqrt (varx);
    t.sigma_y = std::sqrt (vary);
    t.bbox.x = bx + roi.x;
    t.bbox.y = by + roi.y;
    t.bbox.width = bw;
    t.bbox.height = bh;
    double fit_area;
    if (dt.circle_ok) {
      t.cx = dt.circle_cx;
      t.cy = dt.circle_cy;
      t.radius = dt.circle_r;
      fit_area = kPi * dt.circle_r * dt.circle_r;
    } else if (dt.ellipse_ok) {
      t.cx = dt.ellipse_cx;
      t.cy = dt.ellipse_cy;
      t.radius = std::sqrt (dt.ellipse_major * dt.ellipse_minor);
      fit_area = kPi * dt.ellipse_major * dt.ellipse_minor;
    } else {
      t.cx = dt.centroid_x;
      t.cy = dt.centroid_y;
      t.radius = std::sqrt (m00 / kPi);
      fit_area = m00;
    }
    if (dt.ellipse_ok) {
      t.major = dt.ellipse_major;
      t.minor = dt.ellipse_minor;
      t.angle = dt.ellipse_angle;
    } else {
      t.major = t.minor = t.radius;
      t.angle = 0.0;
    }
    dt.fill = std::min (m00, fit_area) / std::max (std::max (m00, fit_area), 1e-9);
    t.confidence = std::min (1.0, std::max (0.0, dt.mean_posterior * dt.fill));
    *out = t;
  } catch (const std::bad_alloc &) {
    *out = cs_target_lost ();
    return CS_ERR_NOMEM;
  } catch (const cv::Exception &) {
    *out = cs_target_lost ();
    return CS_ERR_NUMERIC;
  }
  return CS_OK;
}


cs_status
cs_blob_find_within (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    cs_rect roi, cs_rect support, int frame_w, int frame_h, const double *prefer_xy,
    cs_target *out)
{
  return find_impl (blob, mask, stride, prob, roi, support, nullptr, frame_w, frame_h,
      prefer_xy, out);
}

cs_status
cs_blob_find_spans (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    cs_rect roi, const cs_span *rows, int frame_w, int frame_h, const double *prefer_xy,
    cs_target *out)
{
  if (!blob || !rows || !out || roi.width <= 0 || roi.height <= 0 || frame_h <= 0 ||
      roi.height > frame_h)
    return CS_ERR_ARG;      /* the rest is find_impl's to check */
  /* the support is the spans' box; the spans to mask coordinates */
  try {
    std::vector<cs_span> &sp = blob->spans;
    sp.resize ((size_t) roi.height);
    int x0 = INT_MAX, x1 = INT_MIN, y0 = -1, y1 = -1;
    for (int i = 0; i < roi.height; i++) {
      const int a = std::max (rows[i].x0, roi.x);
      const int b = std::min (rows[i].x1, roi.x + roi.width);
      sp[i] = a < b ? cs_span { a - roi.x, b - roi.x } : cs_span { 0, 0 };
      if (a < b) {
        x0 = std::min (x0, a);
        x1 = std::max (x1, b);
        if (y0 < 0)
          y0 = i;
        y1 = i;
      }
    }
    const cs_rect support = y0 < 0 ? cs_rect { roi.x, roi.y, 0, 0 }
        : cs_rect { x0, roi.y + y0, x1 - x0, y1 - y0 + 1 };
    return find_impl (blob, mask, stride, prob, roi, support, sp.data (), frame_w, frame_h,
        prefer_xy, out);
  } catch (const std::bad_alloc &) {
    if (out)
      *out = cs_target_lost ();
    return CS_ERR_NOMEM;
  }
}

cs_status
cs_blob_random_patch (const cs_target *t, unsigned seed, int patch_w, cs_rect *out)
{
  if (!t || !out || patch_w < 1)
    return CS_ERR_ARG;
  if (t->lost)
    return CS_ERR_STATE;
  double a = t->major, b = t->minor;
  if (!std::isfinite (a) || !std::isfinite (b) || !std::isfinite (t->cx) ||
      !std::isfinite (t->cy) || !std::isfinite (t->angle) || !(b > 0) || !(a > 0))
    return CS_ERR_NODATA;
  if (a < b)
    std::swap (a, b);
  double half = patch_w / 2.0;
  if (half > b)
    return CS_ERR_NODATA;
  double th = t->angle * kPi / 180.0, ct = std::cos (th), st = std::sin (th);
  auto inside = [&] (double x, double y) {
    double dx = x - t->cx, dy = y - t->cy;
    double u = (dx * ct + dy * st) / a, v = (-dx * st + dy * ct) / b;
    return u * u + v * v <= 1.0;
  };
  Rng rng (seed);
  for (int attempt = 0; attempt < 1024; attempt++) {
    double s = 2.0 * rng.uniform () - 1.0, q = 2.0 * rng.uniform () - 1.0;
    if (s * s + q * q > 1.0)
      continue;
    double px = t->cx + ct * a * s - st * b * q;
    double py = t->cy + st * a * s + ct * b * q;
    int x0 = (int) std::lround (px - half + 0.5);
    int y0 = (int) std::lround (py - half + 0.5);
    /* Pixel (x, y) covers [x − 0.5, x + 0.5]; the patch covers x0 .. x0+patch_w−1. */
    double l = x0 - 0.5, r = x0 + patch_w - 0.5, tp = y0 - 0.5, bt = y0 + patch_w - 0.5;
    if (inside (l, tp) && inside (r, tp) && inside (l, bt) && inside (r, bt)) {
      out->x = x0;
      out->y = y0;
      out->width = patch_w;
      out->height = patch_w;
      return CS_OK;
    }
  }
  return CS_ERR_NODATA;
}

} // extern "C"

cs_status
cs_blob_grow_target (cs_blob *blob, cs_classifier *cls, const cs_image *img, int off_x,
    int off_y, uint8_t *mask, uint8_t *prob, int stride, cs_rect roi, cs_rect support,
    int frame_w, int frame_h, cs_target *t)
{
  if (!blob || !cls || !img || !mask || !t)
    return CS_ERR_ARG;
  const cs_rect br = { roi.x - off_x, roi.y - off_y, roi.width, roi.height };
  if (br.x < 0 || br.y < 0 || br.width <= 0 || br.height <= 0 ||
      br.x > img->width - br.width || br.y > img->height - br.height)
    return CS_ERR_ARG;
  const size_t o = (size_t) br.y * stride + br.x;
  const cs_blob_config cfg = blob->cfg;
  cs_target from = *t;
  if (t->lost) {
    /* no component passed: the best speck of the mask (no morphology, at least
     * CS_BLOB_SPECK_AREA px) is the seed: a small ball whose calibrated decision kept
     * a few pixels of its top */
    blob->cfg.open_radius = blob->cfg.close_radius = 0;
    blob->cfg.min_area = std::min (cfg.min_area, CS_BLOB_SPECK_AREA);
    cs_status st = cs_blob_find_within (blob, mask + o, stride, prob ? prob + o : nullptr,
        roi, support, frame_w, frame_h, nullptr, &from);
    blob->cfg = cfg;
    if (st != CS_OK || from.lost)
      return st;
  } else if (blob->detail.fill >= CS_BLOB_GROW_FILL) {
    return CS_OK;   /* a component that fills its fitted shape has nothing to grow into */
  }
  const cs_rect seed = { from.bbox.x - off_x, from.bbox.y - off_y, from.bbox.width,
    from.bbox.height };
  cs_rect grown;
  long n = 0;
  cs_status st = cs_classifier_grow (cls, img, seed, prob, mask, stride, &grown, &n);
  if (st != CS_OK || n == 0)
    return st;
  /* the grown component: nearest to the seed's centre within the grown box (no gate) */
  blob->cfg.prefer_gate = 0.0;
  const double at[2] = { from.cx, from.cy };
  const cs_rect within = { grown.x + off_x, grown.y + off_y, grown.width, grown.height };
  cs_target g;
  st = cs_blob_find_within (blob, mask + o, stride, prob ? prob + o : nullptr, roi,
      within, frame_w, frame_h, at, &g);
  blob->cfg = cfg;
  if (st != CS_OK || g.lost)
    return st;
  g.p_o = t->p_o;
  g.lighting = t->lighting;
  *t = g;
  return CS_OK;
}
