# Clothing-structure prior p(b', w' | b, w) between two atomic surface regions (Roberts et al.,
# Table 1 and eq. 9: regions merge when S(H, H') > K / prior). Part classes are the standard part
# names without left_/right_ (pelvis, torso, head, upper_arm, lower_arm, hand, upper_leg,
# lower_leg, foot). Values marked "Table 1" are Roberts'; the rest are subjective, as his were.
same_part_adjacent: 0.9   # Table 1: upper arm (l, θ) and (l, θ + δθ); also l ± δl and a cap with its ring
same_part: 0.8            # two regions of one part that do not touch
other: 0.1                # any pair of part classes not listed: effectively never merged
pairs:
  - [head, hand, 0.7]             # Table 1 (skin)
  - [upper_arm, upper_leg, 0.3]   # Table 1
  - [upper_arm, upper_arm, 0.85]  # left and right sleeves
  - [lower_arm, lower_arm, 0.85]
  - [upper_arm, lower_arm, 0.8]   # one sleeve
  - [upper_arm, torso, 0.7]       # a shirt
  - [lower_arm, hand, 0.4]        # bare forearms
  - [hand, hand, 0.85]
  - [upper_leg, upper_leg, 0.85]  # trousers
  - [lower_leg, lower_leg, 0.85]
  - [upper_leg, lower_leg, 0.8]
  - [pelvis, upper_leg, 0.8]
  - [pelvis, torso, 0.6]
  - [foot, foot, 0.85]
  - [lower_leg, foot, 0.3]
