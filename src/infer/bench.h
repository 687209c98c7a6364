#pragma once
// `toi bench`: the end-to-end benchmark of inference on this machine. For each N (objects per
// frame) a synthetic stream of original-size frames with N moving boxes runs through
//   from scratch  ImportanceNet::forward on the whole clip (T frames of V and M, G), as the
//                 paper's "ms/clip", plus the new frame's flow and lanes (clip_e2e_ms)
//   streaming     StreamingEstimator::push of one new frame (flow, lanes, 3 backbone passes,
//                 ROI + LSTM projections of the new frame, the per-object heads)
// with warm-up, repetitions, median and spread, and per-stage medians. The streaming scores of
// the last frame are compared with the clip model's (max_abs_diff).
#include <string>
#include <vector>

#include "config/experiment.h"
#include "infer/prediction.h"
#include "model/machine.h"
#include "model/model_info.h"

namespace toi::infer {

struct BenchOptions {
  std::vector<int> objects{5, 10};  // N values
  // Precisions run side by side, each on the same random weights: fp32 (everything), bf16
  // (backbones, LSTM projection and heads), int8 (int8 backbones calibrated on the stream's own
  // first T frames; heads as `toi predict --precision auto` picks them: bf16 on a native-bf16 CPU
  // from backbone_width 32, else fp32), all (those this CPU
  // runs). Empty: the config's model.precision and infer.heads_precision, as given.
  std::vector<std::string> precisions;
  int frames = 10;             // streaming frames measured (after the ring buffer is full)
  int warmup = 2;              // warm-up pushes / clip forwards before measuring
  int clip_repetitions = 3;    // measured clip forwards per N
  int width = 1242, height = 375;  // original frame size (KITTI)
};

// Median and spread of repeated measurements, milliseconds.
struct Spread {
  double median = 0, min = 0, max = 0, p25 = 0, p75 = 0;
  int count = 0;
};
Spread spread_of(std::vector<double> values);

// FLOPs (2 x multiply-adds) of the streaming stages for one new frame, and of the whole clip.
struct StageFlops {
  double frame_backbone = 0, flow_backbone = 0, semantic_backbone = 0;
  double lstm = 0;   // layer-1 input projections of the new frame's N boxes, both streams
  double heads = 0;  // everything after the per-frame stages (attentions, DISG, LSTM recurrence, TRG, OIE)
  double clip = 0;   // ImportanceNet::forward on the whole clip
  // Weights the LSTM projection reads once per new frame (parameters, both streams): with few
  // rows it is bound by reading them (stage_roofline_share).
  double lstm_weights = 0;
  std::vector<model::HeadsPart> heads_parts;  // the heads split by what bounds each part (model_info.h)
  double per_frame() const { return frame_backbone + flow_backbone + semantic_backbone + lstm + heads; }
};

struct BenchResult {
  std::string precision;       // the label run (fp32 | bf16 | int8 | config)
  std::string backbone_precision, heads_precision;  // what it ran: fp32 | bf16 | int8 each
  std::string lstm_precision;  // the LSTM input projection's (ImportanceNet::lstm_projection_precision)
  bool int8_full_range = true; // int8: 8-bit activations (VNNI) or 7-bit
  int objects = 0;
  Spread clip_ms;              // forward on a prepared clip (the paper's ms/clip)
  double clip_e2e_ms = 0;      // clip_ms median + the new frame's flow, lanes and resize
  Spread stream_ms;            // push() of one new frame, everything included
  StageTimes stages;           // per-stage medians of the measured pushes
  double speedup = 0;          // clip_e2e_ms / stream_ms.median
  double max_abs_diff = 0;     // |streaming - clip| scores at the last frame
  StageFlops flops;            // of the stages, to hold their times against the machine's rate
};

// GFLOP/s a stage reached over the in-process rate of its precision (stage_share): backbones
// against the 3x3 convolution (fp32), the bf16 GEMM (bf16) or the int8 3x3 convolution (int8);
// the LSTM projection and the heads against the SGEMM, the bf16 GEMM or the int8 3x3
// convolution (the int8 rate measured here). 0 when that rate was not measured. The int8 heads
// mix int8 products with bf16 attentions and LSTM steps, read-bound OIE products and small fp32
// parts: their share is against the int8 rate, a bound their other parts cannot reach; their
// roofline share (stages_roofline_share) is against HeadsFloor, each part at its own rate.
double stage_share(const model::MachineRate& machine, const std::string& precision, bool convolution, double flops,
                   double ms);
// The roofline's view of the same stage: the time it cannot beat on this machine, the larger of
// its FLOPs at that rate and its weights (`weights` parameters, 4 / 2 / 1 bytes in fp32 / bf16 /
// int8) read once at the in-process read rate (MachineRate::read_gbps), over the time it took.
// The LSTM projection at N = 10 reads 2 x 52 M weights for 2 x 1.05 GOP: it is bound by memory,
// and its share of the int8 rate is capped near read rate x ops per byte / int8 rate.
double stage_roofline_share(const model::MachineRate& machine, const std::string& precision, bool convolution,
                            double flops, double weights, double ms);

// The heads' floor: each part of model::heads_parts at the in-process rate of the precision it runs
// in for `heads_precision` (fp32: all fp32; bf16: all bf16; int8: the large products int8, the
// attentions and the LSTM steps bf16 on a native-bf16 CPU (fp32 elsewhere), the OIE's read-bound
// products in memory_bound_precision and no faster than their weights read at the read rate, the
// small rest fp32). Against it the heads' time is a share of what their own precisions allow, where
// stage_share holds the whole stage against the int8 rate.
struct HeadsFloor {
  double ms = 0;
  std::vector<std::pair<std::string, double>> parts_ms;  // kind -> ms, in heads_parts' order
  std::vector<std::pair<std::string, std::string>> precisions;  // kind -> fp32 | bf16 | int8
};
HeadsFloor heads_floor(const model::MachineRate& machine, const std::vector<model::HeadsPart>& parts,
                       const std::string& heads_precision);

struct BenchReport {
  std::vector<BenchResult> results;
  int input_size = 0, clip_length = 0, backbone_width = 0, threads = 0;
  std::string precision, heads_precision, flow_method, lanes_source;
  int64_t parameters = 0;
  std::string cpu, commit;     // model::cpu_description(); `git describe` of the source tree
  std::string cpu_class;       // avx512-vnni-bf16 | avx512-vnni | avx512 | avx2 | other (cpu_class())
  std::vector<std::string> skipped;  // precisions asked for that this CPU or LibTorch cannot run, with why
  model::MachineRate machine;  // measured in this process before the runs
};

// Runs the benchmark with `config` (model, data.clip_length, prep, infer); random weights.
BenchReport run_bench(const ExperimentConfig& config, const BenchOptions& options, bool progress = true);

// The CPU class the targets of docs/inference.md are given for, from /proc/cpuinfo.
std::string cpu_class();

std::string bench_table(const BenchReport& report);  // human-readable table
std::string bench_json(const BenchReport& report);   // {"results": [...], "config": {...}}

}  // namespace toi::infer
