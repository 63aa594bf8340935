# ARIANNA bundled venue with two levels: a small civic library.
# Coordinates in metres; x east, y north; the main entrance is at the origin. Both floors share
# the frame: the lift's doors are at the same x, y on each floor.
format: arianna-venue/1
id: civic-library
name: {en: Civic Library, it: Biblioteca civica}
description:
  en: >-
    A small two-floor library: the lobby, the information desk and the toilets on the ground
    floor; the reading room and the map room on the first floor. A lift, stairs and an up
    escalator join the floors.
  it: >-
    Una piccola biblioteca su due piani: l'atrio, il banco informazioni e i servizi igienici al
    piano terra; la sala di lettura e la sala delle mappe al primo piano. Un ascensore, le scale e
    una scala mobile in salita collegano i piani.
language: en
languages: [en, it]
units: metres
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

levels:
  - {id: "0", name: {en: Ground floor, it: Piano terra}, ordinal: 0, height_m: 0.0}
  - {id: "1", name: {en: First floor, it: Primo piano}, ordinal: 1, height_m: 3.0}

nodes:
  # ground floor
  - {id: entrance, x: 0.0, y: 0.0, kind: end, name: {en: Main entrance, it: Ingresso principale}, level: 0}
  - {id: lobby, x: 0.0, y: 5.0, kind: junction, name: {en: Lobby, it: Atrio}, level: 0}
  - {id: stairs_0, x: -5.0, y: 5.0, kind: end, name: {en: Foot of the stairs, it: Ai piedi delle scale}, level: 0}
  - {id: lift_0, x: 5.0, y: 5.0, kind: end, name: {en: Lift door, it: Porta dell'ascensore}, level: 0}
  - {id: desk, x: 0.0, y: 10.0, kind: junction, name: {en: Information desk, it: Banco informazioni}, level: 0}
  - {id: toilets_end, x: 5.0, y: 10.0, kind: end, name: {en: Toilets, it: Servizi igienici}, level: 0}
  - {id: escalator_0, x: 0.0, y: 15.0, kind: end, name: {en: Foot of the escalator, it: Ai piedi della scala mobile}, level: 0}
  # first floor
  - {id: stairs_1, x: -11.0, y: 5.0, kind: end, name: {en: Top of the stairs, it: In cima alle scale}, level: 1}
  - {id: landing, x: 0.0, y: 5.0, kind: junction, name: {en: Upper landing, it: Pianerottolo superiore}, level: 1}
  - {id: lift_1, x: 5.0, y: 5.0, kind: end, name: {en: Lift door, it: Porta dell'ascensore}, level: 1}
  - {id: reading, x: 0.0, y: 12.0, kind: junction, name: {en: Reading room, it: Sala di lettura}, level: 1}
  - {id: maps_end, x: -6.0, y: 12.0, kind: end, name: {en: Map room, it: Sala delle mappe}, level: 1}
  - {id: escalator_1, x: 0.0, y: 21.0, kind: end, name: {en: Top of the escalator, it: In cima alla scala mobile}, level: 1}

edges:
  - id: entrance_lobby
    from: entrance
    to: lobby
    surface: stone
    messages:
      forward:
        en: Lobby ahead. The lift is to the right, the stairs to the left.
        it: Davanti a te l'atrio. L'ascensore è a destra, le scale a sinistra.
      backward:
        en: This tape leads to the main entrance and the exit.
        it: Questo nastro porta all'ingresso principale e all'uscita.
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
      forward:
        en: Reading room ahead. Please keep your voice low.
        it: Davanti a te la sala di lettura. Per favore, parla a bassa voce.
  - {id: reading_maps, from: reading, to: maps_end, surface: carpet}
  - {id: reading_escalator, from: reading, to: escalator_1, surface: carpet}

connectors:
  - id: lift
    kind: lift
    name: {en: the lift, it: l'ascensore}
    stops: [lift_0, lift_1]
    door: behind
    wait_s: 30
    call:
      en: The call button is to the right of the door, at waist height.
      it: Il pulsante di chiamata è a destra della porta, all'altezza della vita.
    buttons:
      en: The floor buttons are on the right as you enter, in a column with braille, the ground floor at the bottom.
      it: I pulsanti dei piani sono a destra entrando, in colonna, con il braille; il piano terra è in basso.
  - id: stairs
    kind: stairs
    name: {en: the stairs, it: le scale}
    from: stairs_0
    to: stairs_1
    steps: 18
    handrail: right
    text: {en: There is a landing half way., it: A metà c'è un pianerottolo.}
  - id: escalator
    kind: escalator
    name: {en: the escalator, it: la scala mobile}
    from: escalator_0
    to: escalator_1
    handrail: both
    length_m: 6.7

landmarks:
  - {id: qr_entrance, kind: qr, payload: "arianna:civic-library:entrance", x: 0.0, y: 0.5,
     orientation_deg: 90.0, size_m: 0.20, text: {en: "Civic Library, main entrance.", it: "Biblioteca civica, ingresso principale."}, level: 0}
  - {id: m_lobby, kind: aruco, dictionary: DICT_4X4_50, marker_id: 10, x: 0.0, y: 4.3,
     orientation_deg: 90.0, size_m: 0.15, text: {en: "Lobby, ground floor.", it: "Atrio, piano terra."}, level: 0}
  - {id: m_desk, kind: aruco, dictionary: DICT_4X4_50, marker_id: 11, x: 0.0, y: 9.3,
     orientation_deg: 90.0, size_m: 0.15, text: {en: "Information desk, ground floor.", it: "Banco informazioni, piano terra."}, level: 0}
  - {id: m_lift_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 20, x: 4.3, y: 5.0,
     orientation_deg: 180.0, size_m: 0.15, text: {en: "First floor, at the lift.", it: "Primo piano, davanti all'ascensore."}, level: 1}
  - {id: m_stairs_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 21, x: -10.3, y: 5.0,
     orientation_deg: 0.0, size_m: 0.15, text: {en: "First floor, top of the stairs.", it: "Primo piano, in cima alle scale."}, level: 1}
  - {id: m_escalator_1, kind: aruco, dictionary: DICT_4X4_50, marker_id: 22, x: 0.0, y: 20.3,
     orientation_deg: 270.0, size_m: 0.15, text: {en: "First floor, top of the escalator.", it: "Primo piano, in cima alla scala mobile."}, level: 1}
  - {id: m_landing, kind: aruco, dictionary: DICT_4X4_50, marker_id: 23, x: 0.0, y: 5.7,
     orientation_deg: 90.0, size_m: 0.15, text: {en: "First floor, upper landing.", it: "Primo piano, pianerottolo superiore."}, level: 1}

pois:
  - id: info_desk
    name: {en: Information desk, it: Banco informazioni}
    description:
      en: The information desk, where the librarians help you find a book.
      it: Il banco informazioni, dove i bibliotecari ti aiutano a trovare un libro.
    x: 0.4
    y: 8.0
    side: right
    radius_m: 2.0
    category: service
    destination: true
    level: 0
  - id: toilets
    name: {en: Toilets, it: Servizi igienici}
    description:
      en: Toilets, including an accessible toilet, at the end of the tape.
      it: Servizi igienici, anche per persone con disabilità, alla fine del nastro.
    edge: desk_toilets
    offset_m: 5.0
    side: ahead
    radius_m: 2.0
    category: service
    destination: true
  - id: reading_room
    name: {en: Reading room desks, it: Tavoli della sala di lettura}
    description:
      en: Long desks with reading lamps, and a shelf of large-print books.
      it: Lunghi tavoli con lampade da lettura, e uno scaffale di libri a caratteri grandi.
    edge: landing_reading
    offset_m: 6.5
    side: left
    radius_m: 2.0
    category: reading
    destination: true
  - id: map_room
    name: {en: Map room, it: Sala delle mappe}
    description:
      en: The map room, with tactile maps of the town.
      it: La sala delle mappe, con le mappe tattili della città.
    edge: reading_maps
    offset_m: 6.0
    side: ahead
    radius_m: 2.0
    category: exhibition
    destination: true
