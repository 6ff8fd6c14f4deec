/* lib/colour/classify_avx512.c — the classifier's phases 1 (which pixels of a row are
 * candidates, and their table numbers) and 2 (their posteriors, eq. 10–11) with
 * AVX-512, 16 at a time. Built with the AVX-512 flags (lib/colour/meson.build);
 * called only when the CPU has them (classify.c checks at create time). The contract and the table layout are
 * classify_simd.h's; the results are the AVX2 and the scalar paths', bit for bit
 * (this file is compiled with -ffp-contract=off: no multiply-add is fused). */
#include "classify_simd.h"

#include <immintrin.h>

#define COARSE_HOLD 4

/* The 16 pixels at x of a row of w pixels of bpp (3 or 4) bytes, one 32-bit lane
 * each (bpp 3: lane i's bytes 0..2 are the pixel's, byte 3 zero). Packed 3-byte
 * pixels take a plain 64-byte load while it lies within the row, else a masked one
 * of the 48 bytes (slower: masked loads cost ~15 % of the fused kernel's time on an
 * AMD EPYC). */
static inline __attribute__ ((always_inline)) __m512i
pixels16 (const uint8_t *p, int x, int w, int bpp)
{
  if (bpp != 3)
    return _mm512_loadu_si512 ((const void *) (p + 4 * (size_t) x));
  const __m512i spread = _mm512_set_epi8 (0, 47, 46, 45, 0, 44, 43, 42, 0, 41, 40, 39,
      0, 38, 37, 36, 0, 35, 34, 33, 0, 32, 31, 30, 0, 29, 28, 27, 0, 26, 25, 24,
      0, 23, 22, 21, 0, 20, 19, 18, 0, 17, 16, 15, 0, 14, 13, 12, 0, 11, 10, 9,
      0, 8, 7, 6, 0, 5, 4, 3, 0, 2, 1, 0);
  return _mm512_maskz_permutexvar_epi8 (0x7777777777777777ULL, spread, 3 * x + 64 <= 3 * w
      ? _mm512_loadu_si512 ((const void *) (p + 3 * (size_t) x))
      : _mm512_maskz_loadu_epi8 (0x0000ffffffffffffULL, p + 3 * (size_t) x));
}

/* The shift counts and mask of a row's quantisation (made once per row, outside
 * the loops: built inside them they cost the sparse phase 1 ~12 %). */
typedef struct {
  __m128i r, g, b, sr, sg;
  __m512i lm;
} colour_shifts;

static inline colour_shifts
colour_shifts_of (int ro, int go, int bo, int bits)
{
  const int shift = 8 - bits;
  const colour_shifts c = { _mm_cvtsi32_si128 (8 * ro + shift),
    _mm_cvtsi32_si128 (8 * go + shift), _mm_cvtsi32_si128 (8 * bo + shift),
    _mm_cvtsi32_si128 (2 * bits), _mm_cvtsi32_si128 (bits),
    _mm512_set1_epi32 ((1 << bits) - 1) };
  return c;
}

/* The lanes' quantised colours (classify_simd.h: idx = (r >> s) << 2b | (g >> s) << b
 * | (b >> s), s = 8 − b). */
static inline __attribute__ ((always_inline)) __m512i
colour16 (__m512i v, const colour_shifts *c)
{
  const __m512i r = _mm512_and_si512 (_mm512_srl_epi32 (v, c->r), c->lm);
  const __m512i g = _mm512_and_si512 (_mm512_srl_epi32 (v, c->g), c->lm);
  const __m512i b = _mm512_and_si512 (_mm512_srl_epi32 (v, c->b), c->lm);
  return _mm512_or_si512 (_mm512_or_si512 (_mm512_sll_epi32 (r, c->sr),
          _mm512_sll_epi32 (g, c->sg)), b);
}

int
cs_classify_phase1_avx512 (const uint8_t *p, int w, int bpp, int ro, int go, int bo,
    int bits, const uint32_t *bits32, const uint32_t *rank, const uint8_t *coarse,
    uint16_t *xs, uint32_t *ids, uint32_t *cols, int *done)
{
  const __m512i ctab = _mm512_loadu_si512 ((const void *) coarse);
  const __m128i c_r = _mm_cvtsi32_si128 (8 * ro + 5), c_g = _mm_cvtsi32_si128 (8 * go + 5);
  const __m128i c_b = _mm_cvtsi32_si128 (8 * bo + 5);
  const __m512i seven = _mm512_set1_epi32 (7), ffv = _mm512_set1_epi32 (0xff);
  const colour_shifts cq = colour_shifts_of (ro, go, bo, bits);
  const __m512i m31 = _mm512_set1_epi32 (31), one = _mm512_set1_epi32 (1);
  const __m512i iota = _mm512_setr_epi32 (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13,
      14, 15);
  int m = 0, x = 0, hold = 0;
  for (; x + 16 <= w; x += 16) {
    const __m512i v = pixels16 (p, x, w, bpp);
    /* the coarse cube first: byte (R>>5)<<3 | (G>>5) of the 64-byte table (a byte
     * permute of the register), bit B>>5 of it; a group of 16 outside every
     * candidate's cube skips the table. Candidates come in runs (a target, a
     * look-alike): after a group that passes, the next COARSE_HOLD go straight to
     * the table, where the test would cost more than it saves. */
    __mmask16 kc = 0xffff;
    if (hold == 0) {
      const __m512i cbyte = _mm512_or_si512 (_mm512_slli_epi32 (_mm512_and_si512 (
                  _mm512_srl_epi32 (v, c_r), seven), 3), _mm512_and_si512 (
              _mm512_srl_epi32 (v, c_g), seven));
      const __m512i cword = _mm512_and_si512 (_mm512_permutexvar_epi8 (cbyte, ctab), ffv);
      kc = _mm512_test_epi32_mask (cword, _mm512_sllv_epi32 (one,
              _mm512_and_si512 (_mm512_srl_epi32 (v, c_b), seven)));
      if (!kc)
        continue;
      hold = COARSE_HOLD;
    } else {
      hold--;
    }
    const __m512i idx = colour16 (v, &cq);
    const __m512i wi = _mm512_srli_epi32 (idx, 5);
    const __m512i bit = _mm512_sllv_epi32 (one, _mm512_and_si512 (idx, m31));
    const __m512i word = kc == 0xffff ? _mm512_i32gather_epi32 (wi, (const void *) bits32,
        4) : _mm512_mask_i32gather_epi32 (_mm512_setzero_si512 (), kc, wi,
        (const void *) bits32, 4);
    const __mmask16 k = _mm512_test_epi32_mask (word, bit);
    if (k) {
      /* a candidate's number: the rank of its 32-colour word plus the set bits of
       * the word below its own */
      const __m512i pc = _mm512_popcnt_epi32 (_mm512_and_si512 (word,
              _mm512_sub_epi32 (bit, one)));
      const __m512i ci = _mm512_add_epi32 (_mm512_mask_i32gather_epi32 (
              _mm512_setzero_si512 (), k, wi, (const void *) rank, 4), pc);
      /* left-pack the candidate lanes in registers and store all 16 (the scratch
       * rows have room): only popcount(k) of them are kept */
      _mm512_storeu_si512 ((void *) (ids + m), _mm512_maskz_compress_epi32 (k, ci));
      _mm512_storeu_si512 ((void *) (cols + m), _mm512_maskz_compress_epi32 (k, idx));
      _mm256_storeu_si256 ((__m256i *) (xs + m), _mm512_cvtepi32_epi16 (
              _mm512_maskz_compress_epi32 (k, _mm512_add_epi32 (_mm512_set1_epi32 (x),
                      iota))));
      m += __builtin_popcount ((unsigned) k);
    }
  }
  *done = x;
  return m;
}

/* Words w and w + 1 of the lanes k's table entries (w = the lanes' word indices into
 * cw, 4-byte aligned pairs), as two 64-bit gathers of 8: *a = word w, *b = w + 1
 * (0 off k). */
static inline __attribute__ ((always_inline)) void
gather_pair (const int *cw, __m512i w, __mmask16 k, __m512i *a, __m512i *b)
{
  const __m512i z = _mm512_setzero_si512 ();
  const __m512i qa = _mm512_mask_i32gather_epi64 (z, (__mmask8) k,
      _mm512_castsi512_si256 (w), (const void *) cw, 4);
  const __m512i qb = _mm512_mask_i32gather_epi64 (z, (__mmask8) (k >> 8),
      _mm512_extracti64x4_epi64 (w, 1), (const void *) cw, 4);
  const __m512i even = _mm512_setr_epi32 (0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24,
      26, 28, 30);
  *a = _mm512_permutex2var_epi32 (qa, even, qb);
  *b = _mm512_permutex2var_epi32 (qa, _mm512_add_epi32 (even, _mm512_set1_epi32 (1)), qb);
}

/* The MAP over a candidate's K table slots with its cell's ρ (eq. 10–11) and the
 * posterior, for the lanes of k (the others: post 0). id: the candidates' numbers
 * times the entry's words; one_cell: the 16 lanes share cell c0 and N_LS ≤ 16, so ρ
 * is a permute of that cell's row. Returns the posterior; *blp = l̂, *binp = bin. */
static inline __attribute__ ((always_inline)) __m512
post16 (const row_ctx *rc, __m512i id, __m512i cell, __mmask16 k, int one_cell, int c0,
    const int K, __m512i *blp, __m512i *binp)
{
  const int *const cw = rc->cw;
  const int n = rc->n;
  const __mmask16 rho_lanes = (__mmask16) (n >= 16 ? 0xffff : (1u << n) - 1u);
  const __m512i ff = _mm512_set1_epi32 (0xff), z = _mm512_setzero_si512 ();
  const __m512 zf = _mm512_setzero_ps ();
  const __m512i rbase = _mm512_mullo_epi32 (cell, _mm512_set1_epi32 (n));
  const __m512 rrow = one_cell ? _mm512_maskz_loadu_ps (rho_lanes, rc->rho + (size_t) c0
      * n) : zf;
#define RHO_OF(L) (one_cell ? _mm512_permutexvar_ps ((L), rrow) \
    : _mm512_mask_i32gather_ps (zf, k, _mm512_add_epi32 (rbase, (L)), (const void *) rc->rho, 4))
  __m512i lpk = z, bin, l0;
  __m512 lik0;
  if (K == 2) {
    /* the conditions and the bin in one 64-bit word (cand2_t's last two) */
    gather_pair (cw, _mm512_add_epi32 (id, _mm512_set1_epi32 (2)), k, &lpk, &bin);
    l0 = _mm512_and_si512 (lpk, ff);
    lik0 = _mm512_mask_i32gather_ps (zf, k, id, (const void *) cw, 4);
  } else {
    /* slot 0's likelihood and bin | l0 << CS_LUT_L_SHIFT: cand_t's last two words */
    __m512i lk, bl0;
    gather_pair (cw, _mm512_add_epi32 (id, _mm512_set1_epi32 (6)), k, &lk, &bl0);
    lik0 = _mm512_castsi512_ps (lk);
    bin = _mm512_and_si512 (bl0, _mm512_set1_epi32 ((1 << CS_LUT_L_SHIFT) - 1));
    l0 = _mm512_srli_epi32 (bl0, CS_LUT_L_SHIFT);
  }
  const __m512 h = _mm512_mask_i32gather_ps (zf, k, bin, (const void *) rc->hist, 4);
  const __m512 r0 = RHO_OF (l0);
  const __m512 t0 = _mm512_mul_ps (lik0, r0);
  __m512 best = t0;
  __m512i bl = l0;
  /* where ρ(l0) = 1 slot 0 wins (lik sorted, ρ ≤ 1): the other slots are not read */
  if (_mm512_mask_cmp_ps_mask (k, r0, _mm512_set1_ps (1.0f), _CMP_EQ_OQ) != k) {
    /* K = 4: words 1–2 (lik[1], lik[2]) and 3–4 (lik[3], the conditions) in pairs */
    __m512i lk1 = z, lk2 = z, lk3 = z;
    if (K > 2) {
      gather_pair (cw, _mm512_add_epi32 (id, _mm512_set1_epi32 (1)), k, &lk1, &lk2);
      gather_pair (cw, _mm512_add_epi32 (id, _mm512_set1_epi32 (3)), k, &lk3, &lpk);
    } else {
      lk1 = _mm512_mask_i32gather_epi32 (z, k, _mm512_add_epi32 (id, _mm512_set1_epi32 (1)),
          (const void *) cw, 4);
    }
    const __m512i l1 = _mm512_and_si512 (_mm512_srli_epi32 (lpk, 8), ff);
    const __m512 t1 = _mm512_mul_ps (_mm512_castsi512_ps (lk1), RHO_OF (l1));
    const __mmask16 g01 = _mm512_cmp_ps_mask (t1, t0, _CMP_GT_OQ);
    best = _mm512_mask_blend_ps (g01, t0, t1);
    bl = _mm512_mask_blend_epi32 (g01, l0, l1);
    if (K > 2) {
      const __m512i l2 = _mm512_and_si512 (_mm512_srli_epi32 (lpk, 16), ff);
      const __m512i l3 = _mm512_srli_epi32 (lpk, 24);
      const __m512 t2 = _mm512_mul_ps (_mm512_castsi512_ps (lk2), RHO_OF (l2));
      const __m512 t3 = _mm512_mul_ps (_mm512_castsi512_ps (lk3), RHO_OF (l3));
      const __mmask16 g23 = _mm512_cmp_ps_mask (t3, t2, _CMP_GT_OQ);
      const __m512 b23 = _mm512_mask_blend_ps (g23, t2, t3);
      const __m512i l23 = _mm512_mask_blend_epi32 (g23, l2, l3);
      const __mmask16 g = _mm512_cmp_ps_mask (b23, best, _CMP_GT_OQ);
      best = _mm512_mask_blend_ps (g, best, b23);
      bl = _mm512_mask_blend_epi32 (g, bl, l23);
    }
  }
#undef RHO_OF
  const __m512 pt = _mm512_mul_ps (_mm512_set1_ps (rc->p_o), best);
  const __m512 bg = _mm512_add_ps (_mm512_mul_ps (_mm512_set1_ps (rc->bg_a), h),
      _mm512_set1_ps (rc->bg_b));
  *blp = bl;
  *binp = bin;
  return _mm512_maskz_div_ps (k, pt, _mm512_add_ps (pt, bg));
}

/* The lanes' cells c0..c15 (rising, consecutive) all have the uniform map's ρ row. */
static inline int
all_uniform (const row_ctx *rc, int c0, int c15)
{
  if (!rc->lut)
    return 0;
  for (int c = c0; c <= c15; c++)
    if (!rc->uni[c])
      return 0;
  return 1;
}

/* One group's results: from the uniform-row table where every lane's cell has that
 * row, else post16. k: the candidate lanes, id their numbers. Sets *tm (target
 * lanes), *bl (l̂), *pq (⌊255·post + ½⌋, 0 off k) and *fb (the fbin word). */
static inline __attribute__ ((always_inline)) void
group16 (const row_ctx *rc, __m512i id, __m512i cell, __mmask16 k, const int K,
    __mmask16 *tm, __m512i *bl, __m512i *pq, __m512i *fb)
{
  const int c0 = _mm_cvtsi128_si32 (_mm512_castsi512_si128 (cell));
  const int c15 = _mm_extract_epi32 (_mm512_extracti32x4_epi32 (cell, 3), 3);
  const __m512i i255 = _mm512_set1_epi32 (255);
  if (all_uniform (rc, c0, c15)) {
    const __m512i w = _mm512_mask_i32gather_epi32 (_mm512_setzero_si512 (), k, id,
        (const void *) rc->lut, 4);
    *tm = _mm512_mask_test_epi32_mask (k, w, _mm512_set1_epi32 ((int) CS_LUT_TARGET));
    *bl = _mm512_and_si512 (_mm512_srli_epi32 (w, CS_LUT_L_SHIFT), _mm512_set1_epi32 (31));
    *pq = _mm512_maskz_sub_epi32 (k, i255, _mm512_srli_epi32 (w, 24));
    *fb = _mm512_and_si512 (w, _mm512_set1_epi32 ((int) CS_LUT_FBIN));
    return;
  }
  __m512i bin;
  const __m512 post = post16 (rc, _mm512_slli_epi32 (id, K == 2 ? 2 : 3), cell, k,
      c0 == c15 && rc->n <= 16, c0, K, bl, &bin);
  *tm = _mm512_mask_cmp_ps_mask (k, post, _mm512_set1_ps (rc->thr), _CMP_GE_OQ);
  *pq = _mm512_cvttps_epi32 (_mm512_add_ps (_mm512_mul_ps (post, _mm512_set1_ps (255.0f)),
          _mm512_set1_ps (0.5f)));
  *fb = _mm512_or_si512 (bin, _mm512_slli_epi32 (_mm512_sub_epi32 (i255, *pq), 24));
}

/* The map cells of 16 row-relative columns xv: ⌊(x0 + x + ½)·(1/map_cell)⌋ in float
 * (exact for columns < 2^21), plus the row's first cell. */
static inline __m512i
cells16 (const row_ctx *rc, __m512i xv)
{
  return _mm512_add_epi32 (_mm512_set1_epi32 (rc->cell_row), _mm512_cvttps_epi32 (
          _mm512_mul_ps (_mm512_add_ps (_mm512_cvtepi32_ps (_mm512_add_epi32 (xv,
                          _mm512_set1_epi32 (rc->x0))), _mm512_set1_ps (0.5f)),
              _mm512_set1_ps (rc->inv_cell))));
}

/* Votes of the target lanes tm into their (cell, l̂) slots; blt = l̂ there, −1
 * elsewhere. */
static inline void
vote16 (const row_ctx *rc, __m512i cell, __m512i blt, __mmask16 tm)
{
  if (!tm)
    return;
  const int n = rc->n;
  const int c0 = _mm_cvtsi128_si32 (_mm512_castsi512_si128 (cell));
  const int c15 = _mm_extract_epi32 (_mm512_extracti32x4_epi32 (cell, 3), 3);
  int32_t ls[16];
  if (c0 == c15) {
    /* one cell: count the target lanes per condition, a compare per condition
     * present (usually one or two). The masks go to plain unsigned ints at once: a
     * __mmask16 kept as such was miscompiled by GCC 12's -O1 ASan build (spilled 16
     * bits wide, read back 32; scripts/sanitize.sh) */
    int32_t *vc = rc->votes + (size_t) c0 * n;
    unsigned left = _cvtmask16_u32 (tm);
    for (int l = 0; l < n && left; l++) {
      const unsigned ml = _cvtmask16_u32 (_mm512_cmpeq_epi32_mask (blt,
              _mm512_set1_epi32 (l)));
      vc[l] += __builtin_popcount (ml & left);
      left &= ~ml;
    }
  } else {
    _mm512_storeu_si512 ((void *) ls, blt);
    int32_t cs[16];
    _mm512_storeu_si512 ((void *) cs, cell);
    for (int j = 0; j < 16; j++)
      if (tm & (1u << j))
        rc->votes[cs[j] * n + ls[j]]++;
  }
}

/* The outputs of 16 consecutive columns from xa: prob = pq, mask = 255 on the
 * target lanes tm, light = blt; one 16-byte store per plane. */
static inline void
store16 (const row_ctx *rc, int xa, __m512i pq, __mmask16 tm, __m512i blt)
{
  if (rc->prob)
    _mm_storeu_si128 ((__m128i *) (rc->prob + xa), _mm512_cvtepi32_epi8 (pq));
  if (rc->mask)
    _mm_storeu_si128 ((__m128i *) (rc->mask + xa), _mm512_cvtepi32_epi8 (
            _mm512_maskz_mov_epi32 (tm, _mm512_set1_epi32 (0xff))));
  if (rc->light)
    _mm_storeu_si128 ((__m128i *) (rc->light + xa), _mm512_cvtepi32_epi8 (blt));
}

/* The candidate lanes k counted into their cells (rc->ccnt): one add when the 16
 * lanes share a cell (the usual case: map cells are ≥ 16 columns wide in practice),
 * else per lane. */
static inline void
count16 (const row_ctx *rc, __m512i cell, __mmask16 k)
{
  const int c0 = _mm_cvtsi128_si32 (_mm512_castsi512_si128 (cell));
  const int c15 = _mm_extract_epi32 (_mm512_extracti32x4_epi32 (cell, 3), 3);
  const unsigned ku = _cvtmask16_u32 (k);
  if (c0 == c15) {
    rc->ccnt[c0] += (uint16_t) __builtin_popcount (ku);
  } else {
    int32_t cs[16];
    _mm512_storeu_si512 ((void *) cs, cell);
    cs_count_cells (rc->ccnt, cs, ku, 16);
  }
}

/* Σx and Σx² of the target lanes' columns (row-relative: a lane's Σx over a row stays
 * below 2^31), the squares in 64 bits. */
typedef struct {
  __m512i x, xx0, xx1;
} moments16;

static inline void
moments_add (moments16 *a, __m512i xv, __mmask16 tm)
{
  const __m512i xt = _mm512_maskz_mov_epi32 (tm, xv);
  a->x = _mm512_add_epi32 (a->x, xt);
  a->xx0 = _mm512_add_epi64 (a->xx0, _mm512_mul_epu32 (xt, xt));
  const __m512i xo = _mm512_srli_epi64 (xt, 32);
  a->xx1 = _mm512_add_epi64 (a->xx1, _mm512_mul_epu32 (xo, xo));
}

static inline void
moments_sum (const moments16 *a, int64_t *sx, int64_t *sxx)
{
  int32_t lx[16];
  int64_t lxx[16];
  _mm512_storeu_si512 ((void *) lx, a->x);
  _mm512_storeu_si512 ((void *) lxx, a->xx0);
  _mm512_storeu_si512 ((void *) (lxx + 8), a->xx1);
  for (int j = 0; j < 16; j++) {
    *sx += lx[j];
    *sxx += lxx[j];
  }
}

/* Phase 2 for K table slots (2: the compact entries; 4), inlined into the two
 * instances below. */
static inline __attribute__ ((always_inline)) int
phase2_k (const row_ctx *rc, int m, long *nt, int64_t *sx, int64_t *sxx, const int K)
{
  const __m512i minus1 = _mm512_set1_epi32 (-1);
  moments16 acc = { _mm512_setzero_si512 (), _mm512_setzero_si512 (),
    _mm512_setzero_si512 () };
  long ntl = 0;
  int i = 0;
  for (; i + 16 <= m; i += 16) {
    const __m512i id = _mm512_loadu_si512 ((const void *) (rc->ids + i));
    const __m512i xv = _mm512_cvtepu16_epi32 (_mm256_loadu_si256 ((const __m256i *) (rc->xs
                + i)));
    const __m512i cell = cells16 (rc, xv);
    __mmask16 tm;
    __m512i bl, pq, fb;
    group16 (rc, id, cell, 0xffff, K, &tm, &bl, &pq, &fb);
    if (rc->store_fc) {
      count16 (rc, cell, 0xffff);
      _mm512_storeu_si512 ((void *) (rc->fbin + i), fb);
    }
    ntl += __builtin_popcount ((unsigned) tm);
    moments_add (&acc, xv, tm);
    const __m512i blt = _mm512_mask_blend_epi32 (tm, minus1, bl);
    vote16 (rc, cell, blt, tm);
    /* outputs: one 16-byte store per plane when the 16 columns are consecutive */
    const int xa = rc->xs[i];
    if (rc->xs[i + 15] - xa == 15) {
      store16 (rc, xa, pq, tm, blt);
    } else {
      int32_t pqs[16], lts[16];
      _mm512_storeu_si512 ((void *) pqs, pq);
      _mm512_storeu_si512 ((void *) lts, blt);
      for (int j = 0; j < 16; j++) {
        const int xi = rc->xs[i + j];
        if (rc->prob)
          rc->prob[xi] = (uint8_t) pqs[j];
        if (rc->mask)
          rc->mask[xi] = (uint8_t) (((tm >> j) & 1) ? 255 : 0);
        if (rc->light)
          rc->light[xi] = (int8_t) lts[j];
      }
    }
  }
  *nt += ntl;
  moments_sum (&acc, sx, sxx);
  return i;
}

int
cs_classify_phase2_avx512 (const row_ctx *rc, int m, long *nt, int64_t *sx, int64_t *sxx)
{
  return rc->n <= 2 ? phase2_k (rc, m, nt, sx, sxx, 2) : phase2_k (rc, m, nt, sx, sxx, 4);
}

/* The fused kernel's phase-1 half for the 16 pixels at x: which are candidates (k)
 * and their numbers (id). */
typedef struct {
  __mmask16 k;
  __m512i id;
} group_ids;

static inline __attribute__ ((always_inline)) group_ids
group_ids16 (const row_pixels *px, const colour_shifts *cq, int x)
{
  const __m512i one = _mm512_set1_epi32 (1);
  /* no coarse cube test (phase 1's): in a dense row nearly every group passes it,
   * and it would only delay the gather */
  const __m512i idx = colour16 (pixels16 (px->p, x, px->w, px->bpp), cq);
  group_ids g;
  const __m512i wi = _mm512_srli_epi32 (idx, 5);
  const __m512i bit = _mm512_sllv_epi32 (one, _mm512_and_si512 (idx, _mm512_set1_epi32 (31)));
  /* bit word and rank: the two 32-bit halves of wr's 64-bit word */
  __m512i word, rk;
  gather_pair ((const int *) px->wr, _mm512_slli_epi32 (wi, 1), 0xffff, &word, &rk);
  g.k = _mm512_test_epi32_mask (word, bit);
  /* a candidate's number: its word's rank plus the set bits below it in the word */
  g.id = _mm512_add_epi32 (rk, _mm512_popcnt_epi32 (_mm512_and_si512 (word,
              _mm512_sub_epi32 (bit, one))));
  return g;
}

/* The fused kernel for K table slots. The next group's candidates are looked up
 * before this group is evaluated, so their gathers overlap this group's work and
 * survive a mispredicted branch on it. */
static inline __attribute__ ((always_inline)) int
row_dense_k (const row_pixels *px, const row_ctx *rc, row_found *out, const int K)
{
  const int w = px->w;
  const __m512i minus1 = _mm512_set1_epi32 (-1);
  const __m512i iota = _mm512_setr_epi32 (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13,
      14, 15);
  const __m128i z16 = _mm_setzero_si128 (), m16 = _mm_set1_epi8 (-1);
  moments16 acc = { _mm512_setzero_si512 (), _mm512_setzero_si512 (),
    _mm512_setzero_si512 () };
  long m = 0, ntl = 0;
  int first = -1, last = -1, x = 0;
  const colour_shifts cq = colour_shifts_of (px->ro, px->go, px->bo, px->bits);
  group_ids cur = { 0, _mm512_setzero_si512 () };
  if (w >= 16)
    cur = group_ids16 (px, &cq, 0);
  for (; x + 16 <= w; x += 16) {
    const group_ids g = cur;
    if (x + 32 <= w)
      cur = group_ids16 (px, &cq, x + 16);
    const __mmask16 k = g.k;
    if (!k) {
      if (rc->cleared)
        continue;
      if (rc->prob)
        _mm_storeu_si128 ((__m128i *) (rc->prob + x), z16);
      if (rc->mask)
        _mm_storeu_si128 ((__m128i *) (rc->mask + x), z16);
      if (rc->light)
        _mm_storeu_si128 ((__m128i *) (rc->light + x), m16);
      continue;
    }
    const __m512i xv = _mm512_add_epi32 (_mm512_set1_epi32 (x), iota);
    const __m512i cell = cells16 (rc, xv);
    __mmask16 tm;
    __m512i bl, pq, fb;
    group16 (rc, g.id, cell, k, K, &tm, &bl, &pq, &fb);
    count16 (rc, cell, k);
    _mm512_storeu_si512 ((void *) (rc->fbin + m), _mm512_maskz_compress_epi32 (k, fb));
    m += __builtin_popcount ((unsigned) k);
    const __m512i blt = _mm512_mask_blend_epi32 (tm, minus1, bl);
    if (tm) {
      ntl += __builtin_popcount ((unsigned) tm);
      moments_add (&acc, xv, tm);
      vote16 (rc, cell, blt, tm);
      if (first < 0)
        first = x + __builtin_ctz ((unsigned) tm);
      last = x + 31 - __builtin_clz ((unsigned) tm);
    }
    store16 (rc, x, pq, tm, blt);
  }
  out->m = m;
  out->nt = ntl;
  out->sx = out->sxx = 0;
  moments_sum (&acc, &out->sx, &out->sxx);
  out->first = first;
  out->last = last;
  return x;
}

int
cs_classify_row_dense_avx512 (const row_pixels *px, const row_ctx *rc, row_found *out)
{
  return rc->n <= 2 ? row_dense_k (px, rc, out, 2) : row_dense_k (px, rc, out, 4);
}

void
cs_lut_posteriors_avx512 (const float *best, const uint32_t *lb, const float *hist,
    long n, float p_o, float bg_a, float bg_b, float thr, uint32_t *lut)
{
  const __m512 po = _mm512_set1_ps (p_o), ba = _mm512_set1_ps (bg_a);
  const __m512 bb = _mm512_set1_ps (bg_b), th = _mm512_set1_ps (thr);
  const __m512 c255 = _mm512_set1_ps (255.0f), half = _mm512_set1_ps (0.5f);
  const __m512i i255 = _mm512_set1_epi32 (255), bins = _mm512_set1_epi32 (0x1ffff);
  const __m512i target = _mm512_set1_epi32 ((int) CS_LUT_TARGET);
  for (long i = 0; i < n; i += 16) {
    const __mmask16 k = n - i >= 16 ? 0xffff : (__mmask16) ((1u << (unsigned) (n - i)) - 1u);
    const __m512i w = _mm512_maskz_loadu_epi32 (k, (const void *) (lb + i));
    const __m512 h = _mm512_mask_i32gather_ps (_mm512_setzero_ps (), k,
        _mm512_and_si512 (w, bins), (const void *) hist, 4);
    /* posterior (classify.c): pt / (pt + bg_a·h + bg_b), unfused, in that order */
    const __m512 pt = _mm512_mul_ps (po, _mm512_maskz_loadu_ps (k, best + i));
    const __m512 post = _mm512_div_ps (pt, _mm512_add_ps (pt, _mm512_add_ps (_mm512_mul_ps (
                    ba, h), bb)));
    const __mmask16 tm = _mm512_cmp_ps_mask (post, th, _CMP_GE_OQ);
    const __m512i pq = _mm512_cvttps_epi32 (_mm512_add_ps (_mm512_mul_ps (post, c255),
            half));
    __m512i r = _mm512_or_si512 (w, _mm512_slli_epi32 (_mm512_sub_epi32 (i255, pq), 24));
    r = _mm512_mask_or_epi32 (r, tm, r, target);
    _mm512_mask_storeu_epi32 ((void *) (lut + i), k, r);
  }
}
