// Spoken guidance with speechSynthesis: one queue, three priorities.
//
// "high" (turns, arrival, off the tape, warnings, connection lost) interrupts anything lower
// that is being spoken and goes to the front of the queue; it never cuts another "high" message.
// "normal" waits its turn; "low" (POI texts, progress) waits too and is dropped when it has
// waited longer than LOW_STALE_MS: a description of a place already passed is noise.
// Browsers do not always fire "end" (no voice installed, a backgrounded tab), so each utterance
// also has a watchdog from its length: the queue never stalls.

const RANK = { high: 3, normal: 2, low: 1 };
const LOW_STALE_MS = 15000;
const MS_PER_CHAR = 75; // [ms] slow speech, for the watchdog only
const WATCHDOG_EXTRA_MS = 1500;

// Each utterance is spoken in its own language: the guidance (events, "where am I") in the session's
// (welcome.venue.language), the page's own sentences in the page's (i18n.js pageLang(): the same
// once the welcome has come).
import { pageLang } from "./i18n.js";

export class Speaker {
  constructor(lang = pageLang()) {
    this.lang = lang; // the guidance's language
    this.enabled = true;
    this.queue = [];
    this.current = null;
    this.available = "speechSynthesis" in window && "SpeechSynthesisUtterance" in window;
    this._watchdog = null;
  }

  setLang(lang) {
    this.lang = lang || pageLang();
  }

  /** Queue text with a priority ("high" | "normal" | "low"), spoken in ``lang`` (default: the page's). */
  say(text, priority = "normal", lang = undefined) {
    if (!text) return;
    const item = { text, rank: RANK[priority] || RANK.normal, at: performance.now(), lang: lang || pageLang() };
    if (!this.available || !this.enabled) return;
    if (item.rank === RANK.high && this.current && this.current.rank < RANK.high) {
      this._interrupt();
    }
    const i = this.queue.findIndex((q) => q.rank < item.rank);
    if (i < 0) this.queue.push(item); else this.queue.splice(i, 0, item);
    this._next();
  }

  /** Stop speaking and forget the queue (pause, stop, connection lost). */
  clear() {
    this.queue = [];
    if (this.current) this._interrupt();
  }

  _interrupt() {
    this.current = null;
    clearTimeout(this._watchdog);
    window.speechSynthesis.cancel();
  }

  _next() {
    if (this.current) return;
    const now = performance.now();
    this.queue = this.queue.filter((q) => q.rank > RANK.low || now - q.at < LOW_STALE_MS);
    const item = this.queue.shift();
    if (!item) return;
    this.current = item;
    const u = new SpeechSynthesisUtterance(item.text);
    u.lang = item.lang;
    const voice = pickVoice(item.lang);
    if (voice) u.voice = voice;
    const done = () => {
      if (this.current !== item) return;
      clearTimeout(this._watchdog);
      this.current = null;
      this._next();
    };
    u.onend = done;
    u.onerror = done;
    this._watchdog = setTimeout(done, WATCHDOG_EXTRA_MS + MS_PER_CHAR * item.text.length);
    window.speechSynthesis.speak(u);
  }
}

function pickVoice(lang) {
  const voices = window.speechSynthesis.getVoices ? window.speechSynthesis.getVoices() : [];
  const base = lang.toLowerCase().split("-")[0];
  return voices.find((v) => v.lang.toLowerCase() === lang.toLowerCase()) ||
    voices.find((v) => v.lang.toLowerCase().split(/[-_]/)[0] === base) || null;
}
