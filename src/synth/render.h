#pragma once
// Renders one frame of the synthetic world as the KITTI left colour camera sees it: the static
// scene by ray casting (textured asphalt, paint, sidewalks, facades, trees, sky), the road users
// as shaded boxes in painter's order, plus the semantic label map, the object id map (for the
// visible, clipped boxes), the lanes in CULane form and the true optical flow.
#include <opencv2/core.hpp>

#include <utility>
#include <vector>

#include "synth/sim.h"
#include "synth/world.h"

namespace toi::synth {

// KITTI 2011_09_26 P_rect_02 intrinsics, camera 1.65 m above the road, level, looking ahead.
struct Camera {
  int width = 1242, height = 375;
  double f = 721.5377, cx = 609.5593, cy = 172.854;
  double mount_height = 1.65;
  double x = 0, y = 0, heading = 0;  // world pose of the camera
  static Camera at(const EgoState& ego);
  // world (x, y, z up) -> camera (right, down, forward)
  cv::Vec3d to_camera(double wx, double wy, double wz) const;
};

// A drawn face of an object, for the flow: its plane in world coordinates.
struct DrawnFace {
  int agent = 0;               // index into the agents of the frame
  cv::Vec3d normal;            // world, unit
  double offset = 0;           // plane: normal . p = offset
};

// What was drawn of one object.
struct DrawnObject {
  int agent = 0;               // index into the agents of the frame
  int visible_px = 0;          // pixels of the object in the final image
  int x1 = 0, y1 = 0, x2 = 0, y2 = 0;  // visible extent: [x1, x2) x [y1, y2) pixels
  double full_area = 0;        // area of its unoccluded projection clipped to the image (px^2)
};

struct Frame {
  Camera camera;
  cv::Mat colour;    // CV_8UC3 BGR [H, W]
  cv::Mat semantic;  // CV_8UC1 Cityscapes train ids [H, W]
  cv::Mat ids;       // CV_16UC1: 1 + index of the agent seen at the pixel, 0 none [H, W]
  cv::Mat depth;     // CV_32FC1: camera z of the static scene, +inf for sky [H, W]
  cv::Mat faces;     // CV_32SC1: 1 + index into drawn_faces, 0 static (only with flow) [H, W]
  std::vector<DrawnFace> drawn_faces;
  std::vector<DrawnObject> objects;  // every agent with at least one visible pixel
  std::vector<Pose> agent_poses;     // [agents] world pose at this frame (x, y, heading)
};

// Renders the frame. with_faces: also fill `faces` / `drawn_faces` (needed for flow).
Frame render_frame(const City& city, const Camera& camera, const std::vector<Agent>& agents, bool with_faces);

// True optical flow from `prev` to the next frame: for each pixel of prev, where its surface
// point is in `next` (pixels). `next_poses[i]`: pose at the next frame of the agent that was
// prev's agent i (absent agents: nullptr entries are static). Returns CV_32FC2 [H, W] (u, v).
cv::Mat true_flow(const Frame& prev, const Camera& next_camera, const std::vector<const Pose*>& next_poses);

// Middlebury .flo bytes ("PIEH", width, height, float u v row-major).
std::string encode_flo(const cv::Mat& flow);

// Lane markings of `road` ahead of the camera as CULane lanes: up to 4 lines nearest the ego
// (2 left, 2 right), each sampled every 10 image rows from the bottom up, ordered left to right.
std::vector<std::vector<std::pair<float, float>>> project_lanes(const City& city, const Camera& camera,
                                                                const RoadRef& road);

}  // namespace toi::synth
