"""``smest mrclam``: set-membership SLAM on the real robots of the UTIAS MRCLAM data: the blind
heading-state SLAM of one robot (``calibrate | estimate | score``, or ``--robot N``), the
compass mode of one robot beside EKF-SLAM (``--robot N --compass-deg X``) or the whole team in
the team filter beside each robot alone (``--team``, compass mode).

Blind (no compass, no ground truth at run time):

- :mod:`.pose_inputs`: steps, exact command integration with the calibrated delay.
- :mod:`.pose_calibration`: every bound fitted on the ground truth of given robots (READS
  GROUND TRUTH), written to / read from a JSON file.
- :mod:`.estimate`: :class:`smest.PoseSlam` on one robot's odometry and measurements only.
- :mod:`.score`: truth-inside shares and areas beside SE(2) EKF-SLAM (READS GROUND TRUTH).
- :mod:`.subcommands`: their command line.

Compass mode:

What is real and what is not (stated in the output too):

- Real: the odometry commands, the range-and-bearing measurements (and robot sightings), the
  ground truth (motion capture) used to score the estimates and to calibrate the bounds.
- Simulated: the compass. MRCLAM robots have none, so the heading is the ground-truth heading
  plus uniform noise within ``±--compass-deg`` (and the filters are told that bound).

Modules:

- :mod:`.calibration`: the noise bounds fitted against ground truth (a calibration, not a
  guarantee), for one robot (:func:`~.calibration.calibrate`) or leave-one-out for the team.
- :mod:`.common`: odometry integration, simulated compass, world-frame displacement sets.
- :mod:`.single`: one robot's log, SM-SLAM and EKF-SLAM on it, the scores.
- :mod:`.team_log`, :mod:`.team`: the team's inputs on a common grid, the team filter and each
  robot alone, the comparison (design and report keys in :mod:`.team`).
- :mod:`.command`: the command line; :mod:`.plot`: the team figure.

Frame: the SLAM frame is the robot's start (SPEC 5.3; robot 1's for the team) with the
compass's (world) axes; the ground truth is compared through the known start pose.
"""
