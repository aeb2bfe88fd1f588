# hypotrack likelihood configuration: every cue, weight and constant (docs/likelihood.md).
# log L = Σ_views Σ_cues weight × log p_cue + log priors. A weight of 0 turns a cue off.
# Missing keys keep these defaults; unknown keys and out-of-range values are errors.

dynamic_weight: 1.0        # p_dynamic, Roberts eq. (6): visibility-weighted region similarity
similarity: bhattacharyya  # S in eq. (6): bhattacharyya | intersection | chi2
background_weight: 1.0     # p_background, Roberts eq. (11): Σ_V p_f / Σ_I p_f
overlap_weight: 1.0        # Crombag eq. (5.1): 1 − Σ_V (1 − p_f) / |V|
silhouette_weight: 0.0     # Jaeggli eqs. (8)-(9): exp(−ln(BC)² / 2σ²) on foreground maps
silhouette_sigma: 0.3
edge_weight: 0.0           # Menezes §2.1: exp(−λ D² / 2σ²), D = mean edge distance on the outline (pixels)
edge_lambda: 1.0
edge_sigma: 4.0
keypoint_weight: 1.0       # − w × the keypoint cost: confidence-weighted Geman–McClure reprojection error
keypoint_sigma: 0.1        # of the 2D detections (docs/keypoints.md), σ a fraction of the person's height
keypoint_min_confidence: 0.3   # detections below it are missing
keypoint_gate: 0.25        # detections farther than this × the person's height from the last estimate are dropped
prefilter_margin: 0.5      # > 0: hypotheses whose keypoint and prior terms lie more than this below their batch's
                           # best are not rendered (they score those terms + the batch's worst image terms)
floor: 1.0e-6              # probabilities are clamped here before the log

# Priors (need a pose space)
limit_weight: 0.01         # Roberts' quadratic ramp: − w Σ (degrees past a limit)²
stabiliser_weight: 0.0     # Menezes §2.4: − λ_st ||x_def − x||² (degrees, metres)
collision_weight: 0.0      # − λ_co Σ penetration² (metres²) of capsules of non-adjacent parts (off: the
                           # primitives are fatter than a real body, so real contact poses intersect)

appearance:
  similarity: bhattacharyya   # S in the grouping, eqs. (8)-(9)
  merge_k: 0.6                # K of eq. (9): merge when S · prior > K
  target_groups: 0            # > 0: merge the best pairs until this many groups remain (Fig. 7)
  split_threshold: 0.3        # an atomic region splits off when S(region, its group) < this
  min_region_pixels: 4        # fewer foreground pixels: no data for the region this frame
  update_rate: 0.2            # c of eq. (12)
  update_foreground: 0.5      # only pixels with p_f ≥ this update the histograms
  # prior_table: clothing_prior.yaml   # relative to this file; default data/likelihood/clothing_prior.yaml
