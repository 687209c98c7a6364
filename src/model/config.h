#pragma once
// Config of the importance network (paper section 4 and appendix table; DESIGN.md "Model").
// Plain structs: no LibTorch here, so the YAML layer can include it.
#include <string>
#include <vector>

#include "core/config_fields.h"

namespace toi::model {

struct ModelConfig {
  // ---- which model (the harness: train/model_kind.h) ----
  std::string kind = "importance_net";  // importance_net (the paper's network, gradient steps) |
                                        // a box-level baseline fitted on hand features
                                        // (src/baselines): heuristic | logreg | mlp | xgboost | ohnbar |
                                        // a Table 2 network baseline trained like importance_net
                                        // (src/model/baselines): goal | zhang | li | ohnbar_visual | yolo |
                                        // saliency (training-free, OpenCV, scored from the frames) |
                                        // ensemble (the members below, each trained by its own
                                        // trainer; train/ensemble_run.h)
  std::vector<std::string> members;     // ensemble: a config file per member, any kind (paths in a
                                        // file are relative to that file); each member runs on
                                        // the ensemble's data and eval sections and train.seed
  std::string combine = "mean";         // ensemble: mean (of the members' probabilities) |
                                        // rank_mean (of each score's rank among the member's own
                                        // training scores: scale-free, still one object at a time)
  double smooth = 0.0;                  // causal smoothing of each track's score over its own
                                        // past: s_t = a^g s_prev + (1 - a^g) x_t, g = frames since
                                        // the track's previous score (a = smooth; 0 = none; a
                                        // gap of more than 10 frames starts afresh)

  // ---- sizes (paper: W = H = 320, C = 512, C' = 256, W' = H' = 10) ----
  int input_size = 320;        // W = H of V, M, G
  int backbone_width = 64;     // ResNet18 stage-1 channels (64 = torchvision); C = 8 * width
  int roi_size = 10;           // W' = H' of ROI pooling
  std::string roi_mode = "max";  // max (paper) | align
  int hidden = 256;            // C'
  int lstm_layers = 2;         // layers of each temporal LSTM
  int heads = 8;               // heads of every MHSA / MHCA
  int oie_hidden = 128;        // OIE MLP hidden width (256 -> 128 -> 2)
  int lanes = 4;               // lanes in L
  int lane_points = 10;        // points per lane in L (10 fixed image rows)

  // ---- ablation switches (paper Tables 3-7) ----
  bool use_spatial = true;     // OFE spatial feature f_{o,s}
  bool use_temporal = true;    // OFE temporal feature f_{o,t}
  bool use_disg = true;        // Driver Intention and Semantics Guidance
  bool use_semantics = true;   // DISG: semantic feature f_s from G
  bool use_intention = true;   // DISG: intention mask m chosen by E and beta
  bool use_trg = true;         // Traffic Rule Guidance
  bool use_interaction = true; // TRG: object-lane interaction (MHCA)
  bool use_weighting = true;   // TRG: interaction weighting gate p_c

  // ---- hyperparameters ----
  double mask_a = 1.0;         // intention mask value outside the attended region
  double mask_b = 1.5;         // intention mask value inside the attended region
  double alpha = 0.001;        // p_c when the gate closes (p >= 0.5)
  double beta = 2.2;           // turning threshold on E, deg/s
  std::string gate = "ste";    // hard | ste (straight-through, default) | soft

  // ---- beyond the paper (off in configs/paper.yaml) ----
  bool use_geometry = false;   // box-geometry stream: box trajectory over T -> 256, added before OIE
  bool image_free = false;     // only geometry, lanes and E (no frames, no backbones)
  int box_features = 0;        // F: per-object hand features (src/baselines "box" set, filled by
                               // the batch builder; F must be its column count: 28, or 31 with the
                               // set's cue features, baselines::box_set_of_width) fed through
                               // BoxFeatureEncoder and added before OIE; 0 = none
  std::string box_norm = "quantile";  // their normalisation, fitted on the training clips:
                               // quantile (each feature -> its training quantile in [-1, 1]) | zscore
  double box_dropout = 0.0;    // dropout inside BoxFeatureEncoder (training only)
  int box_ensemble = 1;        // K > 1: K independently initialised (hand-feature encoder, OIE)
                               // members, each trained on its own loss; the score is the mean
                               // of their probabilities (needs box_features > 0, use_trg=false)

  // ---- Table 2 baselines (src/model/baselines, docs/baselines.md "Table 2") ----
  int future_frames = 10;      // K: OXTS frames after the clip for Goal's goal and Li's auxiliary targets (1 s at 10 Hz)
  int goal_hidden = 64;        // G: width of Goal's goal encoder
  int graph_layers = 2;        // graph convolutions (Zhang) / graph-attention layers (Li)
  double aux_weight = 0.5;     // Li: weight of the auxiliary ego action + trajectory loss
  std::string saliency_method = "spectral";  // saliency row: spectral (residual) | fine_grained

  // ---- execution ----
  bool channels_last = true;   // backbones in channels-last memory format (oneDNN, ~4x faster here)
  bool fold_heads = true;      // inference (eval mode, no grad): the spatial path's output projections
                               // folded into DISG's query and the OIE linear (model/folded_spatial.h)
  std::string precision = "fp32";  // fp32 | bf16: autocast of the per-frame stages (backbones, LSTM input projection) |
                                   // int8: backbones in int8 at inference (RUN/int8_calibration.json from
                                   // `toi calibrate`; model/int8_backbone.h), the rest fp32; training runs fp32
  std::string pretrained = ""; // torchvision resnet18 .pth loaded into every backbone (empty: random)
  int backbone_batch = 8;      // images per backbone call (a clip's 16 frames in two calls; measured: the fp32
                               // paper-size clip 834-871 ms at 1, 725-748 at 8; streaming passes one image anyway)
  std::string gemm = "onednn"; // fp32 matrix products: onednn (AVX-512, ~3x OpenBLAS here) | blas (system BLAS)
  std::string device = "cpu";  // cpu | cuda (needs a CUDA build of LibTorch; refused otherwise)

  template <class V>
  void visit(V& v) {
    v.choice("kind", kind, {"importance_net", "heuristic", "logreg", "mlp", "xgboost", "ohnbar", "goal", "zhang",
                            "li", "ohnbar_visual", "yolo", "saliency", "ensemble"},
             "the paper's network, a box-level baseline (configs/baselines/) or a Table 2 baseline "
             "(configs/ablation/table2_row*.yaml; docs/baselines.md), or an ensemble of configs");
    v.field("members", members, "ensemble: member config files (relative to the file naming them)");
    v.choice("combine", combine, {"mean", "rank_mean"}, "ensemble: mean of probabilities, or of ranks among each member's training scores");
    v.field("smooth", smooth, "causal smoothing of a track's score: weight a of its past per frame (0 = none)");
    v.field("input_size", input_size, "W = H of V, M, G (pixels)");
    v.field("backbone_width", backbone_width, "ResNet18 stage-1 channels (64 = torchvision); C = 8 x width");
    v.field("roi_size", roi_size, "W' = H' of ROI pooling");
    v.choice("roi_mode", roi_mode, {"max", "align"}, "ROI pooling (max, paper) or ROI align");
    v.field("hidden", hidden, "C': width of temporal, lane and OIE features");
    v.field("lstm_layers", lstm_layers, "layers of each temporal LSTM");
    v.field("heads", heads, "heads of every attention layer");
    v.field("oie_hidden", oie_hidden, "OIE MLP hidden width");
    v.field("lanes", lanes, "lanes in L");
    v.field("lane_points", lane_points, "points per lane in L");
    v.field("use_spatial", use_spatial, "OFE spatial feature f_{o,s}");
    v.field("use_temporal", use_temporal, "OFE temporal feature f_{o,t}");
    v.field("use_disg", use_disg, "Driver Intention and Semantics Guidance");
    v.field("use_semantics", use_semantics, "DISG semantic feature f_s");
    v.field("use_intention", use_intention, "DISG intention mask");
    v.field("use_trg", use_trg, "Traffic Rule Guidance");
    v.field("use_interaction", use_interaction, "TRG object-lane interaction");
    v.field("use_weighting", use_weighting, "TRG interaction weighting gate");
    v.field("mask_a", mask_a, "intention mask value outside the attended region");
    v.field("mask_b", mask_b, "intention mask value inside the attended region");
    v.field("alpha", alpha, "p_c when the gate closes");
    v.field("beta", beta, "turning threshold on E (deg/s)");
    v.choice("gate", gate, {"hard", "ste", "soft"}, "interaction weighting gate");
    v.field("use_geometry", use_geometry, "box-geometry stream (beyond the paper)");
    v.field("image_free", image_free, "geometry, lanes and E only: no frames");
    v.field("box_features", box_features, "F: per-object hand features (baselines 'box' set: 28, or 31 with its cue features) added before OIE; 0 = none");
    v.choice("box_norm", box_norm, {"quantile", "zscore"}, "normalisation of the hand features, fitted on the training clips");
    v.field("box_dropout", box_dropout, "dropout inside the hand-feature encoder");
    v.field("box_ensemble", box_ensemble, "members of the hand-feature head (scores averaged; needs use_trg=false)");
    v.field("future_frames", future_frames, "K: OXTS frames after the clip (Goal's goal, Li's auxiliary targets)");
    v.field("goal_hidden", goal_hidden, "width of Goal's goal encoder");
    v.field("graph_layers", graph_layers, "graph convolutions (Zhang) / graph-attention layers (Li)");
    v.field("aux_weight", aux_weight, "Li: weight of the auxiliary ego action + trajectory loss");
    v.choice("saliency_method", saliency_method, {"spectral", "fine_grained"}, "saliency row: OpenCV static saliency method");
    v.field("channels_last", channels_last, "backbones in channels-last memory format");
    v.field("fold_heads", fold_heads, "inference: fold the spatial path's output projections into DISG's query and the OIE linear");
    v.choice("precision", precision, {"fp32", "bf16", "int8"},
             "precision of the per-frame stages: backbones and the LSTM input projection (bf16), or int8 "
             "backbones at inference (needs `toi calibrate --run RUN`)");
    v.field("pretrained", pretrained, "torchvision resnet18 .pth for every backbone (empty: random)");
    v.field("backbone_batch", backbone_batch, "images per backbone call (8: a clip's frames in batches)");
    v.choice("gemm", gemm, {"onednn", "blas"}, "fp32 matrix products: oneDNN's AVX-512 GEMM or the system BLAS (process-wide)");
    v.choice("device", device, {"cpu", "cuda"}, "where the network runs (cuda: a CUDA build of LibTorch)");
  }
};

}  // namespace toi::model
