// What the visitor hears, feels and reads for each server message: guidance events, state,
// "where am I" answers, errors, and the connection's own news.

import { pageLang, setMsg, t } from "./i18n.js";
import { announce, formatMetres, setText, $ } from "./ui.js";

/** What the page says by itself, in the page's language (the catalogues' "say.*" messages). */
export const PHRASES = {
  get lost() { return t("say.lost"); },
  get back() { return t("say.back"); },
  get expired() { return t("say.expired"); },
  get paused() { return t("say.paused"); },
  get resumed() { return t("say.resumed"); },
  get stopped() { return t("say.stopped"); },
  get noRepeat() { return t("say.no_repeat"); },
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
    $("instruction").lang = lang || pageLang();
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
    setMsg($("st-tape"), msg.tape_visible ? "walk.tape_seen" : "walk.tape_not_seen");
    if (!msg.tape_visible) this.haptics.stopLoop();
    setText("st-distance", formatMetres(msg.distance_left_m));
    if ("level" in msg) {
      if (msg.level_name) setText("st-level", msg.level_name);
      else setMsg($("st-level"), "walk.floor_not_confirmed");
    }
  }

  where(msg) {
    if (this.staff) this.staff.log(`where: ${msg.text}`);
    this.tell(msg.text, "high", { earcon: "info", remember: false, guidance: true });
  }

  error(msg) {
    if (this.staff) this.staff.log(`error ${msg.code}: ${msg.message}`);
    // (the server says it in the session's language, the page's own once the welcome has come)
    if (msg.fatal) this.tell(msg.message, "high", { earcon: "alert", remember: false, guidance: true });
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
    setMsg($("st-conn"), "walk.reconnecting");
    setMsg($("st-tape"), "walk.tape_disconnected");
    this._sayConnection(PHRASES.lost, "alert");
  }

  back() {
    this.live = true;
    setMsg($("st-conn"), "walk.connected");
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
