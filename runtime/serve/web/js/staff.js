// Staff mode (?staff=1): the frame the server got with the tape detection drawn over it, the
// live state and the event log: what an installer needs to check a site.

import { $ } from "./ui.js";

const LOG_MAX = 200;
const SCALE = 2; // the 192x144 frame drawn at twice its size

export class StaffView {
  constructor() {
    this.canvas = $("staff-canvas");
    this.ctx = this.canvas.getContext("2d");
    this.lastState = null;
    this.frames = 0;
    $("staff").hidden = false;
  }

  /** A frame as sent (the downscaled canvas), with the last state's detection over it (the state
   *  comes at about 2 Hz, so the line may lag the picture by up to half a second). */
  frame(source) {
    this.frames += 1;
    const w = source.width * SCALE;
    const h = source.height * SCALE;
    if (this.canvas.width !== w) { this.canvas.width = w; this.canvas.height = h; }
    this.ctx.drawImage(source, 0, 0, w, h);
    this._overlay(w, h);
  }

  /** The camera model of welcome.camera (fx, fy, cx, cy, height_m, pitch_deg), for the overlay. */
  setCamera(camera) {
    this.camera = camera;
  }

  _overlay(w, h) {
    const s = this.lastState;
    const tape = s && s.tape;
    let caption;
    if (tape && Number.isFinite(tape.angle_rad) && this.camera) {
      const pts = tapeLinePx(this.camera, tape.angle_rad, tape.offset_m || 0);
      const ctx = this.ctx;
      ctx.lineWidth = 4;
      ctx.setLineDash([10, 6]);
      ctx.strokeStyle = "#ff00ff";
      ctx.beginPath();
      pts.forEach(([u, v], i) => (i ? ctx.lineTo(u * SCALE, v * SCALE) : ctx.moveTo(u * SCALE, v * SCALE)));
      ctx.stroke();
      ctx.setLineDash([]);
      const conf = Number.isFinite(tape.confidence) ? `, confidence ${tape.confidence.toFixed(2)}` : "";
      caption = `Tape detected: its centre line is drawn dashed in magenta${conf}.`;
    } else {
      caption = s ? "No tape detected in the last processed frame." : "Waiting for the server's state.";
    }
    $("staff-caption").textContent = `${caption} Frames sent: ${this.frames}.`;
  }

  state(msg) {
    this.lastState = msg;
    const f = msg.frames || {};
    const dropped = ["dropped_late", "dropped_behind", "dropped_rate", "dropped_bad"].map((k) => f[k] ?? 0);
    const rows = {
      "walk time [s]": fmt(msg.t_s),
      destination: msg.destination || "-",
      "position known": yesNo(msg.position_known),
      "tape seen": yesNo(msg.tape_visible),
      "sigma [m]": fmt(msg.sigma_m),
      edge: msg.edge ? `${msg.edge} at ${fmt(msg.offset_m)} m` : "-",
      "distance left [m]": fmt(msg.distance_left_m),
      "tape angle [deg]": msg.tape ? fmt((msg.tape.angle_rad * 180) / Math.PI) : "-",
      "tape offset [m]": msg.tape ? fmt(msg.tape.offset_m) : "-",
      paused: yesNo(msg.paused),
      recording: yesNo(msg.recording),
      "frames received / processed": `${f.received ?? "-"} / ${f.processed ?? "-"}`,
      "frames dropped (late, behind, rate, bad)": dropped.join(", "),
      "clock offset / jitter [ms]": msg.clock ? `${fmt(msg.clock.offset_ms)} / ${fmt(msg.clock.jitter_ms)}` : "-",
    };
    const dl = $("staff-state");
    dl.replaceChildren();
    for (const [k, v] of Object.entries(rows)) {
      const dt = document.createElement("dt");
      dt.textContent = k;
      const dd = document.createElement("dd");
      dd.textContent = v;
      dl.append(dt, dd);
    }
  }

  log(line) {
    const ol = $("staff-log");
    const li = document.createElement("li");
    li.textContent = line;
    ol.prepend(li);
    while (ol.children.length > LOG_MAX) ol.lastChild.remove();
  }

}

/**
 * The tape's centre line in frame pixels, from its floor observation and the session's camera
 * (the pinhole and pitch model of runtime/camera.py, roll 0): a floor point (right, fwd) is
 * x_c = right, y_c = h sin(p) - fwd cos(p), z_c = h cos(p) + fwd sin(p), then u = fx x_c / z_c + cx,
 * v = fy y_c / z_c + cy. The tape runs at angle a (CCW from device +y) through offset * (cos a, sin a).
 */
export function tapeLinePx(cam, angleRad, offsetM) {
  const p = ((cam.pitch_deg ?? 20) * Math.PI) / 180;
  const h = cam.height_m ?? 1.1;
  const dir = [-Math.sin(angleRad), Math.cos(angleRad)];
  const foot = [offsetM * Math.cos(angleRad), offsetM * Math.sin(angleRad)];
  const pts = [];
  for (let s = -3; s <= 6; s += 0.1) {
    const right = foot[0] + s * dir[0];
    const fwd = foot[1] + s * dir[1];
    const zc = h * Math.cos(p) + fwd * Math.sin(p);
    if (zc < 0.2) continue; // behind or at the horizon
    const yc = h * Math.sin(p) - fwd * Math.cos(p);
    pts.push([(cam.fx * right) / zc + cam.cx, (cam.fy * yc) / zc + cam.cy]);
  }
  return pts;
}

function yesNo(b) {
  return b === undefined || b === null ? "-" : b ? "yes" : "no";
}

function fmt(x) {
  return Number.isFinite(x) ? x.toFixed(2) : "-";
}
