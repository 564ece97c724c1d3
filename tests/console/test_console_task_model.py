"""The all-tasks model: in-place updates by id, colours per status, sorting and filtering."""

from __future__ import annotations

import pytest
from fakes import task
from PySide6.QtCore import Qt

from console.task_table_model import (
    COLUMNS,
    SORT_ROLE,
    STATUS_COLORS,
    TaskFilterProxy,
    TaskTableModel,
)
from fsm.task import TaskStatus


def test_columns_are_exactly_the_issue_s():
    assert COLUMNS == ("ID", "Robot", "Station", "Type", "Priority", "Wait (s)", "Status", "Assigned", "Started",
                       "Finished", "Deadline", "ETA", "Reason")  # Deadline and ETA: issue 13
    model = TaskTableModel()
    assert [model.headerData(i, Qt.Orientation.Horizontal) for i in range(model.columnCount())] == list(COLUMNS)


def test_update_replaces_the_row_in_place_with_data_changed_not_a_reset(qtbot):
    model = TaskTableModel()
    model.upsert([task(1), task(2), task(3)])
    resets, changed, inserted = [], [], []
    model.modelReset.connect(lambda: resets.append(1))
    model.dataChanged.connect(lambda a, b, roles=(): changed.append((a.row(), b.row())))
    model.rowsInserted.connect(lambda parent, first, last: inserted.append((first, last)))
    changes = model.upsert([task(2, status=TaskStatus.ONGOING, started_at=4.0)])
    assert resets == [] and inserted == []
    assert changed == [(1, 1)]
    assert [(t.id, old) for t, old in changes] == [(2, TaskStatus.PENDING)]
    assert model.data(model.index(1, COLUMNS.index("Status"))) == "ongoing"
    assert model.data(model.index(1, COLUMNS.index("Started"))) == "0:04.0"
    model.upsert([task(4), task(5)])
    assert inserted == [(3, 4)] and model.rowCount() == 5


def test_an_unchanged_record_emits_nothing(qtbot):
    model = TaskTableModel()
    model.upsert([task(1)])
    with qtbot.assertNotEmitted(model.dataChanged):
        model.upsert([task(1)])


def test_contiguous_rows_change_in_one_signal(qtbot):
    model = TaskTableModel()
    model.upsert([task(i) for i in range(1, 11)])
    changed = []
    model.dataChanged.connect(lambda a, b, roles=(): changed.append((a.row(), b.row())))
    model.upsert([task(i, priority=9) for i in (3, 4, 5, 9)])
    assert changed == [(2, 4), (8, 8)]


def test_display_values():
    model = TaskTableModel(station_names={"S1": "Reception"})
    model.upsert([task(7, wait_time=2.5, assigned_at=75.25)])
    row = [model.data(model.index(0, c)) for c in range(len(COLUMNS))]
    assert row == ["7", "tiago_1", "S1", "delivery", "5", "2.5", "pending", "1:15.2", "", "", "", "", ""]
    assert model.data(model.index(0, COLUMNS.index("Station")), Qt.ItemDataRole.ToolTipRole) == "Reception"


def test_each_status_has_its_own_background_colour():
    model = TaskTableModel()
    model.upsert([task(i + 1, status=s) for i, s in enumerate(TaskStatus)])
    colours = [model.data(model.index(r, 0), Qt.ItemDataRole.BackgroundRole).color().name()
               for r in range(len(TaskStatus))]
    assert len(set(colours)) == len(TaskStatus)
    assert colours == [STATUS_COLORS[s] for s in TaskStatus]
    # every column of a row carries the status colour
    assert model.data(model.index(0, 9), Qt.ItemDataRole.BackgroundRole).color().name() == colours[0]


def test_failed_task_tooltip_gives_the_reason():
    model = TaskTableModel()
    model.upsert([task(1, status=TaskStatus.FAILED, reason="stuck for 30 s")])
    tip = model.data(model.index(0, COLUMNS.index("Status")), Qt.ItemDataRole.ToolTipRole)
    assert "stuck for 30 s" in tip


def _proxy(model):
    proxy = TaskFilterProxy()
    proxy.setSourceModel(model)
    return proxy


def test_sorting_uses_numbers_not_strings():
    model = TaskTableModel()
    model.upsert([task(i, priority=p) for i, p in ((1, 2), (2, 9), (3, 10 - 10), (11, 5), (100, 7))])
    proxy = _proxy(model)
    proxy.sort(0, Qt.SortOrder.AscendingOrder)
    assert [proxy.data(proxy.index(r, 0)) for r in range(5)] == ["1", "2", "3", "11", "100"]
    proxy.sort(COLUMNS.index("Priority"), Qt.SortOrder.DescendingOrder)
    assert [proxy.data(proxy.index(r, 4)) for r in range(5)] == ["9", "7", "5", "2", "0"]


def test_missing_times_sort_after_known_ones():
    model = TaskTableModel()
    model.upsert([task(1, started_at=None), task(2, started_at=3.0), task(3, started_at=1.0)])
    proxy = _proxy(model)
    proxy.sort(COLUMNS.index("Started"), Qt.SortOrder.AscendingOrder)
    assert [proxy.data(proxy.index(r, 0)) for r in range(3)] == ["3", "2", "1"]
    assert isinstance(model.data(model.index(0, COLUMNS.index("Started")), SORT_ROLE), float)


@pytest.mark.parametrize(("robot", "statuses", "expected"), [
    (None, None, [1, 2, 3, 4]),
    ("tiago_2", None, [2, 4]),
    (None, TaskStatus.COMPLETED, [3, 4]),
    ("tiago_2", TaskStatus.COMPLETED, [4]),
    (None, [TaskStatus.PENDING, TaskStatus.ONGOING], [1, 2]),
])
def test_filter_by_robot_and_status(robot, statuses, expected):
    model = TaskTableModel()
    model.upsert([task(1), task(2, robot="tiago_2", status=TaskStatus.ONGOING),
                  task(3, status=TaskStatus.COMPLETED), task(4, robot="tiago_2", status=TaskStatus.COMPLETED)])
    proxy = _proxy(model)
    proxy.set_robot_filter(robot)
    proxy.set_status_filter(statuses)
    assert sorted(int(proxy.data(proxy.index(r, 0))) for r in range(proxy.rowCount())) == expected


def test_filtered_view_follows_status_changes():
    model = TaskTableModel()
    model.upsert([task(1), task(2)])
    proxy = _proxy(model)
    proxy.set_status_filter(TaskStatus.PENDING)
    assert proxy.rowCount() == 2
    model.upsert([task(1, status=TaskStatus.ONGOING)])
    assert proxy.rowCount() == 1


def test_tasks_view_filter_combos(qtbot):
    from console.tasks_view import TasksView

    model = TaskTableModel()
    view = TasksView(model)
    qtbot.addWidget(view)
    view.set_robots(["tiago_1", "tiago_2"])
    model.upsert([task(1), task(2, robot="tiago_2"), task(3, robot="tiago_2", status=TaskStatus.FAILED)])
    assert view.table.objectName() == "allTasksView"
    view.robot_filter.setCurrentIndex(view.robot_filter.findData("tiago_2"))
    assert view.proxy.rowCount() == 2
    view.status_filter.setCurrentIndex(view.status_filter.findData("failed"))
    assert view.proxy.rowCount() == 1
    assert view.count_label.text() == "1 of 3 tasks"
    assert view.table.isSortingEnabled()


def test_source_sorted_table_puts_new_rows_in_place_and_resorts_on_key_changes():
    model = TaskTableModel()
    proxy = TaskFilterProxy(source_sorts=True)
    proxy.setSourceModel(model)
    model.upsert([task(i, priority=p) for i, p in ((1, 3), (2, 7), (3, 5))])
    proxy.sort(COLUMNS.index("Priority"), Qt.SortOrder.DescendingOrder)
    ids = lambda: [proxy.data(proxy.index(r, 0)) for r in range(proxy.rowCount())]  # noqa: E731
    assert ids() == ["2", "3", "1"]
    model.upsert([task(4, priority=6)])  # a new row goes straight to its place
    assert ids() == ["2", "4", "3", "1"]
    model.upsert([task(1, priority=9)])  # a changed key moves the row
    assert ids() == ["1", "2", "4", "3"]
    model.upsert([task(i, priority=i % 10) for i in range(5, 200)])  # a big batch: appended, then one sort
    priorities = [int(proxy.data(proxy.index(r, 4))) for r in range(proxy.rowCount())]
    assert priorities == sorted(priorities, reverse=True)


def test_sorting_keeps_the_selection_on_its_task(qtbot):
    from console.tasks_view import TasksView

    model = TaskTableModel()
    view = TasksView(model)
    qtbot.addWidget(view)
    model.upsert([task(i, priority=(i * 7) % 10) for i in range(1, 30)])
    view.table.selectRow(3)
    selected = view.table.selectionModel().selectedRows()[0].data()
    view.table.sortByColumn(COLUMNS.index("Priority"), Qt.SortOrder.AscendingOrder)
    assert view.table.selectionModel().selectedRows()[0].data() == selected


def test_ten_thousand_rows_sort_and_filter_quickly():
    import time

    model = TaskTableModel()
    proxy = TaskFilterProxy(source_sorts=True)
    proxy.setSourceModel(model)
    t0 = time.perf_counter()
    model.upsert([task(i, robot=f"r{i % 20}", priority=i % 10) for i in range(1, 10_001)])
    proxy.sort(COLUMNS.index("Priority"), Qt.SortOrder.DescendingOrder)
    proxy.set_robot_filter("r7")
    assert proxy.rowCount() == 500
    # a hang guard, not a timing (benchmarks/console_performance.py times it: ~0.1 s; a proxy-side
    # sort took seconds): CI on a 2-core machine running two soaks beside it took 2.7 s
    assert time.perf_counter() - t0 < 10.0
