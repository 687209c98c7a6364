#pragma once
// Tiny TorchScript "segmentation models" (as method sources) for the tests that save one with
// torch::jit::Module::define and load it back through prep/torchscript_segmenter.h.

namespace toi::test {

// A "segmentation model": the class is the index of the centre nearest the normalised red
// channel; centres evenly spread over [-2.2, 2.3] (the range of ImageNet-normalised red).
inline constexpr const char* kTinySegmenter = R"(
def forward(self, x):
    k = torch.arange(19).to(x.dtype).view(1, 19, 1, 1)
    centres = -2.2 + k * (4.5 / 18.0)
    r = x[:, 0:1, :, :]
    return -(r - centres) * (r - centres)
)";

inline constexpr const char* kTinyDictSegmenter = R"(
def forward(self, x):
    k = torch.arange(19).to(x.dtype).view(1, 19, 1, 1)
    centres = -2.2 + k * (4.5 / 18.0)
    r = x[:, 0:1, ::2, ::2]
    return {"out": -(r - centres) * (r - centres), "aux": r}
)";

}  // namespace toi::test
