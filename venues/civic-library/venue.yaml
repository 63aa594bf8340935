# ARIANNA bundled venue with two levels: a small civic library.
# Coordinates in metres; x east, y north; the main entrance is at the origin. Both floors share
# the frame: the lift's doors are at the same x, y on each floor.
format: arianna-venue/1
id: civic-library
name: Civic Library
description: >-
  A small two-floor library: the lobby, the information desk and the toilets on the ground
  floor; the reading room and the map room on the first floor. A lift, stairs and an up
  escalator join the floors.
units: metres
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

levels:
  - {id: "0", name: Ground floor, ordinal: 0, height_m: 0.0}
  - {id: "1", name: First floor, ordinal: 1, height_m: 3.0}

nodes:
  # ground floor
  - {id: entrance, x: 0.0, y: 0.0, kind: end, name: Main entrance, level: 0}
  - {id: lobby, x: 0.0, y: 5.0, kind: junction, name: Lobby, level: 0}
  - {id: stairs_0, x: -5.0, y: 5.0, kind: end, name: Foot of the stairs, level: 0}
  - {id: lift_0, x: 5.0, y: 5.0, kind: end, name: Lift door, level: 0}
  - {id: desk, x: 0.0, y: 10.0, kind: junction, name: Information desk, level: 0}
  - {id: toilets_end, x: 5.0, y: 10.0, kind: end, name: Toilets, level: 0}
  - {id: escalator_0, x: 0.0, y: 15.0, kind: end, name: Foot of the escalator, level: 0}
  # first floor
  - {id: stairs_1, x: -11.0, y: 5.0, kind: end, name: Top of the stairs, level: 1}
  - {id: landing, x: 0.0, y: 5.0, kind: junction, name: Upper landing, level: 1}
  - {id: lift_1, x: 5.0, y: 5.0, kind: end, name: Lift door, level: 1}
  - {id: reading, x: 0.0, y: 12.0, kind: junction, name: Reading room, level: 1}
  - {id: maps_end, x: -6.0, y: 12.0, kind: end, name: Map room, level: 1}
  - {id: escalator_1, x: 0.0, y: 21.0, kind: end, name: Top of the escalator, level: 1}

edges:
  - id: entrance_lobby
    from: entrance
    to: lobby
    surface: stone
    messages:
      forward: Lobby ahead. The lift is to the right, the stairs to the left.
      backward: This tape leads to the main entrance and the exit.
  - {id: lobby_stairs, from: lobby, to: stairs_0, surface: stone}
  - {id: lobby_lift, from: lobby, to: lift_0, surface: stone}
  - {id: lobby_desk, from: lobby, to: desk, surface: stone}
  - {id: desk_toilets, from: desk, to: toilets_end, surface: tiles}
  - {id: desk_escalator, from: desk, to: escalator_0, surface: stone}
  - {id: stairs_landing, from: stairs_1, to: landing, surface: carpet}
  - {id: landing_lift, from: landing, to: lift_1, surface: carpet}
  - id: landing_reading
    from: landing
    to: reading
    surface: carpet
    messages:
      forward: Reading room ahead. Please keep your voice low.
  - {id: reading_maps, from: reading, to: maps_end, surface: carpet}
  - {id: reading_escalator, from: reading, to: escalator_1, surface: carpet}

connectors:
  - id: lift
    kind: lift
    name: the lift
    stops: [lift_0, lift_1]
    door: behind
    wait_s: 30
    call: The call button is to the right of the door, at waist height.
    buttons: The floor buttons are on the right as you enter, in a column with braille, the ground floor at the bottom.
  - id: stairs
    kind: stairs
    name: the stairs
    from: stairs_0
    to: stairs_1
    steps: 18
    handrail: right
    text: There is a landing half way.
  - id: escalator
    kind: escalator
    name: the escalator
    from: escalator_0
    to: escalator_1
    handrail: both
    length_m: 6.7

landmarks:
  - {id: qr_entrance, kind: qr, payload: "arianna:civic-library:entrance", x: 0.0, y: 0.5,
     orientation_deg: 90.0, size_m: 0.20, text: "Civic Library, main entrance.", level: 0}
  - {id: m_lobby, kind: aruco, dictionary: DICT_4X4_50, marker_id: 10, x: 0.0, y: 4.3,
     orientation_deg: 90.0, size_m: 0.15, text: "Lobby, ground floor.", level: 0}
  - {id: m_desk, kind: aruco, dictionary: DICT_4X4_50, marker_id: 11, x: 0.0, y: 9.3,
     orientation_deg: 90.0, size_m: 0.15, text: "Information desk, ground floor.", level: 0}
  - {id: m_lift_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 20, x: 4.3, y: 5.0,
     orientation_deg: 180.0, size_m: 0.15, text: "First floor, at the lift.", level: 1}
  - {id: m_stairs_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 21, x: -10.3, y: 5.0,
     orientation_deg: 0.0, size_m: 0.15, text: "First floor, top of the stairs.", level: 1}
  - {id: m_escalator_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 22, x: 0.0, y: 20.3,
     orientation_deg: 270.0, size_m: 0.15, text: "First floor, top of the escalator.", level: 1}
  - {id: m_landing, kind: aruco, dictionary: DICT_4X4_50, marker_id: 23, x: 0.0, y: 5.7,
     orientation_deg: 90.0, size_m: 0.15, text: "First floor, upper landing.", level: 1}

pois:
  - id: info_desk
    name: Information desk
    description: The information desk, where the librarians help you find a book.
    x: 0.4
    y: 8.0
    side: right
    radius_m: 2.0
    category: service
    destination: true
    level: 0
  - id: toilets
    name: Toilets
    description: Toilets, including an accessible toilet, at the end of the tape.
    edge: desk_toilets
    offset_m: 5.0
    side: ahead
    radius_m: 2.0
    category: service
    destination: true
  - id: reading_room
    name: Reading room desks
    description: Long desks with reading lamps, and a shelf of large-print books.
    edge: landing_reading
    offset_m: 6.5
    side: left
    radius_m: 2.0
    category: reading
    destination: true
  - id: map_room
    name: Map room
    description: The map room, with tactile maps of the town.
    edge: reading_maps
    offset_m: 6.0
    side: ahead
    radius_m: 2.0
    category: exhibition
    destination: true
