#include "prep/torchscript_segmenter.h"

#include <torch/script.h>
#include <torch/torch.h>

#include <mutex>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"
#include "core/zip.h"

namespace toi::prep {
namespace {

class TorchscriptSegmenter : public Segmenter {
 public:
  TorchscriptSegmenter(const std::string& file, int threads, int size)
      : file_(file), threads_(threads), size_(size) {
    const std::string bytes = read_file(file);
    // torch::jit::load skips the zip's CRC-32 checks: a truncated or bit-flipped file would load
    // other code or other weights. Verify the container first (an error naming the file).
    if (!looks_like_zip(bytes)) throw Error(file, 0, "not a TorchScript model (expected a zip archive)");
    read_zip_index(bytes, file);
    try {
      std::istringstream in(bytes);  // exactly the verified bytes
      module_ = torch::jit::load(in);
    } catch (const std::exception& e) {
      throw Error(file, 0, std::string("cannot load TorchScript model: ") + e.what());
    }
    module_.eval();
    hash_ = fnv1a_hex(bytes);
  }

  cv::Mat segment(const cv::Mat& frame_rgb) override {
    CV_Assert(frame_rgb.type() == CV_8UC3);
    std::lock_guard<std::mutex> lock(mutex_);
    at::set_num_threads(std::max(1, threads_));
    cv::Mat input = frame_rgb;
    if (size_ > 0 && (frame_rgb.cols != size_ || frame_rgb.rows != size_))
      cv::resize(frame_rgb, input, cv::Size(size_, size_), 0, 0, cv::INTER_AREA);
    cv::Mat f;
    input.convertTo(f, CV_32FC3, 1.0 / 255.0);
    torch::NoGradGuard no_grad;
    auto x = torch::from_blob(f.data, {1, f.rows, f.cols, 3}, torch::kFloat32)
                 .permute({0, 3, 1, 2})
                 .contiguous();
    const auto mean = torch::tensor({0.485f, 0.456f, 0.406f}).view({1, 3, 1, 1});
    const auto std = torch::tensor({0.229f, 0.224f, 0.225f}).view({1, 3, 1, 1});
    x = (x - mean) / std;
    torch::jit::IValue out;
    try {
      out = module_.forward({x});
    } catch (const std::exception& e) {
      throw Error(file_, 0, std::string("model forward failed: ") + e.what());
    }
    torch::Tensor logits;
    if (out.isTensor()) {
      logits = out.toTensor();
    } else if (out.isGenericDict()) {
      auto dict = out.toGenericDict();
      if (!dict.contains("out"))
        throw Error(file_, 0, "model returned a dict without key \"out\" (expected logits there)");
      logits = dict.at("out").toTensor();
    } else {
      throw Error(file_, 0, "model returned neither a tensor nor a dict with key \"out\"");
    }
    if (logits.dim() != 4 || logits.size(0) != 1 || logits.size(1) != kNumCityscapesClasses)
      throw Error(file_, 0, "model output has shape " + shape_string(logits) +
                                " (expected [1, 19, H, W] Cityscapes logits)");
    logits = logits.to(torch::kFloat32);
    if (logits.size(2) != frame_rgb.rows || logits.size(3) != frame_rgb.cols)
      logits = torch::nn::functional::interpolate(
          logits, torch::nn::functional::InterpolateFuncOptions()
                      .size(std::vector<int64_t>{frame_rgb.rows, frame_rgb.cols})
                      .mode(torch::kBilinear)
                      .align_corners(false));
    auto ids = logits.argmax(1).squeeze(0).to(torch::kUInt8).contiguous();
    cv::Mat labels(frame_rgb.rows, frame_rgb.cols, CV_8UC1);
    std::memcpy(labels.data, ids.data_ptr<uint8_t>(), labels.total());
    return labels;
  }

  std::string describe() const override { return "torchscript:" + file_ + "#" + hash_; }

 private:
  static std::string shape_string(const torch::Tensor& t) {
    std::string s = "[";
    for (int64_t i = 0; i < t.dim(); ++i) s += (i ? ", " : "") + std::to_string(t.size(i));
    return s + "]";
  }
  std::string file_, hash_;
  int threads_, size_;
  torch::jit::Module module_;
  std::mutex mutex_;
};

}  // namespace

std::unique_ptr<Segmenter> make_torchscript_segmenter(const std::string& file, int threads,
                                                      int segmenter_size) {
  if (!file_exists(file)) throw Error(file, 0, "TorchScript model file not found");
  return std::make_unique<TorchscriptSegmenter>(file, threads, segmenter_size);
}

}  // namespace toi::prep
