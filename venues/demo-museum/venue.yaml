# ARIANNA demo venue: a small two-floor-plan museum laid out on one level.
# Coordinates in metres; x east, y north; the main entrance is at the origin.
format: arianna-venue/1
id: demo-museum
name: Demo Museum
description: >-
  A small civic museum: an entrance hall with the ticket desk, two wings around a central
  sculpture court, a painting gallery with a round tour, a cafe and the garden door.
units: metres
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

nodes:
  - {id: entrance, x: 0.0, y: 0.0, kind: end, name: Main entrance}
  - {id: hall, x: 0.0, y: 10.0, kind: junction, name: Entrance hall}
  - {id: west_jn, x: -15.0, y: 10.0, kind: junction, name: West corridor}
  - {id: east_jn, x: 15.0, y: 10.0, kind: junction, name: East corridor}
  - {id: toilets_end, x: -15.0, y: 2.0, kind: end, name: Toilets}
  - {id: cafe_end, x: 26.0, y: 10.0, kind: end, name: Cafe}
  - {id: west_wing, x: -15.0, y: 28.0, kind: corner, name: West wing}
  - {id: east_wing, x: 15.0, y: 28.0, kind: corner, name: East wing}
  - {id: cross, x: 3.0, y: 28.0, kind: junction, name: Central crossing}
  - {id: court_end, x: 3.0, y: 18.0, kind: end, name: Sculpture court}
  - {id: gallery_s, x: 3.0, y: 36.0, kind: junction, name: Gallery entrance}
  - {id: gallery_n, x: 3.0, y: 48.0, kind: junction, name: Gallery north}
  - {id: garden_end, x: 3.0, y: 56.0, kind: end, name: Garden door}

edges:
  - id: entrance_hall
    from: entrance
    to: hall
    surface: stone
    messages:
      forward: Entrance hall ahead. The ticket desk is on your right.
      backward: This tape leads to the main entrance and the exit.
  - id: hall_west
    from: hall
    to: west_jn
    surface: stone
    messages:
      forward: West corridor, towards the toilets and the west wing.
  - id: hall_east
    from: hall
    to: east_jn
    surface: stone
    messages:
      forward: East corridor, towards the cafe and the east wing.
  - id: west_toilets
    from: west_jn
    to: toilets_end
    surface: tiles
  - id: east_cafe
    from: east_jn
    to: cafe_end
    surface: wood
    messages:
      forward: Cafe ahead. Mind the tables on both sides.
  - id: west_up
    from: west_jn
    to: west_wing
    surface: wood
    messages:
      forward: West wing, ceramics and everyday objects.
  - id: east_up
    from: east_jn
    to: east_wing
    surface: wood
  - id: west_cross
    from: west_wing
    to: cross
    surface: wood
  - id: east_cross
    from: east_wing
    to: cross
    surface: wood
  - id: court
    from: cross
    to: court_end
    surface: stone
    messages:
      forward: Sculpture court. The mosaic is at the end of the tape.
  - id: cross_gallery
    from: cross
    to: gallery_s
    surface: wood
    messages:
      forward: Painting gallery ahead. The tour goes round the room.
  - id: gallery_west
    from: gallery_s
    to: gallery_n
    points: [[-5.0, 37.0], [-5.0, 47.0]]
    surface: wood
  - id: gallery_east
    from: gallery_s
    to: gallery_n
    points: [[12.0, 37.0], [12.0, 47.0]]
    surface: wood
  - id: garden
    from: gallery_n
    to: garden_end
    surface: stone
    messages:
      forward: Garden door ahead.

landmarks:
  - {id: qr_entrance, kind: qr, payload: "arianna:demo-museum:entrance-south", x: 0.0, y: 0.5,
     orientation_deg: 90.0, size_m: 0.20, text: "Demo Museum, main entrance."}
  - {id: qr_garden, kind: qr, payload: "arianna:demo-museum:entrance-north", x: 3.0, y: 55.5,
     orientation_deg: 270.0, size_m: 0.20, text: "Demo Museum, garden entrance."}
  - {id: m_hall, kind: aruco, dictionary: DICT_4X4_50, marker_id: 0, x: 0.0, y: 9.3,
     orientation_deg: 90.0, size_m: 0.15, text: Entrance hall junction.}
  - {id: m_west, kind: aruco, dictionary: DICT_4X4_50, marker_id: 1, x: -14.3, y: 10.0,
     orientation_deg: 180.0, size_m: 0.15, text: West corridor junction.}
  - {id: m_east, kind: aruco, dictionary: DICT_4X4_50, marker_id: 2, x: 14.3, y: 10.0,
     orientation_deg: 0.0, size_m: 0.15, text: East corridor junction.}
  - {id: m_cross, kind: aruco, dictionary: DICT_4X4_50, marker_id: 3, x: 3.0, y: 27.3,
     orientation_deg: 90.0, size_m: 0.15, text: Central crossing.}
  - {id: m_gallery_s, kind: aruco, dictionary: DICT_4X4_50, marker_id: 4, x: 3.0, y: 35.3,
     orientation_deg: 90.0, size_m: 0.15, text: Gallery entrance.}
  - {id: m_gallery_n, kind: aruco, dictionary: DICT_4X4_50, marker_id: 5, x: 3.0, y: 48.7,
     orientation_deg: 270.0, size_m: 0.15, text: Gallery north.}

pois:
  - id: ticket_desk
    name: Ticket desk
    description: The ticket desk, where you can buy tickets and borrow an audio guide.
    x: 0.4
    y: 8.0
    side: right
    radius_m: 3.0
    category: service
    destination: true
  - id: tactile_map
    name: Tactile map
    description: A bronze tactile map of the museum, at waist height; touch is welcome.
    x: -0.4
    y: 5.0
    side: left
    radius_m: 2.0
    category: information
  - id: toilets
    name: Toilets
    description: Toilets, including an accessible toilet, straight ahead at the end of the tape.
    edge: west_toilets
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: service
    destination: true
  - id: cafe
    name: Cafe
    description: The museum cafe. The counter is straight ahead; staff will help you to a table.
    edge: east_cafe
    offset_m: 11.0
    side: ahead
    radius_m: 4.0
    category: food
    destination: true
  - id: shop
    name: Museum shop
    description: The museum shop, with books, postcards and copies of the collection.
    x: 8.0
    y: 10.4
    side: left
    radius_m: 3.0
    category: shop
  - id: amphorae
    name: Amphorae case
    description: A case of Roman amphorae found in the harbour, taller than a child, behind glass.
    x: -15.4
    y: 19.0
    side: left
    radius_m: 3.0
    category: exhibit
  - id: mosaic
    name: Sculpture court
    description: >-
      The sculpture court. At the end of the tape lies a Roman floor mosaic of sea creatures,
      with a raised copy you may touch on the low wall in front of you.
    edge: court
    offset_m: 10.0
    side: ahead
    radius_m: 4.0
    category: exhibit
    destination: true
  - id: lift
    name: Lift
    description: The lift to the archive floor; the call button is at shoulder height on the right.
    x: 15.4
    y: 20.0
    side: right
    radius_m: 3.0
    category: service
  - id: portrait
    name: Portrait of a lady
    description: A seventeenth century portrait of a lady in a dark dress holding a letter.
    x: -5.4
    y: 42.0
    side: left
    radius_m: 3.0
    category: exhibit
  - id: seascape
    name: Harbour at dawn
    description: A large painting of fishing boats leaving the harbour at dawn, three metres wide.
    x: 12.4
    y: 42.0
    side: right
    radius_m: 3.0
    category: exhibit
  - id: gallery
    name: Painting gallery
    description: The painting gallery. The tape goes round the room past the paintings.
    edge: cross_gallery
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: exhibit
    destination: true
  - id: garden_door
    name: Garden
    description: The glass door to the garden, with benches and a fountain outside.
    edge: garden
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: exit
    destination: true
  - id: exit
    name: Main exit
    description: The main entrance and exit of the museum; the doors open automatically.
    edge: entrance_hall
    offset_m: 0.0
    side: ahead
    radius_m: 3.0
    category: exit
    destination: true
