name: fuzz
data:
  clip_length: 8
  format: ohnbar
  test_drives: ["0005", "0009"]
model:
  use_trg: false
  gate: soft
  beta: 2.2
prep:
  flow:
    method: farneback
