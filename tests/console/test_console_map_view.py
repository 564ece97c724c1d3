"""The live map: occupancy image orientation, stations, robots, paths, give-way lines, lidar,
repaint from a timer (not per snapshot), clicks on stations."""

from __future__ import annotations

import numpy as np
import pytest
from fakes import make_world, robot_snapshot, snapshot
from PySide6.QtCore import QPointF

from console.map_panel import MapPanel
from console.map_view import FREE_RGBA, OCCUPIED_RGBA, occupancy_rgba


@pytest.fixture
def world():
    return make_world()


@pytest.fixture
def panel(qtbot, world):
    p = MapPanel()
    qtbot.addWidget(p)
    p.resize(700, 500)
    p.view.set_world(world)
    p.set_robots(list(world.robot_names))
    p.show()
    return p


def test_occupancy_image_row_zero_is_at_the_bottom(panel, world):
    rgba = occupancy_rgba(world.grid.occupied)
    assert tuple(rgba[0, 5]) == OCCUPIED_RGBA and tuple(rgba[5, 5]) == FREE_RGBA
    image = panel.view._image
    res = world.grid.resolution_m
    # the fake's wall stub exists only in the top quarter of the map (high y, high row index)
    iy, ix = int(world.grid.occupied.shape[0] * 0.9), int(world.grid.occupied.shape[1] * 0.25)
    assert world.grid.occupied[iy, ix] and not world.grid.occupied[int(world.grid.occupied.shape[0] * 0.2), ix]
    p = image.mapToParent(QPointF(ix + 0.5, iy + 0.5))
    assert p.x() == pytest.approx((ix + 0.5) * res) and p.y() == pytest.approx((iy + 0.5) * res)
    assert p.y() > world.grid.occupied.shape[0] * res * 0.75  # high on the map, where the stub is


def test_auto_range_is_off_and_the_whole_map_shows(panel, world):
    vb = panel.view.getPlotItem().getViewBox()
    assert vb.autoRangeEnabled() == [False, False]
    rect = vb.viewRect()
    assert rect.left() <= 0.5 and rect.right() >= 39.5


def test_stations_are_drawn_where_they_are(panel, world):
    assert panel.view.station_positions() == {sid: (s.x_m, s.y_m) for sid, s in world.stations.items()}


def test_clicking_a_station_reports_its_id(qtbot, panel):
    with qtbot.waitSignal(panel.view.station_clicked) as blocker:
        panel.view.click_station("S3")
    assert blocker.args == ["S3"]
    # and through the scatter item's own click signal
    points = panel.view._stations.points()
    with qtbot.waitSignal(panel.view.station_clicked) as blocker:
        panel.view._stations.sigClicked.emit(panel.view._stations, [points[1]], None)
    assert blocker.args == ["S2"]


def _fleet_snapshot(t=1.0):
    return snapshot([
        robot_snapshot("tiago_1", x_m=10.0, y_m=10.0, state="YIELD", giving_way_to="ridgeback", giving_way_priority=9,
                       path_xy=((10.0, 10.0), (12.0, 10.0), (14.0, 11.0))),
        robot_snapshot("tiago_2", x_m=20.0, y_m=5.0, state="WAIT_FOR_GOAL"),
        robot_snapshot("ridgeback", x_m=13.0, y_m=10.0, yaw_rad=3.14, footprint=("rect", 0.96, 0.79),
                       state="NAVIGATE_TO_GOAL", path_xy=((13.0, 10.0), (5.0, 10.0)),
                       lidar_ranges_m=(1.0, 2.0, float("inf")), lidar_angles_rad=(-0.5, 0.0, 0.5)),
    ], t=t)


def test_repaint_happens_on_the_timer_from_the_latest_snapshot_only(qtbot, panel):
    view = panel.view
    view.stop()  # drive the frames by hand
    before = view.frames_rendered
    for i in range(50):
        view.set_snapshot(_fleet_snapshot(t=i))
    assert view.frames_rendered == before  # nothing drawn per snapshot
    view.render_latest()
    view.render_latest()  # nothing new: no second frame
    assert view.frames_rendered == before + 1
    assert [r.name for r in view.fleet_item().robots()] == ["tiago_1", "tiago_2", "ridgeback"]


def test_paths_and_give_way_lines(panel):
    view = panel.view
    view.set_snapshot(_fleet_snapshot())
    view.render_latest()
    assert view.path_point_count() == 3 + 1 + 2 + 1  # each path plus the robot's own position
    assert view.give_way_segments() == 1


def test_a_robot_that_waits_for_another_has_an_arrow_to_it_unless_a_give_way_line_joins_them(panel):
    view = panel.view
    view.set_snapshot(snapshot([
        robot_snapshot("tiago_1", x_m=10.0, y_m=10.0, state="YIELD", giving_way_to="ridgeback", giving_way_priority=9,
                       waiting_for="ridgeback"),
        robot_snapshot("tiago_2", x_m=6.0, y_m=10.0, state="NAVIGATE_TO_GOAL", waiting_for="tiago_1",
                       waiting_reason="waiting for tiago_1 (p2), which waits for ridgeback (p9)"),
        robot_snapshot("ridgeback", x_m=13.0, y_m=10.0, footprint=("rect", 0.96, 0.79), state="NAVIGATE_TO_GOAL"),
    ]))
    view.render_latest()
    view.grab()  # paints
    assert view.fleet_item().wait_arrows == [("tiago_2", "tiago_1")]
    assert view.give_way_segments() == 1  # tiago_1 -> ridgeback


def test_the_timer_paints_at_a_bounded_rate(qtbot, panel):
    view = panel.view
    view.set_snapshot(_fleet_snapshot())
    qtbot.waitUntil(lambda: view.frames_rendered >= 1, timeout=2000)


def test_lidar_checkbox_asks_for_rays_and_draws_them(qtbot, panel):
    with qtbot.waitSignal(panel.lidar_robots_changed) as blocker:
        panel.lidar_check.setChecked(True)
    assert blocker.args == [{"tiago_1", "tiago_2", "ridgeback"}]
    with qtbot.waitSignal(panel.lidar_robots_changed) as blocker:
        panel.follow_combo.setCurrentIndex(panel.follow_combo.findData("ridgeback"))
    assert blocker.args == [{"ridgeback"}]
    panel.view.set_snapshot(_fleet_snapshot())
    panel.view.render_latest()
    assert panel.view.lidar_ray_count() == 2  # the infinite range is left out
    with qtbot.waitSignal(panel.lidar_robots_changed) as blocker:
        panel.lidar_check.setChecked(False)
    assert blocker.args == [set()]
    assert panel.view.lidar_ray_count() == 0


def test_follow_keeps_the_robot_in_the_middle(panel):
    view = panel.view
    panel.follow_combo.setCurrentIndex(panel.follow_combo.findData("tiago_2"))
    view.set_snapshot(_fleet_snapshot())
    view.render_latest()
    center = view.getPlotItem().getViewBox().viewRect().center()
    assert (center.x(), center.y()) == pytest.approx((20.0, 5.0), abs=0.05)


def test_fleet_is_one_item_and_paints(panel):
    view = panel.view
    view.set_snapshot(_fleet_snapshot())
    view.render_latest()
    image = view.grab().toImage()
    assert not image.isNull()
    items = view.getPlotItem().items
    fleet_items = [i for i in items if type(i).__name__ == "FleetItem"]
    assert len(fleet_items) == 1
    assert np.isfinite(view.frame_rate())


def test_robots_move_smoothly_between_snapshots(panel, monkeypatch):
    """At 1x the physics gives 20 snapshots a second; the 30 Hz map draws robots in between."""
    import console.map_view as map_view

    view = panel.view
    view.stop()
    clock = [100.0]
    monkeypatch.setattr(map_view.time, "perf_counter", lambda: clock[0])
    view.set_snapshot(snapshot([robot_snapshot("tiago_1", x_m=10.0, y_m=5.0, yaw_rad=0.0)], t=1.0))
    clock[0] += 0.05
    view.set_snapshot(snapshot([robot_snapshot("tiago_1", x_m=11.0, y_m=5.0, yaw_rad=0.2)], t=1.05))
    frames = []
    for dt in (0.0, 0.025, 0.049, 0.06, 0.09):
        clock[0] = 100.05 + dt
        before = view.frames_rendered
        view.render_latest()
        if view.frames_rendered > before:
            (r,) = view.fleet_item().robots()
            frames.append((round(r.x_m, 3), round(r.yaw_rad, 3)))
    # the picture moves from the previous pose towards the latest, lands on it exactly, then stops
    assert frames == [(10.0, 0.0), (10.5, 0.1), (10.98, 0.196), (11.0, 0.2)]
