# Hospital transport task types offered by the task manager (paper Table 1, `taskType`).
# A task type says what the robot carries; the robot only drives to the station and waits there.
# `secure: true`: chain of custody (issue 13). The item travels in a locked drawer; the sender sets
# a recipient PIN and the drawer opens only for it (fsm/custody.py). A task may also be marked
# secure (or, for a secure type, `secure: false`) by itself.
task_types:
  - delivery      # general goods to a ward or room
  - pickup        # collect an item from a station
  - {name: medication, secure: true}          # pharmacy to ward
  - lab_sample    # specimens from a ward to the laboratory
  - {name: controlled_sample, secure: true}   # controlled lab samples (e.g. toxicology), ward to lab
  - linen         # clean linen out, soiled linen back
  - meals         # kitchen to wards
  - waste         # clinical or general waste to disposal
