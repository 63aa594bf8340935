"""meta.yaml parsing: every mistake reported, unknown keys kept, camera checked."""

from __future__ import annotations

import math

import yaml

from runtime.camera import CameraModel
from runtime.recording.meta import FORMAT, RecordingMeta, meta_from_dict, meta_to_dict


def test_round_trip_through_yaml_keeps_everything():
    meta = RecordingMeta(device="Galaxy S6", source="simulator", imu_rate_hz=100.0,
                         camera=CameraModel(width=640, height=480, fx=500.0, fy=501.0, cx=319.5, cy=239.5,
                                            height_m=1.05, pitch_deg=30.0),
                         venue_id="demo-museum", route=("entrance", "hall"),
                         extra={"seed": 3, "walker": {"step_m": 0.7, "cadence_hz": 1.8}, "missing": ("gyro",)})
    text = yaml.safe_dump(meta_to_dict(meta), sort_keys=False)
    back, errors = meta_from_dict(yaml.safe_load(text))
    assert errors == []
    assert back == meta
    assert back.extra == {"seed": 3, "walker": {"step_m": 0.7, "cadence_hz": 1.8}, "missing": ["gyro"]}
    assert back.missing == ("gyro",)


def test_defaults_and_unknown_keys():
    meta, errors = meta_from_dict({"format": FORMAT, "lens": "wide", "extra": {"a": 1}})
    assert errors == []
    assert meta.camera == CameraModel() and meta.imu_rate_hz == 100.0 and meta.route == ()
    assert meta.extra == {"a": 1, "lens": "wide"}


def test_every_mistake_is_reported():
    meta, errors = meta_from_dict({
        "imu_rate_hz": -5, "route": "a,b", "extra": [1],
        "camera": {"width": 191.5, "height": "big", "fx": 0.0, "pitch_deg": math.inf},
    })
    text = "\n".join(errors)
    assert "no 'format' key" in text
    assert "imu_rate_hz must be positive" in text
    assert "route must be a list" in text and "extra must be a mapping" in text
    assert "camera.width must be a positive whole number" in text
    assert "camera.height must be a number" in text
    assert "camera.fx must be positive" in text
    assert "camera.pitch_deg must be finite" in text
    assert len(errors) == 8
    _, errors = meta_from_dict("format: arianna-recording/1")
    assert errors and "expected a mapping" in errors[0]
