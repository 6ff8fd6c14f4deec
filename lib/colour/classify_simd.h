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
 * ((1 << (idx & 31)) − 1)).
 *
 * Appends, in column order, the candidates' columns to xs, their numbers to ids
 * and their colours idx to cols, and returns how many; each of the three must have
 * room for w + 16 entries (a group of 16 is stored whole). *done = the pixels
 * consumed (a multiple of 16): the caller classifies [*done, w) itself. */
__attribute__ ((visibility ("hidden")))
int cs_classify_phase1_avx512 (const uint8_t *p, int w, int bpp, int ro, int go, int bo,
    int bits, const uint32_t *bits32, const uint32_t *rank, uint16_t *xs, uint32_t *ids,
    uint32_t *cols, int *done);

#endif
