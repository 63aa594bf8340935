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
import { pageLang, setMsg, setPageLang, t } from "./i18n.js";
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
const speaker = new Speaker(pageLang());
const haptics = new Haptics();
const earcons = new Earcons();
const staff = app.staff ? new StaffView() : null;
const guide = new Guide({ speaker, haptics, earcons, staff });
window.arianna = { app, speaker, haptics, guide, staff };

async function loadVenue() {
  // the venue's texts in the page's language (the server chose it: the browser's when the venue
  // offers it, else the venue's own)
  const resp = await fetch(`/api/venues/${encodeURIComponent(app.venueId)}?lang=${encodeURIComponent(pageLang())}`);
  if (!resp.ok) throw new Error(t("start.venue_missing", { venue: app.venueId, status: resp.status }));
  setVenue(await resp.json());
}

function setVenue(v) {
  app.venue = v;
  speaker.setLang(v.language || pageLang()); // the guidance's language (the session's, once welcomed)
  $("venue-name").lang = v.language || pageLang();
  $("dest-list").lang = v.language || pageLang();
  setText("venue-name", v.name);
  document.title = t("page.title_venue", { venue: v.name });
  const profiles = v.profiles || [];
  if (profiles.length && !profiles.some((p) => p.id === app.needs)) app.needs = profiles[0].id;
  renderNeeds(profiles, app.needs, (id) => { app.needs = id; });
  $("st-level-label").hidden = !v.levels;
  $("st-level").hidden = !v.levels;
  const place = app.from && (v.places || []).find((p) => p.id === app.from);
  if (place) {
    $("start-place").hidden = false;
    setMsg($("start-place"), "start.place", { place: place.name });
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
  say(t("start.asking"));
  try {
    const motion = await requestMotionPermission();
    if (motion !== "granted") throw new Error(t("why.motion"));
    await checkCamera();
    noteMissingFeatures();
    chooseOrStart();
  } catch (err) {
    const text = t("start.cannot", { why: err.message });
    $("start-error").hidden = false;
    setText("start-error", text);
    say(text);
    btn.disabled = false;
  }
}

/** Ask for the camera once (the permission prompt), then close it until the walk starts. */
async function checkCamera() {
  if (!navigator.mediaDevices || !navigator.mediaDevices.getUserMedia) {
    throw new Error(t("why.no_camera"));
  }
  try {
    const s = await navigator.mediaDevices.getUserMedia({ video: { facingMode: { ideal: "environment" } }, audio: false });
    s.getTracks().forEach((t) => t.stop());
  } catch (err) {
    const why = err.name === "NotAllowedError" ? t("why.camera_denied") : t("why.camera_failed", { error: err.name });
    throw new Error(why);
  }
}

function noteMissingFeatures() {
  const notes = [];
  if (!haptics.available) notes.push(["vibrate", t("note.vibrate")]);
  if (!("wakeLock" in navigator)) notes.push(["wakelock", t("note.wakelock")]);
  if (!speaker.available) notes.push(["speech", t("note.speech")]);
  for (const [key, text] of notes) if (addNote(key, text)) say(text, "normal");
  // shown, not spoken: it asks nothing of the visitor (no browser has a barometer yet), and at a
  // lift or stairs the guidance itself says "the floor is not confirmed yet" until a marker is read
  if (app.venue && app.venue.levels && !Barometer.available()) addNote("barometer", t("note.barometer"));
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
  setMsg($("walk-title"), "walk.title_to", { destination: dest.name });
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
  if (app.destination) setMsg($("walk-title"), "walk.title_to", { destination: app.destination.name });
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
    lang: pageLang(), // the session is spoken in it when the venue is (the welcome says which)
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

async function onWelcome(msg) {
  if (msg.venue) {
    setVenue(msg.venue);
    // the page in the session's language too (one language heard, and <html lang> says which)
    if (msg.venue.language && msg.venue.language !== pageLang()) {
      try { await setPageLang(msg.venue.language); } catch (err) { /* the page stays as it was */ }
      const d = app.destination && msg.venue.destinations.find((x) => x.id === app.destination.id);
      if (d) { app.destination = d; setMsg($("walk-title"), "walk.title_to", { destination: d.name }); }
    }
  }
  if (staff && msg.camera) staff.setCamera(msg.camera);
  if (msg.resumed || app.streaming) return; // a resume: the walk goes on
  setMsg($("st-conn"), "walk.connected");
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
  endSession(t("end.stopped"), msg.message);
}

function onBye(msg) {
  if (msg.reason === "stop") return; // we asked for it
  const text = msg.reason === "replaced" ? t("end.replaced") : t("end.server_stopped");
  endSession(t("end.stopped"), text);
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
      if (!ok && addNote("barometer", t("note.barometer_silent"))) {
        say(t("note.barometer_said"), "normal");
      }
    }
    app.camera.onIdle = releaseImu;
    const limits = { ...app.conn.limits, frame_width: FRAME_SIZE.width, frame_height: FRAME_SIZE.height };
    app.camera.start(limits, (t, w, h, jpeg, canvas) => {
      if (app.conn && app.conn.sendFrame(t, w, h, jpeg) && staff) staff.frame(canvas);
    });
  } catch (err) {
    endSession(t("end.cannot"), t("end.sensors_failed", { why: err.message, hint: t("end.retry_hint") }), undefined,
               { retry: true });
  }
}

/**
 * "Try again" after the sensors failed: from this tap (iOS asks for motion permission only from
 * one), the permissions and the camera are checked again, then a new session to the same
 * destination starts the walk (its sensors are started anew in startWalk).
 */
async function onRetry() {
  const btn = $("btn-retry");
  btn.disabled = true;
  $("btn-again").disabled = true;
  say(t("end.retrying"));
  try {
    const motion = await requestMotionPermission();
    if (motion !== "granted") throw new Error(t("why.motion_retry"));
    await checkCamera();
    connect(); // welcome -> startWalk (or the recording consent), which shows the walk screen
  } catch (err) {
    const text = t("end.still_cannot", { why: err.message, hint: t("end.retry_hint") });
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
  setMsg($("end-title"), "end.arrived", { destination: app.destination.name });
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
    if (addNote("wakelock-denied", t("note.wakelock_denied"))) {
      say(t("note.wakelock_said"), "normal");
    }
  }
}

// ---- buttons ----------------------------------------------------------------------------------

function onPause() {
  app.paused = !app.paused;
  app.conn && app.conn.control(app.paused ? "pause" : "resume");
  setMsg($("btn-pause"), app.paused ? "walk.resume" : "walk.pause");
  if (app.paused) { speaker.clear(); haptics.stopLoop(); }
  say(app.paused ? PHRASES.paused : PHRASES.resumed);
}

function stopByVisitor() {
  endSession(t("end.stopped"), t("end.off"), PHRASES.stopped);
}

function wire() {
  $("btn-start").addEventListener("click", onStart);
  $("btn-repeat").addEventListener("click", () => {
    if (!app.conn || !app.conn.control("repeat")) guide.repeat(); // offline: what this page said last
  });
  $("btn-where").addEventListener("click", () => {
    if (!app.conn || !app.conn.control("where")) say(t("say.not_connected"));
  });
  $("btn-pause").addEventListener("click", onPause);
  $("btn-change").addEventListener("click", showDestinations);
  $("btn-dest-back").addEventListener("click", () => showScreen("walk"));
  $("btn-stop").addEventListener("click", stopByVisitor);
  $("btn-consent-yes").addEventListener("click", startWalk);
  $("btn-consent-no").addEventListener("click", () => endSession(t("end.stopped"), t("consent.refused")));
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
  setText("start-error", t("start.no_venue", { why: err.message }));
  $("btn-start").disabled = true;
});
