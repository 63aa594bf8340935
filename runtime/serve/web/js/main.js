// The page's flow: start (one tap: sound, motion permission, camera permission) -> destination
// (from the URL or a tap) -> recording consent when the server records -> walk -> end.
//
// URL: /v/<venue-id>?from=<place>&to=<destination>&needs=<profile>&staff=1 (needs: a venue with
// floors, the route needs: shortest, avoid-stairs, avoid-escalators, lift-only). The page keeps a read-only summary of
// itself in window.arianna (counts, sources, times) for staff and for the end-to-end test.

import { Camera } from "./camera.js";
import { Connection, socketUrl } from "./connection.js";
import { Guide, PHRASES } from "./guide.js";
import { Earcons, Haptics } from "./haptics.js";
import { FRAME_SIZE, screenOrientation } from "./protocol.js";
import { Barometer, Imu, requestMotionPermission } from "./sensors.js";
import { Speaker } from "./speech.js";
import { StaffView } from "./staff.js";
import { $, addNote, announce, renderDestinations, renderNeeds, setText, showScreen } from "./ui.js";

const params = new URLSearchParams(window.location.search);
const app = {
  venueId: decodeURIComponent(window.location.pathname.split("/").filter(Boolean).pop() || ""),
  from: params.get("from"),
  to: params.get("to"),
  staff: params.get("staff") === "1",
  needs: params.get("needs") || "shortest", // the route needs (a venue with floors)
  venue: null, // {id, name, language, destinations, places}
  destination: null,
  conn: null,
  camera: null,
  imu: null,
  barometer: null,
  wakeLock: null,
  paused: false,
  streaming: false,
};
const speaker = new Speaker("en");
const haptics = new Haptics();
const earcons = new Earcons();
const staff = app.staff ? new StaffView() : null;
const guide = new Guide({ speaker, haptics, earcons, staff });
window.arianna = { app, speaker, haptics, guide, staff };

async function loadVenue() {
  const resp = await fetch(`/api/venues/${encodeURIComponent(app.venueId)}`);
  if (!resp.ok) throw new Error(`the venue "${app.venueId}" is not served here (HTTP ${resp.status})`);
  setVenue(await resp.json());
}

function setVenue(v) {
  app.venue = v;
  speaker.setLang(v.language || "en"); // the guidance's language (the session's); the page itself is English
  $("venue-name").lang = v.language || "en";
  $("dest-list").lang = v.language || "en";
  setText("venue-name", v.name);
  document.title = `ARIANNA guide: ${v.name}`;
  const profiles = v.profiles || [];
  if (profiles.length && !profiles.some((p) => p.id === app.needs)) app.needs = profiles[0].id;
  renderNeeds(profiles, app.needs, (id) => { app.needs = id; });
  $("st-level-label").hidden = !v.levels;
  $("st-level").hidden = !v.levels;
  const place = app.from && (v.places || []).find((p) => p.id === app.from);
  if (place) {
    $("start-place").hidden = false;
    setText("start-place", `You are at: ${place.name}.`);
  }
}

function say(text, priority = "high") {
  text = text.replace(/\s+/g, " ").trim();
  announce(text, priority === "high");
  speaker.say(text, priority);
}

// ---- start: the one tap that unlocks sound, motion and camera -------------------------------

async function onStart() {
  const btn = $("btn-start");
  btn.disabled = true;
  speaker.enabled = $("opt-voice").checked;
  earcons.unlock();
  say("To guide you, this page needs the camera, pointed at the floor, and the motion sensors. " +
      "Your phone will now ask for permission.");
  try {
    const motion = await requestMotionPermission();
    if (motion !== "granted") throw new Error("motion sensors were not allowed. Allow Motion and Orientation access for this site in the browser settings, then tap Start again");
    await checkCamera();
    noteMissingFeatures();
    chooseOrStart();
  } catch (err) {
    const text = `Cannot start: ${err.message}.`;
    $("start-error").hidden = false;
    setText("start-error", text);
    say(text);
    btn.disabled = false;
  }
}

/** Ask for the camera once (the permission prompt), then close it until the walk starts. */
async function checkCamera() {
  if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
    throw new Error("this browser gives no camera to web pages. Open the page over https, in Chrome or Safari");
  }
  try {
    const s = await navigator.mediaDevices.getUserMedia({ video: { facingMode: { ideal: "environment" } }, audio: false });
    s.getTracks().forEach((t) => t.stop());
  } catch (err) {
    const why = err.name === "NotAllowedError" ? "the camera was not allowed. Allow the camera for this site in the browser settings, then tap Start again"
      : `the camera could not be opened (${err.name})`;
    throw new Error(why);
  }
}

function noteMissingFeatures() {
  const notes = [];
  if (!haptics.available) notes.push(["vibrate", "This phone's browser cannot vibrate (iPhones cannot from a web page): you will hear every instruction, but you will not feel the tape."]);
  if (!("wakeLock" in navigator)) notes.push(["wakelock", "This browser cannot keep the screen on: turn off auto-lock in the phone's settings, or guidance stops when the screen turns off."]);
  if (!speaker.available) notes.push(["speech", "This browser cannot speak: your screen reader will read the guidance."]);
  if (app.venue && app.venue.levels && !Barometer.available()) {
    notes.push(["barometer", "This browser gives web pages no barometer: after a lift or stairs, the floor is confirmed when the camera reads a marker on the floor there."]);
  }
  for (const [key, text] of notes) if (addNote(key, text)) say(text, "normal");
}

function chooseOrStart() {
  const dest = app.to && app.venue.destinations.find((d) => d.id === app.to);
  if (dest) pickDestination(dest);
  else showDestinations();
}

function showDestinations() {
  renderDestinations(app.venue.destinations, app.destination && app.destination.id, pickDestination);
  $("btn-dest-back").hidden = !app.streaming;
  showScreen("destination");
}

function pickDestination(dest) {
  app.destination = dest;
  $("dest-error").hidden = true;
  setText("walk-title", `Guiding you to ${dest.name}`);
  if (app.conn && app.conn.open) {
    app.conn.sendJson({ type: "destination", id: dest.id, ...(app.venue.levels ? { profile: app.needs } : {}) });
    if (app.streaming) showScreen("walk");
    else app.awaiting = dest.id; // the walk starts once the server has it (state), or no_route says why not
    return;
  }
  connect();
}

/** No route meets the route needs: said plainly, and the choice of needs and destinations shown again. */
function onNoRoute(msg) {
  renderDestinations(app.venue.destinations, app.streaming ? (app.walkingTo && app.walkingTo.id) : null, pickDestination);
  $("btn-dest-back").hidden = !app.streaming;
  showScreen("destination");
  $("dest-error").hidden = false;
  setText("dest-error", msg.message);
  speaker.say(msg.message, "high", speaker.lang);
  app.awaiting = null;
  app.destination = app.streaming ? app.walkingTo : null;
  if (app.destination) setText("walk-title", `Guiding you to ${app.destination.name}`);
}

/** The server's state: a destination chosen after "no route" has started its walk. */
function onState(msg) {
  if (app.awaiting && msg.destination === app.awaiting) {
    app.awaiting = null;
    startOrConsent();
  }
  if (app.streaming && msg.destination && (!app.walkingTo || app.walkingTo.id !== msg.destination)) {
    app.walkingTo = app.venue.destinations.find((d) => d.id === msg.destination) || app.walkingTo;
  }
}

// ---- the session ------------------------------------------------------------------------------

function connect() {
  const conn = new Connection(socketUrl(), {
    venue: app.venueId,
    destination: app.destination.id,
    start: app.from,
    ...(app.venue && app.venue.levels ? { profile: app.needs } : {}),
    orientation: screenOrientation(),
    camera: { ...FRAME_SIZE, fov_deg: null },
    lang: null,
  });
  app.conn = conn;
  window.arianna.conn = conn;
  conn.addEventListener("welcome", (e) => onWelcome(e.detail));
  conn.addEventListener("event", (e) => guide.event(e.detail));
  conn.addEventListener("state", (e) => { onState(e.detail); guide.state(e.detail); });
  conn.addEventListener("where", (e) => guide.where(e.detail));
  conn.addEventListener("error", (e) => onServerError(e.detail));
  conn.addEventListener("lost", () => guide.lost());
  conn.addEventListener("back", () => guide.back());
  conn.addEventListener("expired", () => onExpired());
  conn.addEventListener("bye", (e) => onBye(e.detail));
  conn.connect();
}

function onWelcome(msg) {
  if (msg.venue) setVenue(msg.venue);
  if (staff && msg.camera) staff.setCamera(msg.camera);
  if (msg.resumed || app.streaming) return; // a resume: the walk goes on
  setText("st-conn", "connected");
  app.welcomed = true;
  app.recording = !!msg.recording;
  // no walk started (no route meets the route needs): the error that follows says why
  if (!msg.destination && app.venue && app.venue.levels) return;
  startOrConsent();
}

function startOrConsent() {
  if (app.recording) {
    showScreen("consent");
    say(`${$("consent-title").textContent}. ${$("consent-text").textContent}`, "normal");
  } else {
    startWalk();
  }
}

function onServerError(msg) {
  if (msg.code === "no_route") {
    if (staff) staff.log(`error no_route: ${msg.message}`);
    onNoRoute(msg);
    return;
  }
  guide.error(msg);
  if (!msg.fatal) return;
  endSession("Guidance stopped", msg.message);
}

function onBye(msg) {
  if (msg.reason === "stop") return; // we asked for it
  const text = msg.reason === "replaced" ? "This walk goes on in another page or tab; this one has stopped."
    : "The venue's guide server has stopped. Ask the staff.";
  endSession("Guidance stopped", text);
}

function onExpired() {
  say(PHRASES.expired);
  stopStreaming();
  app.conn.close();
  app.conn = null;
  guide.live = true;
  showDestinations();
}

/**
 * Camera first, then the IMU, then frames: the walk's first item is the first frame, and IMU
 * samples from before it are not sent (the walk time starts with both streams running).
 */
async function startWalk() {
  showScreen("walk");
  app.streaming = true;
  app.walkingTo = app.destination;
  guide.onArrival = (ev) => onArrival(ev);
  keepAwake();
  try {
    app.camera = new Camera($("camera"));
    window.arianna.camera = app.camera;
    await app.camera.open();
    app.imu = new Imu((batch) => sendImu(batch), app.conn.limits.imu_batch_ms || 50);
    window.arianna.imu = app.imu;
    const source = await app.imu.start();
    if (staff) staff.log(`IMU from ${source}; camera ${app.camera.settings.width}x${app.camera.settings.height}`);
    if (app.venue.levels && Barometer.available()) { // readings wait for the IMU they go with (releaseImu)
      app.barometer = new Barometer((r) => { if (pressureHeld.length < 200) pressureHeld.push(r); });
      const ok = await app.barometer.start();
      if (!ok && addNote("barometer", "This phone's barometer gives no readings to this page: after a lift or stairs, the floor is confirmed when the camera reads a marker on the floor there.")) {
        say("The barometer gives no readings: the floor is confirmed by the floor markers.", "normal");
      }
    }
    app.camera.onIdle = releaseImu;
    const limits = { ...app.conn.limits, frame_width: FRAME_SIZE.width, frame_height: FRAME_SIZE.height };
    app.camera.start(limits, (t, w, h, jpeg, canvas) => {
      if (app.conn && app.conn.sendFrame(t, w, h, jpeg) && staff) staff.frame(canvas);
    });
  } catch (err) {
    endSession("Cannot guide", `The sensors could not be started: ${err.message}. ${RETRY_HINT}`, undefined, { retry: true });
  }
}

const RETRY_HINT = "Tap Try again to start them again. If that fails too, this phone's browser does not give " +
  "its camera or motion sensors to web pages: try Chrome or Safari, or ask the staff.";

/**
 * "Try again" after the sensors failed: from this tap (iOS asks for motion permission only from
 * one), the permissions and the camera are checked again, then a new session to the same
 * destination starts the walk (its sensors are started anew in startWalk).
 */
async function onRetry() {
  const btn = $("btn-retry");
  btn.disabled = true;
  $("btn-again").disabled = true;
  say("Trying again to start the camera and the motion sensors.");
  try {
    const motion = await requestMotionPermission();
    if (motion !== "granted") throw new Error("motion sensors were not allowed. Allow Motion and Orientation access for this site in the browser settings");
    await checkCamera();
    connect(); // welcome -> startWalk (or the recording consent), which shows the walk screen
  } catch (err) {
    const text = `Still cannot guide: ${err.message}. ${RETRY_HINT}`;
    setText("end-text", text);
    btn.disabled = false;
    $("btn-again").disabled = false;
    btn.focus();
    say(text);
  }
}

const IMU_HOLD_MAX_MS = 400; // [ms] the longest an IMU sample waits for a frame being encoded
let imuHeld = [];
let pressureHeld = []; // barometer readings, sent just before the IMU batch they fall in (PROTOCOL.md)

/** IMU from the first frame on; samples newer than a frame still being encoded wait for it. */
function sendImu(batch) {
  const t0 = app.camera && app.camera.firstFrameT;
  if (!app.conn || t0 === null || t0 === undefined) return;
  for (const s of batch) if (s[0] >= t0) imuHeld.push(s);
  releaseImu();
}

/**
 * The server merges IMU and frames by capture time and drops a frame that arrives after the IMU
 * has gone past it, so IMU samples newer than the frame being JPEG-encoded (tens of ms on a slow
 * phone) are held until it has been sent, at most IMU_HOLD_MAX_MS: guidance stays live.
 */
function releaseImu() {
  if (!app.conn || !imuHeld.length) return;
  const pending = app.camera ? app.camera.pendingT : null;
  const cutoff = pending === null ? Infinity : Math.max(pending, performance.now() - IMU_HOLD_MAX_MS);
  let n = 0;
  while (n < imuHeld.length && imuHeld[n][0] <= cutoff) n += 1;
  if (!n) return;
  const last = imuHeld[n - 1][0];
  const t0 = app.camera && app.camera.firstFrameT;
  pressureHeld = pressureHeld.filter((r) => t0 === null || t0 === undefined || r[0] >= t0);
  let k = 0;
  while (k < pressureHeld.length && pressureHeld[k][0] <= last) k += 1;
  if (k) {
    app.conn.sendJson({ type: "pressure", samples: pressureHeld.slice(0, k) });
    pressureHeld = pressureHeld.slice(k);
  }
  app.conn.sendImu(imuHeld.slice(0, n));
  imuHeld = imuHeld.slice(n);
}

function onArrival(ev) {
  setText("end-title", `You have arrived at ${app.destination.name}`);
  setText("end-text", ev.text);
  haptics.stopLoop();
  $("btn-finish").hidden = false;
  $("btn-retry").hidden = true;
  $("btn-again").classList.add("primary");
  showScreen("end");
}

function stopStreaming() {
  if (!app.streaming) return;
  imuHeld = [];
  pressureHeld = [];
  app.streaming = false;
  if (app.imu) app.imu.stop();
  if (app.barometer) app.barometer.stop();
  app.barometer = null;
  if (app.camera) app.camera.stop();
  haptics.stopLoop();
  if (app.wakeLock) app.wakeLock.release().catch(() => {});
  app.wakeLock = null;
}

/** The end screen; ``retry``: the problem may pass (sensors), and "Try again" is offered first. */
function endSession(title, text, spoken = text, { retry = false } = {}) {
  stopStreaming();
  if (app.conn) { app.conn.control("stop"); app.conn.close(); }
  app.conn = null;
  setText("end-title", title);
  setText("end-text", text);
  $("btn-finish").hidden = true;
  $("btn-retry").hidden = !retry;
  $("btn-retry").disabled = false;
  $("btn-again").disabled = false;
  $("btn-again").classList.toggle("primary", !retry);
  showScreen("end");
  say(spoken);
}

async function keepAwake() {
  if (!("wakeLock" in navigator)) return;
  try {
    app.wakeLock = await navigator.wakeLock.request("screen");
    app.wakeLock.addEventListener("release", () => { app.wakeLock = null; });
  } catch (err) {
    if (addNote("wakelock-denied", "This browser did not let the page keep the screen on: touch the screen now and then, or turn off auto-lock.")) {
      say("The screen may turn off. Keep it on by touching it now and then.", "normal");
    }
  }
}

// ---- buttons ----------------------------------------------------------------------------------

function onPause() {
  app.paused = !app.paused;
  app.conn && app.conn.control(app.paused ? "pause" : "resume");
  setText("btn-pause", app.paused ? "Resume guidance" : "Pause guidance");
  if (app.paused) { speaker.clear(); haptics.stopLoop(); }
  say(app.paused ? PHRASES.paused : PHRASES.resumed);
}

function stopByVisitor() {
  endSession("Guidance stopped", "The camera and the motion sensors are off. To be guided again, choose a destination.",
             PHRASES.stopped);
}

function wire() {
  $("btn-start").addEventListener("click", onStart);
  $("btn-repeat").addEventListener("click", () => {
    if (!app.conn || !app.conn.control("repeat")) guide.repeat(); // offline: what this page said last
  });
  $("btn-where").addEventListener("click", () => {
    if (!app.conn || !app.conn.control("where")) say("Not connected: I cannot tell where you are now.");
  });
  $("btn-pause").addEventListener("click", onPause);
  $("btn-change").addEventListener("click", showDestinations);
  $("btn-dest-back").addEventListener("click", () => showScreen("walk"));
  $("btn-stop").addEventListener("click", stopByVisitor);
  $("btn-consent-yes").addEventListener("click", startWalk);
  $("btn-consent-no").addEventListener("click", () => endSession("Guidance stopped", "Nothing was recorded. Ask the staff if you want to be guided without recording."));
  $("btn-finish").addEventListener("click", stopByVisitor);
  $("btn-retry").addEventListener("click", onRetry);
  $("btn-again").addEventListener("click", () => {
    if (app.conn && app.conn.open) showDestinations();
    else window.location.reload();
  });
  const sendOrientation = () => app.conn && app.conn.sendJson({ type: "orientation", value: screenOrientation() });
  if (screen.orientation) screen.orientation.addEventListener("change", sendOrientation);
  else window.addEventListener("orientationchange", sendOrientation);
  document.addEventListener("visibilitychange", () => {
    if (document.visibilityState === "visible" && app.streaming && !app.wakeLock) keepAwake();
  });
}

wire();
loadVenue().then(() => showScreen("start")).catch((err) => {
  $("start-error").hidden = false;
  setText("start-error", `This page cannot guide you: ${err.message}.`);
  $("btn-start").disabled = true;
});
