/* lib/colour/classify_avx512.c — the classifier's phase 1 (which pixels of a row are
 * candidates, and their table numbers) with AVX-512, 16 pixels at a time. Built with
 * the AVX-512 flags (lib/colour/meson.build); called only when the CPU has them
 * (classify.c checks at create time). The contract and the table layout are
 * classify_simd.h's; the result is the AVX2 and the scalar phase 1's, entry for
 * entry. */
#include "classify_simd.h"

#include <immintrin.h>

int
cs_classify_phase1_avx512 (const uint8_t *p, int w, int bpp, int ro, int go, int bo,
    int bits, const uint32_t *bits32, const uint32_t *rank, uint16_t *xs, uint32_t *ids,
    uint32_t *cols, int *done)
{
  const int shift = 8 - bits;
  const __m128i cr = _mm_cvtsi32_si128 (8 * ro + shift);
  const __m128i cg = _mm_cvtsi32_si128 (8 * go + shift);
  const __m128i cbb = _mm_cvtsi32_si128 (8 * bo + shift);
  const __m128i sr = _mm_cvtsi32_si128 (2 * bits), sg = _mm_cvtsi32_si128 (bits);
  const __m512i lm = _mm512_set1_epi32 ((1 << bits) - 1);
  const __m512i m31 = _mm512_set1_epi32 (31), one = _mm512_set1_epi32 (1);
  const __m512i iota = _mm512_setr_epi32 (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13,
      14, 15);
  /* packed 3-byte pixels → one 32-bit lane each: lane i's bytes 0..2 are bytes
   * 3i..3i+2 of the 48 loaded, byte 3 is zeroed (mask 0x7777...) */
  const __m512i spread = _mm512_set_epi8 (0, 47, 46, 45, 0, 44, 43, 42, 0, 41, 40, 39,
      0, 38, 37, 36, 0, 35, 34, 33, 0, 32, 31, 30, 0, 29, 28, 27, 0, 26, 25, 24,
      0, 23, 22, 21, 0, 20, 19, 18, 0, 17, 16, 15, 0, 14, 13, 12, 0, 11, 10, 9,
      0, 8, 7, 6, 0, 5, 4, 3, 0, 2, 1, 0);
  const __mmask64 keep3 = 0x7777777777777777ULL;
  const __mmask64 first48 = 0x0000ffffffffffffULL;
  int m = 0, x = 0;
  for (; x + 16 <= w; x += 16) {
    __m512i v;
    if (bpp == 3)   /* a masked load reads only the 48 bytes of the 16 pixels */
      v = _mm512_maskz_permutexvar_epi8 (keep3, spread,
          _mm512_maskz_loadu_epi8 (first48, p + 3 * (size_t) x));
    else
      v = _mm512_loadu_si512 ((const void *) (p + 4 * (size_t) x));
    const __m512i r = _mm512_and_si512 (_mm512_srl_epi32 (v, cr), lm);
    const __m512i g = _mm512_and_si512 (_mm512_srl_epi32 (v, cg), lm);
    const __m512i b = _mm512_and_si512 (_mm512_srl_epi32 (v, cbb), lm);
    const __m512i idx = _mm512_or_si512 (_mm512_or_si512 (_mm512_sll_epi32 (r, sr),
            _mm512_sll_epi32 (g, sg)), b);
    const __m512i wi = _mm512_srli_epi32 (idx, 5);
    const __m512i bit = _mm512_sllv_epi32 (one, _mm512_and_si512 (idx, m31));
    const __m512i word = _mm512_i32gather_epi32 (wi, (const void *) bits32, 4);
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
