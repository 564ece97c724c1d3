# Hospital transport task types offered by the task manager (paper Table 1, `taskType`).
# A task type says what the robot carries; the robot only drives to the station and waits there.
task_types:
  - delivery      # general goods to a ward or room
  - pickup        # collect an item from a station
  - medication    # pharmacy to ward
  - lab_sample    # specimens from a ward to the laboratory
  - linen         # clean linen out, soiled linen back
  - meals         # kitchen to wards
  - waste         # clinical or general waste to disposal
