"""Every knob of the walk simulator in one frozen value, :class:`SimConfig`.

Defaults describe the paper's setting (section VII): a Samsung Galaxy S6 held in the hand, IMU
(InvenSense MPU6500) at 100 Hz, camera at 20 Hz, 10 s of standing still at the start, an adult
walking at about 0.7 m per step and 1.8 steps per second.

Noise levels and their sources (the IMU numbers are used by :mod:`runtime.sim.imu`):

* gyroscope white noise 0.01 deg/s/sqrt(Hz): MPU6500 datasheet, "rate noise spectral density";
  per sample sigma = density * sqrt(rate / 2) = 0.07 deg/s at 100 Hz.
* gyroscope constant bias 0.1-0.5 deg/s per axis: a phone-grade MEMS after factory trim
  (the datasheet allows +-5 deg/s untrimmed; phones calibrate most of it away).
* gyroscope bias random walk 0.01 deg/s/sqrt(s) (in-run drift of a warm-up phone, well above the
  datasheet's bias instability) and a sensitivity (scale factor) error of 1.2 % sigma (datasheet
  tolerance +-3 %), plus a per-walk Weinberg beta 3 % sigma around the nominal 0.48 m (users
  differ; the fusion estimates beta): together they set the PDR-only drift. They were chosen so that
  a PDR that calibrates the gyro bias in the first 10 s and uses the nominal beta ends a few % of the
  distance away from the truth, as in the paper (3.1 m over 76 m outdoors, 4 %). Measured on the
  ``outdoor`` scenario, seeds 0-7: 1.6-3.4 m, mean 3.2 % with the runtime's PDR stage
  (:mod:`runtime.pdr`), 2.6 % with the plain PDR of ``tests/runtime/sim/test_sim_drift.py`` (which
  checks 1-8 %). The slow arm wander of pitch and roll (:mod:`runtime.sim.phone`) adds to it: the
  gyro is projected on a lagging gravity estimate.
* accelerometer white noise 300 ug/sqrt(Hz): MPU6500 datasheet; zero-g offset 0.03 m/s^2 sigma.
* Weinberg model error: the vertical acceleration range of each step deviates from
  ``(L / beta)^4`` by a 6 % sigma factor (step length errors of ~1.5 % per step, which average out).
* sample jitter: uniform +-2 ms on the IMU timestamps (Android sensor events), +-1 ms on frames.

``SimConfig.clean()`` turns every noise source off: no tremor, sway, cross-track wander or tape
departures, constant step length and cadence, perfect sensors, no photometric effects and no
dropped frames. What stays is deterministic: rounded corners (``corner_radius_m``), slowing at
turns (by shorter steps only: the cadence stays constant), the per-step body motion that the IMU
must show, and the yaw lag.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace

from runtime.camera import CameraModel
from runtime.errors import UsageError

__all__ = ["SimConfig"]


@dataclass(frozen=True, slots=True)
class SimConfig:
    """Walker profile, phone pose, sensor noise and rendering switches of one simulated walk.

    Walker: ``step_length_m`` (0.5-0.8), ``cadence_hz`` steps per second (1.5-2.1),
    ``weinberg_beta_m`` (hand-held phone; each walk draws its own beta with ``weinberg_beta_sigma``
    relative spread, as users differ), ``step_length_jitter`` / ``cadence_jitter`` (fractions,
    per step), ``turn_slowdown`` (speed factor at a 90 deg turn, taken as shorter steps and, with the
    share ``turn_cadence_share``, a slower cadence), ``corner_radius_m`` (how much the
    walker rounds a corner), ``cross_track_sigma_m`` (wander of the correction loop, clipped at
    ``cross_track_max_m``), ``departures_per_min`` of ``departure_m`` lasting ``departure_s``,
    ``stand_still_s`` at the start, ``end_still_s`` at the end, ``stop_at_pois`` for
    ``poi_stop_s``, ``laps`` of the route, ``duration_s`` (walk on, looping or back and forth,
    until this time; 0 = walk the route once per lap).

    Phone: ``phone_height_m`` (0.9-1.3), ``pitch_deg`` (0-40), ``tremor_deg`` (std of 3-8 Hz hand
    tremor), ``sway_m`` / ``sway_roll_deg`` / ``sway_yaw_deg`` (body sway at stride frequency),
    ``pitch_wander_deg`` / ``roll_wander_deg`` / ``height_wander_m`` (slow drift of the arm),
    ``yaw_lag_s`` (the hand follows the walking direction with this time constant).

    IMU: ``imu_rate_hz``, ``imu_jitter_s``, gyroscope ``gyro_noise_dps_rthz``, ``gyro_bias_dps``
    (min, max of the per-axis magnitude), ``gyro_bias_rw_dps_rts``, ``gyro_scale_sigma``;
    accelerometer ``accel_noise_ug_rthz``, ``accel_bias_mps2``; ``weinberg_error``.

    Camera: ``camera`` (intrinsics; ``width`` x ``height`` override the size), ``frame_rate_hz``,
    ``frame_jitter_s``, ``exposure_s``, ``supersample``, ``drop_rate`` (probability a frame is lost), and the
    photometric switches ``light_variation``, ``shadows``, ``motion_blur``, ``sensor_noise_dn``,
    ``jpeg_quality`` (0 = no compression), ``feet``, ``occlusions_per_min``, ``tape_wear``;
    ``surface`` forces one floor texture ("" = per edge / environment).
    """

    # walker
    step_length_m: float = 0.70  # [m]
    cadence_hz: float = 1.8  # [steps/s]
    weinberg_beta_m: float = 0.48  # [m] step = beta * (a_max - a_min)^(1/4), nominal
    weinberg_beta_sigma: float = 0.03  # [-] spread of the walker's own beta around the nominal
    step_length_jitter: float = 0.03  # [-] sigma per step
    cadence_jitter: float = 0.02  # [-] sigma per step
    forward_bob: float = 0.12  # [-] forward speed oscillation within a step (fraction of mean)
    turn_slowdown: float = 0.75  # [-] speed factor at a 90 deg turn
    turn_cadence_share: float = 0.3  # [-] exponent share of the slowdown taken by the cadence
    corner_radius_m: float = 0.3  # [m] sigma of the corner rounding
    cross_track_sigma_m: float = 0.08  # [m]
    cross_track_max_m: float = 0.3  # [m]
    cross_track_corr_m: float = 3.0  # [m] correlation length along the route
    departures_per_min: float = 0.6  # [1/min]
    departure_m: float = 0.5  # [m]
    departure_s: float = 1.5  # [s]
    stand_still_s: float = 10.0  # [s]
    end_still_s: float = 2.0  # [s]
    stop_at_pois: bool = False
    poi_stop_s: float = 6.0  # [s]
    turnaround_s: float = 2.0  # [s] turning on the spot at the end of a back-and-forth pass
    laps: int = 1
    duration_s: float = 0.0  # [s] 0 = walk the route (times laps) once
    # phone
    phone_height_m: float = 1.1  # [m]
    pitch_deg: float = 20.0  # [deg]
    tremor_deg: float = 0.3  # [deg] std
    sway_m: float = 0.02  # [m] lateral, at stride frequency
    sway_roll_deg: float = 1.5  # [deg]
    sway_yaw_deg: float = 1.5  # [deg]
    pitch_bob_deg: float = 0.6  # [deg] at step frequency
    pitch_wander_deg: float = 1.0  # [deg] std of the slow (0.05-0.5 Hz) drift of the arm
    roll_wander_deg: float = 0.75  # [deg] std
    height_wander_m: float = 0.01  # [m] std
    yaw_lag_s: float = 0.25  # [s]
    # IMU
    imu_rate_hz: float = 100.0  # [Hz]
    imu_jitter_s: float = 0.002  # [s] uniform +-
    gyro_noise_dps_rthz: float = 0.01  # [deg/s/sqrt(Hz)]
    gyro_bias_dps: tuple[float, float] = (0.1, 0.5)  # [deg/s] per-axis magnitude range
    gyro_bias_rw_dps_rts: float = 0.01  # [deg/s/sqrt(s)]
    gyro_scale_sigma: float = 0.012  # [-]
    accel_noise_ug_rthz: float = 300.0  # [ug/sqrt(Hz)]
    accel_bias_mps2: float = 0.03  # [m/s^2] sigma per axis
    weinberg_error: float = 0.06  # [-] sigma of the per-step range factor
    # camera
    camera: CameraModel = field(default_factory=CameraModel)
    width: int = 192  # [px]
    height: int = 144  # [px]
    frame_rate_hz: float = 20.0  # [Hz]
    frame_jitter_s: float = 0.001  # [s] uniform +-
    exposure_s: float = 1.0 / 60.0  # [s]
    supersample: int = 1  # [-] render at this multiple of the size, then area-average (2 = smoother, 3x slower)
    drop_rate: float = 0.01  # [-]
    light_variation: float = 0.25  # [-] relative amplitude of slow light changes
    shadows: bool = True
    motion_blur: bool = True
    sensor_noise_dn: float = 3.0  # [DN] std at normal light
    jpeg_quality: int = 80  # [0-100], 0 = no compression
    feet: bool = True
    occlusions_per_min: float = 0.5  # [1/min] fingers / objects over the lens
    tape_wear: float = 0.3  # [-] fraction of the tape showing wear
    surface: str = ""

    def __post_init__(self) -> None:
        checks = [
            ("step_length_m", 0.2 <= self.step_length_m <= 1.2, "0.2..1.2 m"),
            ("cadence_hz", 0.5 <= self.cadence_hz <= 3.0, "0.5..3 Hz"),
            ("weinberg_beta_m", 0.1 <= self.weinberg_beta_m <= 1.5, "0.1..1.5 m"),
            ("phone_height_m", 0.3 <= self.phone_height_m <= 2.0, "0.3..2 m"),
            ("pitch_deg", 0.0 <= self.pitch_deg <= 50.0, "0..50 deg (the floor must fill the image)"),
            ("laps", self.laps >= 1, ">= 1"),
            ("duration_s", self.duration_s >= 0.0, ">= 0 s"),
            ("width", 16 <= self.width <= 4096, "16..4096 px"),
            ("height", 16 <= self.height <= 4096, "16..4096 px"),
            ("imu_rate_hz", 10.0 <= self.imu_rate_hz <= 1000.0, "10..1000 Hz"),
            ("frame_rate_hz", 0.0 < self.frame_rate_hz <= 120.0, "0..120 Hz"),
            ("imu_jitter_s", 0.0 <= self.imu_jitter_s < 0.4 / self.imu_rate_hz, "below 0.4 sample periods"),
            ("drop_rate", 0.0 <= self.drop_rate < 1.0, "0..1"),
            ("jpeg_quality", 0 <= self.jpeg_quality <= 100, "0..100"),
            ("supersample", 1 <= self.supersample <= 4, "1..4"),
            ("stand_still_s", self.stand_still_s >= 0.0, ">= 0 s"),
        ]
        bad = [f"{name} must be {rule}" for name, ok, rule in checks if not ok]
        if bad:
            raise UsageError("bad simulator settings: " + "; ".join(bad))

    # ------------------------------------------------------------------ derived

    @property
    def camera_model(self) -> CameraModel:
        """The camera at the requested size, held at the profile's height and pitch."""
        cam = self.camera
        if (cam.width, cam.height) != (self.width, self.height):
            cam = cam.scaled(self.width, self.height)
        return cam.with_pose(height_m=self.phone_height_m, pitch_deg=self.pitch_deg)

    @property
    def speed_mps(self) -> float:
        """Nominal walking speed on a straight [m/s]."""
        return self.step_length_m * self.cadence_hz

    @property
    def gyro_noise_sigma_rads(self) -> float:
        """Per-sample gyroscope white noise [rad/s]."""
        return math.radians(self.gyro_noise_dps_rthz) * math.sqrt(self.imu_rate_hz / 2.0)

    @property
    def accel_noise_sigma_mps2(self) -> float:
        """Per-sample accelerometer white noise [m/s^2]."""
        return self.accel_noise_ug_rthz * 1e-6 * 9.80665 * math.sqrt(self.imu_rate_hz / 2.0)

    def with_(self, **changes: object) -> "SimConfig":
        """A copy with some fields changed (validated again)."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise UsageError(f"unknown simulator setting(s): {', '.join(unknown)}")
        return replace(self, **changes)

    def clean(self) -> "SimConfig":
        """The same walk with every noise source off (the ``--clean`` switch)."""
        return replace(
            self,
            step_length_jitter=0.0,
            cadence_jitter=0.0,
            turn_cadence_share=0.0,
            cross_track_sigma_m=0.0,
            departures_per_min=0.0,
            tremor_deg=0.0,
            sway_m=0.0,
            sway_roll_deg=0.0,
            sway_yaw_deg=0.0,
            pitch_bob_deg=0.0,
            pitch_wander_deg=0.0,
            roll_wander_deg=0.0,
            height_wander_m=0.0,
            imu_jitter_s=0.0,
            gyro_noise_dps_rthz=0.0,
            gyro_bias_dps=(0.0, 0.0),
            gyro_bias_rw_dps_rts=0.0,
            gyro_scale_sigma=0.0,
            accel_noise_ug_rthz=0.0,
            accel_bias_mps2=0.0,
            weinberg_error=0.0,
            weinberg_beta_sigma=0.0,
            frame_jitter_s=0.0,
            drop_rate=0.0,
            light_variation=0.0,
            shadows=False,
            motion_blur=False,
            sensor_noise_dn=0.0,
            jpeg_quality=0,
            feet=False,
            occlusions_per_min=0.0,
            tape_wear=0.0,
        )
