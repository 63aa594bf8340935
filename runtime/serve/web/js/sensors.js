// The IMU at the highest rate the phone gives, converted to the protocol's axes and units
// (see protocol.js) and handed on in batches.
//
// Chrome's Generic Sensor API (Accelerometer + Gyroscope, referenceFrame "device") is used where
// it exists and delivers; otherwise DeviceMotionEvent (Safari, Firefox, older Chrome). Both use
// the performance.now() clock for their timestamps, as the camera frames do.

import { t } from "./i18n.js";
import { motionSample, sensorSample } from "./protocol.js";

const WANT_HZ = 60; // [Hz] asked for: the most Chrome gives motion sensors (more only warns)
const BATCH_MS = 50; // [ms] one IMU message every this long (welcome.limits.imu_batch_ms)
const FIRST_READING_MS = 1500; // [ms] a source that gives nothing by then is given up

/** Ask for motion-sensor permission; must run inside a tap (iOS). Resolves to "granted" or a reason. */
export async function requestMotionPermission() {
  const DME = window.DeviceMotionEvent;
  if (DME && typeof DME.requestPermission === "function") {
    try {
      return await DME.requestPermission(); // "granted" | "denied"
    } catch (err) {
      return `error: ${err.message}`;
    }
  }
  return "granted"; // no prompt on this browser (Chrome asks per sensor, below)
}

export class Imu {
  /** @param {(samples: number[][]) => void} onBatch */
  constructor(onBatch, batchMs = BATCH_MS) {
    this.onBatch = onBatch;
    this.batchMs = batchMs;
    this.batch = [];
    this.source = "none";
    this.count = 0;
    this.firstT = null;
    this.lastT = null;
    this.paused = false;
    this._timer = null;
    this._stopFns = [];
  }

  /** Start; resolves to the source used ("generic-sensor" | "devicemotion"), or throws. */
  async start() {
    this._timer = setInterval(() => this.flush(), this.batchMs);
    if (await this._tryGenericSensor()) return this.source;
    if (await this._tryDeviceMotion()) return this.source;
    this.stop();
    throw new Error(t("why.no_motion"));
  }

  _push(sample) {
    if (!sample || this.paused) return;
    if (this.lastT !== null && sample[0] <= this.lastT) return; // same reading twice
    this.lastT = sample[0];
    if (this.firstT === null) this.firstT = sample[0];
    this.count += 1;
    this.batch.push(sample);
  }

  flush() {
    if (!this.batch.length) return;
    const out = this.batch;
    this.batch = [];
    this.onBatch(out);
  }

  /** Samples per second since the start. */
  rateHz() {
    return this.count > 1 ? (1000 * (this.count - 1)) / (this.lastT - this.firstT) : 0;
  }

  async _tryGenericSensor() {
    if (!("Accelerometer" in window && "Gyroscope" in window)) return false;
    try {
      const opts = { frequency: WANT_HZ, referenceFrame: "device" };
      const acc = new window.Accelerometer(opts);
      const gyro = new window.Gyroscope(opts);
      let gyroSeen = false;
      gyro.addEventListener("reading", () => { gyroSeen = true; });
      acc.addEventListener("reading", () => {
        if (gyroSeen) this._push(sensorSample(acc.timestamp, acc, gyro));
      });
      const failed = new Promise((resolve) => {
        acc.addEventListener("error", resolve);
        gyro.addEventListener("error", resolve);
      });
      acc.start();
      gyro.start();
      this._stopFns.push(() => { acc.stop(); gyro.stop(); });
      this.source = "generic-sensor";
      if (await this._firstReading(failed)) return true;
    } catch (err) {
      // SecurityError / ReferenceError: not allowed or not supported here; DeviceMotion next
    }
    this._stopAll();
    return false;
  }

  async _tryDeviceMotion() {
    if (!("DeviceMotionEvent" in window)) return false;
    const sign = isIos() ? -1 : 1; // iOS reports gravity with the opposite sign
    const handler = (ev) => this._push(motionSample(ev, sign));
    window.addEventListener("devicemotion", handler);
    this._stopFns.push(() => window.removeEventListener("devicemotion", handler));
    this.source = "devicemotion";
    if (await this._firstReading(new Promise(() => {}))) return true;
    this._stopAll();
    return false;
  }

  async _firstReading(failed) {
    const start = this.count;
    const got = new Promise((resolve) => {
      const t0 = performance.now();
      const poll = setInterval(() => {
        if (this.count > start) { clearInterval(poll); resolve(true); }
        else if (performance.now() - t0 > FIRST_READING_MS) { clearInterval(poll); resolve(false); }
      }, 50);
    });
    return Promise.race([got, failed.then(() => false)]);
  }

  _stopAll() {
    this._stopFns.forEach((f) => f());
    this._stopFns = [];
    this.source = "none";
  }

  stop() {
    this.flush();
    clearInterval(this._timer);
    const used = this.source;
    this._stopAll();
    this.source = used; // what it was, for the staff view
  }
}

export function isIos() {
  return /iP(hone|ad|od)/.test(navigator.userAgent) ||
    (navigator.platform === "MacIntel" && navigator.maxTouchPoints > 1);
}

/**
 * The phone's barometer, where the browser gives web pages one: a Generic Sensor API pressure
 * sensor (`PressureSensor` or `Barometer`, readings in hPa; no shipping browser has one so far).
 * Readings go to onReading([t_ms, hpa]) on the performance.now() clock, as the IMU's. start()
 * resolves to true when readings come, false otherwise (the walk goes on without it: the floor is
 * confirmed by a marker read there).
 */
export class Barometer {
  constructor(onReading) {
    this.onReading = onReading;
    this.count = 0;
    this._stop = null;
  }

  static available() {
    return typeof window.PressureSensor === "function" || typeof window.Barometer === "function";
  }

  async start() {
    const Ctor = window.PressureSensor || window.Barometer;
    if (typeof Ctor !== "function") return false;
    try {
      const s = new Ctor({ frequency: 10 });
      const failed = new Promise((resolve) => s.addEventListener("error", () => resolve(false)));
      const first = new Promise((resolve) => {
        s.addEventListener("reading", () => {
          const hpa = s.pressure;
          if (Number.isFinite(hpa) && hpa >= 300 && hpa <= 1100) {
            this.count += 1;
            this.onReading([s.timestamp, hpa]);
            resolve(true);
          }
        });
      });
      s.start();
      this._stop = () => s.stop();
      const ok = await Promise.race([first, failed, new Promise((r) => setTimeout(() => r(false), FIRST_READING_MS))]);
      if (!ok) this.stop();
      return ok;
    } catch (err) {
      return false; // not allowed or not supported here
    }
  }

  stop() {
    if (this._stop) this._stop();
    this._stop = null;
  }
}
