// The built-in body mappings, embedded so that a fresh install needs no data files. Each text
// is byte for byte the file data/body/<file_name> (body_model_test checks), which users copy
// and edit; both go through the same parser (parse_body_mapping).
#include <array>

#include "hypotrack/model/body_model.hpp"

namespace hypotrack {
namespace {

// data/body/cgspeed.yaml
constexpr std::string_view kCgspeed = R"yaml(# hypotrack body mapping (format: docs/body_model.md) for the cgspeed / MotionBuilder naming of
# the CMU BVH conversion (Hips, LHipJoint, LeftUpLeg, LeftLeg, ...), e.g.
# data/mocap/cmu_01_01_forward_jumps.bvh. Sizes in metres; `to` directions in the bone joint's
# own file axes (the OFFSET frame). Copy this file and pass it with --mapping to change it.
family: cgspeed
grid: {l_divisions: 4, theta_divisions: 8}
parts:
  - {name: pelvis, bone: Hips, to: Spine, kind: cone, radius0: [0.16, 0.11], length: 0.2, offset: [0, 0, -0.16]}
  - {name: torso, bone: LowerBack, to: Neck1, kind: cone, radius0: [0.15, 0.10], taper: 1.1, length: auto, offset: [0, 0, 0.04]}
  - {name: head, bone: Head, to: end_site, kind: ellipsoid, radius0: [0.075, 0.095], length: 0.23, offset: [0, 0, -0.02], grid: {l_divisions: 2}}
  - {name: left_upper_arm, bone: LeftArm, to: LeftForeArm, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: right_upper_arm, bone: RightArm, to: RightForeArm, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: left_lower_arm, bone: LeftForeArm, to: LeftHand, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: right_lower_arm, bone: RightForeArm, to: RightHand, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: left_hand, bone: LeftHand, to: LFingers, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.18, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: right_hand, bone: RightHand, to: RFingers, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.18, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: left_upper_leg, bone: LeftUpLeg, to: LeftLeg, kind: cone, radius0: 0.08, taper: 0.65}
  - {name: right_upper_leg, bone: RightUpLeg, to: RightLeg, kind: cone, radius0: 0.08, taper: 0.65}
  - {name: left_lower_leg, bone: LeftLeg, to: LeftFoot, kind: cone, radius0: 0.055, taper: 0.7}
  - {name: right_lower_leg, bone: RightLeg, to: RightFoot, kind: cone, radius0: 0.055, taper: 0.7}
  - {name: left_foot, bone: LeftFoot, to: LeftToeBase, kind: box, radius0: [0.045, 0.035], length: 0.25, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
  - {name: right_foot, bone: RightFoot, to: RightToeBase, kind: box, radius0: [0.045, 0.035], length: 0.25, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
# HumanEva markers default to the parts' joints (docs/body_model.md); the neck is the neck joint
# itself rather than the end of the rigid torso, which the spine joints above its bone bend away.
markers:
  neck: {joint: Neck1}
# Roberts' 22 DOFs: root translation, torso (= root) orientation, 3 per shoulder and hip, and the
# elbow and knee flexion as hinges about the CMU axes. Limits in degrees (channel units).
roberts22:
  - {joint: Hips, channel: Xposition}
  - {joint: Hips, channel: Yposition}
  - {joint: Hips, channel: Zposition}
  - {joint: Hips, channel: Zrotation}
  - {joint: Hips, channel: Yrotation}
  - {joint: Hips, channel: Xrotation}
  - {joint: LeftArm, channel: Zrotation, limits: [-110, 100]}
  - {joint: LeftArm, channel: Yrotation, limits: [-100, 100]}
  - {joint: LeftArm, channel: Xrotation, limits: [-90, 90]}
  - {joint: LeftForeArm, hinge: [0, -0.866025, 0.5], limits: [-10, 160]}
  - {joint: RightArm, channel: Zrotation, limits: [-100, 110]}
  - {joint: RightArm, channel: Yrotation, limits: [-100, 100]}
  - {joint: RightArm, channel: Xrotation, limits: [-90, 90]}
  - {joint: RightForeArm, hinge: [0, 0.866025, -0.5], limits: [-10, 160]}
  - {joint: LeftUpLeg, channel: Zrotation, limits: [-60, 45]}
  - {joint: LeftUpLeg, channel: Yrotation, limits: [-60, 60]}
  - {joint: LeftUpLeg, channel: Xrotation, limits: [-130, 40]}
  - {joint: LeftLeg, hinge: [0.939693, 0.342020, 0], limits: [-10, 160]}
  - {joint: RightUpLeg, channel: Zrotation, limits: [-45, 60]}
  - {joint: RightUpLeg, channel: Yrotation, limits: [-60, 60]}
  - {joint: RightUpLeg, channel: Xrotation, limits: [-130, 40]}
  - {joint: RightLeg, hinge: [0.939693, -0.342020, 0], limits: [-10, 160]}
)yaml";

// data/body/3dsmax.yaml
constexpr std::string_view kMax3ds = R"yaml(# hypotrack body mapping (format: docs/body_model.md) for the 3dsMax naming of the CMU BVH
# conversion (Hips, LeftHip, LeftKnee, LeftAnkle, LeftShoulder = upper arm, LeftElbow, ...), e.g.
# data/mocap/cmu_131_01_start_walk_stop.bvh. Sizes in metres; `to` directions in the bone joint's
# own file axes (the OFFSET frame). Copy this file and pass it with --mapping to change it.
family: 3dsmax
grid: {l_divisions: 4, theta_divisions: 8}
parts:
  - {name: pelvis, bone: Hips, to: Chest, kind: cone, radius0: [0.16, 0.11], length: 0.2, offset: [0, 0, -0.15]}
  - {name: torso, bone: lowerback, to: Neck, kind: cone, radius0: [0.15, 0.10], taper: 1.1, length: auto, offset: [0, 0, 0.05]}
  - {name: head, bone: Head, to: end_site, kind: ellipsoid, radius0: [0.075, 0.095], length: 0.23, offset: [0, 0, -0.02], grid: {l_divisions: 2}}
  - {name: left_upper_arm, bone: LeftShoulder, to: LeftElbow, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: right_upper_arm, bone: RightShoulder, to: RightElbow, kind: cone, radius0: 0.05, taper: 0.8}
  - {name: left_lower_arm, bone: LeftElbow, to: LeftWrist, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: right_lower_arm, bone: RightElbow, to: RightWrist, kind: cone, radius0: 0.04, taper: 0.75}
  - {name: left_hand, bone: LeftWrist, to: LFingers, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.18, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: right_hand, bone: RightWrist, to: RFingers, kind: ellipsoid, radius0: [0.025, 0.045], length: 0.18, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: left_upper_leg, bone: LeftHip, to: LeftKnee, kind: cone, radius0: 0.08, taper: 0.65}
  - {name: right_upper_leg, bone: RightHip, to: RightKnee, kind: cone, radius0: 0.08, taper: 0.65}
  - {name: left_lower_leg, bone: LeftKnee, to: LeftAnkle, kind: cone, radius0: 0.055, taper: 0.7}
  - {name: right_lower_leg, bone: RightKnee, to: RightAnkle, kind: cone, radius0: 0.055, taper: 0.7}
  - {name: left_foot, bone: LeftAnkle, to: LeftToe, kind: box, radius0: [0.045, 0.035], length: 0.24, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
  - {name: right_foot, bone: RightAnkle, to: RightToe, kind: box, radius0: [0.045, 0.035], length: 0.24, offset: [0, 0, -0.05], grid: {l_divisions: 2}}
# HumanEva markers default to the parts' joints (docs/body_model.md); the neck is the neck joint
# itself rather than the end of the rigid torso, which the spine joints above its bone bend away.
markers:
  neck: {joint: Neck}
# Roberts' 22 DOFs: root translation, torso (= root) orientation, 3 per shoulder and hip, and the
# elbow and knee flexion as hinges about the CMU axes. Limits in degrees (channel units).
roberts22:
  - {joint: Hips, channel: Xposition}
  - {joint: Hips, channel: Yposition}
  - {joint: Hips, channel: Zposition}
  - {joint: Hips, channel: Zrotation}
  - {joint: Hips, channel: Yrotation}
  - {joint: Hips, channel: Xrotation}
  - {joint: LeftShoulder, channel: Zrotation, limits: [-40, 180]}
  - {joint: LeftShoulder, channel: Xrotation, limits: [-180, 80]}
  - {joint: LeftShoulder, channel: Yrotation, limits: [-150, 90]}
  - {joint: LeftElbow, hinge: [-0.866025, 0, 0.5], limits: [-10, 160]}
  - {joint: RightShoulder, channel: Zrotation, limits: [-180, 40]}
  - {joint: RightShoulder, channel: Xrotation, limits: [-180, 80]}
  - {joint: RightShoulder, channel: Yrotation, limits: [-90, 150]}
  - {joint: RightElbow, hinge: [-0.866025, 0, -0.5], limits: [-10, 160]}
  - {joint: LeftHip, channel: Zrotation, limits: [-60, 45]}
  - {joint: LeftHip, channel: Yrotation, limits: [-60, 60]}
  - {joint: LeftHip, channel: Xrotation, limits: [-130, 40]}
  - {joint: LeftKnee, hinge: [0.939693, 0.342020, 0], limits: [-10, 160]}
  - {joint: RightHip, channel: Zrotation, limits: [-45, 60]}
  - {joint: RightHip, channel: Yrotation, limits: [-60, 60]}
  - {joint: RightHip, channel: Xrotation, limits: [-130, 40]}
  - {joint: RightKnee, hinge: [0.939693, -0.342020, 0], limits: [-10, 160]}
)yaml";

// data/body/secondlife.yaml
constexpr std::string_view kSecondlife = R"yaml(# hypotrack body mapping (format: docs/body_model.md) for the Second Life naming (hip, abdomen,
# chest, neck, head, lCollar, lShldr, lForeArm, lHand, lThigh, lShin, lFoot, ...), e.g.
# data/mocap/cmu_60_12_salsa_lead_scaled.bvh (a figure about 1.3 m tall with narrow shoulders,
# hence the slimmer torso). Sizes in metres; `to` directions in the bone joint's own file axes
# (the OFFSET frame). Copy this file and pass it with --mapping to change it.
family: secondlife
grid: {l_divisions: 4, theta_divisions: 8}
parts:
  - {name: pelvis, bone: hip, to: abdomen, kind: cone, radius0: [0.14, 0.10], length: 0.2, offset: [0, 0, -0.04]}
  - {name: torso, bone: abdomen, to: neck, kind: cone, radius0: [0.11, 0.08], length: auto}
  - {name: head, bone: head, to: [0, 1, 0], kind: ellipsoid, radius0: [0.07, 0.09], length: 0.2, grid: {l_divisions: 2}}
  - {name: left_upper_arm, bone: lShldr, to: lForeArm, kind: cone, radius0: 0.04, taper: 0.8}
  - {name: right_upper_arm, bone: rShldr, to: rForeArm, kind: cone, radius0: 0.04, taper: 0.8}
  - {name: left_lower_arm, bone: lForeArm, to: lHand, kind: cone, radius0: 0.035, taper: 0.75}
  - {name: right_lower_arm, bone: rForeArm, to: rHand, kind: cone, radius0: 0.035, taper: 0.75}
  - {name: left_hand, bone: lHand, to: lMid1, kind: ellipsoid, radius0: [0.02, 0.04], length: 0.15, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: right_hand, bone: rHand, to: rMid1, kind: ellipsoid, radius0: [0.02, 0.04], length: 0.15, grid: {l_divisions: 2, theta_divisions: 4}}
  - {name: left_upper_leg, bone: lThigh, to: lShin, kind: cone, radius0: 0.07, taper: 0.7}
  - {name: right_upper_leg, bone: rThigh, to: rShin, kind: cone, radius0: 0.07, taper: 0.7}
  - {name: left_lower_leg, bone: lShin, to: lFoot, kind: cone, radius0: 0.05, taper: 0.7}
  - {name: right_lower_leg, bone: rShin, to: rFoot, kind: cone, radius0: 0.05, taper: 0.7}
  - {name: left_foot, bone: lFoot, to: end_site, kind: box, radius0: [0.04, 0.03], length: 0.18, offset: [0, 0, -0.04], grid: {l_divisions: 2}}
  - {name: right_foot, bone: rFoot, to: end_site, kind: box, radius0: [0.04, 0.03], length: 0.18, offset: [0, 0, -0.04], grid: {l_divisions: 2}}
# HumanEva markers default to the parts' joints (docs/body_model.md); the neck is the neck joint
# itself rather than the end of the rigid torso, which the spine joints above its bone bend away.
markers:
  neck: {joint: neck}
# Roberts' 22 DOFs: root translation, torso (= root) orientation, 3 per shoulder and hip, and the
# elbow and knee flexion as hinges (axes fitted to the CMU motion). Limits in degrees.
roberts22:
  - {joint: hip, channel: Xposition}
  - {joint: hip, channel: Yposition}
  - {joint: hip, channel: Zposition}
  - {joint: hip, channel: Zrotation}
  - {joint: hip, channel: Yrotation}
  - {joint: hip, channel: Xrotation}
  - {joint: lShldr, channel: Zrotation, limits: [-180, 100]}
  - {joint: lShldr, channel: Xrotation, limits: [-100, 100]}
  - {joint: lShldr, channel: Yrotation, limits: [-150, 100]}
  - {joint: lForeArm, hinge: [-0.1206, -0.8576, 0.5], limits: [-10, 160]}
  - {joint: rShldr, channel: Zrotation, limits: [-100, 180]}
  - {joint: rShldr, channel: Xrotation, limits: [-100, 100]}
  - {joint: rShldr, channel: Yrotation, limits: [-100, 150]}
  - {joint: rForeArm, hinge: [-0.1206, 0.8576, -0.5], limits: [-10, 160]}
  - {joint: lThigh, channel: Zrotation, limits: [-40, 70]}
  - {joint: lThigh, channel: Xrotation, limits: [-130, 40]}
  - {joint: lThigh, channel: Yrotation, limits: [-60, 60]}
  - {joint: lShin, hinge: [0.9999, -0.0136, 0.0021], limits: [-10, 160]}
  - {joint: rThigh, channel: Zrotation, limits: [-70, 40]}
  - {joint: rThigh, channel: Xrotation, limits: [-130, 40]}
  - {joint: rThigh, channel: Yrotation, limits: [-60, 60]}
  - {joint: rShin, hinge: [0.9999, 0.0154, -0.0007], limits: [-10, 160]}
)yaml";

// data/body/ccbase.yaml
constexpr std::string_view kCcbase = R"yaml(# hypotrack body mapping (format: docs/body_model.md) for the Reallusion CC_Base naming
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
)yaml";

constexpr std::array<BuiltinMapping, 4> kBuiltins = {{
    {"cgspeed", "cgspeed.yaml", kCgspeed},
    {"3dsmax", "3dsmax.yaml", kMax3ds},
    {"secondlife", "secondlife.yaml", kSecondlife},
    {"ccbase", "ccbase.yaml", kCcbase},
}};

}  // namespace

std::span<const BuiltinMapping> builtin_mappings() { return kBuiltins; }

}  // namespace hypotrack
