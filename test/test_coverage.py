"""A short bag says exactly which steps it is missing (bag/coverage.py)."""

from spacebot_ros.bag.coverage import StepCoverage, describe_missing


def test_missing_steps_are_counted_exactly_and_listed_as_ranges():
    cov = StepCoverage(10)
    for k in [*range(0, 5), *range(8, 12), 20]:
        cov.mark(k)
    got = cov.missing(25)
    assert got["missing"] == 25 - 10
    assert got["ranges"] == [[5, 7], [12, 19], [21, 24]] and got["range_count"] == 3
    line = describe_missing({"/spacebot/base_pose": got}, 25)[0]
    assert line.startswith("/spacebot/base_pose: 15 of 25 steps missing in 3 range(s)")


def test_a_complete_topic_reports_nothing_missing():
    cov = StepCoverage(3)
    for k in range(3000):
        cov.mark(k)
    assert cov.missing(3000) == {"missing": 0, "ranges": []}
    assert describe_missing({"/x": cov.missing(3000)}, 3000) == []
