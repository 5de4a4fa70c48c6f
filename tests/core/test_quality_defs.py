"""The warning-quality definitions of issue 9 on synthetic level sequences."""

from __future__ import annotations

import pytest

from liftoff_sim import quality as q

OK, ADV, WARN, CRIT, UNAV = q.OK, q.ADVISORY, q.WARNING, q.CRITICAL, q.UNAVAILABLE


def test_lead_is_from_the_interval_still_open_at_liftoff() -> None:
    ts = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    lv = [OK, WARN, OK, ADV, WARN, CRIT, CRIT]
    # the first WARNING interval (1-2 s) closed before the liftoff: the lead is from 4 s
    assert q.lead_s(ts, lv, 7.0) == pytest.approx(3.0)
    assert q.lead_s(ts, lv, 7.0, q.CRITICAL) == pytest.approx(2.0)
    assert not q.missed(ts, lv, 7.0)


def test_unavailable_neither_opens_nor_closes() -> None:
    ts = [0.0, 1.0, 2.0, 3.0]
    assert q.lead_s(ts, [OK, WARN, UNAV, WARN], 4.0) == pytest.approx(3.0)
    assert q.lead_s(ts, [OK, UNAV, UNAV, UNAV], 4.0) is None
    # UNAVAILABLE after OK does not open an interval; the WARNING at 3 s does
    assert q.lead_s(ts, [OK, UNAV, OK, WARN], 4.0) == pytest.approx(1.0)
    assert not q.ever_at_least([OK, UNAV, ADV], q.WARNING)
    assert q.ever_at_least([OK, UNAV, ADV], q.ADVISORY)


def test_no_interval_open_is_no_warning_and_missed() -> None:
    ts = [0.0, 1.0, 2.0]
    lv = [OK, CRIT, ADV]
    assert q.lead_s(ts, lv, 3.0) is None
    assert q.missed(ts, lv, 3.0)
    assert not q.timely(None, 10.0)


def test_samples_after_the_liftoff_do_not_count() -> None:
    ts = [0.0, 1.0, 5.0]
    lv = [OK, ADV, CRIT]
    assert q.lead_s(ts, lv, 4.0) is None
    assert q.missed(ts, lv, 4.0)
    # a level change exactly at the liftoff is open at it (lead 0)
    assert q.lead_s(ts, lv, 5.0) == 0.0
    assert not q.missed(ts, lv, 5.0)


def test_available_lead_and_timely() -> None:
    # the last onset before the liftoff counts, later ones do not
    assert q.available_lead_s(10.0, [1.0, 6.0, 12.0]) == pytest.approx(4.0)
    assert q.available_lead_s(10.0, []) == pytest.approx(10.0)
    assert q.needed_lead_s(10.0) == pytest.approx(2.5)
    assert q.needed_lead_s(3.0) == pytest.approx(1.5)
    assert q.timely(2.5, 10.0) and not q.timely(2.49, 10.0)
    assert q.timely(1.5, 3.0) and not q.timely(1.4, 3.0)
    assert q.timely(0.0, 1.0)  # 1 s available: any open warning is timely


def test_false_warning_and_percent() -> None:
    assert q.false_warning([OK, ADV, WARN, OK])
    assert q.false_warning([OK, CRIT])
    assert not q.false_warning([OK, ADV, UNAV, OK])
    assert q.percent(1, 4) == 25.0
    assert q.percent(0, 0) != q.percent(0, 0)  # NaN
