# The README's main job (scripts/demo.sh): the testbed model (configs/testbed.yaml: 128 x 128,
# frozen 1/8-width backbones, T = 4, AdamW 1e-3) plus the box-geometry stream (model.use_geometry,
# beyond the paper: each object's box trajectory over the clip, added before the OIE;
# docs/model.md). On `toi synth --drives 12 --frames 150 --seed 1` with drives 0011-0012 held out
# it reaches test AP 83.3, the paper's network alone 72.0; on the testbed's 5 test drives over 3
# seeds 76.2 ± 3.3 against 68.5 ± 9.5 (docs/training.md, "The testbed").
inherit: testbed.yaml
name: demo
data:
  test_drives: [ "0011", "0012" ]
model:
  use_geometry: true
# The tracker of `toi predict --detections` (step 6): with toi synth's simulated detector, whose
# false positives score below track.new_track_score, a birth is reported at once (min_hits 1:
# MOTA 75.4 and important-object recall 95.4 % on the training drives 0001-0010, against 69.3 and
# 81.2 % with the then default 4, which was chosen on MOT15's public detections; docs/tracking.md).
# The rest: births from score 0.4, 3 s lost (30 frames at 10 fps), no OC-SORT direction term,
# every match reported (no report threshold: the simulated detector's scores say nothing of a
# box's quality, docs/tracking.md), the Kalman noise per frame. The box reported is the filtered
# one with the looser aspect noise 0.1 (toi's defaults), not the detection: chosen on the training
# drives 0001-0010 by the AP of the demo run's scores from detections against from the true boxes
# (79.6 against 79.0, ratio 0.873 against 0.867; 7 of 10 drives better, mean +0.9 AP a drive).
# On the held-out 0011-0012 that is 76.5 against 76.1 (0.902 and 0.896 of the true boxes' 84.8).
track:
  min_hits: 1
  new_track_score: 0.4
  max_lost_s: 3.0
  report_box: "filtered"
  oc_direction_weight: 0.0
  report_score: 0.0
  report_quantile: 0.0
  aspect_noise: 0.1
  noise_fps: 0.0
