# ARIANNA demo venue: a small two-floor-plan museum laid out on one level.
# Coordinates in metres; x east, y north; the main entrance is at the origin.
format: arianna-venue/1
id: demo-museum
name: {en: Demo Museum, it: Museo dimostrativo}
description:
  en: >-
    A small civic museum: an entrance hall with the ticket desk, two wings around a central
    sculpture court, a painting gallery with a round tour, a cafe and the garden door.
  it: >-
    Un piccolo museo civico: un atrio con la biglietteria, due ali intorno a un cortile centrale
    delle sculture, una pinacoteca con un percorso ad anello, un caffè e la porta del giardino.
# plain texts are English; each spoken text also has its Italian (issue 20)
language: en
languages: [en, it]
units: metres
tape:
  left_color: blue
  right_color: yellow
  band_width_m: 0.05

nodes:
  - {id: entrance, x: 0.0, y: 0.0, kind: end, name: {en: Main entrance, it: Ingresso principale}}
  - {id: hall, x: 0.0, y: 10.0, kind: junction, name: {en: Entrance hall, it: Atrio}}
  - {id: west_jn, x: -15.0, y: 10.0, kind: junction, name: {en: West corridor, it: Corridoio ovest}}
  - {id: east_jn, x: 15.0, y: 10.0, kind: junction, name: {en: East corridor, it: Corridoio est}}
  - {id: toilets_end, x: -15.0, y: 2.0, kind: end, name: {en: Toilets, it: Bagni}}
  - {id: cafe_end, x: 26.0, y: 10.0, kind: end, name: {en: Cafe, it: Caffè}}
  - {id: west_wing, x: -15.0, y: 28.0, kind: corner, name: {en: West wing, it: Ala ovest}}
  - {id: east_wing, x: 15.0, y: 28.0, kind: corner, name: {en: East wing, it: Ala est}}
  - {id: cross, x: 3.0, y: 28.0, kind: junction, name: {en: Central crossing, it: Incrocio centrale}}
  - {id: court_end, x: 3.0, y: 18.0, kind: end, name: {en: Sculpture court, it: Cortile delle sculture}}
  - {id: gallery_s, x: 3.0, y: 36.0, kind: junction, name: {en: Gallery entrance, it: Ingresso della pinacoteca}}
  - {id: gallery_n, x: 3.0, y: 48.0, kind: junction, name: {en: Gallery north, it: Pinacoteca nord}}
  - {id: garden_end, x: 3.0, y: 56.0, kind: end, name: {en: Garden door, it: Porta del giardino}}

edges:
  - id: entrance_hall
    from: entrance
    to: hall
    surface: stone
    messages:
      forward:
        en: Entrance hall ahead. The ticket desk is on your right.
        it: "Davanti a te l'atrio. La biglietteria è alla tua destra."
      backward:
        en: This tape leads to the main entrance and the exit.
        it: "Questo nastro porta all'ingresso principale e all'uscita."
  - id: hall_west
    from: hall
    to: west_jn
    surface: stone
    messages:
      forward:
        en: West corridor, towards the toilets and the west wing.
        it: "Corridoio ovest, verso i bagni e l'ala ovest."
  - id: hall_east
    from: hall
    to: east_jn
    surface: stone
    messages:
      forward:
        en: East corridor, towards the cafe and the east wing.
        it: "Corridoio est, verso il caffè e l'ala est."
  - id: west_toilets
    from: west_jn
    to: toilets_end
    surface: tiles
  - id: east_cafe
    from: east_jn
    to: cafe_end
    surface: wood
    messages:
      forward:
        en: Cafe ahead. Mind the tables on both sides.
        it: "Davanti a te il caffè. Attenzione ai tavoli su entrambi i lati."
  - id: west_up
    from: west_jn
    to: west_wing
    surface: wood
    messages:
      forward:
        en: West wing, ceramics and everyday objects.
        it: "Ala ovest: ceramiche e oggetti di uso quotidiano."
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
      forward:
        en: Sculpture court. The mosaic is at the end of the tape.
        it: "Cortile delle sculture. Il mosaico è alla fine del nastro."
  - id: cross_gallery
    from: cross
    to: gallery_s
    surface: wood
    messages:
      forward:
        en: Painting gallery ahead. The tour goes round the room.
        it: "Davanti a te la pinacoteca. Il percorso fa il giro della sala."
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
      forward:
        en: Garden door ahead.
        it: "Davanti a te la porta del giardino."

landmarks:
  - {id: qr_entrance, kind: qr, payload: "arianna:demo-museum:entrance-south", x: 0.0, y: 0.5,
     orientation_deg: 90.0, size_m: 0.20, text: {en: "Demo Museum, main entrance.", it: "Museo dimostrativo, ingresso principale."}}
  - {id: qr_garden, kind: qr, payload: "arianna:demo-museum:entrance-north", x: 3.0, y: 55.5,
     orientation_deg: 270.0, size_m: 0.20, text: {en: "Demo Museum, garden entrance.", it: "Museo dimostrativo, ingresso dal giardino."}}
  - {id: m_hall, kind: aruco, dictionary: DICT_4X4_50, marker_id: 0, x: 0.0, y: 9.3,
     orientation_deg: 90.0, size_m: 0.15, text: {en: Entrance hall junction., it: Incrocio dell'atrio.}}
  - {id: m_west, kind: aruco, dictionary: DICT_4X4_50, marker_id: 1, x: -14.3, y: 10.0,
     orientation_deg: 180.0, size_m: 0.15, text: {en: West corridor junction., it: Incrocio del corridoio ovest.}}
  - {id: m_east, kind: aruco, dictionary: DICT_4X4_50, marker_id: 2, x: 14.3, y: 10.0,
     orientation_deg: 0.0, size_m: 0.15, text: {en: East corridor junction., it: Incrocio del corridoio est.}}
  - {id: m_cross, kind: aruco, dictionary: DICT_4X4_50, marker_id: 3, x: 3.0, y: 27.3,
     orientation_deg: 90.0, size_m: 0.15, text: {en: Central crossing., it: Incrocio centrale.}}
  - {id: m_gallery_s, kind: aruco, dictionary: DICT_4X4_50, marker_id: 4, x: 3.0, y: 35.3,
     orientation_deg: 90.0, size_m: 0.15, text: {en: Gallery entrance., it: Ingresso della pinacoteca.}}
  - {id: m_gallery_n, kind: aruco, dictionary: DICT_4X4_50, marker_id: 5, x: 3.0, y: 48.7,
     orientation_deg: 270.0, size_m: 0.15, text: {en: Gallery north., it: "Pinacoteca, lato nord."}}

pois:
  - id: ticket_desk
    name: {en: Ticket desk, it: Biglietteria}
    description:
      en: The ticket desk, where you can buy tickets and borrow an audio guide.
      it: "La biglietteria, dove puoi comprare i biglietti e prendere in prestito un'audioguida."
    x: 0.4
    y: 8.0
    side: right
    radius_m: 3.0
    category: service
    destination: true
  - id: tactile_map
    name: {en: Tactile map, it: Mappa tattile}
    description:
      en: A bronze tactile map of the museum, at waist height; touch is welcome.
      it: "Una mappa tattile del museo, in bronzo, all'altezza della vita: puoi toccarla."
    x: -0.4
    y: 5.0
    side: left
    radius_m: 2.0
    category: information
  - id: toilets
    name: {en: Toilets, it: Bagni}
    description:
      en: Toilets, including an accessible toilet, straight ahead at the end of the tape.
      it: "I bagni, con un bagno accessibile, dritto davanti a te alla fine del nastro."
    edge: west_toilets
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: service
    destination: true
  - id: cafe
    name: {en: Cafe, it: Caffè}
    description:
      en: The museum cafe. The counter is straight ahead; staff will help you to a table.
      it: "Il caffè del museo. Il bancone è dritto davanti a te; il personale ti accompagnerà a un tavolo."
    edge: east_cafe
    offset_m: 11.0
    side: ahead
    radius_m: 4.0
    category: food
    destination: true
  - id: shop
    name: {en: Museum shop, it: Negozio del museo}
    description:
      en: The museum shop, with books, postcards and copies of the collection.
      it: "Il negozio del museo, con libri, cartoline e riproduzioni della collezione."
    x: 8.0
    y: 10.4
    side: left
    radius_m: 3.0
    category: shop
  - id: amphorae
    name: {en: Amphorae case, it: Vetrina delle anfore}
    description:
      en: A case of Roman amphorae found in the harbour, taller than a child, behind glass.
      it: "Una vetrina di anfore romane ritrovate nel porto, più alte di un bambino, dietro il vetro."
    x: -15.4
    y: 19.0
    side: left
    radius_m: 3.0
    category: exhibit
  - id: mosaic
    name: {en: Sculpture court, it: Cortile delle sculture}
    description:
      en: >-
        The sculpture court. At the end of the tape lies a Roman floor mosaic of sea creatures,
        with a raised copy you may touch on the low wall in front of you.
      it: >-
        Il cortile delle sculture. Alla fine del nastro c'è un mosaico pavimentale romano con
        creature marine; sul muretto davanti a te ce n'è una copia in rilievo che puoi toccare.
    edge: court
    offset_m: 10.0
    side: ahead
    radius_m: 4.0
    category: exhibit
    destination: true
  - id: lift
    name: {en: Lift, it: Ascensore}
    description:
      en: The lift to the archive floor; the call button is at shoulder height on the right.
      it: "L'ascensore per il piano dell'archivio; il pulsante di chiamata è all'altezza della spalla, sulla destra."
    x: 15.4
    y: 20.0
    side: right
    radius_m: 3.0
    category: service
  - id: portrait
    name: {en: Portrait of a lady, it: Ritratto di dama}
    description:
      en: A seventeenth century portrait of a lady in a dark dress holding a letter.
      it: "Un ritratto del Seicento: una dama in abito scuro con una lettera in mano."
    x: -5.4
    y: 42.0
    side: left
    radius_m: 3.0
    category: exhibit
  - id: seascape
    name: {en: Harbour at dawn, it: Porto all'alba}
    description:
      en: A large painting of fishing boats leaving the harbour at dawn, three metres wide.
      it: "Un grande dipinto, largo tre metri, di barche da pesca che lasciano il porto all'alba."
    x: 12.4
    y: 42.0
    side: right
    radius_m: 3.0
    category: exhibit
  - id: gallery
    name: {en: Painting gallery, it: Pinacoteca}
    description:
      en: The painting gallery. The tape goes round the room past the paintings.
      it: "La pinacoteca. Il nastro fa il giro della sala passando davanti ai dipinti."
    edge: cross_gallery
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: exhibit
    destination: true
  - id: garden_door
    name: {en: Garden, it: Giardino}
    description:
      en: The glass door to the garden, with benches and a fountain outside.
      it: La porta a vetri del giardino; fuori ci sono panchine e una fontana.
    edge: garden
    offset_m: 8.0
    side: ahead
    radius_m: 3.0
    category: exit
    destination: true
  - id: exit
    name: {en: Main exit, it: Uscita principale}
    description:
      en: The main entrance and exit of the museum; the doors open automatically.
      it: "L'ingresso e l'uscita principali del museo; le porte si aprono da sole."
    edge: entrance_hall
    offset_m: 0.0
    side: ahead
    radius_m: 3.0
    category: exit
    destination: true
