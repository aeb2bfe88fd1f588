# hypotrack body mapping (format: docs/body_model.md) for the 3dsMax naming of the CMU BVH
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
