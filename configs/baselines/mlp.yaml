# A plain MLP (2 x 64 ReLU, Adam lr 1e-3, weight decay 1e-4, 300 epochs, BCE) on the box feature
# set of logreg.yaml, standardised. docs/baselines.md has its cross-validated figures.
inherit: ../paper.yaml
name: mlp
model:
  kind: mlp
baseline:
  mlp_hidden: 64
  mlp_layers: 2
  mlp_lr: 0.001
  mlp_weight_decay: 0.0001
  mlp_epochs: 300
