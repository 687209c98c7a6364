inherit: paper.yaml
name: "quoted \"name\" with # hash"
model: {precision: bf16, pretrained: ''}
