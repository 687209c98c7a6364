#include "prep/flow.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <immintrin.h>
#include <limits>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/optflow.hpp>
#include <opencv2/video/tracking.hpp>

#include "core/error.h"
#include "core/fs.h"
#include "core/text.h"

namespace toi::prep {

cv::Mat decode_rgb(const std::string& bytes, const std::string& origin) {
  cv::Mat bgr;  // stays empty for an empty file (imdecode asserts on an empty buffer)
  if (!bytes.empty())
    bgr = cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())), cv::IMREAD_COLOR);
  if (bgr.empty()) throw Error(origin, 0, "cannot decode image (expected a PNG/JPEG colour image)");
  cv::Mat rgb;
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return rgb;
}

cv::Mat read_rgb(const std::string& path) {
  if (!file_exists(path)) throw Error(path, 0, "image not found");
  return decode_rgb(read_file(path), path);
}

std::string encode_png(const cv::Mat& image) {
  cv::Mat stored;  // a separate buffer: converting in place would swap the caller's channels
  if (image.channels() == 3) cv::cvtColor(image, stored, cv::COLOR_RGB2BGR);
  else stored = image;
  std::vector<uchar> bytes;
  // Compression level fixed so that the same pixels always give the same bytes.
  if (!cv::imencode(".png", stored, bytes, {cv::IMWRITE_PNG_COMPRESSION, 3}))
    throw Error("cannot encode PNG");
  return std::string(bytes.begin(), bytes.end());
}

void write_rgb_png(const std::string& path, const cv::Mat& rgb) { atomic_write(path, encode_png(rgb)); }

cv::Mat resize_frame(const cv::Mat& frame, int size) {
  if (frame.cols == size && frame.rows == size) return frame.clone();
  cv::Mat out;
  const bool shrink = frame.cols > size && frame.rows > size;
  cv::resize(frame, out, cv::Size(size, size), 0, 0, shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

namespace {

// A pixel's hue (0-179, half degrees of its direction) and value (0-255, its magnitude over
// max_magnitude) in double, the definition: the flow images of `toi prepare` were made so.
void exact_levels(float dx, float dy, double max_magnitude, uint8_t& hue, uint8_t& value) {
  const double mag = std::sqrt(double(dx) * dx + double(dy) * dy);
  double deg = std::atan2(double(dy), double(dx)) * 180.0 / CV_PI;
  if (deg < 0) deg += 360.0;
  hue = uint8_t(int(std::lround(deg / 2.0)) % 180);
  value = uint8_t(std::lround(std::min(mag / max_magnitude, 1.0) * 255.0));
}

// The same in float: atan by an odd polynomial of degree 11 on [0, 1] (max error 1.8e-6 rad,
// 5e-5 of a hue level), folded into the octants, then rounded. A pixel whose hue or value lies
// within kMargin of a rounding boundary is flagged (`exact`), and exact_levels gives its levels
// instead; so is a NaN (it fails every comparison) and a subnormal larger component (whose
// ratio the floor at the smallest normal would change).
constexpr float kMargin = 1e-3f;  // of a level: 20 x the float path's largest error
constexpr float kPi = 3.14159265358979f;
constexpr float kAtan[6] = {0.99997979f, -0.33265480f, 0.19366758f, -0.11664618f, 0.05281933f, -0.01176918f};

void approximate_levels(const float* flow, int64_t n, float value_per_unit, uint8_t* hue, uint8_t* value,
                        uint8_t* exact) {
  constexpr float kSmallest = std::numeric_limits<float>::min();
  for (int64_t i = 0; i < n; ++i) {
    const float dx = flow[2 * i], dy = flow[2 * i + 1];
    const float ax = std::fabs(dx), ay = std::fabs(dy), hi = std::max(ax, ay), lo = std::min(ax, ay);
    const float t = lo / std::max(hi, kSmallest), s = t * t;
    float a = t * (kAtan[0] + s * (kAtan[1] + s * (kAtan[2] + s * (kAtan[3] + s * (kAtan[4] + s * kAtan[5])))));
    a = ay > ax ? 0.5f * kPi - a : a;
    a = std::signbit(dx) ? kPi - a : a;  // atan2's quadrants, -0 included
    a = std::signbit(dy) ? -a : a;
    float h = a * (90.0f / kPi);  // half degrees in (-90, 90]
    h = h < 0.0f ? h + 180.0f : h;
    const float v = std::min(std::sqrt(dx * dx + dy * dy) * value_per_unit, 255.0f);
    exact[i] = !(std::fabs(h - std::floor(h) - 0.5f) >= kMargin) || !(std::fabs(v - std::floor(v) - 0.5f) >= kMargin) ||
               (hi > 0.0f && hi < kSmallest);
    const int q = static_cast<int>(h + 0.5f);
    hue[i] = static_cast<uint8_t>(q >= 180 ? q - 180 : q);
    value[i] = static_cast<uint8_t>(static_cast<int>(v + 0.5f));
  }
}

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// !(|frac(x) - 0.5| >= margin) for 16 values (true for NaN too).
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) inline __mmask16 near_half16(__m512 x, __m512 half,
                                                                                        __m512 margin) {
  const __m512 frac = _mm512_sub_ps(x, _mm512_roundscale_ps(x, _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC));
  return _mm512_cmp_ps_mask(_mm512_abs_ps(_mm512_sub_ps(frac, half)), margin, _CMP_NGE_UQ);
}

// approximate_levels, 16 pixels a step (n % 16 == 0): the same operations, the polynomial in FMAs.
__attribute__((target("avx512f,avx512bw,avx512dq,avx512vl"))) void approximate_levels_avx512(
    const float* flow, int64_t n, float value_per_unit, uint8_t* hue, uint8_t* value, uint8_t* exact) {
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  const __m512i odd = _mm512_add_epi32(even, _mm512_set1_epi32(1));
  const __m512 smallest = _mm512_set1_ps(std::numeric_limits<float>::min()), zero = _mm512_setzero_ps(),
               half = _mm512_set1_ps(0.5f), margin = _mm512_set1_ps(kMargin);
  for (int64_t i = 0; i < n; i += 16) {
    const __m512 lo_half = _mm512_loadu_ps(flow + 2 * i), hi_half = _mm512_loadu_ps(flow + 2 * i + 16);
    const __m512 dx = _mm512_permutex2var_ps(lo_half, even, hi_half), dy = _mm512_permutex2var_ps(lo_half, odd, hi_half);
    const __m512 ax = _mm512_abs_ps(dx), ay = _mm512_abs_ps(dy), hi = _mm512_max_ps(ax, ay), lo = _mm512_min_ps(ax, ay);
    const __m512 t = _mm512_div_ps(lo, _mm512_max_ps(hi, smallest)), s = _mm512_mul_ps(t, t);
    __m512 p = _mm512_set1_ps(kAtan[5]);
    for (int k = 4; k >= 0; --k) p = _mm512_fmadd_ps(p, s, _mm512_set1_ps(kAtan[k]));
    __m512 a = _mm512_mul_ps(t, p);
    a = _mm512_mask_sub_ps(a, _mm512_cmp_ps_mask(ay, ax, _CMP_GT_OQ), _mm512_set1_ps(0.5f * kPi), a);
    a = _mm512_mask_sub_ps(a, _mm512_movepi32_mask(_mm512_castps_si512(dx)), _mm512_set1_ps(kPi), a);
    a = _mm512_mask_sub_ps(a, _mm512_movepi32_mask(_mm512_castps_si512(dy)), zero, a);
    __m512 h = _mm512_mul_ps(a, _mm512_set1_ps(90.0f / kPi));
    h = _mm512_mask_add_ps(h, _mm512_cmp_ps_mask(h, zero, _CMP_LT_OQ), h, _mm512_set1_ps(180.0f));
    const __m512 v = _mm512_min_ps(_mm512_mul_ps(_mm512_sqrt_ps(_mm512_fmadd_ps(dx, dx, _mm512_mul_ps(dy, dy))),
                                                 _mm512_set1_ps(value_per_unit)),
                                   _mm512_set1_ps(255.0f));
    const __mmask16 subnormal = _mm512_cmp_ps_mask(hi, zero, _CMP_GT_OQ) & _mm512_cmp_ps_mask(hi, smallest, _CMP_LT_OQ);
    const __mmask16 flag = near_half16(h, half, margin) | near_half16(v, half, margin) | subnormal;
    __m512i q = _mm512_cvttps_epi32(_mm512_add_ps(h, half));
    q = _mm512_mask_sub_epi32(q, _mm512_cmpge_epi32_mask(q, _mm512_set1_epi32(180)), q, _mm512_set1_epi32(180));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(hue + i), _mm512_cvtusepi32_epi8(q));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(value + i), _mm512_cvtusepi32_epi8(_mm512_cvttps_epi32(_mm512_add_ps(v, half))));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(exact + i), _mm_maskz_set1_epi8(flag, 1));
  }
}
#pragma GCC diagnostic pop

bool cpu_flags_have_avx512() {
  return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}

}  // namespace

// The float path gives every pixel the level the double formula gives (tested against it):
// 2.0 ms in double at 320 x 320, the longer half of the stream's flow-beside-lanes step.
cv::Mat encode_flow(const cv::Mat& flow, double max_magnitude) {
  CV_Assert(flow.type() == CV_32FC2);
  static const bool avx512 = cpu_flags_have_avx512();
  cv::Mat hue(flow.size(), CV_8UC1), value(flow.size(), CV_8UC1), exact(flow.size(), CV_8UC1);
  const auto value_per_unit = static_cast<float>(255.0 / max_magnitude);
  for (int y = 0; y < flow.rows; ++y) {
    const float* f = flow.ptr<float>(y);
    uint8_t *h = hue.ptr<uint8_t>(y), *v = value.ptr<uint8_t>(y), *e = exact.ptr<uint8_t>(y);
    const int64_t vectorised = avx512 ? flow.cols - flow.cols % 16 : 0;
    if (vectorised > 0) approximate_levels_avx512(f, vectorised, value_per_unit, h, v, e);
    approximate_levels(f + 2 * vectorised, flow.cols - vectorised, value_per_unit, h + vectorised, v + vectorised,
                       e + vectorised);
    for (int x = 0; x < flow.cols; ++x)
      if (e[x]) exact_levels(f[2 * x], f[2 * x + 1], max_magnitude, h[x], v[x]);
  }
  cv::Mat hsv, rgb;
  cv::merge(std::vector<cv::Mat>{hue, cv::Mat(flow.size(), CV_8UC1, cv::Scalar(255)), value}, hsv);
  cv::cvtColor(hsv, rgb, cv::COLOR_HSV2RGB);
  return rgb;
}

cv::Mat decode_flow(const cv::Mat& image_rgb, double max_magnitude) {
  CV_Assert(image_rgb.type() == CV_8UC3);
  cv::Mat hsv;
  cv::cvtColor(image_rgb, hsv, cv::COLOR_RGB2HSV);
  cv::Mat flow(image_rgb.size(), CV_32FC2);
  for (int y = 0; y < hsv.rows; ++y) {
    const auto* h = hsv.ptr<cv::Vec3b>(y);
    auto* f = flow.ptr<cv::Vec2f>(y);
    for (int x = 0; x < hsv.cols; ++x) {
      const double angle = h[x][0] * 2.0 * CV_PI / 180.0;
      const double mag = h[x][2] / 255.0 * max_magnitude;
      f[x] = cv::Vec2f(float(mag * std::cos(angle)), float(mag * std::sin(angle)));
    }
  }
  return flow;
}

namespace {
constexpr float kFloMagic = 202021.25f;
}

cv::Mat read_flo(const std::string& path) {
  const std::string bytes = read_file(path);
  if (bytes.size() < 12) throw Error(path, 0, "truncated .flo header (expected 12 bytes)");
  float magic;
  int32_t w, h;
  std::memcpy(&magic, bytes.data(), 4);
  std::memcpy(&w, bytes.data() + 4, 4);
  std::memcpy(&h, bytes.data() + 8, 4);
  if (magic != kFloMagic) throw Error(path, 0, "not a Middlebury .flo file (magic 202021.25 expected)");
  if (w <= 0 || h <= 0 || w > 100000 || h > 100000)
    throw Error(path, 0, "bad .flo size " + std::to_string(w) + "x" + std::to_string(h));
  const size_t need = 12 + size_t(w) * size_t(h) * 8;
  if (bytes.size() != need)
    throw Error(path, 0, "wrong .flo length " + std::to_string(bytes.size()) + " (expected " +
                             std::to_string(need) + ")");
  cv::Mat flow(h, w, CV_32FC2);
  std::memcpy(flow.data, bytes.data() + 12, need - 12);
  return flow;
}

void write_flo(const std::string& path, const cv::Mat& flow) {
  CV_Assert(flow.type() == CV_32FC2 && flow.isContinuous());
  std::string bytes(12 + flow.total() * 8, '\0');
  const int32_t w = flow.cols, h = flow.rows;
  std::memcpy(&bytes[0], &kFloMagic, 4);
  std::memcpy(&bytes[4], &w, 4);
  std::memcpy(&bytes[8], &h, 4);
  std::memcpy(&bytes[12], flow.data, flow.total() * 8);
  atomic_write(path, bytes);
}

double average_endpoint_error(const cv::Mat& flow, const cv::Mat& truth) {
  CV_Assert(flow.type() == CV_32FC2 && truth.type() == CV_32FC2 && flow.size() == truth.size());
  double sum = 0;
  for (int y = 0; y < flow.rows; ++y) {
    const auto* a = flow.ptr<cv::Vec2f>(y);
    const auto* b = truth.ptr<cv::Vec2f>(y);
    for (int x = 0; x < flow.cols; ++x) {
      const double dx = a[x][0] - b[x][0], dy = a[x][1] - b[x][1];
      sum += std::sqrt(dx * dx + dy * dy);
    }
  }
  return sum / double(flow.total());
}

struct FlowEstimator::Impl {
  cv::Ptr<cv::DenseOpticalFlow> dense;  // DIS or TV-L1 (nullptr for Farneback)
};

FlowEstimator::FlowEstimator(const FlowConfig& config, int input_size)
    : impl_(std::make_unique<Impl>()), config_(config), input_size_(input_size) {
  if (config.method == "dis") {
    int preset = cv::DISOpticalFlow::PRESET_FAST;
    if (config.dis_preset == "ultrafast") preset = cv::DISOpticalFlow::PRESET_ULTRAFAST;
    else if (config.dis_preset == "medium") preset = cv::DISOpticalFlow::PRESET_MEDIUM;
    else if (config.dis_preset != "fast") throw Error("prep.flow.dis_preset: unknown preset '" + config.dis_preset + "' (expected ultrafast|fast|medium)");
    impl_->dense = cv::DISOpticalFlow::create(preset);
  } else if (config.method == "tvl1") {
    auto tvl1 = cv::optflow::DualTVL1OpticalFlow::create();
    tvl1->setTau(config.tvl1_tau);
    tvl1->setLambda(config.tvl1_lambda);
    tvl1->setScalesNumber(config.tvl1_scales);
    tvl1->setWarpingsNumber(config.tvl1_warps);
    impl_->dense = tvl1;
  } else if (config.method != "farneback") {
    throw Error("prep.flow.method: unknown method '" + config.method + "' (expected dis|farneback|tvl1)");
  }
}

FlowEstimator::~FlowEstimator() = default;
FlowEstimator::FlowEstimator(FlowEstimator&&) noexcept = default;
FlowEstimator& FlowEstimator::operator=(FlowEstimator&&) noexcept = default;

cv::Mat FlowEstimator::compute(const cv::Mat& prev, const cv::Mat& next) {
  CV_Assert(prev.size() == next.size() && prev.type() == CV_8UC3 && next.type() == CV_8UC3);
  cv::Mat g0, g1, flow;
  cv::cvtColor(prev, g0, cv::COLOR_RGB2GRAY);
  cv::cvtColor(next, g1, cv::COLOR_RGB2GRAY);
  if (impl_->dense) {
    impl_->dense->calc(g0, g1, flow);
  } else {
    cv::calcOpticalFlowFarneback(g0, g1, flow, config_.farneback_pyr_scale, config_.farneback_levels,
                                 config_.farneback_winsize, config_.farneback_iterations, 5, 1.1, 0);
  }
  return flow;
}

cv::Mat FlowEstimator::compute_image(const cv::Mat& prev, const cv::Mat& next) {
  return encode_flow(compute(prev, next), config_.max_magnitude);
}

cv::Mat FlowEstimator::push(const cv::Mat& frame_rgb) {
  cv::Mat frame = resize_frame(frame_rgb, input_size_);
  cv::Mat out;
  if (previous_.empty())
    out = encode_flow(cv::Mat(frame.size(), CV_32FC2, cv::Scalar(0, 0)), config_.max_magnitude);
  else
    out = compute_image(previous_, frame);
  previous_ = frame;
  return out;
}

void FlowEstimator::reset() { previous_.release(); }

}  // namespace toi::prep
