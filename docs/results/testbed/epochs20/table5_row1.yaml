name: trg20
model:
  use_disg: false
