# Hand labels of the real-footage regression set (issue 18). See README.md beside this file.
# Paths are relative to this file's folder. Image coordinates are pixels of the file as stored,
# x right, y down; a line is its centreline through two points [x1, y1, x2, y2]; an angle in the
# image is measured from "up" (towards smaller y), counter-clockwise positive (towards the left),
# and a branch points away from the crossing. `direction:` (on a set or an item) says which way the
# tape runs, for the heading sign: `lines` (each line's point order), `forward` (away from the camera
# on the floor: footage taken travelling along the tape) or `none` (nothing in the frame shows it).
format: arianna-vision-labels/1
sets:
  - name: robocup-rescue-line
    root: ../../../../shared/data/real-tape/robocup-rescue-line
    # Raspberry Pi camera looking straight down; no intrinsics are known: square pixels with the
    # default field of view, held at 9 cm, the height at which 19 mm electrical tape is ~110 px wide.
    camera: {height_m: 0.09, pitch_deg: 0.0}
    tape: {colors: [black], band_width_m: 0.019}
    # single-colour tape in still photos taken with no travel: nothing shows which way it runs, so
    # the stage must say the order is unresolved (a direction it claims as resolved is scored wrong)
    direction: none
    # colours calibrated as an installer would (calibrate_colors, no labels used): each photo is
    # scored with the colour model fitted on the other five, never on itself
    calibrate: {folds: 6}
    items:
      - {file: straight.png, tape: true, lines: [[244, 0, 253, 479]], junction: false}
      # an L: one branch down, one to the left, meeting near (310, 125)
      - {file: 90_left.png, tape: true, junction: true, branches: [[311, 200, 320, 479], [240, 121, 0, 131]]}
      # X crossings: each branch from the crossing outwards
      - {file: junction.png, tape: true, junction: true,
         branches: [[305, 150, 312, 0], [302, 330, 298, 479], [220, 236, 0, 230], [390, 240, 639, 246]]}
      - {file: junc2.png, tape: true, junction: true,
         branches: [[262, 110, 267, 0], [252, 290, 242, 479], [180, 188, 0, 174], [340, 203, 639, 222]]}
      - {file: junc3.png, tape: true, junction: true,
         branches: [[374, 110, 372, 0], [378, 260, 380, 479], [300, 192, 0, 200], [440, 180, 639, 168]]}
      # the upward branch is a stub (about 40 px of tape beyond the crossing band): not required
      - {file: junc4.png, tape: true, junction: true,
         branches: [[212, 200, 190, 479], [140, 95, 0, 75], [290, 110, 639, 137]], stubs: [[214, 40, 215, 0]]}
  - name: deeppicar
    root: ../../../../shared/data/real-tape/deeppicar
    # a wide-angle Raspberry Pi camera on a small car looking forward and a little down (the horizon
    # is in view): no intrinsics are known; 120 deg diagonal, square pixels. The hold is measured
    # from the footage with that field of view: the far floor's horizon at row ~60 of 144 (the
    # optical axis 9-10 deg below it: pitch 80 deg) and the 48 mm tape ~18 px wide at 192 px
    # across the image's bottom row (0.2 m up). The earlier guess (10 cm, pitch 75) made the tape
    # half as wide and a quarter of its area on the floor, under the band evidence's minimums.
    camera: {height_m: 0.20, pitch_deg: 80.0, diagonal_fov_deg: 120.0}
    tape: {colors: [blue], band_width_m: 0.048}
    # the car drives forward along its lane on every frame (checked by eye on every 20th frame): each
    # tape in view runs from the image's bottom towards the horizon, away from the camera
    direction: forward
    # colours calibrated as an installer would (calibrate_colors on the frames, no labels used):
    # the first half of the video is scored with the model fitted on the second half and the other
    # way round. (road1_240x320.png, a still of the same track in daylight, is no help: under the
    # video's warm lamp the "blue" tape is grey-green.)
    calibrate: {folds: 2}
    items:
      # two lines of blue painter's tape in view on every frame (a lane), no junction anywhere;
      # which of the two lines a detector follows is not labelled, so no heading is scored here
      - file: video01.avi
        frames: [0, 221]
        tape: true
        junction: false
        # the two tapes' centrelines on every 24th frame, each a chord of its near part (from the
        # image's bottom away from the camera), read by eye on a 20-px grid over the frame doubled
        # (2026-12-22, issue 18 session; expect ~5 px and a few degrees: the tapes curve, and the
        # lens bends them). Frame 24 shows only a sliver of the left tape at the image's edge: not
        # labelled. Scored on the floor (labels.py, "Line on a tape"), not as headings in the image.
        frame_lines:
          0: [[5, 225, 70, 165], [315, 220, 225, 145]]
          24: [[310, 225, 160, 160]]
          48: [[240, 235, 165, 160], [3, 185, 37, 130]]
          72: [[45, 235, 100, 160], [318, 205, 230, 150]]
          96: [[50, 235, 102, 150], [315, 195, 230, 145]]
          120: [[112, 238, 117, 145], [318, 172, 225, 135]]
          144: [[128, 238, 97, 145], [318, 172, 210, 132]]
          168: [[30, 238, 45, 160], [318, 180, 210, 145]]
          192: [[100, 238, 105, 155], [318, 175, 220, 138]]
          216: [[145, 238, 127, 172], [318, 165, 255, 145]]
  - name: synthetic-negatives
    # runtime.vision.negatives: no tape in any of them, whatever the colours looked for
    camera: {height_m: 1.1, pitch_deg: 20.0}
    tape: {color_sets: [[blue, yellow], [black], [blue], [yellow]], band_width_m: 0.05}
    items:
      - {synthetic: black-screen, tape: false, junction: false}
      - {synthetic: noise, tape: false, junction: false}
      - {synthetic: terrazzo, tape: false, junction: false}
      - {synthetic: wood, tape: false, junction: false}
      - {synthetic: desk-markers, tape: false, junction: false}
