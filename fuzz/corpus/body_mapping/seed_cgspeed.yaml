# hypotrack body mapping (format: docs/body_model.md) for the cgspeed / MotionBuilder naming of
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
