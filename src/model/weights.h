#pragma once
// Weights I/O: toi checkpoints, and torchvision's ResNet18 `.pth` state dicts.
//
// A checkpoint is a zip (PyTorch's container format; model/checkpoint_format.h) holding
//   version             the format version (kCheckpointVersion), text
//   config.yaml         the resolved experiment config given by the caller
//   training_state.bin  opaque bytes given by the caller (optimiser, epoch, ...)
//   model.pth           the model's parameters and buffers as a torch.save-compatible state dict
// written atomically (tmp file + rename). Every zip read here (checkpoints, `.pth` files) is
// verified first (structure and the CRC-32 of every entry, core/zip.h): a truncated or
// bit-flipped file is a toi::Error naming it. Legacy (pre-1.6) `.pth` files carry no checksum.
#include <torch/torch.h>

#include <map>
#include <string>

#include "model/checkpoint_format.h"

namespace toi::model {

class ResNet18BackboneImpl;

struct CheckpointContents {
  int version = 0;
  std::string config_yaml;     // as given to save_checkpoint
  std::string training_state;  // as given to save_checkpoint
};

// Saves every parameter and buffer of `model` by name with the caller's config text and
// training state. Throws toi::Error naming the path on failure.
void save_checkpoint(const std::string& path, const torch::nn::Module& model,
                     const std::string& config_yaml, const std::string& training_state = "");

// Reads the config and training state only (to build the model from the config first).
CheckpointContents read_checkpoint_contents(const std::string& path);

// Loads a checkpoint into `model` (strict: every key present with its shape). A checkpoint of
// another config fails with a toi::Error listing each missing, unexpected and mis-shaped key
// with shapes.
CheckpointContents load_checkpoint(const std::string& path, torch::nn::Module& model);

// ---- PyTorch state dict files ----------------------------------------------------------------
// A state dict (name -> tensor) read from a file written by torch.save: the zip format (>= 1.6,
// `archive/data.pkl` + `archive/data/N`) or the legacy pre-1.6 format (a sequence of pickles
// followed by raw storages). Understands the pickles PyTorch writes for plain dicts and for
// OrderedDict (with `_metadata`). Throws toi::Error naming the file and what was unexpected.
using StateDict = std::map<std::string, torch::Tensor>;
StateDict read_state_dict_file(const std::string& path);
// Writes a state dict as torch.save would (zip format; Python's torch.load reads it).
void write_state_dict_file(const std::string& path, const StateDict& state);

// Copies `state` into `module` by parameter / buffer name. Keys whose first component is in
// `ignored_prefixes` (e.g. "fc." of a torchvision classifier) are skipped. Any missing,
// unexpected or mis-shaped key fails with a toi::Error naming each key (and shapes);
// `origin` names the source in the message.
void load_state_dict(torch::nn::Module& module, const StateDict& state, const std::string& origin,
                     const std::vector<std::string>& ignored_prefixes = {});

// Loads torchvision's resnet18 `.pth` (e.g. resnet18-f37072fd.pth) into a backbone; the
// classifier `fc.*` is ignored (the backbone has none).
void load_torchvision_resnet18(const std::string& path, torch::nn::Module& backbone);

}  // namespace toi::model
