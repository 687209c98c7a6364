#pragma once
// Config of the synthetic driving world (`toi synth`). docs/synth.md describes the world and
// the label rules these thresholds belong to.
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::synth {

// Thresholds of the label rules (labels.h: decide_label). Distances in metres along the ego's
// heading, speeds in m/s.
struct RuleConfig {
  double beta_deg_s = 2.2;         // ego turns left/right when |yaw rate| > beta (paper's beta)
  double near_ahead_m = 20.0;      // bottom-up: a vehicle in the ego lane this close is important
  double closing_range_m = 40.0;   // bottom-up: ... or closer than this and closing
  double closing_min_mps = 1.5;    // bottom-up: "closing" = gap shrinking at least this fast
  double cut_in_near_m = 30.0;     // bottom-up: a vehicle entering the ego lane this close
  double oncoming_near_m = 30.0;   // traffic rule: oncoming car without solid marking this close
  double person_near_m = 30.0;     // semantic: person/cyclist on the road this close
  double person_lateral_m = 8.0;   // semantic: ... and at most this far to the side
  double pull_out_near_m = 35.0;   // static roadside: a parked car pulling out this close
  double cross_near_m = 35.0;      // intention: crossing vehicle this close to the conflict point
  double conflict_horizon_m = 40.0;  // intention: ego path looked at ahead for a conflict

  template <class V>
  void visit(V& v) {
    v.field("beta_deg_s", beta_deg_s, "ego turning when |yaw rate| > beta (deg/s)");
    v.field("near_ahead_m", near_ahead_m, "bottom-up: ego-lane vehicle this close is important (m)");
    v.field("closing_range_m", closing_range_m, "bottom-up: closing ego-lane vehicle within (m)");
    v.field("closing_min_mps", closing_min_mps, "bottom-up: closing speed threshold (m/s)");
    v.field("cut_in_near_m", cut_in_near_m, "bottom-up: vehicle entering the ego lane within (m)");
    v.field("oncoming_near_m", oncoming_near_m, "traffic rule: unseparated oncoming within (m)");
    v.field("person_near_m", person_near_m, "semantic: person/cyclist on the road within (m)");
    v.field("person_lateral_m", person_lateral_m, "semantic: ... and at most this far sideways (m)");
    v.field("pull_out_near_m", pull_out_near_m, "static roadside: pulling-out car within (m)");
    v.field("cross_near_m", cross_near_m, "intention: crossing vehicle within (m) of the conflict");
    v.field("conflict_horizon_m", conflict_horizon_m, "intention: ego path searched ahead (m)");
  }
};

// The simulated detector (detections.h): what a good modern detector would output for the
// annotated boxes of each frame, as MOT det.txt rows without track ids (DIR/detections/XXXX.txt).
// A miss is a two-state Markov chain per object: missed in a frame with probability miss_rate on
// average, and the chain's lag-one correlation is miss_persistence (misses come in bursts).
struct DetectionSimConfig {
  bool enabled = true;                     // write DIR/detections/XXXX.txt
  double miss_rate = 0.05;                 // P(an annotated object is missed in a frame)
  double miss_persistence = 0.5;           // frame-to-frame correlation of misses (0: independent)
  double false_positives_per_frame = 0.2;  // expected spurious boxes a frame (Poisson)
  double jitter = 0.03;                    // sd of each edge's noise / box width (x) or height (y)
  double score_noise = 0.05;               // sd of the noise added to every score
  int seed_offset = 0;                     // another value: other detections of the same world

  template <class V>
  void visit(V& v) {
    v.field("enabled", enabled, "write simulated detections to detections/XXXX.txt (MOT det.txt)");
    v.field("miss_rate", miss_rate, "probability that an annotated object is missed in a frame");
    v.field("miss_persistence", miss_persistence,
            "frame-to-frame correlation of an object's misses (bursts), 0 independent, 0..1");
    v.field("false_positives_per_frame", false_positives_per_frame,
            "expected spurious boxes a frame (Poisson, 0..20): on the ground ahead, low scores");
    v.field("jitter", jitter, "sd of the Gaussian noise on each box edge / the box size, 0..0.5");
    v.field("score_noise", score_noise, "sd of the Gaussian noise on the scores, 0..1");
    v.field("seed_offset", seed_offset,
            "mixed into the detector's seed (world seed, drive): another value, other detections");
  }
};

struct SynthConfig {
  int drives = 4;            // number of drives
  int frames = 120;          // frames per drive (10 FPS)
  int seed = 1;              // world seed: same seed, byte-identical output
  double label_noise = 0.0;  // fraction of labels flipped at random
  std::vector<std::string> scenarios;  // empty: all scenarios, mixed
  int threads = 2;           // worker threads over drives
  int png_compression = 1;   // zlib level of the written PNGs (0-9)
  bool flow = false;         // also write the true optical flow (.flo, 3.7 MB a frame)
  bool semantic = true;      // write semantic label PNGs
  bool lanes = true;         // write CULane .lines.txt lane files
  double min_box_height_px = 10;   // smaller visible boxes are not annotated
  int min_visible_px = 60;         // objects with fewer visible pixels are not annotated
  double min_visible_fraction = 0.15;  // ... nor those less visible than this (occlusion)
  RuleConfig rules;
  DetectionSimConfig detections;

  template <class V>
  void visit(V& v) {
    v.field("drives", drives, "number of drives");
    v.field("frames", frames, "frames per drive (10 FPS)");
    v.field("seed", seed, "world seed");
    v.field("label_noise", label_noise, "fraction of labels flipped at random");
    v.field("scenarios", scenarios,
            "scenario names to draw from (empty: all): following traffic oncoming parked "
            "pedestrians cyclists intersection");
    v.field("threads", threads, "worker threads over drives");
    v.field("png_compression", png_compression, "zlib level of written PNGs (0-9)");
    v.field("flow", flow, "also write the true optical flow (.flo)");
    v.field("semantic", semantic, "write semantic label PNGs (Cityscapes train ids)");
    v.field("lanes", lanes, "write CULane .lines.txt lane files");
    v.field("min_box_height_px", min_box_height_px, "smaller visible boxes are not annotated");
    v.field("min_visible_px", min_visible_px, "fewer visible pixels: not annotated");
    v.field("min_visible_fraction", min_visible_fraction, "more occluded than this: not annotated");
    v.section("rules", rules);
    v.section("detections", detections);
  }
};

}  // namespace toi::synth
