// What the visitor hears, feels and reads for each server message: guidance events, state,
// "where am I" answers, errors, and the connection's own news.

import { announce, formatMetres, setText, $ } from "./ui.js";

export const PHRASES = {
  lost: "Connection lost, stand still.",
  back: "Connection back.",
  expired: "Connection back, but the walk could not be resumed. Choose your destination again.",
  paused: "Guidance paused. Tap Resume guidance to go on.",
  resumed: "Guidance resumed.",
  stopped: "Guidance stopped.",
  noRepeat: "There is no instruction to repeat yet.",
};

export class Guide {
  constructor({ speaker, haptics, earcons, staff }) {
    this.speaker = speaker;
    this.haptics = haptics;
    this.earcons = earcons;
    this.staff = staff;
    this.last = null; // the last spoken instruction {text, priority}
    this.live = true; // false while the connection is down: nothing is guided from stale state
    this.onArrival = null;
  }

  /** Tell the visitor something: screen text, live region, voice, earcon, vibration. */
  tell(text, priority, { earcon = null, haptic = null, remember = true, guidance = false } = {}) {
    if (earcon) this.earcons.play(earcon);
    if (haptic) this.haptics.play(haptic);
    if (!text) return;
    const lang = guidance ? this.speaker.lang : undefined; // the server's sentences: the session's language
    setText("instruction", text);
    $("instruction").lang = lang || "en";
    $("instruction").classList.remove("stale");
    announce(text, priority === "high", lang);
    this.speaker.say(text, priority, lang);
    if (remember) this.last = { text, priority, guidance };
  }

  event(msg) {
    if (this.staff) this.staff.log(`${fmtT(msg.t_s)} ${msg.kind}: ${msg.text || "(haptic)"}`);
    if (!this.live) return; // a message from before the drop, arriving late: not acted upon
    if (msg.kind === "tape_lost") this.haptics.stopLoop();
    this.tell(msg.text, msg.priority || "normal", { earcon: msg.earcon, haptic: msg.haptic, guidance: true });
    if (msg.distance_left_m !== undefined && msg.distance_left_m !== null) {
      setText("st-distance", formatMetres(msg.distance_left_m));
    }
    if (msg.kind === "arrival" && this.onArrival) this.onArrival(msg);
  }

  state(msg) {
    if (this.staff) this.staff.state(msg);
    if (!this.live) return;
    setText("st-tape", msg.tape_visible ? "seen" : "not seen");
    if (!msg.tape_visible) this.haptics.stopLoop();
    setText("st-distance", formatMetres(msg.distance_left_m));
    if ("level" in msg) setText("st-level", msg.level_name || "not confirmed yet");
  }

  where(msg) {
    if (this.staff) this.staff.log(`where: ${msg.text}`);
    this.tell(msg.text, "high", { earcon: "info", remember: false, guidance: true });
  }

  error(msg) {
    if (this.staff) this.staff.log(`error ${msg.code}: ${msg.message}`);
    if (msg.fatal) this.tell(msg.message, "high", { earcon: "alert", remember: false });
  }

  repeat() {
    if (!this.last) {
      this.tell(PHRASES.noRepeat, "high", { remember: false });
      return;
    }
    this.tell(this.last.text, "high", { remember: false, guidance: this.last.guidance });
  }

  /** The socket dropped: stop everything that came from the old state, say so. */
  lost() {
    this.live = false;
    clearTimeout(this._barTimer);
    this.haptics.stopLoop();
    this.speaker.clear();
    $("instruction").classList.add("stale");
    setText("st-conn", "lost, reconnecting");
    setText("st-tape", "unknown while disconnected");
    this._sayConnection(PHRASES.lost, "alert");
  }

  back() {
    this.live = true;
    setText("st-conn", "connected");
    this._sayConnection(PHRASES.back, "info");
    clearTimeout(this._barTimer);
    this._barTimer = setTimeout(() => { if (this.live) $("connection-status").hidden = true; }, 5000);
  }

  _sayConnection(text, earcon) {
    this.earcons.play(earcon);
    announce(text, true);
    this.speaker.say(text, "high");
    const bar = $("connection-status");
    bar.hidden = false;
    bar.textContent = text;
    if (this.staff) this.staff.log(text);
  }
}

function fmtT(t) {
  return Number.isFinite(t) ? `${t.toFixed(1)} s` : "";
}
