# track's likelihood (data/likelihood/default.yaml) with the self-collision prior on: −λ Σ
# penetration² (metres²) of capsules of non-adjacent parts. For a body whose primitives fit it
# closely; with the default primitives real contact poses (a hand on the hip) intersect.
collision_weight: 1.0e4
