# hypotrack body mapping (format: docs/body_model.md) for the Second Life naming (hip, abdomen,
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
