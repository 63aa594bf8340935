"""controls.csv (a live walk's destination changes): written, read back, refused when bad, and
applied by Navigator.run at their place in the stream."""

from __future__ import annotations

import pytest

from runtime.errors import RecordingError
from runtime.recording.controls import RecordedControl, read_controls, write_controls


def test_round_trip_and_order(tmp_path):
    cs = [RecordedControl(None, "start", "destination", "cafe"), RecordedControl(1.25, "imu", "destination", "toilets"),
          RecordedControl(1.25, "frame", "destination", "cafe")]
    write_controls(tmp_path, cs)
    assert (tmp_path / "controls.csv").read_text().splitlines()[0] == "t_s,after,action,value"
    assert read_controls(tmp_path) == cs
    assert [c.key for c in cs] == sorted(c.key for c in cs)
    assert read_controls(tmp_path / "nowhere") == []


@pytest.mark.parametrize("text, what", [
    ("t_s,action\n", "bad header"), ("t_s,after,action,value\n1.0,imu,destination\n", "fields"),
    ("t_s,after,action,value\nsoon,imu,destination,cafe\n", "not a number"),
    ("t_s,after,action,value\n1.0,gps,destination,cafe\n", "position"),
    ("t_s,after,action,value\n,imu,destination,cafe\n", "position"),
    ("t_s,after,action,value\n-1,imu,destination,cafe\n", "time in seconds"),
    ("t_s,after,action,value\n2.0,imu,destination,cafe\n1.0,imu,destination,cafe\n", "before the previous"),
])
def test_bad_files_say_what_and_where(tmp_path, text, what):
    (tmp_path / "controls.csv").write_text(text)
    with pytest.raises(RecordingError) as exc:
        read_controls(tmp_path)
    assert what in str(exc.value) and "controls.csv" in (exc.value.where or "")


class _Nav:
    """Navigator.run's control logic on a stand-in (the real navigator: the serve test)."""

    def __init__(self):
        self.log = []
        self.destination_changes = 0

    def feed(self, item):
        self.log.append(("fed", item.t_s, type(item).__name__))
        return []

    def change_destination(self, poi):
        self.log.append(("to", poi))


def test_navigator_run_applies_a_control_between_the_items_it_came_between():
    from runtime.nav.navigator import Navigator
    from runtime.values import FrameSample, ImuSample

    imu = lambda t: ImuSample(t, 0, 0, 9.8, 0, 0, 0)  # noqa: E731
    items = [imu(0.0), imu(0.05), FrameSample(0.05, 0, None), imu(0.1)]
    nav = _Nav()
    cs = [RecordedControl(None, "start", "destination", "a"), RecordedControl(0.05, "imu", "destination", "b"),
          RecordedControl(0.1, "imu", "destination", "c")]
    list(Navigator.run(nav, items, cs))
    assert nav.log == [("to", "a"), ("fed", 0.0, "ImuSample"), ("fed", 0.05, "ImuSample"), ("to", "b"),
                       ("fed", 0.05, "FrameSample"), ("fed", 0.1, "ImuSample"), ("to", "c")]
    assert nav.destination_changes == 3
