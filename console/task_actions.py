"""Task actions where the operator looks: a context menu on any task table (right click, or the
context-menu key) to cancel, re-prioritise, retry (a failed or cancelled task, sent again as a
new task) or reassign (a pending task, to another robot). Each action becomes one command."""

from __future__ import annotations

from collections.abc import Callable

from PySide6.QtCore import QModelIndex, QPoint, Qt
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QAbstractItemView, QMenu, QWidget

from console.task_table_model import TASK_ID_ROLE
from fsm.constants import PRIORITY_MAX, PRIORITY_MIN
from fsm.task import Task, TaskStatus
from sim.contract.commands import AssignTask, CancelTask, Command, ReassignTask, Reprioritise

TaskLookup = Callable[[int], Task | None]


def task_actions(task: Task, robots: list[str], parent: QWidget, emit: Callable[[Command], None]) -> QMenu:
    """The menu of what can be done with `task` now (objectName ``taskContextMenu``)."""
    menu = QMenu(parent)
    menu.setObjectName("taskContextMenu")
    menu.setTitle(f"Task {task.id}")
    open_task = not task.status.is_final

    cancel = menu.addAction(f"&Cancel task {task.id}")
    cancel.setEnabled(open_task)
    cancel.triggered.connect(lambda: emit(CancelTask(task.id)))

    prio = menu.addMenu("Set &priority")
    prio.setEnabled(open_task)
    for p in range(PRIORITY_MAX, PRIORITY_MIN - 1, -1):
        action = prio.addAction(f"{p}" + ("  (most urgent)" if p == PRIORITY_MAX else
                                          "  (least urgent)" if p == PRIORITY_MIN else ""))
        action.setEnabled(p != task.priority)
        action.triggered.connect(lambda _=False, p=p: emit(Reprioritise(task.id, p)))

    retry = menu.addAction("&Retry as a new task")
    retry.setEnabled(task.status in (TaskStatus.FAILED, TaskStatus.CANCELLED))
    retry.triggered.connect(lambda: emit(AssignTask(task.robot_name, task.goal_id, task.priority, task.task_type,
                                                    task.wait_time)))

    move = menu.addMenu("Reassign &to")
    move.setEnabled(task.status is TaskStatus.PENDING)
    for name in robots:
        action = move.addAction(name)
        action.setEnabled(name != task.robot_name)
        action.triggered.connect(lambda _=False, n=name: emit(ReassignTask(task.id, n)))
    return menu


def action_texts(menu: QMenu) -> dict[str, QAction]:
    """Enabled-or-not actions of a task menu by their text without '&' (tests)."""
    out: dict[str, QAction] = {}
    for action in menu.actions():
        out[action.text().replace("&", "")] = action
        sub_menu = action.menu()
        if isinstance(sub_menu, QMenu):
            for sub in sub_menu.actions():
                out[f"{action.text().replace('&', '')}/{sub.text().replace('&', '')}"] = sub
    return out


class TaskMenu:
    """Opens `task_actions` for the row under the pointer (or the current row for the key)."""

    def __init__(self, view: QAbstractItemView, tasks: TaskLookup, robots: Callable[[], list[str]],
                 emit: Callable[[Command], None]) -> None:
        self.view = view
        self._tasks = tasks
        self._robots = robots
        self._emit = emit
        self.last_menu: QMenu | None = None
        view.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        view.customContextMenuRequested.connect(self.open_at)

    def menu_for_row(self, row_index: QModelIndex) -> QMenu | None:
        task_id = row_index.data(TASK_ID_ROLE) if row_index.isValid() else None
        if task_id is None and row_index.isValid():
            task_id = row_index.siblingAtColumn(0).data(Qt.ItemDataRole.UserRole)
        task = self._tasks(int(task_id)) if task_id is not None else None
        if task is None:
            return None
        self.last_menu = task_actions(task, self._robots(), self.view, self._emit)
        return self.last_menu

    def open_at(self, pos: QPoint) -> None:
        index = self.view.indexAt(pos)
        if not index.isValid():
            index = self.view.currentIndex()
            pos = self.view.visualRect(index).center() if index.isValid() else pos
        menu = self.menu_for_row(index)
        if menu is not None:
            self.view.selectionModel().select(index, self.view.selectionModel().SelectionFlag.ClearAndSelect
                                              | self.view.selectionModel().SelectionFlag.Rows)
            menu.popup(self.view.viewport().mapToGlobal(pos))


def attach_task_menu(view: QAbstractItemView, robots: Callable[[], list[str]], emit: Callable[[Command], None],
                     tasks: TaskLookup | None = None) -> TaskMenu:
    """Give a task table its context menu; `tasks` looks a task up by id (default: the view's
    model's `task`, through a proxy if there is one)."""
    if tasks is None:
        def tasks(task_id: int) -> Task | None:
            model = view.model()
            source = model.sourceModel() if hasattr(model, "sourceModel") else model
            return source.task(task_id) if hasattr(source, "task") else None
    menu = TaskMenu(view, tasks, robots, emit)
    view.setProperty("taskMenu", True)
    return menu
