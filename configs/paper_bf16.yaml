# The paper's model for deployment on a CPU with AVX512-BF16: backbones and the LSTM input
# projection under bf16 autocast, the per-object heads on a bf16 copy of the weights (LayerNorm and
# the masked attentions stay fp32). Same weights and checkpoints as paper.yaml; scores differ from
# the fp32 model by a few 1e-3 (tests/model, tests/infer). `toi bench --config configs/paper_bf16.yaml`.
inherit: paper.yaml
name: paper_bf16
model:
  precision: bf16
infer:
  heads_precision: bf16
