# ARIANNA venue: the indoor test lab of the paper (Roma Tre).
# Two test paths joined by a short tape: an S-shaped path of about 10 m (two half circles of
# radius 1.6 m, as polylines) and a square loop of 6.5 m side: five laps of it are the paper's
# 130 m Q-path. Coordinates in metres from the lab door corner; x east, y north.
format: arianna-venue/1
id: roma-tre-lab
name: Roma Tre lab
description: >-
  The indoor lab where ARIANNA was tested: an S-shaped path of about 10 m and a square loop of
  6.5 m side, joined by a short tape, tracked by an optical motion capture system.
units: metres
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

nodes:
  - {id: s_start, x: 0.0, y: 0.0, kind: end, name: S path start}
  - {id: s_mid, x: 0.0, y: 3.2, kind: corner, name: S path middle}
  - {id: s_end, x: 0.0, y: 6.4, kind: corner, name: S path end}
  - {id: q_corner_a, x: 3.0, y: 6.4, kind: junction, name: Loop corner A}
  - {id: q_corner_b, x: 9.5, y: 6.4, kind: corner, name: Loop corner B}
  - {id: q_corner_c, x: 9.5, y: 12.9, kind: corner, name: Loop corner C}
  - {id: q_corner_d, x: 3.0, y: 12.9, kind: corner, name: Loop corner D}

edges:
  - id: s_first_bend
    from: s_start
    to: s_mid
    points: [[0.8, 0.214], [1.386, 0.8], [1.6, 1.6], [1.386, 2.4], [0.8, 2.986]]
    surface: linoleum
    messages:
      forward: S path. The tape bends to the left, then to the right.
  - id: s_second_bend
    from: s_mid
    to: s_end
    points: [[-0.8, 3.414], [-1.386, 4.0], [-1.6, 4.8], [-1.386, 5.6], [-0.8, 6.186]]
    surface: linoleum
  - id: link
    from: s_end
    to: q_corner_a
    surface: linoleum
  - id: q_south
    from: q_corner_a
    to: q_corner_b
    surface: linoleum
    messages:
      forward: Square loop, six and a half metres a side.
  - id: q_east
    from: q_corner_b
    to: q_corner_c
    surface: linoleum
  - id: q_north
    from: q_corner_c
    to: q_corner_d
    surface: linoleum
  - id: q_west
    from: q_corner_d
    to: q_corner_a
    surface: linoleum

landmarks:
  - {id: m_s_start, kind: aruco, dictionary: DICT_4X4_50, marker_id: 10, x: 0.29, y: 0.078,
     orientation_deg: 15.0, size_m: 0.15, text: Start of the S path.}
  - {id: m_s_end, kind: aruco, dictionary: DICT_4X4_50, marker_id: 11, x: 0.4, y: 6.4,
     orientation_deg: 0.0, size_m: 0.15, text: End of the S path.}
  - {id: m_q_a, kind: aruco, dictionary: DICT_4X4_50, marker_id: 12, x: 3.4, y: 6.4,
     orientation_deg: 0.0, size_m: 0.15, text: Loop corner A.}
  - {id: m_q_b, kind: aruco, dictionary: DICT_4X4_50, marker_id: 13, x: 9.5, y: 6.8,
     orientation_deg: 90.0, size_m: 0.15, text: Loop corner B.}
  - {id: m_q_c, kind: aruco, dictionary: DICT_4X4_50, marker_id: 14, x: 9.1, y: 12.9,
     orientation_deg: 180.0, size_m: 0.15, text: Loop corner C.}
  - {id: m_q_d, kind: aruco, dictionary: DICT_4X4_50, marker_id: 15, x: 3.0, y: 12.5,
     orientation_deg: 270.0, size_m: 0.15, text: Loop corner D.}

pois:
  - id: lab_door
    name: Lab door
    description: The door of the lab, to the corridor of the engineering building.
    x: 0.5
    y: -0.3
    side: right
    radius_m: 2.0
    category: exit
    destination: true
  - id: optitrack_desk
    name: OptiTrack desk
    description: The desk of the motion capture system, with the computer that records the ground truth.
    x: 6.0
    y: 6.0
    side: right
    radius_m: 2.0
    category: equipment
    destination: true
  - id: workbench
    name: Workbench
    description: The electronics workbench, with the phones and their chargers.
    x: 9.9
    y: 9.5
    side: right
    radius_m: 2.0
    category: equipment
    destination: true
