# ARIANNA venue: the outdoor installation of the paper, a painted path through the courtyards of
# Farm Cultural Park, the open-air contemporary art museum in the old town of Favara (Sicily).
# The layout is a plausible reconstruction for testing, not a survey; the spoken descriptions
# of the artworks are invented for this demo and are not quotes from the museum.
# Coordinates in metres from the entrance; +y points 15 degrees east of north.
format: arianna-venue/1
id: farm-cultural-park
name: Farm Cultural Park
description: >-
  A painted path of 76 m through the courtyards of the open-air art museum in Favara, from the
  entrance past murals and installations to the small square at the back.
units: metres
geo:
  lat_deg: 37.3119
  lon_deg: 13.6581
  bearing_deg: 15.0
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

nodes:
  - {id: entrance, x: 0.0, y: 0.0, kind: end, name: Entrance}
  - {id: first_court, x: 0.0, y: 20.0, kind: corner, name: First courtyard}
  - {id: second_court, x: 15.0, y: 20.0, kind: corner, name: Second courtyard}
  - {id: third_court, x: 15.0, y: 38.0, kind: corner, name: Third courtyard}
  - {id: back_square, x: -8.0, y: 38.0, kind: end, name: Back square}

edges:
  - id: entrance_walk
    from: entrance
    to: first_court
    environment: outdoor
    surface: pavement
    messages:
      forward: Painted path of Farm Cultural Park. The murals start on your left.
      backward: Towards the entrance and the street.
  - id: courtyard_passage
    from: first_court
    to: second_court
    environment: outdoor
    surface: pavement
    messages:
      forward: Passage between the first and the second courtyard. Mind the step down at its end.
      backward: Passage back to the first courtyard. Mind the step up at its start.
  - id: garden_walk
    from: second_court
    to: third_court
    environment: outdoor
    surface: pavement
  - id: square_walk
    from: third_court
    to: back_square
    environment: outdoor
    surface: pavement
    messages:
      forward: Last stretch, towards the back square.

landmarks:
  - {id: m_entrance, kind: aruco, dictionary: DICT_4X4_50, marker_id: 0, x: 0.0, y: 0.4,
     orientation_deg: 90.0, size_m: 0.2, text: Farm Cultural Park entrance.}
  - {id: m_first_court, kind: aruco, dictionary: DICT_4X4_50, marker_id: 1, x: 0.0, y: 19.6,
     orientation_deg: 90.0, size_m: 0.2, text: First courtyard turn.}
  - {id: m_second_court, kind: aruco, dictionary: DICT_4X4_50, marker_id: 2, x: 15.0, y: 20.4,
     orientation_deg: 90.0, size_m: 0.2, text: Second courtyard turn.}
  - {id: m_third_court, kind: aruco, dictionary: DICT_4X4_50, marker_id: 3, x: 14.6, y: 38.0,
     orientation_deg: 180.0, size_m: 0.2, text: Third courtyard turn.}
  - {id: m_back_square, kind: aruco, dictionary: DICT_4X4_50, marker_id: 4, x: -7.6, y: 38.0,
     orientation_deg: 0.0, size_m: 0.2, text: "End of the path, back square."}

pois:
  - id: welcome_mural
    name: Welcome mural
    description: >-
      A wall-high mural of faces in bright colours runs along the courtyard wall beside the path;
      the paint is rough under the hand where the old plaster shows through.
    x: -0.4
    y: 8.0
    side: left
    radius_m: 4.0
    category: artwork
    destination: true
  - id: tin_birds
    name: Tin birds
    description: >-
      Dozens of birds cut from tin cans hang on wires above the path and chime softly in the wind.
    x: 0.4
    y: 16.0
    side: right
    radius_m: 4.0
    category: artwork
  - id: blue_door
    name: The blue door
    description: >-
      An old wooden door painted deep blue, set alone in the wall with nothing behind it; visitors
      leave handwritten notes in its cracks.
    x: 7.5
    y: 20.4
    side: left
    radius_m: 4.0
    category: artwork
    destination: true
  - id: letter_wall
    name: Wall of letters
    description: >-
      A courtyard wall covered with large carved letters in relief that you can trace with your
      fingers; together they spell the names of the old families of the quarter.
    x: 15.4
    y: 29.0
    side: right
    radius_m: 4.0
    category: artwork
    destination: true
  - id: fountain
    name: Stone fountain
    description: A small stone fountain with drinking water, at the height of a table.
    x: 14.6
    y: 34.0
    side: left
    radius_m: 3.0
    category: service
  - id: rooftop_stairs
    name: Rooftop stairs
    description: >-
      Stairs up to the rooftop terrace; fifteen steps, with a handrail on your right as you go up.
    x: 5.0
    y: 37.6
    side: left
    radius_m: 3.0
    category: service
  - id: square_benches
    name: Back square
    description: >-
      The small square at the end of the path, with benches in the shade and a children's library
      in the building ahead.
    edge: square_walk
    offset_m: 23.0
    side: ahead
    radius_m: 4.0
    category: square
    destination: true
