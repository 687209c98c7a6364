base: &b {clip_length: 4}
data: *b
