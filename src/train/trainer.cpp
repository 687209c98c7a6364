#include "train/trainer.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"
#include "core/progress.h"
#include "core/text.h"
#include "data/split.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "run/backbone_cache.h"
#include "train/baseline_run.h"
#include "train/ensemble_run.h"
#include "run/batch_builder.h"
#include "run/explain.h"
#include "train/distributed.h"
#include "train/counterfactual.h"
#include "train/loss.h"
#include "train/score_calibration_fit.h"
#include "model/machine.h"
#include "run/run_folder.h"
#include "run/scoring.h"

namespace toi::train {
namespace {

constexpr int kStateVersion = 1;
using eval::kNaN;

// ---- signals: the handler only sets a flag; the loop checkpoints at the next step ----------
volatile std::sig_atomic_t g_stop_signal = 0;
extern "C" void on_stop_signal(int signal) { g_stop_signal = signal; }

class SignalGuard {
 public:
  explicit SignalGuard(bool enabled) : enabled_(enabled) {
    g_stop_signal = 0;
    if (!enabled_) return;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~SignalGuard() {
    if (!enabled_) return;
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  bool enabled_;
  struct sigaction old_int_ {}, old_term_ {};
};

// ---- the resumable state beside the weights ---------------------------------------------
struct LoopState {
  int epoch = 0;               // epochs finished
  int64_t step_in_epoch = 0;   // optimiser steps done in the current epoch
  int64_t global_step = 0;     // optimiser steps done in total
  uint64_t prng = 0;           // clip-order PRNG (splitmix64) state
  std::vector<int64_t> order;  // the current epoch's clip order (empty between epochs)
  double loss_sum = 0, bce_sum = 0, focal_sum = 0;  // over the current epoch's steps
  double epoch_seconds = 0;    // wall time spent in the current epoch so far
  int64_t train_clips = 0, steps_per_epoch = 0;     // to refuse a resume on other data
  int world_size = 1;          // data-parallel ranks of the run (a resume must use as many)
  std::vector<std::string> history;                 // metrics.jsonl lines
};

torch::Tensor i64(int64_t v) { return torch::tensor(v, torch::kLong); }
torch::Tensor f64(double v) { return torch::tensor(v, torch::kDouble); }

std::string encode_state(const LoopState& s, const torch::optim::Optimizer& optimizer) {
  torch::serialize::OutputArchive archive;
  archive.write("version", i64(kStateVersion));
  archive.write("epoch", i64(s.epoch));
  archive.write("step_in_epoch", i64(s.step_in_epoch));
  archive.write("global_step", i64(s.global_step));
  int64_t prng_bits;
  std::memcpy(&prng_bits, &s.prng, sizeof prng_bits);
  archive.write("prng", i64(prng_bits));
  archive.write("order", torch::tensor(s.order.empty() ? std::vector<int64_t>{} : s.order,
                                       torch::kLong));
  archive.write("has_order", i64(s.order.empty() ? 0 : 1));
  archive.write("loss_sum", f64(s.loss_sum));
  archive.write("bce_sum", f64(s.bce_sum));
  archive.write("focal_sum", f64(s.focal_sum));
  archive.write("epoch_seconds", f64(s.epoch_seconds));
  archive.write("train_clips", i64(s.train_clips));
  archive.write("steps_per_epoch", i64(s.steps_per_epoch));
  archive.write("world_size", i64(s.world_size));
  std::string history;
  for (const auto& line : s.history) history += line + "\n";
  archive.write("history", c10::IValue(history));
  {
    auto gen = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(gen.mutex());
    archive.write("torch_generator", gen.get_state());
  }
  torch::serialize::OutputArchive opt;
  optimizer.save(opt);
  archive.write("optimizer", opt);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

LoopState decode_state(const std::string& bytes, torch::optim::Optimizer& optimizer,
                       const std::string& origin) {
  LoopState s;
  try {
    torch::serialize::InputArchive archive;
    std::istringstream in(bytes);
    archive.load_from(in);
    auto get_i64 = [&](const char* key) {
      torch::Tensor t;
      archive.read(key, t);
      return t.item<int64_t>();
    };
    auto get_f64 = [&](const char* key) {
      torch::Tensor t;
      archive.read(key, t);
      return t.item<double>();
    };
    if (get_i64("version") != kStateVersion)
      throw Error(origin, 0, "training state of another version");
    s.epoch = static_cast<int>(get_i64("epoch"));
    s.step_in_epoch = get_i64("step_in_epoch");
    s.global_step = get_i64("global_step");
    const int64_t prng_bits = get_i64("prng");
    std::memcpy(&s.prng, &prng_bits, sizeof s.prng);
    if (get_i64("has_order")) {
      torch::Tensor order;
      archive.read("order", order);
      order = order.contiguous();
      s.order.assign(order.data_ptr<int64_t>(), order.data_ptr<int64_t>() + order.numel());
    }
    s.loss_sum = get_f64("loss_sum");
    s.bce_sum = get_f64("bce_sum");
    s.focal_sum = get_f64("focal_sum");
    s.epoch_seconds = get_f64("epoch_seconds");
    s.train_clips = get_i64("train_clips");
    s.steps_per_epoch = get_i64("steps_per_epoch");
    torch::Tensor world_size;  // absent in checkpoints of single-process runs before it existed
    if (archive.try_read("world_size", world_size)) s.world_size = static_cast<int>(world_size.item<int64_t>());
    c10::IValue history;
    archive.read("history", history);
    for (const auto& line : split_lines(history.toStringRef()))
      s.history.emplace_back(line.text);
    torch::Tensor gen_state;
    archive.read("torch_generator", gen_state);
    {
      auto gen = at::detail::getDefaultCPUGenerator();
      std::lock_guard<std::mutex> lock(gen.mutex());
      gen.set_state(gen_state);
    }
    torch::serialize::InputArchive opt;
    archive.read("optimizer", opt);
    optimizer.load(opt);
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(origin, 0, std::string("cannot read the training state: ") + e.what());
  }
  return s;
}

// ---- helpers ---------------------------------------------------------------------------
std::vector<int64_t> shuffled_order(int64_t n, uint64_t& prng) {
  std::vector<int64_t> order(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) order[i] = i;
  // Fisher-Yates; uniform without modulo bias (rejection of the short top range).
  for (int64_t i = n; i > 1; --i) {
    const uint64_t bound = static_cast<uint64_t>(i);
    const uint64_t threshold = (0 - bound) % bound;
    uint64_t x;
    do x = data::splitmix64_next(prng);
    while (x < threshold);
    std::swap(order[i - 1], order[x % bound]);
  }
  return order;
}

bool is_backbone_param(const std::string& name) {
  return name.rfind("frame_backbone.", 0) == 0 || name.rfind("flow_backbone.", 0) == 0 ||
         name.rfind("semantic_backbone.", 0) == 0;
}

// Training mode with frozen backbones kept in eval mode (BatchNorm uses its running stats).
void set_training(model::ImportanceNet& net, bool frozen) {
  net->train();
  if (!frozen) return;
  for (auto kind : {model::BackboneKind::kFrame, model::BackboneKind::kFlow,
                    model::BackboneKind::kSemantic}) {
    auto bb = net->backbone(kind);
    if (!bb.is_empty()) bb->eval();
  }
}

bool all_finite(const model::ImportanceNet& net) {
  for (const auto& p : net->parameters())
    if (!torch::isfinite(p).all().item<bool>()) return false;
  return true;
}

std::string first_difference(const std::string& a, const std::string& b) {
  const auto la = split_lines(a), lb = split_lines(b);
  for (size_t i = 0; i < std::max(la.size(), lb.size()); ++i) {
    const std::string x = i < la.size() ? std::string(la[i].text) : "<end>";
    const std::string y = i < lb.size() ? std::string(lb[i].text) : "<end>";
    if (x != y) return "run has `" + x + "`, this command `" + y + "`";
  }
  return "";
}

double json_number(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || j[key].is_null()) return kNaN;
  return j[key].get<double>();
}

EpochRecord parse_epoch_json(const std::string& line) {
  const auto j = nlohmann::json::parse(line);
  EpochRecord r;
  r.epoch = j.at("epoch").get<int>();
  r.steps = j.at("steps").get<int64_t>();
  r.train_loss = json_number(j, "train_loss");
  r.train_bce = json_number(j, "train_bce");
  r.train_focal = json_number(j, "train_focal");
  r.lr = json_number(j, "lr");
  r.seconds = json_number(j, "seconds");
  r.evaluated = j.at("evaluated").get<bool>();
  if (r.evaluated) {
    r.test.objects = j.at("test_objects").get<int64_t>();
    r.test.positives = j.at("test_positives").get<int64_t>();
    r.test.ap = json_number(j, "test_ap");
    r.test.f1 = json_number(j, "test_f1");
    r.test.accuracy = json_number(j, "test_acc");
    r.test.precision = json_number(j, "test_precision");
    r.test.recall = json_number(j, "test_recall");
    r.test.confusion = {j.at("test_tp").get<int64_t>(), j.at("test_fp").get<int64_t>(),
                        j.at("test_tn").get<int64_t>(), j.at("test_fn").get<int64_t>()};
  }
  return r;
}

void write_metrics_file(const std::string& run_dir, const LoopState& s) {
  std::string text;
  for (const auto& line : s.history) text += line + "\n";
  atomic_write(run_dir + "/metrics.jsonl", text);
}

void validate(const TrainConfig& c) {
  auto bad = [](const std::string& what) { throw Error("config: train." + what); };
  if (c.epochs <= 0) bad("epochs must be positive");
  if (c.batch_size <= 0) bad("batch_size must be positive");
  if (!(c.lr > 0) || !std::isfinite(c.lr)) bad("lr must be positive and finite");
  if (c.momentum < 0 || c.weight_decay < 0) bad("momentum and weight_decay must be >= 0");
  if (c.threads <= 0) bad("threads must be positive");
  if (c.checkpoint_every < 0 || c.eval_every < 0) bad("checkpoint_every and eval_every must be >= 0");
  if (c.feature_cache_mb < 0) bad("feature_cache_mb must be >= 0");
  if (!(c.counterfactual_weight >= 0)) bad("counterfactual_weight must be >= 0");
}

// BCE + focal of the batch; with ensemble members, the mean of the members' own losses (each
// member learns on its own, as an ensemble of separately trained models).
// `normaliser` > 0: objects of the global batch (data-parallel), see importance_loss.
LossTerms training_loss(const model::ModelOutput& output, const run::TrainBatch& batch,
                        const TrainConfig& tc, int64_t normaliser) {
  if (!output.member_logits.defined())
    return importance_loss(output.logits, batch.labels, batch.inputs.valid, tc.focal_gamma,
                           tc.focal_alpha, normaliser, batch.weights);
  LossTerms sum;
  const int64_t k = output.member_logits.size(0);
  for (int64_t m = 0; m < k; ++m) {
    LossTerms t = importance_loss(output.member_logits[m], batch.labels, batch.inputs.valid,
                                  tc.focal_gamma, tc.focal_alpha, normaliser, batch.weights);
    sum.total = m == 0 ? t.total : sum.total + t.total;
    sum.bce = m == 0 ? t.bce : sum.bce + t.bce;
    sum.focal = m == 0 ? t.focal : sum.focal + t.focal;
    sum.objects = t.objects;
  }
  sum.total = sum.total / k;
  sum.bce = sum.bce / k;
  sum.focal = sum.focal / k;
  return sum;
}

// train.init_from: the weights of another run's checkpoint (strict: the same architecture), as a
// fresh run's start; its optimiser state and schedule are not taken.
void start_from_run(model::ImportanceNet& net, const std::string& run_dir) {
  const std::string ckpt = run::checkpoint_path(run_dir);
  if (!file_exists(ckpt))
    throw Error(ckpt, 0, "train.init_from: expected a network run folder with a checkpoint.pt");
  try {
    model::load_checkpoint(ckpt, *net);
  } catch (const Error& e) {
    throw Error(ckpt, 0, std::string("train.init_from: the run's network differs from this config's: ") + e.what());
  }
  spdlog::info("train: starting from the weights of {}", ckpt);
}

// The hand-feature normalisation of the network (model.box_features) from every training object.
void fit_box_statistics(model::ImportanceNet& net, const run::BatchBuilder& builder,
                        const std::vector<data::Clip>& clips) {
  if (!net->has_box_features()) return;
  std::vector<torch::Tensor> rows;
  for (const auto& c : clips) {
    run::TrainBatch one = builder.build({&c}, run::InputNeeds{});
    rows.push_back(one.inputs.box_features[0].narrow(0, 0, static_cast<int64_t>(c.objects.size())));
  }
  net->fit_box_statistics(torch::cat(rows));
}

// ---- one optimiser step's gradients, alone or data-parallel ------------------------------
struct StepContext {
  model::ImportanceNet& net;
  torch::optim::Optimizer& optimizer;
  const run::BatchBuilder& builder;
  run::BackboneMapCache* frozen_maps;  // frozen mode: backbone maps instead of images
  run::InputNeeds needs;
  const TrainConfig& tc;
  torch::Device device;
  const WorldInfo& world;
  GradientReducer* reducer;       // data-parallel; null alone
  const CounterfactualTargets* counterfactual;  // train.counterfactual_weight > 0; else null
};

struct StepLoss {
  double total = 0, bce = 0, focal = 0;  // of the whole global batch
  int stop_signal = 0;                   // a rank was asked to stop (SIGINT/SIGTERM)
};

// Rank `world.rank`'s contiguous share [first, last) of a global batch of n clips.
std::pair<size_t, size_t> shard_of(size_t n, const WorldInfo& world) {
  const size_t w = static_cast<size_t>(world.size), r = static_cast<size_t>(world.rank);
  const size_t base = n / w, extra = n % w;
  const size_t first = r * base + std::min(r, extra);
  return {first, first + base + (r < extra ? 1 : 0)};
}

// The step's forward, under bf16 autocast with train.autocast=bf16 (the loss then reads fp32
// logits, so that BCE and focal terms are computed as in fp32 training). With counterfactual
// supervision, also the passes with each guidance factor off, sharing the first pass's parts.
struct StepOutputs {
  model::ModelOutput output;
  std::vector<model::ModelOutput> without;  // [factor] of guidance_factors()
};
StepOutputs autocast_forward(const StepContext& ctx, const run::TrainBatch& batch) {
  StepOutputs out;
  {
    model::PrecisionScope autocast(ctx.tc.autocast);
    if (!ctx.counterfactual) {
      out.output = ctx.net->forward(batch.inputs);
    } else {
      const model::HeadInputs in = ctx.net->prepare(batch.inputs);
      model::ImportanceNetImpl::HeadParts parts;
      out.output = ctx.net->heads(in, model::Guidance::kNone, &parts);
      out.without = ctx.net->heads_without(in, ctx.net->guidance_factors(), &parts);
    }
  }
  if (ctx.tc.autocast == "fp32") return out;
  auto fp32 = [](torch::Tensor& t) {
    if (t.defined()) t = t.to(torch::kFloat);
  };
  fp32(out.output.logits);
  fp32(out.output.member_logits);
  fp32(out.output.aux_loss);
  for (auto& w : out.without) fp32(w.logits);
  return out;
}

// Forward and backward of this rank's share of the global batch `clips`; data-parallel, the
// gradients and loss terms are then summed over the ranks. Afterwards every parameter's grad is
// the global batch's gradient, on every rank.
StepLoss batch_gradients(const StepContext& ctx, const std::vector<const data::Clip*>& clips,
                         int64_t global_step, const std::string& step_name) {
  const bool parallel = ctx.reducer != nullptr;
  // Each rank draws its own random numbers (dropout), a function of the step: resumable exactly.
  if (parallel)
    torch::manual_seed(static_cast<uint64_t>(ctx.tc.seed) * 0x9E3779B97F4A7C15ULL +
                       static_cast<uint64_t>(global_step) * 1000003ULL +
                       static_cast<uint64_t>(ctx.world.rank));
  const auto [first, last] = parallel ? shard_of(clips.size(), ctx.world)
                                      : std::pair<size_t, size_t>{0, clips.size()};
  const std::vector<const data::Clip*> mine(clips.begin() + first, clips.begin() + last);
  int64_t objects = 0;  // of the global batch: every rank knows every clip
  for (const auto* c : clips) objects += static_cast<int64_t>(c->objects.size());

  std::vector<double> stats = {0, 0, 0, static_cast<double>(g_stop_signal)};
  ctx.optimizer.zero_grad();
  if (!mine.empty()) {
    run::TrainBatch batch = ctx.builder.build(mine, ctx.frozen_maps ? run::InputNeeds{} : ctx.needs);
    if (ctx.frozen_maps) ctx.frozen_maps->fill(batch, mine, ctx.needs);
    batch.to(ctx.device);
    const StepOutputs step = autocast_forward(ctx, batch);
    const model::ModelOutput& output = step.output;
    LossTerms loss = training_loss(output, batch, ctx.tc, parallel ? objects : 0);
    if (ctx.counterfactual)
      loss.total = loss.total + counterfactual_loss(output, step.without, ctx.net->guidance_factors(), batch,
                                                    *ctx.counterfactual, ctx.tc.counterfactual_weight,
                                                    parallel ? objects : 0);
    // Auxiliary supervision of a baseline (Li: ego action and trajectory), already weighted;
    // data-parallel, each rank's share counts by its part of the global batch.
    if (output.aux_loss.defined())
      loss.total = loss.total + output.aux_loss * (parallel ? double(last - first) / double(clips.size()) : 1.0);
    loss.total.backward();
    stats[0] = loss.total.item<double>();
    stats[1] = loss.bce.item<double>();
    stats[2] = loss.focal.item<double>();
  }
  if (parallel) ctx.reducer->reduce(stats, step_name);
  StepLoss out{stats[0], stats[1], stats[2], 0};
  if (stats[3] > 0) out.stop_signal = g_stop_signal != 0 ? int(g_stop_signal) : SIGTERM;
  return out;
}

// The counterfactual targets of train.counterfactual_weight > 0 (null at 0). Throws toi::Error
// when the model has no guidance factor to supervise.
std::unique_ptr<CounterfactualTargets> counterfactual_targets(const TrainConfig& tc, const model::ImportanceNet& net,
                                                              const std::vector<data::Drive>& drives) {
  if (tc.counterfactual_weight <= 0) return nullptr;
  if (net->is_baseline() || net->guidance_factors().empty())
    throw Error("train.counterfactual_weight > 0: this model has no guidance factor (DISG or TRG) whose pass "
                "without it could be supervised; set it to 0");
  auto targets = std::make_unique<CounterfactualTargets>(drives);
  spdlog::info("train: counterfactual supervision of {} guidance factor(s), weight {}, rule side files of {} drives",
               net->guidance_factors().size(), tc.counterfactual_weight, targets->drives());
  return targets;
}

// Training-data identity, compared between ranks (they must shard the same clip list).
std::string data_fingerprint(const RunData& data) {
  std::string text = std::to_string(data.train_clips.size()) + " " + std::to_string(data.test_clips.size());
  for (const auto& c : data.train_clips) text += "," + c.drive_id + ":" + std::to_string(c.end_frame);
  return fnv1a_hex(text);
}

}  // namespace

void check_run_folder(const std::string& run_dir, const ExperimentConfig& config, const std::string& config_yaml,
                      bool resume) {
  if (run_dir.empty()) throw Error("train: a run folder (--out) is required");
  run::check_holds_no_other_kind(run_dir, config.model);
  const std::string state = run::trained_state_path(run_dir, config.model);
  if (!resume && file_exists(state))
    throw Error(state, 0, "the run folder already holds a trained " + config.model.kind +
                              ": pass --resume to reuse it, or choose another --out");
  const std::string yaml = run_dir + "/config.yaml";
  if (!resume || !file_exists(yaml)) return;
  const std::string saved = read_file(yaml);
  if (saved != config_yaml)
    throw Error(yaml, 0, "--resume: the config differs from the run's config.yaml (" +
                             first_difference(saved, config_yaml) + ")");
}

EpochRecord fitted_record(const std::vector<eval::ScoredObject>& test, double threshold, double seconds) {
  EpochRecord r;
  r.epoch = 1;
  r.seconds = seconds;
  r.evaluated = !test.empty();
  if (r.evaluated) r.test = eval::evaluate(test, threshold).overall;
  return r;
}

double learning_rate(const TrainConfig& config, int64_t step, int64_t total) {
  if (config.schedule == "constant" || total <= 0) return config.lr;
  const double progress = std::min(1.0, static_cast<double>(step) / static_cast<double>(total));
  return 0.5 * config.lr * (1.0 + std::cos(M_PI * progress));
}

std::string epoch_json(const EpochRecord& r) {
  nlohmann::ordered_json j;
  j["epoch"] = r.epoch;
  j["steps"] = r.steps;
  j["train_loss"] = r.train_loss;
  j["train_bce"] = r.train_bce;
  j["train_focal"] = r.train_focal;
  j["lr"] = r.lr;
  j["evaluated"] = r.evaluated;
  if (r.evaluated) {
    j["test_objects"] = r.test.objects;
    j["test_positives"] = r.test.positives;
    j["test_ap"] = r.test.ap;  // NaN -> null
    j["test_f1"] = r.test.f1;
    j["test_acc"] = r.test.accuracy;
    j["test_precision"] = r.test.precision;
    j["test_recall"] = r.test.recall;
    j["test_tp"] = r.test.confusion.tp;
    j["test_fp"] = r.test.confusion.fp;
    j["test_tn"] = r.test.confusion.tn;
    j["test_fn"] = r.test.confusion.fn;
  }
  j["seconds"] = r.seconds;
  return j.dump();
}

namespace {

// --resume needs a checkpoint of the same config; a fresh run must not overwrite one.
void check_checkpoint_folder(const TrainRequest& request, const std::string& config_yaml,
                             const std::string& ckpt) {
  if (request.resume) {
    if (!file_exists(ckpt))
      throw Error(ckpt, 0, "--resume: the run folder has no checkpoint to continue");
    const auto contents = model::read_checkpoint_contents(ckpt);
    if (contents.config_yaml != config_yaml)
      throw Error(ckpt, 0,
                  "--resume: the config differs from the run's (" +
                      first_difference(contents.config_yaml, config_yaml) +
                      "); resume without --config/--set to use the run's config.yaml");
  } else if (file_exists(ckpt)) {
    throw Error(ckpt, 0,
                "the run folder already holds a checkpoint: pass --resume to continue it, or "
                "choose another --out");
  }
}

std::unique_ptr<torch::optim::Optimizer> make_optimizer(const TrainConfig& tc,
                                                        const std::vector<torch::Tensor>& params) {
  if (tc.optimizer == "adamw")
    return std::make_unique<torch::optim::AdamW>(
        params, torch::optim::AdamWOptions(tc.lr).weight_decay(tc.weight_decay));
  return std::make_unique<torch::optim::SGD>(
      params, torch::optim::SGDOptions(tc.lr).momentum(tc.momentum).weight_decay(tc.weight_decay));
}

// Test metrics of the epoch (rank 0 only), when this epoch evaluates.
void evaluate_epoch(EpochRecord& record, model::ImportanceNet& net, const run::BatchBuilder& builder,
                    const std::vector<const data::Clip*>& test_clips, run::BackboneMapCache* maps,
                    const ExperimentConfig& config, bool progress) {
  const TrainConfig& tc = config.train;
  const bool last = record.epoch == tc.epochs;
  if (test_clips.empty() || !(last || (tc.eval_every > 0 && record.epoch % tc.eval_every == 0)))
    return;
  run::ScoringOptions options;
  options.batch_size = tc.batch_size;
  options.progress = progress;
  options.label = "test " + std::to_string(record.epoch) + "/" + std::to_string(tc.epochs);
  const auto scored = run::score_clips(net, builder, test_clips, maps, options);
  std::vector<double> scores;
  std::vector<int> labels;
  for (const auto& o : scored) {
    scores.push_back(o.score);
    labels.push_back(o.label);
  }
  record.evaluated = true;
  record.test = eval::compute_metrics(scores, labels, config.eval.threshold);
}

void log_all_reduce(const TrainResult& r) {
  if (r.world_size <= 1 || r.steps_run == 0) return;
  const double n = static_cast<double>(r.steps_run);
  spdlog::info("train: {} ranks; all-reduce of {} bucket(s), {:.3f} MB a step: {:.2f} ms a step "
               "of {:.1f} ms ({:.1f} %)",
               r.world_size, r.buckets, r.allreduce_bytes / 1e6, 1e3 * r.allreduce_seconds / n,
               1e3 * r.step_seconds / n, 100.0 * r.allreduce_seconds / std::max(1e-9, r.step_seconds));
}

}  // namespace

void check_data_parallel(const ExperimentConfig& config, int world_size) {
  if (world_size <= 1) return;
  if (run::is_ensemble(config.model))
    throw Error("train: an ensemble trains its members one after another in one process; train a "
                "network member data-parallel on its own (`toi train --config MEMBER --nproc N`)");
  if (run::is_box_baseline(config.model))
    throw Error("train: the box-level baseline " + config.model.kind +
                " is fitted in one process and has no data-parallel training; drop --nproc (or WORLD_SIZE)");
}

namespace {

// The model of config.model.kind: an ensemble's members, a box-level baseline's fit, or the
// network's SGD loop below.
TrainResult train_model(const ExperimentConfig& config, const TrainRequest& request, const TrainHooks& hooks) {
  check_data_parallel(config, request.world.size);
  if (run::is_ensemble(config.model)) return fit_ensemble(config, request, hooks);
  if (run::is_box_baseline(config.model)) return fit_box_baseline(config, request, hooks);
  const TrainConfig& tc = config.train;
  validate(tc);
  if (request.run_dir.empty()) throw Error("train: a run folder (--out) is required");
  run::check_holds_no_other_kind(request.run_dir, config.model);
  const WorldInfo& world = request.world;
  const bool lead = world.rank == 0;  // writes the run folder and evaluates
  const torch::Device device = model::device_of(config.model, world.local_rank);
  at::set_num_threads(tc.threads);
  make_dirs(request.run_dir);
  const std::string config_yaml = to_yaml(config);
  const std::string ckpt = run::checkpoint_path(request.run_dir);
  const std::string split_path = request.run_dir + "/split.txt";
  check_checkpoint_folder(request, config_yaml, ckpt);
  // Local checks first: a rank that fails them stops before the others wait for it.
  std::unique_ptr<ProcessGroup> group;
  if (world.distributed()) {
    group = std::make_unique<ProcessGroup>(world, tc.distributed);
    group->require_same("config", config_yaml);
    group->require_same("--resume flag", request.resume ? "resume" : "fresh");
  }

  RunData data = load_run_data(config, request.sources, request.resume ? split_path : "");
  if (!request.resume && lead) {
    atomic_write(request.run_dir + "/config.yaml", config_yaml);
    data::write_split(data.split, split_path,
                      "split of run " + config.name + " (data.split=" + config.data.split + ")");
  }
  if (data.train_clips.empty()) throw Error(request.sources.annotations_dir, 0, "no training clip has an object");
  if (group) group->require_same("training data (clip list)", data_fingerprint(data));

  torch::manual_seed(static_cast<uint64_t>(tc.seed));
  model::ImportanceNet net(config.model);
  if (!request.resume && !tc.init_from.empty()) start_from_run(net, tc.init_from);
  net->to(device);
  // Before any fitting or caching: a model without guidance or a set without side files is refused first.
  const std::unique_ptr<CounterfactualTargets> counterfactual = counterfactual_targets(tc, net, data.drives);
  const bool frozen = tc.backbone_mode == "frozen";
  if (tc.autocast == "bf16" && (!frozen || !model::cpu_has_bf16_kernels()))
    throw Error("train.autocast=bf16 needs train.backbone_mode=frozen and a CPU with AVX-512 (this one has " +
                std::string(model::cpu_has_bf16_kernels() ? "it; the backbones are not frozen"
                                                         : "no AVX-512, or oneDNN capped below it by ONEDNN_MAX_CPU_ISA") + ")");
  std::vector<torch::Tensor> params;
  for (auto& p : net->named_parameters()) {
    if (frozen && is_backbone_param(p.key())) {
      p.value().set_requires_grad(false);
      continue;
    }
    params.push_back(p.value());
  }
  const auto optimizer_owner = make_optimizer(tc, params);
  torch::optim::Optimizer& optimizer = *optimizer_owner;

  const int64_t n_train = static_cast<int64_t>(data.train_clips.size());
  const int64_t steps_per_epoch = (n_train + tc.batch_size - 1) / tc.batch_size;
  const int64_t total_steps = steps_per_epoch * tc.epochs;

  LoopState state;
  state.prng = static_cast<uint64_t>(static_cast<int64_t>(tc.seed)) ^ 0x746f692d74726169ULL;
  state.train_clips = n_train;
  state.steps_per_epoch = steps_per_epoch;
  state.world_size = world.size;
  if (request.resume) {
    const auto contents = model::load_checkpoint(ckpt, *net);
    state = decode_state(contents.training_state, optimizer, ckpt);
    if (state.train_clips != n_train || state.steps_per_epoch != steps_per_epoch)
      throw Error(ckpt, 0,
                  "--resume: the run had " + std::to_string(state.train_clips) +
                      " training clips, the data now give " + std::to_string(n_train));
    if (state.world_size != world.size)
      throw Error(ckpt, 0,
                  "--resume: the run was trained by " + std::to_string(state.world_size) +
                      " rank(s), this command has " + std::to_string(world.size) +
                      " (WORLD_SIZE / --nproc); resume with " + std::to_string(state.world_size) +
                      " so that it continues exactly");
    if (group)
      group->require_same("checkpoint (" + ckpt + ")",
                          std::to_string(state.global_step) + " " +
                              fnv1a_hex(contents.config_yaml + contents.training_state));
    spdlog::info("resuming {} at epoch {} step {} (global step {})", request.run_dir,
                 state.epoch + 1, state.step_in_epoch, state.global_step);
    if (lead) write_metrics_file(request.run_dir, state);  // agrees with the checkpoint again
  }

  run::BatchBuilder builder(config.model, data.drives, data.cache.get());
  if (!request.resume) fit_box_statistics(net, builder, data.train_clips);
  if (!request.resume && lead) run::write_cue_reference(request.run_dir, config, data.drives, pointers(data.train_clips));
  const run::InputNeeds needs = run::input_needs(net);
  if ((needs.frames || needs.semantic) && !data.cache)
    throw Error("train: this model reads images; give --cache DIR (made by `toi prepare`), or "
                "train an image-free model (configs/boxes.yaml, or model.image_free=true as configs/image_free/net.yaml)");
  std::unique_ptr<run::BackboneMapCache> frozen_maps;
  if (frozen && (needs.frames || needs.semantic)) {
    run::BackboneCacheOptions options;
    options.memory_mb = tc.feature_cache_mb;
    if (tc.feature_cache == "disk") {
      options.disk_dir = tc.feature_cache_dir.empty() ? request.run_dir + "/backbone_maps"
                                                      : tc.feature_cache_dir;
      if (world.distributed()) options.disk_dir += "/rank" + std::to_string(world.rank);
    }
    set_training(net, true);
    frozen_maps = std::make_unique<run::BackboneMapCache>(net, builder, options);
  }
  std::unique_ptr<GradientReducer> reducer;
  if (group)
    reducer = std::make_unique<GradientReducer>(*group, params,
                                                int64_t(tc.distributed.bucket_mb) << 20);

  spdlog::info("train: {} training clips, {} test clips ({}, {} clips without objects "
               "skipped), {} steps/epoch, {} epochs, backbone {}",
               n_train, data.test_clips.size(), drives_text(data.drives), data.empty_clips,
               steps_per_epoch, tc.epochs, frozen ? "frozen" : "finetune");

  SignalGuard signals(hooks.handle_signals);
  TrainResult result;
  result.checkpoint = ckpt;
  result.world_size = world.size;
  auto finish = [&](TrainResult& r) {
    r.steps = state.global_step;
    for (const auto& line : state.history) r.history.push_back(parse_epoch_json(line));
    if (reducer) {
      r.buckets = reducer->buckets();
      r.allreduce_bytes = reducer->bytes_per_step();
      r.allreduce_seconds = reducer->seconds();
    }
    log_all_reduce(r);
    return r;
  };
  auto save = [&]() {
    if (!lead) return;
    if (!all_finite(net))
      throw Error(ckpt, 0,
                  "weights became NaN/Inf at global step " + std::to_string(state.global_step) +
                      "; stopping, the last good checkpoint is kept");
    model::save_checkpoint(ckpt, *net, config_yaml, encode_state(state, optimizer));
  };
  const auto train_clips = pointers(data.train_clips);
  const auto test_clips = pointers(data.test_clips);
  const StepContext ctx{net, optimizer, builder, frozen_maps.get(), needs, tc, device, world,
                        reducer.get(), counterfactual.get()};

  while (state.epoch < tc.epochs) {
    const int epoch = state.epoch + 1;
    if (state.order.empty()) state.order = shuffled_order(n_train, state.prng);
    const auto epoch_start = std::chrono::steady_clock::now();
    const double seconds_before = state.epoch_seconds;
    set_training(net, frozen);
    {
      ProgressBar bar("epoch " + std::to_string(epoch) + "/" + std::to_string(tc.epochs),
                      n_train - std::min(n_train, state.step_in_epoch * tc.batch_size), "clips",
                      hooks.progress);
      while (state.step_in_epoch < steps_per_epoch) {
        const auto step_start = std::chrono::steady_clock::now();
        const int64_t begin = state.step_in_epoch * tc.batch_size;
        const int64_t end = std::min(n_train, begin + tc.batch_size);
        std::vector<const data::Clip*> clips;
        for (int64_t i = begin; i < end; ++i) clips.push_back(train_clips[state.order[i]]);
        const std::string step_name = "epoch " + std::to_string(epoch) + " step " +
                                      std::to_string(state.step_in_epoch + 1) + " (global step " +
                                      std::to_string(state.global_step + 1) + ")";
        const StepLoss loss = batch_gradients(ctx, clips, state.global_step, step_name);
        if (!std::isfinite(loss.total))
          throw Error(ckpt, 0,
                      "loss is " + std::string(std::isnan(loss.total) ? "NaN" : "Inf") + " at " +
                          step_name + "; stopping. The last good checkpoint is kept (try a smaller train.lr)");
        const double lr = learning_rate(tc, state.global_step, total_steps);
        for (auto& group_options : optimizer.param_groups()) group_options.options().set_lr(lr);
        optimizer.step();

        state.loss_sum += loss.total;
        state.bce_sum += loss.bce;
        state.focal_sum += loss.focal;
        ++state.step_in_epoch;
        ++state.global_step;
        const auto now = std::chrono::steady_clock::now();
        result.step_seconds += std::chrono::duration<double>(now - step_start).count();
        ++result.steps_run;
        state.epoch_seconds = seconds_before + std::chrono::duration<double>(now - epoch_start).count();
        char postfix[96];
        std::snprintf(postfix, sizeof postfix, "loss %.4f  lr %.2e",
                      state.loss_sum / static_cast<double>(state.step_in_epoch), lr);
        bar.set_postfix(postfix);
        bar.advance(end - begin);
        if (hooks.after_step) hooks.after_step(state.global_step, net);

        // Alone: a signal stops at once; data-parallel: at the step all ranks agreed on it.
        const int stop_signal = reducer ? loss.stop_signal : int(g_stop_signal);
        if (stop_signal != 0) {
          save();
          bar.finish();
          result.interrupted = true;
          result.signal = stop_signal;
          if (lead)  // the other ranks stop at the same step; rank 0 reports for all
            spdlog::warn("train: stopped by signal {} at epoch {} step {}; checkpoint {} written, "
                         "continue with --resume",
                         result.signal, epoch, state.step_in_epoch, ckpt);
          return finish(result);
        }
        if (tc.checkpoint_every > 0 && state.global_step % tc.checkpoint_every == 0 &&
            state.step_in_epoch < steps_per_epoch)
          save();
      }
      bar.finish();
    }

    EpochRecord record;
    record.epoch = epoch;
    record.steps = state.global_step;
    record.train_loss = state.loss_sum / static_cast<double>(steps_per_epoch);
    record.train_bce = state.bce_sum / static_cast<double>(steps_per_epoch);
    record.train_focal = state.focal_sum / static_cast<double>(steps_per_epoch);
    record.lr = learning_rate(tc, state.global_step - 1, total_steps);
    if (lead) evaluate_epoch(record, net, builder, test_clips, frozen_maps.get(), config, hooks.progress);
    record.seconds =
        seconds_before +
        std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_start).count();
    spdlog::info("epoch {}/{}: train loss {:.4f} (bce {:.4f}, focal {:.4f}); test AP {} F1 {} "
                 "Acc {} ({} objects); {:.1f} s",
                 epoch, tc.epochs, record.train_loss, record.train_bce, record.train_focal,
                 record.evaluated ? eval::format_percent(record.test.ap) : "-",
                 record.evaluated ? eval::format_percent(record.test.f1) : "-",
                 record.evaluated ? eval::format_percent(record.test.accuracy) : "-",
                 record.test.objects, record.seconds);

    state.history.push_back(epoch_json(record));
    state.epoch = epoch;
    state.step_in_epoch = 0;
    state.order.clear();
    state.loss_sum = state.bce_sum = state.focal_sum = 0;
    state.epoch_seconds = 0;
    save();
    if (lead) write_metrics_file(request.run_dir, state);
  }
  if (lead) write_metrics_file(request.run_dir, state);
  return finish(result);
}

}  // namespace

TrainResult run_training(const ExperimentConfig& config, const TrainRequest& request,
                         const TrainHooks& hooks) {
  TrainResult result = train_model(config, request, hooks);
  // Every kind ends here: eval.calibration's map, from out-of-fold scores of the training drives.
  if (!result.interrupted && request.world.rank == 0) fit_score_calibration(config, request, hooks);
  return result;
}

}  // namespace toi::train
