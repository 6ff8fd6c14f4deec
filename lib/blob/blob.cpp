/* colorservo — blob stage: morphology, components, moments, ellipse and circle fits.
 * See colorservo/blob.h for the method and the paper references. C++ (OpenCV for
 * morphology and connected components, Eigen for the small eigenproblems) behind the
 * C API of blob.h. */
#include "colorservo/blob.h"

#include <opencv2/imgproc.hpp>
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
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

struct Candidate {
  int label;
  int area;
  double cx, cy;
  double mass;
  double score;           /* how much it looks like one target (blob.h, step 3) */
};

/* Step 3's score of a component (blob.h): mean posterior × (aspect × fill)² ×
 * ln(1 + area), from its second moments (px², pixel extent 1/12 included). */
double
target_score (int area, double mass, double vxx, double vyy, double vxy)
{
  vxx += 1.0 / 12;
  vyy += 1.0 / 12;
  const double tr = vxx + vyy, det = std::max (vxx * vyy - vxy * vxy, 1e-12);
  const double disc = std::sqrt (std::max (0.25 * tr * tr - det, 0.0));
  const double lmax = 0.5 * tr + disc, lmin = std::max (0.5 * tr - disc, 1e-12);
  const double aspect = std::sqrt (lmin / lmax);
  const double fill = std::min (1.0, area / (4.0 * M_PI * std::sqrt (det)));
  const double q = aspect * fill;
  return mass / area * q * q * std::log1p ((double) area);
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

} // namespace

struct cs_blob {
  cs_blob_config cfg;
  cs_blob_detail detail;
  cv::Mat bin, work, labels, stats, centroids, comp;
  std::vector<double> mass;
  std::vector<double> mom;        /* per label: Σx², Σy², Σxy (roi coordinates) */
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
  for (int i = 0; i < n; i++) {
    double x = (xy[2 * i] - mx) / s, y = (xy[2 * i + 1] - my) / s;
    Eigen::Vector3d d1 (x * x, x * y, y * y), d2 (x, y, 1.0);
    S1 += d1 * d1.transpose ();
    S2 += d1 * d2.transpose ();
    S3 += d2 * d2.transpose ();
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

  auto score = [&] (double a, double b, double rr, double *sum) {
    double tol = circle_tol (rr);
    int cnt = 0;
    double acc = 0;
    for (int i = 0; i < n; i++) {
      double dx = xy[2 * i] - a, dy = xy[2 * i + 1] - b;
      double e = std::fabs (std::sqrt (dx * dx + dy * dy) - rr);
      if (e < tol) {
        cnt++;
        acc += e;
      }
    }
    *sum = acc;
    return cnt;
  };

  double ba = 0, bb = 0, br = 0, bsum = 0;
  int bcnt = -1;
  {
    double a, b, rr;
    if (cs_fit_circle_kasa (xy, n, &a, &b, &rr) == CS_OK && rr < rmax) {
      bcnt = score (a, b, rr, &bsum);
      ba = a;
      bb = b;
      br = rr;
    }
  }
  Rng rng (seed);
  for (int it = 0; it < iterations; it++) {
    int i = rng.below (n), j = rng.below (n), k = rng.below (n);
    if (i == j || j == k || i == k)
      continue;
    double a, b, rr;
    if (!circle_through (xy[2 * i], xy[2 * i + 1], xy[2 * j], xy[2 * j + 1], xy[2 * k],
            xy[2 * k + 1], &a, &b, &rr) || rr > rmax || rr < 0.5)
      continue;
    double sum;
    int cnt = score (a, b, rr, &sum);
    if (cnt > bcnt || (cnt == bcnt && sum < bsum)) {
      bcnt = cnt;
      bsum = sum;
      ba = a;
      bb = b;
      br = rr;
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
    Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero ();
    Eigen::Vector3d Jtr = Eigen::Vector3d::Zero ();
    inl = 0;
    ssq = 0;
    for (int i = 0; i < n; i++) {
      double dx = xy[2 * i] - a, dy = xy[2 * i + 1] - b;
      double d = std::sqrt (dx * dx + dy * dy);
      double e = d - rr;
      if (std::fabs (e) >= tol || d < 1e-9)
        continue;
      Eigen::Vector3d J (-dx / d, -dy / d, -1.0);
      JtJ += J * J.transpose ();
      Jtr += J * e;
      ssq += e * e;
      inl++;
    }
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

cs_status
cs_blob_find (cs_blob *blob, const uint8_t *mask, int stride, const uint8_t *prob,
    cs_rect roi, int frame_w, int frame_h, const double *prefer_xy, cs_target *out)
{
  if (!blob || !mask || !out)
    return CS_ERR_ARG;
  *out = cs_target_lost ();
  blob->detail = cs_blob_detail ();
  blob->cands.clear ();
  if (frame_w <= 0 || frame_h <= 0 || roi.width <= 0 || roi.height <= 0 || roi.x < 0 ||
      roi.y < 0 || roi.x > frame_w - roi.width || roi.y > frame_h - roi.height ||
      stride < roi.width)
    return CS_ERR_ARG;
  if (prefer_xy && (!std::isfinite (prefer_xy[0]) || !std::isfinite (prefer_xy[1])))
    return CS_ERR_ARG;
  const cs_blob_config &cfg = blob->cfg;
  const int W = roi.width, H = roi.height;

  try {
    /* 1. Binarise, open (erode, dilate), close (dilate, erode). */
    blob->bin.create (H, W, CV_8UC1);
    for (int y = 0; y < H; y++) {
      const uint8_t *src = mask + (size_t) y * stride;
      uint8_t *dst = blob->bin.ptr<uint8_t> (y);
      for (int x = 0; x < W; x++)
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

    /* 2. Components. */
    int nl = cv::connectedComponentsWithStats (blob->bin, blob->labels, blob->stats,
        blob->centroids, 8, CV_32S);
    blob->mass.assign (nl, 0.0);
    blob->mom.assign ((size_t) nl * 3, 0.0);
    for (int y = 0; y < H; y++) {
      const int *lab = blob->labels.ptr<int> (y);
      const uint8_t *p = prob ? prob + (size_t) y * stride : nullptr;
      for (int x = 0; x < W; x++)
        if (lab[x] > 0) {
          if (p)
            blob->mass[lab[x]] += p[x] / 255.0;
          double *m = &blob->mom[(size_t) lab[x] * 3];
          m[0] += (double) x * x;
          m[1] += (double) y * y;
          m[2] += (double) x * y;
        }
    }
    blob->cands.clear ();
    for (int l = 1; l < nl; l++) {
      int area = blob->stats.at<int> (l, cv::CC_STAT_AREA);
      if (area < cfg.min_area)
        continue;
      Candidate c;
      c.label = l;
      c.area = area;
      c.cx = blob->centroids.at<double> (l, 0) + roi.x;
      c.cy = blob->centroids.at<double> (l, 1) + roi.y;
      c.mass = prob ? blob->mass[l] : (double) area;
      {
        const double mx = blob->centroids.at<double> (l, 0);
        const double my = blob->centroids.at<double> (l, 1);
        const double *m = &blob->mom[(size_t) l * 3];
        c.score = target_score (area, c.mass, m[0] / area - mx * mx, m[1] / area - my * my,
            m[2] / area - mx * my);
      }
      blob->cands.push_back (c);
    }
    blob->detail.n_components = (int) blob->cands.size ();
    std::sort (blob->cands.begin (), blob->cands.end (),
        [] (const Candidate &p, const Candidate &q) {
          return p.area != q.area ? p.area > q.area : p.label < q.label;
        });
    if ((int) blob->cands.size () > cfg.max_components)
      blob->cands.resize (cfg.max_components);
    if (blob->cands.empty ())
      return CS_OK;

    /* 3. Choose. */
    const Candidate *pick = nullptr;
    if (prefer_xy) {
      double bestd = INFINITY;
      for (const Candidate &c : blob->cands) {
        double d = std::hypot (c.cx - prefer_xy[0], c.cy - prefer_xy[1]);
        if (cfg.prefer_gate > 0 && d > cfg.prefer_gate)
          continue;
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

    /* 4. Moments over the component's pixels. */
    const int L = pick->label;
    const int bx = blob->stats.at<int> (L, cv::CC_STAT_LEFT);
    const int by = blob->stats.at<int> (L, cv::CC_STAT_TOP);
    const int bw = blob->stats.at<int> (L, cv::CC_STAT_WIDTH);
    const int bh = blob->stats.at<int> (L, cv::CC_STAT_HEIGHT);
    double m00 = 0, m10 = 0, m01 = 0, m20 = 0, m02 = 0, psum = 0;
    /* comp: the component in its bbox padded by one background pixel. */
    blob->comp.create (bh + 2, bw + 2, CV_8UC1);
    blob->comp.setTo (0);
    for (int y = 0; y < bh; y++) {
      const int *lab = blob->labels.ptr<int> (by + y) + bx;
      const uint8_t *p = prob ? prob + (size_t) (by + y) * stride + bx : nullptr;
      uint8_t *cr = blob->comp.ptr<uint8_t> (y + 1) + 1;
      for (int x = 0; x < bw; x++) {
        if (lab[x] != L)
          continue;
        cr[x] = 255;
        m00 += 1;
        m10 += x;
        m01 += y;
        m20 += (double) x * x;
        m02 += (double) y * y;
        if (p)
          psum += p[x] / 255.0;
      }
    }
    double mxl = m10 / m00, myl = m01 / m00;
    double varx = std::max (0.0, m20 / m00 - mxl * mxl);
    double vary = std::max (0.0, m02 / m00 - myl * myl);
    cs_blob_detail &dt = blob->detail;
    dt.centroid_x = mxl + bx + roi.x;
    dt.centroid_y = myl + by + roi.y;
    dt.mean_posterior = prob ? psum / m00 : 1.0;

    /* 5. Fill holes (flood the outside from the padding), collect crack edges. */
    cv::floodFill (blob->comp, cv::Point (0, 0), cv::Scalar (128));
    std::vector<double> &pts = blob->pts;
    pts.clear ();
    const int cw = bw + 2, ch = bh + 2;
    const double ox = bx + roi.x - 1, oy = by + roi.y - 1;
    for (int y = 1; y < ch - 1; y++) {
      const uint8_t *rp = blob->comp.ptr<uint8_t> (y);
      const uint8_t *up = blob->comp.ptr<uint8_t> (y - 1);
      const uint8_t *dn = blob->comp.ptr<uint8_t> (y + 1);
      for (int x = 1; x < cw - 1; x++) {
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
