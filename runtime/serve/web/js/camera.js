// The rear camera: getUserMedia at a low resolution, each frame downscaled (centre-cropped to the
// server's aspect ratio) on a canvas to the size welcome.limits asks for, encoded as JPEG with
// canvas.toBlob, at most limits.max_frame_hz, one encode in flight at a time.
//
// Frame times are the performance.now() clock, as the IMU's: the video frame's capture time
// (requestVideoFrameCallback metadata) where the browser gives it, else the time it was drawn.

export class Camera {
  constructor(video) {
    this.video = video;
    this.stream = null;
    this.canvas = document.createElement("canvas");
    this.ctx = null;
    this.running = false;
    this.paused = false;
    this.busy = false;
    this.lastSentT = -Infinity;
    this.openedAt = null; // [ms] performance.now() when the camera started
    this.firstFrameT = null; // [ms] capture time of the first frame sent
    this.firstMeta = null; // requestVideoFrameCallback metadata of that frame
    this.streamZeroT = null; // [ms] when the camera stream's media time was 0 (staff diagnostics)
    this.framesCaptured = 0;
    this.pendingT = null; // [ms] capture time of the frame being encoded, or null
    this.settings = {};
  }

  /** Open the rear camera; throws a DOMException (NotAllowedError, NotFoundError, ...). */
  async open() {
    this.stream = await navigator.mediaDevices.getUserMedia({
      audio: false,
      video: { facingMode: { ideal: "environment" }, width: { ideal: 320 }, height: { ideal: 240 }, frameRate: { ideal: 30 } },
    });
    const track = this.stream.getVideoTracks()[0];
    this.settings = track ? track.getSettings() : {};
    this.video.srcObject = this.stream;
    this.video.muted = true;
    this.video.playsInline = true;
    this.openedAt = performance.now();
    await this.video.play();
  }

  /**
   * Start sending frames: onFrame(tMs, width, height, jpegArrayBuffer, canvas) for each one.
   * limits: {frame_width, frame_height, max_frame_hz, jpeg_quality}.
   */
  start(limits, onFrame) {
    this.width = limits.frame_width || 192;
    this.height = limits.frame_height || 144;
    this.minGapMs = 1000 / Math.max(1, limits.max_frame_hz || 10);
    this.quality = limits.jpeg_quality > 1 ? limits.jpeg_quality / 100 : (limits.jpeg_quality || 0.7);
    this.canvas.width = this.width;
    this.canvas.height = this.height;
    this.ctx = this.canvas.getContext("2d", { willReadFrequently: false });
    this.onFrame = onFrame;
    this.running = true;
    this._schedule();
  }

  _schedule() {
    if (!this.running) return;
    if ("requestVideoFrameCallback" in HTMLVideoElement.prototype) {
      this.video.requestVideoFrameCallback((now, meta) => this._tick(now, meta));
    } else {
      setTimeout(() => this._tick(performance.now(), {}), this.minGapMs / 2);
    }
  }

  _tick(now, meta) {
    const t = frameTime(now, meta);
    if (!this.paused && !this.busy && t - this.lastSentT >= this.minGapMs * 0.9 && this.video.videoWidth) {
      this.lastSentT = t;
      if (this.firstFrameT === null) {
        this.firstMeta = { now, ...meta };
        if (Number.isFinite(meta.captureTime) && Number.isFinite(meta.mediaTime)) {
          this.streamZeroT = meta.captureTime - 1000 * meta.mediaTime;
        }
      }
      this._grab(t);
    }
    this._schedule();
  }

  _grab(tMs) {
    const vw = this.video.videoWidth;
    const vh = this.video.videoHeight;
    const want = this.width / this.height;
    let sw = vw;
    let sh = vh;
    if (vw / vh > want) sw = Math.round(vh * want); else sh = Math.round(vw / want);
    this.ctx.drawImage(this.video, (vw - sw) / 2, (vh - sh) / 2, sw, sh, 0, 0, this.width, this.height);
    if (this.firstFrameT === null) this.firstFrameT = tMs;
    this.framesCaptured += 1;
    this.busy = true;
    this.pendingT = tMs;
    this.canvas.toBlob(async (blob) => {
      this.busy = false;
      if (blob && this.running) this.onFrame(tMs, this.width, this.height, await blob.arrayBuffer(), this.canvas);
      this.pendingT = null;
      if (this.onIdle) this.onIdle();
    }, "image/jpeg", this.quality);
  }

  stop() {
    this.running = false;
    if (this.stream) this.stream.getTracks().forEach((t) => t.stop());
    this.stream = null;
  }
}

function frameTime(now, meta) {
  const c = meta && meta.captureTime;
  if (Number.isFinite(c) && Math.abs(c - now) < 1000) return c;
  return now;
}
