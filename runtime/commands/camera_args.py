"""``--camera FILE``, ``--camera-height`` and ``--camera-pitch``: shared by every command that takes frames."""

from __future__ import annotations

import argparse

from runtime.camera import CameraModel
from runtime.camera_file import CameraFile, read_camera_file
from runtime.vision.sources import with_hold

__all__ = ["add_camera_arguments", "camera_file", "camera_for"]


def add_camera_arguments(parser: argparse.ArgumentParser) -> None:
    """The camera options."""
    parser.add_argument("--camera", metavar="FILE",
                        help="the camera's intrinsics: an OpenCV calibration file (camera_matrix, distortion_coefficients, "
                             "image_width, image_height) or a recording (folder or meta.yaml); default: the recording's "
                             "camera, or for images and videos square pixels with a 77 deg diagonal field of view")
    parser.add_argument("--camera-height", type=float, metavar="M",
                        help="height of the camera above the floor [m] (default: the file's or 1.1)")
    parser.add_argument("--camera-pitch", type=float, metavar="DEG",
                        help="tilt of the phone's top edge above horizontal [deg] (default: the file's or 20)")


def camera_file(args: argparse.Namespace) -> CameraFile | None:
    """The ``--camera`` file read, or None."""
    return read_camera_file(args.camera) if getattr(args, "camera", None) else None


def camera_for(args: argparse.Namespace, camera: CameraModel) -> CameraModel:
    """``camera`` (already fitted to the frames) held at ``--camera-height`` / ``--camera-pitch``."""
    return with_hold(camera, getattr(args, "camera_height", None), getattr(args, "camera_pitch", None))
