# Table 2 row 3: Goal (Gao, Tawari, Martin, ICRA 2019): per-object LSTMs over ROI features of V
# and M + box trajectory, fused with the ego car's goal (its next 10 frames of OXTS speed and yaw
# rate) (docs/baselines.md).
inherit: ../paper.yaml
name: table2_row3_goal
model:
  kind: goal
