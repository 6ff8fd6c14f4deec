/* lib/colour/classify_simd.h — the classifier's kernels that live in files of their
 * own, one instruction set per file (compiled with that set's flags by
 * lib/colour/meson.build, called by classify.c only when the CPU has it). Internal:
 * not installed. */
#ifndef CS_COLOUR_CLASSIFY_SIMD_H
#define CS_COLOUR_CLASSIFY_SIMD_H

#include <stdint.h>

/* Phase 1 of one row: which pixels are candidates, and their table numbers.
 *
 * p: the row's first pixel, w pixels of bpp (3 or 4) bytes, the channels at byte
 * offsets ro, go, bo. A pixel's colour is its quantised RGB index
 *   idx = (r >> s) << 2b | (g >> s) << b | (b >> s),  s = 8 − b, b = bits,
 * a candidate when bit idx of the bit table bits32 is set (bit idx & 31 of word
 * idx >> 5), and its number is rank[idx >> 5] + popcount(bits32[idx >> 5] &
 * ((1 << (idx & 31)) − 1)). coarse (64 bytes) has bit c = (R>>5)<<6 | (G>>5)<<3 |
 * (B>>5) set when a candidate lies in that cube of 8-bit RGB: a superset of bits32
 * (bits ≥ 3), looked up in registers, so a group of 16 pixels outside it skips the
 * table's gather (same results).
 *
 * Appends, in column order, the candidates' columns to xs, their numbers to ids
 * and their colours idx to cols, and returns how many; each of the three must have
 * room for w + 16 entries (a group of 16 is stored whole). *done = the pixels
 * consumed (a multiple of 16): the caller classifies [*done, w) itself. */
__attribute__ ((visibility ("hidden")))
int cs_classify_phase1_avx512 (const uint8_t *p, int w, int bpp, int ro, int go, int bo,
    int bits, const uint32_t *bits32, const uint32_t *rank, const uint8_t *coarse,
    uint16_t *xs, uint32_t *ids, uint32_t *cols, int *done);

/* Everything phase 2 reads and writes for one row (classify.c's classify_row fills
 * it). */
typedef struct {
  const int *cw;             /* the candidate table as 32-bit words: 8 per entry (K = 4:
                                lik[0..3] as floats, the 4 conditions as bytes, bin,
                                lik[0] again, bin | l0 << CS_LUT_L_SHIFT) or 4 (K = 2,
                                at most two conditions: lik[0], lik[1], l0 | l1 << 8,
                                bin); lik sorted, largest first */
  const uint32_t *ids;       /* candidate numbers, m of them */
  const uint16_t *xs;        /* their columns in the row (relative to x0), rising */
  const float *rho, *hist;   /* ρ per (cell, condition) (≤ 1); background histogram */
  int32_t *votes;            /* per (cell, condition) */
  uint16_t *ccnt;            /* per map cell c of the row, ccnt[c]: its candidates */
  uint32_t *fbin;            /* this row's part of fc_bin */
  uint8_t *prob, *mask;      /* the row's outputs (NULL: not wanted) */
  int8_t *light;
  int cell_row, n, store_fc; /* first map cell of the row, N_LS, store fbin/ccnt */
  float p_o, thr, bg_a, bg_b;
  int x0;                    /* the row's first column in the frame */
  float inv_cell;            /* 1 / map_cell */
  const uint32_t *lut;       /* NULL, or per candidate number its result in a cell whose
                                ρ row is the uniform map's (CS_LUT_* fields below) */
  const uint8_t *uni;        /* with lut: per map cell, 1 when its ρ row is that row */
  int cleared;               /* the row's outputs already hold the cleared values
                                (retain_outputs): the fused kernel stores only the
                                groups with a candidate */
} row_ctx;

/* A candidate's result where ρ is the uniform map's row, the same for every such
 * cell (classify.c builds it per call from the histogram, p(o) and the floor): the
 * bin (< 2^17), the winning condition l̂, target (post ≥ thr) and 255 − prob. Masked
 * with CS_LUT_FBIN it is the fbin word. */
#define CS_LUT_L_SHIFT 17
#define CS_LUT_TARGET (1u << 22)
#define CS_LUT_FBIN 0xff01ffffu

/* A row's pixels and the candidate tables, for the fused kernel (as phase 1's
 * parameters; wr: per 32 colours, the bits32 word | the rank << 32). */
typedef struct {
  const uint8_t *p;
  int w, bpp, ro, go, bo, bits;
  const uint64_t *wr;
} row_pixels;

/* What the fused kernel found in a row: candidates m, target pixels nt, their
 * row-relative Σx, Σx², and first and last column (−1 / −1 without one). */
typedef struct {
  long m, nt;
  int64_t sx, sxx;
  int first, last;
} row_found;

/* Phase 2 of one row with AVX-512, 16 candidates at a time: for candidate i (column
 * c = cell_row + ⌊(x0 + xs[i] + ½)·inv_cell⌋ in float, entry e = cw[ids[i]]):
 *   t_k = lik_k · ρ(c, l_k),  (best, l̂) = max_k t_k (ties to the lower slot),
 *   post = p_o·best / (p_o·best + bg_a·hist[bin] + bg_b),  target = post ≥ thr,
 *   prob = ⌊255·post + ½⌋, mask = 255·target, light = target ? l̂ : −1,
 *   votes[c·n + l̂] += target, ccnt[c] += 1, fbin = bin | (255 − prob) << 24,
 * every operation in float, in this order, unfused: bit for bit the scalar loop's.
 * Where rc->lut is set and every cell of the 16 lanes has the uniform map's ρ row
 * (rc->uni), the group's results are read from rc->lut instead (the same bits).
 * Adds the target pixels to *nt and their row-relative Σx, Σx² to *sx, *sxx.
 * Returns the candidates done (a multiple of 16); the caller does the rest. */
__attribute__ ((visibility ("hidden")))
int cs_classify_phase2_avx512 (const row_ctx *rc, int m, long *nt, int64_t *sx,
    int64_t *sxx);

/* Phases 1 and 2 fused, for rows dense with candidates: the pixels of px, 16 at a
 * time, each group's candidates evaluated in place (phase 2's formulas, bit for
 * bit; rc->lut where the group's cells are uniform) and all 16 outputs written with
 * one store per plane (non-candidates prob 0, mask 0, light −1). rc->ids and rc->xs
 * are not used; the candidates' fbin words are appended to rc->fbin in column order
 * (rc->store_fc must be set and fbin must have room for the row's candidates + 16)
 * and counted per cell in rc->ccnt. Returns the pixels done (a multiple of 16); the
 * caller classifies the rest. */
__attribute__ ((visibility ("hidden")))
int cs_classify_row_dense_avx512 (const row_pixels *px, const row_ctx *rc, row_found *out);

/* The per-call part of classify.c's build_lut with AVX-512: for id < n, from the
 * MAP term best[id] and lb[id] = bin | l̂ << CS_LUT_L_SHIFT, post = p_o·best /
 * (p_o·best + bg_a·hist[bin] + bg_b) and lut[id] = lb | CS_LUT_TARGET (post ≥ thr) |
 * (255 − ⌊255·post + ½⌋) << 24, bit for bit the scalar loop's. */
__attribute__ ((visibility ("hidden")))
void cs_lut_posteriors_avx512 (const float *best, const uint32_t *lb, const float *hist,
    long n, float p_o, float bg_a, float bg_b, float thr, uint32_t *lut);

/* ccnt[c] += 1 for each lane j of k (lanes rising, n of them) with cell cells[j]:
 * the vector paths' count where a group's lanes straddle map cells. */
static inline void
cs_count_cells (uint16_t *ccnt, const int32_t *cells, unsigned k, int n)
{
  for (int j = 0; j < n; j++)
    ccnt[cells[j]] += (uint16_t) ((k >> j) & 1);
}

#endif
