#include "run/explain.h"

#include <nlohmann/json.hpp>

#include <memory>

#include "core/error.h"
#include "core/fs.h"
#include "model/importance_net.h"
#include "model/weights.h"
#include "run/box_scoring.h"
#include "run/ensemble_scoring.h"
#include "run/run_folder.h"
#include "run/run_scoring.h"
#include "run/scoring.h"
#include "run/state_file.h"

namespace toi::run {
namespace {

constexpr const char* kReferenceFormat = "toi-cue-reference";
constexpr int kReferenceVersion = 1;

std::string reference_path(const std::string& run_dir) { return run_dir + "/cue_reference.json"; }

bool is_box_network(const model::ModelConfig& m) {
  return m.kind == "importance_net" && m.image_free && m.box_features > 0 && !m.use_geometry && !m.use_trg;
}

// A network with a guidance factor to switch off (DISG's intention or semantics, or TRG).
bool is_guided_network(const model::ModelConfig& m) {
  if (m.kind != "importance_net" || is_box_network(m)) return false;
  const bool disg = !m.image_free && m.use_spatial && m.use_disg && (m.use_intention || m.use_semantics);
  return disg || m.use_trg;
}

// The feature options the model reads its "box" rows with (the network: the set of its
// model.box_features columns, as BatchBuilder; a baseline: its own baseline section).
baselines::BaselineConfig feature_config(const ExperimentConfig& config) {
  if (is_box_baseline(config.model)) return learner_config(config);
  return config.model.box_features > 0 ? baselines::box_set_of_width(config.model.box_features)
                                       : baselines::BaselineConfig{};
}

// The image-free network of RUN/checkpoint.pt scoring rows as one-object clips.
baselines::RowScorer checkpoint_row_scorer(const ExperimentConfig& config, const std::string& run_dir) {
  const std::string ckpt = checkpoint_path(run_dir);
  if (!file_exists(ckpt)) throw Error(ckpt, 0, "no checkpoint: train the run first (`toi train --out RUN`)");
  model::ImportanceNet net(config.model);
  model::load_checkpoint(ckpt, *net);
  return network_row_scorer(net, config.data.clip_length);
}

baselines::RowScorer row_scorer_of(const ExplainedRun& run);

baselines::RowScorer ensemble_row_scorer(const ExplainedRun& run) {
  const auto quantiles = std::make_shared<std::vector<std::vector<double>>>(ensemble_quantiles(run.config, run.dir));
  if (quantiles->size() != run.members.size())
    throw Error(run.dir, 0, std::to_string(quantiles->size()) + " members' score quantiles for " +
                                std::to_string(run.members.size()) + " members (expected one per member; retrain the run)");
  std::vector<baselines::RowScorer> members;
  for (size_t k = 0; k < run.members.size(); ++k) members.push_back(row_scorer_of({run.members[k], member_dir(run.dir, k), {}}));
  const std::string how = run.config.model.combine;
  return [members, quantiles, how](const baselines::FeatureTable& rows, const std::vector<double>& yaw) {
    std::vector<std::vector<double>> scored;
    for (const auto& m : members) scored.push_back(m(rows, yaw));
    std::vector<double> out(static_cast<size_t>(rows.rows())), one(members.size());
    for (size_t i = 0; i < out.size(); ++i) {
      for (size_t k = 0; k < members.size(); ++k) one[k] = scored[k][i];
      out[i] = combine_member_scores(how, one, *quantiles);
    }
    return out;
  };
}

// Where an explainable run keeps its reference: its own folder, or (ensembles) member 1's.
std::string reference_dir(const ExplainedRun& run) {
  return is_ensemble(run.config.model) ? member_dir(run.dir, 0) : run.dir;
}

// guidance_ablation (explain.h): per batch, heads() as is and with each factor off.
RunExplanation explain_guidance(const ExperimentConfig& config, const std::string& run_dir,
                                const std::vector<data::Drive>& drives, const std::vector<const data::Clip*>& clips,
                                const prep::PreparedCache* cache) {
  RunScoringOptions options;
  options.cache = cache;
  OpenedNetwork opened = open_network(config, run_dir, drives, options);
  const std::vector<model::Guidance> factors = opened.net->guidance_factors();
  RunExplanation out;
  out.method = "guidance_ablation";
  out.names = guidance_names(opened.net);
  ScoringOptions scoring = scoring_options(config, options);
  scoring.progress = false;
  for_each_batch(opened.net, *opened.builder, clips, opened.maps.get(), scoring,
                 [&](const TrainBatch& batch, const model::HeadInputs& in) {
                   std::vector<eval::ScoredObject> full;
                   model::ImportanceNetImpl::HeadParts parts;
                   append_scores(batch, opened.net->heads(in, model::Guidance::kNone, &parts).scores, full);
                   std::vector<std::vector<eval::ScoredObject>> without(factors.size());
                   const auto passes = opened.net->heads_without(in, factors, &parts);
                   for (size_t k = 0; k < factors.size(); ++k) append_scores(batch, passes[k].scores, without[k]);
                   std::vector<double> off(factors.size());
                   for (size_t i = 0; i < full.size(); ++i) {
                     for (size_t k = 0; k < factors.size(); ++k) off[k] = without[k][i].score;
                     out.reasons.emplace_back();
                     out.objects.push_back(guidance_attribution(full[i].score, off, out.names, out.reasons.back()));
                   }
                 });
  return out;
}

// run_row_scorer for a run explain_unsupported accepts (an ensemble's members are accepted with it).
baselines::RowScorer row_scorer_of(const ExplainedRun& run) {
  const ExperimentConfig& config = run.config;
  if (is_ensemble(config.model)) return ensemble_row_scorer(run);
  if (is_box_network(config.model)) return checkpoint_row_scorer(config, run.dir);
  if (is_guided_network(config.model))
    throw Error(run.dir, 0, "the network reads more than box features: its reasons are its guidance factors");
  std::shared_ptr<baselines::BoxModel> model = read_box_model(run.dir, config);
  return [model](const baselines::FeatureTable& rows, const std::vector<double>&) { return model->score(rows); };
}

}  // namespace

baselines::RowScorer network_row_scorer(model::ImportanceNet net, int64_t clip_length) {
  net->eval();
  return [net, clip_length](const baselines::FeatureTable& rows, const std::vector<double>& yaw) mutable {
    torch::NoGradGuard no_grad;
    const int64_t r = rows.rows(), f = rows.cols();
    model::ClipBatch b;
    b.box_features = torch::from_blob(const_cast<float*>(rows.x.data()), {r, 1, f}, torch::kFloat).clone();
    b.boxes = torch::zeros({r, 1, clip_length, 4});
    b.valid = torch::ones({r, 1}, torch::kBool);
    b.yaw_rate = torch::tensor(std::vector<float>(yaw.begin(), yaw.end()));
    const torch::Tensor s = net->forward(b).scores.select(1, 0).to(torch::kDouble).contiguous();  // [r]
    return std::vector<double>(s.data_ptr<double>(), s.data_ptr<double>() + r);
  };
}

baselines::CueAttribution guidance_attribution(double score, const std::vector<double>& without,
                                               const std::vector<std::string>& names, std::string& reason) {
  baselines::CueAttribution a;
  const double z = baselines::logit(score);
  a.bias = z;
  int best = -1;
  for (size_t k = 0; k < without.size(); ++k) {
    a.cues.push_back(z - baselines::logit(without[k]));
    a.bias -= a.cues.back();
    if (a.cues.back() > 0 && (best < 0 || a.cues.back() > a.cues[static_cast<size_t>(best)])) best = static_cast<int>(k);
  }
  reason = best < 0 ? "bottom_up" : names.at(static_cast<size_t>(best));
  return a;
}

std::vector<std::string> guidance_names(const model::ImportanceNet& net) {
  std::vector<std::string> names;
  for (auto g : net->guidance_factors()) names.push_back(model::guidance_name(g));
  return names;
}

ExplainedRun open_explained_run(const ExperimentConfig& config, const std::string& run_dir) {
  ExplainedRun run{config, run_dir, {}};
  if (!is_ensemble(config.model)) return run;
  for (size_t k = 0; k < config.model.members.size(); ++k)
    run.members.push_back(run_dir.empty() ? member_config(config, k) : load_config(member_dir(run_dir, k) + "/config.yaml"));
  return run;
}

std::string explain_unsupported(const ExplainedRun& run) {
  const model::ModelConfig& m = run.config.model;
  if (is_ensemble(m)) {
    const auto& members = run.members;
    for (const auto& member : members) {
      const std::string why = explain_unsupported(open_explained_run(member));
      if (!why.empty()) return "ensemble member " + member.name + ": " + why;
      const baselines::BaselineConfig a = feature_config(member), b = feature_config(members.front());
      if (a.motion_window != b.motion_window || a.cue_features != b.cue_features)
        return "the ensemble's members read different box features (motion windows or baseline.cue_features)";
    }
    return "";
  }
  if (is_box_baseline(m)) {
    if (m.kind == "saliency") return "the saliency row scores pixels, not box features";
    if (m.kind == "ohnbar") return "Ohn-Bar's model reads its own attribute features, not the box cues";
    return "";
  }
  if (is_box_network(m) || is_guided_network(m)) return "";
  return "the network has neither box features alone nor a guidance factor to switch off; reasons are given "
         "for models of the box features (model.image_free with box_features, no geometry, no TRG), box "
         "baselines, their ensembles and networks with DISG or TRG";
}

namespace {

// Throws toi::Error with explain_unsupported's reason.
void require_reasons(const ExplainedRun& run) {
  const std::string why = explain_unsupported(run);
  if (!why.empty()) throw Error(run.dir, 0, "no reasons for this run: " + why);
}

}  // namespace

void write_cue_reference(const std::string& run_dir, const ExperimentConfig& config,
                         const std::vector<data::Drive>& drives, const std::vector<const data::Clip*>& train_clips) {
  if (is_ensemble(config.model) || train_clips.empty()) return;
  const ExplainedRun run = open_explained_run(config, run_dir);
  const bool reads_box = is_box_baseline(config.model) ? explain_unsupported(run).empty() : config.model.box_features > 0;
  if (!reads_box) return;
  const ExplainedRows rows = explained_rows(run, drives, train_clips);
  const baselines::CueReference r = baselines::cue_reference(rows.table, rows.yaw_rate_deg_s);
  nlohmann::ordered_json j;
  j["format"] = kReferenceFormat;
  j["version"] = kReferenceVersion;
  j["feature_names"] = r.feature_names;
  j["means"] = r.means;
  j["yaw_rate_deg_s"] = r.yaw_rate_deg_s;
  j["objects"] = r.objects;
  atomic_write(reference_path(run_dir), j.dump() + "\n");
}

baselines::CueReference read_cue_reference(const std::string& run_dir) {
  const std::string path = reference_path(run_dir);
  if (!file_exists(path))
    throw Error(path, 0, "no cue reference (training writes it since reasons exist): retrain the run to explain its scores");
  const nlohmann::json j = read_state_file(path, kReferenceFormat, kReferenceVersion, "cue reference");
  baselines::CueReference r;
  try {
    r.feature_names = j.at("feature_names").get<std::vector<std::string>>();
    r.means = j.at("means").get<std::vector<double>>();
    r.yaw_rate_deg_s = j.at("yaw_rate_deg_s").get<double>();
    r.objects = j.at("objects").get<int64_t>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(path, 0, std::string("expected feature_names, means, yaw_rate_deg_s and objects: ") + e.what());
  }
  if (r.means.size() != r.feature_names.size())
    throw Error(path, 0, std::to_string(r.means.size()) + " means for " + std::to_string(r.feature_names.size()) + " features");
  return r;
}

baselines::RowScorer run_row_scorer(const ExplainedRun& run) {
  require_reasons(run);
  return row_scorer_of(run);
}

ExplainedRows explained_rows(const ExplainedRun& run, const std::vector<data::Drive>& drives,
                             const std::vector<const data::Clip*>& clips) {
  const baselines::BaselineConfig features =
      feature_config(is_ensemble(run.config.model) ? run.members.front() : run.config);
  ExplainedRows out;
  out.table = baselines::feature_table(clips, frame_sizes(drives), "box", features);
  for (const auto* c : clips) out.yaw_rate_deg_s.insert(out.yaw_rate_deg_s.end(), c->objects.size(), c->yaw_rate_deg_s);
  return out;
}

RunExplanation explain_run_clips(const ExplainedRun& run, const std::vector<data::Drive>& drives,
                                 const std::vector<const data::Clip*>& clips, const prep::PreparedCache* cache) {
  require_reasons(run);
  const ExperimentConfig& config = run.config;
  const std::string& run_dir = run.dir;
  if (is_guided_network(config.model)) return explain_guidance(config, run_dir, drives, clips, cache);
  const ExplainedRows rows = explained_rows(run, drives, clips);
  RunExplanation out;
  out.names = baselines::cue_names();
  if (config.model.kind == "xgboost") {
    const auto model = read_box_model(run_dir, config);
    out.method = "tree_shap";
    out.objects = baselines::grouped_contributions(model->margin_contributions(rows.table), rows.table.rows(),
                                                   rows.table.names);
  } else {
    out.method = "cue_shapley";
    out.objects = baselines::cue_shapley(rows.table, rows.yaw_rate_deg_s, read_cue_reference(reference_dir(run)),
                                         row_scorer_of(run));
  }
  for (const auto& a : out.objects) out.reasons.push_back(baselines::top_cue(a));
  return out;
}

}  // namespace toi::run
