// tests/colour/imgload.cpp — see imgload.h.
#include "imgload.h"

#include <cstdlib>
#include <algorithm>
#include <cstring>
#include <functional>
#include <vector>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

extern "C" uint8_t *
imgload_rgb (const char *path, int *w, int *h)
{
  cv::Mat bgr = cv::imread (path, cv::IMREAD_COLOR);
  if (bgr.empty ())
    return nullptr;
  cv::Mat rgb;
  cv::cvtColor (bgr, rgb, cv::COLOR_BGR2RGB);
  size_t n = (size_t) rgb.cols * rgb.rows * 3;
  uint8_t *out = static_cast<uint8_t *> (std::malloc (n));
  if (!out)
    return nullptr;
  for (int y = 0; y < rgb.rows; y++)
    std::memcpy (out + (size_t) y * rgb.cols * 3, rgb.ptr (y), (size_t) rgb.cols * 3);
  *w = rgb.cols;
  *h = rgb.rows;
  return out;
}

extern "C" int
imgload_components (const uint8_t *mask, int w, int h, int min_area, int *boxes,
    int max_boxes)
{
  cv::Mat m (h, w, CV_8UC1, const_cast<uint8_t *> (mask)), bin, labels, stats, cents;
  cv::threshold (m, bin, 0, 255, cv::THRESH_BINARY);
  cv::morphologyEx (bin, bin, cv::MORPH_OPEN,
      cv::getStructuringElement (cv::MORPH_RECT, cv::Size (3, 3)));
  int n = cv::connectedComponentsWithStats (bin, labels, stats, cents, 8, CV_32S);
  std::vector<std::pair<int, int>> order;   // (area, label)
  for (int i = 1; i < n; i++)
    if (stats.at<int> (i, cv::CC_STAT_AREA) >= min_area)
      order.push_back ({ stats.at<int> (i, cv::CC_STAT_AREA), i });
  std::sort (order.begin (), order.end (), std::greater<> ());
  int k = 0;
  for (auto &o : order) {
    if (k == max_boxes)
      break;
    boxes[4 * k + 0] = stats.at<int> (o.second, cv::CC_STAT_LEFT);
    boxes[4 * k + 1] = stats.at<int> (o.second, cv::CC_STAT_TOP);
    boxes[4 * k + 2] = stats.at<int> (o.second, cv::CC_STAT_WIDTH);
    boxes[4 * k + 3] = stats.at<int> (o.second, cv::CC_STAT_HEIGHT);
    k++;
  }
  return k;
}
