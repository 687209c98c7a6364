name: disg20
model:
  use_trg: false
