{data: {degenerate: skip, min_box_px: 1.5}, train: {}, eval: {}, infer: {}, synth: {}}
