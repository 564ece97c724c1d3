"""Every number taken from Safin et al. 2021, in one place, with the section it comes from."""

from __future__ import annotations

import math

# Sect. 3, "A priority list is a simple set of numbers from 0 to 9"; 9 is the most urgent here.
PRIORITY_MIN = 0
PRIORITY_MAX = 9

# Sect. 4.2, rule 1 (YIELD): "after approaching within 4 m".
YIELD_TRIGGER_DISTANCE_M = 4.0
# Sect. 4.2, rule 1: robots move toward each other when their yaw difference (to opposite) is
# "less than or equal to 0.27 rad".
HEAD_ON_YAW_TOLERANCE_RAD = 0.27
# Sect. 4.2, rule 1: the LPR changes "the direction of motion by 90 degrees relative to an HPR
# motion direction and moving 70 cm in that direction".
YIELD_TURN_RAD = math.pi / 2
YIELD_SIDESTEP_M = 0.7

# Sect. 4.2, rule 2 (PASS): the vectors "located at a distance of 2 m in the direction of the
# robot's movement" intersect ...
CROSSING_LOOKAHEAD_M = 2.0
# ... "and an absolute value of an intersection angle is in the range of 1.47 to 2.87".
CROSSING_ANGLE_MIN_RAD = 1.47
CROSSING_ANGLE_MAX_RAD = 2.87

# Ours (not in the paper): rounding tolerance of the segment-intersection orientation test used by
# the PASS rule, in m^2 (a cross product of two lengths). Segments that merely touch count as
# intersecting; this only absorbs floating-point noise, far below any physical distance.
SEGMENT_TOUCH_TOLERANCE_M2 = 1e-9

# Ours (issue 13, not in the paper): the paper's strict priority order lets a stream of urgent tasks
# starve a low one for ever. A task below PRIORITY_MAX that has waited this long to start goes ahead
# of every task below PRIORITY_MAX in its robot's queue (`fsm.queue_promotion`); 0 turns it off.
DEFAULT_MAX_WAIT_S = 900.0
