/* tests/colour/imgload.h — image file → packed RGB for tests (OpenCV behind C). */
#ifndef CS_TESTS_COLOUR_IMGLOAD_H
#define CS_TESTS_COLOUR_IMGLOAD_H
#include <stdint.h>
#ifdef __cplusplus
extern "C" {
#endif
/* Decodes `path` into a malloc'd packed RGB buffer (*w × *h × 3, stride 3·w);
 * NULL when the file cannot be read. The caller frees. */
uint8_t *imgload_rgb (const char *path, int *w, int *h);
/* Connected components (8-connected) of a 0/non-zero mask (w × h, stride w) after a
 * 3×3 opening: up to max_boxes bounding boxes (x, y, w, h) of components with at
 * least min_area pixels, largest first, into boxes[4·i]. Returns their number. */
int imgload_components (const uint8_t *mask, int w, int h, int min_area, int *boxes,
    int max_boxes);
#ifdef __cplusplus
}
#endif
#endif
