# track's likelihood (data/likelihood/default.yaml) with Menezes' edge cue (§2.1): the model's
# outline against the frame's edge distance map. The coarse stages do not support it: track with
# --coarse-work-fraction 0.
edge_weight: 1.0
