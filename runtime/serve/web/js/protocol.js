// Wire format of runtime/serve/PROTOCOL.md (protocol 1), as pure functions: no DOM, no sockets.
//
// Units and axes. The server wants Android device axes (x to the right of the screen, y to its
// top, z out of the screen), accelerometer in m/s^2 *with* gravity, gyroscope in rad/s, and the
// client's own clock in milliseconds (performance.now(), which is also the clock of
// Event.timeStamp and Sensor.timestamp).
//  - DeviceMotionEvent: accelerationIncludingGravity is already in those axes and m/s^2 (a flat
//    phone, screen up, reads z = +9.81 in Chrome; iOS Safari reports the opposite sign, so it is
//    negated there); rotationRate is in deg/s, and every browser (Chrome, Firefox, Safari)
//    gives alpha about x, beta about y, gamma about z (the spec was changed to say so,
//    w3c/deviceorientation#43; the end-to-end test checks it in Chromium), so
//    gx = alpha, gy = beta, gz = gamma, each times pi/180.
//  - Generic Sensor API (Accelerometer, Gyroscope with referenceFrame "device"): the same axes,
//    m/s^2 with gravity and rad/s: copied as they are.

export const PROTOCOL_VERSION = 1;
export const FRAME_MAGIC = [0x41, 0x52, 0x46, 0x31]; // "ARF1"
export const FRAME_HEADER_BYTES = 16; // magic 4 + float64 t_ms 8 + uint16 w 2 + uint16 h 2

const DEG = Math.PI / 180;

/** One IMU sample [t_ms, ax, ay, az, gx, gy, gz] from a DeviceMotionEvent, or null. */
export function motionSample(ev, accelSign = 1) {
  const a = ev.accelerationIncludingGravity;
  const r = ev.rotationRate;
  if (!a || !r) return null;
  const v = [a.x, a.y, a.z, r.alpha, r.beta, r.gamma];
  if (v.some((x) => x === null || x === undefined || !Number.isFinite(x))) return null;
  return [ev.timeStamp, accelSign * a.x, accelSign * a.y, accelSign * a.z,
          r.alpha * DEG, r.beta * DEG, r.gamma * DEG];
}

/** One IMU sample from Generic Sensor readings (m/s^2 with gravity, rad/s), or null. */
export function sensorSample(tMs, acc, gyro) {
  const v = [acc.x, acc.y, acc.z, gyro.x, gyro.y, gyro.z];
  if (v.some((x) => x === null || x === undefined || !Number.isFinite(x))) return null;
  return [tMs, ...v];
}

/** The binary camera-frame message: header then the JPEG bytes (an ArrayBuffer). */
export function frameMessage(tMs, width, height, jpeg) {
  const out = new Uint8Array(FRAME_HEADER_BYTES + jpeg.byteLength);
  const view = new DataView(out.buffer);
  FRAME_MAGIC.forEach((b, i) => view.setUint8(i, b));
  view.setFloat64(4, tMs, true);
  view.setUint16(12, width, true);
  view.setUint16(14, height, true);
  out.set(new Uint8Array(jpeg), FRAME_HEADER_BYTES);
  return out.buffer;
}

/** The hello message. */
export function helloMessage({ venue, destination, start, orientation, camera, lang, resume, profile }) {
  return {
    ...(profile ? { profile } : {}), // the route needs (a venue with floors)
    type: "hello",
    protocol: PROTOCOL_VERSION,
    venue,
    destination: destination || null,
    start: start || null,
    device: { model: deviceModel(), platform: platformName(), user_agent: navigator.userAgent.slice(0, 200) },
    orientation,
    camera: camera || { ...FRAME_SIZE, fov_deg: null },
    t_ms: performance.now(),
    t0_ms: null,
    lang: lang || navigator.language || null,
    resume: resume || null,
  };
}

/** The frame size the runtime works at (4:3, the long side along device x). */
export const FRAME_SIZE = { width: 192, height: 144 };

function platformName() {
  const ua = navigator.userAgent;
  if (/Android/.test(ua)) return "android";
  if (/iP(hone|ad|od)/.test(ua) || (navigator.platform === "MacIntel" && navigator.maxTouchPoints > 1)) return "ios";
  return (navigator.platform || "unknown").slice(0, 200);
}

function deviceModel() {
  const m = /\(([^)]*)\)/.exec(navigator.userAgent);
  const model = m ? m[1].split(";").map((s) => s.trim()).filter(Boolean).pop() : "unknown";
  return model.slice(0, 200);
}

/** Screen orientation as the protocol names it (screen.orientation.type). */
export function screenOrientation() {
  const type = (screen.orientation && screen.orientation.type) || "";
  if (type.startsWith("portrait-primary")) return "portrait";
  if (["portrait-secondary", "landscape-primary", "landscape-secondary"].includes(type)) return type;
  const angle = typeof window.orientation === "number" ? window.orientation : 0; // old iOS
  return { 0: "portrait", 180: "portrait-secondary", 90: "landscape-primary", "-90": "landscape-secondary" }[angle] || "portrait";
}
