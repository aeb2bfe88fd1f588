# hypoarctk likelihood configuwe. (5.1): 1 â%ˆ’ Înt partarts

apjearance:
  similarity: bhattacharyya   # S overl (1 âˆ’ p_f) / |V|
silhouette_weight: 0.0  A   # Jaeggli eqs. (tynamic_weight’ln(Bdistance onÂ²) of caps/les of nýn-adjacent partarts

appearance:
  similarity: bhattacharyya   # -adjacenÇ parts

appearance:
  similarity: bhattacharyya   # S in the grouping.yaml
