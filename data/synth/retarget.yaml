# Rig bones of data/mesh/makehuman/default.mhskel driven by BVH joints, per skeleton family
# (the families of hypotrack's body mappings, data/body/). Format in docs/synth.md:
#   reference: rest | first   pose at which mesh and skeleton are aligned: the rest pose or the
#                             BVH file's frame 0 (CC_Base's rest pose
#                             is not a standing figure, so it aligns at the first frame)
#   up, lateral:              BVH joints spanning the trunk and right→left hip; with the mesh's
#                             joints at the same places they fix the body's facing
#   joints: BVH joint: {at: rig bone whose head is the joint, rig: [bones it drives],
#                       to: BVH joint | end_site (its bone, stretched to the BVH length; on the
#                           mesh it ends at that joint's `at` head if mapped, else at `at`'s tail),
#                       stretch: false (keep the mesh's length: hands, feet, heads)}
# Rig bones not listed follow their nearest listed rig ancestor.
cgspeed:
  reference: rest
  up: [Hips, Neck1]
  lateral: [RightUpLeg, LeftUpLeg]
  joints:
    Hips: {at: spine05, rig: [root, pelvis.L, pelvis.R]}
    LowerBack: {at: spine05, rig: [spine05, spine04, spine03], to: Spine}
    Spine: {at: spine02, rig: [spine02], to: Spine1}
    Spine1: {at: spine01, rig: [spine01], to: Neck1}
    Neck1: {at: neck01, rig: [neck01, neck02, neck03], to: Head}
    Head: {at: head, rig: [head], to: end_site}
    LeftShoulder: {at: spine01, rig: [clavicle.L, shoulder01.L], to: LeftArm}
    LeftArm: {at: upperarm01.L, rig: [upperarm01.L, upperarm02.L], to: LeftForeArm}
    LeftForeArm: {at: lowerarm01.L, rig: [lowerarm01.L, lowerarm02.L], to: LeftHand}
    LeftHand: {at: wrist.L, rig: [wrist.L], to: LFingers, stretch: false}
    RightShoulder: {at: spine01, rig: [clavicle.R, shoulder01.R], to: RightArm}
    RightArm: {at: upperarm01.R, rig: [upperarm01.R, upperarm02.R], to: RightForeArm}
    RightForeArm: {at: lowerarm01.R, rig: [lowerarm01.R, lowerarm02.R], to: RightHand}
    RightHand: {at: wrist.R, rig: [wrist.R], to: RFingers, stretch: false}
    LeftUpLeg: {at: upperleg01.L, rig: [upperleg01.L, upperleg02.L], to: LeftLeg}
    LeftLeg: {at: lowerleg01.L, rig: [lowerleg01.L, lowerleg02.L], to: LeftFoot}
    LeftFoot: {at: foot.L, rig: [foot.L], to: LeftToeBase, stretch: false}
    LeftToeBase: {at: toe3-1.L, rig: [toe1-1.L, toe2-1.L, toe3-1.L, toe4-1.L, toe5-1.L]}
    RightUpLeg: {at: upperleg01.R, rig: [upperleg01.R, upperleg02.R], to: RightLeg}
    RightLeg: {at: lowerleg01.R, rig: [lowerleg01.R, lowerleg02.R], to: RightFoot}
    RightFoot: {at: foot.R, rig: [foot.R], to: RightToeBase, stretch: false}
    RightToeBase: {at: toe3-1.R, rig: [toe1-1.R, toe2-1.R, toe3-1.R, toe4-1.R, toe5-1.R]}
3dsmax:
  reference: rest
  up: [Hips, Neck]
  lateral: [RightHip, LeftHip]
  joints:
    Hips: {at: spine05, rig: [root, pelvis.L, pelvis.R]}
    lowerback: {at: spine05, rig: [spine05, spine04, spine03], to: Chest}
    Chest: {at: spine02, rig: [spine02], to: Chest2}
    Chest2: {at: spine01, rig: [spine01], to: Neck}
    Neck: {at: neck01, rig: [neck01, neck02, neck03], to: Head}
    Head: {at: head, rig: [head], to: end_site}
    LeftCollar: {at: spine01, rig: [clavicle.L, shoulder01.L], to: LeftShoulder}
    LeftShoulder: {at: upperarm01.L, rig: [upperarm01.L, upperarm02.L], to: LeftElbow}
    LeftElbow: {at: lowerarm01.L, rig: [lowerarm01.L, lowerarm02.L], to: LeftWrist}
    LeftWrist: {at: wrist.L, rig: [wrist.L], to: LFingers, stretch: false}
    RightCollar: {at: spine01, rig: [clavicle.R, shoulder01.R], to: RightShoulder}
    RightShoulder: {at: upperarm01.R, rig: [upperarm01.R, upperarm02.R], to: RightElbow}
    RightElbow: {at: lowerarm01.R, rig: [lowerarm01.R, lowerarm02.R], to: RightWrist}
    RightWrist: {at: wrist.R, rig: [wrist.R], to: RFingers, stretch: false}
    LeftHip: {at: upperleg01.L, rig: [upperleg01.L, upperleg02.L], to: LeftKnee}
    LeftKnee: {at: lowerleg01.L, rig: [lowerleg01.L, lowerleg02.L], to: LeftAnkle}
    LeftAnkle: {at: foot.L, rig: [foot.L], to: LeftToe, stretch: false}
    LeftToe: {at: toe3-1.L, rig: [toe1-1.L, toe2-1.L, toe3-1.L, toe4-1.L, toe5-1.L]}
    RightHip: {at: upperleg01.R, rig: [upperleg01.R, upperleg02.R], to: RightKnee}
    RightKnee: {at: lowerleg01.R, rig: [lowerleg01.R, lowerleg02.R], to: RightAnkle}
    RightAnkle: {at: foot.R, rig: [foot.R], to: RightToe, stretch: false}
    RightToe: {at: toe3-1.R, rig: [toe1-1.R, toe2-1.R, toe3-1.R, toe4-1.R, toe5-1.R]}
secondlife:
  reference: rest
  up: [hip, neck]
  lateral: [rThigh, lThigh]
  joints:
    hip: {at: spine05, rig: [root, pelvis.L, pelvis.R, spine05, spine04]}
    abdomen: {at: spine03, rig: [spine03], to: chest}
    chest: {at: spine02, rig: [spine02, spine01], to: neck}
    neck: {at: neck01, rig: [neck01, neck02, neck03], to: head}
    head: {at: head, rig: [head]}
    lCollar: {at: spine01, rig: [clavicle.L, shoulder01.L], to: lShldr}
    lShldr: {at: upperarm01.L, rig: [upperarm01.L, upperarm02.L], to: lForeArm}
    lForeArm: {at: lowerarm01.L, rig: [lowerarm01.L, lowerarm02.L], to: lHand}
    lHand: {at: wrist.L, rig: [wrist.L], to: lMid1, stretch: false}
    rCollar: {at: spine01, rig: [clavicle.R, shoulder01.R], to: rShldr}
    rShldr: {at: upperarm01.R, rig: [upperarm01.R, upperarm02.R], to: rForeArm}
    rForeArm: {at: lowerarm01.R, rig: [lowerarm01.R, lowerarm02.R], to: rHand}
    rHand: {at: wrist.R, rig: [wrist.R], to: rMid1, stretch: false}
    lThigh: {at: upperleg01.L, rig: [upperleg01.L, upperleg02.L], to: lShin}
    lShin: {at: lowerleg01.L, rig: [lowerleg01.L, lowerleg02.L], to: lFoot}
    lFoot: {at: foot.L, rig: [foot.L], to: end_site}
    rThigh: {at: upperleg01.R, rig: [upperleg01.R, upperleg02.R], to: rShin}
    rShin: {at: lowerleg01.R, rig: [lowerleg01.R, lowerleg02.R], to: rFoot}
    rFoot: {at: foot.R, rig: [foot.R], to: end_site}
    lMid1: {at: finger3-1.L, rig: [finger3-1.L]}
    rMid1: {at: finger3-1.R, rig: [finger3-1.R]}
ccbase:
  reference: first
  up: [CC_Base_Hip, CC_Base_NeckTwist01]
  lateral: [CC_Base_R_Thigh, CC_Base_L_Thigh]
  joints:
    CC_Base_Hip: {at: spine05, rig: [root, pelvis.L, pelvis.R]}
    CC_Base_Waist: {at: spine04, rig: [spine05, spine04], to: CC_Base_Spine01}
    CC_Base_Spine01: {at: spine03, rig: [spine03], to: CC_Base_Spine02}
    CC_Base_Spine02: {at: spine02, rig: [spine02, spine01], to: CC_Base_NeckTwist01}
    CC_Base_NeckTwist01: {at: neck01, rig: [neck01, neck02], to: CC_Base_NeckTwist02}
    CC_Base_NeckTwist02: {at: neck03, rig: [neck03], to: CC_Base_Head}
    CC_Base_Head: {at: head, rig: [head]}
    CC_Base_L_Clavicle: {at: clavicle.L, rig: [clavicle.L, shoulder01.L], to: CC_Base_L_Upperarm}
    CC_Base_L_Upperarm: {at: upperarm01.L, rig: [upperarm01.L, upperarm02.L], to: CC_Base_L_Forearm}
    CC_Base_L_Forearm: {at: lowerarm01.L, rig: [lowerarm01.L, lowerarm02.L], to: CC_Base_L_Hand}
    CC_Base_L_Hand: {at: wrist.L, rig: [wrist.L], to: CC_Base_L_Mid1, stretch: false}
    CC_Base_L_Mid1: {at: finger3-1.L, rig: [finger3-1.L]}
    CC_Base_R_Clavicle: {at: clavicle.R, rig: [clavicle.R, shoulder01.R], to: CC_Base_R_Upperarm}
    CC_Base_R_Upperarm: {at: upperarm01.R, rig: [upperarm01.R, upperarm02.R], to: CC_Base_R_Forearm}
    CC_Base_R_Forearm: {at: lowerarm01.R, rig: [lowerarm01.R, lowerarm02.R], to: CC_Base_R_Hand}
    CC_Base_R_Hand: {at: wrist.R, rig: [wrist.R], to: CC_Base_R_Mid1, stretch: false}
    CC_Base_R_Mid1: {at: finger3-1.R, rig: [finger3-1.R]}
    CC_Base_L_Thigh: {at: upperleg01.L, rig: [upperleg01.L, upperleg02.L], to: CC_Base_L_Calf}
    CC_Base_L_Calf: {at: lowerleg01.L, rig: [lowerleg01.L, lowerleg02.L], to: CC_Base_L_Foot}
    CC_Base_L_Foot: {at: foot.L, rig: [foot.L], to: CC_Base_L_ToeBase, stretch: false}
    CC_Base_L_ToeBase: {at: toe3-1.L, rig: [toe1-1.L, toe2-1.L, toe3-1.L, toe4-1.L, toe5-1.L]}
    CC_Base_R_Thigh: {at: upperleg01.R, rig: [upperleg01.R, upperleg02.R], to: CC_Base_R_Calf}
    CC_Base_R_Calf: {at: lowerleg01.R, rig: [lowerleg01.R, lowerleg02.R], to: CC_Base_R_Foot}
    CC_Base_R_Foot: {at: foot.R, rig: [foot.R], to: CC_Base_R_ToeBase, stretch: false}
    CC_Base_R_ToeBase: {at: toe3-1.R, rig: [toe1-1.R, toe2-1.R, toe3-1.R, toe4-1.R, toe5-1.R]}
