/* lib/model/learn.cpp — learning the target's colour model under varying light
 * (paper section 2.2.1, eq. 7–9, Fig. 1).
 *
 * Pipeline of cs_learner_finish():
 *   1. H (f × 3p, eq. 7): row t = the l1l2l3 triplets of the p patch pixels of frame t
 *      (fixed sample positions in the region; grey or clipped samples carry the
 *      frame's mean colour so the columns stay aligned, see cs_learner_add_frame).
 *   2. Thin SVD (Eigen BDCSVD) H = U Σ Vᵀ, truncated to N_e terms:
 *        Q = U_Ne Σ_Ne (f × N_e), S = V_Neᵀ (N_e × 3p),
 *        σ̄ = mean over pixels i of σ(x_i) (the N_e × 3 blocks of S), so that the
 *        mean patch colour of frame t is h̄(t)ᵀ ≈ q(t)ᵀ σ̄ (eq. 6 averaged over the patch).
 *   3. EM space. Q's columns have very different scales (the first carries the mean
 *      colour and is ~√p larger than the rest) and, for a target of one material,
 *      the rows of Q vary in only a few directions (l1l2l3 has two degrees of
 *      freedom per pixel). Q is centred and rotated onto its principal axes; the
 *      EM dimension d is the number of axes holding CS_EM_ENERGY of the variance,
 *      capped by N_e and by f / (2·max_conditions) − 1 (so that every component of
 *      the largest mixture has on average more than 2(d+1) frames for its full
 *      covariance; with few frames d falls towards 1). Coordinates are scaled so the
 *      leading axis has unit variance.
 *   4. EM Gaussian mixtures (full covariances, Eigen LLT) with k = 1, 2, … components;
 *      every covariance gets a floor ε·I: the pixel-noise variance σ_r² that the
 *      truncated SVD leaves in H's residual (what one direction of q-space sees
 *      of the sensor noise), and at least CS_EM_FLOOR_REL·λ_d/λ_1 in the scaled
 *      space. This keeps EM well-posed with few frames per component and stops a
 *      component from collapsing on a few frames (a spike narrower than the noise
 *      would buy log-likelihood without describing a light).
 *      Each k is fitted from several seeded k-means++ starts plus a greedy start
 *      (the k−1 solution plus a component on its worst-explained frame); the best
 *      log-likelihood wins. Growth stops when the gain of the mean log-likelihood
 *      per frame falls below cfg.loglik_gain (Fig. 1), or when two components of
 *      the new mixture describe colours the classifier cannot tell apart (pixel
 *      colour distributions closer than cfg.min_separation, Mahalanobis², in the
 *      (l1, l3) chart — a non-Gaussian spread of one light, e.g. exposure changes,
 *      buys log-likelihood without being a new light); the last accepted k is N_LS.
 *   5. Per condition l (frames hard-assigned by their largest responsibility):
 *      q_e(l) = responsibility-weighted mean of the rows of Q (row of L, eq. 8),
 *      h_n(l) = mean colour of the valid pixels of its frames (row of H_N),
 *      Σ_h(l) = their covariance in the (l1, l3) chart plus CS_COV_FLOOR·I, their
 *      chroma mean/variance, weight = EM mixture weight (renormalised over the
 *      conditions that own frames), usage = their pixel count. Conditions are
 *      ordered by decreasing weight.
 *   6. R⁻¹ = pinv(H_N)·L (eq. 9; Eigen CompleteOrthogonalDecomposition).
 */
#include <Eigen/Dense>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <new>
#include <vector>

#include "model-internal.h"

#define CS_EM_ENERGY 0.995      /* variance fraction kept for the EM space */
#define CS_EM_FLOOR_REL 1e-3    /* covariance floor, relative to λ_d/λ_1 */
#define CS_EM_FLOOR_MIN 1e-8    /* absolute covariance floor in the scaled space */
#define CS_EM_FLOOR_NOISE 1.0   /* covariance floor, in units of the pixel noise */
#define CS_EM_RESTARTS 4        /* k-means++ starts per component count */
#define CS_EM_MAX_ITER 300
#define CS_EM_TOL 1e-10         /* stop when the mean log-likelihood moves less */
#define CS_COV_FLOOR 1e-6       /* floor added to every Σ_h (chart units²) */

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

struct rng {
  uint64_t s;
  uint64_t next () {
    uint64_t z = (s += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  double uniform () { return (next () >> 11) * (1.0 / 9007199254740992.0); }
};

struct gmm {
  int k = 0;
  MatrixXd mu;               /* k × d */
  std::vector<MatrixXd> cov; /* d × d each */
  VectorXd w;                /* k */
  MatrixXd resp;             /* f × k */
  VectorXd sample_ll;        /* f: log p(z_t) */
  double ll = -std::numeric_limits<double>::infinity (); /* mean per frame */
  int iterations = 0;
};

void
logf_ (const cs_learn_config &cfg, cs_log_level lvl, const char *fmt, ...)
    __attribute__ ((format (printf, 3, 4)));

void
logf_ (const cs_learn_config &cfg, cs_log_level lvl, const char *fmt, ...)
{
  if (!cfg.log)
    return;
  char buf[512];
  va_list ap;
  va_start (ap, fmt);
  vsnprintf (buf, sizeof buf, fmt, ap);
  va_end (ap);
  cfg.log (lvl, buf, cfg.log_data);
}

/* E step: responsibilities and log-likelihoods. Returns false on a numeric failure. */
bool
e_step (const MatrixXd &Z, gmm &g)
{
  const int f = (int) Z.rows (), d = (int) Z.cols ();
  MatrixXd logp (f, g.k);
  for (int j = 0; j < g.k; j++) {
    Eigen::LLT<MatrixXd> llt (g.cov[j]);
    if (llt.info () != Eigen::Success)
      return false;
    const MatrixXd &L = llt.matrixL ();
    double logdet = 0;
    for (int i = 0; i < d; i++)
      logdet += 2.0 * std::log (L (i, i));
    double c = std::log (std::max (g.w (j), 1e-300)) - 0.5 * (d * std::log (2 * M_PI) + logdet);
    MatrixXd diff = (Z.rowwise () - g.mu.row (j)).transpose (); /* d × f */
    MatrixXd sol = llt.matrixL ().solve (diff);
    logp.col (j) = (c - 0.5 * sol.colwise ().squaredNorm ().array ()).transpose ();
  }
  g.resp.resize (f, g.k);
  g.sample_ll.resize (f);
  double total = 0;
  for (int t = 0; t < f; t++) {
    double m = logp.row (t).maxCoeff ();
    double s = (logp.row (t).array () - m).exp ().sum ();
    double lse = m + std::log (s);
    g.sample_ll (t) = lse;
    g.resp.row (t) = (logp.row (t).array () - lse).exp ();
    total += lse;
  }
  if (!std::isfinite (total))
    return false;
  g.ll = total / f;
  return true;
}

/* M step with covariance floor; a starved component is moved to the frame the
 * mixture explains worst (deterministic). */
void
m_step (const MatrixXd &Z, gmm &g, double floor_eps)
{
  const int f = (int) Z.rows (), d = (int) Z.cols ();
  for (int j = 0; j < g.k; j++) {
    double nk = g.resp.col (j).sum ();
    if (nk < 1.0) {
      int worst = 0;
      g.sample_ll.minCoeff (&worst);
      g.mu.row (j) = Z.row (worst);
      g.cov[j] = MatrixXd::Identity (d, d) * std::max (floor_eps, 1e-2);
      g.w (j) = 1.0 / f;
      g.sample_ll (worst) = std::numeric_limits<double>::infinity (); /* not twice */
      continue;
    }
    Eigen::RowVectorXd mu = (g.resp.col (j).transpose () * Z) / nk;
    MatrixXd diff = Z.rowwise () - mu;
    MatrixXd cov = (diff.transpose () * g.resp.col (j).asDiagonal () * diff) / nk;
    cov = 0.5 * (cov + cov.transpose ());
    cov.diagonal ().array () += floor_eps;
    g.mu.row (j) = mu;
    g.cov[j] = cov;
    g.w (j) = nk / f;
  }
  g.w /= g.w.sum ();
}

bool
run_em (const MatrixXd &Z, gmm &g, double floor_eps)
{
  double prev = -std::numeric_limits<double>::infinity ();
  for (int it = 0; it < CS_EM_MAX_ITER; it++) {
    if (!e_step (Z, g))
      return false;
    g.iterations = it + 1;
    if (std::fabs (g.ll - prev) < CS_EM_TOL)
      break;
    prev = g.ll;
    m_step (Z, g, floor_eps);
  }
  return true;
}

/* Initialises g with k components from hard k-means (k-means++ seeding). */
void
init_kmeans (const MatrixXd &Z, int k, rng &r, double floor_eps, gmm &g)
{
  const int f = (int) Z.rows (), d = (int) Z.cols ();
  MatrixXd C (k, d);
  C.row (0) = Z.row ((int) (r.uniform () * f) % f);
  VectorXd dist = (Z.rowwise () - C.row (0)).rowwise ().squaredNorm ();
  for (int j = 1; j < k; j++) {
    double tot = dist.sum ();
    int pick = 0;
    if (tot > 0) {
      double u = r.uniform () * tot, acc = 0;
      for (pick = 0; pick < f - 1; pick++) {
        acc += dist (pick);
        if (acc >= u)
          break;
      }
    } else {
      pick = (int) (r.uniform () * f) % f;
    }
    C.row (j) = Z.row (pick);
    dist = dist.cwiseMin ((Z.rowwise () - C.row (j)).rowwise ().squaredNorm ());
  }
  std::vector<int> lab (f, 0);
  for (int it = 0; it < 30; it++) {
    bool changed = false;
    for (int t = 0; t < f; t++) {
      int best = 0;
      (C.rowwise () - Z.row (t)).rowwise ().squaredNorm ().minCoeff (&best);
      if (best != lab[t] || it == 0) {
        changed = changed || best != lab[t];
        lab[t] = best;
      }
    }
    MatrixXd S = MatrixXd::Zero (k, d);
    VectorXd n = VectorXd::Zero (k);
    for (int t = 0; t < f; t++) {
      S.row (lab[t]) += Z.row (t);
      n (lab[t]) += 1;
    }
    for (int j = 0; j < k; j++)
      if (n (j) > 0)
        C.row (j) = S.row (j) / n (j);
    if (!changed && it > 0)
      break;
  }
  g.k = k;
  g.mu = C;
  g.w = VectorXd::Constant (k, 1.0 / k);
  g.cov.assign (k, MatrixXd::Identity (d, d));
  /* Hard responsibilities, then one M step gives covariances and weights. */
  g.resp = MatrixXd::Zero (f, k);
  for (int t = 0; t < f; t++)
    g.resp (t, lab[t]) = 1.0;
  g.sample_ll = VectorXd::Zero (f);
  for (int t = 0; t < f; t++)
    g.sample_ll (t) = -(Z.row (t) - C.row (lab[t])).squaredNorm ();
  m_step (Z, g, floor_eps);
}

/* Greedy start: the previous mixture plus a narrow component on its worst frame. */
void
init_greedy (const MatrixXd &Z, const gmm &prev, double floor_eps, gmm &g)
{
  const int d = (int) Z.cols ();
  int worst = 0;
  prev.sample_ll.minCoeff (&worst);
  g.k = prev.k + 1;
  g.mu.resize (g.k, d);
  g.mu.topRows (prev.k) = prev.mu;
  g.mu.row (prev.k) = Z.row (worst);
  g.cov = prev.cov;
  double scale = 0;
  for (const MatrixXd &c : prev.cov)
    scale += c.trace () / d;
  scale /= prev.k;
  g.cov.push_back (MatrixXd::Identity (d, d) * std::max (0.1 * scale, floor_eps));
  g.w.resize (g.k);
  g.w.head (prev.k) = prev.w * (1.0 - 1.0 / g.k);
  g.w (prev.k) = 1.0 / g.k;
}

/* Per-frame pixel moments in the (l1, l3) chart (valid samples only). */
struct frame_moments {
  std::vector<double> n, s1, s3, s11, s13, s33;
};

/* Smallest pairwise colour separation of the mixture's components:
 * d² = Δᵀ ((Σ_a + Σ_b)/2)⁻¹ Δ between their responsibility-weighted pixel colour
 * distributions in the (l1, l3) chart. */
double
min_separation (const gmm &g, const frame_moments &fm)
{
  const int f = (int) fm.n.size ();
  std::vector<double> m1 (g.k), m3 (g.k), c11 (g.k), c13 (g.k), c33 (g.k);
  for (int j = 0; j < g.k; j++) {
    double n = 0, a = 0, b = 0, aa = 0, ab = 0, bb = 0;
    for (int t = 0; t < f; t++) {
      double r = g.resp (t, j);
      n += r * fm.n[t];
      a += r * fm.s1[t];
      b += r * fm.s3[t];
      aa += r * fm.s11[t];
      ab += r * fm.s13[t];
      bb += r * fm.s33[t];
    }
    if (n <= 0)
      return 0.0;
    m1[j] = a / n;
    m3[j] = b / n;
    c11[j] = aa / n - m1[j] * m1[j] + CS_COV_FLOOR;
    c13[j] = ab / n - m1[j] * m3[j];
    c33[j] = bb / n - m3[j] * m3[j] + CS_COV_FLOOR;
  }
  double best = std::numeric_limits<double>::infinity ();
  for (int a = 0; a < g.k; a++)
    for (int b = a + 1; b < g.k; b++) {
      double s11 = 0.5 * (c11[a] + c11[b]), s13 = 0.5 * (c13[a] + c13[b]),
             s33 = 0.5 * (c33[a] + c33[b]);
      double det = s11 * s33 - s13 * s13;
      double d1 = m1[a] - m1[b], d3 = m3[a] - m3[b];
      double d2 = det > 0 ? (s33 * d1 * d1 - 2 * s13 * d1 * d3 + s11 * d3 * d3) / det : 0.0;
      best = std::min (best, d2);
    }
  return best;
}

} // namespace

struct cs_learner {
  cs_learn_config cfg;
  std::vector<double> cand_u, cand_v; /* fixed sample positions in [0,1)² */
  std::vector<double> l123;           /* f × p × 3 */
  std::vector<double> chroma;         /* f × p */
  int frames = 0;
  int skipped = 0;
  double illum_log[3] = { 0, 0, 0 };  /* Σ log grey-edge estimate of accepted frames */
  int illum_n = 0;
};

extern "C" {

void
cs_learn_config_default (cs_learn_config *cfg)
{
  if (!cfg)
    return;
  std::memset (cfg, 0, sizeof *cfg);
  cfg->n_e = 10;
  cfg->max_conditions = 10;
  cfg->loglik_gain = 0.05;
  cfg->patch_pixels = 64;
  cfg->min_frames = 30;
  cfg->min_chroma = 0.05;
  cfg->min_separation = 1.0;
  cfg->seed = 1;
  cfg->log = NULL;
  cfg->log_data = NULL;
}

cs_status
cs_learn_config_check (const cs_learn_config *cfg)
{
  if (!cfg)
    return CS_ERR_ARG;
  if (cfg->n_e < 1 || cfg->n_e > CS_MODEL_MAX_NE)
    return CS_ERR_ARG;
  if (cfg->max_conditions < 1 || cfg->max_conditions > CS_MODEL_MAX_CONDITIONS)
    return CS_ERR_ARG;
  if (!std::isfinite (cfg->loglik_gain) || cfg->loglik_gain <= 0)
    return CS_ERR_ARG;
  if (cfg->patch_pixels < 1 || cfg->patch_pixels > CS_LEARN_MAX_PATCH
      || 3 * cfg->patch_pixels < cfg->n_e)
    return CS_ERR_ARG;
  if (cfg->min_frames < 2 || cfg->min_frames < cfg->n_e)
    return CS_ERR_ARG;
  if (!std::isfinite (cfg->min_chroma) || cfg->min_chroma < 0 || cfg->min_chroma >= 2.0)
    return CS_ERR_ARG;
  if (!std::isfinite (cfg->min_separation) || cfg->min_separation < 0)
    return CS_ERR_ARG;
  return CS_OK;
}

cs_status
cs_learner_create (const cs_learn_config *cfg, cs_learner **out)
{
  if (!out)
    return CS_ERR_ARG;
  *out = NULL;
  cs_status st = cs_learn_config_check (cfg);
  if (st != CS_OK)
    return st;
  cs_learner *l = new (std::nothrow) cs_learner;
  if (!l)
    return CS_ERR_NOMEM;
  try {
    l->cfg = *cfg;
    int n = cfg->patch_pixels;
    rng r{(uint64_t) cfg->seed * 0x2545F4914F6CDD1DULL + 7};
    l->cand_u.resize (n);
    l->cand_v.resize (n);
    for (int i = 0; i < n; i++) {
      l->cand_u[i] = r.uniform ();
      l->cand_v[i] = r.uniform ();
    }
  } catch (const std::bad_alloc &) {
    delete l;
    return CS_ERR_NOMEM;
  }
  *out = l;
  return CS_OK;
}

void
cs_learner_destroy (cs_learner *l)
{
  delete l;
}

void
cs_learner_reset (cs_learner *l)
{
  if (!l)
    return;
  l->l123.clear ();
  l->chroma.clear ();
  l->frames = 0;
  l->skipped = 0;
  l->illum_log[0] = l->illum_log[1] = l->illum_log[2] = 0;
  l->illum_n = 0;
}

int
cs_learner_frames (const cs_learner *l)
{
  return l ? l->frames : 0;
}

static cs_status
push_patch (cs_learner *l, const double *lv, const double *cv)
{
  const int p = l->cfg.patch_pixels;
  try {
    l->l123.insert (l->l123.end (), lv, lv + 3 * p);
    l->chroma.insert (l->chroma.end (), cv, cv + p);
  } catch (const std::bad_alloc &) {
    return CS_ERR_NOMEM;
  }
  l->frames++;
  logf_ (l->cfg, CS_LOG_DEBUG, "learn: frame %d accepted (%d skipped)", l->frames,
      l->skipped);
  return CS_OK;
}

/* Converts the p samples of one patch; invalid (grey or clipped) samples are
 * replaced by the mean colour of the valid ones so that every column of H keeps
 * meaning the same point of the region (a skipped sample must not shift the
 * others). Fewer than half valid samples: the frame is skipped. */
static cs_status
add_patch (cs_learner *l, const uint8_t *const *px, int stride_r, int stride_g,
    int stride_b)
{
  const int p = l->cfg.patch_pixels;
  std::vector<double> lv (3 * p), cv (p);
  std::vector<uint8_t> ok (p);
  int good = 0;
  double mean[3] = {0, 0, 0};
  for (int i = 0; i < p; i++) {
    const uint8_t *q = px[i];
    ok[i] = cs_model_pixel_l123 (q[stride_r], q[stride_g], q[stride_b], l->cfg.min_chroma,
        &lv[3 * i], &cv[i]) == 0;
    if (ok[i]) {
      good++;
      for (int c = 0; c < 3; c++)
        mean[c] += lv[3 * i + c];
    }
  }
  if (2 * good < p || good == 0) {
    l->skipped++;
    logf_ (l->cfg, CS_LOG_DEBUG, "learn: frame skipped, %d of %d samples chromatic", good, p);
    return CS_ERR_NODATA;
  }
  for (int i = 0; i < p; i++)
    if (!ok[i]) {
      for (int c = 0; c < 3; c++)
        lv[3 * i + c] = mean[c] / good;
      cv[i] = -1.0; /* marks an imputed sample: not used for Σ_h and chroma */
    }
  return push_patch (l, lv.data (), cv.data ());
}

cs_status
cs_learner_add_frame (cs_learner *l, const cs_image *img, cs_rect region)
{
  if (!l || cs_image_validate (img) != CS_OK)
    return CS_ERR_ARG;
  if (region.width <= 0 || region.height <= 0)
    return CS_ERR_ARG;
  cs_rect r = cs_rect_clip (region, img->width, img->height);
  if (r.width <= 0 || r.height <= 0)
    return CS_ERR_ARG;
  cs_pixlayout lay;
  cs_pixfmt_layout (img->format, &lay);
  const int p = l->cfg.patch_pixels;
  try {
    std::vector<const uint8_t *> px (p);
    for (int k = 0; k < p; k++) {
      int x = r.x + std::min (r.width - 1, (int) (l->cand_u[k] * r.width));
      int y = r.y + std::min (r.height - 1, (int) (l->cand_v[k] * r.height));
      px[k] = img->data + (size_t) y * img->stride + (size_t) x * lay.bpp;
    }
    cs_status st = add_patch (l, px.data (), lay.r, lay.g, lay.b);
    double e[3];
    if (st == CS_OK && cs_illum_grey_edge (img, (cs_rect) { 0, 0, img->width, img->height },
            cs_illum_grey_edge_step (img->width, img->height), CS_LEARN_ILLUM_P, e) == CS_OK) {
      for (int c = 0; c < 3; c++)
        l->illum_log[c] += std::log (e[c]);
      l->illum_n++;
    }
    return st;
  } catch (const std::bad_alloc &) {
    return CS_ERR_NOMEM;
  }
}

cs_status
cs_learner_add_pixels (cs_learner *l, const uint8_t *rgb, int n)
{
  if (!l || !rgb || n < l->cfg.patch_pixels)
    return CS_ERR_ARG;
  const int p = l->cfg.patch_pixels;
  try {
    std::vector<const uint8_t *> px (p);
    for (int k = 0; k < p; k++)
      px[k] = rgb + 3 * (size_t) k;
    return add_patch (l, px.data (), 0, 1, 2);
  } catch (const std::bad_alloc &) {
    return CS_ERR_NOMEM;
  }
}

static cs_status
learn (cs_learner *lr, cs_model *model)
{
  const cs_learn_config &cfg = lr->cfg;
  const int f = lr->frames, p = cfg.patch_pixels, cols = 3 * p;
  const int ne = cfg.n_e;

  logf_ (cfg, CS_LOG_INFO, "learn: %d frames of %d pixels (%d skipped); H is %d x %d",
      f, p, lr->skipped, f, cols);

  /* 1–2. H = Q·S by SVD (eq. 7). */
  Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>
      H (lr->l123.data (), f, cols);
  Eigen::BDCSVD<MatrixXd> svd (MatrixXd (H), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const VectorXd &sv = svd.singularValues ();
  if (!sv.allFinite ())
    return CS_ERR_NUMERIC;
  MatrixXd Q = svd.matrixU ().leftCols (ne) * sv.head (ne).asDiagonal (); /* f × ne */
  MatrixXd S = svd.matrixV ().leftCols (ne).transpose ();                 /* ne × 3p */
  MatrixXd sigma_mean = MatrixXd::Zero (ne, 3);
  for (int i = 0; i < p; i++)
    sigma_mean += S.middleCols (3 * i, 3);
  sigma_mean /= p;
  {
    double tot = sv.squaredNorm (), kept = sv.head (ne).squaredNorm ();
    logf_ (cfg, CS_LOG_INFO, "learn: SVD done, s1 = %.4g, s%d = %.4g, %.6f%% of H's energy kept",
        sv (0), ne, sv (ne - 1), tot > 0 ? 100.0 * kept / tot : 100.0);
  }

  /* 3. EM space: centred, rotated onto principal axes, scaled. */
  Eigen::RowVectorXd qmean = Q.colwise ().mean ();
  MatrixXd Qc = Q.rowwise () - qmean;
  MatrixXd C = (Qc.transpose () * Qc) / f;
  Eigen::SelfAdjointEigenSolver<MatrixXd> eig (C);
  if (eig.info () != Eigen::Success)
    return CS_ERR_NUMERIC;
  VectorXd lam = eig.eigenvalues ().reverse ().cwiseMax (0.0);
  MatrixXd axes = eig.eigenvectors ().rowwise ().reverse ();
  double lam_tot = lam.sum ();
  int d = 1;
  if (lam_tot > 0) {
    double acc = lam (0);
    while (d < ne && acc < CS_EM_ENERGY * lam_tot)
      acc += lam (d++);
  }
  int dcap = std::max (1, f / (2 * cfg.max_conditions) - 1);
  if (d > dcap)
    d = dcap;
  double scale = lam (0) > 0 ? 1.0 / std::sqrt (lam (0)) : 1.0;
  MatrixXd Z = Qc * axes.leftCols (d) * scale;
  /* Covariance floor: no component narrower than the pixel noise seen through one
   * direction of q-space. The noise variance per entry of H is estimated from the
   * energy the truncated SVD leaves out (σ_r² = Σ_{j>N_e} s_j² / ((f−N_e)(3p−N_e))). */
  double resid = 0;
  for (int j = ne; j < sv.size (); j++)
    resid += sv (j) * sv (j);
  double dof = (double) std::max (1, f - ne) * (double) std::max (1, cols - ne);
  double noise_var = resid / dof;
  double floor_eps = std::max (CS_EM_FLOOR_REL * (lam (0) > 0 ? lam (d - 1) / lam (0) : 1.0),
      CS_EM_FLOOR_MIN);
  floor_eps = std::max (floor_eps, CS_EM_FLOOR_NOISE * noise_var * scale * scale);
  logf_ (cfg, CS_LOG_INFO, "learn: EM in %d of %d dimensions (cap %d), covariance floor %.3g",
      d, ne, dcap, floor_eps);

  frame_moments fm;
  fm.n.assign (f, 0); fm.s1.assign (f, 0); fm.s3.assign (f, 0);
  fm.s11.assign (f, 0); fm.s13.assign (f, 0); fm.s33.assign (f, 0);
  for (int t = 0; t < f; t++) {
    const double *lv = &lr->l123[(size_t) t * cols];
    const double *cv = &lr->chroma[(size_t) t * p];
    for (int i = 0; i < p; i++) {
      if (cv[i] < 0)
        continue;
      double a = lv[3 * i], b = lv[3 * i + 2];
      fm.n[t] += 1; fm.s1[t] += a; fm.s3[t] += b;
      fm.s11[t] += a * a; fm.s13[t] += a * b; fm.s33[t] += b * b;
    }
  }

  /* 4. Grow the mixture (Fig. 1). */
  int kmax = std::min (cfg.max_conditions, f / 2);
  if (kmax < 1)
    kmax = 1;
  std::vector<gmm> best_by_k;
  double lls[CS_MODEL_MAX_CONDITIONS];
  int n_ll = 0, chosen = 0;
  for (int k = 1; k <= kmax; k++) {
    gmm best;
    bool any = false;
    for (int rs = 0; rs <= CS_EM_RESTARTS; rs++) {
      gmm g;
      if (rs == CS_EM_RESTARTS) {
        if (k == 1)
          break;
        init_greedy (Z, best_by_k.back (), floor_eps, g);
      } else {
        rng r{((uint64_t) cfg.seed << 20) ^ ((uint64_t) k << 8) ^ (uint64_t) rs};
        r.next ();
        init_kmeans (Z, k, r, floor_eps, g);
      }
      if (!run_em (Z, g, floor_eps))
        continue;
      if (!any || g.ll > best.ll) {
        best = g;
        any = true;
      }
      if (k == 1)
        break; /* one component: every start gives the same fit */
    }
    if (!any)
      return CS_ERR_NUMERIC;
    lls[n_ll++] = best.ll;
    double gain = k > 1 ? best.ll - lls[k - 2] : 0.0;
    double sep = k > 1 ? min_separation (best, fm) : 0.0;
    if (k == 1)
      logf_ (cfg, CS_LOG_INFO, "learn: EM %2d component  : log-likelihood %.5f per frame (%d iterations)",
          k, best.ll, best.iterations);
    else
      logf_ (cfg, CS_LOG_INFO, "learn: EM %2d components : log-likelihood %.5f per frame, gain %.5f, "
          "closest colours d2 = %.2f (%d iterations)", k, best.ll, gain, sep, best.iterations);
    best_by_k.push_back (best);
    if (k > 1 && (gain < cfg.loglik_gain || sep < cfg.min_separation)) {
      chosen = k - 1;
      break;
    }
    chosen = k;
  }
  const gmm &g = best_by_k[chosen - 1];
  logf_ (cfg, CS_LOG_INFO, "learn: %d lighting condition%s", chosen, chosen == 1 ? "" : "s");

  /* 5. Conditions from the hard assignment of frames. */
  std::vector<int> lab (f);
  for (int t = 0; t < f; t++)
    g.resp.row (t).maxCoeff (&lab[t]);
  struct cond_acc {
    int frames = 0, comp = 0;
    double weight = 0;
  };
  std::vector<cond_acc> acc (g.k);
  for (int j = 0; j < g.k; j++) {
    acc[j].comp = j;
    acc[j].weight = g.w (j);
  }
  for (int t = 0; t < f; t++)
    acc[lab[t]].frames++;
  std::vector<cond_acc> kept;
  for (const cond_acc &a : acc)
    if (a.frames > 0)
      kept.push_back (a);
  std::stable_sort (kept.begin (), kept.end (),
      [] (const cond_acc &a, const cond_acc &b) { return a.weight > b.weight; });
  const int K = (int) kept.size ();
  double wsum = 0;
  for (const cond_acc &a : kept)
    wsum += a.weight;

  std::memset (model, 0, sizeof *model);
  model->version = CS_MODEL_VERSION;
  model->noise_exponent = CS_MODEL_NOISE_EXPONENT_DEFAULT;
  model->n_e = ne;
  model->n_conditions = K;
  model->n_frames = f;
  model->n_pixels = p;
  model->n_loglik = n_ll;
  for (int i = 0; i < n_ll; i++)
    model->loglik[i] = lls[i];
  for (int j = 0; j < ne; j++) {
    model->singular_values[j] = sv (j);
    for (int c = 0; c < 3; c++)
      model->sigma_mean[j][c] = sigma_mean (j, c);
  }
  MatrixXd L (K, ne), HN (K, 3);
  for (int n = 0; n < K; n++) {
    const int j = kept[n].comp;
    cs_condition *cd = &model->cond[n];
    double rs = g.resp.col (j).sum ();
    Eigen::RowVectorXd q = (g.resp.col (j).transpose () * Q) / rs;
    L.row (n) = q;
    double hs[3] = {0, 0, 0}, s13[2] = {0, 0}, s2[3] = {0, 0, 0}, cs = 0, cs2 = 0;
    long np = 0;
    for (int t = 0; t < f; t++) {
      if (lab[t] != j)
        continue;
      const double *lv = &lr->l123[(size_t) t * cols];
      const double *cv = &lr->chroma[(size_t) t * p];
      for (int i = 0; i < p; i++) {
        if (cv[i] < 0)
          continue; /* imputed sample */
        for (int c = 0; c < 3; c++)
          hs[c] += lv[3 * i + c];
        s13[0] += lv[3 * i];
        s13[1] += lv[3 * i + 2];
        s2[0] += lv[3 * i] * lv[3 * i];
        s2[1] += lv[3 * i] * lv[3 * i + 2];
        s2[2] += lv[3 * i + 2] * lv[3 * i + 2];
        cs += cv[i];
        cs2 += cv[i] * cv[i];
        np++;
      }
    }
    for (int e = 0; e < ne; e++)
      cd->q_e[e] = q (e);
    for (int c = 0; c < 3; c++) {
      cd->h_n[c] = hs[c] / np;
      HN (n, c) = cd->h_n[c];
    }
    double m1 = s13[0] / np, m3 = s13[1] / np;
    cd->cov[0][0] = std::max (0.0, s2[0] / np - m1 * m1) + CS_COV_FLOOR;
    cd->cov[1][1] = std::max (0.0, s2[2] / np - m3 * m3) + CS_COV_FLOOR;
    cd->cov[0][1] = cd->cov[1][0] = s2[1] / np - m1 * m3;
    /* Keep it SPD against rounding: shrink the off-diagonal if needed. */
    double lim = 0.999 * std::sqrt (cd->cov[0][0] * cd->cov[1][1]);
    if (std::fabs (cd->cov[0][1]) > lim)
      cd->cov[0][1] = cd->cov[1][0] = std::copysign (lim, cd->cov[0][1]);
    cd->chroma_mean = cs / np;
    cd->chroma_var = std::max (0.0, cs2 / np - cd->chroma_mean * cd->chroma_mean);
    cd->weight = kept[n].weight / wsum;
    cd->usage = (double) np;
    cd->learned = true;
    logf_ (cfg, CS_LOG_INFO,
        "learn: condition %d: %d frames, weight %.3f, h_n = (%.4f, %.4f, %.4f), chroma %.3f",
        n, kept[n].frames, cd->weight, cd->h_n[0], cd->h_n[1], cd->h_n[2], cd->chroma_mean);
  }
  /* Exact normalisation of the weights (sum to 1 within rounding). */
  {
    double s = 0;
    for (int n = 0; n < K; n++)
      s += model->cond[n].weight;
    for (int n = 0; n < K; n++)
      model->cond[n].weight /= s;
  }

  /* 6. R⁻¹ = pinv(H_N)·L (eq. 9). */
  Eigen::CompleteOrthogonalDecomposition<MatrixXd> cod (HN);
  MatrixXd Rinv = cod.pseudoInverse () * L; /* 3 × ne */
  if (!Rinv.allFinite ())
    return CS_ERR_NUMERIC;
  for (int c = 0; c < 3; c++)
    for (int e = 0; e < ne; e++)
      model->r_inv[c][e] = Rinv (c, e);
  return cs_model_validate (model) == CS_OK ? CS_OK : CS_ERR_NUMERIC;
}

cs_status
cs_learner_finish (cs_learner *l, cs_model *model)
{
  if (!l || !model)
    return CS_ERR_ARG;
  if (l->frames < l->cfg.min_frames)
    return CS_ERR_NODATA;
  try {
    cs_status st = learn (l, model);
    /* the learning light: the geometric mean of the frames' estimates, when at
     * least half of the accepted frames had one */
    if (st == CS_OK && 2 * l->illum_n >= l->frames && l->illum_n > 0) {
      double g = 0;
      for (int c = 0; c < 3; c++)
        g += l->illum_log[c] / l->illum_n;
      for (int c = 0; c < 3; c++)
        model->illum[c] = std::exp (l->illum_log[c] / l->illum_n - g / 3.0);
    }
    return st;
  } catch (const std::bad_alloc &) {
    return CS_ERR_NOMEM;
  } catch (...) {
    return CS_ERR_NUMERIC;
  }
}

} /* extern "C" */
