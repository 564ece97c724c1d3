"""The roles dialog: who is a supervisor and who an operator (the roles file, `fsm.roles`).

It edits a copy and sends a `ChangeRoles` command; the task manager decides (supervisors only)
and saves the file, so an operator who opens it and presses Save gets the refusal line, and the
dialog stays open with it. The dialog shows the acting user and their role.
"""

from __future__ import annotations

from PySide6.QtCore import Signal
from PySide6.QtWidgets import QDialog, QDialogButtonBox, QFormLayout, QLabel, QLineEdit, QVBoxLayout, QWidget

from fsm.roles import Roles
from sim.contract.commands import ChangeRoles


def _names(text: str) -> tuple[str, ...]:
    """"bob, carol  dave" -> ("bob", "carol", "dave"): commas or spaces separate, order and repeats dropped."""
    return tuple(sorted({n for n in text.replace(",", " ").split() if n}))


class RolesDialog(QDialog):
    """Edit the roles; Save sends `change_requested(ChangeRoles)`."""

    change_requested = Signal(object)
    """Save was pressed: the ChangeRoles command to send."""

    def __init__(self, roles: Roles, user: str, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setObjectName("rolesDialog")
        self.setWindowTitle("Roles")
        role = roles.role_of(user)
        where = roles.path or "no roles file"
        if not roles.configured:
            where += " (none yet: everyone is a supervisor)"
        article = "a" if role.value == "supervisor" else "an"
        self.who = QLabel(f"You are {user}, {article} {role.value}. Roles file: {where}", self)
        self.who.setObjectName("rolesWhoLabel")
        self.who.setWordWrap(True)
        self.supervisors_edit = QLineEdit(" ".join(sorted(roles.supervisors)), self)
        self.supervisors_edit.setObjectName("rolesSupervisorsEdit")
        self.operators_edit = QLineEdit(" ".join(sorted(roles.operators)), self)
        self.operators_edit.setObjectName("rolesOperatorsEdit")
        self.message = QLabel("", self)
        self.message.setObjectName("rolesMessageLabel")
        self.message.setWordWrap(True)
        self.message.setStyleSheet("color: #c62828;")
        form = QFormLayout()
        form.addRow("Supervisors:", self.supervisors_edit)
        form.addRow("Operators:", self.operators_edit)
        note = QLabel("OS user names, separated by spaces or commas. A user not listed is an operator; "
                      "only a supervisor may change the roles.", self)
        note.setWordWrap(True)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Save | QDialogButtonBox.StandardButton.Cancel,
                                        self)
        self.buttons.accepted.connect(self._save)
        self.buttons.rejected.connect(self.reject)
        layout = QVBoxLayout(self)
        layout.addWidget(self.who)
        layout.addLayout(form)
        layout.addWidget(note)
        layout.addWidget(self.message)
        layout.addWidget(self.buttons)

    def command(self) -> ChangeRoles:
        return ChangeRoles(_names(self.supervisors_edit.text()), _names(self.operators_edit.text()))

    def _save(self) -> None:
        command = self.command()
        both = sorted(set(command.supervisors) & set(command.operators))
        if both:
            self.show_error(f"{both[0]} cannot be both a supervisor and an operator")
            return
        self.message.setText("Saving…")
        self.change_requested.emit(command)

    def show_error(self, message: str) -> None:
        """The engine refused the change (or it is inconsistent): say why; the dialog stays open."""
        self.message.setText(message)

    def show_saved(self) -> None:
        self.accept()
