/* tools/validate.h — how well a colour model finds its target in labelled images
 * (colorservo-learn --validate), and what makes a model weak.
 *
 * Validation runs what colorclassify runs on every image of a set: the classifier
 * (default configuration, reset per image: the images are stills) and the blob stage,
 * and scores them against the images' YOLO boxes of one class:
 *  - boxes found: a box is found when a connected component of the mask (3×3
 *    opening, ≥ 12 px) has a bounding box with IoU ≥ 0.5 with it; a component that
 *    matches no box is a false detection;
 *  - single target: the blob stage's target is correct when its centre lies in a box;
 *    recall = correct / images with a box, precision = correct / images with a target.
 */
#ifndef CS_TOOLS_VALIDATE_H
#define CS_TOOLS_VALIDATE_H

#include <string>
#include <vector>

#include "colorservo/model.h"

struct cs_validation {
  long images = 0;          /* images scored */
  long with_target = 0;     /* images with at least one box of the class */
  long boxes = 0;           /* boxes of the class */
  long found = 0;           /* boxes matched by a component (IoU ≥ 0.5) */
  long false_det = 0;       /* components matching no box */
  long reported = 0;        /* images where the blob stage reported a target */
  long correct = 0;         /* ...whose centre lies in a box */
  /* the boxes' cores (the inscribed ellipse shrunk to 0.7, boxes wholly in the image
   * with both sides ≥ 8 px): their pixels, those the classifier's decision takes
   * (before any growth) and those it can never take, being achromatic to it
   * (cs_classifier_is_achromatic: below the saturation floor the noise σ sets) */
  long core_pixels = 0, core_detected = 0, core_pale = 0;
};

/* Whether path names an image file by its extension (png, jpg, jpeg, bmp, ppm, pgm,
 * tif, tiff, webp; any case), and whether it is a directory: shared by the tool's
 * input listing and the validation set's. */
bool cs_is_image_path (const std::string &path);
bool cs_is_dir (const std::string &path);

/* The images of dir (its image files and those of its sub-folders, one level down,
 * sorted), each with its label file beside it (same stem, .txt; an image without one
 * has no target). Returns false with *err set when dir holds no image or a label
 * file is malformed. */
bool cs_validation_list (const std::string &dir, std::vector<std::string> *images,
    std::string *err);

/* Scores model m on the images (labels class cls); progress once a second on stderr
 * when progress is true. Returns false with *err set when an image cannot be read
 * or the model is refused by the classifier. */
bool cs_validate (const cs_model *m, const std::vector<std::string> &images, int cls,
    bool progress, cs_validation *v, std::string *err);

/* The same with the label file of images[i] in label_files[i] (a missing file: no
 * target in that image). grow: the single target grown into its shaded part as
 * colorclassify's is (blob.h step 8; the components are scored after it); false:
 * the classifier's decision alone, which is what the noise calibration chooses. */
bool cs_validate_labelled (const cs_model *m, const std::vector<std::string> &images,
    const std::vector<std::string> &label_files, int cls, bool progress, bool grow,
    cs_validation *v, std::string *err);

/* The single target's recall R = correct / with_target, precision P = correct /
 * reported (each 0 when its denominator is) and F1 = 2 R P / (R + P) (0 when both
 * are 0). */
double cs_validation_recall (const cs_validation &v);
double cs_validation_precision (const cs_validation &v);
double cs_validation_f1 (const cs_validation &v);

/* Calibrates m->noise_sigma on labelled images (noise.h "Calibration"): validates m
 * with each σ of cs_noise_cal_sigma (trials[k] receives σ k's figures) and sets the
 * one cs_noise_cal_pick chooses. False with *err set as cs_validate. */
bool cs_calibrate_noise (cs_model *m, const std::vector<std::string> &images,
    const std::vector<std::string> &label_files, int cls, bool progress,
    std::vector<cs_validation> *trials, std::string *err);

/* A warning (empty: none) when the calibration's choice is not firm: another σ of the
 * grid, not a neighbour of the chosen one in the grid, scores an F1 within one
 * standard error of the chosen σ's, se = √(F1 (1 − F1) / n) with n the images with a
 * target (the binomial error of a share over n images). The F1 curve is then flat
 * between two different σ, and which one the images pick is chance: a one-pixel change
 * of the learning patches flipped RoboCup Bangkok's 44 images from σ 24 to 4
 * (docs/detection-experiments.md). The warning names the best such rival (equal
 * F1: the smaller σ). trials as cs_calibrate_noise fills them. */
std::string cs_calibration_warning (const std::vector<cs_validation> &trials,
    double chosen_sigma);

/* A warning (empty: none) when more than a quarter of the boxes' core pixels in v
 * are achromatic to the classifier (v.core_pale / v.core_pixels > 0.25): those
 * colours are never target at this noise σ, so a camera or light that shows the
 * target paler than the learning images do loses it (where RoboCup's balls go:
 * docs/detection-experiments.md). */
std::string cs_pale_warning (const cs_validation &v, double sigma);

/* Warnings about a learned model, one line each (empty: none):
 *  - low chroma: every condition's mean chroma below 0.15 (a near-grey target, whose
 *    l1l2l3 is noise-bound);
 *  - too narrow: a principal condition (weight ≥ 0.1) whose (l1, l3) spread is below
 *    0.01 on both axes or whose chroma spread is below 0.03 (it will miss the target
 *    under another light, camera or white balance: learn from more varied frames);
 *  - on the background: claimed, the fraction of a learning frame outside the target's
 *    region (grown by its size each way) that the classifier takes as target,
 *    above 0.1 (the region may be on the background, or the target's colour is all
 *    over the scene). claimed < 0 skips that check. */
std::vector<std::string> cs_model_warnings (const cs_model *m, double claimed);

#endif
