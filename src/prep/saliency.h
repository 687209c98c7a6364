#pragma once
// Training-free bottom-up saliency (OpenCV contrib's saliency module), scored per object as the
// mean saliency inside its box: the Table 2 row that stands in for the paper's salient-object-
// detection baselines (MENet, A2S, PGNet; docs/baselines.md "Saliency"). OpenCV, no LibTorch.
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "data/types.h"

namespace toi::prep {

// method: spectral (Hou & Zhang's spectral residual) | fine_grained (Montabone & Soto).
// image: [H, W] CV_8UC3 RGB -> [H, W] CV_32F saliency in [0, 1] (divided by its maximum; all
// zeros when the map is flat). Throws toi::Error for another method or an empty image.
cv::Mat saliency_map(const cv::Mat& image, const std::string& method);

// Mean of `map` inside each box (pixels of the map's frame, clipped to it; a box with no pixel
// inside scores 0) -> one value in [0, 1] per box.
std::vector<double> mean_in_boxes(const cv::Mat& map, const std::vector<data::Box>& boxes);

// Reads the frame at `image_path` and scores `boxes` by mean `method` saliency.
std::vector<double> box_saliency(const std::string& image_path, const std::vector<data::Box>& boxes,
                                 const std::string& method);

}  // namespace toi::prep
