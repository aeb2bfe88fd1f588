# hypotrack body mapping (format: docs/body_model.md) for the Reallusion CC_Base naming
# (RL_BoneRoot, CC_Base_Hip, CC_Base_L_Thigh, CC_Base_L_Calf, CC_Base_L_Upperarm, ...), e.g.
# data/mocap/cmu_02_01_walk_iclone.bvh. Every CC_Base bone runs along +Y of its joint's file
# axes, so the head points along [0, 1, 0]. The torso hangs from CC_Base_Spine01, not
# CC_Base_Waist: the waist leans about 20 degrees forward and the spine above leans back. Sizes in metres; `to` directions in the bone joint's
# own file axes (the OFFSET frame). Copy this file and pass it with --mapping to change it.
family: ccbase
grid: {l_divisions: 4, theta_divisions: 8}
parts:
  - {name: pelvis, bone: CC_Base_Hip, to: CC_Base_Waist, kind: cone, radius0: [0.17, 0.12], length: 0.2, offset: [0, 0, -0.08]}
  - {name: torso, bone: CC_Base_Spine01, to: CC_Base_NeckTwist01, kind: cone, radius0: [0.15, 0.10], taper: 1.05, length: auto}
  - {name: head, bone: CC_Base_Head, to: [0, 1, 0], kind: ellipsoid, radius0: [0.08, 0.10], length: 0.22, offset: [0, 0, -0.01], grid: {l_divisions: 2}}
  - {name: left_upper_arm, bone: CC_Base_L_Upperarm, to: CC_Base_L_Forearm, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: right_upper_arm, bone: CC_Base_R_Upperarm, to: CC_Base_R_Forearm, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: left_lower_arm, bone: CC_Base_L_Forearm, to: CC_Base_L_Hand, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: right_lower_arm, bone: CC_Base_R_Forearm, to: CC_Base_R_Hand, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: left_hand, bone: CC_Base_L_Hand, to: CC_Base_L_Mid1, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.19, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: right_hand, bone: CC_Base_R_Hand, to: CC_Base_R_Mid1, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.19, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: left_upper_leg, bone: CC_Base_L_Thigh, to: CC_Base_L_Calf, kind: cone, radius0: 0.085, taper: 0.65}
  - {name: right_upper_leg, bone: CC_Base_R_Thigh, to: CC_Base_R_Calf, kind: cone, radius0: 0.085, taper: 0.65}
  - {name: left_lower_leg, bone: CC_Base_L_Calf, to: CC_Base_L_Foot, kind: cone, radius0: 0.058, taper: 0.7}
  - {name: right_lower_leg, bone: CC_Base_R_Calf, to: CC_Base_R_Foot, kind: cone, radius0: 0.058, taper: 0.7}
  - {name: left_foot, bone: CC_Base_L_Foot, to: CC_Base_L_ToeBase, kind: box, radius0: [0.045, 0.035], length: 0.26, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
  - {name: right_foot, bone: CC_Base_R_Foot, to: CC_Base_R_ToeBase, kind: box, radius0: [0.045, 0.035], length: 0.26, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
# HumanEva markers default to the parts' joints (docs/body_model.md); the neck is the neck joint
# itself rather than the end of the rigid torso, which the spine joints above its bone bend away.
markers:
  neck: {joint: CC_Base_NeckTwist01}
# Roberts' 22 DOFs: root translation, torso (= root) orientation, 3 per shoulder and hip, and the
# elbow and knee flexion as hinges (axes fitted to the retargeted CMU motion). Limits in degrees;
# CC_Base thighs sit near Z = ±180 in this file's channels, hence their ranges.
roberts22:
  - {joint: RL_BoneRoot, channel: Xposition}
  - {joint: RL_BoneRoot, channel: Yposition}
  - {joint: RL_BoneRoot, channel: Zposition}
  - {joint: RL_BoneRoot, channel: Zrotation}
  - {joint: RL_BoneRoot, channel: Yrotation}
  - {joint: RL_BoneRoot, channel: Xrotation}
  - {joint: CC_Base_L_Upperarm, channel: Zrotation, limits: [-180, 0]}
  - {joint: CC_Base_L_Upperarm, channel: Yrotation, limits: [-90, 120]}
  - {joint: CC_Base_L_Upperarm, channel: Xrotation, limits: [-90, 90]}
  - {joint: CC_Base_L_Forearm, hinge: [0.8512, 0.0326, 0.5238], limits: [-10, 160]}
  - {joint: CC_Base_R_Upperarm, channel: Zrotation, limits: [0, 180]}
  - {joint: CC_Base_R_Upperarm, channel: Yrotation, limits: [-120, 90]}
  - {joint: CC_Base_R_Upperarm, channel: Xrotation, limits: [-90, 90]}
  - {joint: CC_Base_R_Forearm, hinge: [0.8450, -0.0336, -0.5336], limits: [-10, 160]}
  - {joint: CC_Base_L_Thigh, channel: Zrotation, limits: [120, 240]}
  - {joint: CC_Base_L_Thigh, channel: Yrotation, limits: [-60, 60]}
  - {joint: CC_Base_L_Thigh, channel: Xrotation, limits: [-120, 120]}
  - {joint: CC_Base_L_Calf, hinge: [-0.9998, -0.0205, -0.0039], limits: [-10, 160]}
  - {joint: CC_Base_R_Thigh, channel: Zrotation, limits: [-240, -120]}
  - {joint: CC_Base_R_Thigh, channel: Yrotation, limits: [-60, 60]}
  - {joint: CC_Base_R_Thigh, channel: Xrotation, limits: [-120, 120]}
  - {joint: CC_Base_R_Calf, hinge: [-0.9998, 0.0204, 0.0003], limits: [-10, 160]}
