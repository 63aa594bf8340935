// The session's WebSocket: hello/welcome, resume with the token after a drop, IMU backlog.
//
// A drop (the socket closes without our asking) fires "lost" once; the socket is reopened with
// a growing back-off and the hello carries the session token, so the server resumes the same
// navigator. "back" fires when the server's welcome says resumed; "expired" when it started a
// new session instead (the grace period passed): guidance must not go on from the old state.
// IMU samples taken while the socket is down are kept (bounded) and sent first on resume, so
// dead reckoning has no hole; camera frames are not kept (they would only be stale).

import { t } from "./i18n.js";
import { frameMessage, helloMessage } from "./protocol.js";

const BACKOFF_MS = [250, 500, 1000, 2000, 4000];
const IMU_BACKLOG_MAX = 6000; // samples: ~100 s at 60 Hz, ~200 kB
const FRAME_BUFFER_MAX_BYTES = 64 * 1024; // drop a frame rather than queue behind this
const PING_EVERY_MS = 5000;

export class Connection extends EventTarget {
  constructor(url, hello) {
    super();
    this.url = url;
    this.hello = hello; // the fields of helloMessage, minus resume
    this.ws = null;
    this.token = null;
    this.limits = { max_imu_batch: 200 };
    this.open = false;
    this.lostAt = null;
    this.attempt = 0;
    this.closing = false;
    this.imuBacklog = [];
    this.framesSent = 0;
    this.framesSkipped = 0;
    this._ping = null;
  }

  connect() {
    this.closing = false;
    const ws = new WebSocket(this.url);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onopen = () => ws.send(JSON.stringify(helloMessage({ ...this.hello, resume: this.token })));
    ws.onmessage = (m) => this._onMessage(m);
    ws.onclose = (ev) => this._onClose(ws, ev);
    ws.onerror = () => {}; // onclose follows and handles it
  }

  _emit(type, detail) {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }

  _onMessage(m) {
    if (typeof m.data !== "string") return;
    let msg;
    try {
      msg = JSON.parse(m.data);
    } catch (err) {
      this._emit("error", { code: "bad_json", message: t("say.unreadable", { error: err.message }), fatal: false });
      return;
    }
    if (msg.type === "welcome") this._onWelcome(msg);
    else this._emit(msg.type, msg);
  }

  _onWelcome(msg) {
    const hadSession = this.token !== null;
    this.token = msg.session;
    this.limits = { ...this.limits, ...(msg.limits || {}) };
    this.open = true;
    this.attempt = 0;
    clearInterval(this._ping);
    this._ping = setInterval(() => this.sendJson({ type: "ping", t_ms: performance.now() }), PING_EVERY_MS);
    const wasLost = this.lostAt !== null;
    this.lostAt = null;
    if (wasLost && hadSession && !msg.resumed) {
      this.imuBacklog = [];
      this._emit("expired", msg);
      return;
    }
    this._flushBacklog();
    this._emit("welcome", msg);
    if (wasLost) this._emit("back", msg);
  }

  _onClose(ws, ev) {
    if (ws !== this.ws) return;
    this.open = false;
    clearInterval(this._ping);
    if (this.closing) {
      this._emit("closed", { code: ev.code, reason: ev.reason });
      return;
    }
    if (this.lostAt === null) {
      this.lostAt = performance.now();
      this._emit("lost", { code: ev.code, reason: ev.reason });
    }
    const wait = BACKOFF_MS[Math.min(this.attempt, BACKOFF_MS.length - 1)];
    this.attempt += 1;
    setTimeout(() => { if (!this.closing) this.connect(); }, wait);
  }

  sendJson(obj) {
    if (!this.open || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(obj));
    return true;
  }

  /** IMU samples [[t_ms, ax, ay, az, gx, gy, gz], ...]: sent now, or kept until the socket is back. */
  sendImu(samples) {
    if (!samples.length) return;
    if (!this.open) {
      this.imuBacklog.push(...samples);
      const extra = this.imuBacklog.length - IMU_BACKLOG_MAX;
      if (extra > 0) this.imuBacklog.splice(0, extra); // oldest first
      return;
    }
    this._sendImuBatches(samples);
  }

  _sendImuBatches(samples) {
    const n = Math.max(1, this.limits.max_imu_batch | 0);
    for (let i = 0; i < samples.length; i += n) {
      this.sendJson({ type: "imu", samples: samples.slice(i, i + n) });
    }
  }

  _flushBacklog() {
    const backlog = this.imuBacklog;
    this.imuBacklog = [];
    if (backlog.length) this._sendImuBatches(backlog);
  }

  /** One JPEG camera frame; skipped (not queued) while the socket is down or backed up. */
  sendFrame(tMs, width, height, jpeg) {
    if (!this.open || this.ws.readyState !== WebSocket.OPEN || this.ws.bufferedAmount > FRAME_BUFFER_MAX_BYTES) {
      this.framesSkipped += 1;
      return false;
    }
    this.ws.send(frameMessage(tMs, width, height, jpeg));
    this.framesSent += 1;
    return true;
  }

  control(action) {
    return this.sendJson({ type: "control", action });
  }

  /** Close on purpose: no reconnection, the session ends. */
  close() {
    this.closing = true;
    clearInterval(this._ping);
    if (this.ws && this.ws.readyState <= WebSocket.OPEN) this.ws.close(1000, "stop");
  }
}

/** The WebSocket URL of the server that served this page. */
export function socketUrl(loc = window.location) {
  const scheme = loc.protocol === "https:" ? "wss:" : "ws:";
  return `${scheme}//${loc.host}/ws`;
}
