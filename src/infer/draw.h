#pragma once
// Pictures of what the model thinks, like the paper's figures: boxes red (important) / green
// (unimportant) with their scores, the ground truth where the boxes came with labels (a corner
// tag in the same colours, and FN / FP after the score of a miss / false alarm), a legend under
// the frame number, the lanes, the driver intention (left / straight / right)
// and, optionally, the TRG interaction gate as translucent masks over the objects: blue where
// the object-lane interaction is penalised (p_c = alpha), yellow where it is kept (p_c = 1).
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <string>
#include <vector>

#include "data/types.h"
#include "infer/config.h"
#include "infer/prediction.h"

namespace toi::infer {

// Colours (BGR).
inline const cv::Scalar kImportantColour{0, 0, 255};     // red
inline const cv::Scalar kUnimportantColour{0, 160, 0};   // green
inline const cv::Scalar kPenalisedColour{255, 0, 0};     // blue: p_c = alpha
inline const cv::Scalar kKeptColour{0, 170, 220};        // yellow (RGB 220,170,0): p_c = 1
inline const cv::Scalar kLaneColour{255, 255, 0};        // cyan

// Annotates a copy of `bgr` (the original frame, 8-bit BGR). lanes: pixels of the original frame.
cv::Mat draw_frame(const cv::Mat& bgr, const FrameResult& result, const std::vector<data::Lane>& lanes,
                   const InferConfig& config);

// An MP4 file (mp4v) written frame by frame. The first frame fixes the size; later frames of
// another size are resized. The file appears complete only after close() (written to
// path.tmp.mp4, then renamed). Throws toi::Error when OpenCV cannot open a writer.
class VideoSink {
 public:
  VideoSink(std::string path, double fps);
  ~VideoSink();
  VideoSink(const VideoSink&) = delete;
  VideoSink& operator=(const VideoSink&) = delete;

  void write(const cv::Mat& bgr);
  void close();  // finishes the file and renames it into place
  int frames_written() const { return frames_; }

 private:
  std::string path_, tmp_path_;
  double fps_;
  cv::VideoWriter writer_;
  cv::Size size_;
  int frames_ = 0;
};

// Frames of a video as OpenCV decodes it (reads every frame). Throws toi::Error when it
// cannot be opened.
int count_video_frames(const std::string& path);

}  // namespace toi::infer
