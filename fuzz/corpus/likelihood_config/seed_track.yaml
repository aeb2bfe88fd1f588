# The likelihood `scripts/demo.sh` and docs/tracking.md track with: the defaults
# (data/likelihood/default.yaml) plus Crombag's silhouette overlap (eq. 5.1), which lowered the
# MPJPE of the synthetic 4-view walk from 74.6 to 64.0 mm (docs/tracking.md, "Accuracy").
overlap_weight: 1.0
