// Vibration with navigator.vibrate and earcons with WebAudio.
//
// The runtime's patterns (runtime/guidance/haptics.py) arrive with each event as
// haptic.pattern_ms, in navigator.vibrate's on/off order, with haptic.repeat the index to loop
// from (-1: once). The looped one is "on_tape", while the camera sees the tape (the paper's
// continuous buzz): the page re-issues a few seconds of it until the tape is lost (a
// "tape_lost" or "off_tape" event, or a state without the tape); a one-shot pattern (turn,
// arrival, attention) cuts in and the loop goes on after it, as the runtime means it. Earcons are the runtime's (runtime/guidance/earcons.py): 90 ms sine tones with 10 ms
// fades, played before the spoken text.

export const EARCONS = {
  info: [880],
  turn: [660, 990],
  alert: [990, 660],
  arrive: [660, 880, 1320],
};
const TONE_S = 0.09;
const FADE_S = 0.01;
const GAIN = 0.35;
const LOOP_CHUNK_MS = 4000; // [ms] of on-tape buzz asked for at a time

export class Haptics {
  constructor() {
    this.available = typeof navigator.vibrate === "function";
    this.enabled = true;
    this.looping = null; // the on-tape pattern while the tape is seen
    this._loopTimer = null;
    this._resumeTimer = null;
  }

  /** A haptic from an event: {name, pattern_ms, repeat?}. */
  play(haptic) {
    if (!haptic || !haptic.pattern_ms || !haptic.pattern_ms.length) return;
    const repeat = Number.isInteger(haptic.repeat) ? haptic.repeat : (haptic.name === "on_tape" ? 0 : -1);
    if (repeat >= 0 && repeat < haptic.pattern_ms.length) {
      const tail = haptic.pattern_ms.slice(repeat);
      this.looping = repeat % 2 ? [0, ...tail] : tail; // navigator.vibrate starts with "on"
      this._loop();
      return;
    }
    if (haptic.name === "off_tape") this.stopLoop();
    this._once(haptic.pattern_ms);
  }

  _vibrate(pattern) {
    if (!this.available || !this.enabled) return;
    navigator.vibrate(pattern);
  }

  _once(pattern) {
    clearTimeout(this._loopTimer);
    clearTimeout(this._resumeTimer);
    this._vibrate(pattern);
    if (this.looping) {
      const ms = pattern.reduce((a, b) => a + b, 0) + 200;
      this._resumeTimer = setTimeout(() => this._loop(), ms);
    }
  }

  _loop() {
    clearTimeout(this._loopTimer);
    if (!this.looping) return;
    const one = this.looping;
    const period = one.reduce((a, b) => a + b, 0) || 150;
    const times = Math.max(1, Math.floor(LOOP_CHUNK_MS / period));
    this._vibrate(Array.from({ length: times }, () => one).flat());
    this._loopTimer = setTimeout(() => this._loop(), times * period);
  }

  /** The tape is no longer seen (or guidance stopped): end the continuous buzz. */
  stopLoop() {
    const was = this.looping;
    this.looping = null;
    clearTimeout(this._loopTimer);
    clearTimeout(this._resumeTimer);
    if (was) this._vibrate(0);
  }
}

export class Earcons {
  constructor() {
    this.ctx = null;
    this.enabled = true;
  }

  /** Create the AudioContext; call from a tap (autoplay rules). */
  unlock() {
    const AC = window.AudioContext || window.webkitAudioContext;
    if (!AC) return false;
    if (!this.ctx) this.ctx = new AC();
    if (this.ctx.state === "suspended") this.ctx.resume();
    return true;
  }

  play(name) {
    const freqs = EARCONS[name];
    if (!freqs || !this.ctx || !this.enabled) return;
    let t = this.ctx.currentTime + 0.01;
    for (const f of freqs) {
      const osc = this.ctx.createOscillator();
      const gain = this.ctx.createGain();
      osc.frequency.value = f;
      gain.gain.setValueAtTime(0, t);
      gain.gain.linearRampToValueAtTime(GAIN, t + FADE_S);
      gain.gain.setValueAtTime(GAIN, t + TONE_S - FADE_S);
      gain.gain.linearRampToValueAtTime(0, t + TONE_S);
      osc.connect(gain).connect(this.ctx.destination);
      osc.start(t);
      osc.stop(t + TONE_S);
      t += TONE_S;
    }
  }
}
