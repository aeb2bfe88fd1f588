# The likelihood `scripts/demo.sh` and docs/tracking.md track with: the defaults
# (data/likelihood/default.yaml) plus Crombag's silhouette overlap (eq. 5.1), which lowered the
# MPJPE of the synthetic 4-view walk from 74.6 to 64.0 mm (docs/tracking.md, "Accuracy").
overlap_weight: 1.0
# No self-collision prior: the primitives are fatter than the MakeHuman body, so real contact
# poses intersect (the committed walk's stop puts a hand 7 cm into the pelvis primitive), and
# without it the tracker is no worse on 4 views, and on 1 view within the spread between
# near-equal settings (docs/tracking-rounds.md, Round 8).
collision_weight: 0.0
