"""The verification subdivides only intervals of the path, never the step from one subdivided
interval to the next (which is no motion of the path).

Regression: a fallback plan of crossing-s0-0016 (dual-iiwa14) whose samples all keep 0.148 and
whose chords the checker certifies was refused as "links left.hand and right.hand are 0.124845
apart near sample 131.625": the subdivided pieces of two uncertain intervals far apart were
checked as if the path jumped between them. The model is the version 1 document of the time
(links of radius 0.06 m, 0.14 m between axes), loaded as version 2: the same capsules with a
surface gap of 0.02 m.
"""

from __future__ import annotations

import numpy as np
import world_checker
from twinarm.planner import RobotModel, preset
from twinarm.planner._polyline import Polyline
from twinarm.planner._scene import build_scene
from twinarm.planner._time_law import parameterise
from twinarm.planner._verification import closest_approach


def version_1_model() -> RobotModel:
    """The dual-iiwa14 model as its version 1 document described it."""
    document = preset("dual-iiwa14").to_document()
    document["safety_distance"] = 0.14
    for key in ("world", "allowed_contacts"):
        del document[key]
    for arm in document["arms"]:
        del arm["links"]
        arm["link_radius"] = 0.06
    return RobotModel.from_document(document)


MODEL = version_1_model()
WAYPOINTS = np.array(
    [
        [
            -0.126418,
            0.321604,
            -0.237761,
            -2.08946,
            0.301662,
            -0.359031,
            0.133375,
            0.621337,
            0.354364,
            0.207346,
            -1.647632,
            0.080869,
            -0.185037,
            0.098355,
        ],
        [
            -0.126915,
            0.292609,
            -0.222906,
            -2.063107,
            0.326227,
            -0.381486,
            0.128086,
            0.604169,
            0.353149,
            0.175026,
            -1.612934,
            0.107402,
            -0.200851,
            0.069064,
        ],
        [
            -0.662795,
            -0.136491,
            0.331505,
            -1.556506,
            -0.097115,
            -0.845693,
            -0.071307,
            0.565107,
            0.58277,
            -0.349704,
            -0.903325,
            1.048573,
            -0.541644,
            -0.400153,
        ],
        [
            -1.673522,
            0.196528,
            0.804312,
            -1.63491,
            -1.89251,
            -0.841432,
            -0.243478,
            1.175765,
            1.072923,
            -0.067758,
            -0.924714,
            1.798681,
            -0.565333,
            -0.132501,
        ],
    ]
)


def test_separate_uncertain_intervals_are_not_joined() -> None:
    line = Polyline.through(WAYPOINTS, MODEL.velocity_limits, 0.0)
    samples = parameterise(
        line,
        line.breakpoints,
        MODEL.velocity_limits,
        MODEL.acceleration_limits,
        0.01,
        line.resolution,
    )
    q = samples.positions
    document = MODEL.to_document()
    assert MODEL.safety_distance == 0.14 - 2 * 0.06
    gaps, _ = world_checker.least_gap(document, q)
    assert gaps.min() > MODEL.safety_distance
    share = np.linspace(0.0, 1.0, 17)[:, None, None]  # the straight line between samples
    chords = (q[:-1] + share * (q[1:] - q[:-1])).reshape(-1, 14)
    assert world_checker.least_gap(document, chords)[0].min() > MODEL.safety_distance
    approach = closest_approach(build_scene(MODEL), q, MODEL.safety_distance)
    assert approach.gap > MODEL.safety_distance
